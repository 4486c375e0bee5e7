#!/usr/bin/env bash
# Every instruction-set variant of the kernels this CPU runs (MRTA_ISA; docs/model.md,
# "Instruction sets") flies the same greedy missions, decision for decision, as the
# generic one: the authors' first 200-task scenario, randomly initialised CAM and AM.
# Usage: test_isa_traces.sh MRTA NATIVE_SMOKE
set -euo pipefail
mrta=$1
smoke=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
for variant in "cam paper 20" "am paper 20" "cam pooled 20" "am pooled 7" "cam pooled 5"; do
  set -- $variant
  "$mrta" init --model "$1" --context "$2" --robots 20 --seed 5 -o "$work/w.bin" 2>/dev/null
  MRTA_ISA=generic "$smoke" "$work/w.bin" "$3" sharpen > "$work/generic.txt"
  for isa in avx2 avx512; do
    if ! MRTA_ISA=$isa "$smoke" "$work/w.bin" "$3" sharpen > "$work/$isa.txt" 2> "$work/err.txt"; then
      if grep -q "this CPU lacks" "$work/err.txt"; then
        echo "$1/$2 with $3 UAVs: $isa skipped ($(cat "$work/err.txt"))"
        continue
      fi
      cat "$work/err.txt"
      failed=$((failed + 1))
      continue
    fi
    if cmp -s "$work/generic.txt" "$work/$isa.txt"; then
      echo "$1/$2 with $3 UAVs: $isa = generic ($(($(wc -l < "$work/generic.txt") - 1)) decisions)"
      passed=$((passed + 1))
    else
      echo "$1/$2 with $3 UAVs: $isa and generic differ"
      diff "$work/generic.txt" "$work/$isa.txt" | head -5
      failed=$((failed + 1))
    fi
  done
done
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
