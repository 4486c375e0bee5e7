#!/usr/bin/env bash
# Data-parallel training on this machine: the same short run on 1 and on 2 local ranks
# (mrta train --nproc), back to back, for each model; prints steps per second, their
# ratio, and the communication time per step (docs/benchmarks.md). Paper step settings
# (200 tasks, 20 UAVs, batch 100) on a shortened epoch.
#   usage: scripts/bench-distributed.sh [BUILD_DIR] [STEPS] [MODELS]   (default build, 6, "cam am")
set -euo pipefail
build=${1:-build}
steps=${2:-6}
models=${3:-cam am}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for model in $models; do
  for n in 1 2; do
    "$build/bin/mrta" train --nproc "$n" --out "$out/$model-$n" --set model.model="$model" --set epochs=1 \
      --set instances_per_epoch=$((100 * steps)) --set baseline_instances=100 --set validation_instances=100 \
      > /dev/null 2> "$out/$model-$n.log" || { cat "$out/$model-$n.log"; exit 1; }
  done
  python3 - "$out" "$model" <<'PY'
import json, sys
out, model = sys.argv[1], sys.argv[2]
def figures(n):
    steps = [json.loads(l) for l in open(f"{out}/{model}-{n}/metrics.jsonl") if '"type":"step"' in l][1:]  # the first warms up
    step_s = sum(100 / s["instances_per_s"] for s in steps) / len(steps)
    comm = sorted(s.get("communication_s") or 0 for s in steps)
    return step_s, sum(comm) / len(comm), comm[0]
(s1, _, _), (s2, c2, least) = figures(1), figures(2)
# communication_s counts a rank's time inside collectives, waiting for a slower rank
# included; its smallest value over the steps is closest to the wire's own cost.
print(f"{model}: 1 rank {1/s1:.3f} steps/s, 2 ranks {1/s2:.3f} steps/s, ratio {s1/s2:.2f}; "
      f"rank 0 in collectives {1000*c2:.1f} ms per step on average ({100*c2/s2:.1f} % of a step), "
      f"least {1000*least:.1f} ms ({100*least/s2:.2f} %)")
PY
done
