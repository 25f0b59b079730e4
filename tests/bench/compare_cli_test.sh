#!/usr/bin/env bash
# `evtraj compare`: two blocks of one A, each from its own results file and on its own throws,
# against B; the pooled RMSEs are the analytic ones; bad input names the file or the pointer.
set -euo pipefail
evtraj="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/recorded"
# 4 recorded throws (dt , x , y , c4 , c5 , c6): their sorted names give the ids, and throw k
# moves right at 2 px a point from image y 40 + 10 k (the --by-throw statistics)
for k in 1 2 3 4; do
  for i in $(seq 0 11); do echo "0.004 , $((100 + 2 * i)) , $((40 + 10 * k)) , 0 , 0 , 0"; done \
    > "$dir/recorded/real_traj_0000$k.txt"
done
printf 'real_traj_00001.txt\nreal_traj_00002.txt\n' > "$dir/first.txt"
printf '# the others\nreal_traj_00003.txt\nreal_traj_00004.txt\n' > "$dir/second.txt"
# per throw: squared error over 10 points; A1 holds the first block at 1 px (and a stray 9 px
# on throw 3 that must be ignored), A2 the second at 3 px; B is 2 px everywhere
score() { echo "{\"row\": {\"per_throw\": {\"spatial\": {\"ids\": [0, 1, 2, 3], \"squared\": [$1], \"points\": [10, 10, 10, 10]}}}}"; }
score "10, 10, 810, 810" > "$dir/a1.json"
score "90, 90, 90, 90" > "$dir/a2.json"
score "40, 40, 40, 40" > "$dir/b.json"
"$evtraj" compare --recorded "$dir/recorded" --a "$dir/a1.json" --only "$dir/first.txt" \
  --a "$dir/a2.json" --only "$dir/second.txt" --a-row /row --b "$dir/b.json" --b-row /row \
  --out "$dir/c.json" > "$dir/table.md"
# A pooled: sqrt((1 + 1 + 9 + 9) / 4) = sqrt(5)
grep -q "| 4 | row (A) 2.24 px | row (B) 2.00 px | 1.12 |" "$dir/table.md" || {
  cat "$dir/table.md"; exit 1; }
grep -q '"a_better": 2' "$dir/c.json"
# --by-throw: log(A / B) is log(1/2) on throws 1, 2 and log(3/2) on 3, 4, so its rank correlation
# with the start height (50, 60, 70, 80) is 4 / sqrt(5 * 4) = 0.89 (the ties share ranks)
"$evtraj" compare --recorded "$dir/recorded" --a "$dir/a1.json" --only "$dir/first.txt" \
  --a "$dir/a2.json" --only "$dir/second.txt" --a-row /row --b "$dir/b.json" --b-row /row \
  --by-throw --by-throw-out "$dir/t.json" > "$dir/table.md"
grep -q "| first point v | 4 | 0.89 \[" "$dir/table.md" || { cat "$dir/table.md"; exit 1; }
grep -q '"throws": 4' "$dir/t.json"
if "$evtraj" compare --a "$dir/a1.json" --a-row /row --b "$dir/b.json" --b-row /row --by-throw \
  2> "$dir/err"; then exit 1; fi
grep -q "by-throw needs --recorded" "$dir/err"
# one B per block, joined on the same lists: B1 holds the first block at 2 px (and a stray
# 10 px on throw 3), B2 the second at 4 px: B pooled sqrt((4 + 4 + 16 + 16) / 4) = sqrt(10)
score "40, 40, 1000, 1000" > "$dir/b1.json"
score "160, 160, 160, 160" > "$dir/b2.json"
"$evtraj" compare --recorded "$dir/recorded" --a "$dir/a1.json" --only "$dir/first.txt" \
  --a "$dir/a2.json" --only "$dir/second.txt" --a-row /row --b "$dir/b1.json" \
  --b "$dir/b2.json" --b-row /row > "$dir/table.md"
grep -q "| 4 | row (A) 2.24 px | row (B) 3.16 px | 0.71 |" "$dir/table.md" || {
  cat "$dir/table.md"; exit 1; }
if "$evtraj" compare --recorded "$dir/recorded" --a "$dir/a1.json" --only "$dir/first.txt" \
  --a "$dir/a2.json" --only "$dir/second.txt" --a-row /row --b "$dir/b1.json" \
  --b "$dir/b2.json" --b "$dir/b.json" --b-row /row 2> "$dir/err"; then exit 1; fi
grep -q "3 --b files for 2 --a files" "$dir/err"
# bad input: a pointer with no score, a missing file, a list without --recorded
if "$evtraj" compare --a "$dir/a1.json" --a-row /nothing --b "$dir/b.json" --b-row /row \
  2> "$dir/err"; then exit 1; fi
grep -q "a1.json: no entry at /nothing" "$dir/err"
if "$evtraj" compare --a "$dir/none.json" --a-row /row --b "$dir/b.json" --b-row /row \
  2> "$dir/err"; then exit 1; fi
grep -q "none.json: cannot read" "$dir/err"
if "$evtraj" compare --a "$dir/a1.json" --only "$dir/first.txt" --a-row /row --b "$dir/b.json" \
  --b-row /row 2> "$dir/err"; then exit 1; fi
grep -q "needs --recorded" "$dir/err"
echo "compare CLI: joined blocks and errors as expected"
