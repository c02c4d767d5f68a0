#!/bin/bash
# One shard of a `safelane benchmark closed-loop` sweep, as one task of a Slurm job array.
# Submitted by scripts/slurm/submit-sweep.sh; by hand:
#
#   sbatch --array=0-$((N-1)) scripts/slurm/shard.sbatch SAFELANE PREFIX N [benchmark closed-loop options]
#
# Task I runs `SAFELANE benchmark closed-loop OPTIONS --shard I/N --json PREFIX-I.json`, with
# --resume when the journal PREFIX-I.json.partial.jsonl of an earlier run of the task exists.
# A task whose PREFIX-I.json exists (the shard is complete) does nothing.
#
# Time limit: Slurm sends SIGUSR1 to this script 120 s before the limit (--signal below, which
# Slurm may send up to 60 s earlier than asked). The script then stops safelane, whose
# journal holds every finished episode, and requeues itself (scontrol requeue, --requeue):
# the task stays the same job of the same array, so the merge job's afterok dependency on the
# array keeps waiting, and the rerun resumes from the journal. A task that is killed without
# the warning (a node failure, preemption) is requeued by Slurm itself (--requeue) and resumes
# the same way. Slurm 22.05 lets a requeued job start again only after the credential lifetime
# (slurm.conf AuthInfo=cred_expire, default 120 s).
#
# The time limit must leave room for the warning: --time well above 3 minutes (submit-sweep.sh
# passes it). One core per task (Ipopt is single-threaded); with --cpus-per-task=C pass --jobs C.
#SBATCH --job-name=safelane-shard
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --signal=B:USR1@120
#SBATCH --open-mode=append
set -euo pipefail

if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=0-(N-1) $0 SAFELANE PREFIX N [benchmark closed-loop options]" >&2
  exit 2
fi
safelane=$1 prefix=$2 n=$3
shift 3
i=${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array=0-$((n - 1))}
out=$prefix-$i.json
stamp() { date -u +%Y-%m-%dT%H:%M:%SZ; }

if [ -f "$out" ]; then
  echo "$(stamp) shard $i/$n: $out exists, nothing to do"
  exit 0
fi
resume=()
if [ -f "$out.partial.jsonl" ]; then
  resume=(--resume)
  echo "$(stamp) shard $i/$n: resuming from $out.partial.jsonl ($(($(wc -l < "$out.partial.jsonl") - 1)) episodes)"
fi

pid=
# shellcheck disable=SC2317  # invoked by the trap
on_time_limit() {
  echo "$(stamp) shard $i/$n: SIGUSR1 (time limit near): stopping, requeueing job $SLURM_JOB_ID"
  if [ -n "$pid" ] && kill -TERM "$pid" 2>/dev/null; then wait "$pid" || true; fi
  if ! scontrol requeue "$SLURM_JOB_ID"; then
    echo "$(stamp) shard $i/$n: requeue refused; resubmit the task: submit-sweep.sh ... --only $i" >&2
    exit 1
  fi
  exit 0
}
trap on_time_limit USR1

echo "$(stamp) shard $i/$n: job $SLURM_JOB_ID (array ${SLURM_ARRAY_JOB_ID}_$i, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname)"
# In the background, so that the trap runs as soon as the signal arrives (bash runs a trap only
# between commands; `wait` returns when a trapped signal arrives).
"$safelane" benchmark closed-loop "$@" --shard "$i/$n" --json "$out" "${resume[@]}" &
pid=$!
status=0
wait "$pid" || status=$?
echo "$(stamp) shard $i/$n: safelane exited with $status"
exit "$status"
