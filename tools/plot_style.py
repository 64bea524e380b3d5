"""One style for every figure `uavcov plot` draws (tools/plot_*.py): the methods' names and
colours, untrained dashed and trained solid in the method's colour, n named, the γ grid."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHOD = {"mcq": "MC-Q", "miq": "MI-Q", "sweep": "sweep", "route": "route"}
COLOUR = {"mcq": "tab:blue", "miq": "tab:orange", "sweep": "black", "route": "tab:green"}
PLANNERS = {"sweep", "route"}  # no training: never labelled "untrained" or "trained"
AGENT_COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]
# The same figure, the same bytes: no date in the files, fixed SVG element ids.
plt.rcParams["svg.hashsalt"] = "uavcov"
METADATA = {"png": {"Software": None}, "svg": {"Date": None}}


def method(algo):
    return METHOD.get(algo, algo)


def label(algo, kind=""):
    """"untrained MC-Q", "trained MI-Q", "sweep" (a planner is never untrained or trained)."""
    if algo in PLANNERS or not kind:
        return method(algo)
    return f"{kind} {method(algo)}"


def line(algo, kind=""):
    """matplotlib keywords of a method's line: its colour, dashed with circles when untrained,
    solid with squares when trained, dotted with triangles for the sweep baseline, dash-dotted
    with diamonds for the route planner."""
    if algo == "sweep":
        return {"color": COLOUR["sweep"], "ls": ":", "marker": "^"}
    if algo == "route":
        return {"color": COLOUR["route"], "ls": "-.", "marker": "D"}
    untrained = kind == "untrained"
    return {"color": COLOUR.get(algo), "ls": "--" if untrained else "-", "marker": "o" if untrained else "s"}


def gamma_grid(ax, width, height, rows, cols, covered_at=None, T=None):
    """The area with its γ cells: lines between cells; with `covered_at` (cell index -> the time
    it was first covered, or None) each covered cell shaded by that time (light: early)."""
    cw, ch = width / cols, height / rows
    if covered_at is not None:
        cmap = plt.get_cmap("Greens")
        top = T or max([t for t in covered_at.values() if t is not None] or [1.0])
        for cell, t in covered_at.items():
            if t is None:
                continue
            r, c = divmod(cell, cols)
            ax.add_patch(matplotlib.patches.Rectangle((c * cw, height - (r + 1) * ch), cw, ch, lw=0,
                                                      color=cmap(0.15 + 0.45 * t / top), zorder=0))
    for c in range(cols + 1):
        ax.axvline(c * cw, color="0.8", lw=0.5, zorder=1)
    for r in range(rows + 1):
        ax.axhline(r * ch, color="0.8", lw=0.5, zorder=1)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def first_covered(trajectory, width, height, rows, cols, epsilon):
    """cell index -> the first time a UAV of `trajectory` (rows of tick, time, agent, x, y) was
    within `epsilon` of its γ point (the reach rule 4.5), or None."""
    cw, ch = width / cols, height / rows
    out = {k: None for k in range(rows * cols)}
    for r in trajectory:
        x, y, t = float(r["x"]), float(r["y"]), float(r["time"])
        c, row = int(x // cw), int((height - y) // ch)
        if not (0 <= c < cols and 0 <= row < rows):
            continue
        cx, cy = (c + 0.5) * cw, height - (row + 0.5) * ch
        k = row * cols + c
        if out[k] is None and (x - cx) ** 2 + (y - cy) ** 2 <= (epsilon + 1e-9) ** 2:
            out[k] = t
    return out


def save(fig, out_dir, name, written, dpi=100):
    """NAME.png and NAME.svg in out_dir; their paths appended to `written`."""
    import os

    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"{name}.{ext}")
        fig.savefig(path, dpi=dpi, metadata=METADATA[ext])
        written.append(path)
    plt.close(fig)


def moving(h, w):
    """The moving average of h over w episodes (fewer at the start), and the band of its
    10th to 90th percentile over the same window."""
    mean, lo, hi = [], [], []
    for i in range(len(h)):
        win = sorted(h[max(0, i - w + 1):i + 1])
        mean.append(sum(win) / len(win))
        lo.append(win[int(0.1 * (len(win) - 1))])
        hi.append(win[int(0.9 * (len(win) - 1))])
    return mean, lo, hi
