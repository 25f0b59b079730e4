#!/usr/bin/env bash
# Peak memory of `evtraj simulate --threads 2` against the dataset size: for each count N runs
#   nice -n 19 /usr/bin/time -v evtraj simulate --scene scenes/icub_table_calibrated.json \
#       --count N --threads 2 --seed 1 --out DIR --quiet
# on a fresh DIR and prints N, the peak resident set size (MB), wall and CPU seconds, and the
# output size. The peak must stay flat in N (trajectories stream through blocks of fixed size;
# the manifest streams to disk). DIR is removed after each run (10^6 throws take ~10 GB).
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

printf '%10s %12s %10s %10s %10s\n' count peak_rss_MB wall_s cpu_s out_MB
for n in "${counts[@]}"; do
  out="$work/sim-$n"
  nice -n 19 /usr/bin/time -v -o "$work/time-$n.txt" "$evtraj" simulate \
    --scene "$root/scenes/icub_table_calibrated.json" --count "$n" --threads 2 --seed 1 \
    --out "$out" --quiet > "$work/stdout-$n.txt"
  rss_kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$work/time-$n.txt")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$work/time-$n.txt" |
    awk -F: '{s = 0; for (i = 1; i <= NF; ++i) s = 60 * s + $i; print s}')
  cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {print s}' "$work/time-$n.txt")
  out_mb=$(du -sm "$out" | cut -f1)
  printf '%10d %12.1f %10.1f %10.1f %10d\n' "$n" "$(echo "$rss_kb / 1024" | bc -l)" "$wall" \
    "$cpu" "$out_mb"
  rm -rf "$out"
done
