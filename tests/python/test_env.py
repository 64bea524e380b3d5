"""The step-wise environment, uavcov.ParallelEnv (docs/python.md): a policy written in Python
flies the engine's episode; choosing what the built-in policy chooses gives the in-process
episode bit for bit, alone or mixed with built-in agents in one team."""
import os

import numpy as np
import pytest

import uavcov

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PAPER = lambda rc: os.path.join(ROOT, "scenarios", "paper", f"rc{rc}.yaml")  # noqa: E731


def untrained_miq(obs):
    """Algorithm 6 on an all-zero table, in NumPy: the horizontal or vertical actions of A'_i
    first, else the diagonal ones; ties to the lowest action (decision.tie_break)."""
    mask = obs["action_mask"]
    for subset in ((2, 4, 6, 8), (3, 5, 7, 9)):
        allowed = [a for a in subset if mask[a - 1]]
        if allowed:
            return min(allowed)
    raise AssertionError("a decision is asked only when A'_i is not empty")


def fly(env, policy, **reset):
    obs, infos = env.reset(**reset)
    steps = 0
    total = {a: 0.0 for a in env.possible_agents}
    while env.agents:
        assert set(obs) == set(env.agents)
        actions = {a: policy(env, a, obs[a]) for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        for a, r in rewards.items():
            total[a] += r
        steps += 1
    assert all(terms.values()) and not any(truncs.values())
    fly.final_infos = infos
    return env.result, steps, total


@pytest.mark.parametrize("rc", [20, 50])
def test_a_numpy_policy_flies_the_in_process_episode_bit_for_bit(rc):
    s = uavcov.Scenario(PAPER(rc))
    env = uavcov.ParallelEnv(s)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2"]
    for init in range(4):
        r, steps, _ = fly(env, lambda e, a, o: untrained_miq(o), options={"init": init, "episode": 0})
        ref = uavcov.episode(s, "miq", init=init, records=False)
        assert r["trajectory_hash"] == ref["trajectory_hash"]
        assert r["T"] == ref["T"]
        assert steps > 10


def test_the_builtin_policies_plugged_in_through_python_equal_their_episodes():
    s = uavcov.Scenario(PAPER(50))
    for algo in ("mcq", "miq"):
        env = uavcov.ParallelEnv(s)
        r, _, _ = fly(env, lambda e, a, o: e.builtin(a, algo), options={"init": 2})
        assert r["trajectory_hash"] == uavcov.episode(s, algo, init=2, records=False)["trajectory_hash"]


def test_python_and_builtin_agents_mix_in_one_team():
    s = uavcov.Scenario(PAPER(30))
    env = uavcov.ParallelEnv(s, python_agents=[1], others="miq")
    assert env.possible_agents == ["uav_1"]
    r, _, _ = fly(env, lambda e, a, o: untrained_miq(o), options={"init": 5})
    assert r["trajectory_hash"] == uavcov.episode(s, "miq", init=5, records=False)["trajectory_hash"]
    # Beside learning MI-Q agents: the learners learn across resets, deterministically.
    runs = []
    for _ in range(2):
        env = uavcov.ParallelEnv(s, python_agents=[0], others="miq", mode="learning")
        Ts = [fly(env, lambda e, a, o: untrained_miq(o), options={"init": 0})[0]["T"] for _ in range(5)]
        runs.append((Ts, env.team_checksums()))
    assert runs[0] == runs[1]
    assert runs[0][1][0] == "" and all(runs[0][1][1:])


def test_observations_rewards_and_spaces():
    s = uavcov.Scenario(PAPER(50))
    env = uavcov.ParallelEnv(s, shaping=0.5)
    obs, infos = env.reset(options={"init": 1})
    space = env.observation_space("uav_0")
    for a in env.agents:
        for key, (shape, dtype) in space.items():
            value = np.asarray(obs[a][key])
            assert value.shape == tuple(shape), key
            assert value.dtype == np.dtype(dtype), key
        assert infos[a]["reason"] in ("reached", "conflict")
    assert env.action_space("uav_0") == {"n": 9, "start": 1}
    assert space["map"][0] == (8, 8)
    r, _, total = fly(env, lambda e, a, o: untrained_miq(o), options={"init": 1})
    # The shaping telescopes to 0.5 per cell of the agent's own final map; R(T) comes on top.
    R = r["R"]
    assert R > 0
    for a in env.possible_agents:
        cells = fly.final_infos[a]["map_cells"]
        assert 32 < cells <= 64
        assert total[a] == pytest.approx(R + 0.5 * cells, abs=1e-9)
    assert r["covered"]


def test_bad_actions_and_calls_are_refused_naming_what():
    s = uavcov.Scenario(PAPER(50))
    env = uavcov.ParallelEnv(s)
    with pytest.raises(RuntimeError, match="no decision is asked"):
        env.step({})
    obs, _ = env.reset()
    a = env.agents[0]
    bad = next(x for x in range(1, 10) if not obs[a]["action_mask"][x - 1])
    actions = {b: untrained_miq(obs[b]) for b in env.agents}
    actions[a] = bad
    with pytest.raises(ValueError, match=f"agent {a[4:]} at tick {obs[a]['tick']}: action {bad} is not one of its restricted actions"):
        env.step(actions)
    with pytest.raises(ValueError, match="no action for"):
        env.step({})
    with pytest.raises(ValueError, match="which is asked none now"):
        env.step({**{b: untrained_miq(obs[b]) for b in env.agents}, "uav_9": 2})
    with pytest.raises(KeyError, match="no agent 'uav_7'"):
        env.action_space("uav_7")
    with pytest.raises(ValueError, match="python_agents: agent 3 does not exist"):
        uavcov.ParallelEnv(s, python_agents=[3])
    with pytest.raises(ValueError, match="does not learn"):
        uavcov.ParallelEnv(s, others="sweep", mode="learning")
    # The refused steps left the decisions asked: the episode goes on, to the untrained one.
    while env.agents:
        obs, *_ = env.step({b: untrained_miq(obs[b]) for b in env.agents})
    assert env.result["trajectory_hash"] == uavcov.episode(s, "miq", records=False)["trajectory_hash"]


def test_a_reset_abandons_an_episode_in_flight():
    s = uavcov.Scenario(PAPER(50))
    env = uavcov.ParallelEnv(s)
    obs, _ = env.reset(options={"init": 3})
    for _ in range(5):
        obs, *_ = env.step({a: untrained_miq(obs[a]) for a in env.agents})
    r, _, _ = fly(env, lambda e, a, o: untrained_miq(o), options={"init": 3, "episode": 0})
    assert r["trajectory_hash"] == uavcov.episode(s, "miq", init=3, records=False)["trajectory_hash"]
    env.reset()
    env.close()
    assert env.agents == []
