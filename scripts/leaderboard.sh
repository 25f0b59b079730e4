#!/usr/bin/env bash
# Scores every method we ship on one study's main run with `evtraj score` and writes
# results/leaderboard.md (docs/open_benchmark.md). Usage:
#   scripts/leaderboard.sh [CONFIG=bench/default.json] [CACHE=out/cache] [WORK=out/leaderboard]
# EXPORT=DIR scores an existing export of CONFIG's main run instead of exporting it again.
# Needs build/bench/evtraj and build/examples/evtraj_example_const_accel; the Python example
# needs python3-numpy (its rows are left out with a note when absent).
set -euo pipefail
cd "$(dirname "$0")/.."
CONFIG=${1:-bench/default.json}
CACHE=${2:-out/cache}
WORK=${3:-out/leaderboard}
EVTRAJ=build/bench/evtraj
EXAMPLE=build/examples/evtraj_example_const_accel
PY=""
for p in /usr/bin/python3 python3; do
  if "$p" -c 'import numpy' 2>/dev/null; then PY=$p; break; fi
done
mkdir -p "$WORK"
EX=${EXPORT:-$WORK/export}
if [ -z "${EXPORT:-}" ]; then
  "$EVTRAJ" export --study "$CONFIG" --cache "$CACHE" --run main --out "$EX"
fi
SETS="test"
if grep -q '"recorded"' "$EX/dataset.json" && [ -f "$EX/recorded.npz" ]; then SETS="test recorded"; fi
for set in $SETS; do
  for model in "$EX"/models/lstm_seed*; do
    name=$(basename "$model")
    "$EVTRAJ" predict --model "$model" --windows "$EX" --set "$set" --out "$WORK/$set-$name.npz"
    "$EVTRAJ" score --windows "$EX" --set "$set" --predictions "$WORK/$set-$name.npz" \
      --name "$name" --out "$WORK/$set-$name.json" > /dev/null
  done
  "$EXAMPLE" "$EX" "$WORK/$set-const_accel_cpp.npz" "$set"
  "$EVTRAJ" score --windows "$EX" --set "$set" --predictions "$WORK/$set-const_accel_cpp.npz" \
    --name const_accel_cpp --out "$WORK/$set-const_accel_cpp.json" > /dev/null
  if [ -n "$PY" ]; then
    "$PY" examples/python_const_accel/predict.py "$EX" "$WORK/$set-const_accel_py.npz" --set "$set"
    "$EVTRAJ" score --windows "$EX" --set "$set" --predictions "$WORK/$set-const_accel_py.npz" \
      --name const_accel_py --out "$WORK/$set-const_accel_py.json" > /dev/null
  fi
done
# the shipped asynchronous LSTM (first seed) replayed online, with its latency
first=$(ls -d "$EX"/models/lstm_seed* | head -1)
"$EVTRAJ" score --windows "$EX" --online "$EVTRAJ predict --serve --model $first" \
  --name "online_$(basename "$first")" --out "$WORK/test-online.json" > /dev/null
if [ -n "$PY" ]; then
  "$EVTRAJ" score --windows "$EX" --online "$PY examples/python_const_accel/online.py" \
    --name const_accel_py_online --out "$WORK/test-online_py.json" > /dev/null
fi
python3 scripts/leaderboard_table.py "$EX" "$WORK" "$CONFIG" > results/leaderboard.md
echo "leaderboard: results/leaderboard.md"
