#!/usr/bin/env bash
# Builds uavcov and runs every test (CTest over the Catch2 test cases).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
# Foxglove's own TypeScript readers of MCAP, for the recording tests (tests/mcap_reader), and
# a DevTools client that drives headless Chromium, for the viewer's (tests/browser).
(cd tests/mcap_reader && npm ci --no-audit --no-fund --loglevel=error)
(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
ctest --test-dir build --output-on-failure -j "$(nproc)"
