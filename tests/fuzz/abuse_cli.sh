#!/usr/bin/env bash
# The fuzz suite's command line: hostile numbers for every numeric option, the special
# output targets (a symlink, a FIFO with and without a reader, a device node made here,
# a 0640 file, -, "", a directory, an input of the same command), special inputs (a FIFO
# without a writer, a device, a pipe), and mutated datasets, traces, weight files and
# share links through eval, replay, info and share --decode (whose -o meets the special
# outputs too). Every case must end, without a crash, with a result or a one-line error,
# and leave every file it must not write as it was.
# Usage: abuse_cli.sh path/to/mrta [path/to/mrta-studio] [scale]
set -uo pipefail
mrta=$1
studio=${2:-}
scale=${3:-1}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/fuzz_lib.sh"
policies="$here/../../assets/policies"
root=false; [ "$(id -u)" -eq 0 ] && root=true

$mrta gen -g paper -n 8 -r 3 -c 4 -s 2 -o "$work/data.jsonl" 2>/dev/null
$mrta gen -g flood -n 8 -r 3 -c 1 -s 2 -o "$work/one.json" 2>/dev/null
$mrta eval -p edf -d "$work/data.jsonl" --trace "$work/trace.jsonl" >/dev/null 2>&1
cp "$policies/cam-pooled.bin" "$work/cam.bin"

# [SECTION] hostile numbers: every one refused with a clear error, or accepted with a valid result
turn=0
hostile=(nan NaN -nan inf -inf 1e309 -1 -0 0 1e155 1e20 99999999999999999999 18446744073709551616 18446744073709551615
         2147483648 -2147483649 0x10 010 1e3 2.5 "" " 1" abc 1e-320)
for value in "${hostile[@]}"; do
  for opt in --tasks --robots --count --seed --capacity --range --speed --width --height; do
    run_case "gen $opt '$value'" any $mrta gen -g flood -n 4 -c 2 "$opt" "$value" -o "$work/g.jsonl"
    if [ $rc -eq 0 ]; then  # accepted: the file must be a valid dataset
      run_case "gen $opt '$value': the output" ok $mrta eval -p edf -d "$work/g.jsonl"
    fi
  done
  # The other commands' numbers: each value through half of them, in turn (every option
  # still meets a dozen of the values), to keep the suite within its minutes.
  turn=$(( (turn + 1) % 2 ))
  if [ $turn -eq 0 ]; then
    run_case "eval --seed '$value'" any $mrta eval -p random -d "$work/data.jsonl" --seed "$value"
    run_case "eval --robots '$value'" any $mrta eval -p edf -d "$work/data.jsonl" --robots "$value"
    run_case "eval --win-size '$value'" any $mrta eval -p edf --against slack -d "$work/data.jsonl" --win-size "$value"
    run_case "replay --tolerance '$value'" any $mrta replay -d "$work/data.jsonl" -t "$work/trace.jsonl" --tolerance "$value"
    run_case "gen --known '$value'" any $mrta gen -g flood -n 4 -c 2 --known "$value" -o "$work/g.jsonl"
  else
    run_case "mix -t '$value'" any $mrta mix "$work/cam.bin" "$work/cam.bin" -t "$value" -o "$work/mix.bin"
    run_case "policy best='$value'" any $mrta eval -p "cam:$work/cam.bin,best=$value" -d "$work/one.json"
    run_case "policy t='$value'" any $mrta eval -p "cam:$work/cam.bin,sample,t=$value" -d "$work/one.json"
    run_case "share --grid-bits '$value'" any $mrta share -d "$work/one.json" -p edf --grid-bits "$value"
    run_case "share --time '$value'" any $mrta share -d "$work/one.json" -p edf --time "$value"
  fi
done
# The cases of the report that must be refused, by name.
for args in "-g flood --width nan" "-g flood --width 1e155" "-g paper --range nan" "-g paper --speed nan" \
            "-g paper --height nan" "-g authors --width nan" "-g paper --seed -1" "-g paper --seed 99999999999999999999" \
            "-g paper --seed 18446744073709551616" "-g authors --seed 4294967296" "-g paper --width 1e7" \
            "-g paper --tasks 100001" "-g paper --tasks 100000 --count 501"; do
  # shellcheck disable=SC2086
  run_case "gen $args" error $mrta gen $args -o "$work/refused.jsonl"
done
[ ! -e "$work/refused.jsonl" ] || { lost=$((lost + 1)); note "a refused gen wrote its output"; }
for seed in -1 99999999999999999999 18446744073709551616 0x10; do
  run_case "eval --seed $seed" error $mrta eval -p random -d "$work/data.jsonl" --seed "$seed"
  run_case "train --set seed=$seed" error $mrta train --out "$work/never" --set "seed=$seed"
done
run_case "eval --trace ''" error $mrta eval -p edf -d "$work/data.jsonl" --trace ""
run_case "gen -o ''" error $mrta gen -o ""
run_case "policy best=0" error $mrta eval -p "cam:$work/cam.bin,best=0" -d "$work/one.json"
if [ -n "$studio" ]; then
  # Each refused while the options are read, before any window opens.
  for args in "--time nan" "--time -5" "--time inf" "--policy cam:$work/cam.bin,best=0" "--index -1" "--index abc" \
              "--speed nan" "--size 10x10"; do
    # shellcheck disable=SC2086
    run_case "studio $args" error $studio --settings "$work/settings" $args
  done
fi

# [SECTION] special output targets
$mrta share -d "$work/one.json" -p slack > "$work/link.txt" 2>/dev/null
link=$(cat "$work/link.txt")
outputs() {  # outputs TARGET: every writer onto TARGET, each case expecting EXPECT
  local target=$1 expect=$2
  run_case "eval --trace $target" "$expect" $mrta eval -p edf -d "$work/data.jsonl" --trace "$target"
  run_case "gen -o $target" "$expect" $mrta gen -g paper -n 4 -c 1 -o "$target"
  run_case "mix -o $target" "$expect" $mrta mix "$work/cam.bin" "$work/cam.bin" -o "$target"
  run_case "share --decode -o $target" "$expect" $mrta share --decode "$link" -o "$target"
}
# A regular file of mode 0640 keeps its mode.
for writer in trace gen mix share; do
  f="$work/mode-$writer.out"; echo old > "$f"; chmod 640 "$f"
  case $writer in
    share) run_case "share --decode -o onto 0640" ok $mrta share --decode "$link" -o "$f" ;;
    trace) run_case "eval --trace onto 0640" ok $mrta eval -p edf -d "$work/data.jsonl" --trace "$f" ;;
    gen) run_case "gen -o onto 0640" ok $mrta gen -g paper -n 4 -c 1 -o "$f" ;;
    mix) run_case "mix -o onto 0640" ok $mrta mix "$work/cam.bin" "$work/cam.bin" -o "$f" ;;
  esac
  [ "$(stat -c %a "$f")" = 640 ] && [ "$(cat "$f")" != old ] || { lost=$((lost + 1)); note "$writer: mode 640 not kept"; }
done
# A symlink writes its target (relative, and a chain); the link stays.
mkdir -p "$work/linked"
echo old > "$work/linked/target"; chmod 600 "$work/linked/target"
ln -s target "$work/linked/link"; ln -s "$work/linked/link" "$work/chain"
outputs "$work/chain" ok
[ -L "$work/linked/link" ] && [ -L "$work/chain" ] && [ -f "$work/linked/target" ] && [ ! -L "$work/linked/target" ] &&
  [ "$(stat -c %a "$work/linked/target")" = 600 ] && [ "$(cat "$work/linked/target")" != old ] ||
  { lost=$((lost + 1)); note "symlinks: a link was replaced or its target not written"; }
# A FIFO: with a reader it gets the output, without one a clear error at once; it stays a FIFO.
mkfifo "$work/fifo"
for writer in trace gen share; do
  cat "$work/fifo" > "$work/fifo-got" &
  reader=$!
  sleep 0.2
  case $writer in
    trace) run_case "eval --trace FIFO" ok $mrta eval -p edf -d "$work/data.jsonl" --trace "$work/fifo" ;;
    gen) run_case "gen -o FIFO" ok $mrta gen -g paper -n 4 -c 1 -o "$work/fifo" ;;
    share) run_case "share --decode -o FIFO" ok $mrta share --decode "$link" -o "$work/fifo" ;;
  esac
  wait $reader
  [ -s "$work/fifo-got" ] || { lost=$((lost + 1)); note "$writer: nothing arrived through the FIFO"; }
done
outputs "$work/fifo" error
[ -p "$work/fifo" ] || { lost=$((lost + 1)); note "the FIFO was replaced"; }
# A device node made here (/dev/null's numbers): written in place, stays a device.
if $root && mknod "$work/null" c 1 3 2>/dev/null; then
  before=$(snapshot "$work/null")
  outputs "$work/null" ok
  same_as_before "device node" "$before" "$work/null"
fi
# - is standard output; a directory is refused.
run_case "eval --trace -" ok $mrta eval -p edf -d "$work/data.jsonl" --trace -
grep -q '"decisions"' "$work/out" || { wrong=$((wrong + 1)); note "--trace - wrote no trace to stdout"; }
run_case "share --decode -o -" ok $mrta share --decode "$link" -o -
grep -q '"tasks"' "$work/out" || { wrong=$((wrong + 1)); note "share --decode -o - wrote no scenario to stdout"; }
run_case "share --decode -o ''" error $mrta share --decode "$link" -o ""
mkdir -p "$work/adir"
outputs "$work/adir" error
# An output onto an input: the dataset (also through a symlink and a hard link), a weight file.
ln -s data.jsonl "$work/data-link.jsonl"; ln "$work/data.jsonl" "$work/data-hard.jsonl"
cp "$work/one.json" "$work/s.json"
before=$(snapshot "$work/data.jsonl" "$work/s.json" "$work/cam.bin")
for out in "$work/data.jsonl" "$work/data-link.jsonl" "$work/data-hard.jsonl"; do
  run_case "eval --trace onto --data ($out)" error $mrta eval -p edf -d "$work/data.jsonl" --trace "$out"
done
run_case "eval -d S.json --trace S.json" error $mrta eval -p edf -d "$work/s.json" --trace "$work/s.json"
run_case "eval --trace onto a policy" error $mrta eval -p "cam:$work/cam.bin" -d "$work/s.json" --trace "$work/cam.bin"
run_case "mix -o onto A" error $mrta mix "$work/cam.bin" "$policies/cam-pooled.bin" -o "$work/cam.bin"
mkdir -p "$work/pol"; cp "$work/cam.bin" "$work/pol/cam-pooled.bin"
$mrta share -d "$work/one.json" -p "cam:$work/pol/cam-pooled.bin" > "$work/netlink.txt" 2>/dev/null
before_pol=$(snapshot "$work/pol/cam-pooled.bin")
run_case "share --decode -o onto the link's weight file" error $mrta share --decode "$(cat "$work/netlink.txt")" \
  --policies "$work/pol" -o "$work/pol/cam-pooled.bin"
same_as_before "share --decode -o onto its weight file" "$before_pol" "$work/pol/cam-pooled.bin"
mkdir -p "$work/run"; printf 'epochs=1\n' > "$work/run/config.txt"
run_case "train --config onto its run's config.txt" error $mrta train --config "$work/run/config.txt" --out "$work/run"
same_as_before "outputs onto inputs" "$before" "$work/data.jsonl" "$work/s.json" "$work/cam.bin"

# [SECTION] special inputs
mkfifo "$work/in.fifo"
start=$(date +%s)
run_case "info on a FIFO without a writer" error $mrta info "$work/in.fifo"
run_case "a weight file that is a FIFO" error $mrta eval -p "cam:$work/in.fifo" -d "$work/s.json"
[ $(( $(date +%s) - start )) -le 5 ] || { hangs=$((hangs + 1)); note "a FIFO weight file was waited for"; }
run_case "a dataset FIFO without a writer (the idle timeout)" error $mrta eval -p edf -d "$work/in.fifo"
(sleep 0.3; cat "$work/data.jsonl" > "$work/in.fifo") &
run_case "a dataset FIFO whose writer comes later" ok $mrta eval -p edf -d "$work/in.fifo"
wait
run_case "a dataset from a pipe" ok $mrta eval -p edf -d <(cat "$work/data.jsonl")
if $root && mknod "$work/zero" c 1 5 2>/dev/null; then
  run_case "a weight file that is a device" error $mrta eval -p "cam:$work/zero" -d "$work/s.json"
  run_case "a dataset that is a device" error $mrta eval -p edf -d "$work/zero"
  run_case "a config that is a device" error $mrta train --config "$work/zero" --out "$work/never"
fi
truncate -s 5G "$work/sparse.jsonl"
run_case "a 5 GB sparse dataset" error $mrta eval -p edf -d "$work/sparse.jsonl"
rm -f "$work/sparse.jsonl"

# [SECTION] mutated files through the commands
mutate() {  # mutate IN OUT SEED: a few random byte edits (python, seeded)
  python3 - "$1" "$2" "$3" <<'PY'
import random, sys
data = bytearray(open(sys.argv[1], "rb").read())
rng = random.Random(int(sys.argv[3]))
for _ in range(rng.randint(1, 4)):
    if not data: break
    at = rng.randrange(len(data))
    op = rng.randrange(4)
    if op == 0: del data[at:at + rng.randint(1, 8)]
    elif op == 1: data[at] = rng.randrange(256)
    elif op == 2: data[at:at] = rng.choice([b"1e308", b"nan", b"-1", b"99999999999999999999", b"\xff", b"{", b",", b"0"])
    else: data = data[:at]
open(sys.argv[2], "wb").write(bytes(data))
PY
}
n=$(awk -v s="$scale" 'BEGIN { print int(40 * s) }')
for i in $(seq 1 "$n"); do
  mutate "$work/data.jsonl" "$work/m.jsonl" "$i"
  run_case "eval a mutated dataset #$i" any $mrta eval -p edf -p "cam:$work/cam.bin" -d "$work/m.jsonl" --trace "$work/m-trace.jsonl"
  if [ $rc -eq 0 ]; then  # accepted: its traces must replay exactly
    run_case "replay the mutated dataset's traces #$i" ok $mrta replay -d "$work/m.jsonl" -t "$work/m-trace.jsonl"
    grep -q " exact, 0 with errors" "$work/out" || { wrong=$((wrong + 1)); note "mutated #$i: its traces do not replay"; }
  fi
  mutate "$work/trace.jsonl" "$work/mt.jsonl" "$i"
  run_case "replay a mutated trace #$i" any $mrta replay -d "$work/data.jsonl" -t "$work/mt.jsonl"
  mutate "$work/cam.bin" "$work/m.bin" "$i"
  run_case "info on a mutated weight file #$i" any $mrta info "$work/m.bin"
  mutate "$work/link.txt" "$work/m-link.txt" "$i"
  run_case "share --decode a mutated link #$i" any $mrta share --decode "$(tr -d '\000' < "$work/m-link.txt")" -o "$work/m-link.json"
  if [ $rc -eq 0 ]; then  # accepted: the scenario it wrote flies
    run_case "eval the mutated link's scenario #$i" ok $mrta eval -p edf -d "$work/m-link.json"
  fi
done
report cli
