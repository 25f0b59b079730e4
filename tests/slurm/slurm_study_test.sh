#!/usr/bin/env bash
# ctest `slurm_ci_study` (label slurm): the ci study through a real single-node Slurm cluster
# (cluster.sh) gives the files and figures of the plain single-process run, and a lost task is
# resubmitted alone.
#
#   tests/slurm/slurm_study_test.sh EVTRAJ_BINARY
#
# Exit 77 (ctest: skipped) when the cluster cannot start (no slurm-wlm/munge, not root, ...).
set -euo pipefail

evtraj=$(realpath "$1")
here=$(cd "$(dirname "$0")" && pwd)
source_dir=$(cd "$here/../.." && pwd)
cd "$source_dir"
config=bench/ci.json

run=$(mktemp -d /tmp/evtraj-slurm-test.XXXXXX)
chmod 755 "$run"  # munged wants every parent of its socket searchable by all
log() { echo "slurm_study_test: $*" >&2; }
cleanup() { "$here/cluster.sh" stop "$run/cluster" >/dev/null 2>&1 || true; }
trap cleanup EXIT

rc=0
env_line=$("$here/cluster.sh" start "$run/cluster") || rc=$?
if [[ $rc -ne 0 ]]; then
  log "cannot start a Slurm test cluster (cluster.sh exit $rc): skipped"
  exit 77
fi
eval "$env_line"
log "cluster up ($SLURM_CONF)"

# Submits the study and waits for it; prints sbatch's job lines.
submit_and_wait() {
  local out ids
  out=$("$evtraj" bench --config "$config" --cache "$run/slurm-cache" --out "$run/slurm-results" \
    --slurm --shards 2)
  echo "$out"
  ids=$(sed -n 's/^  job [a-z]* *id \([0-9]*\).*/\1/p' <<<"$out")
  if [[ -n $ids ]]; then
    # shellcheck disable=SC2086
    WAIT_TIMEOUT_S=1500 "$here/wait_jobs.sh" $ids
  fi
}

# 1. The plain run, the reference.
"$evtraj" bench --config "$config" --cache "$run/local-cache" --out "$run/local-results" --quiet \
  --write-baseline "$run/local-baseline.json" >/dev/null

# 2. The same study as Slurm job arrays: 2 data shards, collect, 5 trainings, aggregate.
first=$(submit_and_wait)
echo "$first"
for job in data collect train aggregate; do
  grep -q "^  job $job " <<<"$first" || { log "job $job was not submitted"; exit 1; }
done

# Byte-identical data: every trajectory file of the track stage (events, ground truth, tracks).
track=$(basename "$(ls -d "$run"/local-cache/track/*)")
if ! diff -r -x 'manifest*' -x complete.json "$run/local-cache/track/$track" \
  "$run/slurm-cache/track/$track"; then
  log "the Slurm run's track stage differs from the local one"
  exit 1
fi
# The same figures: the baseline of a rerun on the Slurm cache (which must reuse every stage).
rerun=$("$evtraj" bench --config "$config" --cache "$run/slurm-cache" --out "$run/slurm-results2" \
  --write-baseline "$run/slurm-baseline.json" 2>&1 >/dev/null)
if grep -E '^stage (simulate|track|train|recorded) .*: done' <<<"$rerun"; then
  log "the rerun on the Slurm cache recomputed stages"
  exit 1
fi
if ! diff "$run/local-baseline.json" "$run/slurm-baseline.json"; then
  log "RMSE figures of the Slurm run differ from the local run"
  exit 1
fi
status=$("$evtraj" bench --config "$config" --cache "$run/slurm-cache" --out "$run/slurm-results" \
  --status --shards 2)
grep -q "train      5/5 tasks complete" <<<"$status" || { echo "$status"; exit 1; }

# 3. A lost training (as if its array task had failed) is resubmitted alone, then the report.
lost=$(grep -l '"w_in": 5' "$run"/slurm-cache/train/*/complete.json | head -1)
rm -rf "$(dirname "$lost")"
second=$(submit_and_wait)
echo "$second"
if grep -qE '^  job (data|collect) ' <<<"$second" || [[ $(grep -c '^  job train .*tasks [0-9]*$' <<<"$second") -ne 1 ]]; then
  log "the resubmission did not submit exactly one training task"
  exit 1
fi
"$evtraj" bench --config "$config" --cache "$run/slurm-cache" --out "$run/slurm-results3" \
  --write-baseline "$run/slurm-baseline2.json" --quiet >/dev/null
diff "$run/local-baseline.json" "$run/slurm-baseline2.json"
log "ok: Slurm run identical to the local run; a lost task was resubmitted alone"
rm -rf "$run/local-cache" "$run/slurm-cache"
