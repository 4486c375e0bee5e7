#!/usr/bin/env bash
# The kernels' instruction-set variants against a reference build, in one sitting:
# `mrta bench infer` (native rows only) of the reference binary and of this build under
# each variant the CPU runs (MRTA_ISA; docs/model.md, "Instruction sets"), alternated
# ROUNDS times so that the host's drift hits them alike; prints, per model, the median
# decision, encoder and mission time of each and its ratio to the reference's.
# Usage: scripts/bench-isa.sh REFERENCE_MRTA [ROUNDS=7] [MRTA=build/bin/mrta]
# (REFERENCE_MRTA: e.g. a build with -DMRTA_NATIVE_ARCH=ON.)
set -euo pipefail
reference=$1
rounds=${2:-7}
mrta=${3:-build/bin/mrta}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
variants=(reference)
for isa in generic avx2 avx512; do
  if MRTA_ISA=$isa "$mrta" bench infer --repeats 1 --wasm "" > /dev/null 2>&1; then variants+=("$isa"); fi
done
for ((r = 1; r <= rounds; ++r)); do
  for v in "${variants[@]}"; do
    if [[ $v == reference ]]; then
      env -u MRTA_ISA "$reference" bench infer --wasm "" > "$tmp/out"
    else
      MRTA_ISA=$v "$mrta" bench infer --wasm "" > "$tmp/out"
    fi
    # | model | build | encoder us | decision us | mission us | decisions |
    awk -F'|' -v v="$v" '$2 ~ /cam|am/ { gsub(/ |us/, "", $2); gsub(/ |us/, "", $4); gsub(/ |us/, "", $5);
                                        gsub(/ |us/, "", $6); print v, $2, $4, $5, $6 }' "$tmp/out" >> "$tmp/all"
  done
  echo "round $r of $rounds done" >&2
done
python3 - "$tmp/all" "${variants[@]}" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
variants = sys.argv[2:]
print(f"median of {len(rows) // (2 * len(variants))} alternated runs; ratio = variant / reference")
print("| model | variant | encoder per mission | per decision | greedy mission | decision ratio | mission ratio |")
print("|---|---|---:|---:|---:|---:|---:|")
for model in ("cam", "am"):
    med = {}
    for v in variants:
        sel = [r for r in rows if r[0] == v and r[1] == model]
        med[v] = [statistics.median(float(r[i]) for r in sel) for i in (2, 3, 4)]
    for v in variants:
        e, d, m = med[v]
        rd, rm = d / med["reference"][1], m / med["reference"][2]
        print(f"| {model} | {v} | {e:.1f} µs | {d:.2f} µs | {m:.0f} µs | {rd:.3f} | {rm:.3f} |")
PY
