#!/usr/bin/env bash
# `make soak`: back-to-back `langgrasp dataset` and `langgrasp bench` runs under glibc's heap
# checks (MALLOC_CHECK_=3, a different MALLOC_PERTURB_ byte each run), each into a fresh folder.
# Fails on the first run that does not exit 0 (an abort is 134) or whose outputs differ from the
# first run's. SOAK_RUNS (30), SOAK_IMAGES (60) and SOAK_SCENES (two committed scenes; `scenes`
# for all ten) size it.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$PWD/target/release/langgrasp
runs=${SOAK_RUNS:-30}
images=${SOAK_IMAGES:-60}
work=$(mktemp -d /tmp/langgrasp-soak.XXXXXX)
trap 'rm -rf "$work"' EXIT

scenes=${SOAK_SCENES:-}
if [ -z "$scenes" ]; then
  scenes=$work/scenes
  mkdir -p "$scenes"
  cp scenes/scene_01.json scenes/scene_02.json "$scenes/"
fi

# Prints a failing run's status and the tail of its log, then fails the soak.
check() {
  local what=$1 status=$2 log=$3
  if [ "$status" != 0 ]; then
    echo "soak: $what exited with status $status (134 is an abort); its last lines:" >&2
    tail -n 20 "$log" >&2
    exit 1
  fi
}

started=$(date +%s)
for i in $(seq 1 "$runs"); do
  perturb=$(( (i * 37) % 255 + 1 ))
  ds=$work/dataset-$i
  set +e
  MALLOC_CHECK_=3 MALLOC_PERTURB_=$perturb "$bin" dataset --split benchmark --images "$images" \
    --seed 4 --out "$ds" >"$work/dataset-$i.log" 2>&1
  status=$?
  set -e
  check "dataset run $i" "$status" "$work/dataset-$i.log"
  if [ "$i" = 1 ]; then
    mv "$ds" "$work/dataset-first"
  else
    diff -rq "$work/dataset-first" "$ds" >/dev/null ||
      { echo "soak: dataset run $i differs from run 1" >&2; exit 1; }
    rm -rf "$ds"
  fi

  out=$work/bench-$i
  set +e
  MALLOC_CHECK_=3 MALLOC_PERTURB_=$perturb "$bin" bench --scenes "$scenes" --out "$out" \
    >"$work/bench-$i.log" 2>&1
  status=$?
  set -e
  check "bench run $i" "$status" "$work/bench-$i.log"
  if [ "$i" = 1 ]; then
    cp "$out/episodes.csv" "$work/episodes-first.csv"
  else
    cmp -s "$work/episodes-first.csv" "$out/episodes.csv" ||
      { echo "soak: bench run $i's episodes.csv differs from run 1's" >&2; exit 1; }
  fi
  rm -rf "$out"
  echo "soak: run $i of $runs passed ($(( $(date +%s) - started )) s so far)"
done
echo "soak: $runs dataset runs of $images images and $runs bench runs, no abort, outputs identical"
