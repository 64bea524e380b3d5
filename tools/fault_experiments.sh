#!/usr/bin/env bash
# The fault experiments of docs/faults.md, in-process: T̄ and s² over K initial conditions of
# the paper scenario (r_c = 50 m) under link loss, delay, a partition and a lost UAV, for
# both learners untrained and trained; then the plots of T against loss rate and delay.
#   bash tools/fault_experiments.sh [--inits K]     (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
inits=30
if [ "${1:-}" = "--inits" ]; then inits=$2; fi
bash tools/build.sh > /dev/null  # and tools/setup.sh: python3-matplotlib too
bin=${UAVCOV_BIN:-./build/uavcov}  # UAVCOV_BIN: a copy, when build/ is rebuilt meanwhile
out=docs/results-data/faults
mkdir -p "$out"
run() {  # name, then --set arguments
  local name=$1; shift
  for algo in miq mcq; do
    $bin eval --algo $algo --inits "$inits" --scenario scenarios/paper/rc50.yaml "$@" --json > "$out/$name-$algo-untrained.json"
    $bin eval --trained --algo $algo --inits "$inits" --scenario scenarios/paper/rc50.yaml "$@" --json > "$out/$name-$algo-trained.json"
  done
  echo "$name done" >&2
}
for p in 0 0.1 0.2 0.3 0.5 0.7; do run "loss-$p" --set "faults.links=[{loss: $p}]"; done
for d in 0.5 1 2 3 5; do run "delay-$d" --set "faults.links=[{delay: $d}]"; done
run partition --set "faults.partitions=[{groups: [[0], [1, 2]], start: 20, end: 80}]"
# A UAV lost 40 s into an untrained episode, with the cells only it knew covered again
# (recover) or not (keep).
for cells in recover keep; do
  for algo in miq mcq; do
    $bin eval --algo $algo --inits "$inits" --scenario scenarios/paper/rc50.yaml \
      --set "faults.processes=[{agent: 1, kill: {episode: 0, time: 40}}]" --set faults.lost_cells=$cells --json \
      > "$out/lost-$cells-$algo-untrained.json"
  done
done
$bin plot "$out" --out docs/figures  # the fault experiments' figures and table
