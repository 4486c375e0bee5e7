// The web studio's speed in headless Chromium (scripts/bench-web.sh; a benchmark, never a
// test): planning a greedy CAM mission of 200 tasks and 20 UAVs in the page (the studio's
// own planning time, the sum of the job's slices, and the wall time from the request to
// the plan on screen), navigation to the first frame and to the first planned frame of a
// 200-task scenario, the main thread's time per frame (measured inside the frame) while
// 1,000 tasks and 50 UAVs play, the longest frame while such a mission is planned with
// the pooled CAM and compared, the longest frame while Improve plan searches, and the
// site's size.
// Usage: node bench_web.mjs SITE_DIR [REPEATS [MRTA]]  (MRTA: makes the shared link of 2.)
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readdirSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { launch, openStudio, serve, waitForPlan, writeEditedScenario } from './lib.mjs';

const [siteDir, repeatsArg, mrta] = process.argv.slice(2);
const repeats = Number(repeatsArg || 9);
const median = (v) => { const s = [...v].sort((a, b) => a - b); return s[Math.floor((s.length - 1) / 2)]; };
const server = await serve(siteDir);
const browser = await launch();
const cam = 'cam:/assets/policies/cam.bin';

// 1. Planning a 200-task, 20-UAV greedy CAM mission (the authors' generator, as
//    `mrta bench infer`), re-planned `repeats` times after a warm-up.
{
  const { page } = await openStudio(browser.context, server.url + `?generate=authors:200:20:1&policy=${cam}`);
  await waitForPlan(page, (s) => /CAM/.test(s.policy));
  const planMs = [], wallMs = [], decisions = [];
  for (let i = 0; i < repeats + 2; ++i) {
    const t0 = Date.now();
    const before = (await page.evaluate(() => window.mrta.state())).plan_request;
    await page.evaluate((spec) => window.mrta.setPolicy(spec), cam);
    const s = await waitForPlan(page, (st) => st.plan_request > before);
    if (i < 2) continue;  // V8 tiers the hot functions up over the first missions
    planMs.push(s.plan_ms);
    wallMs.push(Date.now() - t0);
    decisions.push(s.decisions.length);
  }
  console.log(`greedy CAM, authors 200 tasks / 20 UAVs, in the page: planning ${median(planMs).toFixed(2)} ms ` +
              `(median of ${repeats}, ${decisions[0]} decisions), request to plan on screen ${median(wallMs)} ms ` +
              `(polled every 100 ms)`);
  await page.close();
}

// 2. Navigation to the first frame, and to the first frame showing the plan, of a shared
//    link to an edited 200-task scenario (quantized values, `mrta share`) with the pooled
//    CAM; without MRTA, of the generated default scenario.
{
  const first = [], planned = [];
  let url = server.url + '?generate=flood:200:20:1234', what = 'flood 200 tasks / 20 UAVs, generated';
  if (mrta) {
    const work = mkdtempSync(join(tmpdir(), 'mrta-bench-web-'));
    const file = join(work, 'shared.json');
    writeEditedScenario(mrta, file, 'shared flood', 1234);
    const policy = 'cam:' + new URL('../../assets/policies/cam-pooled.bin', import.meta.url).pathname;
    url = execFileSync(mrta, ['share', '--data', file, '--policy', policy, '--base', server.url + 'index.html'],
                       { stdio: ['ignore', 'pipe', 'pipe'] }).toString().trim();
    rmSync(work, { recursive: true, force: true });
    what = `a shared link (${url.length} characters) to an edited flood 200 tasks / 20 UAVs, pooled CAM`;
  }
  for (let i = 0; i < 3; ++i) {
    const { page } = await openStudio(browser.context, url);
    await waitForPlan(page);
    const t = await page.evaluate(() => window.mrta.timings);
    first.push(t.firstFrame);
    planned.push(t.firstPlan);
    await page.close();
  }
  console.log(`navigation to the first frame (${what}): ${median(first).toFixed(0)} ms, ` +
              `to the first frame with the mission planned: ${median(planned).toFixed(0)} ms (median of 3)`);
}

// 3. Playing 1,000 tasks / 50 UAVs (slack, 5x, as scripts/bench-studio.sh), 600 frames.
{
  const { page } = await openStudio(browser.context, server.url + '?generate=flood:1000:50:1&policy=slack&speed=5');
  await waitForPlan(page, (s) => s.policy === 'slack');
  await page.waitForTimeout(3000);  // the terrain picture is made in slices first
  await page.evaluate(() => window.mrta.frameStats(true));
  await page.waitForTimeout(10000);
  const f = await page.evaluate(() => window.mrta.frameStats(false));
  console.log(`playing flood 1000 tasks / 50 UAVs (slack, 5x): main thread per frame, measured in the frame: ` +
              `median ${f.median_ms.toFixed(2)} ms, p90 ${f.p90_ms.toFixed(2)} ms, max ${f.max_ms.toFixed(2)} ms over ${f.frames} frames`);

  // 4. The longest frames while the same scenario is planned with the pooled CAM, then
  //    compared (every policy, best-of-K included), spread over frames.
  await page.evaluate(() => window.mrta.frameStats(true));
  const before = (await page.evaluate(() => window.mrta.state())).plan_request;
  const t0 = Date.now();
  await page.evaluate(() => window.mrta.setPolicy('cam:/assets/policies/cam-pooled.bin'));
  const s = await waitForPlan(page, (st) => st.plan_request > before, 600000);
  const wall = Date.now() - t0;
  const p = await page.evaluate(() => window.mrta.frameStats(true));
  console.log(`planning it with the pooled CAM: ${s.plan_ms.toFixed(0)} ms of planning, ${wall} ms on the wall; ` +
              `frames meanwhile: median ${p.median_ms.toFixed(2)} ms, max ${p.max_ms.toFixed(2)} ms over ${p.frames}`);
  await page.close();
}

// 5. The longest frames while every policy is compared on 200 tasks (best-of-16 included).
{
  const { page } = await openStudio(browser.context, server.url + '?generate=flood:200:20:1234&compare=1');
  const t0 = Date.now();
  await page.evaluate(() => window.mrta.frameStats(true));
  await page.waitForFunction(() => !window.mrta.state().comparing, null, { timeout: 600000, polling: 200 });
  const f = await page.evaluate(() => window.mrta.frameStats(true));
  console.log(`comparing every policy (and best-of-16) on flood 200 / 20: ${Date.now() - t0} ms on the wall; ` +
              `frames meanwhile: median ${f.median_ms.toFixed(2)} ms, p90 ${f.p90_ms.toFixed(2)} ms, max ${f.max_ms.toFixed(2)} ms over ${f.frames}`);
  await page.close();
}

// 5b. The longest frames while Improve plan searches (paper 100 tasks / 3 UAVs, the pooled
//     CAM), 5 s after it starts.
{
  const { page } = await openStudio(browser.context,
                                    server.url + '?generate=paper:100:3:2&policy=cam:/assets/policies/cam-pooled.bin&improve=1');
  await page.waitForFunction(() => { const st = window.mrta.state(); return st.improve && st.improve.running; },
                             null, { timeout: 120000, polling: 200 });
  await page.evaluate(() => window.mrta.frameStats(true));
  await page.waitForTimeout(5000);
  const f = await page.evaluate(() => window.mrta.frameStats(true));
  const st = await page.evaluate(() => window.mrta.state());
  console.log(`Improve plan on paper 100 / 3 (pooled CAM), 5 s: ${st.improve.rollouts} rollouts, cost ` +
              `${st.improve.start_cost.toFixed(4)} -> ${st.cost.toFixed(4)}; frames meanwhile: median ${f.median_ms.toFixed(2)} ms, ` +
              `p90 ${f.p90_ms.toFixed(2)} ms, max ${f.max_ms.toFixed(2)} ms over ${f.frames}`);
  await page.close();
}

// 6. The site's size.
{
  let total = 0;
  const rows = [];
  const walk = (dir) => {
    for (const name of readdirSync(dir)) {
      const path = join(dir, name);
      const st = statSync(path);
      if (st.isDirectory()) walk(path);
      else { total += st.size; rows.push(`${path.slice(siteDir.length + 1)} ${(st.size / 1024).toFixed(0)} KiB`); }
    }
  };
  walk(siteDir);
  console.log(`site: ${(total / 1048576).toFixed(2)} MiB (${rows.join(', ')})`);
}

await browser.close();
server.close();
