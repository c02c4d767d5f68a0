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
#  2b. another task is cancelled outright (scancel) once its journal holds an episode: it ends
#     CANCELLED, and `submit-sweep.sh --only I` resubmits it (resuming from its journal) with a
#     new merge job, which writes the identical result; the first merge is cancelled;
#  3. the MPI mode inside an allocation: `mpiexec -np 2` in an sbatch -n 2 job and, when this
#     Slurm has the pmix plugin, `srun --mpi=pmix` with 2 tasks: each equals the
#     single-process result, with execution.mpi_ranks == 2.
#
#   tests/cluster/slurm_sweep_test.sh SAFELANE SOURCE_DIR [MPIEXEC]
#
# Exit codes: 0 passed, 1 failed, 77 skipped (not root, Slurm or MUNGE not installed, or the
# daemons did not start; the reason is printed). With CI set (CI=true), where scripts/install-deps.sh has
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
readonly kSignalled=1  # the array index sent the time-limit signal
readonly kCancelled=2  # the array index killed outright (scancel) and resubmitted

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

# slurmd launches a job's processes as the job's user, which needs root; the cluster is tested
# as root only (CI's and the developers' machines). Not being root is a skip even under CI: it
# says nothing about the scripts.
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: needs root: the local cluster's slurmd runs as root"
  exit 77
fi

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

# Polls until task $1's journal holds its header and at least one episode; fails when the task
# finished before (then it cannot be interrupted mid-run).
wait_for_journal() {
  local journal=$out/lc-$1.json.partial.jsonl
  while [ ! -f "$journal" ] || [ "$(wc -l < "$journal")" -lt 2 ]; do
    if [ -f "$out/lc-$1.json" ]; then fail "task $1 finished before it could be interrupted"; return 1; fi
    sleep 0.1
  done
  echo "journal of task $1: $(($(wc -l < "$journal") - 1)) episode(s)"
}

# Every job's records from scontrol (finished jobs stay for MinJobAge = 600 s): one line per
# job, pending array tasks folded into one line (ArrayTaskId=2-3).
field() { { grep -o "\b$1=[^ ]*" || true; } | head -n 1 | cut -d= -f2-; }
is_final() {
  case $1 in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | PREEMPTED | BOOT_FAIL | DEADLINE) return 0 ;; esac
  return 1
}
job_state() { scontrol -o show job "$1" 2>/dev/null | field JobState; }

# ---- 2a: the time-limit signal to task kSignalled: it requeues itself and resumes ------------
if wait_for_journal $kSignalled; then
  echo "scancel --batch --signal=USR1 ${array}_$kSignalled"
  # scancel in the background, stopped once the task's log shows that the signal arrived: the
  # task requeues itself while scancel's request is still open, scancel then retries for some
  # 20 s ("Job is in transitional state") and, if the requeued task has started again by then,
  # signals the new run too (seen here: Restarts=2).
  task_log=$out/logs/lc-${array}_$kSignalled.out
  scancel --batch --signal=USR1 "${array}_$kSignalled" > "$work/scancel.out" 2>&1 &
  scancel_pid=$!
  until grep -q SIGUSR1 "$task_log" 2>/dev/null; do
    if ! kill -0 "$scancel_pid" 2>/dev/null && ! grep -q SIGUSR1 "$task_log" 2>/dev/null; then
      sleep 2  # scancel has returned; the log line may lag behind by a moment
      grep -q SIGUSR1 "$task_log" 2>/dev/null || fail "task $kSignalled did not get the signal: $(cat "$work/scancel.out")"
      break
    fi
    sleep 0.1
  done
  kill "$scancel_pid" 2>/dev/null || true
  wait "$scancel_pid" 2>/dev/null || true
fi

# ---- 2b: task kCancelled killed outright, resubmitted with --only, merged by a new merge job --
array2='' merge2=''
if [ $failed -eq 0 ] && wait_for_journal $kCancelled; then
  echo "scancel ${array}_$kCancelled"
  scancel "${array}_$kCancelled"
  until is_final "$(job_state "${array}_$kCancelled")"; do sleep 0.2; done
  ids=$("$src/scripts/slurm/submit-sweep.sh" "${kSweep[@]}" --shards $kShards --out "$out" --name lc \
    --time 10:00 --safelane "$safelane" --only $kCancelled -- "${kDuration[@]}")
  array2=$(awk '$1 == "array" {print $2}' <<< "$ids")
  merge2=$(awk '$1 == "merge" {print $2}' <<< "$ids")
  echo "task $kCancelled $(job_state "${array}_$kCancelled"); resubmitted: array $array2 (task $kCancelled)," \
    "merge $merge2 (afterok:$array2); scancel $merge (its dependency can no longer be satisfied)"
  scancel "$merge"
fi

# The jobs and the final state each must reach.
declare -A expected=()
expect() { expected[$1]=$2; }
for ((i = 0; i < kShards; ++i)); do expect "${array}_$i" COMPLETED; done
if [ -n "$array2" ]; then
  expect "${array}_$kCancelled" CANCELLED
  expect "$merge" CANCELLED
  expect "${array2}_$kCancelled" COMPLETED
  expect "$merge2" COMPLETED
else
  expect "$merge" COMPLETED
fi
for m in "${mpi_jobs[@]}"; do expect "${m%%:*}" COMPLETED; done
order=()
for ((i = 0; i < kShards; ++i)); do order+=("${array}_$i"); done
order+=("$merge" ${array2:+"${array2}_$kCancelled" "$merge2"} "${mpi_jobs[@]%%:*}")

while [ $failed -eq 0 ]; do
  all_final=1
  for j in "${order[@]}"; do
    line=$(scontrol -o show job "$j" 2>/dev/null || true)
    state=$(field JobState <<< "$line")
    if [ "$(field Reason <<< "$line")" = DependencyNeverSatisfied ] && [ "${expected[$j]}" = COMPLETED ]; then
      fail "job $j: DependencyNeverSatisfied"
    fi
    is_final "$state" || all_final=0
  done
  [ $all_final -eq 1 ] && break
  sleep 1
done

echo
echo "jobs (scontrol show job):"
printf '  %-8s %-8s %-16s %-10s %-8s %-8s %s\n' JOBID ARRAY NAME STATE EXPECTED RESTARTS EXITCODE
for j in "${order[@]}"; do
  line=$(scontrol -o show job "$j" 2>/dev/null || true)
  task=$(field ArrayTaskId <<< "$line")
  state=$(field JobState <<< "$line")
  printf '  %-8s %-8s %-16s %-10s %-8s %-8s %s\n' "$(field JobId <<< "$line")" \
    "${task:+$(field ArrayJobId <<< "$line")_$task}" "$(field JobName <<< "$line")" \
    "${state:-?}" "${expected[$j]}" "$(field Restarts <<< "$line")" "$(field ExitCode <<< "$line")"
  [ "$state" = "${expected[$j]}" ] || fail "job $j is ${state:-unknown}, expected ${expected[$j]}"
done
restarts=$(scontrol -o show job "${array}_$kSignalled" 2>/dev/null | field Restarts)
[ "$restarts" = 1 ] || fail "task $kSignalled was not requeued exactly once (Restarts=$restarts)"
echo "job completions (jobcomp/filetxt, in order):"
sed 's/.*JobId=\([0-9]*\) .*Name=\([^ ]*\) JobState=\([^ ]*\) .*ArrayJobId=\([0-9]*\) ArrayTaskId=\([0-9]*\) .*/  \1 \2 \3 (\4_\5)/; s/.*JobId=\([0-9]*\) .*Name=\([^ ]*\) JobState=\([^ ]*\) .*/  \1 \2 \3/' \
  "$cdir/log/jobcomp.txt"
for t in "${array}_$kSignalled" ${array2:+"${array}_$kCancelled" "${array2}_$kCancelled"}; do
  echo "log of task $t:"
  sed 's/^/  /' "$out/logs/lc-$t.out"
done

wait "$ref_pid" || fail "the single-process reference failed: $(cat "$work/reference.err")"
echo
compare_to_reference() {  # $1 label, $2 file
  local c
  if [ ! -f "$2" ]; then fail "$1: $2 was not written"; return; fi
  c=$(/usr/bin/python3 "$compare" "$work/reference.json" "$2" 2>&1) || fail "$1 differs from the single-process result"
  echo "$1 vs single process: $(head -n 20 <<< "$c")"  # the first differences only
}
compare_to_reference "merged array" "$out/lc.json"
if [ -f "$out/lc.json" ]; then
  resumed=$(/usr/bin/python3 -c '
import json, sys
shards = json.load(open(sys.argv[1]))["execution"]["shards"]
print(" ".join("%s:%d+%d" % (s["shard"], s["resumed_episodes"], s["new_episodes"]) for s in shards))' "$out/lc.json")
  echo "shards (resumed+new episodes): $resumed"
  for k in $kSignalled ${array2:+$kCancelled}; do
    grep -q "^$k/$kShards:[1-9]" <<< "${resumed// /$'\n'}" || fail "shard $k/$kShards did not resume from its journal"
  done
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
