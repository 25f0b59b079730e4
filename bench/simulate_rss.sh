#!/usr/bin/env bash
# Peak memory of `evtraj simulate --threads 2` against the dataset size: for each count N runs
#   nice -n 19 /usr/bin/time -v evtraj simulate --scene scenes/icub_table_calibrated.json \
#       --count N --threads 2 --seed 1 --out DIR --quiet
# on a fresh DIR, then again over the complete DIR (the resume path: manifest read back, every
# file checked), and prints N, the peak resident set size (MB), wall and CPU seconds and the
# output size. The peak must stay flat in N: trajectories go through blocks of fixed size, the
# new manifest streams to disk and the old one is read one entry at a time. DIR is removed
# after each N (about 100 KB per throw: 10^5 throws take 10 GB, 10^6 100 GB).
#
#   bench/simulate_rss.sh [EVTRAJ_BINARY] [COUNTS...=10000 100000]     (from the project root)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
evtraj=${1:-$root/build/bench/evtraj}
shift || true
counts=("${@:-10000 100000}")
read -r -a counts <<< "${counts[*]}"
work=$(mktemp -d "${TMPDIR:-/tmp}/simulate_rss.XXXXXX")
trap 'rm -rf "$work"' EXIT

# one run: peak RSS (MB), wall and CPU seconds from /usr/bin/time -v
measure() {
  local n=$1 tag=$2
  nice -n 19 /usr/bin/time -v -o "$work/time.txt" "$evtraj" simulate \
    --scene "$root/scenes/icub_table_calibrated.json" --count "$n" --threads 2 --seed 1 \
    --out "$work/sim-$n" --quiet > /dev/null
  local rss_kb wall cpu
  rss_kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$work/time.txt")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$work/time.txt" |
    awk -F: '{s = 0; for (i = 1; i <= NF; ++i) s = 60 * s + $i; print s}')
  cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {print s}' "$work/time.txt")
  printf '%10d %-8s %12.1f %10.1f %10.1f %10d\n' "$n" "$tag" "$(echo "$rss_kb / 1024" | bc -l)" \
    "$wall" "$cpu" "$(du -sm "$work/sim-$n" | cut -f1)"
}

printf '%10s %-8s %12s %10s %10s %10s\n' count run peak_rss_MB wall_s cpu_s out_MB
for n in "${counts[@]}"; do
  measure "$n" fresh
  # a rerun over the complete dataset reads its manifest back (streamed) and every file's lines
  measure "$n" rerun
  rm -rf "$work/sim-$n"
done
