// What the browser tests and the speed measurement share: a static file server on
// 127.0.0.1, Debian's Chromium through playwright-core (spec/toolchain.md's flags, a
// fresh profile), a page of the web studio that records console errors, waiting for the
// studio's state, and reading a screenshot's pixels.
import { execFileSync } from 'node:child_process';
import { createServer } from 'node:http';
import { mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { extname, join, normalize } from 'node:path';
import { inflateSync } from 'node:zlib';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);

/// Exit code that CTest counts as skipped (SKIP_RETURN_CODE 77).
export const kSkip = 77;

const kTypes = {
  '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm',
  '.json': 'application/json', '.bin': 'application/octet-stream', '.ttf': 'font/ttf',
};

/// Serves `root` on 127.0.0.1 at a free port; resolves to { url, close }.
export function serve(root) {
  const server = createServer((req, res) => {
    const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname)).replace(/^(\.\.[/\\])+/, '');
    let file = join(root, path);
    try {
      if (statSync(file).isDirectory()) file = join(file, 'index.html');
      const body = readFileSync(file);
      res.writeHead(200, { 'Content-Type': kTypes[extname(file)] || 'application/octet-stream', 'Cache-Control': 'no-store' });
      res.end(body);
    } catch {
      res.writeHead(404);
      res.end('not found');
    }
  });
  return new Promise((resolve) => {
    server.listen(0, '127.0.0.1', () => {
      resolve({ url: `http://127.0.0.1:${server.address().port}/`, close: () => server.close() });
    });
  });
}

/// Launches Debian's Chromium headless with a fresh profile; exits with kSkip if it
/// cannot start (no chromium, no playwright-core).
export async function launch() {
  let chromium;
  try {
    ({ chromium } = require('playwright-core'));
  } catch (e) {
    console.log(`skip: playwright-core is not installed (npm ci in tests/web): ${e.message}`);
    process.exit(kSkip);
  }
  const profile = mkdtempSync(join(tmpdir(), 'mrta-chromium-'));
  try {
    const context = await chromium.launchPersistentContext(profile, {
      executablePath: process.env.MRTA_CHROMIUM || '/usr/bin/chromium',
      headless: true,
      viewport: { width: 1600, height: 900 },
      acceptDownloads: true,
      args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
             '--disable-component-update', '--disable-sync', '--no-first-run',
             // More flags for experiments (e.g. --js-flags=--no-liftoff), space-separated.
             ...(process.env.MRTA_CHROMIUM_ARGS || '').split(' ').filter(Boolean)],
    });
    const close = async () => {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    };
    return { context, close };
  } catch (e) {
    rmSync(profile, { recursive: true, force: true });
    console.log(`skip: Chromium cannot start here: ${e.message.split('\n')[0]}`);
    process.exit(kSkip);
  }
}

/// Opens the studio at `url` in a new page; `errors` collects console errors and
/// uncaught exceptions. Resolves once window.mrta is running.
export async function openStudio(context, url, { timeoutMs = 60000 } = {}) {
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.mrta && document.getElementById('cover').classList.contains('hidden'),
                             null, { timeout: timeoutMs });
  return { page, errors };
}

/// Waits until the page shows a finished plan of its current request (and `also(state)`).
export async function waitForPlan(page, also = null, timeoutMs = 120000) {
  const t0 = Date.now();
  for (;;) {
    const s = await page.evaluate(() => window.mrta.state());
    if (s.plan_current && !s.planning && (!also || also(s))) return s;
    if (Date.now() - t0 > timeoutMs) throw new Error(`no plan within ${timeoutMs} ms: ${JSON.stringify(s).slice(0, 300)}`);
    await page.waitForTimeout(100);
  }
}

/// Waits until the studio has begun `n` more frames.
export async function waitFrames(page, n = 2) {
  const start = (await page.evaluate(() => window.mrta.state())).frame;
  await page.waitForFunction((f) => window.mrta.state().frame >= f, start + n, { polling: 20, timeout: 30000 });
}

/// Presses `keys` ("Control+s", "a") and holds them for two of the studio's frames:
/// Dear ImGui 1.86 reads the keys' state once per frame, so a press and release between
/// two frames (a script's, or any on a slow machine) would go unseen.
export async function pressKeys(page, keys) {
  const parts = keys.split('+');
  for (const k of parts) await page.keyboard.down(k);
  await waitFrames(page, 2);
  for (const k of parts.reverse()) await page.keyboard.up(k);
  await waitFrames(page, 1);
}

/// Decodes an 8-bit RGB or RGBA, non-interlaced PNG (Chromium's screenshots) into
/// { width, height, pixel(x, y) -> [r, g, b] }.
export function decodePng(buf) {
  let pos = 8, width = 0, height = 0, type = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos);
    const kind = buf.toString('ascii', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (kind === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('only 8-bit non-interlaced PNGs');
      type = data[9];
    } else if (kind === 'IDAT') {
      idat.push(data);
    }
    pos += 12 + len;
  }
  const bpp = type === 6 ? 4 : type === 2 ? 3 : 0;
  if (!bpp) throw new Error(`PNG colour type ${type} not handled`);
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * bpp;
  const out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const f = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= bpp ? out[y * stride + x - bpp] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= bpp && y > 0 ? out[(y - 1) * stride + x - bpp] : 0;
      let v = line[x];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + x] = v & 255;
    }
  }
  return { width, height, pixel: (x, y) => [0, 1, 2].map((i) => out[y * stride + x * bpp + i]) };
}

/// Some pixel within `radius` of (x, y) is within `tol` of `rgb` in every channel.
export function nearColour(img, x, y, rgb, radius = 1, tol = 40) {
  for (let dy = -radius; dy <= radius; ++dy) {
    for (let dx = -radius; dx <= radius; ++dx) {
      const px = Math.round(x) + dx, py = Math.round(y) + dy;
      if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
      const p = img.pixel(px, py);
      if (p.every((v, i) => Math.abs(v - rgb[i]) <= tol)) return true;
    }
  }
  return false;
}

/// Writes `file`: a flood scenario of 200 tasks and 20 UAVs (`mrta gen`, `seed`) renamed
/// `name`, so that it is no longer a generator's and a share link carries its values.
export function writeEditedScenario(mrta, file, name, seed) {
  execFileSync(mrta, ['gen', '--generator', 'flood', '--tasks', '200', '--robots', '20', '--count', '1', '--seed',
                      String(seed), '--out', file], { stdio: 'pipe' });
  const scenario = JSON.parse(readFileSync(file, 'utf8'));
  scenario.name = name;
  writeFileSync(file, JSON.stringify(scenario));
}
