#!/usr/bin/env bash
# `mrta share` end to end: a link for an edited scenario (quantized) and for a file of the
# authors' set (a generator reference), read back with --decode and flown by `mrta eval
# --trace`: the decoded scenario flies the decisions the link describes; errors are one
# line each.
# Usage: test_share.sh path/to/mrta path/to/source [path/to/shared]
set -uo pipefail
mrta=$1
src=$2
shared=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/harness.sh"
policies="$src/assets/policies"

# decisions FILE TRACE_LINE: the decisions of line TRACE_LINE (0-based) of a trace, as JSON
decisions() { python3 -c 'import json,sys; print(json.dumps(json.loads(open(sys.argv[1]).readlines()[int(sys.argv[2])])["decisions"]))' "$1" "$2"; }

expect_ok "help" $mrta share --help

# An edited scenario: quantized. The link read back is a scenario on the grid: sharing it
# again gives the same link, and eval flies the same decisions on both decoded files.
$mrta gen -g flood -n 40 -r 5 -c 3 -s 9 -o "$work/flood.jsonl" 2>/dev/null
python3 - "$work/flood.jsonl" "$work/edited.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
rows[1]["tasks"][3]["x"] = 0.123456789
open(sys.argv[2], "w").write("".join(json.dumps(r) + "\n" for r in rows))
PY
expect_ok "share edited" $mrta share --data "$work/edited.jsonl" --index 1 --policy slack --time 0.3 --view 0.5,0.4,2
link=$(cat "$work/out")
grep -q "quantized values" "$work/err" && ok || fail "share edited: not quantized: $(cat "$work/err")"
grep -q "the rounding changes none of the" "$work/err" && ok || fail "share edited: rounding report: $(cat "$work/err")"
case "$link" in index.html#v1.*) ok ;; *) fail "share edited: link is '$link'" ;; esac
expect_ok "decode edited" $mrta share --decode "$link" -o "$work/decoded.json"
grep -q "^policy: slack$" "$work/out" && grep -q "^time: 0.3" "$work/out" && grep -q "^view: centre 0.5[0-9]*, 0.4[0-9]* km, zoom 2$" "$work/out" \
  && ok || fail "decode edited: $(cat "$work/out")"
expect_ok "share decoded" $mrta share --data "$work/decoded.json" --policy slack --time 0.3 --view 0.5,0.4,2
[ "$(cat "$work/out")" = "$link" ] && ok || fail "encoding the decoded scenario gives another link"
grep -q "positions moved by at most 0 m, deadlines by at most 0 ms" "$work/err" && ok || fail "decoded scenario is not on the grid: $(cat "$work/err")"
expect_ok "decode again" $mrta share --decode "${link#index.html}" -o "$work/again.json"
cmp -s "$work/decoded.json" "$work/again.json" && ok || fail "decoding twice gives two scenarios"
expect_ok "eval decoded" $mrta eval -p slack -p edf --data "$work/decoded.json" --trace "$work/t-decoded.jsonl"
expect_ok "eval edited" $mrta eval -p slack -p edf --data "$work/edited.jsonl" --trace "$work/t-edited.jsonl"
# mrta share said the rounding changes none of slack's decisions: the file's scenario 1
# and the decoded one fly the same mission
[ "$(decisions "$work/t-decoded.jsonl" 0)" = "$(decisions "$work/t-edited.jsonl" 1)" ] && ok || fail "slack flies other decisions on the decoded scenario"
expect_ok "python check decoded" python3 "$here/../tools/check_traces.py" --data "$work/decoded.json" --trace "$work/t-decoded.jsonl"

# An unedited generated scenario: an exact generator reference, a few dozen characters.
expect_ok "share generated" $mrta share --data "$work/flood.jsonl" --index 2 --policy edf --base https://example.org/mrta/
link=$(cat "$work/out")
[ ${#link} -lt 100 ] && grep -q "a generator reference: exact" "$work/err" && ok || fail "share generated: $link $(cat "$work/err")"
expect_ok "decode generated" $mrta share --decode "$link" -o "$work/gen.jsonl"
[ "$(cat "$work/gen.jsonl")" = "$(sed -n 3p "$work/flood.jsonl")" ] && ok || fail "decoded generated scenario differs from the file's"

# Stochastic policies: the link keeps the seed; the mission flies stream (seed, 0).
expect_ok "share random" $mrta share --data "$work/edited.jsonl" --index 1 --policy random --seed 7
link=$(cat "$work/out")
expect_ok "decode random" $mrta share --decode "$link"
grep -q "^seed: 7$" "$work/out" && ok || fail "seed not kept: $(cat "$work/out")"

# Errors: one line naming the problem.
good=$($mrta share --data "$work/edited.jsonl" --index 1 --policy slack 2>/dev/null)
expect_error "truncated" "share link: truncated (" $mrta share --decode "${good:0:60}"
mid=$(( ${#good} / 2 )); c=${good:$mid:1}; [ "$c" = A ] && r=B || r=A
expect_error "corrupted" "share link: corrupted (checksum mismatch" $mrta share --decode "${good:0:$mid}$r${good:$((mid + 1))}"
expect_error "newer" "share link: made by a newer MRTA Studio (format v3; this one reads v1)" $mrta share --decode "index.html#v3.${good#index.html#v1.}"
expect_error "garbage" "share link: not an MRTA Studio share link" $mrta share --decode "https://example.org/page"
expect_error "empty" "share link: empty" $mrta share --decode ""
expect_error "own weights" "only the shipped networks" $mrta share --data "$work/edited.jsonl" --policy "cam:$work/mine.bin"
expect_error "bad view" "expected X,Y,ZOOM" $mrta share --data "$work/edited.jsonl" --policy slack --view 1,2
expect_error "bad index" "holds 3 scenarios" $mrta share --data "$work/edited.jsonl" --index 5 --policy slack
expect_error "nothing" "needs --data FILE" $mrta share
expect_error "base with #" "must not hold a '#'" $mrta share --data "$work/edited.jsonl" --policy slack --base "a#b"

# A file of the authors' set: a generator reference; decoded, it flies the decisions that
# `mrta eval --trace` flies on the file itself, for slack and for the shipped CAM-pooled.
if [ -n "$shared" ] && [ -f "$shared/data/authors/tasks200.jsonl" ]; then
  authors="$shared/data/authors/tasks200.jsonl"
  head -6 "$authors" > "$work/authors6.jsonl"
  for p in slack "cam:$policies/cam-pooled.bin"; do
    expect_ok "share authors $p" $mrta share --data "$authors" --index 5 --policy "$p"
    link=$(cat "$work/out")
    grep -q "authors-200-005, 200 tasks, [0-9]* characters; a generator reference: exact" "$work/err" && ok || fail "share authors: $(cat "$work/err")"
    expect_ok "decode authors $p" $mrta share --decode "$link" -o "$work/a5.json" --policies "$policies"
    spec=$(sed -n 's/^policy: //p' "$work/out")
    expect_ok "eval decoded authors $p" $mrta eval -p "$spec" --data "$work/a5.json" --trace "$work/t-a5.jsonl"
    expect_ok "eval authors $p" $mrta eval -p "$p" --data "$work/authors6.jsonl" --trace "$work/t-a6.jsonl"
    [ "$(decisions "$work/t-a5.jsonl" 0)" = "$(decisions "$work/t-a6.jsonl" 5)" ] && ok || fail "authors $p: the decoded link flies other decisions"
  done
else
  echo "skipped the authors' set: ../shared absent"
fi

finish
