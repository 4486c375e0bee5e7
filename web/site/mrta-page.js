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

  /// Options for main(): the URL's query, "name=value" each.
  function argumentsFromQuery() {
    const args = [];
    for (const [k, v] of new URLSearchParams(location.search)) args.push(k + '=' + v);
    return args;
  }

  /// Fetches the font and the shipped policies into the file system (same origin).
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
    const names = await (await fetch('policies/policies.json')).json();
    const files = [['fonts/DejaVuSans.ttf', '/fonts/DejaVuSans.ttf']];
    for (const n of names) files.push(['policies/' + n, '/assets/policies/' + n]);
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

  // Share links: the studio decodes location.hash (mrta_open_link) and encodes what is on
  // screen (mrta_share_link; "" while share links are not in this build).
  function openLink() {
    if (started && location.hash.length > 1) Module.ccall('mrta_open_link', null, ['string'], [location.hash]);
  }
  window.addEventListener('hashchange', openLink);
  $('share').addEventListener('click', async () => {
    const fragment = Module.ccall('mrta_share_link', 'string', [], []);
    if (!fragment) {
      note('share links: not in this build yet', true);
      return;
    }
    const link = location.origin + location.pathname + location.search + '#' + fragment;
    try {
      await navigator.clipboard.writeText(link);
      note('link copied', false);
    } catch (e) {
      note(link, false);
    }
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
    shareLink: () => Module.ccall('mrta_share_link', 'string', [], []),
    frameStats: (reset) => JSON.parse(Module.ccall('mrta_frame_stats', 'string', ['number'], [reset ? 1 : 0])),
  };

  window.addEventListener('error', (e) => { if (!started) fatal(e.message); });
  if (!window.WebAssembly) fatal('this browser has no WebAssembly');
})();
