#!/usr/bin/env bash
# `evtraj predict --end-point` against analytic truth: on a free parabola leaving the view at
# x = 5 px, the ballistic end point (true curvature given) is within about a sample step of the
# last point from the second fifth on; one CSV row per sample; bad input names the problem.
set -euo pipefail
evtraj="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# u = 290 - 0.4 t_ms, v = 60 + 0.05 t_ms + 1e-4 t_ms^2, every 4 ms while u >= 5
awk 'BEGIN { print "t_us,u_px,v_px"; for (i = 0;; i++) { t = 4 * i; u = 290 - 0.4 * t;
  if (u < 5) break; printf "%d,%.5f,%.5f\n", 1000 * t, u, 60 + 0.05 * t + 0.0001 * t * t } }' \
  > "$dir/throw.csv"
rows=$(($(wc -l < "$dir/throw.csv") - 1))
"$evtraj" predict --end-point --method ballistic --gravity 0.0001 --edge-margin 5 \
  --in "$dir/throw.csv" --out "$dir/end.csv" 2> "$dir/log"
cat "$dir/log"
[ "$(($(wc -l < "$dir/end.csv") - 1))" = "$rows" ] || { echo "expected $rows rows"; exit 1; }
head -n 1 "$dir/end.csv" | grep -q "^t_now_us,valid,u_end_px,v_end_px,time_left_ms,t_end_us$"
# fifths 2..5 of the mean end-point error (the first holds the unanswered first samples)
fifths=$(sed -n 's/.*by fifth \(.*\) px/\1/p' "$dir/log" | tr -d ' ' | tr '/' ' ')
set -- $fifths
for f in "$2" "$3" "$4" "$5"; do
  awk -v x="$f" 'BEGIN { exit !(x < 1.5) }' || { echo "fifth error $f px (expected < 1.5)"; exit 1; }
done
# without the true gravity the fit is worse early on, but still answers (the test can fail)
"$evtraj" predict --end-point --method ballistic --edge-margin 5 --in "$dir/throw.csv" \
  --out "$dir/end2.csv" 2> "$dir/log2"
grep -q "answered" "$dir/log2"
# bad input
if "$evtraj" predict --end-point --method direct --in "$dir/throw.csv" --out "$dir/x.csv" \
  2> "$dir/err"; then exit 1; fi
grep -q "model is required" "$dir/err"
echo '{"format": "something-else"}' > "$dir/m.json"
if "$evtraj" predict --end-point --method direct --model "$dir/m.json" --in "$dir/throw.csv" \
  --out "$dir/x.csv" 2> "$dir/err"; then exit 1; fi
grep -q "m.json: field .format" "$dir/err"
if "$evtraj" predict --end-point --method kalman --in "$dir/throw.csv" --out "$dir/x.csv" \
  2> "$dir/err"; then exit 1; fi
echo "predict --end-point CLI: ballistic fifths $fifths px"
