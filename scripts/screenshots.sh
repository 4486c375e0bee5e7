#!/usr/bin/env bash
# Regenerates the README's screenshots (docs/images/) under Xvfb with mrta-studio itself:
# the map with a mission in progress (--screenshot), the editor after a scripted box
# selection (real X input with xdotool), and the training dashboard while a short CAM
# run, trained first for a few epochs, goes on (--resume-run, live charts). Needs a build.
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/images
mkdir -p "$out"
studio=./build/bin/mrta-studio
tmp=$(mktemp -d)
trap 'kill "${xvfb:-0}" 2>/dev/null || true; rm -rf "$tmp"' EXIT

# 1. The map, a mission in progress.
xvfb-run -a -s "-screen 0 1600x900x24" "$studio" --size 1600x900 --settings "$tmp/a" --time 0.22 \
  --screenshot "$out/studio-mission.png"

# 2. The editor: a shift-drag selects a box of tasks, then the capture.
Xvfb :93 -screen 0 1600x900x24 -nolisten tcp &
xvfb=$!
sleep 1
export DISPLAY=:93
"$studio" --size 1600x900 --settings "$tmp/b" --time 0.1 --panel editor &
app=$!
win=$(xdotool search --sync --name "MRTA Studio" | head -1)
sleep 2
xdotool windowfocus --sync "$win"
sleep 0.5
xdotool mousemove 560 330 keydown shift mousedown 1
for x in 600 640 680 720 760; do xdotool mousemove "$x" $((330 + (x - 560) / 2)); sleep 0.05; done
xdotool mouseup 1 keyup shift
sleep 0.5
xdotool mousemove 1200 880
sleep 1
import -window root "$out/studio-editor.png"
kill "$app"
wait "$app" 2>/dev/null || true
unset DISPLAY

# 3. The training dashboard: a short CAM run (100 tasks, 10 UAVs, four small epochs), then
# resumed in the studio and left to train for a while.
./build/bin/mrta train --out "$tmp/run" --set tasks_min=100 --set tasks_max=100 --set model.robots=10 \
  --set robots_min=10 --set robots_max=10 --set epochs=12 --set instances_per_epoch=1000 \
  --set baseline_instances=200 --set validation_instances=200 > /dev/null &
trainer=$!
sleep 120
kill -INT "$trainer"
wait "$trainer" || true
xvfb-run -a -s "-screen 0 1600x900x24" "$studio" --size 1600x900 --settings "$tmp/c" \
  --resume-run "$tmp/run" --capture-delay 40 --screenshot "$out/studio-training.png"
rm -f "$out"/*.png.json
echo "screenshots: $(ls "$out")"
