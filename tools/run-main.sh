#!/usr/bin/env bash
# The main job: the thesis' scenario at r_c = 50 m as a fleet of processes on this host over
# Fast DDS (world, coordinator, 3 agents): MI-Q trained by the agent processes; prints the
# untrained and trained T; the full result goes to out/fleet-rc50/result.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
./build/uavcov launch scenarios/paper/rc50.yaml --algo miq --train --out out/fleet-rc50 "$@"
