#!/usr/bin/env bash
# Draws every figure the docs show again, with `uavcov plot`, from the results committed in
# docs/results-data (a test checks that each figure docs/*.md names is among what this writes):
#   paper/          scenarios/batches/paper.yaml (tools/reproduce.sh)  -> docs/figures/fig6*.png, tables.md
#   faults/         tools/fault_experiments.sh                          -> docs/figures/faults_*.png, faults_tables.md
#   baseline/       scenarios/batches/baseline.yaml                     -> docs/results-data/baseline/figures/
#   planner/        scenarios/batches/planner.yaml                      -> docs/results-data/planner/figures/
#   fleet-faulted/  launch --scenario scenarios/faults/recorded.yaml --out  -> docs/figures/fleet-faulted/
#   python-example/ tools/python/examples/train_tabular.py --out         -> docs/results-data/python-example/
# The screenshots of `uavcov view` come from tools/view-screenshots.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
# With a folder: everything goes there instead (baseline's into FOLDER/baseline).
out=${1:-docs/figures}
baseline=docs/results-data/baseline/figures
planner=docs/results-data/planner/figures
python_example=docs/results-data/python-example
if [ $# -gt 0 ]; then baseline=$1/baseline; planner=$1/planner; python_example=$1/python-example; fi
bin=build/uavcov
$bin plot docs/results-data/paper --out "$out"
$bin plot docs/results-data/faults --out "$out"
$bin plot docs/results-data/baseline --out "$baseline"
$bin plot docs/results-data/planner --out "$planner"
$bin plot docs/results-data/fleet-faulted --out "$out/fleet-faulted"
# Drawn by the example itself (NumPy and matplotlib; the module is not needed to draw).
/usr/bin/python3 tools/python/examples/train_tabular.py --plot docs/results-data/python-example --out "$python_example"
