#!/usr/bin/env bash
# Regenerates the screenshots of `uavcov view` in docs/figures: a live, faulted fleet in
# training (view-live.png) and a recording's trained episode paused mid-flight
# (view-recording.png), taken in headless Chromium (tests/browser/page.mjs).
# Needs a build (tools/build.sh) and `npm ci` in tests/browser.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/uavcov
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2> /dev/null || true; rm -rf "$tmp"' EXIT
# Live: a training of the faulted scenario; the page after 9 s of it.
port=18347
# 100 simulated seconds per second (network.pace): the map shows an episode under way.
$bin launch --scenario scenarios/faults/recorded.yaml --train --train-episodes 3000 --view $port --set network.pace=100 --json \
  > "$tmp/launch.json" 2> "$tmp/launch.err" &
for _ in $(seq 100); do grep -q "watch the run at" "$tmp/launch.err" && break; sleep 0.1; done
sleep 9
(cd tests/browser && node page.mjs "http://127.0.0.1:$port/" 20000 "$OLDPWD/docs/figures/view-live.png" > /dev/null)
kill -INT %1 2> /dev/null || true
wait || true
# A recording: the trained test episode of a short training, at tick 150.
$bin train --scenario scenarios/faults/recorded.yaml --algo miq --episodes 30 --record "$tmp/run.mcap" > /dev/null 2>&1
(cd "$tmp" && exec "$OLDPWD/$bin" view run.mcap --port $((port + 1)) > /dev/null 2>&1) &
sleep 1.5
last=$(curl -s "http://127.0.0.1:$((port + 1))/api/state" | python3 -c 'import json,sys; print(json.load(sys.stdin)["info"]["episodes"][-1]["episode"])')
(cd tests/browser && node page.mjs "http://127.0.0.1:$((port + 1))/?episode=$last&tick=150" 20000 "$OLDPWD/docs/figures/view-recording.png" > /dev/null)
echo "view-screenshots: docs/figures/view-live.png, docs/figures/view-recording.png"
