"""Figures, drawn headless (Agg). The only module that imports matplotlib.

Each ``plot_*`` function takes a :class:`~circnav_phys.results.RunResult` and an
optional ``ax``, and returns the figure. :func:`save_figures` writes the paper's set:
(a) trajectories with the safety disks, (b) distance from the target, (c) control
inputs, (d) all inter-agent distances with the 2 R_s line, plus the interaction graph
at t = 0 and, when the graph switches, each follower's out-neighbour over time.
Colours are fixed per agent across panels; contacts and monitor events are marked.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .results import RunResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "plot_control_inputs",
    "plot_distance_from_target",
    "plot_graph",
    "plot_inter_agent_distances",
    "plot_out_neighbours",
    "plot_trajectories",
    "save_figures",
]

#: Above this many agents the per-pair distance panel is replaced by the minimum only.
_MAX_PAIRS_DRAWN = 45
_MARKED_KINDS = {"singular_A": "v", "barrier_breach": "^", "nonfinite": "X"}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _axes(ax: Axes | None, size: tuple[float, float] = (5.0, 4.0)) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    plt = _plt()
    fig, new = plt.subplots(figsize=size, layout="constrained")
    return fig, new


def _colour(k: int) -> Any:
    plt = _plt()
    return plt.get_cmap("tab10")(k % 10)


def _label(r: RunResult, k: int) -> str:
    return f"{int(r.ids[k])} ({'L' if r.roles[k] == 'leader' else 'F'})"


def plot_trajectories(r: RunResult, ax: Axes | None = None) -> Figure:
    """(a) Paths with the safety disks at the start (dashed) and end (solid)."""
    fig, ax = _axes(ax, (5.0, 5.0))
    plt = _plt()
    for k in range(len(r.ids)):
        x, y = r.x[:, k], r.y[:, k]
        ok = np.isfinite(x)
        if not ok.any():
            continue
        c = _colour(k)
        ax.plot(x, y, color=c, lw=1.0, label=_label(r, k))
        first, last = np.flatnonzero(ok)[[0, -1]]
        ax.add_patch(plt.Circle((x[first], y[first]), r.safety_radius, fill=False,
                                ls="--", color=c, lw=0.8))
        ax.add_patch(plt.Circle((x[last], y[last]), r.safety_radius, fill=False,
                                color=c, lw=1.2))
        ax.plot(x[first], y[first], "o", color=c, ms=3)
        radius = r.desired_radius.get(int(r.ids[k]), math.nan)
        if math.isfinite(radius):
            ax.add_patch(plt.Circle(r.target, radius, fill=False, color=c, lw=0.5, ls=":"))
    ax.plot(*r.target, "k*", ms=9, label="target")
    for c in r.contacts:
        ax.plot(c.x, c.y, "rx", ms=8, mew=2)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("(a) Trajectories" + (f" — {len(r.contacts)} contact(s) ×" if r.contacts else ""))
    ax.legend(fontsize=7, loc="best")
    return fig


def _mark_events(r: RunResult, ax: Axes) -> None:
    for c in r.contacts:
        ax.axvline(c.start, color="red", lw=0.8, alpha=0.6)
    for m in r.monitors:
        if m.kind in _MARKED_KINDS:
            ax.plot(m.t, 0, _MARKED_KINDS[m.kind], color=_colour(_col(r, m.agent)), ms=6,
                    transform=ax.get_xaxis_transform(), clip_on=False)
    for t in _entry_exit_times(r):
        ax.axvline(t, color="black", lw=1.0)


def _finish_time_panel(r: RunResult, ax: Axes, ylabel: str, title: str,
                       legend: dict[str, Any] | None = None) -> None:
    """Event marks, axis labels, title and legend shared by the panels over time."""
    _mark_events(r, ax)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(**(legend or {"fontsize": 7}))


def _col(r: RunResult, agent: int) -> int:
    hits = np.flatnonzero(r.ids == agent)
    return int(hits[0]) if len(hits) else 0


def _entry_exit_times(r: RunResult) -> list[float]:
    times = []
    for k in range(len(r.ids)):
        ok = np.isfinite(r.x[:, k])
        if not ok.any():
            continue
        first, last = np.flatnonzero(ok)[[0, -1]]
        if first > 0:
            times.append(float(r.t[first]))
        if last < len(r.t) - 1:
            times.append(float(r.t[last]))
    return sorted(set(times))


def plot_distance_from_target(r: RunResult, ax: Axes | None = None) -> Figure:
    """(b) Distance of every agent from the target, desired radii dashed."""
    fig, ax = _axes(ax)
    for k in range(len(r.ids)):
        c = _colour(k)
        ax.plot(r.t, np.hypot(r.x[:, k] - r.target[0], r.y[:, k] - r.target[1]), color=c,
                lw=1.0, label=_label(r, k))
        radius = r.desired_radius.get(int(r.ids[k]), math.nan)
        if math.isfinite(radius):
            ax.axhline(radius, color=c, ls="--", lw=0.7)
    _finish_time_panel(r, ax, "distance from target (m)", "(b) Distance from the target")
    return fig


def plot_control_inputs(r: RunResult, ax: Axes | None = None) -> Figure:
    """(c) Turn-rate commands u (rad/s). Clipped to a robust range if they blow up."""
    fig, ax = _axes(ax)
    for k in range(len(r.ids)):
        ax.plot(r.t, r.u[:, k], color=_colour(k), lw=0.8, label=_label(r, k))
    finite = r.u[np.isfinite(r.u)]
    if len(finite):
        lo, hi = np.percentile(finite, [0.5, 99.5])
        span = max(hi - lo, 1e-3)
        if finite.min() < lo - 2 * span or finite.max() > hi + 2 * span:
            ax.set_ylim(lo - 0.5 * span, hi + 0.5 * span)
            ax.text(0.01, 0.98, "y-axis clipped: spikes beyond", transform=ax.transAxes,
                    va="top", fontsize=7, color="red")
    _finish_time_panel(r, ax, "u (rad/s)", "(c) Control inputs")
    return fig


def plot_inter_agent_distances(r: RunResult, ax: Axes | None = None) -> Figure:
    """(d) Every pair's centre distance, with the 2 R_s safety line."""
    fig, ax = _axes(ax)
    n = len(r.ids)
    pairs = list(itertools.combinations(range(n), 2))
    if len(pairs) <= _MAX_PAIRS_DRAWN:
        for a, b in pairs:
            d = np.hypot(r.x[:, a] - r.x[:, b], r.y[:, a] - r.y[:, b])
            ax.plot(r.t, d, lw=0.8, label=f"{int(r.ids[a])}–{int(r.ids[b])}")
    else:
        dmin = np.full(len(r.t), np.inf)
        for i in range(len(r.t)):
            p = np.column_stack([r.x[i], r.y[i]])
            p = p[np.isfinite(p[:, 0])]
            if len(p) > 1:
                from scipy.spatial import cKDTree

                dmin[i] = cKDTree(p).query(p, k=2)[0][:, 1].min()
        ax.plot(r.t, dmin, lw=1.0, color="k", label="minimum over pairs")
    ax.axhline(2 * r.safety_radius, color="red", ls="--", lw=1.0, label="2 R_s")
    _finish_time_panel(r, ax, "inter-agent distance (m)",
                       f"(d) Inter-agent distances (min {r.min_distance:.3g} m)",
                       legend={"fontsize": 6, "ncol": 2})
    return fig


def plot_graph(r: RunResult, ax: Axes | None = None, ranges: Any = None) -> Figure:
    """The interaction graph at t = 0 over the agents' positions: leaders red,
    followers green, arrows to out-neighbours, sensing ranges shaded when finite."""
    fig, ax = _axes(ax, (5.0, 5.0))
    plt = _plt()
    x0, y0, out0 = r.x[0], r.y[0], r.out_neighbour[0]
    for k in range(len(r.ids)):
        if not math.isfinite(x0[k]):
            continue
        colour = "red" if r.roles[k] == "leader" else "green"
        if ranges is not None and math.isfinite(ranges[k]):
            ax.add_patch(plt.Circle((x0[k], y0[k]), ranges[k], color=colour, alpha=0.07))
        ax.add_patch(plt.Circle((x0[k], y0[k]), r.safety_radius, color=colour, alpha=0.5))
        ax.annotate(str(int(r.ids[k])), (x0[k], y0[k]), ha="center", va="center")
        j = int(out0[k])
        if j >= 0:
            m = _col(r, j)
            ax.annotate("", xy=(x0[m], y0[m]), xytext=(x0[k], y0[k]),
                        arrowprops={"arrowstyle": "->", "color": "k", "shrinkA": 12,
                                    "shrinkB": 12})
    ax.plot(*r.target, "k*", ms=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Interaction graph at t = 0")
    return fig


def plot_out_neighbours(r: RunResult, ax: Axes | None = None) -> Figure:
    """Each follower's out-neighbour over time (step plot), entry/exit times marked."""
    fig, ax = _axes(ax, (7.0, 3.5))
    for k in range(len(r.ids)):
        if r.roles[k] != "follower":
            continue
        out = r.out_neighbour[:, k].astype(float)
        out[(out < 0) | ~np.isfinite(r.x[:, k])] = np.nan
        ax.step(r.t, out, where="post", color=_colour(k), label=f"follower {int(r.ids[k])}")
    for t in _entry_exit_times(r):
        ax.axvline(t, color="black", lw=1.0)
    for s in r.switches:
        ax.plot(s.t, s.new if s.new is not None else np.nan, "k.", ms=3)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("out-neighbour id")
    ax.set_yticks(sorted({int(i) for i in r.ids}))
    ax.set_title(f"Out-neighbours ({len(r.switches)} switch(es))")
    ax.legend(fontsize=7)
    return fig


def save_figures(r: RunResult, out: Path, ranges: Any = None) -> list[Path]:
    """Write the figure set as PNGs into ``out``; returns the paths."""
    plt = _plt()
    out.mkdir(parents=True, exist_ok=True)
    written = []
    fig, axs = plt.subplots(2, 2, figsize=(11, 9), layout="constrained")
    plot_trajectories(r, axs[0, 0])
    plot_distance_from_target(r, axs[0, 1])
    plot_control_inputs(r, axs[1, 0])
    plot_inter_agent_distances(r, axs[1, 1])
    fig.suptitle(f"{r.scenario_name}: {r.status}, {len(r.contacts)} contact(s)")
    singles = {
        "overview.png": fig,
        "trajectories.png": plot_trajectories(r),
        "distance_from_target.png": plot_distance_from_target(r),
        "control_inputs.png": plot_control_inputs(r),
        "inter_agent_distances.png": plot_inter_agent_distances(r),
        "interaction_graph.png": plot_graph(r, ranges=ranges),
    }
    if r.switches or any(r.roles[k] == "follower" for k in range(len(r.ids))):
        singles["out_neighbours.png"] = plot_out_neighbours(r)
    for name, f in singles.items():
        path = out / name
        f.savefig(path, dpi=130)
        plt.close(f)
        written.append(path)
    return written


#: Frame budget of an animation, whatever the run's length: memory stays bounded.
MAX_FRAMES = 150


def animate(
    r: RunResult, out: Path, max_frames: int | None = None, fps: int = 15
) -> list[Path]:
    """Write ``animation.gif`` (and ``animation.mp4`` where ffmpeg is available): disks,
    trails, target, desired circles and out-neighbour arrows.

    At most ``max_frames`` (default :data:`MAX_FRAMES`) frames, evenly spaced over the
    run; each is quantised to a
    256-colour palette as soon as it is drawn, so memory is about 0.3 MB per frame.
    """
    plt = _plt()
    from matplotlib import animation
    from PIL import Image

    out.mkdir(parents=True, exist_ok=True)
    budget = MAX_FRAMES if max_frames is None else max_frames
    frames = np.unique(np.linspace(0, len(r.t) - 1, min(budget, len(r.t))).astype(int))
    fig, ax = plt.subplots(figsize=(5.0, 5.0), dpi=90)
    finite_x, finite_y = r.x[np.isfinite(r.x)], r.y[np.isfinite(r.y)]
    pad = 2 * r.safety_radius
    lo = min(finite_x.min(), finite_y.min()) - pad
    hi = max(finite_x.max(), finite_y.max()) + pad
    trail = max(1, len(r.t) // 20)

    def draw(i: int) -> None:
        ax.clear()
        ax.set_xlim(lo, hi)
        ax.set_ylim(lo, hi)
        ax.set_aspect("equal")
        ax.plot(*r.target, "k*", ms=9)
        for k in range(len(r.ids)):
            if not math.isfinite(r.x[i, k]):
                continue
            c = _colour(k)
            radius = r.desired_radius.get(int(r.ids[k]), math.nan)
            if math.isfinite(radius):
                ax.add_patch(plt.Circle(r.target, radius, fill=False, color=c, lw=0.4,
                                        ls=":"))
            ax.plot(r.x[max(0, i - trail):i + 1, k], r.y[max(0, i - trail):i + 1, k],
                    color=c, lw=0.8)
            ax.add_patch(plt.Circle((r.x[i, k], r.y[i, k]), r.safety_radius, color=c,
                                    alpha=0.35))
            ax.annotate(str(int(r.ids[k])), (r.x[i, k], r.y[i, k]), ha="center",
                        va="center", fontsize=7)
            j = int(r.out_neighbour[i, k])
            if j >= 0:
                m = _col(r, j)
                ax.annotate("", xy=(r.x[i, m], r.y[i, m]), xytext=(r.x[i, k], r.y[i, k]),
                            arrowprops={"arrowstyle": "->", "color": "k", "lw": 0.6})
        hits = [c for c in r.contacts if c.start <= r.t[i] and (c.end >= r.t[i]
                                                                 or not math.isfinite(c.end))]
        ax.set_title(f"{r.scenario_name}  t = {r.t[i]:.2f} s"
                     + (f"  CONTACT x{len(hits)}" if hits else ""),
                     color="red" if hits else "black", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")

    images = []
    for i in frames:
        draw(int(i))
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3]).quantize(colors=256))
    written = [out / "animation.gif"]
    images[0].save(written[0], save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0)
    if animation.writers.is_available("ffmpeg"):
        anim = animation.FuncAnimation(fig, lambda n: draw(int(frames[n])), frames=len(frames))
        anim.save(out / "animation.mp4", writer="ffmpeg", fps=fps)
        written.append(out / "animation.mp4")
    plt.close(fig)
    return written
