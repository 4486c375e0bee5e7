#!/usr/bin/env bash
# Evaluates every classical policy on a generated default set (paper distribution, 100
# scenarios, 200 tasks) flown by 20 and by 10 UAVs. Needs a build (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p build/data
data=build/data/paper-200.jsonl
./build/bin/mrta gen --generator paper --tasks 200 --robots 20 --count 100 --seed 1 -o "$data"
policies=(--policy random --policy feas-rnd --policy edf --policy nearest --policy slack)
./build/bin/mrta eval "${policies[@]}" --data "$data"
./build/bin/mrta eval "${policies[@]}" --data "$data" --robots 10
