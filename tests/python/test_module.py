"""`import uavcov` against the CLI (docs/python.md): the same scenario and seed give the same
results (hash, T, Q checksums), bad input raises the CLI's errors, Q-tables round-trip.
Run by ctest (tests/CMakeLists.txt) as `python3 -m pytest tests/python` with
PYTHONPATH=build/python and UAVCOV_BIN=build/uavcov."""
import json
import os
import subprocess

import numpy as np
import pytest

import uavcov

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("UAVCOV_BIN", os.path.join(ROOT, "build", "uavcov"))
FIXED = os.path.join(ROOT, "scenarios", "paper", "fixed-start.yaml")
RC20 = os.path.join(ROOT, "scenarios", "paper", "rc20.yaml")


def cli(*args):
    out = subprocess.run([BIN, *args, "--json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def cli_error(*args):
    p = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    return p.stderr.strip()


def test_scenario_keys_and_values_as_the_cli_reads_them():
    s = uavcov.Scenario(RC20, ["agents.count=4"], seed="9")
    assert s["comm.radius"] == "20"
    assert s["agents.count"] == "4"
    assert s.seed == 9
    keys = cli("keys")
    names = [k["key"] for k in keys["keys"]] if isinstance(keys, dict) else [k["key"] for k in keys]
    assert s.keys() == names
    assert set(s.values()) == set(names)
    assert s.with_overrides(["comm.radius=30"])["comm.radius"] == "30"
    assert s["comm.radius"] == "20"  # unchanged
    assert s.hash == cli("episode", "--scenario", RC20, "--set", "agents.count=4", "--seed", "9")["scenario"]["hash"]
    with pytest.raises(KeyError, match="no scenario key 'comm.radus'"):
        s["comm.radus"]


@pytest.mark.parametrize("algo", ["mcq", "miq", "sweep", "route"])
def test_episode_equals_the_cli(algo):
    s = uavcov.Scenario(RC20)
    r = uavcov.episode(s, algo, init=3)
    c = cli("episode", "--scenario", RC20, "--algo", algo, "--init", "3")
    assert r["trajectory_hash"] == c["trajectory_hash"]
    assert r["T"] == c["T"]
    assert r["scenario"] == c["scenario"]
    n = 3
    assert r["positions"].shape == (r["ticks"], n, 2)
    assert r["targets"].shape == (r["ticks"], n, 2)
    assert r["covered_area"].shape == (r["ticks"],)
    assert np.all(np.diff(r["covered_area"]) >= 0)
    # The start is the initial condition's.
    assert np.array_equal(r["positions"][0], np.array([a["start"] for a in r["agents"]]))


def test_eval_untrained_and_trained_equal_the_cli():
    s = uavcov.Scenario(RC20)
    r = uavcov.eval(s, "miq", inits=5)
    c = cli("eval", "--scenario", RC20, "--algo", "miq", "--inits", "5")
    assert r["T_mean"] == c["T_mean"] and r["T_var"] == c["T_var"]
    assert [x["trajectory_hash"] for x in r["runs"]] == [x["trajectory_hash"] for x in c["runs"]]
    rt = uavcov.eval(s, "mcq", inits=3, trained=True, episodes=200)
    ct = cli("eval", "--scenario", RC20, "--algo", "mcq", "--inits", "3", "--trained", "--episodes", "200")
    assert rt["T"] == ct["T"]
    assert rt["untrained"] == ct["untrained"]


@pytest.mark.parametrize("algo,episodes", [("miq", 80), ("mcq", 0)])
def test_train_equals_the_cli_history_test_and_q_checksums(algo, episodes, tmp_path):
    s = uavcov.Scenario(FIXED)
    args = ["train", "--scenario", FIXED, "--algo", algo] + (["--episodes", str(episodes)] if episodes else [])
    c = cli(*args, "--save", str(tmp_path / "cli"))
    r = uavcov.train(s, algo, episodes=episodes, save=str(tmp_path / "py"))
    assert r["history"] == c["history"]
    assert r["T_final"] == c["T_final"]
    assert r["final"]["trajectory_hash"] == c["final"]["trajectory_hash"]
    assert r["q_checksums"] == c["q_checksums"]
    assert ",".join(t["checksum"] for t in r["q_tables"]) == c["q_checksums"]
    # Both saved the same tables, byte for byte.
    for name in sorted(os.listdir(tmp_path / "cli")):
        if name.endswith(".qt"):
            assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "py" / name).read_bytes()


def test_keep_best_is_reported_as_the_cli_reports_it():
    s = uavcov.Scenario(os.path.join(ROOT, "scenarios", "heldout", "area-80x50.yaml"), ["training.keep_best=true"])
    r = uavcov.train(s, "miq", episodes=60)
    assert r["keep_best"]["kept"] == "best"
    assert r["T_final"] <= r["T_untrained"]


@pytest.mark.parametrize("algo", ["miq", "mcq"])
def test_q_tables_load_and_save_in_the_project_format(algo, tmp_path):
    s = uavcov.Scenario(FIXED)
    r = uavcov.train(s, algo, episodes=40, save=str(tmp_path))
    t = uavcov.load_qtable(str(tmp_path / "agent-1.e40.qt"), s, algo, 1)
    assert t["header"]["episodes"] == 40 and t["header"]["agent"] == 1
    assert t["checksum"] == r["q_tables"][1]["checksum"]
    assert t["q"].shape == (t["keys"].shape[0], 9)
    # Written back from the arrays: the same table.
    out = str(tmp_path / "copy.qt")
    h = t["header"]
    assert uavcov.save_qtable(out, s, algo, 1, t["keys"], t["q"], t["allowed"], 40, h["training_ticks"], h["rng"],
                              t["experienced"], t["next"], t["next_allowed"]) == t["checksum"]
    again = uavcov.load_qtable(out, s, algo, 1)
    assert np.array_equal(again["q"], t["q"]) and np.array_equal(again["keys"], t["keys"])
    assert again["header"] == h
    # Every field of every row round-trips: the file is the one the training wrote, byte for byte.
    assert (tmp_path / "agent-1.e40.qt").read_bytes() == open(out, "rb").read()
    # A NaN is refused, naming the row.
    bad = t["q"].copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match="row 2 holds a value that is not finite"):
        uavcov.save_qtable(out, s, algo, 1, t["keys"], bad, t["allowed"])
    with pytest.raises(ValueError, match=r"keys: expected shape"):
        uavcov.save_qtable(out, s, algo, 1, t["keys"][:, :1], t["q"], t["allowed"])
    wrong = t["allowed"].copy()
    wrong[0] = 1  # bit 0 is no action
    with pytest.raises(ValueError, match="row 0 names no action"):
        uavcov.save_qtable(out, s, algo, 1, t["keys"], t["q"], wrong)
    # Another scenario's file is refused as the CLI refuses it.
    with pytest.raises(uavcov.QTableFileError):
        uavcov.load_qtable(str(tmp_path / "agent-1.e40.qt"), uavcov.Scenario(RC20), algo, 1)


def test_bad_input_raises_the_cli_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("comm:\n  radius: -5\n")
    msg = cli_error("episode", "--scenario", str(bad))
    with pytest.raises(uavcov.ScenarioError) as e:
        uavcov.Scenario(str(bad))
    assert str(e.value) in msg
    assert "comm.radius" in str(e.value) and "bad.yaml:2" in str(e.value)
    with pytest.raises(uavcov.ScenarioError, match="unknown"):
        uavcov.Scenario(None, ["comm.radis=3"])
    with pytest.raises(uavcov.ScenarioError, match="not a decimal count"):
        uavcov.Scenario(None, [], seed="-1")
    with pytest.raises(uavcov.ScenarioError, match="route"):
        uavcov.episode(uavcov.Scenario(), "dqn")
    with pytest.raises(uavcov.ScenarioError):
        uavcov.train(uavcov.Scenario(), "sweep")
    assert issubclass(uavcov.ScenarioError, ValueError)
