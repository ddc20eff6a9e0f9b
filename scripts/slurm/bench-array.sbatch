#!/usr/bin/env bash
# One shard of a langgrasp benchmark per array task. Submit with scripts/slurm/submit.sh, or:
#   sbatch --array=0-3 scripts/slurm/bench-array.sbatch OUT [bench options...]
# Task I of N runs `langgrasp bench --shard I/N` into OUT/shard-I: SLURM_ARRAY_TASK_ID counts
# from 0 like --shard does, so the array must be 0-(N-1). With LANGGRASP_JOB=suite it runs
# `langgrasp suite run --shard I/N` (the robustness suite) instead.
#SBATCH --job-name=langgrasp-bench
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
out=${1:?give the run folder}
shift
: "${SLURM_ARRAY_TASK_ID:?run me as an array job (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?run me as an array job (sbatch --array=0-N)}"
case "${LANGGRASP_JOB:-bench}" in
  bench) run=(bench) ;;
  suite) run=(suite run) ;;
  *) echo "LANGGRASP_JOB is bench or suite, not ${LANGGRASP_JOB}" >&2; exit 2 ;;
esac
exec "${LANGGRASP:-./target/release/langgrasp}" "${run[@]}" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$out/shard-$SLURM_ARRAY_TASK_ID" "$@"
