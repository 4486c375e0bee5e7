// The web studio in a real browser (Debian's Chromium, headless, through playwright-core),
// served from build-web/site/ on 127.0.0.1:
//  1. the page loads without console errors and window.mrta.state() describes the screen;
//  2. its plans of the default scenario, saved from the page (Ctrl+S, a download), equal
//     `mrta eval --trace` natively for a classical policy, the CAM and the pooled CAM;
//  3. a real click with the add tool adds a task there, and the mission is re-planned;
//  4. a dropped scenario file and a file-picked one load;
//  5. a bad file and a bad share link each give a message, the scenario stays;
//  6. the depot, tasks and UAVs appear in their colours at their projected positions.
// Usage: node test_studio_web.mjs SITE_DIR MRTA   (exit 77: Chromium cannot start)
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodePng, launch, nearColour, openStudio, pressKeys, serve, waitForPlan } from './lib.mjs';

const [siteDir, mrta] = process.argv.slice(2);
if (!siteDir || !mrta) {
  console.error('usage: test_studio_web.mjs SITE_DIR MRTA');
  process.exit(2);
}
const assets = fileURLToPath(new URL('../../assets/policies', import.meta.url));
const work = mkdtempSync(join(tmpdir(), 'mrta-web-test-'));
let passed = 0, failed = 0;

function check(cond, what) {
  console.log(`${cond ? 'ok' : 'FAIL'}: ${what}`);
  if (cond) ++passed;
  else ++failed;
}

const server = await serve(siteDir);
const browser = await launch();
const t0 = Date.now();

/// The native trace of `policy` on the scenario file (mrta eval --trace), one mission.
function nativeTrace(scenario, policy) {
  const trace = join(work, 'trace.jsonl');
  execFileSync(mrta, ['eval', '--policy', policy, '--data', scenario, '--trace', trace], { stdio: 'pipe' });
  return JSON.parse(readFileSync(trace, 'utf8').trim().split('\n')[0]);
}

/// The screen position of world point (x, y) km in a view() answer.
function toScreen(view, x, y) {
  return [(x - view.view.x_at_left) * view.view.px_per_km, (view.view.y_at_top - y) * view.view.px_per_km];
}

async function dropFile(page, name, text) {
  await page.evaluate(([n, t]) => {
    const dt = new DataTransfer();
    dt.items.add(new File([t], n, { type: 'application/json' }));
    for (const type of ['dragenter', 'dragover', 'drop']) {
      window.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, [name, text]);
}

try {
  // 1. Loading.
  const { page, errors } = await openStudio(browser.context, server.url);
  const first = await waitForPlan(page);
  const keys = ['scenario', 'tasks', 'robots', 'policy', 'time', 'completed', 'cost', 'distance', 'decisions'];
  check(keys.every((k) => k in first), `state() has ${keys.join(', ')}`);
  check(first.tasks === 200 && first.robots === 20 && /flood/.test(first.scenario),
        `the default scenario: ${first.scenario}, ${first.tasks} tasks, ${first.robots} UAVs`);
  check(/CAM/.test(first.policy) && first.decisions.length > 200 && first.completed > 150,
        `planned by ${first.policy}: ${first.decisions.length} decisions, ${first.completed} completed, cost ${first.cost}`);
  await page.waitForTimeout(1000);
  const later = await page.evaluate(() => window.mrta.state());
  check(later.time > first.time, `the mission plays (t ${first.time.toFixed(4)} -> ${later.time.toFixed(4)} h)`);
  check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);

  // 2. Parity with the native command line on the page's own scenario, saved from the page.
  await page.mouse.move(800, 500);
  const downloadWait = page.waitForEvent('download', { timeout: 30000 });
  await pressKeys(page, 'Control+s');
  const download = await downloadWait;
  const saved = join(work, 'default.json');
  await download.saveAs(saved);
  check(download.suggestedFilename().endsWith('.json'), `Ctrl+S downloads ${download.suggestedFilename()}`);
  for (const [label, spec, cli] of [['slack', 'slack', 'slack'],
                                    ['CAM', 'cam:/assets/policies/cam.bin', `cam:${assets}/cam.bin`],
                                    ['pooled CAM', 'cam:/assets/policies/cam-pooled.bin', `cam:${assets}/cam-pooled.bin`]]) {
    await page.evaluate((s) => window.mrta.setPolicy(s), spec);
    const s = await waitForPlan(page, (st) => st.policy !== '' && (label === 'slack' ? st.policy === 'slack' : true));
    const native = nativeTrace(saved, cli);
    const same = JSON.stringify(s.decisions) === JSON.stringify(native.decisions);
    check(same && s.completed === native.completed && Math.abs(s.cost - native.cost) < 1e-9,
          `${label}: the page's ${s.decisions.length} decisions equal mrta eval --trace's ${native.decisions.length}` +
          ` (completed ${s.completed}/${native.completed}, cost ${s.cost}/${native.cost})`);
  }

  // 3. A real click with the add tool.
  await page.evaluate(() => window.mrta.setPolicy('edf'));
  const before = await waitForPlan(page, (st) => st.policy === 'edf');
  const view = await page.evaluate(() => window.mrta.view());
  // An empty spot of the area in the free part of the map, away from every marker.
  const [fx0, fy0, fx1, fy1] = view.frame;
  let spot = null;
  for (let gy = 0.3; gy <= 0.7 && !spot; gy += 0.05) {
    for (let gx = 0.3; gx <= 0.7 && !spot; gx += 0.05) {
      const sx = fx0 + gx * (fx1 - fx0), sy = fy0 + gy * (fy1 - fy0);
      const wx = view.view.x_at_left + sx / view.view.px_per_km, wy = view.view.y_at_top - sy / view.view.px_per_km;
      if (wx < 0.05 || wy < 0.05 || wx > 0.95 || wy > 0.95) continue;
      if (view.markers.every((m) => Math.hypot(m.x - sx, m.y - sy) > 25)) spot = [sx, sy, wx, wy];
    }
  }
  check(spot !== null, 'found an empty spot on the map');
  await page.mouse.move(spot[0], spot[1]);
  await pressKeys(page, 'a');
  await page.mouse.click(spot[0], spot[1]);
  const added = await waitForPlan(page, (st) => st.tasks === before.tasks + 1);
  check(added.tasks === before.tasks + 1 && added.revision > before.revision,
        `the click added task ${added.tasks} and the mission was re-planned (${added.decisions.length} decisions)`);
  const afterView = await page.evaluate(() => window.mrta.view());
  const newTask = afterView.markers.find((m) => m.kind === 'task' && m.index === added.tasks - 1);
  check(newTask && Math.hypot(newTask.x - spot[0], newTask.y - spot[1]) < 3,
        `the new task is drawn where the click was (${newTask && newTask.x.toFixed(1)}, ${newTask && newTask.y.toFixed(1)})`);
  await pressKeys(page, 'v');

  // 4. Files: a dropped scenario, a picked one.
  const paper = join(work, 'paper.json');
  execFileSync(mrta, ['gen', '--generator', 'paper', '--tasks', '50', '--robots', '5', '--count', '1', '--seed', '7',
                      '--out', paper], { stdio: 'pipe' });
  const paperName = JSON.parse(readFileSync(paper, 'utf8')).name;
  await dropFile(page, 'paper.json', readFileSync(paper, 'utf8'));
  const dropped = await waitForPlan(page, (st) => st.tasks === 50);
  check(dropped.tasks === 50 && dropped.robots === 5 && dropped.scenario === paperName && !dropped.error,
        `a dropped scenario file opens: ${dropped.scenario}, ${dropped.tasks} tasks, ${dropped.robots} UAVs`);
  const jsonl = join(work, 'set.jsonl');
  execFileSync(mrta, ['gen', '--generator', 'flood', '--tasks', '30', '--robots', '3', '--count', '3', '--seed', '9',
                      '--out', jsonl], { stdio: 'pipe' });
  const chooserWait = page.waitForEvent('filechooser', { timeout: 30000 });
  await page.click('#open');
  await (await chooserWait).setFiles(jsonl);
  const picked = await waitForPlan(page, (st) => st.tasks === 30);
  check(picked.tasks === 30 && picked.robots === 3, `a file-picked .jsonl opens its first scenario: ${picked.scenario}`);

  // 5. A bad file: a message, and the scenario stays.
  await dropFile(page, 'broken.json', '{"name": "broken", "tasks": [');
  await page.waitForFunction(() => window.mrta.state().error !== '', null, { timeout: 30000 });
  const bad = await page.evaluate(() => window.mrta.state());
  check(/broken\.json/.test(bad.error) && bad.scenario === picked.scenario && bad.tasks === 30,
        `a bad file gives a message and keeps the scenario: "${bad.error.slice(0, 100)}"`);
  const shot = decodePng(await page.screenshot());
  const colours = new Set();
  for (let y = 40; y < shot.height; y += 37) for (let x = 0; x < shot.width; x += 41) colours.add(shot.pixel(x, y).join());
  check(colours.size > 50, `the page is not blank behind the message (${colours.size} colours sampled)`);

  // A run's metrics.jsonl, dropped: the training tab charts it (the scenario stays).
  const metrics = readFileSync(join(assets, 'cam-pooled.metrics.jsonl'), 'utf8');
  const lines = metrics.trim().split('\n').map((l) => JSON.parse(l));
  await dropFile(page, 'cam-pooled.metrics.jsonl', metrics);
  await page.waitForFunction(() => window.mrta.state().training.epochs > 0, null, { timeout: 30000 });
  const trained = await page.evaluate(() => window.mrta.state());
  const epochs = lines.filter((l) => l.type === 'epoch').length;
  check(trained.training.epochs === epochs && trained.tasks === 30,
        `a dropped metrics.jsonl shows ${trained.training.epochs}/${epochs} epochs, ${trained.training.steps} steps in the training tab`);
  await page.close();

  // A bad share link: a message, and the default scenario.
  const linked = await openStudio(browser.context, server.url + '#not-a-share-link');
  const s = await waitForPlan(linked.page);
  check(/share links/.test(s.error) && s.tasks === 200 && /flood/.test(s.scenario),
        `a bad link gives "${s.error}" and leaves the default scenario`);
  await linked.page.evaluate(() => { location.hash = '#another'; });
  await linked.page.waitForTimeout(300);
  check(/share links/.test((await linked.page.evaluate(() => window.mrta.state())).error), 'hashchange reaches the studio too');
  check((await linked.page.evaluate(() => window.mrta.shareLink())) === '', 'mrta_share_link() answers "" for now');
  await linked.page.close();

  // 6. Pixels: markers at their projected positions, paused early in the mission.
  const still = await openStudio(browser.context, server.url + '?time=0.04&policy=edf');
  await waitForPlan(still.page, (st) => st.policy === 'edf');
  await still.page.mouse.move(2, 880);
  await still.page.waitForTimeout(1500);  // the terrain picture arrives in slices
  const meta = await still.page.evaluate(() => window.mrta.view());
  const img = decodePng(await still.page.screenshot());
  const markers = meta.markers;
  const isolated = (m, d = 14) => markers.every((o) => o === m || Math.hypot(o.x - m.x, o.y - m.y) > d);
  const [x0, y0, x1, y1] = meta.frame;
  const inside = (m) => x0 + 5 < m.x && m.x < x1 - 200 && y0 + 130 < m.y && m.y < y1 - 60;
  const depot = markers.find((m) => m.kind === 'depot');
  check(depot && nearColour(img, depot.x, depot.y, depot.rgb), 'the depot is drawn red at its position');
  const tasks = markers.filter((m) => m.kind === 'task' && isolated(m) && inside(m));
  const goodTasks = tasks.filter((m) => nearColour(img, m.x, m.y, m.rgb)).length;
  check(tasks.length >= 8 && goodTasks >= 0.9 * tasks.length, `${goodTasks}/${tasks.length} isolated tasks show their colour`);
  const uavs = markers.filter((m) => m.kind === 'uav' && isolated(m) && inside(m));
  const goodUavs = uavs.filter((m) => nearColour(img, m.x, m.y, m.rgb, 2)).length;
  check(uavs.length >= 1 && goodUavs === uavs.length, `${goodUavs}/${uavs.length} isolated UAVs drawn in their colour`);
  const [tx, ty] = toScreen(meta, meta.markers[0] ? 0 : 0, 0);
  check(Number.isFinite(tx) && Number.isFinite(ty), 'view() gives the map transform');
  check(still.errors.length === 0, `no console errors on the still page${still.errors.length ? ': ' + still.errors.join(' | ') : ''}`);
  await still.page.close();
} catch (e) {
  check(false, `unexpected: ${e.stack || e}`);
} finally {
  await browser.close();
  server.close();
  rmSync(work, { recursive: true, force: true });
}
console.log(`browser tests took ${((Date.now() - t0) / 1000).toFixed(1)} s`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
