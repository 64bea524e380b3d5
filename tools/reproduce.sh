#!/usr/bin/env bash
# Reproduces the thesis' chapter 6 in-process: `uavcov batch scenarios/batches/paper.yaml`
# into docs/results-data/paper, then the plots and tables of docs/results.md into
# docs/figures. 10 minutes on the 2 cores of the development machine.
#   bash tools/reproduce.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh >/dev/null  # and tools/setup.sh: python3-matplotlib too
bin=./build/uavcov
out=docs/results-data/paper
rm -rf "$out"
$bin batch scenarios/batches/paper.yaml --out "$out"
$bin plot "$out" --out docs/figures  # the paper batch: the thesis' figures and tables
