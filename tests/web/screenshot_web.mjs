// A screenshot of the web studio in headless Chromium (docs/images/studio-web.png): the
// default flood scenario with the pooled CAM (the default policy), paused 0.12 h into the
// mission, once the mission is planned and the terrain is drawn.
// Usage: node screenshot_web.mjs SITE_DIR OUT.png
import { launch, openStudio, serve, waitForPlan } from './lib.mjs';

const [siteDir, out] = process.argv.slice(2);
const server = await serve(siteDir);
const browser = await launch();
const { page, errors } = await openStudio(browser.context, server.url + '?time=0.12');
await waitForPlan(page);
await page.mouse.move(1590, 600);  // no tooltip
await page.waitForTimeout(15000);  // the terrain picture arrives in slices (slowly on a busy machine)
await page.screenshot({ path: out });
console.log(`wrote ${out}${errors.length ? ' (console errors: ' + errors.join(' | ') + ')' : ''}`);
await browser.close();
server.close();
