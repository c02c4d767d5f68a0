#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, everything under one folder, for the job-array test
# (tests/cluster/slurm_sweep_test.sh) and for trying scripts/slurm/ by hand:
#
#   tests/cluster/local_cluster.sh start DIR   generate a MUNGE key and DIR/slurm.conf, start
#                                              munged, slurmctld and slurmd, wait until the node
#                                              is idle; prints the line to source (DIR/env.sh)
#   tests/cluster/local_cluster.sh stop DIR    stop the three daemons (by their pid files)
#   tests/cluster/local_cluster.sh status DIR  sinfo and squeue of the cluster
#
# Then `. DIR/env.sh` points sbatch, squeue, scontrol, sinfo ... at it (SLURM_CONF).
# Nothing outside DIR is written: the daemons get their own MUNGE socket and key, state, spool,
# log and pid files under DIR, and free TCP ports, so a system Slurm or a second cluster of
# this kind (another build tree) does not interfere. Needs Debian 12's slurm-wlm and munge
# (Slurm 22.05; scripts/install-deps.sh installs them). Meant to run as root (as CI does):
# SlurmUser and SlurmdUser are the user who runs it, and a slurmd that is not root cannot start
# jobs as their user (not tried).
#
# Exit codes: 0 done, 1 a daemon did not start or the node did not become idle (the logs are
# printed), 2 bad command line, 77 Slurm or MUNGE is not installed.
set -euo pipefail

usage() { echo "usage: $0 start|stop|status DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
conf=$dir/slurm.conf

# How long start waits for the node to register and become idle. slurmd registers within a
# second or two here; the bound only stops a broken start from hanging the caller.
readonly kStartTimeoutS=60

log() { echo "local_cluster: $*" >&2; }

# The pid files the daemons write; stop kills what they name and waits for it to exit.
pidfiles() { echo "$dir/run/slurmd.pid $dir/run/slurmctld.pid $dir/munge/munged.pid"; }

stop_daemons() {
  local pf pid
  # Jobs first, while slurmctld is up: their processes would outlive the daemons.
  if [ -s "$dir/run/slurmctld.pid" ] && kill -0 "$(cat "$dir/run/slurmctld.pid")" 2>/dev/null; then
    SLURM_CONF=$conf scancel --user="$(id -un)" 2>/dev/null || true
    for _ in $(seq 100); do
      [ -z "$(SLURM_CONF=$conf squeue -h -t R,CG 2>/dev/null)" ] && break
      sleep 0.1
    done
  fi
  for pf in $(pidfiles); do
    [ -s "$pf" ] || continue
    pid=$(cat "$pf")
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      # slurmd and slurmctld save their state on SIGTERM; give them 10 s, then SIGKILL.
      for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid" 2>/dev/null || true; fi
    fi
    rm -f "$pf"
  done
  # A job step's slurmstepd outlives slurmd by design: end those of this cluster (they inherit
  # slurmd's environment, which names this cluster's slurm.conf).
  if [ -d "$dir/spool" ]; then
    for pid in $(pgrep -x slurmstepd 2>/dev/null || true); do
      if tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null | grep -qx "SLURM_CONF=$conf"; then
        kill -KILL "$pid" 2>/dev/null || true
      fi
    done
  fi
}

show_logs() {
  local f
  for f in "$dir/log/slurmctld.log" "$dir/log/slurmd.log" "$dir/munge/munged.log"; do
    [ -f "$f" ] && { echo "---- $f (last 30 lines)"; tail -n 30 "$f"; }
  done >&2
}

free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

start() {
  local missing=() b
  for b in munged mungekey slurmctld slurmd sbatch sinfo squeue scontrol scancel; do
    command -v "$b" >/dev/null 2>&1 || missing+=("$b")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "not installed: ${missing[*]} (Debian: apt-get install slurm-wlm munge, or scripts/install-deps.sh)"
    exit 77
  fi
  if [ -e "$conf" ]; then log "$conf exists: stop that cluster and use a new folder"; exit 2; fi
  # MUNGE refuses a key or socket folder that others can write to, and a socket folder that
  # others cannot enter.
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log" "$dir/run"
  chmod 0755 "$dir" "$dir/munge" "$dir/state" "$dir/spool" "$dir/log" "$dir/run"

  local user host node ctld_port slurmd_port
  user=$(id -un)
  host=$(hostname -s)
  # CPUs, sockets, cores, threads and RealMemory as slurmd itself detects them: a node whose
  # configuration claims more than slurmd finds is drained ("Low RealMemory").
  node=$(slurmd -C | sed -n 's/^NodeName=[^ ]* //p')
  [ -n "$node" ] || { log "slurmd -C printed no node line"; exit 1; }
  ctld_port=$(free_port)
  slurmd_port=$(free_port)
  while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done

  mungekey --create --keyfile="$dir/munge/munge.key" --bits=1024 >/dev/null
  chmod 0400 "$dir/munge/munge.key"

  cat > "$conf" <<EOF
# One-node test cluster written by tests/cluster/local_cluster.sh (Slurm 22.05).
ClusterName=safelane-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
# cred_expire: a requeued job waits this long before it may start again (default 120 s);
# scripts/slurm/ requeues a shard that reaches its time limit, and the test does so once.
AuthInfo=socket=$dir/munge/munge.socket.2,cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups: processes are tracked through /proc, tasks are not bound.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# No slurmdbd: no accounting (sacct does not work); the final state of every job is appended
# to a text file instead (scontrol show job keeps a finished job for MinJobAge seconds).
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
MinJobAge=600
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# A node that was down comes back on its own once slurmd registers with a valid configuration.
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 $node State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

  cat > "$dir/env.sh" <<EOF
# . this file to use the cluster of $dir
export SLURM_CONF=$conf
EOF
  export SLURM_CONF=$conf

  trap 'log "start failed"; show_logs; stop_daemons' ERR
  munged --socket="$dir/munge/munge.socket.2" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed"
  # The daemons fork into the background and write their pid files; -c: no saved state.
  slurmctld -c -f "$conf"
  slurmd -f "$conf"

  local t0=$SECONDS state=""
  while [ $((SECONDS - t0)) -lt $kStartTimeoutS ]; do
    state=$(sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
    case "$state" in idle) break ;; esac
    sleep 0.5
  done
  if [ "$state" != idle ]; then
    log "node $host not idle after ${kStartTimeoutS} s (state: '${state:-no answer}')"
    false
  fi
  trap - ERR
  log "cluster up in $dir (node $host: $node; slurmctld port $ctld_port)"
  echo ". $dir/env.sh"
}

case "$cmd" in
  start) start ;;
  stop) stop_daemons ;;
  status) export SLURM_CONF=$conf; sinfo; squeue ;;
  *) usage ;;
esac
