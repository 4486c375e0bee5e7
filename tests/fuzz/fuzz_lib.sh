# Shared by the fuzz suite's scripts (source it after `set -uo pipefail`): a temporary
# folder removed at exit, `run_case`, which runs one command under a time limit and sorts
# out what happened, `same_as_before`, which checks that files kept what they were, and
# `report`, the script's last command (prints the counts; fails on any crash, hang,
# lost data or wrong outcome).
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cases=0 accepted=0 clear=0 unclear=0 crashes=0 hangs=0 lost=0 wrong=0
started=$(date +%s.%N)
shown=0

# note WHAT: prints a failing case (the first 20).
note() { shown=$((shown + 1)); [ $shown -le 20 ] && echo "FAIL: $*"; }

# run_case LABEL EXPECT CMD...: EXPECT is ok (exit 0), error (a refusal: exit 1 or 2 and a
# one-line "error:" message on stderr, at most 4 lines with warnings) or any. A signal
# is a crash, the time limit (FUZZ_TIMEOUT, 30 s) a hang. stdout goes to $work/out,
# stderr to $work/err; $rc holds the exit status.
run_case() {
  local label=$1 expect=$2; shift 2
  cases=$((cases + 1))
  local t0=$SECONDS
  timeout -k 5 "${FUZZ_TIMEOUT:-30}" "$@" >"$work/out" 2>"$work/err"
  rc=$?
  [ $((SECONDS - t0)) -ge 5 ] && echo "slow: $label ($((SECONDS - t0)) s)"
  if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then hangs=$((hangs + 1)); note "$label: hang"; return; fi
  if [ $rc -gt 128 ]; then crashes=$((crashes + 1)); note "$label: crash (exit $rc): $(head -c 300 "$work/err")"; return; fi
  # mrta replay's exit 1 is its verdict on a trace with broken rules, not a failure.
  if [ $rc -eq 1 ] && grep -q "^replayed [0-9]* traces: " "$work/out"; then rc=0; fi
  if [ $rc -eq 0 ]; then
    accepted=$((accepted + 1))
    if [ "$expect" = error ]; then wrong=$((wrong + 1)); note "$label: accepted, must be refused"; fi
    return
  fi
  if grep -q "error:" "$work/err" && [ "$(grep -c "error:" "$work/err")" -eq 1 ] && [ "$(grep -c . "$work/err")" -le 4 ] &&
     ! grep -q "json.exception\|std::\|terminate" "$work/err"; then
    clear=$((clear + 1))
    if [ "$expect" = ok ]; then wrong=$((wrong + 1)); note "$label: refused, must be accepted: $(cat "$work/err")"; fi
  else
    unclear=$((unclear + 1)); note "$label: unclear error (exit $rc): $(head -c 300 "$work/err")"
  fi
}

# snapshot FILE...: type, mode, link target and checksum of each, one line per file.
snapshot() {
  local f
  for f in "$@"; do
    if [ -L "$f" ]; then echo "$f link $(readlink "$f")"
    elif [ -p "$f" ]; then echo "$f fifo $(stat -c %a "$f")"
    elif [ -c "$f" ]; then echo "$f chardev $(stat -c %a:%t:%T "$f")"
    elif [ -f "$f" ]; then echo "$f file $(stat -c %a "$f") $(sha256sum < "$f" | cut -c1-16)"
    elif [ -d "$f" ]; then echo "$f dir"
    else echo "$f none"; fi
  done
}

# same_as_before LABEL BEFORE FILE...: data lost unless snapshot FILE... equals BEFORE.
same_as_before() {
  local label=$1 before=$2; shift 2
  if [ "$(snapshot "$@")" != "$before" ]; then
    lost=$((lost + 1)); note "$label: data lost: was [$before], now [$(snapshot "$@")]"
  fi
}

# lost_if_not LABEL TEST...: data lost unless the test command succeeds.
lost_if_not() {
  local label=$1; shift
  if ! "$@"; then lost=$((lost + 1)); note "$label: data lost"; fi
}

report() {
  local name=$1
  local secs
  secs=$(awk -v a="$started" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  printf 'fuzz %s: cases %d, accepted %d, clear errors %d, unclear errors %d, crashes %d, hangs %d, data lost %d, wrong outcomes %d (%.1f s)\n' \
    "$name" $cases $accepted $clear $unclear $crashes $hangs $lost $wrong "$secs"
  [ $unclear -eq 0 ] && [ $crashes -eq 0 ] && [ $hangs -eq 0 ] && [ $lost -eq 0 ] && [ $wrong -eq 0 ]
}
