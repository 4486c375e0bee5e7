#!/usr/bin/env bash
# The studio's frame-time benchmark: a flood scenario of 1000 victims and 50 UAVs flown by
# `slack` (or the policy given), playing at 5x with the training dashboard in front and a
# training run going on (a small CAM run in a temporary directory), under Xvfb. Prints the
# UI thread's CPU time per frame (median, p90, max) over 600 frames. Needs a build.
#   bench-studio.sh [POLICY]   the above
#   bench-studio.sh scale      20,000 victims and 100 UAVs flown by EDF, playing at 5x, the
#                              map fitted (every task in view, the worst case): 300 frames
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ ${1:-} == scale ]]; then
  xvfb-run -a -s "-screen 0 1600x900x24" ./build/bin/mrta-studio --size 1600x900 --settings "$tmp" \
    --generate flood:20000:100:1 --policy edf --speed 5 --measure-frames 300
  exit 0
fi
policy=${1:-slack}
xvfb-run -a -s "-screen 0 1600x900x24" ./build/bin/mrta-studio --size 1600x900 --settings "$tmp" \
  --generate flood:1000:50:1 --policy "$policy" --speed 5 --panel training \
  --measure-frames 600 --measure-train --measure-out "$tmp/frames.json"
xvfb-run -a -s "-screen 0 1600x900x24" ./build/bin/mrta-studio --size 1600x900 --settings "$tmp" \
  --generate flood:1000:50:1 --policy "$policy" --speed 5 --measure-frames 600
