#!/usr/bin/env bash
# Submits a langgrasp benchmark as an N-task Slurm array plus a merge job that waits for it:
#   scripts/slurm/submit.sh N OUT [bench options...]
# Prints the two job ids; the whole run's tables appear in OUT/merged. LANGGRASP_JOB=suite
# submits the robustness suite (`suite run` options) instead of a benchmark.
set -euo pipefail
count=${1:?give the number of shards}
out=${2:?give the run folder}
shift 2
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
array=$(sbatch --parsable --array=0-$((count - 1)) --chdir="$PWD" \
  --output="$out/bench-%A_%a.out" "$here/bench-array.sbatch" "$out" "$@")
array=${array%%;*}
merge=$(sbatch --parsable --dependency=afterok:"$array" --chdir="$PWD" \
  --output="$out/merge-%j.out" "$here/merge.sbatch" "$out" "$count")
echo "$array $merge"
