#!/usr/bin/env bash
# Runs the smoke program natively and as WebAssembly under node; the outputs (whole
# missions of every classical policy on every generator, both rule sets) must be identical.
# Usage: test_wasm_smoke.sh NATIVE_BINARY WASM_JS
set -euo pipefail
native=$1
wasm=$2
[ -f "$wasm" ] || { echo "missing $wasm (build the web target first)"; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$native" > "$out/native.txt"
node --no-experimental-fetch "$wasm" > "$out/wasm.txt"
lines=$(wc -l < "$out/native.txt")
if cmp -s "$out/native.txt" "$out/wasm.txt"; then
  echo "native and WebAssembly agree on all $lines missions"
else
  diff "$out/native.txt" "$out/wasm.txt" | head -20
  echo "native and WebAssembly differ"
  exit 1
fi
