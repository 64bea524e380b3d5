"""uavcov for Python (docs/python.md): the in-process engine of uavcov's common/ core.

    PYTHONPATH=build/python python3 -c "import uavcov; print(uavcov.episode(uavcov.Scenario())['T'])"

Scenarios are loaded and checked as the CLI loads them (`Scenario(path, overrides, seed)`);
`episode`, `eval` and `train` return the dicts `uavcov episode|eval|train --json` print, with
NumPy arrays for per-tick records and Q-tables. Errors are the CLI's: `ScenarioError` and
`QTableFileError` (both ValueError) name the file, line, key and value.
"""
from ._core import (  # noqa: F401
    AgentBrain,
    ParallelEnv,
    QTableFileError,
    Scenario,
    ScenarioError,
    agent_main,
    build_id,
    dds,
    episode,
    eval,
    load_qtable,
    save_qtable,
    train,
)
from . import cdr  # noqa: F401,E402  (the fleet's types in plain Python: uavcov.cdr.Types)

ALGORITHMS = ("mcq", "miq", "sweep", "route")
