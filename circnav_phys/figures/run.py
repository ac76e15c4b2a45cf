"""Figures of a run, drawn headless (Agg). With :mod:`~circnav_phys.figures.marks` (the
marks and key they share) and :mod:`~circnav_phys.figures.animation` (the GIF), the only
modules that import matplotlib for a run, lazily.

Each ``plot_*`` function takes a :class:`~circnav_phys.sim.records.RunResult` and an
optional ``ax``, and returns the figure. :func:`save_figures` writes the paper's set:
(a) trajectories with the safety disks, (b) distance from the target, (c) control
inputs, (d) all inter-agent distances with the 2 R_s line, plus the interaction graph
at t = 0 and each follower's out-neighbour over time; :func:`animate` writes a GIF.

Every figure carries a key for every mark it draws (beside the plot or, in the
overview, below the four panels, so it never covers data). One palette holds across
figures: red means contact (contact points, contact starts, the 2 R_s line, an agent in
contact); agents take colours that are never red. Text from the scenario (its name) is
drawn literally, never as mathtext.

Up to :data:`MAX_AGENTS_KEYED` agents, every agent has its own colour and key entry.
Above it, figures colour by role (leaders blue, followers grey), draw lines from at
most :data:`MAX_SAMPLES_DRAWN` evenly spaced samples (the key says so), and drop the
per-agent key and id labels: a 2,000-entry legend made a 2,000-agent run's figures take
minutes and over a gigabyte.

:func:`save_figures` and :func:`animate` never raise for a drawing or writing problem
(KeyboardInterrupt and SystemExit still pass): a figure that fails is skipped, its file
removed, and reported as a :class:`FigureFailure`; every other figure is still written.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt

from ..sim.records import RunResult, target_track
from . import marks as mk
from .animation import MAX_FRAMES
from .marks import MAX_AGENTS_KEYED, MAX_SAMPLES_DRAWN

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "MAX_AGENTS_KEYED",
    "MAX_FRAMES",
    "MAX_SAMPLES_DRAWN",
    "FigureFailure",
    "animate",
    "plot_control_inputs",
    "plot_distance_from_target",
    "plot_graph",
    "plot_inter_agent_distances",
    "plot_out_neighbours",
    "plot_overview",
    "plot_trajectories",
    "save_figures",
]

FloatArray = npt.NDArray[np.float64]


class FigureFailure(NamedTuple):
    """A figure that could not be drawn or written; the others were."""

    name: str
    """File name of the figure (``overview.png``, ``animation.gif`` ...)."""
    reason: str
    """What went wrong: the exception's type and message."""


#: Above this many pairs the distance panel shows the minimum over pairs only.
_MAX_PAIRS_DRAWN = 45
_DPI = 130


def _axes(ax: Axes | None, size: tuple[float, float] = (6.6, 4.0)) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    fig, new = mk.pyplot().subplots(figsize=size, layout="constrained")
    return fig, new


def _draw_trajectories(r: RunResult, ax: Axes, key: mk.Key) -> None:
    colours = mk.agent_colours(r)
    mk.agent_key(r, key, colours)
    present, first, last = mk.first_last(r)
    cols = np.flatnonzero(present)
    cs = [colours[k] for k in cols]
    mk.line_collection(ax, r.x[:, cols], r.y[:, cols], cs, mk.sample_stride(r), lw=1.0)
    start = np.column_stack([r.x[first[cols], cols], r.y[first[cols], cols]])
    end = np.column_stack([r.x[last[cols], cols], r.y[last[cols], cols]])
    mk.disks(ax, start, r.safety_radius, {"edgecolors": cs, "linestyles": "--", "lw": 0.8})
    mk.disks(ax, end, r.safety_radius, {"edgecolors": cs, "lw": 1.2})
    ax.scatter(start[:, 0], start[:, 1], s=9 if mk.keyed(r) else 1, c=cs, zorder=3)
    key.disk("R_s disk at start (dashed)", fill=False, ls="--", ec="0.3")
    key.disk("R_s disk at end (solid)", fill=False, ec="0.3", lw=1.2)
    key.line("start position", marker="o", ms=3, color="0.3", ls="none")
    want = mk.desired_radii(r, cols.tolist())
    if want:
        # about the target at the end, where the agents' end disks are
        at = mk.target_at_row(r, len(r.t) - 1) if mk.moving_target(r) else r.target
        centre = np.tile(np.asarray(at, float), (len(want), 1))
        mk.disks(ax, centre, [w[0] for w in want],
                 {"edgecolors": [w[1] for w in want], "linestyles": ":", "lw": 0.6})
        # one entry for (a)'s circles and (b)'s radii (issue 26 item 14); where the
        # circles are centred is said by the target's entry
        key.disk(mk.DESIRED_KEY, fill=False, ls=":", ec="0.3")
    mk.undrawn_radii_key(r, key, cols.tolist())
    mk.draw_target(r, ax, key)
    mk.draw_obstacles(r, ax, key)
    if r.contacts:
        ax.plot([c.x for c in r.contacts], [c.y for c in r.contacts], "x", color=mk.CONTACT,
                ms=8, mew=2, ls="none")
        key.line(f"contact point ({len(r.contacts)})", marker="x", color=mk.CONTACT, ms=7,
                 mew=2, ls="none")
    mk.sampling_key(r, key)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("(a) Trajectories" + (f" — {len(r.contacts)} contact(s)" if r.contacts
                                       else ""))


def _draw_distance_from_target(r: RunResult, ax: Axes, key: mk.Key) -> None:
    colours = mk.agent_colours(r)
    mk.agent_key(r, key, colours)
    if mk.moving_target(r):  # from the target where it was at each time
        tx, ty = target_track(r)
        d = np.hypot(r.x - tx[:, None], r.y - ty[:, None])
    else:
        d = np.hypot(r.x - r.target[0], r.y - r.target[1])
    mk.line_collection(ax, r.t, d, colours, mk.sample_stride(r), lw=1.0)
    pairs = mk.desired_radii(r, range(len(r.ids)))
    if pairs:
        from matplotlib.collections import LineCollection

        ax.add_collection(LineCollection([[(0, rad), (1, rad)] for rad, _ in pairs],
                                         colors=[c for _, c in pairs], linestyles=":",
                                         lw=0.9, transform=ax.get_yaxis_transform()),
                          autolim=False)
        mk.include(ax, np.full(len(pairs), r.t[0] if len(r.t) else 0.0), [p[0] for p in pairs])
        key.line(mk.DESIRED_KEY, color="0.3", ls=":", lw=0.9)
    mk.undrawn_radii_key(r, key, range(len(r.ids)))
    mk.mark_events(r, ax, key)
    mk.sampling_key(r, key)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance from target (m)")
    ax.set_title("(b) Distance from the moving target" if mk.moving_target(r)
                 else "(b) Distance from the target")


def _draw_control_inputs(r: RunResult, ax: Axes, key: mk.Key, label: str = "") -> None:
    colours = mk.agent_colours(r)
    mk.agent_key(r, key, colours)
    with np.errstate(over="ignore"):  # autoscaling |u| near 1e308: the axis is clipped below
        mk.line_collection(ax, r.t, r.u, colours, mk.sample_stride(r), lw=0.8)
    shown = mk.clip_range(r.u)
    if shown is not None:
        ax.set_ylim(*shown)
        finite = r.u[np.isfinite(r.u)]
        outside = int(((finite < shown[0]) | (finite > shown[1])).sum())
        key.add(f"{label}u axis clipped to [{shown[0]:.3g}, {shown[1]:.3g}] rad/s:\n"
                f"{outside} of {len(finite)} samples lie outside;\n"
                f"true range [{finite.min():.3g}, {finite.max():.3g}] rad/s")
    mk.mark_events(r, ax, key)
    mk.sampling_key(r, key)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("u (rad/s)" + (", axis clipped" if shown is not None else ""))
    ax.set_title("(c) Control inputs")


def _min_over_pairs(r: RunResult, stride: int) -> tuple[FloatArray, FloatArray]:
    from scipy.spatial import cKDTree

    rows = mk.rows_drawn(len(r.t), stride)
    dmin = np.full(len(rows), np.nan)
    for j, i in enumerate(rows):
        p = np.column_stack([r.x[i], r.y[i]])
        p = p[np.isfinite(p).all(axis=1)]
        if len(p) > 1:
            dmin[j] = cKDTree(p).query(p, k=2)[0][:, 1].min()
    return r.t[rows], dmin


def _draw_inter_agent_distances(r: RunResult, ax: Axes, key: mk.Key, pair_key: mk.Key) -> None:
    n_pairs = len(r.ids) * (len(r.ids) - 1) // 2
    if n_pairs <= _MAX_PAIRS_DRAWN:
        # a (colour, line style) per pair from the pairs' own palette, never an agent's
        # colour (issue 26 item 14): 8 colours times 6 styles >= 45 pairs
        colours, styles = mk.PAIR_COLOURS, mk.PAIR_STYLES
        for n, (a, b) in enumerate(itertools.combinations(range(len(r.ids)), 2)):
            c = colours[n % len(colours)]
            ls = styles[n // len(colours) % len(styles)]
            ax.plot(r.t, np.hypot(r.x[:, a] - r.x[:, b], r.y[:, a] - r.y[:, b]), color=c,
                    ls=ls, lw=0.8)
            pair_key.line(f"{int(r.ids[a])}–{int(r.ids[b])}", color=c, ls=ls, lw=0.8)
    else:
        t, dmin = _min_over_pairs(r, mk.sample_stride(r))
        ax.plot(t, dmin, lw=1.0, color="k")
        pair_key.line(f"minimum over {n_pairs:,} pairs", color="k", lw=1.0)
        mk.sampling_key(r, key)
    ax.axhline(2 * r.safety_radius, color=mk.CONTACT, ls="--", lw=1.0)
    key.line(f"2 R_s = {2 * r.safety_radius:g} m: contact below", color=mk.CONTACT, ls="--")
    mk.mark_events(r, ax, key)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("inter-agent distance (m)")
    ax.set_title(f"(d) Inter-agent distances (min {r.min_distance:.3g} m)")


def _one_panel(r: RunResult, ax: Axes | None, draw: Callable[[RunResult, Axes, mk.Key], None],
               size: tuple[float, float] = (6.6, 4.0)) -> Figure:
    fig, ax = _axes(ax, size)
    key = mk.Key()
    draw(r, ax, key)
    key.beside(ax)
    return fig


def plot_trajectories(r: RunResult, ax: Axes | None = None) -> Figure:
    """(a) Paths with the safety disks at the start (dashed) and end (solid), the desired
    circles (dotted) and the contact points."""
    return _one_panel(r, ax, _draw_trajectories, size=(7.0, 5.0))


def plot_distance_from_target(r: RunResult, ax: Axes | None = None) -> Figure:
    """(b) Distance of every agent from the target, desired radii dotted."""
    return _one_panel(r, ax, _draw_distance_from_target)


def plot_control_inputs(r: RunResult, ax: Axes | None = None) -> Figure:
    """(c) Turn-rate commands u (rad/s). The axis is clipped (and the key says to what,
    and what the true range is) when spikes would flatten the rest."""
    return _one_panel(r, ax, _draw_control_inputs)


def plot_inter_agent_distances(r: RunResult, ax: Axes | None = None) -> Figure:
    """(d) Every pair's centre distance (or the minimum over pairs), with the 2 R_s line."""
    return _one_panel(r, ax, lambda r, ax, key: _draw_inter_agent_distances(r, ax, key, key))


def plot_overview(r: RunResult) -> Figure:
    """Panels (a)-(d) with one key below them (agents and marks), (d)'s pairs beside it."""
    fig, axs = mk.pyplot().subplots(2, 2, figsize=(12, 10), layout="constrained")
    key, pair_key = mk.Key(), mk.Key()
    _draw_trajectories(r, axs[0, 0], key)
    _draw_distance_from_target(r, axs[0, 1], key)
    _draw_control_inputs(r, axs[1, 0], key, label="(c) ")
    _draw_inter_agent_distances(r, axs[1, 1], key, pair_key)
    if pair_key.entries:
        pair_key.beside(axs[1, 1], title="pair", ncol=1 + len(pair_key.entries) // 16)
    key.below(fig, ncol=5, fontsize=8)  # in as many columns as fit
    config = f"\n{r.safety['configuration']}" if r.safety else ""  # which law ran
    fig.suptitle(f"{r.scenario_name}: {r.status}, {len(r.contacts)} contact(s){config}",
                 parse_math=False)
    return fig


def plot_graph(r: RunResult, ax: Axes | None = None,
               ranges: Sequence[float] | None = None) -> Figure:
    """The interaction graph at t = 0 over the agents' positions: safety disks in the
    agents' colours (leaders outlined black), arrows to out-neighbours, sensing ranges
    shaded where finite (``ranges``: m per agent, in ``r.ids`` order)."""
    fig, ax = _axes(ax, (7.0, 5.0))
    key = mk.Key()
    colours = mk.agent_colours(r)
    mk.agent_key(r, key, colours)
    xy = np.column_stack([r.x[0], r.y[0]]) if len(r.t) else np.zeros((0, 2))
    here = np.flatnonzero(np.isfinite(xy).all(axis=1))
    lead = [k for k in here if r.roles[k] == "leader"]
    if ranges is not None:
        rng = [(k, float(ranges[k])) for k in here.tolist() if math.isfinite(ranges[k])]
        if rng:
            mk.disks(ax, xy[[k for k, _ in rng]], [v for _, v in rng],
                     {"facecolors": [colours[k] for k, _ in rng], "alpha": 0.07})
            key.disk("sensing range", color="0.3", alpha=0.15)
    cs = [colours[k] for k in here]
    mk.disks(ax, xy[here], r.safety_radius, {"facecolors": cs, "edgecolors": cs, "alpha": 0.55})
    key.disk("R_s disk (agent's colour)" if mk.keyed(r) else "R_s disk (role colour)",
             color="0.5", alpha=0.55)
    if lead:
        mk.disks(ax, xy[lead], r.safety_radius, {"edgecolors": "black", "lw": 2.0})
        key.disk("leader (black outline)", fill=False, ec="black", lw=2.0)
    ends = [(k, mk.column(r, int(r.out_neighbour[0, k]))) for k in here]
    ends = [(k, m) for k, m in ends if m >= 0 and np.isfinite(xy[m]).all()]
    if ends:
        s, v = xy[[k for k, _ in ends]], xy[[m for _, m in ends]] - xy[[k for k, _ in ends]]
        length = np.hypot(v[:, 0], v[:, 1])
        # from disk edge to disk edge where the disks are apart, centre to centre if not
        trim = np.where(length > 2.2 * r.safety_radius,
                        r.safety_radius / np.maximum(length, 1e-300), 0.0)[:, None]
        s, v = s + v * trim, v * (1 - 2 * trim)
        ax.quiver(s[:, 0], s[:, 1], v[:, 0], v[:, 1], angles="xy", scale_units="xy",
                  scale=1, width=0.004 if mk.keyed(r) else 0.001, color="black")
        key.line("→ out-neighbour (the agent it follows)", color="black", lw=1.0)
    if mk.keyed(r):
        for k in here:
            ax.annotate(str(int(r.ids[k])), tuple(xy[k]), ha="center", va="center")
        key.add("numbers: agent ids")
    mk.include(ax, xy[here, 0] + np.array([[-1], [1]]) * r.safety_radius,
               xy[here, 1] + np.array([[-1], [1]]) * r.safety_radius)
    if mk.moving_target(r):
        at = mk.target_at_row(r, 0)
        mk.include(ax, [at[0]], [at[1]])
        ax.plot(*at, "k*", ms=9)
        key.line("target at t = 0", marker="*", color="k", ms=8, ls="none")
    else:
        mk.include(ax, [r.target[0]], [r.target[1]])
        ax.plot(*r.target, "k*", ms=9)
        key.line("target", marker="*", color="k", ms=8, ls="none")
    mk.draw_obstacles(r, ax, key)  # they hide agents from each other's sensors
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Interaction graph at t = 0")
    key.beside(ax)
    return fig


def plot_out_neighbours(r: RunResult, ax: Axes | None = None) -> Figure:
    """Each follower's out-neighbour over time (step plot), switches and entry/exit times
    marked. Above :data:`MAX_AGENTS_KEYED` agents: the switches only, per follower."""
    fig, ax = _axes(ax, (7.5, 3.8))
    key = mk.Key()
    colours = mk.agent_colours(r)
    if mk.keyed(r):
        for k in range(len(r.ids)):
            if r.roles[k] != "follower":
                continue
            out = r.out_neighbour[:, k].astype(float)
            out[(out < 0) | ~np.isfinite(r.x[:, k])] = np.nan
            ax.step(r.t, out, where="post", color=colours[k])
            key.line(f"follower {int(r.ids[k])}", color=colours[k])
        sw = [(s.t, s.new) for s in r.switches if s.new is not None]
        ax.set_ylabel("out-neighbour id")
        ax.set_yticks(sorted({int(i) for i in r.ids}))
        words = "switch (to the new out-neighbour)"
    else:
        sw = [(s.t, s.agent) for s in r.switches]
        ax.set_ylabel("follower id")
        words = "switch (of this follower)"
    if sw:
        ax.plot([p[0] for p in sw], [p[1] for p in sw], "k.", ms=3)
        key.line(f"{words} ({len(r.switches)})", marker=".", color="k", ls="none")
    mk.mark_entries_exits(r, ax, key)
    if len(r.t):
        ax.set_xlim(r.t[0], max(r.t[-1], r.t[0] + 1e-9))
    ax.set_xlabel("t (s)")
    ax.set_title(f"Out-neighbours ({len(r.switches)} switch(es))")
    key.beside(ax)
    return fig


def _reason(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    return text if len(text) <= 300 else text[:297] + "..."


def _write_guarded(name: str, path: Path, draw: Callable[[], None],
                   failures: list[FigureFailure]) -> None:
    """Run ``draw`` (which writes ``path``); on any Exception remove the file (no half or
    stale figure remains under that name), close its figures and record the failure."""
    plt = mk.pyplot()
    before = set(plt.get_fignums())
    try:
        draw()
    except Exception as exc:  # any drawing or writing problem: a figure never ends a run
        failures.append(FigureFailure(name, _reason(exc)))
        try:
            path.unlink(missing_ok=True)
        except OSError:
            pass
    finally:
        for num in set(plt.get_fignums()) - before:
            plt.close(num)


def save_figures(r: RunResult, out: Path, ranges: Sequence[float] | None = None,
                 figures: Collection[str] | None = None) -> list[FigureFailure]:
    """Write the figure set as PNGs into ``out``: overview.png, one PNG per panel
    (trajectories, distance_from_target, control_inputs, inter_agent_distances),
    interaction_graph.png and, when there are followers, out_neighbours.png; only the
    ones named in ``figures`` when given. ``ranges``: sensing range (m) per agent, in
    ``r.ids`` order, shaded in the interaction graph.

    Never raises for a drawing or writing problem (KeyboardInterrupt and SystemExit
    pass): returns the figures that failed, empty when all were written. A failed
    figure leaves no file under its name; every other figure is still written.
    """
    makers: dict[str, Callable[[], Figure]] = {
        "overview.png": lambda: plot_overview(r),
        "trajectories.png": lambda: plot_trajectories(r),
        "distance_from_target.png": lambda: plot_distance_from_target(r),
        "control_inputs.png": lambda: plot_control_inputs(r),
        "inter_agent_distances.png": lambda: plot_inter_agent_distances(r),
        "interaction_graph.png": lambda: plot_graph(r, ranges=ranges),
    }
    if r.switches or "follower" in r.roles:
        makers["out_neighbours.png"] = lambda: plot_out_neighbours(r)
    unknown = set(figures or ()) - set(makers) - {"out_neighbours.png"}
    if unknown:
        raise ValueError(f"no such figure: {', '.join(sorted(unknown))}")
    failures: list[FigureFailure] = []
    for name, make in makers.items():
        if figures is not None and name not in figures:
            continue
        path = out / name

        def draw(make: Callable[[], Figure] = make, path: Path = path) -> None:
            out.mkdir(parents=True, exist_ok=True)
            make().savefig(path, dpi=_DPI)

        _write_guarded(name, path, draw, failures)
    return failures


def animate(r: RunResult, out: Path, max_frames: int | None = None,
            fps: int = 15, progress: Callable[[str, int, int], None] | None = None
            ) -> list[FigureFailure]:
    """Write ``animation.gif`` (and ``animation.mp4`` where ffmpeg is available): disks,
    trails, target, desired circles, out-neighbour arrows and contacts, with a key as in
    the figures, 860 x 640 px. The view follows the agents: each frame is zoomed to the
    agents' extent then (disks, trails, the target), smoothed over neighbouring frames,
    with a margin; nothing present is outside it
    (:func:`~circnav_phys.figures.animation.view_limits`).

    At most ``max_frames`` (default :data:`MAX_FRAMES`) frames, evenly spaced over the
    run; each GIF frame is quantised to a 256-colour palette as soon as it is drawn, so
    memory is about 0.55 MB per frame. Never raises for a drawing or writing problem:
    returns the files that failed, as :func:`save_figures` does. ``progress(name, done,
    total)`` is called after each frame of each file.
    """
    from .animation import ffmpeg_available, write_animation

    budget = MAX_FRAMES if max_frames is None else max_frames
    failures: list[FigureFailure] = []
    names = ["animation.gif"]
    if ffmpeg_available():
        names.append("animation.mp4")
    for name in names:
        path = out / name

        def draw(path: Path = path, name: str = name) -> None:
            out.mkdir(parents=True, exist_ok=True)
            write_animation(r, path, budget, fps, None if progress is None else (
                lambda done, total: progress(name, done, total)))

        _write_guarded(name, path, draw, failures)
    return failures
