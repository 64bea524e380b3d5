#!/usr/bin/env bash
# The main job: the thesis' scenario at r_c = 50 m, one untrained episode, printing T and
# writing the trajectory to out/paper-rc50/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
./build/uavcov episode --scenario scenarios/paper/rc50.yaml --out out/paper-rc50 "$@"
