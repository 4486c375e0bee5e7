# Shared by the CLI test scripts (source it after `set -uo pipefail`): a temporary work
# folder removed at exit, pass/fail counters, the expect_* helpers, and `finish`, the
# script's last command (prints the counts; fails if any check failed).
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
passes=0
last_rc=0
ok() { passes=$((passes + 1)); }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
# expect_ok WHAT CMD...: exit 0; stdout in $work/out, stderr in $work/err
expect_ok() { local what=$1; shift; if "$@" >"$work/out" 2>"$work/err"; then ok; else fail "$what: exit $? $(cat "$work/err")"; fi; }
# expect_error WHAT PATTERN CMD...: exit != 0 (kept in $last_rc) and stderr matches PATTERN on one line
expect_error() {
  local what=$1 pattern=$2; shift 2
  "$@" >"$work/out" 2>"$work/err"
  last_rc=$?
  if [ $last_rc -eq 0 ]; then fail "$what: exit 0"; return; fi
  if grep -q -- "$pattern" "$work/err" && [ "$(grep -c . "$work/err")" -le 3 ]; then ok; else fail "$what: stderr was: $(cat "$work/err")"; fi
}
finish() {
  echo "$passes passed, $fails failed"
  [ $fails -eq 0 ]
}
