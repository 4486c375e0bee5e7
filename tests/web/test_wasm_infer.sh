#!/usr/bin/env bash
# The WebAssembly inference core reproduces the native trace of a whole greedy mission
# (the authors' first 200-task scenario) for randomly initialised CAM and AM policies.
# Usage: test_wasm_infer.sh MRTA NATIVE_SMOKE WASM_SMOKE_JS
set -euo pipefail
mrta=$1
native=$2
wasm=$3
[ -f "$wasm" ] || { echo "missing $wasm (build the web targets first)"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
for variant in "cam paper 20" "am paper 20" "cam pooled 20" "am pooled 7"; do
  set -- $variant
  "$mrta" init --model "$1" --context "$2" --robots 20 --seed 5 -o "$work/w.bin" 2>/dev/null
  "$native" "$work/w.bin" "$3" sharpen > "$work/native.txt"
  node --no-experimental-fetch "$wasm" "$work/w.bin" "$3" sharpen > "$work/wasm.txt"
  if cmp -s "$work/native.txt" "$work/wasm.txt"; then
    echo "$1/$2 with $3 UAVs: identical traces ($(($(wc -l < "$work/native.txt") - 1)) decisions, $(tail -1 "$work/native.txt"))"
    passed=$((passed + 1))
  else
    echo "$1/$2 with $3 UAVs: traces differ"
    diff "$work/native.txt" "$work/wasm.txt" | head -5
    failed=$((failed + 1))
  fi
done
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
