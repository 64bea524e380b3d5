#!/usr/bin/env bash
# Configures and builds uavcov into build/ (Release). Binaries: build/uavcov, build/uavcov_tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
