#!/usr/bin/env python3
"""Train a small policy in Python against uavcov.ParallelEnv and compare it with the
built-in methods on the same initial conditions (docs/python.md, "A policy trained in
Python").

    PYTHONPATH=build/python /usr/bin/python3 tools/python/examples/train_tabular.py \\
        [--episodes 300] [--inits 100] [--out DIR]
    /usr/bin/python3 tools/python/examples/train_tabular.py --plot DIR [--out DIR2]   # the figure again

The policy is tabular and written in NumPy: each UAV has its own table (a dict) over the
thesis' state (4.1) as the observation gives it, its own γ-map, its γ point and its
neighbours' γ points; it explores epsilon-greedily (epsilon from 1 to 0.05 over the first
70 % of the episodes) and learns with MI-Q's episodic rule (5.10), Q(s, a) <- max(Q(s, a),
R(T)) for the pairs of the episode; among equal values it takes untrained MI-Q's choice.
As in the thesis (§6.1.2), one team is trained per initial condition and tested greedily.
It is not the built-in MI-Q (whose exploration follows (5.11) and its own generator), so
its T differs; the script prints both, with the untrained policies and the planners, and
writes result.json and a figure to --out."""
import argparse
import json
import os
import time

import numpy as np

ORDER = np.array([2, 4, 6, 8, 3, 5, 7, 9, 1])  # untrained MI-Q's preference among ties


def key_of(obs):
    return (obs["map"].tobytes(), int(obs["current"][0]), int(obs["current"][1]), obs["neighbours"][:, :2].tobytes())


def train_one(env, init, episodes, rng):
    tables = {a: {} for a in env.possible_agents}

    def act(agent, obs, eps):
        allowed = ORDER[obs["action_mask"][ORDER - 1] == 1]
        key = key_of(obs)
        if eps > 0 and rng.random() < eps:
            return key, int(rng.choice(allowed))
        row = tables[agent].get(key)
        if row is None:
            return key, int(allowed[0])
        q = row[allowed]
        return key, int(allowed[np.flatnonzero(q == q.max())[0]])

    def episode(eps, learn):
        obs, _ = env.reset(options={"init": init, "episode": 0})
        pairs = []
        rewards = {}
        while env.agents:
            actions = {}
            for agent in env.agents:
                key, action = act(agent, obs[agent], eps)
                pairs.append((agent, key, action))
                actions[agent] = action
            obs, rewards, terms, truncs, infos = env.step(actions)
        if learn:
            R = rewards[env.possible_agents[0]]
            for agent, key, action in pairs:
                row = tables[agent].setdefault(key, np.zeros(10))
                row[action] = max(row[action], R)
        return env.result["T"]

    curve = [episode(max(0.05, 1.0 - k / (0.7 * episodes)), True) for k in range(episodes)]
    return episode(0.0, False), curve


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default=None, help="scenario file (default: the thesis' settings, r_c = 50 m)")
    ap.add_argument("--episodes", type=int, default=300, help="training episodes per initial condition")
    ap.add_argument("--inits", type=int, default=100, help="initial conditions")
    ap.add_argument("--out", default=None, help="folder for result.json and the figure")
    ap.add_argument("--plot", default=None, metavar="DIR",
                    help="only draw the figure again from DIR/result.json (into --out, default DIR)")
    a = ap.parse_args()
    if a.plot:
        with open(os.path.join(a.plot, "result.json")) as f:
            draw(json.load(f), a.out or a.plot)
        return

    import uavcov
    s = uavcov.Scenario(a.scenario)
    env = uavcov.ParallelEnv(s)
    rng = np.random.default_rng(7)
    t0 = time.time()
    tested, curves = [], []
    for init in range(a.inits):
        T, curve = train_one(env, init, a.episodes, rng)
        tested.append(T)
        curves.append(curve)
    wall = time.time() - t0
    miq = uavcov.eval(s, "miq", inits=a.inits, trained=True, episodes=a.episodes)
    mcq = uavcov.eval(s, "mcq", inits=a.inits, trained=True, episodes=a.episodes)
    methods = {
        "Python tabular, trained": tested,
        "MI-Q (built-in), trained": miq["T"],
        "MC-Q (built-in), trained": mcq["T"],
        "MI-Q, untrained": miq["untrained"]["T"],
        "MC-Q, untrained": mcq["untrained"]["T"],
        "sweep": uavcov.eval(s, "sweep", inits=a.inits)["T"],
        "route": uavcov.eval(s, "route", inits=a.inits)["T"],
    }
    summary = {m: {"T_mean": float(np.mean(v)), "T_var": float(np.var(v))} for m, v in methods.items()}
    for m, v in summary.items():
        print(f"{m:26s} T mean {v['T_mean']:7.2f} s  var {v['T_var']:7.1f}")
    paired = {}
    mine = np.array(tested)
    for m, v in methods.items():
        if m == "Python tabular, trained":
            continue
        d = mine - np.array(v)
        paired[m] = {"mean_difference": float(d.mean()), "wins": int(np.sum(d < 0)), "ties": int(np.sum(d == 0)),
                     "losses": int(np.sum(d > 0))}
        print(f"  Python tabular - {m:24s} {d.mean():+7.2f} s, wins/ties/losses {paired[m]['wins']}/"
              f"{paired[m]['ties']}/{paired[m]['losses']}")
    wins = paired["MI-Q, untrained"]["wins"]
    print(f"{a.episodes} episodes per initial condition, {a.inits} initial conditions in {wall:.0f} s; "
          f"the Python policy beats untrained MI-Q on {wins} of {a.inits}")
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        result = {"episodes": a.episodes, "inits": a.inits, "wall_s": wall, "summary": summary, "T": methods,
                  "wins_vs_untrained_miq": wins, "paired": paired, "curves": curves, "build": uavcov.build_id(),
                  "scenario": {"hash": s.hash, "file": s.path, "seed": s.seed}}
        with open(os.path.join(a.out, "result.json"), "w") as f:
            json.dump(result, f)
        draw(result, a.out)


def draw(result, out):
    """The figure: the training curves and the T of each method (tools/figures.sh redraws it
    from the committed result.json with --plot)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    curves, methods = np.array(result["curves"]), result["T"]
    episodes = curves.shape[1]
    fig, (c, b) = plt.subplots(1, 2, figsize=(12, 4))
    x = np.arange(1, episodes + 1)
    c.plot(x, curves.mean(axis=0), color="tab:blue", label="episode flown (exploring)")
    c.plot(x, np.minimum.accumulate(curves, axis=1).mean(axis=0), color="tab:green",
           label="best so far (the greedy test's T)")
    c.legend()
    c.set_xlabel("training episode")
    c.set_ylabel("T (s), mean over the initial conditions")
    c.set_title("Python tabular policy: training")
    short = {"Python tabular, trained": "Python\ntabular", "MI-Q (built-in), trained": "MI-Q\ntrained",
             "MC-Q (built-in), trained": "MC-Q\ntrained", "MI-Q, untrained": "MI-Q\nuntrained",
             "MC-Q, untrained": "MC-Q\nuntrained"}
    b.boxplot([methods[m] for m in methods], labels=[short.get(m, m) for m in methods])
    b.set_ylabel("T (s)")
    b.set_title(f"{result['inits']} initial conditions of seed {result['scenario'].get('seed', 1)}")
    fig.tight_layout()
    os.makedirs(out, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out, f"python-tabular.{ext}"), dpi=110)


if __name__ == "__main__":
    main()
