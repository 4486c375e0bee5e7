#!/usr/bin/env bash
# Self-test of check_traces.py on the hand-computed fixtures in fixtures/ (see
# fixtures/README.md). Exits non-zero on any unexpected result.
set -u
here="$(cd "$(dirname "$0")" && pwd)"
fx="$here/fixtures"
check=(python3 "$here/check_traces.py" --data "$fx/scenarios.jsonl")
failures=0

# expect RC LAST_LINE_PATTERN -- ARGS...: runs the checker, checks exit code and output.
expect() {
    local rc="$1" pattern="$2"; shift 3
    out="$("${check[@]}" "$@" 2>&1)"; got=$?
    if [[ $got -ne $rc ]] || ! grep -qE -- "$pattern" <<<"$out"; then
        echo "UNEXPECTED: args [$*] -> rc $got (want $rc), want /$pattern/ in:"
        sed 's/^/    /' <<<"$out"
        failures=$((failures + 1))
    fi
}

# Hand-computed traces, both rule sets, must pass.
expect 0 '^9 passed, 0 failed$' -- --trace "$fx/good.jsonl"
# Fleet size: the 1-robot trace needs --robots 1 (the line has no "robots" field).
expect 0 '^1 passed, 0 failed$' -- --trace "$fx/robots1.jsonl" --robots 1
expect 1 'decisions\[1\]: robot 0 decided, robot 1 is due' -- --trace "$fx/robots1.jsonl"

# Every deliberately wrong trace must fail, for the intended reason.
expect 1 '^0 passed, 14 failed$' -- --trace "$fx/bad.jsonl"
reasons=(
    'decisions\[0\]: robot 1 decided, robot 0 is due'   # 1 wrong robot order (tie at t=0)
    'decisions\[2\]: node 3 infeasible.*load=0'         # 2 no payload left
    'decisions\[0\]: node 4 infeasible'                 # 3 task beyond the full range
    'decisions\[0\]: node 0 infeasible'                 # 4 idling at the depot
    'decisions\[1\]: node 2 infeasible'                 # 5 task already assigned
    'decisions\[2\]: node 2 infeasible.*range=1.125'    # 6 cannot reach task and home
    'decisions\[3\]: mission already ended'             # 7 expired task under paper rules
    'after all 2 decisions: mission not ended'          # 8 stops early (paper)
    'after all 3 decisions: mission not ended'          # 9 stops early (authors-code)
    'cost -0.7448087347117525 != replayed'              # 10 authors-code cost under paper
    'cost -0.7548396019890073 != replayed'              # 11 paper cost under authors-code
    'distance 1.25 != replayed 2.25'                    # 12 legs home left out (paper)
    'completed 3 != replayed 2'                         # 13 wrong completed count
    "name 'hand-A' differs"                             # 14 trace names another scenario
)
for i in "${!reasons[@]}"; do
    expect 1 "bad\.jsonl:$((i + 1)): .*${reasons[$i]}" -- --trace "$fx/bad.jsonl"
done
# One bad line among good ones.
expect 1 '^9 passed, 1 failed$' -- --trace <(cat "$fx/good.jsonl"; sed -n 10p "$fx/bad.jsonl")

# Bad usage or input: exit 2 with a one-line message.
expect 2 'required: --trace' --
expect 2 'cannot read' -- --trace "$fx/missing.jsonl"
expect 2 'unknown rules' -- --trace <(sed 's/"paper"/"papr"/' "$fx/good.jsonl")
expect 2 'out of range' -- --trace <(sed 's/"scenario":1/"scenario":7/' "$fx/good.jsonl")
expect 2 'bad JSON' -- --trace <(echo '{"scenario":')

if [[ $failures -ne 0 ]]; then echo "test_check_traces: $failures unexpected result(s)"; exit 1; fi
echo "test_check_traces: all checks passed"
