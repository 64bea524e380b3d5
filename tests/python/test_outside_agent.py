"""Agent processes written in Python fly in a launched fleet beside C++ agents, and the fleet's
result is the built-in one's: tools/python/examples/agent.py (a NumPy policy in the C++ agent
role) and tools/python/examples/bus_agent.py (the whole fleet protocol in Python, over
uavcov.dds and uavcov.cdr). A fleet test: ctest runs it as python_fleet (label fleet)."""
import json
import os
import re
import subprocess
import time

import pytest

import uavcov

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("UAVCOV_BIN", os.path.join(ROOT, "build", "uavcov"))
AGENT = os.path.join(ROOT, "tools", "python", "examples", "agent.py")
BUS_AGENT = os.path.join(ROOT, "tools", "python", "examples", "bus_agent.py")
RC50 = os.path.join(ROOT, "scenarios", "paper", "rc50.yaml")
RESTART = os.path.join(ROOT, "scenarios", "faults", "restart.yaml")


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


def fly_beside_cpp_agents(tmp_path, agent):
    """Three untrained episodes of the thesis' fleet with `agent` as agent 1: the in-process ones."""
    out = tmp_path / "fleet"
    j = launch("--scenario", RC50, "--episodes", "3", "--out", str(out),
               "--wrap", f"agent-1=/usr/bin/python3 {agent}")
    ref = uavcov.eval(uavcov.Scenario(RC50), "miq", inits=3)
    assert [r["trajectory_hash"] for r in j["runs"]] == [r["trajectory_hash"] for r in ref["runs"]]
    assert j["T_mean"] == ref["T_mean"]
    assert all(p["exit"]["cause"] == "ok" for p in j["processes"])
    return out


def test_a_python_agent_flies_beside_cpp_agents_and_gives_the_builtin_result(tmp_path):
    agent, count = counting_agent(tmp_path)
    fly_beside_cpp_agents(tmp_path, agent)
    # Agent 1's decisions were the Python policy's: it made every case-1 choice of 3 episodes.
    assert int(count.read_text()) > 30


def test_a_python_policy_that_breaks_the_rules_is_named(tmp_path):
    bad = tmp_path / "bad_agent.py"
    bad.write_text(open(AGENT).read().replace("return int(allowed.min())", "return 1"))
    assert "return 1" in bad.read_text()
    p = subprocess.run(["timeout", "240", BIN, "launch", "--scenario", RC50, "--episodes", "1", "--out", str(tmp_path / "f"),
                        "--wrap", f"agent-0=/usr/bin/python3 {bad}"], capture_output=True, text=True)
    assert p.returncode != 0
    log = (tmp_path / "f" / "logs" / "agent-0.log").read_text()
    assert "the Python policy of agent 0" in log and "is not one of its restricted actions" in log


def counting_bus_agent(tmp_path):
    """bus_agent.py, counting the requests it answered into a file at exit."""
    count = tmp_path / "answered"
    src = open(BUS_AGENT).read().replace('if __name__ == "__main__":', f"""ANSWERED = []
_handle = Agent.handle


def handle(self, m, participant, bound):
    done = _handle(self, m, participant, bound)
    if done and self.run and m["header"]["run"] == self.run:
        ANSWERED.append(m["header"]["tick"])
    return done


Agent.handle = handle
import atexit  # noqa: E402
atexit.register(lambda: open({str(count)!r}, "w").write(str(len(ANSWERED))))

if __name__ == "__main__":""")
    path = tmp_path / "examples" / "counting_bus_agent.py"
    path.parent.mkdir()
    path.write_text(src)
    (tmp_path / "examples" / "agent.py").write_text(open(AGENT).read())
    return path, count


def test_an_agent_whose_protocol_is_python_flies_beside_cpp_agents_with_the_builtin_result(tmp_path):
    agent, count = counting_bus_agent(tmp_path)
    out = fly_beside_cpp_agents(tmp_path, agent)
    # Agent 1 was the Python process: its log, and the decisions it answered.
    log = (out / "logs" / "agent-1.log").read_text()
    assert "protocol in Python" in log and "run over" in log
    assert int(count.read_text()) > 30


@pytest.mark.parametrize("scenario, algo, wrapped", [(RC50, "miq", "agent"), (RESTART, "miq", "agent"),
                                                     (RC50, "mcq", "agent"), (RC50, "mcq", "agent-1")])
def test_a_fleet_of_python_protocol_agents_trains_as_the_builtin_agents(tmp_path, scenario, algo, wrapped):
    """MI-Q: the thesis' fleet, and the same with agent 1 killed in episode 5 and started again
    in episode 8 (a new Python process joining the run under way with an empty table). MC-Q:
    the neighbours' ξ exchanged over the ξ topics, among Python agents only, and between one
    Python agent and two C++ agents."""
    save = tmp_path / "ckpt"
    j = launch("--scenario", scenario, "--algo", algo, "--train", "--train-episodes", "30", "--save", str(save),
               "--out", str(tmp_path / "f"), "--wrap", f"{wrapped}=/usr/bin/python3 {BUS_AGENT}")
    p = subprocess.run([BIN, "train", "--scenario", scenario, "--algo", algo, "--episodes", "30", "--json"],
                       capture_output=True, text=True)
    ref = json.loads(p.stdout)
    for key in ("T_untrained", "T_best", "T_final", "q_checksums", "history", "lost_agents"):
        assert j[key] == ref[key], key
    if scenario == RESTART:
        exits = {f.name: json.loads(f.read_text()) for f in (tmp_path / "f" / "logs").glob("agent-1*.exit.json")}
        assert exits["agent-1.exit.json"]["cause"] == "scripted-kill"
        assert exits["agent-1-restart1.exit.json"]["cause"] == "ok"
    # The checkpoint the coordinator asked for: each agent's table, as the in-process one.
    for i, want in enumerate(ref["q_checksums"].split(",")):
        tables = sorted(save.glob(f"agent-{i}.e*.qt"))
        assert tables, list(save.iterdir())
        assert uavcov.load_qtable(str(tables[-1]), uavcov.Scenario(scenario), algo, i)["checksum"] == want


def test_a_python_protocol_agent_refuses_bad_input_in_one_line(tmp_path):
    p = subprocess.run(["/usr/bin/python3", BUS_AGENT, BIN, "agent", "--id", "7", "--insecure",
                        "--scenario", RC50, "--exit-record", str(tmp_path / "exit.json")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "--id: agent 7 does not exist (agents.count = 3)" in p.stderr
    assert json.loads((tmp_path / "exit.json").read_text())["cause"] == "bad-input"
    p = subprocess.run(["/usr/bin/python3", BUS_AGENT, BIN, "agent", "--id", "0", "--insecure", "--scenario", RC50,
                        "--set", "comm.radius=-1"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "comm.radius" in p.stderr


def test_without_security_a_forger_on_its_topic_ends_the_run_naming_it(tmp_path):
    """The admission of the Python agent: a participant outside the run writing requests to it
    as the world is refused, and without DDS Security the run cannot vouch for its result."""
    out = tmp_path / "fleet"
    fleet = subprocess.Popen([BIN, "launch", "--scenario", RC50, "--episodes", "2000",
                              "--set", "security.enabled=false", "--out", str(out),
                              "--wrap", f"agent-1=/usr/bin/python3 {BUS_AGENT}"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    said = []
    while not any(" processes started" in line for line in said):  # "domain 49: 5 processes started; ..."
        line = fleet.stderr.readline()
        assert line, "".join(said)
        said.append(line)
    domain = int(re.search(r"domain (\d+): \d+ processes started", said[-1]).group(1))
    forger = uavcov.dds.Participant(domain, uavcov.Scenario(RC50, ["security.enabled=false"]), "forger")
    w = forger.writer("uavcov_decision_request_1")
    types = uavcov.cdr.Types.from_file()
    forged = {"header": {"run": 1, "episode": 0, "tick": 5, "sender": -1}, "agent": 1, "round": 0, "reason": 0,
              "x": 1.0, "y": 1.0, "coverings": [0] * 10, "arrival_coverings": -1, "alive": [7], "neighbours": []}
    try:
        t0 = time.monotonic()
        while fleet.poll() is None and time.monotonic() - t0 < 120:
            if w.matched:
                w.write(types.encode("uavcov::msg::DecisionRequest", forged))
            time.sleep(0.02)
        _, err = fleet.communicate(timeout=60)
        err = "".join(said) + err
    finally:
        if fleet.poll() is None:
            fleet.kill()
    assert fleet.returncode == 2, err[-2000:]  # bad input: the run cannot vouch for its result
    record = json.loads((out / "logs" / "agent-1.exit.json").read_text())
    assert record["cause"] == "bad-input" and record["status"] == 2
    assert "not a member of this run" in record["message"]
    assert f"participant {forger.prefix.hex()[:8]}" in record["message"]
    assert "agent 1" in err
