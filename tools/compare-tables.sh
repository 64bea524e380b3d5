#!/usr/bin/env bash
# The paired comparisons docs/results.md shows ("A strong planner ... and paired
# comparisons"), from the results committed in docs/results-data, with `uavcov compare`.
set -euo pipefail
cd "$(dirname "$0")/.."
P=docs/results-data/planner Q=docs/results-data/paper B=docs/results-data/baseline
c() { echo; echo "$1"; echo; shift; build/uavcov compare "$@" --by comm.radius --markdown; }
c "route against trained MI-Q, the paper's area:" $P:part=paper-area,safety.enabled=false $Q:algo=miq,kind=trained
c "route against trained MC-Q, the paper's area:" $P:part=paper-area,safety.enabled=false $Q:algo=mcq,kind=trained
c "route against the sweep, the paper's area:" $P:part=paper-area,safety.enabled=false $Q:algo=sweep
c "route against trained MI-Q, 100 m x 60 m:" $P:part=new-area $B:part=new-area-trained,algo=miq
c "route against trained MC-Q, 100 m x 60 m:" $P:part=new-area $B:part=new-area-trained,algo=mcq
c "route against the sweep, 100 m x 60 m:" $P:part=new-area $B:part=new-area,algo=sweep
c "trained against untrained MI-Q, the paper's area:" $Q:algo=miq,kind=trained $Q:algo=miq,kind=untrained
c "trained against untrained MC-Q, the paper's area:" $Q:algo=mcq,kind=trained $Q:algo=mcq,kind=untrained
