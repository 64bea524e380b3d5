#!/usr/bin/python3
"""Figures of single episodes: `uavcov plot DIR` on the folder of `episode --out`,
`train --out` (its untrained/ and trained/), or `launch --out` (its episodes/episode-<k>/).

For each episode folder (trajectory.csv, coverage.csv, network.csv, episode.json) one figure
EPISODE_DIR/episode.png (and .svg): the paths over the γ grid with the covered cells, the
starts, where a UAV was lost, and the r_c links of the last tick (lost / delayed links drawn
apart); beside it the covered fraction over time with T, and the communication graph over
time: connected components, algebraic connectivity, the fraction of pairs within r_c, and
the ticks with lost or delayed links. With --animate also EPISODE_DIR/episode.gif: the episode
flown again, at most 90 frames: the γ cells turning covered as they are reached, each UAV with
its trail and next γ point, the r_c links, a lost UAV crossed out from its loss on.

usage: plot_episode.py DIR [OUT_DIR] [--animate]
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_style as style  # noqa: E402

COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def episode_dirs(root):
    if os.path.exists(os.path.join(root, "trajectory.csv")):
        return [root]
    found = []
    for sub in ("episodes", "untrained", "trained", "."):
        base = os.path.join(root, sub)
        if not os.path.isdir(base):
            continue
        if os.path.exists(os.path.join(base, "trajectory.csv")) and base not in found:
            found.append(base)
        for name in sorted(os.listdir(base)):
            d = os.path.join(base, name)
            if os.path.exists(os.path.join(d, "trajectory.csv")) and d not in found:
                found.append(d)
    return found


def plot(d, out):
    ep = json.load(open(os.path.join(d, "episode.json")))
    traj = rows(os.path.join(d, "trajectory.csv"))
    cov = rows(os.path.join(d, "coverage.csv"))
    net_file = os.path.join(d, "network.csv")
    net = rows(net_file) if os.path.exists(net_file) else []
    width, height = ep["area"]["width"], ep["area"]["height"]
    k, l = ep["grid"]["rows"], ep["grid"]["cols"]
    rc = ep.get("scenario", {}).get("comm_radius")
    n = len(ep["agents"])
    paths = [([], []) for _ in range(n)]
    last = {}
    for r in traj:
        i = int(r["agent"])
        paths[i][0].append(float(r["x"]))
        paths[i][1].append(float(r["y"]))
        last[i] = (float(r["x"]), float(r["y"]))
    lost = {a["agent"]: a for a in ep.get("lost_agents", [])}
    dt = float(traj[n]["time"]) if len(traj) > n else 1.0

    fig = plt.figure(figsize=(13, 6.2), constrained_layout=True)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.15, 1])
    ax = fig.add_subplot(gs[:, 0])
    cw, ch = width / l, height / k
    covered = set()
    for a in ep["agents"]:
        for v in a["visited"]:
            covered.add((v[0], v[1]))
    for row in range(k):
        for col in range(l):
            x0, y0 = col * cw, height - (row + 1) * ch
            on = (row, col) in covered
            ax.add_patch(plt.Rectangle((x0, y0), cw, ch, facecolor="#4caf50" if on else "#dddddd",
                                       alpha=0.25 if on else 0.35, edgecolor="#bbbbbb", lw=0.5))
    for i, (xs, ys) in enumerate(paths):
        c = COLOURS[i % len(COLOURS)]
        ax.plot(xs, ys, color=c, lw=1.4, label=f"UAV {i}")
        ax.plot(xs[0], ys[0], "o", color=c, ms=7, mec="black")
        if i in lost:
            ax.plot(xs[-1], ys[-1], "X", color="black", ms=11)
            ax.annotate(f"lost at {lost[i]['tick'] * dt:.1f} s ({lost[i]['cause']})", (xs[-1], ys[-1]),
                        textcoords="offset points", xytext=(6, 6), fontsize=8)
    if rc:
        alive = [i for i in range(n) if i not in lost]
        for a in alive:
            for b in alive:
                if a < b:
                    (xa, ya), (xb, yb) = last[a], last[b]
                    if (xa - xb) ** 2 + (ya - yb) ** 2 <= rc * rc:
                        ax.plot([xa, xb], [ya, yb], color="#1f77b4", lw=0.8, ls=":", alpha=0.8)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    src = "fleet" if "fleet" in ep.get("source", "") else "in-process"
    title = f"episode {ep['episode']} ({ep.get('mode', 'untrained')}, {src}): T = {ep['T']:.2f} s, T_min = {ep['T_min']:.2f} s"
    if rc:
        title += f", r_c = {rc:g} m"
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)

    ax2 = fig.add_subplot(gs[0, 1])
    t = [float(r["time"]) for r in cov]
    ax2.plot(t, [float(r["covered_fraction"]) for r in cov], color="black")
    ax2.axvline(ep["T"], color="grey", ls="--", lw=1, label=f"T = {ep['T']:.1f} s")
    ax2.axvline(ep["T_min"], color="tab:green", ls=":", lw=1, label=f"T_min = {ep['T_min']:.1f} s")
    for a in lost.values():
        ax2.axvline(a["tick"] * dt, color="tab:red", lw=1, label=f"UAV {a['agent']} lost")
    ax2.set_ylabel("covered fraction of the area")
    ax2.set_ylim(0, 1.02)
    ax2.legend(fontsize=8, loc="lower right")

    ax3 = fig.add_subplot(gs[1, 1], sharex=ax2)
    if net:
        tn = [float(r["time"]) for r in net]
        ax3.step(tn, [int(r["components"]) for r in net], where="post", color="tab:purple", label="connected components")
        ax3.plot(tn, [float(r["algebraic_connectivity"]) for r in net], color="tab:blue", label="algebraic connectivity λ2")
        ax3.plot(tn, [float(r["pairs_in_range"]) for r in net], color="tab:cyan", label="pairs within r_c (fraction)")
        bad = [(tn[j], int(r["lost_links"]), int(r["delayed_links"])) for j, r in enumerate(net)]
        ymax = 1.15 * max([1.0] + [int(r["components"]) for r in net] + [float(r["algebraic_connectivity"]) for r in net])
        for tt, lo, de in bad:
            if lo:
                ax3.axvspan(tt, tt + dt, color="tab:red", alpha=0.15, lw=0)
            elif de:
                ax3.axvspan(tt, tt + dt, color="tab:orange", alpha=0.15, lw=0)
        ax3.plot([], [], color="tab:red", alpha=0.3, lw=6, label="a link lost")
        ax3.plot([], [], color="tab:orange", alpha=0.3, lw=6, label="a link delayed")
        ax3.set_ylim(0, ymax)
        ax3.legend(fontsize=7, loc="upper right", ncol=2)
    else:
        ax3.text(0.5, 0.5, "no network.csv", ha="center", transform=ax3.transAxes)
    ax3.set_xlabel("simulated time (s)")
    ax3.set_ylabel("communication graph")
    os.makedirs(out, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out, f"episode.{ext}"), dpi=110, metadata=style.METADATA[ext])
    plt.close(fig)
    return os.path.join(out, "episode.png")


MAX_FRAMES = 90
TRAIL_TICKS = 40


def animate(d, out):
    from matplotlib.animation import FuncAnimation, PillowWriter

    ep = json.load(open(os.path.join(d, "episode.json")))
    traj = rows(os.path.join(d, "trajectory.csv"))
    width, height = ep["area"]["width"], ep["area"]["height"]
    k, l = ep["grid"]["rows"], ep["grid"]["cols"]
    rc = ep.get("scenario", {}).get("comm_radius")
    n = len(ep["agents"])
    ticks = {}
    for r in traj:
        ticks.setdefault(int(r["tick"]), {})[int(r["agent"])] = r
    order = sorted(ticks)
    dt = float(ticks[order[1]][0]["time"]) - float(ticks[order[0]][0]["time"]) if len(order) > 1 else 1.0
    first_visit = {}
    for a in ep["agents"]:
        for v in a["visited"]:
            key = (v[0], v[1])
            first_visit[key] = min(first_visit.get(key, v[2]), v[2])
    lost = {a["agent"]: a["tick"] for a in ep.get("lost_agents", [])}
    step = max(1, -(-len(order) // MAX_FRAMES))
    frames = order[::step]
    if frames[-1] != order[-1]:
        frames.append(order[-1])

    fig, ax = plt.subplots(figsize=(6.4, 6.4 * height / width + 0.6), constrained_layout=True)
    cw, ch = width / l, height / k
    cells = {}
    for row in range(k):
        for col in range(l):
            cells[(row, col)] = ax.add_patch(plt.Rectangle((col * cw, height - (row + 1) * ch), cw, ch,
                                                           facecolor="#dddddd", alpha=0.35, edgecolor="#bbbbbb", lw=0.5))
    trails = [ax.plot([], [], color=COLOURS[i % len(COLOURS)], lw=1.4)[0] for i in range(n)]
    dots = [ax.plot([], [], "o", color=COLOURS[i % len(COLOURS)], ms=8, mec="black", label=f"UAV {i}")[0] for i in range(n)]
    targets = [ax.plot([], [], "x", color=COLOURS[i % len(COLOURS)], ms=7)[0] for i in range(n)]
    links = []
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    title = ax.set_title("", fontsize=9)

    def draw(tick):
        for key, patch in cells.items():
            on = first_visit.get(key, 1 << 60) <= tick
            patch.set_facecolor("#4caf50" if on else "#dddddd")
            patch.set_alpha(0.3 if on else 0.35)
        now = ticks[tick]
        for i in range(n):
            span = [t for t in range(max(order[0], tick - TRAIL_TICKS), tick + 1) if t in ticks and i in ticks[t]]
            trails[i].set_data([float(ticks[t][i]["x"]) for t in span], [float(ticks[t][i]["y"]) for t in span])
            gone = i in lost and tick >= lost[i]
            if i in now:
                dots[i].set_data([float(now[i]["x"])], [float(now[i]["y"])])
                dots[i].set_marker("X" if gone else "o")
                dots[i].set_color("grey" if gone else COLOURS[i % len(COLOURS)])
                tr, tc = now[i]["target_row"], now[i]["target_col"]
                if gone or tr == "" or tc == "":  # no next γ point: lost, or done
                    targets[i].set_data([], [])
                else:
                    targets[i].set_data([(int(tc) + 0.5) * cw], [height - (int(tr) + 0.5) * ch])
        for line in links:
            line.remove()
        links.clear()
        if rc:
            alive = [i for i in now if not (i in lost and tick >= lost[i])]
            for a in alive:
                for b in alive:
                    if a < b:
                        xa, ya, xb, yb = (float(now[a]["x"]), float(now[a]["y"]), float(now[b]["x"]), float(now[b]["y"]))
                        if (xa - xb) ** 2 + (ya - yb) ** 2 <= rc * rc:
                            links.append(ax.plot([xa, xb], [ya, yb], color="#1f77b4", lw=0.8, ls=":")[0])
        covered = sum(1 for t in first_visit.values() if t <= tick)
        text = f"episode {ep['episode']}: t = {tick * dt:.1f} s of T = {ep['T']:.1f} s, {covered}/{k * l} γ cells covered"
        if rc:
            text += f", r_c = {rc:g} m"
        title.set_text(text)
        return []

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "episode.gif")
    anim.save(path, writer=PillowWriter(fps=10), dpi=64)
    plt.close(fig)
    return path


def main():
    args = [a for a in sys.argv[1:] if a != "--animate"]
    if not args:
        sys.exit("usage: plot_episode.py DIR [OUT_DIR] [--animate]")
    root = args[0]
    dirs = episode_dirs(root)
    if not dirs:
        sys.exit(f"plot: {root}: no episode files (trajectory.csv) in it, its episodes/, untrained/ or trained/")
    for d in dirs:
        out = d if len(args) < 2 else os.path.join(args[1], os.path.relpath(d, root))
        print(plot(d, out))
        if "--animate" in sys.argv[1:]:
            print(animate(d, out))


if __name__ == "__main__":
    main()
