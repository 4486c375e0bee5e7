// The page around the studio (mrta-studio.js, Emscripten): loads the shipped policies and
// the font into the in-memory file system before main() runs, passes the URL's query as
// options, hands files (picked or dropped) and the share-link fragment to the studio
// through its exported mrta_* functions, downloads saved scenarios, and offers
// window.mrta for scripts and tests:
//   mrta.state()          what is on screen (scenario, tasks, robots, policy, time,
//                         completed, cost, distance, decisions [[robot, node], ...])
//   mrta.view()           what the last frame drew where (markers at screen positions)
//   mrta.setPolicy(spec)  choose a policy ("slack", "cam:/assets/policies/cam.bin")
//   mrta.openFile(name, bytes)  as if the file were dropped on the page
//   mrta.frameStats(reset)      the main thread's time per frame, measured in the frame
//   mrta.timePlan(spec, n)      a benchmark probe: the median ms of n plans flown in one call, outside the frames
//   mrta.openLink()       opens location.hash ("" or the bad link's message)
//   mrta.shareLink()      {link, summary}: a share link to what is on screen
//   mrta.timings          ms from navigation to the first frame and to the first plan
//   mrta.ready            a promise, resolved when the studio runs
'use strict';

(function () {
  const $ = (id) => document.getElementById(id);
  const canvas = $('canvas');
  let started = false;
  let resolveReady;
  const ready = new Promise((resolve) => { resolveReady = resolve; });

  function note(text, isError) {
    const n = $('note');
    n.textContent = text;
    n.title = text;
    n.className = isError ? 'error' : '';
  }

  function fatal(text) {
    console.warn('mrta-studio: ' + text);
    $('cover').classList.remove('hidden');
    $('status').className = 'error';
    $('status').textContent = 'MRTA Studio cannot run here: ' + text;
  }

  /// Options for main(): the URL's query, "name=value" each, and the page's own address
  /// (what share links link to).
  function argumentsFromQuery() {
    const args = [];
    for (const [k, v] of new URLSearchParams(location.search)) args.push(k + '=' + v);
    args.push('share-base=' + location.origin + location.pathname + location.search);
    return args;
  }

  /// Fetches the font and the policies into the file system (same origin, the files the
  /// site's policies/policies.json lists). An exported demo's manifest also names its
  /// scenario file and policy (mrta export-web): the studio opens on that mission.
  async function loadAssets() {
    const FS = Module.FS;
    FS.mkdirTree('/assets/policies');
    FS.mkdirTree('/fonts');
    FS.mkdirTree('/uploads');
    const get = async (url) => {
      const r = await fetch(url);
      if (!r.ok) throw new Error(url + ': HTTP ' + r.status);
      return new Uint8Array(await r.arrayBuffer());
    };
    const manifest = await (await fetch('policies/policies.json')).json();
    const names = Array.isArray(manifest) ? manifest : manifest.policies;
    const files = [['fonts/DejaVuSans.ttf', '/fonts/DejaVuSans.ttf']];
    const plain = (n) => typeof n === 'string' && /^[\w.-]+$/.test(n);  // a file beside the page, nothing else
    for (const n of names.filter(plain)) files.push(['policies/' + n, '/assets/policies/' + n]);
    const demo = manifest.demo;
    if (demo && plain(demo.scenario)) {
      FS.mkdirTree('/demo');
      files.push([demo.scenario, '/demo/' + demo.scenario]);
      const given = new Set(Module.arguments.map((a) => a.split('=')[0]));
      const add = (k, v) => { if (!given.has(k)) Module.arguments.push(k + '=' + v); };
      add('scenario', '/demo/' + demo.scenario);
      add('index', String(demo.index | 0));
      if (typeof demo.policy === 'string') add('policy', demo.policy);
    }
    await Promise.all(files.map(async ([url, path]) => {
      try {
        FS.writeFile(path, await get(url));
      } catch (e) {
        console.warn('mrta-studio: ' + e.message + ' (the studio goes on without it)');
      }
    }));
  }

  let uploads = 0;
  /// Writes a file into the file system under a fresh folder; returns its path.
  function writeUpload(name, bytes) {
    const dir = '/uploads/' + (++uploads);
    Module.FS.mkdirTree(dir);
    const path = dir + '/' + name.replace(/[\/\\]/g, '_');
    Module.FS.writeFile(path, bytes);
    return path;
  }

  function openFile(name, bytes) {
    const path = writeUpload(name, bytes);
    Module.ccall('mrta_open_file', null, ['string'], [path]);
    note('opened ' + name, false);
  }

  async function readFile(file) {
    return new Uint8Array(await file.arrayBuffer());
  }

  // The studio's file dialog (file_dialog_web.cpp) asks for the picker; the page's own
  // button opens anything.
  let pickerForStudio = false;
  function showPicker(accept, forStudio) {
    const picker = $('picker');
    picker.accept = accept || '';
    picker.value = '';
    pickerForStudio = forStudio;
    picker.click();
  }
  $('picker').addEventListener('change', async () => {
    const file = $('picker').files[0];
    if (!file) return;
    const bytes = await readFile(file);
    if (pickerForStudio) {
      Module.ccall('mrta_file_picked', null, ['string'], [writeUpload(file.name, bytes)]);
      note('opened ' + file.name, false);
    } else {
      openFile(file.name, bytes);
    }
  });
  $('open').addEventListener('click', () => showPicker('.json,.jsonl,.ndjson,.bin', false));

  // Dropping a file anywhere on the page.
  let dragDepth = 0;
  window.addEventListener('dragenter', (e) => { e.preventDefault(); dragDepth++; $('drop').classList.add('shown'); });
  window.addEventListener('dragleave', () => { if (--dragDepth <= 0) { dragDepth = 0; $('drop').classList.remove('shown'); } });
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', async (e) => {
    e.preventDefault();
    dragDepth = 0;
    $('drop').classList.remove('shown');
    const file = e.dataTransfer && e.dataTransfer.files[0];
    if (!file || !started) return;
    openFile(file.name, await readFile(file));
  });

  // Share links (docs/share-links.md): the studio decodes location.hash (mrta_open_link)
  // and encodes what is on screen (mrta_share_link). A link is only data, decoded by the
  // studio: nothing in it makes the page fetch anything or run anything.
  function openLink() {
    if (!started || location.hash.length <= 1) return '';
    const problem = Module.ccall('mrta_open_link', 'string', ['string'], [location.hash]);
    if (problem) note(problem + ' (the scenario shown stays)', true);
    return problem;
  }
  window.addEventListener('hashchange', openLink);

  /// Puts `link` on the clipboard, or, where the browser refuses, into a text box to copy.
  async function copyLink(link) {
    try {
      await navigator.clipboard.writeText(link);
      note('share link copied (' + link.length + ' characters)', false);
    } catch (e) {
      $('linktext').value = link;
      $('linkbox').classList.add('shown');
      $('linktext').focus();
      $('linktext').select();
      note('copy the link from the box', false);
    }
  }
  $('linkclose').addEventListener('click', () => { $('linkbox').classList.remove('shown'); canvas.focus(); });
  $('share').addEventListener('click', () => {
    const made = JSON.parse(Module.ccall('mrta_share_link', 'string', [], []));
    if (!made.link) {
      note(made.summary, true);
      return;
    }
    copyLink(made.link);
  });

  // Saved scenarios (file_dialog_web.cpp's OfferSavedFile) become downloads.
  function download(path) {
    const bytes = Module.FS.readFile(path);
    const blob = new Blob([bytes], { type: 'application/json' });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = path.split('/').pop();
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  }

  const timings = { loaded: null, firstFrame: null, firstPlan: null };
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());  // right-drag pans

  window.Module = {
    canvas,
    arguments: argumentsFromQuery(),
    preRun: [() => {
      Module.addRunDependency('mrta-assets');
      loadAssets().then(() => Module.removeRunDependency('mrta-assets'),
                        (e) => fatal('cannot load its files: ' + e.message));
    }],
    print: (text) => console.log(text),
    printErr: (text) => console.warn(text),
    onAbort: (what) => fatal('it stopped (' + what + ')'),
    mrtaPage: {
      showPicker: (accept) => showPicker(accept, true),
      download,
      copyLink,
      fatal,
      started() {
        started = true;
        timings.loaded = performance.now();
        $('cover').classList.add('hidden');
        canvas.focus();
        openLink();
        resolveReady();
      },
      frameDrawn(planShown) {
        const now = performance.now();
        if (timings.firstFrame === null) timings.firstFrame = now;
        if (planShown && timings.firstPlan === null) timings.firstPlan = now;
      },
    },
  };

  window.mrta = {
    ready,
    timings,
    state: () => JSON.parse(Module.ccall('mrta_state', 'string', [], [])),
    view: () => JSON.parse(Module.ccall('mrta_view', 'string', [], [])),
    setPolicy: (spec) => Module.ccall('mrta_set_policy', null, ['string'], [spec]),
    openFile,
    openLink,
    shareLink: () => JSON.parse(Module.ccall('mrta_share_link', 'string', [], [])),
    frameStats: (reset) => JSON.parse(Module.ccall('mrta_frame_stats', 'string', ['number'], [reset ? 1 : 0])),
    timePlan: (spec, repeats) => Number(Module.ccall('mrta_time_plan', 'string', ['string', 'number'], [spec, repeats])),
  };

  window.addEventListener('error', (e) => { if (!started) fatal(e.message); });
  if (!window.WebAssembly) fatal('this browser has no WebAssembly');
})();
