#!/usr/bin/env bash
# Single-node Slurm test cluster on localhost (no systemd; run as root).
#
#   tests/slurm/cluster.sh start RUNDIR   start munged, slurmctld, slurmd
#   tests/slurm/cluster.sh stop  RUNDIR   stop exactly those daemons
#
# start prints on stdout the environment a client must export (also written
# to RUNDIR/env.sh), so `eval "$(tests/slurm/cluster.sh start "$run")"` works;
# progress and errors go to stderr. Exit 77 (skip) when Slurm/munge is not
# installed or a daemon does not come up. Both commands are idempotent; stop
# leaves RUNDIR (logs, jobcomp.txt, job output) in place.
#
# Environment: START_TIMEOUT_S (default 30), SLURM_TEST_CTLD_PORT (6917),
# SLURM_TEST_SLURMD_PORT (6918).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"
readonly HERE
readonly TEMPLATE="$HERE/slurm.conf.in"
readonly DAEMONS=(munged slurmctld slurmd)
# munged, slurmctld and slurmd live in sbin, which a CI PATH may lack.
export PATH="$PATH:/usr/sbin:/sbin"

usage() {
  echo "usage: $0 start|stop RUNDIR" >&2
  exit 2
}

log() { echo "cluster.sh: $*" >&2; }

skip() {
  log "SKIP: $*"
  exit 77
}

# Pid of daemon $1 started for this RUNDIR, from its pid file; fails if the
# file is missing or the pid is not (any more) that daemon for this RUNDIR.
pid_of() {
  local name=$1 pidfile="$RUN/$1.pid" pid
  [[ -r $pidfile ]] || return 1
  read -r pid <"$pidfile" || true
  [[ $pid =~ ^[0-9]+$ ]] || return 1
  [[ "$(cat "/proc/$pid/comm" 2>/dev/null)" == "$name" ]] || return 1
  # Its command line names a file under RUNDIR (-f slurm.conf / --socket).
  tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -qF -- "$RUN/" || return 1
  echo "$pid"
}

alive() { pid_of "$1" >/dev/null; }

# Wait up to 15 s for pid $1 to exit after SIGTERM, then SIGKILL it.
reap() {
  local pid=$1 what=$2 i
  for ((i = 0; i < 150; i++)); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.1
  done
  log "$what (pid $pid) ignored SIGTERM for 15 s; sending SIGKILL"
  kill -KILL "$pid" 2>/dev/null || true
  for ((i = 0; i < 50; i++)); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.1
  done
  log "$what (pid $pid) is still there after SIGKILL"
}

# SIGTERM the daemons named (those of this RUNDIR) together, then reap them.
stop_daemons() {
  local name pid pids=() names=() i
  for name in "$@"; do
    if pid=$(pid_of "$name"); then
      kill -TERM "$pid" 2>/dev/null || continue
      pids+=("$pid")
      names+=("$name")
    fi
  done
  for i in "${!pids[@]}"; do
    reap "${pids[$i]}" "${names[$i]}"
    log "stopped ${names[$i]} (pid ${pids[$i]})"
  done
}

# slurmstepd processes of our slurmd: they inherit SLURM_CONF=RUNDIR/slurm.conf.
our_stepds() {
  local pid
  for pid in $(pgrep -x slurmstepd 2>/dev/null || true); do
    if tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null |
      grep -qxF -- "SLURM_CONF=$RUN/slurm.conf"; then
      echo "$pid"
    fi
  done
}

do_stop() {
  local pid i ids
  [[ -d $RUN ]] || return 0
  export SLURM_CONF="$RUN/slurm.conf"
  # Cancel what is still queued or running, so no job outlives the cluster.
  if alive slurmctld && [[ -r $SLURM_CONF ]]; then
    ids=$(squeue -h -o %A 2>/dev/null || true)
    if [[ -n $ids ]]; then
      # shellcheck disable=SC2086  # word splitting of the id list is intended
      scancel $ids 2>/dev/null || true
      for ((i = 0; i < 100; i++)); do
        [[ -z "$(squeue -h -t R,CG,S -o %A 2>/dev/null || true)" ]] && break
        sleep 0.1
      done
    fi
  fi
  # slurmd and slurmctld together (each takes ~2 s), munged once they are gone.
  stop_daemons slurmd slurmctld
  stop_daemons munged
  for pid in $(our_stepds); do
    log "killing leftover slurmstepd (pid $pid)"
    kill -TERM "$pid" 2>/dev/null && reap "$pid" slurmstepd
  done
}

# Print the last lines of each log (to stderr), for a failed start.
show_logs() {
  local f
  for f in "$@"; do
    [[ -s $f ]] || continue
    echo "---- tail of $f ----" >&2
    tail -n 15 "$f" >&2
  done
}

fail_start() {
  log "$1"
  show_logs "$RUN/munged.log" "$RUN/slurmctld.log" "$RUN/slurmd.log" "$RUN/slurmd.out" "$RUN/slurmctld.out"
  do_stop
  skip "the Slurm test cluster did not start (logs in $RUN)"
}

print_env() {
  cat >"$RUN/env.sh" <<EOF
# Source this to talk to the evtraj Slurm test cluster in $RUN.
# (The munge socket is named by AuthInfo=socket=... in slurm.conf.)
export SLURM_CONF=$RUN/slurm.conf
EOF
  grep '^export' "$RUN/env.sh"
}

do_start() {
  local b host cpus mem_kb mem_mb t0 started deadline state pid
  local ctld_port=${SLURM_TEST_CTLD_PORT:-6917} slurmd_port=${SLURM_TEST_SLURMD_PORT:-6918}
  local timeout=${START_TIMEOUT_S:-30}
  for b in munged munge unmunge slurmctld slurmd sbatch sinfo squeue scontrol scancel; do
    command -v "$b" >/dev/null 2>&1 ||
      skip "'$b' not found (apt-get install slurmctld slurmd slurm-client munge)"
  done
  [[ -r $TEMPLATE ]] || skip "template $TEMPLATE missing"
  [[ $(id -u) -eq 0 ]] || skip "must run as root (SlurmUser=root, SlurmdUser=root)"
  if [[ $RUN =~ [[:space:]\|\&\\\#] ]]; then
    skip "RUNDIR '$RUN' has a character slurm.conf cannot hold"
  fi

  export SLURM_CONF="$RUN/slurm.conf"
  if alive munged && alive slurmctld && alive slurmd; then
    log "already running in $RUN"
    print_env
    return 0
  fi
  do_stop # a partial start from before

  t0=$(date +%s.%N)
  mkdir -p "$RUN" "$RUN/state" "$RUN/spool" "$RUN/logs"
  # munged refuses a socket directory that group/others can write.
  chmod 0755 "$RUN"
  rm -f "$RUN/slurmctld.pid" "$RUN/slurmd.pid" "$RUN/munged.pid"

  # --- munge -----------------------------------------------------------------
  if [[ ! -s $RUN/munge.key ]]; then
    if ! mungekey --create --keyfile="$RUN/munge.key" --bits=1024 2>/dev/null; then
      dd if=/dev/urandom of="$RUN/munge.key" bs=128 count=1 status=none
    fi
  fi
  chmod 0400 "$RUN/munge.key"
  if ! munged --key-file="$RUN/munge.key" --socket="$RUN/munge.socket" \
    --pid-file="$RUN/munged.pid" --log-file="$RUN/munged.log" \
    --seed-file="$RUN/munged.seed" >"$RUN/munged.out" 2>&1; then
    cat "$RUN/munged.out" >&2
    fail_start "munged failed to start"
  fi
  if ! munge -n -S "$RUN/munge.socket" | unmunge -S "$RUN/munge.socket" >/dev/null 2>&1; then
    fail_start "munged is up but a munge/unmunge round trip on $RUN/munge.socket fails"
  fi

  # --- slurm.conf ------------------------------------------------------------
  host=$(hostname -s 2>/dev/null || hostname)
  host=${host%%.*}
  [[ -n $host ]] || fail_start "no hostname"
  cpus=$(nproc)
  mem_kb=$(awk '/^MemTotal:/ {print $2}' /proc/meminfo)
  # 90 % of MemTotal, at most 1 GiB less (slurmd must see at least this much).
  mem_mb=$((mem_kb * 9 / 10240))
  if ((mem_kb / 1024 - mem_mb > 1024)); then mem_mb=$((mem_kb / 1024 - 1024)); fi
  sed -e "s|@HOST@|$host|g" -e "s|@CPUS@|$cpus|g" -e "s|@MEM_MB@|$mem_mb|g" \
    -e "s|@RUN@|$RUN|g" -e "s|@CTLD_PORT@|$ctld_port|g" \
    -e "s|@SLURMD_PORT@|$slurmd_port|g" "$TEMPLATE" >"$RUN/slurm.conf.tmp"
  mv "$RUN/slurm.conf.tmp" "$RUN/slurm.conf"

  # --- slurmctld, slurmd (both daemonise) -------------------------------------
  if ! slurmctld -f "$SLURM_CONF" >"$RUN/slurmctld.out" 2>&1; then
    fail_start "slurmctld failed to start"
  fi
  if ! slurmd -f "$SLURM_CONF" -N "$host" >"$RUN/slurmd.out" 2>&1; then
    fail_start "slurmd failed to start"
  fi

  started=$(date +%s)
  deadline=$((started + timeout))
  while :; do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    for b in "${DAEMONS[@]}"; do
      # slurmctld/slurmd write their pid file once they are up; allow 5 s.
      if ! alive "$b" && [[ -e $RUN/$b.pid || $(date +%s) -gt $((started + 5)) ]]; then
        fail_start "$b is not running"
      fi
    done
    if (($(date +%s) >= deadline)); then
      fail_start "node $host not idle after ${timeout}s (sinfo: '${state:-no answer}')"
    fi
    sleep 0.2
  done
  for b in "${DAEMONS[@]}"; do
    pid=$(pid_of "$b") || fail_start "$b is not running"
  done
  log "up in $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}') s:" \
    "node $host ($cpus CPUs, ${mem_mb} MB), partition debug, run dir $RUN"
  print_env
}

[[ $# -eq 2 ]] || usage
case $2 in
  /*) RUN=$2 ;;
  *) RUN="$PWD/$2" ;;
esac
RUN=${RUN%/}
readonly RUN

case $1 in
  start) do_start ;;
  stop) do_stop ;;
  *) usage ;;
esac
