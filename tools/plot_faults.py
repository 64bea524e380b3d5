#!/usr/bin/python3
"""Plots and the table of the fault experiments (tools/fault_experiments.sh).

usage: plot_faults.py RESULTS_DIR [FIGURES_DIR]  (uavcov plot RESULTS_DIR runs it)
Writes FIGURES_DIR (default RESULTS_DIR/figures)/{faults_loss.png, faults_delay.png,
faults_tables.md}, and prints their paths.
"""
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_style as style  # noqa: E402

LOSSES = [0, 0.1, 0.2, 0.3, 0.5, 0.7]
DELAYS = [0, 0.5, 1, 2, 3, 5]
METHODS = [("mcq", "untrained"), ("mcq", "trained"), ("miq", "untrained"), ("miq", "trained")]


def load(res, name, algo, kind):
    with open(os.path.join(res, f"{name}-{algo}-{kind}.json")) as f:
        return json.load(f)


def stats(j):
    T = j["T"]
    n = len(T)
    mean = j["T_mean"]
    var = j["T_var"]
    ci = 1.96 * math.sqrt(var / n) if n > 1 else 0.0  # normal approximation of the mean's 95 % interval
    return mean, var, ci, j["covered_fraction"]


def curve(res, figs, xs, name_of, label, fname):
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ns = set()
    for algo, kind in METHODS:
        m, lo, hi = [], [], []
        for x in xs:
            j = load(res, name_of(x), algo, kind)
            ns.add(len(j["T"]))
            mean, _, ci, _ = stats(j)
            m.append(mean)
            lo.append(mean - ci)
            hi.append(mean + ci)
        kw = style.line(algo, kind)
        ax.plot(xs, m, label=style.label(algo, kind), **kw)
        ax.fill_between(xs, lo, hi, color=kw["color"], alpha=0.12)
    ax.axhline(131.25, color="tab:red", lw=1, ls=":", label="T_min = 131.25 s")
    ax.set_xlabel(label)
    ax.set_ylabel("mean coverage time T (s)")
    n_text = "/".join(str(n) for n in sorted(ns))
    ax.set_title(f"T against {label.split(' (')[0]} (r_c = 50 m; n = {n_text} initial conditions per point, "
                 "95 % bands)", fontsize=10)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(figs, fname), dpi=100)
    plt.close(fig)


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    res = sys.argv[1]
    figs = sys.argv[2] if len(sys.argv) == 3 else os.path.join(res, "figures")
    os.makedirs(figs, exist_ok=True)
    curve(res, figs, LOSSES, lambda p: f"loss-{p}", "loss rate (fraction of exchanges lost)", "faults_loss.png")
    curve(res, figs, DELAYS, lambda d: "loss-0" if d == 0 else f"delay-{d}", "delay (s)", "faults_delay.png")
    rows = []
    names = [(f"loss-{p}", f"loss {p}") for p in LOSSES] + [(f"delay-{d}", f"delay {d} s") for d in DELAYS[1:]] + [
        ("partition", "partition [[0], [1, 2]], 20-80 s")]
    with open(os.path.join(figs, "faults_tables.md"), "w") as out:
        out.write("| fault | untrained MC-Q T̄ (s²) | trained MC-Q T̄ (s²) | untrained MI-Q T̄ (s²) | trained MI-Q T̄ (s²) | "
                  "min separation (m) |\n| --- | --- | --- | --- | --- | --- |\n")
        for name, label in names:
            cells = []
            sep = float("inf")
            for algo, kind in METHODS:
                j = load(res, name, algo, kind)
                mean, var, ci, cov = stats(j)
                cells.append(f"{mean:.2f} ({var:.1f})" + ("" if cov == 1.0 else f", covered {100 * cov:.0f} %"))
                sep = min(sep, j.get("min_separation", sep))
            sep_s = f"{sep:.2f}" if sep != float("inf") else "—"
            out.write(f"| {label} | " + " | ".join(cells) + f" | {sep_s} |\n")
        out.write("\n| lost UAV (agent 1 at 40 s) | untrained MC-Q T̄ (s²) | untrained MI-Q T̄ (s²) | min separation (m) |\n"
                  "| --- | --- | --- | --- |\n")
        for cells_mode in ["recover", "keep"]:
            c = []
            sep = float("inf")
            for algo in ["mcq", "miq"]:
                j = load(res, f"lost-{cells_mode}", algo, "untrained")
                mean, var, ci, cov = stats(j)
                c.append(f"{mean:.2f} ({var:.1f})")
                sep = min(sep, j["min_separation"])
            out.write(f"| faults.lost_cells = {cells_mode} | " + " | ".join(c) + f" | {sep:.2f} |\n")
    for name in ("faults_loss.png", "faults_delay.png", "faults_tables.md"):
        print(os.path.join(figs, name))


if __name__ == "__main__":
    main()
