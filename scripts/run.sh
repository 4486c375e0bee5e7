#!/usr/bin/env bash
# README command 1: set up, build, and open MRTA Studio on its default scenario (a flood
# scenario, 200 victims, 20 UAVs) with the shipped CAM policy, playing the mission.
# Without a display it renders the opening frame under Xvfb to build/studio.png instead.
# Extra arguments go to mrta-studio (see build/bin/mrta-studio --help).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh native  # the desktop studio needs no WebAssembly toolchain
if [[ -n "${DISPLAY:-}" ]]; then
  exec ./build/bin/mrta-studio "$@"
fi
echo "run: no display (DISPLAY is unset): rendering the studio's opening frame under Xvfb"
xvfb-run -a -s "-screen 0 1600x900x24" ./build/bin/mrta-studio --size 1600x900 --time 0.25 \
  --screenshot build/studio.png "$@"
