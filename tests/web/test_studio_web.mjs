// The web studio in a real browser (Debian's Chromium, headless, through playwright-core),
// served from build-web/site/ on 127.0.0.1:
//  1. the page loads without console errors and window.mrta.state() describes the screen;
//  2. its plans of the default scenario, saved from the page (Ctrl+S, a download), equal
//     `mrta eval --trace` natively for a classical policy, the CAM, the pooled CAM and the
//     pooled AM (its encoder in steps), with the longest frame while each plans (reported);
//  3. a real click with the add tool adds a task there, and the mission is re-planned; a
//     click with the what-if tool reports a victim at the playback time, the decisions
//     before it unchanged; Improve plan makes the plan cheaper in slices of frames;
//  4. a dropped scenario file and a file-picked one load;
//  5. a bad file gives a message, the scenario stays; a share link made by `mrta share`
//     opens its scenario with the decisions of `mrta eval --trace`, for slack, the CAM and
//     the pooled CAM, fetching nothing off the page's origin; Copy share link round-trips;
//     a foreign, truncated or future-version link gives a message and the default scenario;
//  6. the depot, tasks and UAVs appear in their colours at their projected positions;
//  7. a demo folder written by `mrta export-web`, served from another folder, opens on its
//     mission with the decisions of `mrta eval --trace`.
// Usage: node test_studio_web.mjs SITE_DIR MRTA   (exit 77: Chromium cannot start)
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodePng, launch, nearColour, openStudio, pressKeys, serve, waitForPlan, writeEditedScenario } from './lib.mjs';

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

/// An empty spot of the area in the free part of the map, away from every marker:
/// [screen x, screen y, world x, world y], or null.
function emptySpot(view) {
  const [fx0, fy0, fx1, fy1] = view.frame;
  const w = view.area ? view.area[0] : 1, h = view.area ? view.area[1] : 1;
  for (let gy = 0.3; gy <= 0.7; gy += 0.05) {
    for (let gx = 0.3; gx <= 0.7; gx += 0.05) {
      const sx = fx0 + gx * (fx1 - fx0), sy = fy0 + gy * (fy1 - fy0);
      const wx = view.view.x_at_left + sx / view.view.px_per_km, wy = view.view.y_at_top - sy / view.view.px_per_km;
      if (wx < 0.05 * w || wy < 0.05 * h || wx > 0.95 * w || wy > 0.95 * h) continue;
      if (view.markers.every((m) => Math.hypot(m.x - sx, m.y - sy) > 25)) return [sx, sy, wx, wy];
    }
  }
  return null;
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
  check(/CAM pooled/.test(first.policy) && first.decisions.length > 200 && first.completed > 150,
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
                                    ['pooled CAM', 'cam:/assets/policies/cam-pooled.bin', `cam:${assets}/cam-pooled.bin`],
                                    // The AM's encoder runs in steps of 128 rows in the page (201 nodes: two blocks).
                                    ['pooled AM', 'am:/assets/policies/am-pooled.bin', `am:${assets}/am-pooled.bin`],
                                    ['live CAM', 'cam:/assets/policies/cam-live.bin', `cam:${assets}/cam-live.bin`]]) {
    await page.evaluate(() => window.mrta.frameStats(true));
    await page.evaluate((s) => window.mrta.setPolicy(s), spec);
    const s = await waitForPlan(page, (st) => st.policy !== '' && (label === 'slack' ? st.policy === 'slack' :
                                                                    label === 'live CAM' ? /CAM live/.test(st.policy) : true));
    const frames = await page.evaluate(() => window.mrta.frameStats(true));
    const native = nativeTrace(saved, cli);
    const same = JSON.stringify(s.decisions) === JSON.stringify(native.decisions);
    check(same && s.completed === native.completed && Math.abs(s.cost - native.cost) < 1e-9,
          `${label}: the page's ${s.decisions.length} decisions equal mrta eval --trace's ${native.decisions.length}` +
          ` (completed ${s.completed}/${native.completed}, cost ${s.cost}/${native.cost}; longest frame meanwhile` +
          ` ${frames.max_ms.toFixed(1)} ms, reported, not checked)`);
  }

  // 3. A real click with the add tool.
  await page.evaluate(() => window.mrta.setPolicy('edf'));
  const before = await waitForPlan(page, (st) => st.policy === 'edf');
  const view = await page.evaluate(() => window.mrta.view());
  const spot = emptySpot(view);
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

  // 3b. A victim reported now: the what-if tool (R) and a real click at the playback time
  //     of a paused mission. The decisions taken before then stay, and the fleet re-plans.
  {
    // Paused a third into the mission (its end from a first look).
    const look = await openStudio(browser.context, server.url + '?generate=flood:60:6:3&policy=slack');
    const endH = (await waitForPlan(look.page, (st) => st.policy === 'slack')).end_h;
    await look.page.close();
    const live = await openStudio(browser.context, server.url + `?generate=flood:60:6:3&policy=slack&time=${endH / 3}`);
    const was = await waitForPlan(live.page, (st) => st.policy === 'slack');
    const lv = await live.page.evaluate(() => window.mrta.view());
    const at = emptySpot(lv);
    check(at !== null, 'what-if: found an empty spot on the map');
    await live.page.mouse.move(at[0], at[1]);
    await pressKeys(live.page, 'r');
    await live.page.mouse.click(at[0], at[1]);
    const now = await waitForPlan(live.page, (st) => st.tasks === was.tasks + 1);
    const t = was.time;
    const before = (st) => JSON.stringify(st.decisions.filter((d, i) => st.decision_times[i] < t));
    const kept = before(was) === before(now) && JSON.parse(before(was)).length > 0;
    check(now.tasks === was.tasks + 1 && kept,
          `what-if: the click at t = ${t.toFixed(3)} h reported victim ${now.tasks}; the ${JSON.parse(before(was)).length} ` +
          `decisions before t are unchanged (${was.decisions.length} -> ${now.decisions.length} decisions)`);
    const served = now.decisions.some((d, i) => d[1] === now.tasks && now.decision_times[i] >= t);
    check(served, 'what-if: a UAV flies to the reported victim after t');
    check(live.errors.length === 0, `what-if: no console errors${live.errors.length ? ': ' + live.errors.join(' | ') : ''}`);
    await live.page.close();
  }

  // 3c. Improve plan in the page: the search runs in slices of frames; the plan shown gets
  //     cheaper while no frame is held up for long.
  {
    const imp = await openStudio(browser.context,
                                 server.url + '?generate=paper:100:3:2&policy=cam:/assets/policies/cam-pooled.bin&improve=1');
    // The improved plan replaces the greedy one on the map (it is no planner's request).
    await imp.page.waitForFunction(() => { const st = window.mrta.state(); return st.improve && st.improve.running; },
                                   null, { timeout: 60000, polling: 200 });
    await imp.page.evaluate(() => window.mrta.frameStats(true));
    await imp.page.waitForFunction(() => { const st = window.mrta.state(); return st.improve && st.improve.improvements >= 2; },
                                   null, { timeout: 60000, polling: 200 }).catch(() => {});
    const early = await imp.page.evaluate(() => window.mrta.state());
    await imp.page.waitForTimeout(3000);
    const st = await imp.page.evaluate(() => window.mrta.state());
    const f = await imp.page.evaluate(() => window.mrta.frameStats(true));
    check(st.improve && st.improve.running && st.cost < st.improve.start_cost,
          `improve: the page's plan got cheaper (${st.improve && st.improve.start_cost.toFixed(4)} -> ${st.cost.toFixed(4)}, ` +
          `${st.improve && st.improve.rollouts} rollouts, ${st.improve && st.improve.improvements} improvements)`);
    // Spread over frames: the page keeps drawing while the rollouts go on (the frame times
    // are a benchmark's to judge, bench_web.mjs; shown here).
    check(f.frames >= 5 && st.improve.rollouts > early.improve.rollouts && st.frame > early.frame,
          `improve: the search goes on across frames (${early.improve.rollouts} -> ${st.improve.rollouts} rollouts, ` +
          `${f.frames} frames in 3 s, median ${f.median_ms.toFixed(1)} ms, max ${f.max_ms.toFixed(1)} ms)`);
    check(st.tasks === 100 && /improved/.test(st.policy) && imp.errors.length === 0, `improve: no console errors${imp.errors.length ? ': ' + imp.errors.join(' | ') : ''}`);
    await imp.page.close();
  }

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
  {
    // The default policy follows the kind of scenario: a live one flies the live CAM.
    const live = join(work, 'live.json');
    execFileSync(mrta, ['gen', '--generator', 'flood', '--tasks', '40', '--robots', '4', '--count', '1', '--seed', '5',
                        '--known', '0.5', '--out', live], { stdio: 'pipe' });
    const fresh = await openStudio(browser.context, server.url);
    await waitForPlan(fresh.page, (st) => /CAM pooled/.test(st.policy));
    await dropFile(fresh.page, 'live.json', readFileSync(live, 'utf8'));
    const st = await waitForPlan(fresh.page, (s) => s.tasks === 40);
    check(/CAM live/.test(st.policy) && fresh.errors.length === 0, `a dropped live scenario flies ${st.policy}`);
    await fresh.page.close();
  }

  // 5. A bad file: a message, and the scenario stays.
  await dropFile(page, 'broken.json', '{"name": "broken", "tasks": [');
  await page.waitForFunction(() => window.mrta.state().error !== '', null, { timeout: 30000 });
  const bad = await page.evaluate(() => window.mrta.state());
  check(/broken\.json/.test(bad.error) && bad.scenario === picked.scenario && bad.tasks === 30,
        `a bad file gives a message and keeps the scenario: "${bad.error.slice(0, 100)}"`);
  const shot = decodePng(await page.screenshot());
  const colours = new Set();
  for (let y = 40; y < shot.height; y += 37) for (let x = 0; x < shot.width; x += 41) colours.add(shot.pixel(x, y).join());
  check(colours.size > 20, `the page is not blank behind the message (${colours.size} colours sampled)`);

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

  // 5b. Share links made by `mrta share` for an edited scenario file (quantized values, not
  // a generator reference): the page opens the scenario and flies the decisions that
  // `mrta eval --trace` flies on the file, for a classical policy, the CAM and the pooled CAM.
  const edited = join(work, 'edited.json');
  writeEditedScenario(mrta, edited, 'edited flood', 31);
  for (const [label, cli] of [['slack', 'slack'], ['CAM', `cam:${assets}/cam.bin`],
                              ['pooled CAM', `cam:${assets}/cam-pooled.bin`]]) {
    const link = execFileSync(mrta, ['share', '--data', edited, '--policy', cli, '--base',
                                     server.url + 'index.html'], { stdio: ['ignore', 'pipe', 'pipe'] }).toString().trim();
    const opened = await openStudio(browser.context, link);
    const foreign = [];
    opened.page.on('request', (r) => { if (!r.url().startsWith(server.url) && !r.url().startsWith('data:')) foreign.push(r.url()); });
    const st = await waitForPlan(opened.page, (x) => x.scenario === 'edited flood');
    const native = nativeTrace(edited, cli);
    // The link's positions are rounded to its grid (docs/share-links.md): the decisions are
    // the file's, the distance (and so the cost) differs in the 7th digit.
    check(st.tasks === 200 && st.robots === 20 && !st.error &&
          JSON.stringify(st.decisions) === JSON.stringify(native.decisions) && st.completed === native.completed &&
          Math.abs(st.cost - native.cost) < 1e-5,
          `a ${link.length}-character link for ${label}: the page's ${st.decisions.length} decisions equal mrta eval` +
          ` --trace's ${native.decisions.length} on the file (cost ${st.cost}/${native.cost})`);
    check(foreign.length === 0 && opened.errors.length === 0,
          `${label}'s link: no request off the page's origin, no console errors${foreign.concat(opened.errors).join(' | ')}`);
    if (label === 'pooled CAM') {
      // Copy share link in the page: the clipboard, or the text box where the browser
      // refuses (both stubbed, to see what is written); the copied link opens the same
      // mission in another page.
      await opened.page.evaluate(() => {
        navigator.clipboard.writeText = async (text) => { window.copiedLink = text; };
      });
      await opened.page.click('#share');
      await opened.page.waitForFunction(() => window.copiedLink, null, { timeout: 10000 });
      const copied = await opened.page.evaluate(() => window.copiedLink);
      check(copied.startsWith(server.url + 'index.html#v1.'), `Copy share link writes ${copied.slice(0, 60)}...`);
      await opened.page.evaluate(() => {
        navigator.clipboard.writeText = async () => { throw new DOMException('denied', 'NotAllowedError'); };
      });
      await opened.page.click('#share');
      await opened.page.waitForFunction(() => document.getElementById('linkbox').classList.contains('shown'), null,
                                        { timeout: 10000 });
      const boxed = await opened.page.evaluate(() => document.getElementById('linktext').value);
      // (Not equal to the first: the mission plays on, and the link holds the time.)
      check(boxed.startsWith(server.url + 'index.html#v1.'), 'where the clipboard is refused, the link shows in a text box');
      const again = await openStudio(browser.context, copied);
      const st2 = await waitForPlan(again.page, (x) => x.scenario === 'edited flood');
      check(JSON.stringify(st2.decisions) === JSON.stringify(st.decisions) && st2.policy === st.policy,
            `the copied link opens the same mission (${st2.policy}, ${st2.decisions.length} decisions)`);
      // A bad link, and a truncated and a future-version copy of a good one: a message in
      // the page, and the default scenario.
      const body = copied.slice(copied.indexOf('#v1.') + 4);
      for (const [what, hash, expect] of [['a foreign', '#not-a-share-link', /not an MRTA Studio share link/],
                                          ['a truncated', '#v1.' + body.slice(0, body.length - 40), /truncated|corrupt/],
                                          ['a future-version', '#v7.' + body, /newer MRTA Studio/]]) {
        const bad = await openStudio(browser.context, server.url + 'index.html' + hash);
        const sb = await waitForPlan(bad.page);
        const noteText = await bad.page.evaluate(() => document.getElementById('note').textContent);
        check(expect.test(sb.error) && expect.test(noteText) && sb.tasks === 200 && /flood/.test(sb.scenario) &&
              sb.scenario !== 'edited flood',
              `${what} link: "${noteText.slice(0, 110)}", and the default scenario (${sb.scenario})`);
        await bad.page.close();
      }
      // hashchange opens a link in a page already running.
      await again.page.evaluate((h) => { location.hash = h; }, '#v7.' + body);
      await again.page.waitForFunction(() => /newer/.test(window.mrta.state().error), null, { timeout: 10000 });
      check(true, 'hashchange reaches the studio');
      await again.page.close();
    }
    await opened.page.close();
  }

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

  // 7. An exported demo (mrta export-web), served from another folder, opens on its
  // mission: the scenario of the file and the pooled CAM's decisions on it.
  const demoDir = join(work, 'demo');
  execFileSync(mrta, ['export-web', '--out', demoDir, '--policy', `cam:${assets}/cam-pooled.bin`, '--data', edited,
                      '--site', siteDir], { stdio: 'pipe' });
  const demoServer = await serve(demoDir);
  try {
    const demo = await openStudio(browser.context, demoServer.url);
    const ds = await waitForPlan(demo.page, (x) => x.scenario === 'edited flood');
    const native = nativeTrace(edited, `cam:${assets}/cam-pooled.bin`);
    check(JSON.stringify(ds.decisions) === JSON.stringify(native.decisions) && /CAM pooled/.test(ds.policy),
          `the exported demo opens on its mission: ${ds.scenario}, ${ds.policy}, ${ds.decisions.length} decisions as natively`);
    check(demo.errors.length === 0, `no console errors in the demo${demo.errors.length ? ': ' + demo.errors.join(' | ') : ''}`);
    await demo.page.close();
  } finally {
    demoServer.close();
  }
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
