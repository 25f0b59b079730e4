#!/usr/bin/env bash
# Issue 15's whole-process figures, side by side (runs interleaved A B A B ..., CPU = user + sys
# from /usr/bin/time, median of the rounds), and the byte-identity of the event files:
#   chain    `emulate --threads 1` (OSMesa, 1 kHz) on 5 throws of scenes/icub_table.json
#            (simulate's default scene; OSMesa refuses the calibrated scene's lens distortion)
#   paper    bench/paper.json's emulation (calibrated scene, analytic renderer, ideal pixel =
#            --clean) on 20 throws, extrapolated to its 250
#   info     `evtraj info` on a 50 M-event EVT 2.0 file (bench/make_long_evt2.py repeats
#            ../shared/recorded/events/sparklers_evt2.raw) against expelliarmus' whole-process
#            read (../shared/peers/expelliarmus, built into the work folder)
# usage: bench/emulator_speed.sh BEFORE_EVTRAJ AFTER_EVTRAJ [ROUNDS=3] [WORK=/tmp/evtraj_speed]
#        [WHAT=chain,paper,info]
# BEFORE may be main's build/bench/evtraj; both need their libevtraj_osmesa.so beside them.
# Everything is written under WORK (the EVT2 file is 200 MB; nothing goes into the checkout).
set -euo pipefail
cd "$(dirname "$0")/.."
before=$(realpath "$1")
after=$(realpath "$2")
rounds=${3:-3}
work=${4:-/tmp/evtraj_speed}
what=${5:-chain,paper,info}
mkdir -p "$work"
echo "machine: $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)"

# cpu_seconds OUT CMD...: runs CMD, appends its user+sys CPU seconds to OUT
cpu_seconds() {
  local out=$1
  shift
  /usr/bin/time -f "%U %S" -o "$work/time.txt" "$@" >/dev/null 2>&1
  awk '{print $1 + $2}' "$work/time.txt" >>"$out"
}
median() { sort -g "$1" | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
# same_events DIR_A DIR_B: every event file of A equals B's, byte for byte
same_events() {
  local n=0
  for f in "$1"/*.dat; do
    cmp -s "$f" "$2/$(basename "$f")" || { echo "  DIFFERENT: $(basename "$f")"; return 1; }
    n=$((n + 1))
  done
  echo "  event files byte-identical: $n of $n"
}

# emulate_pair NAME SIMDIR SIM_SECONDS ARGS...: before/after CPU, simulated s per CPU s, identity
emulate_pair() {
  local name=$1 sim=$2 seconds=$3
  shift 3
  rm -f "$work/$name.before" "$work/$name.after"
  for ((k = 0; k < rounds; k++)); do
    rm -rf "$work/$name.out.before" "$work/$name.out.after"
    cpu_seconds "$work/$name.before" "$before" emulate --in "$sim" --out "$work/$name.out.before" --quiet "$@"
    cpu_seconds "$work/$name.after" "$after" emulate --in "$sim" --out "$work/$name.out.after" --quiet "$@"
  done
  local b a
  b=$(median "$work/$name.before")
  a=$(median "$work/$name.after")
  awk -v n="$name" -v b="$b" -v a="$a" -v s="$seconds" 'BEGIN {
    printf "%s: %.2f simulated s; CPU s before %.2f, after %.2f (%.2fx); simulated s per CPU s %.3f -> %.3f\n",
           n, s, b, a, b / a, s / b, s / a }'
  same_events "$work/$name.out.before" "$work/$name.out.after"
}

simulated_seconds() {
  python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print(sum(t['rows'] - 1 for t in m['trajectories']) * m['step_us'] * 1e-6)" "$1/manifest.json"
}

if [[ $what == *chain* ]]; then
  rm -rf "$work/sim5"
  "$after" simulate --scene scenes/icub_table.json --count 5 --seed 1 --out "$work/sim5" --quiet >/dev/null
  s=$(simulated_seconds "$work/sim5")
  emulate_pair chain "$work/sim5" "$s" --threads 1
  emulate_pair chain_clean "$work/sim5" "$s" --threads 1 --clean
fi

if [[ $what == *paper* ]]; then
  rm -rf "$work/sim20"
  "$after" simulate --scene scenes/icub_table_calibrated.json --count 20 --seed 1 --out "$work/sim20" --quiet >/dev/null
  s=$(simulated_seconds "$work/sim20")
  emulate_pair paper "$work/sim20" "$s" --threads 1 --renderer analytic --clean
  awk -v b="$(median "$work/paper.before")" -v a="$(median "$work/paper.after")" 'BEGIN {
    printf "  extrapolated to paper.json'"'"'s 250 throws: CPU s before %.0f, after %.0f\n", b * 12.5, a * 12.5 }'
fi

if [[ $what == *info* ]]; then
  evt2="$work/50m.raw"
  [[ -f $evt2 ]] || /usr/bin/python3 bench/make_long_evt2.py ../shared/recorded/events/sparklers_evt2.raw "$evt2" 50000000
  peer="$work/expelliarmus"
  if [[ ! -d $peer ]]; then
    cp -r ../shared/peers/expelliarmus "$peer"
    chmod -R u+w "$peer"
    gcc -O2 -shared -fPIC -o "$peer/expelliarmus/expelliarmus$(/usr/bin/python3-config --extension-suffix)" "$peer"/expelliarmus/src/*.c
  fi
  rm -f "$work/info.evtraj" "$work/info.peer"
  for ((k = 0; k < rounds; k++)); do
    cpu_seconds "$work/info.evtraj" "$after" info "$evt2"
    cpu_seconds "$work/info.peer" env PYTHONPATH="$peer" /usr/bin/python3 -c \
      "from expelliarmus import Wizard; print(len(Wizard(encoding='evt2').read('$evt2')))"
  done
  awk -v e="$(median "$work/info.evtraj")" -v p="$(median "$work/info.peer")" 'BEGIN {
    printf "info on 50 M EVT 2.0 events: evtraj %.3f CPU s, expelliarmus %.3f CPU s (%.2fx)\n", e, p, p / e }'
fi
