"""An agent process whose decisions are made in Python (tools/python/examples/agent.py) flies
in a launched fleet beside C++ agents, and the fleet's result is the built-in one's. A fleet
test: ctest runs it as python_fleet (label fleet)."""
import json
import os
import subprocess

import uavcov

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("UAVCOV_BIN", os.path.join(ROOT, "build", "uavcov"))
AGENT = os.path.join(ROOT, "tools", "python", "examples", "agent.py")
RC50 = os.path.join(ROOT, "scenarios", "paper", "rc50.yaml")


def launch(*args):
    p = subprocess.run(["timeout", "240", BIN, "launch", *args, "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout)


def counting_agent(tmp_path):
    """agent.py, counting the decisions its Python policy made into a file at exit."""
    count = tmp_path / "calls"
    src = open(AGENT).read().replace('if __name__ == "__main__":', f"""CALLS = []
_policy = policy


def policy(obs):
    CALLS.append(obs["tick"])
    return _policy(obs)


import atexit  # noqa: E402
atexit.register(lambda: open({str(count)!r}, "w").write(str(len(CALLS))))

if __name__ == "__main__":""")
    path = tmp_path / "counting_agent.py"
    path.write_text(src)
    return path, count


def test_a_python_agent_flies_beside_cpp_agents_and_gives_the_builtin_result(tmp_path):
    out = tmp_path / "fleet"
    agent, count = counting_agent(tmp_path)
    j = launch("--scenario", RC50, "--episodes", "3", "--out", str(out),
               "--wrap", f"agent-1=/usr/bin/python3 {agent}")
    ref = uavcov.eval(uavcov.Scenario(RC50), "miq", inits=3)
    assert [r["trajectory_hash"] for r in j["runs"]] == [r["trajectory_hash"] for r in ref["runs"]]
    assert j["T_mean"] == ref["T_mean"]
    # Agent 1's decisions were the Python policy's: it made every case-1 choice of 3 episodes.
    assert int(count.read_text()) > 30
    assert all(p["exit"]["cause"] == "ok" for p in j["processes"])


def test_a_python_policy_that_breaks_the_rules_is_named(tmp_path):
    bad = tmp_path / "bad_agent.py"
    bad.write_text(open(AGENT).read().replace("return int(allowed.min())", "return 1"))
    assert "return 1" in bad.read_text()
    p = subprocess.run(["timeout", "240", BIN, "launch", "--scenario", RC50, "--episodes", "1", "--out", str(tmp_path / "f"),
                        "--wrap", f"agent-0=/usr/bin/python3 {bad}"], capture_output=True, text=True)
    assert p.returncode != 0
    log = (tmp_path / "f" / "logs" / "agent-0.log").read_text()
    assert "the Python policy of agent 0" in log and "is not one of its restricted actions" in log
