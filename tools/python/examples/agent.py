#!/usr/bin/env python3
"""An agent whose decisions are made in Python, flying in a fleet beside the C++ agents
(docs/python.md, "An agent in Python"):

    build/uavcov launch --scenario scenarios/paper/rc50.yaml --episodes 4 \\
        --wrap 'agent-1=/usr/bin/python3 tools/python/examples/agent.py'

`launch --wrap` appends the agent role's command line (the uavcov binary, `agent --id I`,
the scenario, domain, security and log options); uavcov.agent_main runs that role's process
(join, contract, ready, requests, answers, rewards, end: docs/architecture.md) with the
policy below choosing every case-1 decision of its untrained episodes. The policy is the
thesis' untrained MI-Q (Algorithm 6 on an all-zero table) in NumPy, so the fleet's result is
the one with the built-in agent, bit for bit (tests/python/test_outside_agent.py)."""
import os
import sys

import numpy as np

# The module beside the uavcov binary that launch names first: build/uavcov -> build/python.
if len(sys.argv) > 1:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[1])), "python"))
import uavcov  # noqa: E402

HORIZONTAL_VERTICAL = np.array([2, 4, 6, 8])
DIAGONAL = np.array([3, 5, 7, 9])


def policy(obs):
    """Horizontal or vertical actions of A'_i first, else the diagonal ones; the lowest."""
    mask = obs["action_mask"]
    for subset in (HORIZONTAL_VERTICAL, DIAGONAL):
        allowed = subset[mask[subset - 1] == 1]
        if allowed.size:
            return int(allowed.min())
    raise RuntimeError("asked with an empty A'_i")


if __name__ == "__main__":
    sys.exit(uavcov.agent_main(sys.argv[1:], policy))
