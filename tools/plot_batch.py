#!/usr/bin/python3
"""Figures of a batch's results (uavcov plot DIR; docs/batches.md).

usage: plot_batch.py DIR [FIGURES_DIR]
Reads DIR/summary.json and DIR/runs.jsonl; writes into FIGURES_DIR (default DIR/figures),
as PNG and SVG:
  T_vs_<key>      T mean with its 95 % interval against each swept numeric key, one line
                  per algorithm (and per value of the other swept keys), the thesis'
                  Figures 6.3-style sweeps (r_c, loss rate, delay, N, ...); with parts on
                  several base scenarios, one figure per base (T_vs_<key>_<base>);
  var_vs_<key>    the variance s² (6.3) against the same key (Figure 6.4-style);
  convergence     T per training episode of every `curve` row (Figure 6.5-style);
  trajectories    the untrained and trained paths of every `trajectory` row (a planner's
                  one planned episode), o at the start and x at the end, on the γ grid
                  (Figure 6.1-style);
  coverage        the covered area against time of the same episodes (Figure 6.2-style).
Rows of mode episodes are labelled "untrained", of mode train "trained" when both are in
the batch (the four methods of Figures 6.3 and 6.4; one colour per method, untrained dashed);
the sweep baseline is "sweep". The results of scenarios/batches/paper.yaml get the thesis'
own figures and tables instead (plot_results.py: fig61..fig65, tables.md).
Prints the files written.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_results  # noqa: E402  (the thesis' chapter 6, for the paper batch)
import plot_style as style  # noqa: E402

UNITS = {
    "comm.radius": "communication distance r_c (m)",
    "agents.count": "UAVs N",
    "area.width": "area width (m)",
    "area.height": "area height (m)",
    "sensing_radius": "sensing radius (m)",
}
plt.rcParams.update({"font.size": 12, "axes.grid": True, "grid.alpha": 0.3, "lines.linewidth": 2})


def number(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def link_param(v):
    """faults.links = [{loss: p}] or [{delay: d}]: the swept number and its name."""
    s = str(v).replace(" ", "")
    for name in ("loss", "delay"):
        key = "{" + name + ":"
        if s.startswith("[" + key) and s.endswith("}]") and s.count("{") == 1:
            return name, number(s[len(key) + 1:-2])
    if s == "[]":
        return "none", 0.0
    return None, None


def save(fig, out, name, written):
    for ext in ("png", "svg"):
        path = os.path.join(out, f"{name}.{ext}")
        fig.savefig(path, dpi=110, bbox_inches="tight", metadata=style.METADATA[ext])
        written.append(path)
    plt.close(fig)


ALGO = style.METHOD
COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]
PLANNERS = style.PLANNERS  # no training: never labelled "untrained"
MODE = {"episodes": "untrained", "train": "trained"}


def sweeps(summary, out, written, bases):
    """One set of figures per base scenario (parts on different areas are not one curve)."""
    # A single training's final T (curve, trajectory) has no spread to draw.
    summary = [r for r in summary if r.get("mode", "episodes") in MODE]
    groups = {}
    for r in summary:
        groups.setdefault(bases.get(r.get("part", ""), ""), []).append(r)
    for base, rows in groups.items():
        suffix = ""
        if len(groups) > 1:
            suffix = "_" + os.path.splitext(os.path.basename(base))[0].replace(".", "_")
        sweeps_of(rows, out, written, suffix, base if len(groups) > 1 else "")


def sweeps_of(summary, out, written, suffix, base):
    modes = {r.get("mode", "episodes") for r in summary}
    keys = []
    for row in summary:
        for k in row["overrides"]:
            if k not in keys:
                keys.append(k)
    for key in keys:
        # x of each cell for this key; cells grouped by algo and every other key's value.
        series = {}
        meta = {}  # name -> (algo, kind, whether other keys split it)
        xlabel = UNITS.get(key, key)
        for row in summary:
            v = row["overrides"].get(key)
            if key == "faults.links":
                kind, x = link_param(v)
                if x is None:
                    continue
                label_kind = kind
            else:
                x, label_kind = number(v), ""
                if x is None:
                    continue
            others = ", ".join(f"{k}={row['overrides'][k]}" for k in keys if k != key and k in row["overrides"])
            kind = MODE[row.get("mode", "episodes")] if len(modes) > 1 and row["algo"] not in PLANNERS else ""
            name = style.label(row["algo"], kind)
            name += f" ({others})" if others else ""
            meta[name] = (row["algo"], kind, bool(others))
            if key == "faults.links":
                for k in ("loss", "delay"):
                    if label_kind in (k, "none"):
                        series.setdefault((k, name), []).append((x, row))
            else:
                series.setdefault(("", name), []).append((x, row))
        groups = sorted({g for g, _ in series})
        for g in groups:
            items = {n: sorted(v, key=lambda t: t[0]) for (gg, n), v in series.items() if gg == g}
            if not any(len(v) > 1 for v in items.values()):
                continue
            tag = key.replace(".", "_") + (f"_{g}" if g else "") + suffix
            label = xlabel if not g else ("link loss rate" if g == "loss" else "link delay (s)")
            ns = sorted({p[1]["n"] for v in items.values() for p in v if "n" in p[1]})
            n_text = "n = " + "/".join(str(n) for n in ns) + " runs per point"

            def kw(n):  # the method's colour, untrained dashed; split by other keys: the cycle's
                algo, kind, split = meta[n]
                k = style.line(algo, kind)
                if split:
                    k.pop("color")
                return k

            fig, ax = plt.subplots(figsize=(7, 4.5))
            for n, pts in items.items():
                xs = [p[0] for p in pts]
                m = [p[1]["T_mean"] for p in pts]
                lo = [p[1]["ci95"][0] for p in pts]
                hi = [p[1]["ci95"][1] for p in pts]
                line, = ax.plot(xs, m, label=n, **kw(n))
                ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.15)
            ax.set_xlabel(label)
            ax.set_ylabel("mean coverage time (s)")
            ax.set_title(f"Mean coverage time and its 95 % interval ({n_text})" + (f"\n{base}" if base else ""),
                         fontsize=10)
            ax.legend(fontsize=9)
            save(fig, out, "T_vs_" + tag, written)
            fig, ax = plt.subplots(figsize=(7, 4.5))
            for n, pts in items.items():
                ax.plot([p[0] for p in pts], [p[1]["T_var"] for p in pts], label=n, **kw(n))
            ax.set_xlabel(label)
            ax.set_ylabel("variance s² of T (s²)")
            ax.set_title(f"Variance of T ({n_text})" + (f"\n{base}" if base else ""), fontsize=10)
            ax.legend(fontsize=9)
            save(fig, out, "var_vs_" + tag, written)


moving = style.moving


def convergence(rows, out, written):
    """One panel per value of the swept keys (r_c, ...), each method a moving average with the
    band its window spans: raw traces of thousands of episodes drawn over each other hide
    whole curves."""
    curves = [r for r in rows if r.get("history") and r.get("mode") == "curve"]
    if not curves:
        return
    def group(r):
        return ", ".join(f"{k} = {v}" for k, v in sorted(r["overrides"].items()) if not k.endswith(".episodes"))
    groups = sorted({group(r) for r in curves}, key=lambda g: [number(x.split(" = ")[-1]) or 0 for x in g.split(", ")])
    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups) + 1, 4.2), sharey=True, squeeze=False,
                             constrained_layout=True)
    algos = sorted({r["algo"] for r in curves})
    for ax, g in zip(axes[0], groups):
        t_min = None
        # One window for the panel: a fortieth of its longest training.
        w = max(1, max(len(r["history"]) for r in curves if group(r) == g) // 40)
        for r in curves:
            if group(r) != g:
                continue
            h = r["history"]
            mean, lo, hi = moving(h, w)
            x = range(1, len(h) + 1)
            c = style.COLOUR.get(r["algo"], COLOURS[algos.index(r["algo"]) % len(COLOURS)])
            ax.fill_between(x, lo, hi, color=c, alpha=0.18, lw=0)
            ax.plot(x, mean, color=c, lw=1.6, label=f"{ALGO.get(r['algo'], r['algo'])} (mean of {w})")
            t_min = r.get("T_min", t_min)
        if t_min:
            ax.axhline(t_min, color="black", ls=":", lw=1, label=f"T_min = {t_min:g} s")
        ax.set_title(g or "convergence", fontsize=10)
        ax.set_xlabel("training episode")
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("coverage time T (s)")
    fig.suptitle("Convergence: T per training episode (one run per curve, n = 1; band: 10th to 90th percentile "
                 "of the window)", fontsize=10)
    save(fig, out, "convergence", written)


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def kinds_of(r):
    """The episodes a trajectory row recorded: a learner's untrained and trained, a planner's one."""
    return ("planned",) if r["algo"] in PLANNERS else ("untrained", "trained")


def episode_files(res, rows):
    """(row, kind, trajectory rows, coverage rows) of every trajectory row's episodes."""
    out = []
    for r in rows:
        if r.get("mode") != "trajectory":
            continue
        for kind in kinds_of(r):
            d = os.path.join(res, r["files"], kind)
            try:
                out.append((r, kind, read_csv(os.path.join(d, "trajectory.csv")), read_csv(os.path.join(d, "coverage.csv"))))
            except OSError as e:
                raise SystemExit(f"uavcov plot: error: {d}: the files of job {r['job']} are missing ({e})")
    return out


def name_of(r):
    extra = "".join(f", {k}={v}" for k, v in r["overrides"].items())
    return ALGO.get(r["algo"], r["algo"]) + extra


def trajectories(res, rows, out, written):
    eps = episode_files(res, rows)
    if not eps:
        return
    runs = []
    for r, _, _, _ in eps:
        if r not in runs:
            runs.append(r)
    nrows = max(len(kinds_of(r)) for r in runs)  # 1 when every row is a planner's
    fig, axes = plt.subplots(nrows, len(runs), figsize=(5 * len(runs), 5 * nrows), squeeze=False)
    for col, r in enumerate(runs):
        w, h = r.get("area", [None, None])
        kinds = kinds_of(r)
        if len(kinds) < nrows:  # a planner's one episode beside learners: no empty panel under it
            fig.delaxes(axes[1][col])
        for row, kind in enumerate(kinds):
            ax = axes[row][col]
            traj = next(t for rr, k, t, _ in eps if rr is r and k == kind)
            try:
                with open(os.path.join(res, r["files"], kind, "episode.json")) as f:
                    ep = json.load(f)
            except (OSError, ValueError):
                ep = None
            if ep and w and h and "grid" in ep:  # the γ grid, each cell shaded by when it was first covered
                times = {int(p["tick"]): float(p["time"]) for p in traj}
                cols_ = ep["grid"]["cols"]
                covered = {k: None for k in range(ep["grid"]["rows"] * cols_)}
                for ag in ep.get("agents", []):
                    for rr_, cc_, tick, _ in ag.get("visited", []):
                        t = times.get(tick, 0.0)
                        k = rr_ * cols_ + cc_
                        covered[k] = t if covered[k] is None else min(covered[k], t)
                style.gamma_grid(ax, w, h, ep["grid"]["rows"], cols_, covered, ep.get("T"))
            lost = {a["agent"]: a for a in (ep or {}).get("lost_agents", [])}
            for a in sorted({int(p["agent"]) for p in traj}):
                xs = [float(p["x"]) for p in traj if int(p["agent"]) == a]
                ys = [float(p["y"]) for p in traj if int(p["agent"]) == a]
                line, = ax.plot(xs, ys, lw=1.2, label=f"UAV {a}", zorder=3)
                ax.plot(xs[0], ys[0], "o", ms=9, mfc="none", color=line.get_color(), zorder=4)
                if a in lost:
                    ax.plot(xs[-1], ys[-1], "X", ms=11, color="tab:red", zorder=5)
                    ax.annotate(f"UAV {a} lost, tick {lost[a]['tick']}", (xs[-1], ys[-1]), xytext=(5, 5),
                                textcoords="offset points", fontsize=8, color="tab:red")
                else:
                    ax.plot(xs[-1], ys[-1], "x", ms=9, mew=2, color=line.get_color(), zorder=4)
            T = float(traj[-1]["time"])
            ax.set_title(f"{kind if kind != 'planned' else ''} {name_of(r)}\nT = {T:.1f} s".strip(), fontsize=11)
            if w and h:
                ax.set_xlim(0, w)
                ax.set_ylim(0, h)
            ax.set_aspect("equal")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
    handles, labels = max((a.get_legend_handles_labels() for a in fig.axes), key=lambda hl: len(hl[1]))
    fig.legend(handles, labels, loc="lower center", ncol=min(8, len(labels)), fontsize=9)
    fig.suptitle("Trajectories (o start, x end; γ cells shaded by when first covered, darker later; n = 1 episode "
                 "per panel)", fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    save(fig, out, "trajectories", written)


def coverage(res, rows, out, written):
    eps = episode_files(res, rows)
    if not eps:
        return
    fig, ax = plt.subplots(figsize=(8, 4.8))
    t_min = None
    for r, kind, _, cov in eps:
        k = style.line(r["algo"], "untrained" if kind == "untrained" else "trained")
        k.pop("marker")
        if len(eps) > 4:  # several runs of one method: the cycle's colours
            k.pop("color")
        ax.plot([float(c["time"]) for c in cov], [float(c["covered_fraction"]) for c in cov],
                label=f"{kind if kind != 'planned' else ''} {name_of(r)}".strip(), **k)
        t_min = r.get("T_min", t_min)
    ax.axhline(1.0, color="0.4", lw=0.8, label="the whole area")
    if t_min:
        ax.axvline(t_min, color="tab:red", ls=":", lw=1, label=f"T_min = {t_min:g} s")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("covered fraction of the area")
    ax.set_ylim(0, 1.05)
    ax.set_title("Covered area over time (n = 1 episode per line)")
    ax.legend(fontsize=9)
    save(fig, out, "coverage", written)


def paper_batch(res, rows):
    """Whether `res` holds the results of scenarios/batches/paper.yaml (its four parts)."""
    try:
        with open(os.path.join(res, "batch.json")) as f:
            name = json.load(f).get("batch", "")
    except (OSError, ValueError):
        return False
    parts = {r.get("part") for r in rows}
    return name.endswith("batches/paper.yaml") and {"trajectories", "untrained", "trained", "convergence"} <= parts


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    res = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) == 3 else os.path.join(res, "figures")
    try:
        with open(os.path.join(res, "summary.json")) as f:
            summary = json.load(f)
        with open(os.path.join(res, "runs.jsonl")) as f:
            rows = [json.loads(line) for line in f if line.strip()]
        with open(os.path.join(res, "batch.json")) as f:
            bases = {k.get("part", ""): k.get("base", "") for k in json.load(f).get("kinds", [])}
    except (OSError, ValueError) as e:
        print(f"uavcov plot: error: {res}: not a batch's results ({e})", file=sys.stderr)
        return 2
    os.makedirs(out, exist_ok=True)
    written = []
    if paper_batch(res, rows):
        # The thesis' chapter 6: its figures and tables (docs/results.md).
        plot_results.trajectories(res, out, rows)
        plot_results.coverage(res, out, rows)
        data = plot_results.sweep(out, summary)
        conv = plot_results.convergence(out, rows)
        plot_results.tables(out, data, conv, rows, echo=False)
        for name in ("fig61_trajectories.png", "fig62_coverage.png", "fig63_mean.png", "fig64_variance.png",
                     "fig65_convergence.png", "tables.md"):
            print(os.path.join(out, name))
        return 0
    sweeps(summary, out, written, bases)
    convergence(rows, out, written)
    trajectories(res, rows, out, written)
    coverage(res, rows, out, written)
    if not written:
        print(f"uavcov plot: error: {res}: nothing to plot (no numeric swept key with two values, no training curve)",
              file=sys.stderr)
        return 2
    for w in written:
        print(w)
    return 0


if __name__ == "__main__":
    sys.exit(main())
