#!/usr/bin/env bash
# The fuzz suite's training runs: a tiny run killed with SIGKILL at random moments and
# resumed each time must end with the same weights as an uninterrupted one, its metrics
# whole and no temporary file left; a second trainer on a run (or recipe run) directory
# in use is refused, naming the holder's PID, and a killed holder frees the directory.
# Usage: abuse_train.sh path/to/mrta [kills]
set -uo pipefail
mrta=$1
kills=${2:-8}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/fuzz_lib.sh"
RANDOM=20261215  # the kill moments, reproducibly

cat > "$work/tiny.txt" <<'EOF'
model.embed=16
model.heads=2
model.robots=3
tasks_min=8
tasks_max=8
robots_min=3
robots_max=3
epochs=4
batch=4
instances_per_epoch=16
baseline_instances=8
validation_instances=8
threads=1
seed=7
EOF

# [SECTION] the uninterrupted run
t0=$(date +%s%N)
run_case "straight run" ok $mrta train --config "$work/tiny.txt" --out "$work/straight"
straight_ms=$(( ($(date +%s%N) - t0) / 1000000 ))

# [SECTION] killed at random moments, resumed until it ends on its own
dir="$work/killed"
killed=0
for attempt in $(seq 1 $((kills * 4))); do
  if [ -f "$dir/checkpoint.bin" ]; then args=(--resume "$dir"); else args=(--config "$work/tiny.txt" --out "$dir"); fi
  cases=$((cases + 1))
  $mrta train "${args[@]}" >"$work/out" 2>"$work/err" &
  pid=$!
  if [ $killed -lt "$kills" ]; then
    # Somewhere between the start (LibTorch loading) and a little past a whole run.
    sleep "$(awk -v r=$RANDOM -v ms="$straight_ms" 'BEGIN { printf "%.3f", (0.1 + 1.1 * r / 32767) * ms / 1000 }')"
    if kill -9 $pid 2>/dev/null; then killed=$((killed + 1)); fi
  fi
  wait $pid
  rc=$?
  if [ $rc -eq 0 ]; then accepted=$((accepted + 1)); grep -q "epochs done" "$work/err" && break; continue; fi
  if [ $rc -eq 137 ]; then clear=$((clear + 1)); continue; fi  # killed: as intended
  crashes=$((crashes + 1)); note "killed run, attempt $attempt: exit $rc: $(head -c 300 "$work/err")"
  break
done
grep -q "epochs done" "$work/err" || { wrong=$((wrong + 1)); note "the killed run never finished ($killed kills)"; }
for f in policy-best.bin policy-last.bin; do
  cmp -s "$work/straight/$f" "$dir/$f" || { lost=$((lost + 1)); note "after $killed kills, $f differs from the uninterrupted run's"; }
done
stale=$(find "$dir" -name '*.tmp[0-9]*' | wc -l)
[ "$stale" -eq 0 ] || { lost=$((lost + 1)); note "$stale temporary files left: $(find "$dir" -name '*.tmp[0-9]*')"; }
python3 - "$dir/metrics.jsonl" <<'PY' || { lost=$((lost + 1)); note "the killed run's metrics are not whole"; }
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
steps = [r["step"] for r in rows if r["type"] == "step"]
epochs = [r["epoch"] for r in rows if r["type"] == "epoch"]
assert steps == list(range(1, 17)), steps
assert epochs == [0, 1, 2, 3], epochs
PY
echo "killed the run $killed times"

# [SECTION] a second trainer on a run in use
long="$work/long.txt"
sed 's/^epochs=4$/epochs=400/' "$work/tiny.txt" > "$long"
$mrta train --config "$long" --out "$work/busy" >/dev/null 2>"$work/busy.err" &
holder=$!
for _ in $(seq 1 300); do [ -f "$work/busy/checkpoint.bin" ] && break; sleep 0.1; done
run_case "resume a run in use" error $mrta train --resume "$work/busy" --set learning_rate=1e-5
grep -q "in use by another trainer (PID $holder" "$work/err" || { wrong=$((wrong + 1)); note "the refusal does not name PID $holder: $(cat "$work/err")"; }
run_case "a new run in a directory in use" error $mrta train --config "$long" --out "$work/busy"
kill -9 $holder; wait $holder 2>/dev/null
run_case "resume once the holder is killed" ok $mrta train --resume "$work/busy" --set epochs=1
python3 - "$work/busy/metrics.jsonl" <<'PY' || { lost=$((lost + 1)); note "two trainers' metrics mixed"; }
import json, sys
steps = [json.loads(l)["step"] for l in open(sys.argv[1]) if '"type":"step"' in l]
assert steps == sorted(set(steps)), steps
PY

# Two new runs started at once in one directory: one trains, the other is refused (and
# exits: on a loaded machine that may take a while after its message, so wait for it).
$mrta train --config "$long" --out "$work/race" >/dev/null 2>"$work/race1.err" &
a=$!
$mrta train --config "$long" --out "$work/race" >/dev/null 2>"$work/race2.err" &
b=$!
for _ in $(seq 1 600); do
  alive=0
  for p in $a $b; do kill -0 $p 2>/dev/null && alive=$((alive + 1)); done
  [ $alive -lt 2 ] && break
  sleep 0.1
done
cases=$((cases + 1))
if [ $alive -eq 1 ] && cat "$work/race1.err" "$work/race2.err" | grep -q "in use by another trainer\|already holds a run"; then
  clear=$((clear + 1))
else
  wrong=$((wrong + 1)); note "two runs started at once: $alive still training: $(cat "$work/race1.err" "$work/race2.err")"
fi
kill -9 $a $b 2>/dev/null; wait 2>/dev/null

# [SECTION] a recipe run in use
cat > "$work/tiny.recipe" <<EOF
[common]
$(cat "$work/tiny.txt")
[stage only]
epochs=400
EOF
$mrta train --recipe "$work/tiny.recipe" --out "$work/recipe" >/dev/null 2>&1 &
holder=$!
for _ in $(seq 1 300); do [ -f "$work/recipe/only/checkpoint.bin" ] && break; sleep 0.1; done
run_case "resume a recipe run in use" error $mrta train --resume "$work/recipe"
grep -q "in use by another trainer (PID $holder" "$work/err" || { wrong=$((wrong + 1)); note "the recipe refusal does not name PID $holder: $(cat "$work/err")"; }
kill -9 $holder; wait $holder 2>/dev/null
run_case "resume the recipe once the holder is killed" ok $mrta train --resume "$work/recipe" --set epochs=1

report training
