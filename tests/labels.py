#!/usr/bin/env python3
"""Every CTest test has exactly one of the labels unit, fleet, host and a time-out of its own
(README, "Tests"). Reads `ctest --show-only=json-v1` of the build folder given."""
import json
import subprocess
import sys

out = subprocess.run(["ctest", "--test-dir", sys.argv[1], "--show-only=json-v1"], check=True,
                     capture_output=True, text=True).stdout
bad = []
for t in json.loads(out)["tests"]:
    props = {p["name"]: p["value"] for p in t.get("properties", [])}
    labels = props.get("LABELS", [])
    if len(labels) != 1 or labels[0] not in ("unit", "fleet", "host"):
        bad.append(f"{t['name']}: labels {labels}")
    if not props.get("TIMEOUT"):
        bad.append(f"{t['name']}: no TIMEOUT")
print("\n".join(bad) if bad else "every test has one label and a time-out")
sys.exit(1 if bad else 0)
