#!/usr/bin/env bash
# The web studio's speed in headless Chromium (tests/web/bench_web.mjs): planning in the
# page against `mrta bench infer` natively, navigation to the first frame, the main
# thread's time per frame while 1,000 tasks play, the longest frames during long work,
# and the site's size. Builds first; a benchmark, not a test. Results: docs/web.md.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
echo "== native: mrta bench infer (CAM row: the greedy mission to compare with)"
./build/bin/mrta bench infer --wasm ""
echo "== the page, in headless Chromium"
node tests/web/bench_web.mjs build-web/site "${1:-9}" ./build/bin/mrta
