#!/usr/bin/env bash
# Submits a `safelane benchmark closed-loop` sweep to Slurm as a job array of N shards
# (scripts/slurm/shard.sbatch) and a merge job that runs once every shard has succeeded
# (scripts/slurm/merge.sbatch, sbatch --dependency=afterok:ARRAY). docs/scaling.md, "Slurm".
#
#   scripts/slurm/submit-sweep.sh --scenario S --episodes E --seed K --shards N --out DIR \
#       [--name NAME] [--time T] [--cpus C] [--safelane BIN] [--partition P] [--only I,J,...] \
#       [-- further benchmark closed-loop options, e.g. --variant cv --duration 10]
#
# Writes DIR/NAME-I.json (shard I; its journal DIR/NAME-I.json.partial.jsonl while it runs),
# DIR/NAME.json and DIR/NAME.episodes.csv (the merged sweep, equal to a single-process run of
# the same sweep apart from the timing and execution keys), DIR/logs/ (one file per task and
# the merge). Prints "array JOBID" and "merge JOBID" on standard output.
#
# --time T: each task's time limit (sbatch --time, default 02:00:00). A task that reaches it
# is stopped and requeued and resumes from its journal (shard.sbatch says how).
# --cpus C: cores per task, passed to safelane as --jobs C (default 1).
# --only I,J: resubmit these array indices only (a new array job) and a new merge job, for a
# task that failed outright: its journal is resumed. Once a task has failed, Slurm never
# releases the first merge job (DependencyNeverSatisfied): scancel it.
#
# All tasks must run the same safelane binary of the same checkout (the sweep's identity holds
# the commit; merge refuses shards of another one): --safelane defaults to this checkout's
# build/bin/safelane, and must be reachable at that path from the compute nodes.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
usage() {
  sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' >&2
  exit 2
}

scenario='' episodes='' seed='' shards='' out='' name=sweep time_limit=02:00:00 cpus=1 partition='' only=''
safelane=$here/../../build/bin/safelane
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --shards) shards=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --name) name=$2; shift 2 ;;
    --time) time_limit=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --safelane) safelane=$2; shift 2 ;;
    --partition) partition=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) usage ;;
    *) echo "submit-sweep: unknown option $1" >&2; usage ;;
  esac
done
for v in scenario episodes seed shards out; do
  [ -n "${!v}" ] || { echo "submit-sweep: --$v is required" >&2; usage; }
done
int='^[0-9]+$'
[[ $episodes =~ $int && $seed =~ $int && $shards =~ $int && $cpus =~ $int ]] ||
  { echo "submit-sweep: --episodes, --seed, --shards and --cpus take non-negative integers" >&2; exit 2; }
[ "$shards" -ge 1 ] || { echo "submit-sweep: --shards must be >= 1, got $shards" >&2; exit 2; }
[ "$cpus" -ge 1 ] || { echo "submit-sweep: --cpus must be >= 1, got $cpus" >&2; exit 2; }
[[ $name =~ ^[A-Za-z0-9._-]+$ ]] || { echo "submit-sweep: --name: letters, digits, . _ - only, got '$name'" >&2; exit 2; }
[ -x "$safelane" ] || { echo "submit-sweep: --safelane: $safelane is not an executable (build first)" >&2; exit 2; }
safelane=$(cd "$(dirname "$safelane")" && pwd)/$(basename "$safelane")
array=0-$((shards - 1))
if [ -n "$only" ]; then
  [[ $only =~ ^[0-9]+(,[0-9]+)*$ ]] || { echo "submit-sweep: --only takes I,J,..., got '$only'" >&2; exit 2; }
  for i in ${only//,/ }; do
    [ "$i" -lt "$shards" ] || { echo "submit-sweep: --only: $i is not a shard of 0..$((shards - 1))" >&2; exit 2; }
  done
  array=$only
fi
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
prefix=$out/$name

common=(--parsable --chdir="$out")
[ -n "$partition" ] && common+=(--partition="$partition")
array_id=$(sbatch "${common[@]}" --array="$array" --time="$time_limit" --cpus-per-task="$cpus" \
  --job-name="$name-shard" --output="$out/logs/$name-%A_%a.out" \
  "$here/shard.sbatch" "$safelane" "$prefix" "$shards" \
  --scenario "$scenario" --episodes "$episodes" --seed "$seed" --jobs "$cpus" "${extra[@]}")
array_id=${array_id%%;*}  # --parsable prints JOBID[;CLUSTER]
merge_id=$(sbatch "${common[@]}" --dependency="afterok:$array_id" --job-name="$name-merge" \
  --output="$out/logs/$name-merge-%j.out" "$here/merge.sbatch" "$safelane" "$prefix" "$shards")
merge_id=${merge_id%%;*}
echo "array $array_id"
echo "merge $merge_id"
