#!/usr/bin/env bash
# End-to-end test of `mrta report`: random-weight policies (mrta init), training logs
# from tiny real `mrta train` runs, a report on 3 scenarios; checks the Markdown's
# sections, that every figure it references is a real PNG, that a missing policy is named,
# that a regenerated report differs only in its Markdown, the manifest (provenance kept,
# the rest regenerated), and the errors (no such --policies folder, no policy in it,
# gnuplot missing, a manifest the files contradict).
# Usage: test_report.sh path/to/mrta. Exit 77 (skipped) without gnuplot or LibTorch.
set -uo pipefail
mrta=$1
here=$(cd "$(dirname "$0")" && pwd)
source "$here/harness.sh"
# expect_error1 WHAT PATTERN CMD...: expect_error, and the exit code is 1
expect_error1() { expect_error "$@"; [ "$last_rc" -eq 1 ] && ok || fail "$1: exit $last_rc, expected 1"; }

if ! command -v gnuplot >/dev/null; then echo "skipped: gnuplot is not installed"; exit 77; fi
if ! $mrta init --model cam --seed 1 -o "$work/probe.bin" 2>"$work/err"; then
  grep -q "without LibTorch" "$work/err" && { echo "skipped: mrta built without LibTorch"; exit 77; }
fi

# Policies: random weights; the pooled one flies any fleet size.
pol=$work/policies
mkdir -p "$pol"
expect_ok "init cam" $mrta init --model cam --context paper --robots 20 --seed 1 -o "$pol/cam.bin"
expect_ok "init am" $mrta init --model am --context paper --robots 20 --seed 2 -o "$pol/am.bin"
expect_ok "init cam-pooled" $mrta init --model cam --context pooled --seed 3 -o "$pol/cam-pooled.bin"
expect_ok "init am-pooled" $mrta init --model am --context pooled --seed 4 -o "$pol/am-pooled.bin"
# Training logs from two-epoch runs on tiny instances (about a second each).
tiny=(--set epochs=2 --set instances_per_epoch=20 --set batch=10 --set baseline_instances=10
      --set validation_instances=10 --set tasks_min=20 --set tasks_max=20)
expect_ok "train cam" $mrta train --out "$work/run-cam" "${tiny[@]}"
expect_ok "train am" $mrta train --out "$work/run-am" --set model.model=am "${tiny[@]}"
cp "$work/run-cam/metrics.jsonl" "$pol/cam.metrics.jsonl"
cp "$work/run-am/metrics.jsonl" "$pol/am.metrics.jsonl"

# check_report DIR: README.md has every section and each PNG it references is a real PNG.
check_report() {
  local dir=$1 md=$1/README.md
  [ -f "$md" ] && ok || { fail "$md not written"; return; }
  for heading in "^# MRTA Studio: results" "^## 1\. Learning curves" "^## 2\. Cost and completion at 200 tasks" \
                 "^## 3\. Against the number of tasks" "^## 4\. Harder settings" "^## 5\. Live missions" \
                 "^## 6\. Decision time" "^## 7\. Test-time search"; do
    grep -q "$heading" "$md" && ok || fail "$md: no heading matching '$heading'"
  done
  grep -q "^Produced by \`.*mrta report .*--scenarios 3" "$md" && ok || fail "$md: the command is not stated"
  local pngs
  pngs=$(grep -o '](\([^)]*\.png\))' "$md" | sed 's/^](//; s/)$//')
  [ -n "$pngs" ] && ok || fail "$md: references no figure"
  for png in $pngs; do
    local f=$dir/$png
    if [ ! -f "$f" ]; then fail "$png referenced but missing"; continue; fi
    [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] && ok || fail "$png: not a PNG"
    [ "$(stat -c %s "$f")" -gt 5000 ] && ok || fail "$png: only $(stat -c %s "$f") bytes"
  done
  [ -f "$dir/report.gp" ] && [ -f "$dir/results.csv" ] && ok || fail "$dir: report.gp or results.csv missing"
  # Results only: a wall time would change the file on every regeneration.
  local header=tasks,robots,policy,scenario,cost,completed,completion_pct,distance_km,decisions
  [ "$(head -1 "$dir/results.csv")" = "$header" ] && ok || fail "results.csv header: $(head -1 "$dir/results.csv")"
  # Live missions: 4 settings, each flown live and clairvoyant, the sets' rows in live.csv.
  [ "$(grep -c '^### 200 victims' "$md")" -eq 4 ] && ok || fail "$md: expected 4 live-mission tables"
  grep -qE '^\| CAM-pooled \| [^|]+%\) \| [^|]+%\) \| [+-][0-9.]+ \| [+-][0-9.]+ \(t = ' "$md" \
    && ok || fail "$md: no live row for CAM-pooled with clairvoyant cost and paired t"
  [ "$(head -1 "$dir/live.csv" | cut -d, -f1-5)" = "set,tasks,robots,known_pct,losses_per_mission" ] \
    && ok || fail "live.csv header: $(head -1 "$dir/live.csv")"
  grep -q '^clairvoyant,200,10,100,1,"slack",' "$dir/live.csv" && grep -q '^live,200,20,50,0,"edf",' "$dir/live.csv" \
    && ok || fail "live.csv lacks a clairvoyant or live row"
}

# A manifest with provenance written by hand (and a stale field): the report keeps the
# provenance, names a recipe's last stage where none is given, and regenerates the rest.
mkdir -p "$pol/recipes"
printf '[stage warm]\nepochs=1\n\n[stage main]\ninit=@warm\nepochs=1\n' > "$pol/recipes/cam.recipe"
cat > "$pol/MANIFEST.json" <<'EOF'
{"policies": [
  {"file": "cam.bin", "provenance": {"recipe": "recipes/cam.recipe", "stage": null, "epoch": 1, "note": "by hand"}},
  {"file": "am.bin", "sha256": "stale", "provenance": {"recipe": "recipes/am.recipe", "stage": "x", "epoch": 0, "note": ""}}]}
EOF

expect_ok "report" $mrta report --policies "$pol" --out "$work/report" --scenarios 3 --best 2 --search-scenarios 2 --budgets 0.002,0.005 --best-ks 1,2 --manifest "$pol/MANIFEST.json"
check_report "$work/report"
md=$work/report/README.md
[ "$(grep -o '!\[[^]]*\]([^)]*\.png)' "$md" | wc -l)" -eq 4 ] && ok || fail "expected 4 figures: $(grep png "$md")"
grep -q "| CAM-pooled best-of-2 |" "$md" && ok || fail "no best-of-K row: $(cat "$md")"
grep -q "| CAM-pooled best-of-2, t=0.5 |" "$md" && ok || fail "no best-of-K row at t=0.5: $(cat "$md")"
grep -q "| CAM-pooled search | 0.005 s |" "$md" && grep -q "| CAM-pooled best-of-2, t=0.5 | - |" "$md" \
  && [ "$(grep -vc '^#' "$work/report/budget.dat" | tr -d ' ')" -ge 5 ] && ok || fail "no search section: $(cat "$md")"
grep -q "| CAM, timely actions |" "$md" && ok || fail "no timely-actions ablation row: $(cat "$md")"
grep -qE '^\| AM \| [^|]+ \| n/a \| n/a \| [^|]+ \|$' "$md" && ok || fail "AM (paper context, 20 UAVs) should be n/a with 10 and 5 UAVs"
row=$(sed -n '/^## 4\./,/^## 5\./p' "$md" | grep -E '^\| AM-pooled \|.*%\)')
[ -n "$row" ] && ! grep -q "n/a" <<<"$row" && [ "$(tr -cd '%' <<<"$row" | wc -c)" -eq 4 ] \
  && ok || fail "AM-pooled should fly every harder setting: $row"
grep -q '\*\*' "$md" && ok || fail "no best setting marked"
# 2 epochs per log in the learning curves' data.
[ "$(grep -vc '^#' "$work/report/learning_cam.dat")" -eq 2 ] && ok || fail "learning_cam.dat: $(cat "$work/report/learning_cam.dat")"

# The manifest against the files, the logs and results.csv.
if python3 - "$pol" "$work/report/results.csv" >"$work/manifest.out" 2>&1 <<'EOF'
import csv, hashlib, json, sys
pol, results = sys.argv[1], sys.argv[2]
m = json.load(open(pol + "/MANIFEST.json"))
entries = {e["file"]: e for e in m["policies"]}
assert [e["file"] for e in m["policies"]] == ["cam.bin", "am.bin", "cam-pooled.bin", "am-pooled.bin", "cam-live.bin"], entries.keys()
assert entries["cam-live.bin"].get("missing") is True and "sha256" not in entries["cam-live.bin"], entries["cam-live.bin"]
for name, e in entries.items():
    if e.get("missing"): continue
    assert e["sha256"] == hashlib.sha256(open(pol + "/" + name, "rb").read()).hexdigest(), name
assert entries["cam.bin"]["provenance"] == {"recipe": "recipes/cam.recipe", "stage": "main", "epoch": 1, "note": "by hand"}
assert entries["am.bin"]["provenance"]["stage"] == "x"  # no recipe to check it against: kept
assert entries["cam-pooled.bin"]["provenance"] == {"recipe": "recipes/cam-pooled.recipe", "stage": None, "epoch": None, "note": ""}
assert entries["cam-pooled.bin"]["validation"] is None
log = [json.loads(l) for l in open(pol + "/cam.metrics.jsonl")]
epoch1 = [l for l in log if l["type"] == "epoch" and l["epoch"] == 1][-1]
v = entries["cam.bin"]["validation"]
assert (v["epoch"], v["cost"], v["completion_pct"]) == (1, epoch1["validation_cost"], epoch1["validation_completion"]), v
rows = [r for r in csv.DictReader(open(results)) if r["policy"] == "CAM" and r["tasks"] == "200" and r["robots"] == "20"]
r = [r for r in entries["cam.bin"]["results"] if (r["tasks"], r["robots"]) == (200, 20)][0]
assert r["missions"] == len(rows) == 3, r
assert abs(r["mean_cost"] - sum(float(x["cost"]) for x in rows) / 3) < 1e-6, r
assert [r for r in entries["am.bin"]["results"] if r["robots"] == 5][0]["not_flown"].startswith("paper context")
assert all("mean_cost" in r for r in entries["am-pooled.bin"]["results"]) and len(entries["am-pooled.bin"]["results"]) == 7
EOF
then ok; else fail "MANIFEST.json: $(cat "$work/manifest.out")"; fi
cp "$pol/MANIFEST.json" "$work/manifest.first"

# Regenerated (on one thread): every data file is the same to the byte; only the Markdown,
# with its date and decision times, and budget.dat, with CPU times and a search stopped
# by the clock, may change.
expect_ok "report again, -j 1" $mrta report --policies "$pol" --out "$work/again" --scenarios 3 --best 2 --search-scenarios 2 --budgets 0.002,0.005 --best-ks 1,2 -j 1
changed=$(diff -rq --exclude=README.md --exclude='*.png' --exclude=budget.dat "$work/report" "$work/again" 2>&1)
[ -z "$changed" ] && ok || fail "a regenerated report changed: $changed"
# Without --manifest, a 3-scenario report leaves the policies' manifest alone.
grep -q "MANIFEST.json left as it is (--scenarios 3" "$work/err" && cmp -s "$pol/MANIFEST.json" "$work/manifest.first" \
  && ok || fail "the manifest was touched by a 3-scenario report: $(cat "$work/err")"

# Only cam-pooled.bin: the missing ones are named, the report still complete.
mkdir -p "$work/pooled-only"
cp "$pol/cam-pooled.bin" "$work/pooled-only/"
expect_ok "report, one policy" $mrta report --policies "$work/pooled-only" --out "$work/report2" --scenarios 3 --best 2 --search-scenarios 2 --budgets 0.002,0.005 --best-ks 1,2
check_report "$work/report2"
grep -q "Policy \`am.bin\` is missing" "$work/report2/README.md" && grep -q "Policy \`cam.bin\` is missing" "$work/report2/README.md" \
  && ok || fail "missing policies not named: $(head -20 "$work/report2/README.md")"
grep -q "no learning-curve figure" "$work/report2/README.md" && ok || fail "no log: the figure should be said absent"

# Errors: a short message, exit 1.
expect_error1 "no such policies dir" "--policies $work/nowhere: not a directory" \
  $mrta report --policies "$work/nowhere" --out "$work/r3" --scenarios 1
mkdir -p "$work/empty"
expect_error1 "no policy in the dir" "none of cam.bin, am.bin, cam-pooled.bin" \
  $mrta report --policies "$work/empty" --out "$work/r4" --scenarios 1
expect_error1 "gnuplot missing" "needs gnuplot" \
  env PATH=/nonexistent "$mrta" report --policies "$pol" --out "$work/r5" --scenarios 1
printf 'not a weight file' > "$work/empty/cam.bin"
expect_error1 "bad weight file" "cam.bin" $mrta report --policies "$work/empty" --out "$work/r6" --scenarios 1
expect_error "temperature 0" "--temperatures" $mrta report --policies "$pol" --out "$work/r7" --temperatures 1,0
# A manifest the files contradict: the report stops before flying anything.
sed 's/"stage": "main"/"stage": "nope"/' "$work/manifest.first" > "$work/bad-stage.json"
sed 's/"epoch": 1,/"epoch": 7,/' "$work/manifest.first" > "$work/bad-epoch.json"
expect_error1 "manifest: no such stage" "stage 'nope' is not one of" \
  $mrta report --policies "$pol" --out "$work/r8" --scenarios 1 --manifest "$work/bad-stage.json"
expect_error1 "manifest: no such epoch" "cam.bin: its epoch 7 is not in" \
  $mrta report --policies "$pol" --out "$work/r9" --scenarios 1 --manifest "$work/bad-epoch.json"

finish
