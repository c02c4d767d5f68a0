#!/bin/bash
# Merges the N shards PREFIX-0.json ... PREFIX-(N-1).json of a sweep into PREFIX.json (and
# PREFIX.episodes.csv) with `safelane merge`, which refuses a missing, doubled or foreign shard.
# Submitted by scripts/slurm/submit-sweep.sh after the array (sbatch --dependency=afterok:ARRAY);
# by hand:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/merge.sbatch SAFELANE PREFIX N
#SBATCH --job-name=safelane-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ $# -ne 3 ]; then
  echo "usage: sbatch --dependency=afterok:ARRAY_JOB_ID $0 SAFELANE PREFIX N" >&2
  exit 2
fi
safelane=$1 prefix=$2 n=$3
shards=()
for ((i = 0; i < n; ++i)); do shards+=("$prefix-$i.json"); done
"$safelane" merge "$prefix.json" "${shards[@]}"
