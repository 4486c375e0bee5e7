#!/usr/bin/env bash
# End-to-end test of the mrta command line: gen, eval (every policy, both rule sets,
# --robots, --trace), replay (exact, and a tampered trace), errors on bad input.
# Cross-checks every trace with the independent Python implementation of the rules.
# Usage: test_cli.sh path/to/mrta [path/to/shared]
set -uo pipefail
mrta=$1
shared=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/harness.sh"
policies=(random feas-rnd edf nearest slack)
pargs=(); for p in "${policies[@]}"; do pargs+=(--policy "$p"); done

# --help on every subcommand
for sub in gen eval replay bench "bench sim"; do expect_ok "help $sub" $mrta $sub --help; done

# gen: every generator, determinism
for g in paper authors flood; do
  expect_ok "gen $g" $mrta gen --generator $g --tasks 60 --robots 6 --count 5 --seed 3 -o "$work/$g.jsonl"
  [ "$(wc -l < "$work/$g.jsonl")" -eq 5 ] && ok || fail "gen $g: expected 5 lines"
done
$mrta gen -g paper -n 60 -r 6 -c 5 -s 3 -o "$work/again.jsonl" 2>/dev/null
cmp -s "$work/paper.jsonl" "$work/again.jsonl" && ok || fail "gen is not deterministic"
expect_ok "gen one json" $mrta gen -g flood -n 30 -c 1 -o "$work/one.json"

# eval + replay, both rule sets, with and without --robots; Python cross-check
for rules in paper authors-code; do
  for g in paper flood; do
    expect_ok "eval $g $rules" $mrta eval "${pargs[@]}" --data "$work/$g.jsonl" --rules $rules --robots 4 --trace "$work/t-$g-$rules.jsonl"
    [ "$(grep -c '^| ' "$work/out")" -eq 6 ] && ok || fail "eval $g $rules: expected a header and 5 rows: $(cat "$work/out")"
    expect_ok "replay $g $rules" $mrta replay --data "$work/$g.jsonl" --trace "$work/t-$g-$rules.jsonl"
    grep -q "25 exact, 0 with errors" "$work/out" && ok || fail "replay $g $rules: $(cat "$work/out")"
    expect_ok "python check $g $rules" python3 "$here/../tools/check_traces.py" --data "$work/$g.jsonl" --trace "$work/t-$g-$rules.jsonl"
  done
done

# a tampered trace is caught: swap the first two decisions' nodes, change a cost
python3 - "$work/t-paper-paper.jsonl" "$work/bad.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
rows[0]["decisions"][0], rows[0]["decisions"][1] = rows[0]["decisions"][1], rows[0]["decisions"][0]
rows[1]["cost"] += 0.25
rows[2]["decisions"].pop()
open(sys.argv[2], "w").write("".join(json.dumps(r) + "\n" for r in rows))
PY
$mrta replay --data "$work/paper.jsonl" --trace "$work/bad.jsonl" >"$work/out" 2>&1
rc=$?
[ $rc -ne 0 ] && ok || fail "tampered trace: exit 0"
grep -q "scenario 1, random): outcome differs: cost" "$work/out" && ok || fail "tampered cost not reported: $(cat "$work/out")"
grep -q "3 with errors" "$work/out" && ok || fail "tampered trace: $(cat "$work/out")"

# eval --against: the reference's mean cost minus each policy's, the paired t statistic and
# the better/worse missions, recomputed here from the traces of both
expect_ok "eval against" $mrta eval -p edf -p slack --against nearest --data "$work/paper.jsonl" --robots 4 --trace "$work/t-vs.jsonl"
cp "$work/out" "$work/vs.txt"
expect_ok "eval reference" $mrta eval -p nearest --data "$work/paper.jsonl" --robots 4 --trace "$work/t-ref.jsonl"
expect_ok "against by hand" python3 - "$work/vs.txt" "$work/t-vs.jsonl" "$work/t-ref.jsonl" <<'PY'
import json, math, sys
rows = [l.split("|") for l in open(sys.argv[1]) if l.startswith("| ") and "policy" not in l]
ref = [json.loads(l)["cost"] for l in open(sys.argv[3])]
traces = [json.loads(l) for l in open(sys.argv[2])]
assert len(rows) == 2, rows
for row, name in zip(rows, ["edf", "slack"]):
    costs = [t["cost"] for t in traces if t["policy"] == name]
    d = [r - c for r, c in zip(ref, costs)]
    n = len(d); m = sum(d) / n
    t = m / math.sqrt(sum((x - m) ** 2 for x in d) / (n - 1) / n)
    better, worse = sum(c < r for r, c in zip(ref, costs)), sum(c > r for r, c in zip(ref, costs))
    got = [x.strip() for x in row]
    assert got[1] == name, got
    assert abs(float(got[9]) - m) < 1e-5, (got, m)
    assert abs(float(got[10]) - t) < 0.006, (got, t)
    assert got[11] == "%d/%d" % (better, worse), (got, better, worse)
    assert 0 <= float(got[12]) <= 1, got
    if worse == 0 and better > 0: assert float(got[12]) == 1, got
print("ok")
PY
printf '%s\n' "$(head -1 "$work/paper.jsonl")" > "$work/single.jsonl"
expect_error "against one scenario" "a paired comparison needs at least 2" $mrta eval -p edf --against slack --data "$work/single.jsonl"

# Test-time search over slack (docs/search.md): K rollouts are deterministic and never
# worse than slack; --budget gives a row per budget, a policy that is no search one row.
expect_ok "eval search" $mrta eval -p slack -p slack,search=12 --data "$work/paper.jsonl" --robots 2 -j 2
python3 - "$work/out" <<'PY' && ok || fail "search worse than slack: $(cat "$work/out")"
import sys
rows = [l.split("|") for l in open(sys.argv[1]) if l.startswith("| ") and "policy" not in l]
assert [r[1].strip() for r in rows] == ["slack", "slack,search=12"], rows
assert float(rows[1][2]) <= float(rows[0][2]) and float(rows[1][4]) >= float(rows[0][4]), rows
PY
cp "$work/out" "$work/search1.txt"
expect_ok "eval search, 1 thread" $mrta eval -p slack -p slack,search=12 --data "$work/paper.jsonl" --robots 2 -j 1
[ "$(grep 'search=12' "$work/out" | cut -d'|' -f2-6)" = "$(grep 'search=12' "$work/search1.txt" | cut -d'|' -f2-6)" ] \
  && ok || fail "search=12 differs between -j 1 and -j 2"
expect_ok "eval --budget" $mrta eval --budget 0.002,0.004 -p slack,search=1s -p edf --data "$work/paper.jsonl" --robots 2
[ "$(grep -c '^| slack,search=1s |' "$work/out")" -eq 2 ] && [ "$(grep -c '^| edf ' "$work/out")" -eq 1 ] \
  && ok || fail "eval --budget: expected 2 search rows and 1 edf row: $(cat "$work/out")"
expect_error "budgets descending" "ascending" $mrta eval --budget 0.3,0.1 -p slack,search=1s --data "$work/paper.jsonl"
expect_error "budget with trace" "no --against or --trace" $mrta eval --budget 0.1 -p slack,search=1s --data "$work/paper.jsonl" --trace "$work/x.jsonl"
expect_error "search over edf" "only slack can guide a search" $mrta eval -p edf,search=4 --data "$work/paper.jsonl"

# The search on dynamic missions re-plans at each release or loss on the known tasks only:
# its traces replay exactly and pass the independent checker; the same on 1 and 2 threads;
# a budget sweep (one search of the whole mission) refuses them.
expect_ok "gen dynamic" $mrta gen -g flood --tasks 40 --robots 4 --known 0.5 --losses 1 --count 4 -s 5 -o "$work/dyn.jsonl"
for p in slack,search=8 "cam:$here/../../assets/policies/cam-pooled.bin,search=6"; do
  expect_ok "eval dynamic $p" $mrta eval -p "$p" --data "$work/dyn.jsonl" -j 2 --trace "$work/t-dyn.jsonl"
  cp "$work/out" "$work/dyn2.txt"
  expect_ok "replay dynamic $p" $mrta replay --data "$work/dyn.jsonl" --trace "$work/t-dyn.jsonl"
  grep -q "4 exact, 0 with errors" "$work/out" && ok || fail "replay dynamic $p: $(cat "$work/out")"
  expect_ok "python check dynamic $p" python3 "$here/../tools/check_traces.py" --data "$work/dyn.jsonl" --trace "$work/t-dyn.jsonl"
  expect_ok "eval dynamic $p, 1 thread" $mrta eval -p "$p" --data "$work/dyn.jsonl" -j 1
  [ "$(grep 'search=' "$work/out" | cut -d'|' -f2-6)" = "$(grep 'search=' "$work/dyn2.txt" | cut -d'|' -f2-6)" ] \
    && ok || fail "$p on dynamic missions differs between -j 1 and -j 2"
done
expect_error "budget on dynamic" "static missions only" $mrta eval --budget 0.01 -p slack,search=1s --data "$work/dyn.jsonl"

# bad input: one-line errors, exit != 0
printf '{"area":[1,1],"depot":[0.5,0.5],"fleet":{"robots":2,"range":4,"capacity":10,"speed":0},"tasks":[{"x":0.1,"y":0.1,"deadline":0.5}]}\n' > "$work/bad.jsonl"
expect_error "bad speed" "bad.jsonl:1: fleet.speed: must be > 0" $mrta eval -p edf --data "$work/bad.jsonl"
expect_error "unknown policy" "unknown policy 'nope'" $mrta eval -p nope --data "$work/paper.jsonl"
expect_error "bad rules" "paper or authors-code" $mrta eval -p edf --data "$work/paper.jsonl" --rules other
expect_error "missing file" "none.jsonl" $mrta eval -p edf --data "$work/none.jsonl"
expect_error "bad generator" "generator" $mrta gen -g nope -o "$work/x.jsonl"
expect_error "one json, many scenarios" "holds one scenario" $mrta gen -c 2 -o "$work/two.json"
expect_error "no subcommand" "subcommand" $mrta
expect_error "huge fleet in a trace" "robots: must be in 1..100000" $mrta replay --data "$work/paper.jsonl" --trace <(printf '{"scenario":0,"robots":2000000000,"decisions":[],"completed":0,"distance":0,"cost":1}\n')

# Network policies: init, info, eval with every decoding mode, traces that replay.
expect_ok "init cam" $mrta init --model cam --context paper --robots 4 --seed 2 -o "$work/cam.bin"
expect_ok "init am pooled" $mrta init --model am --context pooled --seed 2 -o "$work/am.bin"
expect_ok "init cam pooled" $mrta init --model cam --context pooled --seed 3 -o "$work/cam-pooled.bin"
expect_ok "init cam pooled 2" $mrta init --model cam --context pooled --seed 4 -o "$work/cam-pooled2.bin"
expect_ok "mix" $mrta mix "$work/cam-pooled.bin" "$work/cam-pooled2.bin" -t 0.3 -o "$work/mixed.bin"
expect_ok "info mixed" $mrta info "$work/mixed.bin"
expect_ok "mix t=0" $mrta mix "$work/cam-pooled.bin" "$work/cam-pooled2.bin" -t 0 -o "$work/mixed0.bin"
cmp -s "$work/cam-pooled.bin" "$work/mixed0.bin" && ok || fail "mix -t 0 is not A"
expect_error "mix architectures" "cannot interpolate between architectures (context=paper vs context=pooled, robots=4 vs robots=0)" \
  $mrta mix "$work/cam.bin" "$work/cam-pooled.bin" -o "$work/bad.bin"
[ ! -e "$work/bad.bin" ] && ok || fail "a failed mix wrote its output"
expect_error "mix weight" "weight: must be in \[0, 1\], got '2'" $mrta mix "$work/cam.bin" "$work/cam.bin" -t 2 -o "$work/bad.bin"
# bench pass: a small AM, the three parts and their sum; only the paper context.
small_pass=(--set model.model=am --set model.robots=3 --set tasks_min=12 --set tasks_max=12 --set robots_min=3
            --set robots_max=3 --set batch=4 --set threads=1)
expect_ok "bench pass" $mrta bench pass "${small_pass[@]}" --decisions 7 --repeats 3
grep -q "am/paper, 4 missions of 12 tasks, 3 UAVs, 7 decisions each, 1 threads, median of 3" "$work/out" &&
  grep -q "| encoder forward | " "$work/out" && grep -q "| backward | " "$work/out" && grep -q "| pass | " "$work/out" &&
  ok || fail "bench pass: $(cat "$work/out")"
expect_error "bench pass pooled" "the paper context without dynamic features only" $mrta bench pass \
  --set model.context=pooled --set model.robots=0
expect_error "bench pass decisions" "decisions: must be in 1..10000, got '0'" $mrta bench pass --decisions 0
expect_ok "info" $mrta info "$work/cam.bin" --tensors
grep -q "context_size=147" "$work/out" && grep -q "| encoder |      17920 |" "$work/out" && ok || fail "info: $(cat "$work/out")"
expect_ok "eval networks" $mrta eval -p "cam:$work/cam.bin" -p "am:$work/am.bin,sample,t=1.5" -p "am:$work/am.bin,best=4" \
  --data "$work/paper.jsonl" --robots 4 --trace "$work/t-net.jsonl"
[ "$(grep -c '^| ' "$work/out")" -eq 4 ] && ok || fail "eval networks: $(cat "$work/out")"
expect_ok "replay networks" $mrta replay --data "$work/paper.jsonl" --trace "$work/t-net.jsonl"
grep -q "15 exact, 0 with errors" "$work/out" && ok || fail "replay networks: $(cat "$work/out")"
expect_ok "python check networks" python3 "$here/../tools/check_traces.py" --data "$work/paper.jsonl" --trace "$work/t-net.jsonl"
expect_ok "pooled flies any fleet" $mrta eval -p "am:$work/am.bin" --data "$work/flood.jsonl" --robots 9
expect_error "paper context, other fleet" "built for 4 robots" $mrta eval -p "cam:$work/cam.bin" --data "$work/paper.jsonl" --robots 5
expect_error "wrong kind" "holds a cam policy, not am" $mrta eval -p "am:$work/cam.bin" --data "$work/paper.jsonl" --robots 4
head -c 1000 "$work/cam.bin" > "$work/cut.bin"
expect_error "truncated weights" "cut.bin: truncated" $mrta info "$work/cut.bin"
expect_error "bad option" "unknown option 'fast'" $mrta eval -p "cam:$work/cam.bin,fast" --data "$work/paper.jsonl"

# Hostile input (docs/scenarios.md#files): numbers read strictly, generator options checked
# as scenario fields, outputs never onto inputs, special files as they are.
for value in nan 1e155 -1; do
  expect_error "gen --width $value" "--width: " $mrta gen -g flood --width $value -o "$work/never.jsonl"
done
expect_error "gen --range nan" "'nan' is not a finite number" $mrta gen --range nan -o "$work/never.jsonl"
expect_error "gen --speed -1" "--speed: must be > 0, got -1" $mrta gen --speed -1 -o "$work/never.jsonl"
[ ! -e "$work/never.jsonl" ] && ok || fail "a refused gen wrote its output"
expect_error "seed -1" "--seed: -1 is negative" $mrta eval -p random -d "$work/paper.jsonl" --seed -1
expect_error "seed 2^64" "--seed: 18446744073709551616 is out of range 0..18446744073709551615" \
  $mrta gen --seed 18446744073709551616 -o "$work/never.jsonl"
expect_error "seed 1e20" "--seed: 99999999999999999999 is out of range" $mrta gen --seed 99999999999999999999 -o "$work/never.jsonl"
expect_error "hex count" "--count: '0x10' is not a whole number" $mrta gen --count 0x10 -o "$work/never.jsonl"
expect_error "readable bounds" "--win-size: must be in 1..1000000, got '0'" $mrta eval -p edf --against slack -d "$work/paper.jsonl" --win-size 0
expect_error "empty trace" "--trace: an empty file name" $mrta eval -p edf -d "$work/paper.jsonl" --trace ""
cp "$work/paper.jsonl" "$work/input.jsonl"
ln -s input.jsonl "$work/input-link.jsonl"
before=$(sha256sum < "$work/input.jsonl")
expect_error "trace onto the dataset" "is the file of --data" $mrta eval -p edf -d "$work/input.jsonl" --trace "$work/input.jsonl"
expect_error "trace onto the dataset through a link" "is the file of --data" \
  $mrta eval -p edf -d "$work/input.jsonl" --trace "$work/input-link.jsonl"
expect_error "trace onto a policy" "is the file of --policy" $mrta eval -p "cam:$work/cam.bin" -d "$work/paper.jsonl" --robots 4 --trace "$work/cam.bin"
expect_error "mix onto A" "is the file of A" $mrta mix "$work/cam-pooled.bin" "$work/cam-pooled2.bin" -o "$work/cam-pooled.bin"
[ "$(sha256sum < "$work/input.jsonl")" = "$before" ] && ok || fail "the dataset was overwritten"
# Writing through a symlink writes its target; a file's mode is kept; - is standard output.
mkdir -p "$work/real"; echo old > "$work/real/t.jsonl"; chmod 640 "$work/real/t.jsonl"
ln -s real/t.jsonl "$work/t-link.jsonl"
expect_ok "trace through a symlink" $mrta eval -p edf -d "$work/paper.jsonl" --trace "$work/t-link.jsonl"
[ -L "$work/t-link.jsonl" ] && [ "$(stat -c %a "$work/real/t.jsonl")" = 640 ] && grep -q decisions "$work/real/t.jsonl" && ok ||
  fail "trace through a symlink: the link or the mode was lost"
expect_ok "gen to stdout" $mrta gen -g paper -n 5 -c 3 -o -
[ "$(grep -c '"tasks"' "$work/out")" -eq 3 ] && ok || fail "gen -o -: $(head -c 200 "$work/out")"
mkfifo "$work/w.fifo"
expect_error "weights from a FIFO" "not a regular file (a FIFO or pipe)" $mrta info "$work/w.fifo"
expect_error "trace into a FIFO without a reader" "a FIFO without a reader" $mrta eval -p edf -d "$work/paper.jsonl" --trace "$work/w.fifo"
[ -p "$work/w.fifo" ] && ok || fail "the FIFO was replaced"
# A network warns where the scenarios lie outside its training.
printf '{"area":[1,1],"depot":[0.5,0.5],"fleet":{"robots":5,"range":4,"capacity":10,"speed":1000},"tasks":[{"x":0.1,"y":0.2,"deadline":0.5},{"x":0.7,"y":0.4,"deadline":0.9}]}\n' > "$work/fast.json"
expect_ok "warns outside the training" $mrta eval -p "cam:$here/../../assets/policies/cam-pooled.bin" -d "$work/fast.json"
grep -q "warning: cam:.*outside its training: deadlines: .* trained on 0.1..1" "$work/err" && grep -q "tasks: 2, trained on 100..500" "$work/err" &&
  ok || fail "no training-range warning: $(cat "$work/err")"

# The authors' 200-task set (when ../shared is present): EDF at about 99.99 %, 97/100.
if [ -n "$shared" ] && [ -f "$shared/data/authors/tasks200.jsonl" ]; then
  expect_ok "eval authors 200" $mrta eval -p edf --data "$shared/data/authors/tasks200.jsonl" --trace "$work/a200.jsonl"
  grep -q "| edf  .*99.98.*97/100" "$work/out" && ok || fail "EDF on tasks200: $(cat "$work/out")"
  expect_ok "replay authors 200" $mrta replay --data "$shared/data/authors/tasks200.jsonl" --trace "$work/a200.jsonl"
  expect_ok "python check authors 200" python3 "$here/../tools/check_traces.py" --data "$shared/data/authors/tasks200.jsonl" --trace "$work/a200.jsonl"
else
  echo "skipped: ../shared/data/authors/tasks200.jsonl not present"
fi

finish
