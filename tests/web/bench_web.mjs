// The web studio's speed in headless Chromium (scripts/bench-web.sh; a benchmark, never a
// test): planning a greedy CAM mission of 200 tasks and 20 UAVs in the page (the studio's
// own planning time, the sum of the job's slices, and the wall time from the request to
// the plan on screen), navigation to the first frame and to the first planned frame of a
// 200-task scenario, the main thread's time per frame (measured inside the frame) while
// 1,000 tasks and 50 UAVs play, the longest frame while such a mission is planned with
// each shipped network, the classical policies and best-of-K, and while every policy is
// compared on 200 and 1,000 tasks (with how much of that frame was job slices), the
// longest frame while Improve plan searches, and the site's size.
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
/// The policies section 4 plans flood 1,000 / 50 with.
const kPlanPolicies = ['edf', 'slack', 'nearest', 'cam:/assets/policies/cam-pooled.bin', 'am:/assets/policies/am-pooled.bin',
                       'cam:/assets/policies/cam.bin', 'am:/assets/policies/am.bin', 'cam:/assets/policies/cam-pooled.bin,best=16'];

/// Re-plans the page's scenario with `spec`; resolves to the plan's time, the wall time,
/// its error ('' or ', failed: ...') and the frame statistics while it was planned.
async function planFrames(page, spec) {
  await page.evaluate(() => window.mrta.frameStats(true));
  const t0 = Date.now();
  await page.evaluate((sp) => window.mrta.setPolicy(sp), spec);
  // setPolicy makes the request at once: the state's `request` is this one's.
  const request = (await page.evaluate(() => window.mrta.state())).request;
  // This request's plan shown, or (the paper-context networks on 50 UAVs) its error: an
  // error of the request before stays in the state until the new plan is taken in.
  let s, failed;
  for (;;) {
    s = await page.evaluate(() => window.mrta.state());
    failed = s.plan_error !== undefined && s.plan_error_request === request;
    if (!s.planning && ((s.plan_current && s.plan_request === request) || failed)) break;
    if (Date.now() - t0 > 1800000) throw new Error(`${spec}: no plan within 30 min`);
    await page.waitForTimeout(100);
  }
  const wall = Date.now() - t0;
  const frames = await page.evaluate(() => window.mrta.frameStats(true));
  return { planMs: failed ? 0 : s.plan_ms, wall, frames, error: failed ? `, failed: ${s.plan_error.slice(0, 60)}` : '' };
}

// 1. Planning a 200-task, 20-UAV greedy CAM mission (the authors' generator, as
//    `mrta bench infer`), re-planned `repeats` times after a warm-up: V8 runs new wasm
//    code in its baseline tier first and optimises the hot functions in the background
//    over the first missions (on a loaded 2-core host the 10th to 20th plans still took
//    2.6 times as long as later ones: 13.3 against 5.1 ms).
const kWarmUpPlans = 20;
{
  const { page } = await openStudio(browser.context, server.url + `?generate=authors:200:20:1&policy=${cam}`);
  await waitForPlan(page, (s) => /CAM/.test(s.policy));
  const planMs = [], wallMs = [], decisions = [];
  for (let i = 0; i < repeats + kWarmUpPlans; ++i) {
    const t0 = Date.now();
    const before = (await page.evaluate(() => window.mrta.state())).plan_request;
    await page.evaluate((spec) => window.mrta.setPolicy(spec), cam);
    const s = await waitForPlan(page, (st) => st.plan_request > before);
    if (i < kWarmUpPlans) continue;
    planMs.push(s.plan_ms);
    wallMs.push(Date.now() - t0);
    decisions.push(s.decisions.length);
  }
  console.log(`greedy CAM, authors 200 tasks / 20 UAVs, in the page: planning ${median(planMs).toFixed(2)} ms ` +
              `(median of ${repeats}, ${decisions[0]} decisions), request to plan on screen ${median(wallMs)} ms ` +
              `(polled every 100 ms)`);
  // The same mission flown in one call, outside the frames (nothing drawn meanwhile):
  // what the page's frames and slices add to the engine's own time.
  const oneCall = await page.evaluate(([spec, n]) => window.mrta.timePlan(spec, n), [cam, repeats]);
  console.log(`the same flown ${repeats} times in one call outside the frames: ${oneCall.toFixed(2)} ms (median)`);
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

  // 4. The longest frames while the same scenario is planned with each shipped network
  //    (the paper-context CAM and AM refuse 50 UAVs after encoding: their error is the
  //    plan), the classical policies and best-of-K, one after another.
  for (const spec of kPlanPolicies) {
    const r = await planFrames(page, spec);
    console.log(`planning it with ${spec}: ${r.planMs.toFixed(0)} ms of planning, ${r.wall} ms on the wall${r.error}; ` +
                `frames meanwhile: median ${r.frames.median_ms.toFixed(2)} ms, max ${r.frames.max_ms.toFixed(2)} ms ` +
                `(${r.frames.max_jobs_ms.toFixed(2)} ms of it in job slices) over ${r.frames.frames}; ` +
                `longest job slice ${r.frames.max_slice_ms.toFixed(2)} ms`);
  }
  await page.close();
}

// 5. The longest frames while every policy is compared (best-of-16 included), on flood
//    200 / 20 and 1000 / 50.
for (const scenario of ['flood:200:20:1234', 'flood:1000:50:1']) {
  const { page } = await openStudio(browser.context, server.url + `?generate=${scenario}&compare=1`);
  const t0 = Date.now();
  await page.evaluate(() => window.mrta.frameStats(true));
  await page.waitForFunction(() => !window.mrta.state().comparing, null, { timeout: 1800000, polling: 200 });
  const f = await page.evaluate(() => window.mrta.frameStats(true));
  console.log(`comparing every policy (and best-of-16) on ${scenario}: ${Date.now() - t0} ms on the wall; ` +
              `frames meanwhile: median ${f.median_ms.toFixed(2)} ms, p90 ${f.p90_ms.toFixed(2)} ms, max ${f.max_ms.toFixed(2)} ms ` +
              `(${f.max_jobs_ms.toFixed(2)} ms in job slices) over ${f.frames}; longest job slice ${f.max_slice_ms.toFixed(2)} ms`);
  await page.close();
}

// 5b. The longest frames while Improve plan searches with the pooled CAM: paper 100 tasks /
//     3 UAVs for 5 s, and flood 1000 / 50 for 10 s, from the moment it starts.
for (const [scenario, label, ms] of [['paper:100:3:2', 'paper 100 / 3', 5000], ['flood:1000:50:1', 'flood 1000 / 50', 10000]]) {
  const { page } = await openStudio(browser.context,
                                    server.url + `?generate=${scenario}&policy=cam:/assets/policies/cam-pooled.bin&improve=1`);
  await page.waitForFunction(() => { const st = window.mrta.state(); return st.improve && st.improve.running; },
                             null, { timeout: 120000, polling: 200 });
  await page.evaluate(() => window.mrta.frameStats(true));
  await page.waitForTimeout(ms);
  const f = await page.evaluate(() => window.mrta.frameStats(true));
  const st = await page.evaluate(() => window.mrta.state());
  console.log(`Improve plan on ${label} (pooled CAM), ${ms / 1000} s: ${st.improve.rollouts} rollouts, cost ` +
              `${st.improve.start_cost.toFixed(4)} -> ${st.cost.toFixed(4)}; frames meanwhile: median ${f.median_ms.toFixed(2)} ms, ` +
              `p90 ${f.p90_ms.toFixed(2)} ms, max ${f.max_ms.toFixed(2)} ms (${f.max_jobs_ms.toFixed(2)} ms in job slices) ` +
              `over ${f.frames}; longest job slice ${f.max_slice_ms.toFixed(2)} ms`);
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
