#!/usr/bin/env python3
"""Train a small policy in Python against uavcov.ParallelEnv and compare it with the
built-in methods on the same 100 initial conditions (docs/python.md, "A policy trained in
Python").

    PYTHONPATH=build/python /usr/bin/python3 tools/python/examples/train_tabular.py \\
        [--episodes 3000] [--out docs/results-data/python-example]

The policy: one NumPy table shared by every UAV (parameter sharing), over a compact local
state, the agent's γ point and A'_i (its action mask), learned with MI-Q's episodic rule
(5.10): Q(s, a) <- max(Q(s, a), R(T)) for the pairs of the episode, epsilon-greedy with a
decaying epsilon. Unlike the thesis, which trains one team per initial condition, it trains
on initial conditions of other seeds (seed 1000 on) and is tested greedily on the 100 of the
scenario's seed, so it is a policy that generalises, not one fitted to each start. Writes
result.json and figures (learning curve, T per method) to --out."""
import argparse
import json
import os
import sys
import time

import numpy as np

import uavcov


def state_of(obs, cols):
    cell = int(obs["current"][0]) * cols + int(obs["current"][1])
    mask = int(np.dot(obs["action_mask"], 1 << np.arange(9)))
    return cell * 512 + mask


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default=None, help="scenario file (default: the thesis' settings, r_c = 50 m)")
    ap.add_argument("--episodes", type=int, default=3000, help="training episodes")
    ap.add_argument("--inits", type=int, default=100, help="initial conditions of the test")
    ap.add_argument("--out", default=None, help="folder for result.json and figures")
    a = ap.parse_args()

    s = uavcov.Scenario(a.scenario)
    env = uavcov.ParallelEnv(s)
    cols = env.observation_space("uav_0")["map"][0][1]
    cells = env.observation_space("uav_0")["map"][0][0] * cols
    Q = np.zeros((cells * 512, 10))  # actions 1..9 at columns 1..9
    rng = np.random.default_rng(7)

    def act(obs, eps):
        key = state_of(obs, cols)
        allowed = np.flatnonzero(obs["action_mask"]) + 1
        if eps > 0 and rng.random() < eps:
            return key, int(rng.choice(allowed))
        q = Q[key, allowed]
        return key, int(allowed[np.flatnonzero(q == q.max())[0]])

    def episode(eps, **reset):
        obs, _ = env.reset(**reset)
        pairs = []
        while env.agents:
            actions = {}
            for agent in env.agents:
                key, action = act(obs[agent], eps)
                pairs.append((key, action))
                actions[agent] = action
            obs, rewards, terms, truncs, infos = env.step(actions)
        R = next(iter(rewards.values())) if rewards else 0.0
        return env.result, pairs, R

    t0 = time.time()
    curve = []
    for k in range(a.episodes):
        eps = max(0.05, 1.0 - k / (0.7 * a.episodes))
        r, pairs, R = episode(eps, seed=1000 + k % 200, options={"init": 0})
        for key, action in pairs:
            Q[key, action] = max(Q[key, action], R)
        curve.append(r["T"])
    train_s = time.time() - t0

    test = [episode(0.0, options={"init": i})[0]["T"] for i in range(a.inits)]
    methods = {"python tabular (greedy)": test}
    for algo in ("miq", "sweep", "route"):
        methods[f"{algo} (untrained)" if algo == "miq" else algo] = uavcov.eval(s, algo, inits=a.inits)["T"]
    summary = {m: {"T_mean": float(np.mean(v)), "T_var": float(np.var(v))} for m, v in methods.items()}
    wins = int(np.sum(np.array(test) < np.array(methods["miq (untrained)"])))
    result = {"episodes": a.episodes, "train_s": train_s, "inits": a.inits, "summary": summary,
              "wins_vs_untrained_miq": wins, "curve": curve, "T": methods, "build": uavcov.build_id(),
              "scenario": {"hash": s.hash, "file": s.path}}
    for m, v in summary.items():
        print(f"{m:28s} T mean {v['T_mean']:7.2f} s  var {v['T_var']:7.1f}")
    print(f"trained {a.episodes} episodes in {train_s:.0f} s; beats untrained MI-Q on {wins} of {a.inits} starts")
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        with open(os.path.join(a.out, "result.json"), "w") as f:
            json.dump(result, f)
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (c, b) = plt.subplots(1, 2, figsize=(11, 4))
        w = 50
        smooth = np.convolve(curve, np.ones(w) / w, mode="valid")
        c.plot(np.arange(len(curve)), curve, color="0.8", lw=0.5, label="T per episode")
        c.plot(np.arange(w - 1, len(curve)), smooth, color="tab:blue", label=f"mean of {w}")
        c.set_xlabel("training episode")
        c.set_ylabel("T (s)")
        c.set_title("training (epsilon-greedy, other seeds' starts)")
        c.legend()
        b.boxplot(list(methods.values()), labels=[m.replace(" (", "\n(") for m in methods])
        b.set_ylabel("T (s)")
        b.set_title(f"{a.inits} initial conditions of seed {s.seed}")
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(os.path.join(a.out, f"python-tabular.{ext}"), dpi=110)


if __name__ == "__main__":
    main()
