#!/usr/bin/env bash
# scripts/slurm/ on a real one-node Slurm cluster (tests/cluster/local_cluster.sh, Slurm 22.05):
#
#  1. a sweep submitted with scripts/slurm/submit-sweep.sh as a 4-task job array and a merge
#     job that depends on it: every job ends COMPLETED, and the merged file equals the
#     single-process result of the same sweep (scripts/compare_results.py: everything but
#     timing, provenance and the execution record);
#  2. one array task is sent, once its journal holds an episode, the signal Slurm sends before
#     a time limit (scancel --batch --signal=USR1, what --signal=B:USR1@120 does): it must
#     requeue itself, rerun as the same job (Restarts=1), resume from its journal (its
#     execution record: resumed_episodes > 0) and still merge into the identical result;
#  3. the MPI mode inside an allocation: `mpiexec -np 2` in an sbatch -n 2 job and, when this
#     Slurm has the pmix plugin, `srun --mpi=pmix` with 2 tasks: each equals the
#     single-process result, with execution.mpi_ranks == 2.
#
#   tests/cluster/slurm_sweep_test.sh SAFELANE SOURCE_DIR [MPIEXEC]
#
# Exit codes: 0 passed, 1 failed, 77 skipped (Slurm or MUNGE not installed, or the daemons did
# not start; the reason is printed). With CI set (CI=true), where scripts/install-deps.sh has
# installed both, those are failures instead.
set -euo pipefail

[ $# -ge 2 ] || { echo "usage: $0 SAFELANE SOURCE_DIR [MPIEXEC]" >&2; exit 2; }
safelane=$(realpath "$1") src=$(realpath "$2") mpiexec=${3:-}
cluster=$src/tests/cluster/local_cluster.sh
compare=$src/scripts/compare_results.py

# The sweep: 12 episodes of the lane-change family, all four variants, 10 s episodes (the
# family needs 2 s; 10 s makes an episode last about 1.7 s of CPU, so that the task killed
# after its first episode still has two to run when the signal arrives), 4 shards of 3.
readonly kSweep=(--scenario lane-change --episodes 12 --seed 1)
readonly kDuration=(--duration 10)
readonly kShards=4
readonly kKilled=1  # the array index that is signalled

work=$(mktemp -d "${TMPDIR:-/tmp}/safelane-test-slurm-$$-XXXX")
chmod 0755 "$work"  # MUNGE wants every folder above its socket open to all
cdir=$work/cluster
failed=0
cleanup() {
  "$cluster" stop "$cdir" >/dev/null 2>&1 || true
  if [ -n "${SAFELANE_KEEP_TEST_DIR:-}" ]; then echo "kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

skip_or_fail() {
  if [ -n "${CI:-}" ]; then
    echo "FAIL (CI): $*"
    exit 1
  fi
  echo "SKIP: $*"
  exit 77
}
fail() { echo "FAIL: $*"; failed=1; }

t_start=$SECONDS
# The single-process reference runs beside the cluster's jobs (it is the slowest single piece).
"$safelane" benchmark closed-loop "${kSweep[@]}" "${kDuration[@]}" --quiet --json "$work/reference.json" \
  2> "$work/reference.err" &
ref_pid=$!

rc=0
"$cluster" start "$cdir" > "$work/cluster.out" 2> "$work/cluster.err" || rc=$?
if [ $rc -ne 0 ]; then
  kill "$ref_pid" 2>/dev/null || true
  cat "$work/cluster.err"
  case $rc in
    77) skip_or_fail "Slurm/MUNGE not installed (scripts/install-deps.sh installs slurm-wlm and munge)" ;;
    *) skip_or_fail "the local Slurm cluster did not start (exit $rc; logs above)" ;;
  esac
fi
# shellcheck disable=SC1091
. "$cdir/env.sh"
echo "cluster: $(tail -n 1 "$work/cluster.err" | sed 's/^local_cluster: //') after $((SECONDS - t_start)) s"

# ---- 1 and 2: the job array and its merge -----------------------------------------------------
out=$work/results
ids=$("$src/scripts/slurm/submit-sweep.sh" "${kSweep[@]}" --shards $kShards --out "$out" --name lc \
  --time 10:00 --safelane "$safelane" -- "${kDuration[@]}")
array=$(awk '$1 == "array" {print $2}' <<< "$ids")
merge=$(awk '$1 == "merge" {print $2}' <<< "$ids")
echo "submitted: array $array (tasks 0-$((kShards - 1))), merge $merge (afterok:$array)"

# ---- 3: MPI in allocations of 2 tasks (queued behind the array; Slurm runs them as cores free) --
mpi_jobs=()
run_as_root=()
[ "$(id -u)" -eq 0 ] && run_as_root=(--allow-run-as-root)
if [ -n "$mpiexec" ]; then
  mkdir -p "$work/mpi"
  j=$(sbatch --parsable -n 2 --job-name=mpiexec-2 --chdir="$work/mpi" --output="$work/mpi/mpiexec-%j.out" \
    --wrap "$mpiexec ${run_as_root[*]} -np 2 $safelane benchmark closed-loop ${kSweep[*]} ${kDuration[*]} --quiet --json $work/mpi/mpiexec.json")
  mpi_jobs+=("${j%%;*}:mpiexec")
  if srun --mpi=list 2>&1 | grep -qw pmix; then
    j=$(sbatch --parsable -n 2 --job-name=srun-pmix-2 --chdir="$work/mpi" --output="$work/mpi/srun-%j.out" \
      --wrap "srun --mpi=pmix $safelane benchmark closed-loop ${kSweep[*]} ${kDuration[*]} --quiet --json $work/mpi/srun.json")
    mpi_jobs+=("${j%%;*}:srun")  # label: the result file's name
  else
    echo "srun --mpi=pmix not run: this Slurm has no pmix plugin (srun --mpi=list)"
  fi
else
  echo "MPI part not run: safelane built without SAFELANE_WITH_MPI"
fi

# The signal, once the killed task's journal holds its header and at least one episode.
journal=$out/lc-$kKilled.json.partial.jsonl
while [ ! -f "$journal" ] || [ "$(wc -l < "$journal")" -lt 2 ]; do
  if [ -f "$out/lc-$kKilled.json" ]; then fail "task $kKilled finished before it could be signalled"; break; fi
  sleep 0.1
done
if [ $failed -eq 0 ]; then
  echo "journal of task $kKilled: $(($(wc -l < "$journal") - 1)) episode(s); scancel --batch --signal=USR1 ${array}_$kKilled"
  # scancel in the background, stopped once the task's log shows that the signal arrived: the
  # task requeues itself while scancel's request is still open, scancel then retries for some
  # 20 s ("Job is in transitional state") and, if the requeued task has started again by then,
  # signals the new run too (seen here: Restarts=2).
  task_log=$out/logs/lc-${array}_$kKilled.out
  scancel --batch --signal=USR1 "${array}_$kKilled" > "$work/scancel.out" 2>&1 &
  scancel_pid=$!
  until grep -q SIGUSR1 "$task_log" 2>/dev/null; do
    if ! kill -0 "$scancel_pid" 2>/dev/null && ! grep -q SIGUSR1 "$task_log" 2>/dev/null; then
      sleep 2  # scancel has returned; the log line may lag behind by a moment
      grep -q SIGUSR1 "$task_log" 2>/dev/null || fail "task $kKilled did not get the signal: $(cat "$work/scancel.out")"
      break
    fi
    sleep 0.1
  done
  kill "$scancel_pid" 2>/dev/null || true
  wait "$scancel_pid" 2>/dev/null || true
fi

# Every job's records from scontrol (finished jobs stay for MinJobAge = 600 s): one line per
# job, pending array tasks folded into one line (ArrayTaskId=2-3).
field() { { grep -o "\b$1=[^ ]*" || true; } | head -n 1 | cut -d= -f2-; }
job_lines() {
  local j
  for j in "$array" "$merge" "${mpi_jobs[@]%%:*}"; do scontrol -o show job "$j" 2>/dev/null || true; done
}
is_final() {
  case $1 in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | PREEMPTED | BOOT_FAIL | DEADLINE) return 0 ;; esac
  return 1
}
while [ $failed -eq 0 ]; do
  all_final=1
  while read -r line; do
    [ -n "$line" ] || continue
    state=$(field JobState <<< "$line")
    reason=$(field Reason <<< "$line")
    if [ "$reason" = DependencyNeverSatisfied ]; then fail "job $(field JobId <<< "$line"): $reason"; fi
    is_final "$state" || all_final=0
  done <<< "$(job_lines)"
  [ $all_final -eq 1 ] && break
  sleep 1
done

echo
echo "jobs (scontrol show job):"
printf '  %-8s %-8s %-16s %-10s %-8s %s\n' JOBID ARRAY NAME STATE RESTARTS EXITCODE
while read -r line; do
  [ -n "$line" ] || continue
  task=$(field ArrayTaskId <<< "$line")
  printf '  %-8s %-8s %-16s %-10s %-8s %s\n' "$(field JobId <<< "$line")" \
    "${task:+$(field ArrayJobId <<< "$line")_$task}" "$(field JobName <<< "$line")" \
    "$(field JobState <<< "$line")" "$(field Restarts <<< "$line")" "$(field ExitCode <<< "$line")"
  [ "$(field JobState <<< "$line")" = COMPLETED ] || fail "job $(field JobId <<< "$line") is $(field JobState <<< "$line")"
  if [ "$task" = "$kKilled" ] && [ "$(field ArrayJobId <<< "$line")" = "$array" ]; then
    [ "$(field Restarts <<< "$line")" = 1 ] || fail "task $kKilled was not requeued once (Restarts=$(field Restarts <<< "$line"))"
  fi
done <<< "$(job_lines)"
echo "job completions (jobcomp/filetxt, in order):"
sed 's/.*JobId=\([0-9]*\) .*Name=\([^ ]*\) JobState=\([^ ]*\) .*/  \1 \2 \3/' "$cdir/log/jobcomp.txt"
echo "log of task $kKilled:"
sed 's/^/  /' "$out/logs/lc-${array}_$kKilled.out"

wait "$ref_pid" || fail "the single-process reference failed: $(cat "$work/reference.err")"
echo
compare_to_reference() {  # $1 label, $2 file
  local c
  if [ ! -f "$2" ]; then fail "$1: $2 was not written"; return; fi
  c=$(/usr/bin/python3 "$compare" "$work/reference.json" "$2" 2>&1) || fail "$1 differs from the single-process result"
  echo "$1 vs single process: $c"
}
compare_to_reference "merged array" "$out/lc.json"
if [ -f "$out/lc.json" ]; then
  resumed=$(/usr/bin/python3 -c '
import json, sys
shards = json.load(open(sys.argv[1]))["execution"]["shards"]
print(" ".join("%s:%d+%d" % (s["shard"], s["resumed_episodes"], s["new_episodes"]) for s in shards))' "$out/lc.json")
  echo "shards (resumed+new episodes): $resumed"
  grep -q "^$kKilled/$kShards:[1-9]" <<< "${resumed// /$'\n'}" ||
    fail "shard $kKilled/$kShards did not resume from its journal"
fi
for m in "${mpi_jobs[@]}"; do
  f=$work/mpi/${m#*:}.json
  case ${m#*:} in mpiexec) label="mpiexec -np 2" ;; *) label="srun --mpi=pmix -n 2" ;; esac
  compare_to_reference "$label (job ${m%%:*})" "$f"
  if [ -f "$f" ]; then
    ranks=$(/usr/bin/python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["execution"]["mpi_ranks"])' "$f")
    [ "$ranks" = 2 ] || fail "${m#*:}: execution.mpi_ranks is $ranks, not 2"
  fi
done

echo
if [ $failed -ne 0 ]; then
  for f in "$out"/logs/*.out "$work"/mpi/*.out; do [ -f "$f" ] && { echo "---- $f"; tail -n 20 "$f"; }; done
  tail -n 30 "$cdir/log/slurmctld.log" "$cdir/log/slurmd.log"
  echo "FAILED after $((SECONDS - t_start)) s"
  exit 1
fi
echo "passed in $((SECONDS - t_start)) s"
