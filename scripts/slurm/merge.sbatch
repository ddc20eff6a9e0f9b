#!/usr/bin/env bash
# Joins the shards of a langgrasp benchmark array into OUT/merged (submit it with
# --dependency=afterok:ARRAY_JOB_ID so that it starts once every task has succeeded). With
# LANGGRASP_JOB=suite it joins robustness-suite shards (`langgrasp suite merge`).
#SBATCH --job-name=langgrasp-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.out
set -euo pipefail
out=${1:?give the run folder}
count=${2:?give the number of shards}
shards=()
for ((i = 0; i < count; i++)); do shards+=("$out/shard-$i"); done
case "${LANGGRASP_JOB:-bench}" in
  bench) merge=(merge) ;;
  suite) merge=(suite merge) ;;
  *) echo "LANGGRASP_JOB is bench or suite, not ${LANGGRASP_JOB}" >&2; exit 2 ;;
esac
exec "${LANGGRASP:-./target/release/langgrasp}" "${merge[@]}" "${shards[@]}" --out "$out/merged"
