#!/usr/bin/env bash
# Builds uavcov and runs every test (CTest over the Catch2 test cases).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"
