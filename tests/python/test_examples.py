"""The training example (tools/python/examples/train_tabular.py, docs/python.md) runs end to
end on a small budget: it writes its result and figure, its built-in columns are the module's
own evaluations, and its greedy test flies the best episode its training found."""
import json
import os
import subprocess
import sys

import numpy as np

import uavcov

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLE = os.path.join(ROOT, "tools", "python", "examples", "train_tabular.py")


def test_train_tabular_small(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, EXAMPLE, "--episodes", "20", "--inits", "3", "--out", str(out)],
                       capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"), timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    r = json.load(open(out / "result.json"))
    assert (out / "python-tabular.png").stat().st_size > 0
    assert r["episodes"] == 20 and r["inits"] == 3
    s = uavcov.Scenario(None)
    assert r["scenario"]["hash"] == s.hash
    assert r["build"] == uavcov.build_id()
    ev = uavcov.eval(s, "miq", inits=3)
    assert r["T"]["MI-Q, untrained"] == list(ev["T"])
    assert r["T"]["sweep"] == list(uavcov.eval(s, "sweep", inits=3)["T"])
    assert r["T"]["MC-Q, untrained"] == list(uavcov.eval(s, "mcq", inits=3)["T"])
    assert r["T"]["MC-Q (built-in), trained"] == list(uavcov.eval(s, "mcq", inits=3, trained=True, episodes=20)["T"])
    tested = r["T"]["Python tabular, trained"]
    assert len(tested) == 3 and all(len(c) == 20 for c in r["curves"])
    # MI-Q's episodic rule keeps each pair's best R(T): greedily, the team flies its best episode.
    assert tested == [min(c) for c in r["curves"]]
    assert all(T >= 131.25 for T in tested)
    d = np.array(tested) - np.array(r["T"]["MI-Q, untrained"])
    assert r["paired"]["MI-Q, untrained"]["wins"] == int(np.sum(d < 0))
    assert "the Python policy beats untrained MI-Q" in p.stdout
