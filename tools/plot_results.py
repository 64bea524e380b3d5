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
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_style as style  # noqa: E402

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


def episode_of(res, rows_all, algo, kind):
    d = os.path.join(res, trajectory_row(rows_all, algo)["files"], kind)
    return load(os.path.join(d, "episode.json")), read_csv(os.path.join(d, "trajectory.csv")), \
        read_csv(os.path.join(d, "coverage.csv"))


def area_of(ep):
    # Older episode files do not name the area: the paper batch's is 50 m x 50 m (scenarios/paper).
    a = ep.get("area", {"width": 50.0, "height": 50.0})
    return float(a["width"]), float(a["height"])


def trajectories(res, figs, rows_all):
    """Figure 6.1: each method's untrained and trained episode from the same start, on the γ
    grid with each cell shaded by when it was first covered, a lost UAV marked where and when."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 10.5))
    for col, algo in enumerate(["mcq", "miq"]):
        for row, kind in enumerate(["untrained", "trained"]):
            ax = axes[row][col]
            ep, traj, _ = episode_of(res, rows_all, algo, kind)
            width, height = area_of(ep)
            rows_, cols = ep["grid"]["rows"], ep["grid"]["cols"]
            times = {int(r["tick"]): float(r["time"]) for r in traj}
            covered = {k: None for k in range(rows_ * cols)}
            for a in ep["agents"]:
                for r_, c_, tick, _ in a["visited"]:
                    k = r_ * cols + c_
                    t = times.get(tick, 0.0)
                    if covered[k] is None or t < covered[k]:
                        covered[k] = t
            style.gamma_grid(ax, width, height, rows_, cols, covered, ep["T"])
            lost = {a["agent"]: a for a in ep.get("lost_agents", [])}
            for a in sorted({int(r["agent"]) for r in traj}):
                xs = [float(r["x"]) for r in traj if int(r["agent"]) == a]
                ys = [float(r["y"]) for r in traj if int(r["agent"]) == a]
                c = style.AGENT_COLOURS[a % len(style.AGENT_COLOURS)]
                ax.plot(xs, ys, lw=1.3, color=c, label=f"UAV {a}", zorder=3)
                ax.plot(xs[0], ys[0], "o", ms=8, mfc="none", mew=1.5, color=c, zorder=4)
                if a in lost:
                    ax.plot(xs[-1], ys[-1], "X", ms=11, color="tab:red", zorder=5)
                    ax.annotate(f"UAV {a} lost at {times.get(lost[a]['tick'], 0):.0f} s", (xs[-1], ys[-1]),
                                xytext=(5, 5), textcoords="offset points", fontsize=8, color="tab:red")
                else:
                    ax.plot(xs[-1], ys[-1], "x", ms=8, mew=2, color=c, zorder=4)
            ax.set_title(f"{style.label(algo, kind)}: T = {ep['T']:.1f} s (T_min {ep['T_min']:g} s)", fontsize=10)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles + [plt.Line2D([], [], ls="", marker="o", mfc="none", color="0.3"),
                          plt.Line2D([], [], ls="", marker="x", mew=2, color="0.3"),
                          matplotlib.patches.Patch(color=plt.get_cmap("Greens")(0.3))],
               labels + ["start", "end", "γ cell covered (darker: later)"], loc="lower center", ncol=6, fontsize=9)
    fig.suptitle("Figure 6.1: trajectories, r_c = 50 m, 50 m × 50 m, N = 3 (scenarios/paper/rc50.yaml; n = 1 episode each)")
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    fig.savefig(os.path.join(figs, "fig61_trajectories.png"), dpi=90)
    plt.close(fig)


def coverage(res, figs, rows_all):
    """Figure 6.2: the covered fraction of the area over time, to the whole area, with T_min."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    t_min = None
    for algo in ["mcq", "miq"]:
        for kind in ["untrained", "trained"]:
            ep, _, cov = episode_of(res, rows_all, algo, kind)
            t_min = ep["T_min"]
            kw = style.line(algo, kind)
            kw.pop("marker")
            ax.plot([float(r["time"]) for r in cov], [float(r["covered_fraction"]) for r in cov], lw=1.5,
                    label=f"{style.label(algo, kind)} (T = {ep['T']:.1f} s)", **kw)
    ax.axhline(1.0, color="0.4", lw=0.8, label="the whole area")
    ax.axvline(t_min, color="tab:red", ls=":", lw=1, label=f"T_min = {t_min:g} s")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("covered fraction of the area")
    ax.set_ylim(0, 1.05)
    ax.set_title("Figure 6.2: covered area, r_c = 50 m (n = 1 episode each)")
    ax.legend(fontsize=8, loc="lower right")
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
    ns = sorted({c["n"] for c in cells.values() if "n" in c})
    n_text = "n = " + "/".join(str(n) for n in ns) + " initial conditions per point" if ns else ""
    for key, fname, title, ylabel in [("T_mean", "fig63_mean.png", "Figure 6.3: mean coverage time", "mean T (s)"),
                                      ("T_var", "fig64_variance.png", "Figure 6.4: variance s² of T", "s² (s²)")]:
        fig, ax = plt.subplots(figsize=(7.5, 4.8))
        for algo in ["mcq", "miq"]:
            rcs = [rc for rc in RCS if (algo, rc) in data]
            ax.plot(rcs, [data[(algo, rc)]["untrained"][key] for rc in rcs], label=style.label(algo, "untrained"),
                    **style.line(algo, "untrained"))
            ax.plot(rcs, [data[(algo, rc)][key] for rc in rcs], label=style.label(algo, "trained"),
                    **style.line(algo, "trained"))
        # The classical baseline (--algo sweep, not in the thesis), where the batch has it.
        rcs = [rc for rc in RCS if ("untrained", "sweep", rc) in cells]
        if rcs:
            ax.plot(rcs, [cells[("untrained", "sweep", rc)][key] for rc in rcs], label="sweep (baseline, not the thesis)",
                    **style.line("sweep"))
        if key == "T_mean":
            ax.axhline(131.25, color="tab:red", ls=":", lw=1, label="T_min = 131.25 s")
        ax.set_xlabel("r_c (m)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title} against r_c ({n_text})", fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(True, lw=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(figs, fname), dpi=90)
        plt.close(fig)
    for rc in RCS:
        if ("untrained", "sweep", rc) in cells:
            data[("sweep", rc)] = cells[("untrained", "sweep", rc)]
    return data


def convergence(figs, rows_all):
    """Figure 6.5: T per training episode from one fixed start, one panel per method and r_c:
    a moving average over a fortieth of the training with its 10-90 % band, the untrained T
    and T_min."""
    conv = {}
    for algo in ["mcq", "miq"]:
        for rc in [20, 40, 60]:
            j = next((r for r in rows_all if r.get("part") == "convergence" and r["algo"] == algo and
                      int(float(r["overrides"]["comm.radius"])) == rc), None)
            if j is not None:
                conv[(algo, rc)] = j
    rcs = sorted({rc for _, rc in conv})
    fig, axes = plt.subplots(2, len(rcs), figsize=(4 * len(rcs), 7), sharey=True, squeeze=False)
    for row, algo in enumerate(["mcq", "miq"]):
        for col, rc in enumerate(rcs):
            ax = axes[row][col]
            j = conv.get((algo, rc))
            if j is None:
                ax.set_visible(False)
                continue
            h = j["history"]
            w = max(1, len(h) // 40)
            mean, lo, hi = style.moving(h, w)
            x = range(1, len(h) + 1)
            c = style.COLOUR[algo]
            ax.fill_between(x, lo, hi, color=c, alpha=0.18, lw=0, label="10–90 % of the window")
            ax.plot(x, mean, color=c, lw=1.5, label=f"moving average of {w}")
            ax.axhline(j["T_untrained"], color=c, ls="--", lw=1, label=f"untrained T = {j['T_untrained']:.1f} s")
            ax.axhline(131.25, color="tab:red", ls=":", lw=1, label="T_min = 131.25 s")
            ax.set_title(f"{style.method(algo)}, r_c = {rc} m: trained T = {j['T']:.1f} s", fontsize=10)
            ax.set_xlabel("training episode")
            if col == 0:
                ax.set_ylabel("T (s)")
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("Figure 6.5: convergence from one fixed start (n = 1 training per panel; MC-Q stops once T is unchanged)")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(os.path.join(figs, "fig65_convergence.png"), dpi=90)
    plt.close(fig)
    return conv


def mean_ci(cell):
    """T̄ with its 95 % interval (the batch summary's, T̄ ± 1.96 s/√n)."""
    if "ci95" in cell:
        return f"{cell['T_mean']:.2f} ({cell['ci95'][0]:.2f}–{cell['ci95'][1]:.2f})"
    return f"{cell['T_mean']:.2f}"


def tables(figs, data, conv, rows_all, echo=True):
    lines = ["| r_c (m) | untrained MC-Q T̄ (95 % CI) | s² | trained MC-Q T̄ (95 % CI) | s² | untrained MI-Q T̄ (95 % CI) "
             "| s² | trained MI-Q T̄ (95 % CI) | s² | sweep T̄ (95 % CI) | s² |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for rc in RCS:
        cells = [str(rc)]
        sweep_cell = data.get(("sweep", rc))
        for algo in ["mcq", "miq"]:
            d = data.get((algo, rc))
            if d is None:
                cells += ["–"] * 4
                continue
            cells += [mean_ci(d["untrained"]), f"{d['untrained']['T_var']:.1f}", mean_ci(d), f"{d['T_var']:.1f}"]
        cells += [mean_ci(sweep_cell), f"{sweep_cell['T_var']:.1f}"] if sweep_cell else ["–"] * 2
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
    if echo:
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
