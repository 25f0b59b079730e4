#!/usr/bin/env bash
# Wait for Slurm jobs (array jobs included) to finish, without sacct.
#
#   tests/slurm/wait_jobs.sh JOBID...     (JOBID: 123, 123_4, or sbatch
#                                          --parsable output "123;cluster")
#
# Polls `scontrol show job -o` every second until each job has left the queue
# or is COMPLETED (for an array job: every task). Exit status:
#   0  all COMPLETED (a job already gone from the queue counts as done; its
#      final state is then taken from the jobcomp file if the cluster has one)
#   1  a job (or array task) FAILED / CANCELLED / TIMEOUT / NODE_FAIL /
#      OUT_OF_MEMORY / BOOT_FAIL / DEADLINE, or is PENDING with
#      Reason=DependencyNeverSatisfied; the message names it
#   2  timeout (WAIT_TIMEOUT_S, default 900 s), or bad usage
# Needs SLURM_CONF (see tests/slurm/cluster.sh start) when the cluster's
# config is not the system one.
set -euo pipefail

timeout=${WAIT_TIMEOUT_S:-900}
poll=${WAIT_POLL_S:-1}

log() { echo "wait_jobs.sh: $*" >&2; }

if [[ $# -eq 0 ]]; then
  echo "usage: $0 JOBID..." >&2
  exit 2
fi
ids=()
for a in "$@"; do
  a=${a%%;*}
  if [[ ! $a =~ ^[0-9]+(_[0-9]+)?$ ]]; then
    log "not a job id: '$a'"
    exit 2
  fi
  ids+=("$a")
done

# Field $2 of one `scontrol show job -o` line $1.
field() {
  local v
  v=$(grep -o "\(^\| \)$2=[^ ]*" <<<"$1" | head -n 1) || true
  echo "${v#*=}"
}

# Final state of a job that has left the queue, from jobcomp/filetxt: the last
# record of the job (of each array task) wins, so a requeued task that then
# succeeded counts as COMPLETED. Prints nothing if all are COMPLETED, UNKNOWN
# if there is no record.
jobcomp_state() {
  local id=$1 loc
  loc=$(scontrol show config 2>/dev/null | awk -F' *= *' '$1 == "JobCompLoc" {print $2}')
  [[ -n $loc && -r $loc ]] || return 0
  awk -v job="${id%%_*}" -v task="$([[ $id == *_* ]] && echo "${id#*_}")" -v loc="$loc" '
    function f(name,   i) {
      for (i = 1; i <= NF; i++)
        if (index($i, name "=") == 1) return substr($i, length(name) + 2)
      return ""
    }
    {
      aj = f("ArrayJobId"); at = f("ArrayTaskId"); j = f("JobId")
      if (j != job && aj != job) next
      if (task != "" && at != task) next
      key = (at != "" ? aj "_" at : j)
      if (!(key in st)) order[n++] = key
      st[key] = f("JobState"); ec[key] = f("ExitCode")
    }
    END {
      if (n == 0) print "UNKNOWN"
      for (i = 0; i < n; i++) {
        k = order[i]
        if (st[k] != "COMPLETED") {
          printf "%s (from %s: job %s, ExitCode=%s)\n", st[k], loc, k, ec[k]
          exit
        }
      }
    }' "$loc"
}

# Check one id; prints "ok", "wait <why>" or "fail <why>".
check() {
  local id=$1 out rc line state reason name waiting="" st
  rc=0
  out=$(scontrol show job -o "$id" 2>&1) || rc=$?
  if ((rc != 0)); then
    if grep -qi 'invalid job id' <<<"$out"; then
      st=$(jobcomp_state "$id")
      if [[ $st == UNKNOWN ]]; then
        log "note: job $id is not in the queue and has no jobcomp record; taken as done"
        echo ok
      elif [[ -n $st ]]; then
        echo "fail $id: $st"
      else
        echo ok
      fi
    else
      echo "wait $id: scontrol: ${out//$'\n'/ }"
    fi
    return 0
  fi
  while read -r line; do
    [[ $line == *JobId=* ]] || continue
    state=$(field "$line" JobState)
    reason=$(field "$line" Reason)
    name=$(field "$line" JobId)
    if [[ -n $(field "$line" ArrayTaskId) ]]; then
      name="$(field "$line" ArrayJobId)_$(field "$line" ArrayTaskId)"
    fi
    case $state in
      COMPLETED) ;;
      FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE)
        echo "fail job $name: $state (Reason=$reason ExitCode=$(field "$line" ExitCode))"
        return 0
        ;;
      PENDING)
        if [[ $reason == DependencyNeverSatisfied ]]; then
          echo "fail job $name: PENDING Reason=DependencyNeverSatisfied ($(field "$line" Dependency))"
          return 0
        fi
        waiting="job $name: $state ($reason)"
        ;;
      *) waiting="job $name: $state ($reason)" ;;
    esac
  done <<<"$out"
  if [[ -n $waiting ]]; then echo "wait $waiting"; else echo ok; fi
}

deadline=$(($(date +%s) + timeout))
while :; do
  pending=()
  for id in "${ids[@]}"; do
    r=$(check "$id")
    case $r in
      ok) ;;
      fail\ *)
        log "${r#fail }"
        exit 1
        ;;
      *)
        pending+=("$id")
        last="${r#wait }"
        ;;
    esac
  done
  if ((${#pending[@]} == 0)); then
    exit 0
  fi
  ids=("${pending[@]}")
  if (($(date +%s) >= deadline)); then
    log "timeout after ${timeout}s; still waiting for ${ids[*]} (e.g. $last)"
    exit 2
  fi
  sleep "$poll"
done
