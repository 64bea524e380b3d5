#!/usr/bin/env bash
# Reproduces the thesis' chapter 6 in-process: every figure's data into docs/results-data/, then the
# plots and tables into docs/figures/. About 5 minutes on one core of this machine.
#   bash tools/reproduce.sh [--inits K]     (K initial conditions per r_c, default 100)
set -euo pipefail
cd "$(dirname "$0")/.."
inits=100
if [ "${1:-}" = "--inits" ]; then inits=$2; fi
bash tools/build.sh >/dev/null  # and tools/setup.sh: python3-matplotlib too
bin=./build/uavcov
out=docs/results-data
mkdir -p "$out"

# Figures 6.1 / 6.2: untrained vs trained trajectories and covered-area curves, r_c = 50 m,
# from the fixed initial positions of §6.2.3.
for algo in mcq miq; do
  $bin train --algo $algo --scenario scenarios/paper/fixed-start.yaml --out "$out/fig61-$algo" --json \
    > "$out/fig61-$algo.json"
done

# Figures 6.3 / 6.4: T mean and variance over K initial conditions, r_c = 10 ... 60 m, four methods.
# The thesis raises c1_T to 1.60 for MC-Q at r_c = 10 m (§6.2.2).
for rc in 10 20 30 40 50 60; do
  extra=()
  [ "$rc" = 10 ] && extra=(--set reward.c1_T=1.6)
  $bin eval --trained --algo mcq --inits "$inits" --scenario scenarios/paper/rc$rc.yaml "${extra[@]}" --json \
    > "$out/eval-mcq-rc$rc.json"
  $bin eval --trained --algo miq --inits "$inits" --scenario scenarios/paper/rc$rc.yaml --json \
    > "$out/eval-miq-rc$rc.json"
  echo "r_c = $rc m done" >&2
done

# Convergence (Figures 6.4 / 6.5 of §6.2.3): T per iteration from the fixed initial positions.
for rc in 20 40 60; do
  for algo in mcq miq; do
    $bin train --algo $algo --scenario scenarios/paper/fixed-start.yaml --set comm.radius=$rc --json \
      > "$out/conv-$algo-rc$rc.json"
  done
done

/usr/bin/python3 tools/plot_results.py "$out" docs/figures
