#!/usr/bin/python3
"""Plots and tables of chapter 6 (docs/results.md) from the results folder of
`uavcov batch scenarios/batches/paper.yaml` (tools/reproduce.sh runs both).

usage: plot_results.py BATCH_DIR FIGURES_DIR
Writes FIGURES_DIR/{fig61_trajectories.png, fig62_coverage.png, fig63_mean.png,
fig64_variance.png, fig65_convergence.png, tables.md}.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RCS = [10, 20, 30, 40, 50, 60]


def load(path):
    with open(path) as f:
        return json.load(f)


def batch(res):
    """The paper batch's rows and summary cells, checked to be that batch's."""
    try:
        rows = [json.loads(line) for line in open(os.path.join(res, "runs.jsonl")) if line.strip()]
        summary = load(os.path.join(res, "summary.json"))
    except (OSError, ValueError) as e:
        sys.exit(f"plot_results.py: {res}: not the results of scenarios/batches/paper.yaml ({e})")
    parts = {r.get("part") for r in rows}
    missing = {"trajectories", "untrained", "trained", "convergence"} - parts
    if missing:
        sys.exit(f"plot_results.py: {res}: no rows of part(s) {', '.join(sorted(missing))} of scenarios/batches/paper.yaml")
    return rows, summary


def trajectory_row(rows, algo):
    return next(r for r in rows if r.get("part") == "trajectories" and r["algo"] == algo)


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def trajectories(res, figs, rows_all):
    fig, axes = plt.subplots(2, 2, figsize=(10, 10))
    for col, algo in enumerate(["mcq", "miq"]):
        for row, kind in enumerate(["untrained", "trained"]):
            ax = axes[row][col]
            rows = read_csv(os.path.join(res, trajectory_row(rows_all, algo)["files"], kind, "trajectory.csv"))
            agents = sorted({int(r["agent"]) for r in rows})
            for a in agents:
                xs = [float(r["x"]) for r in rows if int(r["agent"]) == a]
                ys = [float(r["y"]) for r in rows if int(r["agent"]) == a]
                ax.plot(xs, ys, lw=1.2)
                ax.plot(xs[0], ys[0], "o", ms=8, mfc="none", color=ax.lines[-1].get_color())
                ax.plot(xs[-1], ys[-1], "x", ms=8, color=ax.lines[-1].get_color())
            T = float(rows[-1]["time"])
            ax.set_title(f"{kind} {algo.upper()}, T = {T:.1f} s")
            ax.set_xlim(0, 50)
            ax.set_ylim(0, 50)
            ax.set_aspect("equal")
            ax.set_xticks([i * 6.25 for i in range(9)])
            ax.set_yticks([i * 6.25 for i in range(9)])
            ax.grid(True, lw=0.3)
            ax.tick_params(labelsize=6)
    fig.suptitle("Figure 6.1: trajectories at r_c = 50 m (o start, x end)")
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "fig61_trajectories.png"), dpi=90)
    plt.close(fig)


def coverage(res, figs, rows_all):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for algo in ["mcq", "miq"]:
        for kind, style in [("untrained", "--"), ("trained", "-")]:
            rows = read_csv(os.path.join(res, trajectory_row(rows_all, algo)["files"], kind, "coverage.csv"))
            ax.plot([float(r["time"]) for r in rows], [float(r["covered_area_m2"]) for r in rows], style,
                    label=f"{kind} {algo}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("covered area (m²)")
    ax.set_title("Figure 6.2: cumulative covered area, r_c = 50 m")
    ax.legend()
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "fig62_coverage.png"), dpi=90)
    plt.close(fig)


def sweep(figs, summary):
    # data[(algo, rc)] = the trained cell, with its untrained cell under "untrained".
    cells = {}
    for c in summary:
        if c.get("part") in ("untrained", "trained"):
            cells[(c["part"], c["algo"], int(float(c["overrides"]["comm.radius"])))] = c
    data = {}
    for algo in ["mcq", "miq"]:
        for rc in RCS:
            if ("trained", algo, rc) in cells and ("untrained", algo, rc) in cells:
                data[(algo, rc)] = dict(cells[("trained", algo, rc)], untrained=cells[("untrained", algo, rc)])
    for key, fname, title, ylabel in [("T_mean", "fig63_mean.png", "Figure 6.3: mean T", "T mean (s)"),
                                      ("T_var", "fig64_variance.png", "Figure 6.4: variance of T", "s² (s²)")]:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for algo in ["mcq", "miq"]:
            rcs = [rc for rc in RCS if (algo, rc) in data]
            ax.plot(rcs, [data[(algo, rc)]["untrained"][key] for rc in rcs], "--o", label=f"untrained {algo}")
            ax.plot(rcs, [data[(algo, rc)][key] for rc in rcs], "-s", label=f"trained {algo}")
        # The classical baseline (--algo sweep, not in the thesis), where the batch has it.
        rcs = [rc for rc in RCS if ("untrained", "sweep", rc) in cells]
        if rcs:
            ax.plot(rcs, [cells[("untrained", "sweep", rc)][key] for rc in rcs], ":^", color="k", label="sweep baseline")
        ax.set_xlabel("r_c (m)")
        ax.set_ylabel(ylabel)
        ax.set_title(title + " over initial conditions")
        ax.legend()
        ax.grid(True, lw=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(figs, fname), dpi=90)
        plt.close(fig)
    for rc in RCS:
        if ("untrained", "sweep", rc) in cells:
            data[("sweep", rc)] = cells[("untrained", "sweep", rc)]
    return data


def convergence(figs, rows_all):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    conv = {}
    for ax, algo in zip(axes, ["mcq", "miq"]):
        for rc in [20, 40, 60]:
            j = next((r for r in rows_all if r.get("part") == "convergence" and r["algo"] == algo and
                      int(float(r["overrides"]["comm.radius"])) == rc), None)
            if j is None:
                continue
            conv[(algo, rc)] = j
            h = j["history"]
            if len(h) > 200:  # exploration noise: draw the raw curve faintly and a moving mean
                line, = ax.plot(range(1, len(h) + 1), h, lw=0.3, alpha=0.25)
                w = 100
                mean = [sum(h[max(0, i - w + 1):i + 1]) / (i + 1 - max(0, i - w + 1)) for i in range(len(h))]
                ax.plot(range(1, len(h) + 1), mean, lw=1.5, color=line.get_color(),
                        label=f"r_c = {rc} m (mean of {w})")
            else:
                ax.plot(range(1, len(h) + 1), h, lw=0.8, label=f"r_c = {rc} m")
        ax.set_xlabel("iteration (episode)")
        ax.set_ylabel("T (s)")
        ax.set_title(f"convergence of {algo}")
        ax.legend()
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(figs, "fig65_convergence.png"), dpi=90)
    plt.close(fig)
    return conv


def tables(figs, data, conv, rows_all):
    lines = ["| r_c (m) | untrained MC-Q T̄ | s² | trained MC-Q T̄ | s² | untrained MI-Q T̄ | s² | trained MI-Q T̄ | s² "
             "| sweep baseline T̄ | s² |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for rc in RCS:
        cells = [str(rc)]
        sweep_cell = data.get(("sweep", rc))
        for algo in ["mcq", "miq"]:
            d = data.get((algo, rc))
            if d is None:
                cells += ["–"] * 4
                continue
            cells += [f"{d['untrained']['T_mean']:.2f}", f"{d['untrained']['T_var']:.1f}",
                      f"{d['T_mean']:.2f}", f"{d['T_var']:.1f}"]
        cells += [f"{sweep_cell['T_mean']:.2f}", f"{sweep_cell['T_var']:.1f}"] if sweep_cell else ["–"] * 2
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "| fixed start | r_c (m) | untrained T | trained T | best T | episodes | converged |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for algo in ["mcq", "miq"]:
        for rc in [20, 40, 60]:
            j = conv.get((algo, rc))
            if j:
                lines.append(f"| {algo} | {rc} | {j['T_untrained']:.1f} | {j['T']:.1f} | {j['T_best']:.1f} | "
                             f"{j['episodes']} | {j['converged']} |")
    for algo in ["mcq", "miq"]:
        j = trajectory_row(rows_all, algo)
        lines.append(f"| {algo} (Fig. 6.1) | 50 | {j['T_untrained']:.1f} | {j['T']:.1f} | "
                     f"{j['T_best']:.1f} | {j['episodes']} | {j['converged']} |")
    with open(os.path.join(figs, "tables.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    res, figs = sys.argv[1], sys.argv[2]
    rows, summary = batch(res)
    os.makedirs(figs, exist_ok=True)
    trajectories(res, figs, rows)
    coverage(res, figs, rows)
    data = sweep(figs, summary)
    conv = convergence(figs, rows)
    tables(figs, data, conv, rows)


if __name__ == "__main__":
    main()
