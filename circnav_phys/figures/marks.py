"""The marks every figure shares: the palette, the key, and drawing primitives that put
any number of agents on an axes as one artist each (collections), so the figures of a
2,000-agent run cost about what a 4-agent run's do. Internal to the rendering modules
(:mod:`circnav_phys.figures.run`); matplotlib is imported lazily with the Agg backend.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..scenario.obstacles import ObstacleGeometry
from ..sim.records import RunResult, target_track

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "AGENT_COLOURS", "CONTACT", "DESIRED_KEY", "DRAWABLE", "FILTER_ACTIVE", "MARKED_KINDS",
    "MAX_AGENTS_KEYED", "MAX_SAMPLES_DRAWN", "NAME_GAP", "OBSTACLE_EDGE", "OBSTACLE_FACE",
    "PAIR_COLOURS", "PAIR_STYLES", "ROLE_COLOURS", "Key", "agent_colours", "agent_key",
    "clip_range", "column", "contact_agents", "desired_radii", "disks", "draw_obstacles",
    "draw_target", "filter_spans", "first_last", "include", "keyed", "line_collection",
    "mark_entries_exits", "mark_events", "mark_filter_active", "moving_target",
    "obstacle_key", "obstacle_outline", "pyplot", "rows_drawn", "sample_stride", "sampling_key",
    "target_at_row", "undrawn_radii_key", "vlines",
]

FloatArray = npt.NDArray[np.float64]

#: Up to this many agents each has its own colour and key entry: 18 is the number of
#: distinct non-red colours in the palette (*choice*). Above it figures colour by role,
#: drop the per-agent key and id labels, and decimate lines over time.
MAX_AGENTS_KEYED = 18
#: Above MAX_AGENTS_KEYED, lines over time use at most this many samples (*choice*).
MAX_SAMPLES_DRAWN = 1000

#: Axis limits beyond this magnitude break matplotlib's tick maths: such axes are clipped.
DRAWABLE = 1e300

#: Red means contact, in every figure; no agent is drawn red.
CONTACT = "#d62728"
#: tab20 without its two reds (red means contact), strong colours first.
AGENT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2",
                 "#7f7f7f", "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a",
                 "#c5b0d5", "#c49c94", "#f7b6d2", "#c7c7c7", "#dbdb8d", "#9edae5")
ROLE_COLOURS = {"leader": "#1f77b4", "follower": "#7f7f7f"}
#: Pairs (panel (d)) have colours of their own, none an agent's (issue 26 item 14): dark
#: hues chosen for the largest CIELAB distance from AGENT_COLOURS, black, the obstacles'
#: grey and the contact red (*choice*), each with PAIR_STYLES in turn: 8 x 6 = 48 pairs.
PAIR_COLOURS = ("#5b01a5", "#085424", "#a21d9a", "#8c6d31", "#25ab82", "#393b79",
                "#6c1b4e", "#10746c")
PAIR_STYLES: tuple[Any, ...] = ("-", "-.", (0, (4, 1, 1, 1, 1, 1)), "--", ":",
                                (0, (6, 2)))
#: The filter's activity strip at the top of the time panels (issue 22): the filter changed
#: a command there. Not red, not an agent's or a pair's colour.
FILTER_ACTIVE = "#f0c419"
#: An obstacle's name is this many points above its bounding box: more than half a
#: contact cross (8 pt, edge 2 pt) high.
NAME_GAP = 8.0
#: The one key entry of the desired circles (panel (a)) and radii (panel (b)).
DESIRED_KEY = "desired radius (dotted)"
#: Obstacles are grey, filled, below every agent mark (issue 15).
OBSTACLE_FACE = "0.82"
OBSTACLE_EDGE = "0.35"
MARKED_KINDS = {
    "barrier_breach": ("^", "barrier_breach: |z₂| ≥ η"),
    "singular_A": ("v", "singular_A: |A| below threshold"),
    "nonfinite": ("X", "nonfinite: command or position not finite"),
    # the safety filter's episodes (issues 14, 22): each marks where one began
    "filter_infeasible": ("s", "filter_infeasible: no safe turn rate within the bound"),
    "filter_uncertified": ("D", "filter_uncertified: a pair the barrier does not certify"),
}


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def keyed(r: RunResult) -> bool:
    """Whether each agent gets its own colour and key entry."""
    return len(r.ids) <= MAX_AGENTS_KEYED


def agent_colours(r: RunResult) -> list[str]:
    """One colour per column: the agent's own, or its role's above MAX_AGENTS_KEYED."""
    if keyed(r):
        return [AGENT_COLOURS[k % len(AGENT_COLOURS)] for k in range(len(r.ids))]
    return [ROLE_COLOURS.get(role, "black") for role in r.roles]


def desired_radii(r: RunResult, cols: Sequence[int]) -> list[tuple[float, str]]:
    """(radius m, colour) of the desired circles of columns ``cols``: one per agent in its
    colour, or above MAX_AGENTS_KEYED one grey circle per distinct radius (to 1 cm)."""
    colours = agent_colours(r)
    radii = [(r.desired_radius.get(int(r.ids[k]), math.nan), colours[k]) for k in cols]
    radii = [(v, c) for v, c in radii if math.isfinite(v)]
    if keyed(r):
        return radii
    return list({round(v, 2): (v, "0.4") for v, _ in radii}.values())


def undrawn_radii_key(r: RunResult, key: Key, cols: Sequence[int]) -> None:
    """Say in the key which of columns ``cols`` have no desired circle drawn, and why: an
    agent with no objective is judged on safety only (issue 21), so it has no desired
    radius; drawing the paper's rule instead would show a target it is not aiming at.
    Above MAX_AGENTS_KEYED, one entry per reason with the count."""
    why: dict[str, list[int]] = {}
    for k in cols:
        aid = int(r.ids[k])
        if math.isfinite(r.desired_radius.get(aid, math.nan)):
            continue
        objective = r.objectives.get(aid)
        words = ("no objective: judged on safety only"
                 if objective is not None and objective.source == "none"
                 else "it has none")
        why.setdefault(words, []).append(aid)
    for words, ids in why.items():
        who = (f"agent {ids[0]}" if len(ids) == 1 else
               f"agents {', '.join(map(str, ids))}" if keyed(r) else f"{len(ids)} agents")
        key.add(f"{who}: no desired radius drawn ({words})")


def sample_stride(r: RunResult) -> int:
    """Draw every this-many-th recorded sample (1 up to MAX_AGENTS_KEYED agents)."""
    return 1 if keyed(r) else max(1, math.ceil(len(r.t) / MAX_SAMPLES_DRAWN))


def column(r: RunResult, agent: int) -> int:
    """The column of agent id ``agent``, -1 for none."""
    hits = np.flatnonzero(r.ids == agent)
    return int(hits[0]) if len(hits) else -1


class Key:
    """The key of one figure: an entry per kind of mark drawn, in drawing order."""

    def __init__(self) -> None:
        self.entries: dict[str, Any] = {}

    def add(self, label: str, handle: Any = None) -> None:
        from matplotlib.lines import Line2D

        self.entries.setdefault(label, handle if handle is not None
                                else Line2D([], [], linestyle="none"))

    def line(self, label: str, **style: Any) -> None:
        from matplotlib.lines import Line2D

        self.add(label, Line2D([], [], **style))

    def disk(self, label: str, **style: Any) -> None:
        from matplotlib.patches import Circle

        self.add(label, Circle((0, 0), 1, **style))

    def _legend(self, where: Any, **kw: Any) -> Any:
        from matplotlib.legend_handler import HandlerPatch
        from matplotlib.patches import Circle

        def circle(legend: Any, orig_handle: Any, xdescent: float, ydescent: float,
                   width: float, height: float, fontsize: float) -> Any:
            return Circle((width / 2 - xdescent, height / 2 - ydescent), 0.7 * height,
                          linestyle=orig_handle.get_linestyle())

        kw = {"fontsize": 7, "handler_map": {Circle: HandlerPatch(patch_func=circle)}, **kw}
        return where.legend(list(self.entries.values()), list(self.entries), **kw)

    def beside(self, ax: Axes, **kw: Any) -> Any:
        """The key as a legend to the right of ``ax``, outside it: it covers no data."""
        return self._legend(ax, **{"loc": "upper left", "bbox_to_anchor": (1.02, 1.0),
                                   "borderaxespad": 0.0, **kw})

    def on(self, fig: Any, **kw: Any) -> Any:
        """The key as a figure legend (placed by ``kw``)."""
        return self._legend(fig, **kw)

    def below(self, fig: Any, ncol: int = 5, **kw: Any) -> Any:
        """The key as a figure legend below the panels, in as many columns (at most
        ``ncol``) as fit the figure's width: a wide key was cut off at both edges
        (issue 26 item 14). Columns are measured with the figure's renderer."""
        renderer = fig.canvas.get_renderer()
        room = 0.98 * fig.bbox.width
        legend = None
        for n in range(max(1, ncol), 0, -1):
            if legend is not None:
                legend.remove()
            legend = self._legend(fig, **{"loc": "outside lower center", "ncol": n, **kw})
            if legend.get_window_extent(renderer).width <= room:
                break
        return legend


def agent_key(r: RunResult, key: Key, colours: Sequence[str]) -> None:
    """An entry per agent, or per role above MAX_AGENTS_KEYED."""
    if keyed(r):
        for k, aid in enumerate(r.ids.tolist()):
            key.line(f"agent {aid} ({r.roles[k]})", color=colours[k], lw=1.5)
        return
    for role in ("leader", "follower"):
        n = sum(1 for x in r.roles if x == role)
        if n:
            key.line(f"{role}s ({n})", color=ROLE_COLOURS[role], lw=1.5)


def sampling_key(r: RunResult, key: Key) -> None:
    """Say so in the key when lines are drawn from a subset of the samples."""
    s = sample_stride(r)
    if s > 1:
        key.add(f"lines: 1 sample in {s} of {len(r.t)} drawn")


def rows_drawn(n: int, stride: int) -> npt.NDArray[np.intp]:
    """Every ``stride``-th of ``n`` rows, and the last."""
    return np.unique(np.r_[np.arange(0, n, stride), n - 1]) if n else np.zeros(0, np.intp)


def line_collection(ax: Axes, xs: FloatArray, ys: FloatArray, colours: Sequence[str],
                    stride: int, **style: Any) -> None:
    """One artist for the lines of every column of ``ys`` (T, N) against ``xs`` (T, N)
    or (T,), from every ``stride``-th row; NaN gaps stay gaps. Data limits follow."""
    from matplotlib.collections import LineCollection

    rows = rows_drawn(len(ys), stride)
    x = xs[rows].T if xs.ndim == 2 else np.broadcast_to(xs[rows], (ys.shape[1], len(rows)))
    seg = np.stack([x, ys[rows].T], axis=-1)
    ax.add_collection(LineCollection(list(seg), colors=list(colours), **style),
                      autolim=False)
    include(ax, xs, ys)


def include(ax: Axes, xs: Any, ys: Any) -> None:
    """Extend the data limits to the finite values of ``xs`` and ``ys`` and rescale."""
    xf, yf = (a[np.isfinite(a)] for a in (np.asarray(xs, float), np.asarray(ys, float)))
    if len(xf) and len(yf):
        ax.update_datalim([(xf.min(), yf.min()), (xf.max(), yf.max())])
        ax.autoscale_view()


def disks(ax: Axes, xy: FloatArray, radius: Any, style: dict[str, Any]) -> None:
    """Circles of data-unit ``radius`` (scalar or per row) at ``xy`` (M, 2), one artist
    whatever M; rows with a non-finite centre are skipped (with their colours)."""
    from matplotlib.collections import EllipseCollection

    ok = np.all(np.isfinite(xy), axis=1, keepdims=False).reshape(len(xy))
    keep: list[bool] = ok.tolist()
    width = 2 * np.broadcast_to(np.asarray(radius, float), (len(xy),))[ok]
    style = {"facecolors": "none", **style}
    for name in ("facecolors", "edgecolors"):
        if isinstance(style.get(name), list):
            style[name] = [c for c, k in zip(style[name], keep, strict=True) if k]
    ax.add_collection(EllipseCollection(width, width, np.zeros(len(width)), units="xy",
                                        offsets=xy[ok], offset_transform=ax.transData,
                                        **style), autolim=False)


def first_last(r: RunResult) -> tuple[Any, Any, Any]:
    """Per column: present at all, first and last recorded row where present."""
    ok = np.isfinite(r.x)
    present = ok.any(axis=0)
    first = np.argmax(ok, axis=0)
    last = len(r.t) - 1 - np.argmax(ok[::-1], axis=0)
    return present, first, last


def vlines(ax: Axes, times: Sequence[float], **style: Any) -> None:
    """Full-height vertical lines at ``times``, one artist, not part of the data limits."""
    from matplotlib.collections import LineCollection

    segs = [[(t, 0.0), (t, 1.0)] for t in times if math.isfinite(t)]
    ax.add_collection(LineCollection(segs, transform=ax.get_xaxis_transform(), **style),
                      autolim=False)


def mark_events(r: RunResult, ax: Axes, key: Key) -> None:
    """Contact starts, monitor events and entries/exits on a panel over time."""
    if r.contacts:
        vlines(ax, [c.start for c in r.contacts], colors=CONTACT, lw=0.8, alpha=0.6)
        key.line(f"contact starts ({len(r.contacts)})", color=CONTACT, lw=0.8, alpha=0.6)
    colour_of = dict(zip(r.ids.tolist(), agent_colours(r), strict=True))
    whose = "agent's colour" if keyed(r) else "role colour"
    for kind, (marker, words) in MARKED_KINDS.items():
        hits = [m for m in r.monitors if m.kind == kind]
        if not hits:
            continue
        groups: dict[str, list[float]] = {}
        for m in hits:
            groups.setdefault(colour_of.get(m.agent, "black"), []).append(m.t)
        for colour, ts in groups.items():
            ax.plot(ts, np.zeros(len(ts)), marker, color=colour, ms=6, ls="none",
                    transform=ax.get_xaxis_transform(), clip_on=False)
        key.line(f"{words} ({len(hits)}; {whose})", marker=marker, color="0.3",
                 ms=6, ls="none")
    mark_filter_active(r, ax, key)
    mark_entries_exits(r, ax, key)


def filter_spans(r: RunResult) -> list[tuple[float, float]]:
    """The time intervals (s) in which the safety filter changed some agent's command
    (``r.filter_active``), each [start, end), contiguous rows merged; the last row's
    interval ends at the end of the run."""
    active = np.asarray(r.filter_active)
    if not len(active) or len(active) != len(r.t):
        return []
    ends = np.r_[r.t[1:], max(float(r.duration_simulated), float(r.t[-1]))]
    spans: list[tuple[float, float]] = []
    for i in np.flatnonzero(active > 0).tolist():
        a, b = float(r.t[i]), float(ends[i])
        if spans and spans[-1][1] >= a:
            spans[-1] = (spans[-1][0], max(b, spans[-1][1]))
        else:
            spans.append((a, b))
    return spans


def mark_filter_active(r: RunResult, ax: Axes, key: Key) -> None:
    """A strip along the top of a panel over time where the safety filter changed a
    command (issue 22), one artist below the lines; edged, so that a single step stays
    visible."""
    spans = filter_spans(r)
    if not spans:
        return
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    y0, y1 = 0.965, 1.0
    ax.add_collection(PolyCollection([[(a, y0), (b, y0), (b, y1), (a, y1)] for a, b in spans],
                                     transform=ax.get_xaxis_transform(),
                                     facecolors=FILTER_ACTIVE, edgecolors=FILTER_ACTIVE,
                                     lw=0.6, alpha=0.8, zorder=1.5), autolim=False)
    steps = int(np.asarray(r.filter_active).sum())
    key.add(f"filter active: changed a command (top strip; {steps} agent-steps)",
            Patch(facecolor=FILTER_ACTIVE, edgecolor=FILTER_ACTIVE))


def mark_entries_exits(r: RunResult, ax: Axes, key: Key) -> None:
    """A black line where an agent enters, a dotted one where it leaves."""
    present, first, last = first_last(r)
    entries = [float(r.t[f]) for p, f in zip(present, first, strict=True) if p and f > 0]
    exits = [float(r.t[e]) for p, e in zip(present, last, strict=True)
             if p and e < len(r.t) - 1]
    if entries:
        vlines(ax, sorted(set(entries)), colors="black", lw=1.0)
        key.line(f"agent enters ({len(entries)})", color="black", lw=1.0)
    if exits:
        vlines(ax, sorted(set(exits)), colors="black", lw=1.0, linestyles=":")
        key.line(f"agent leaves ({len(exits)})", color="black", lw=1.0, ls=":")


def clip_range(values: FloatArray) -> tuple[float, float] | None:
    """The y range to show when spikes would flatten the rest, or the data's range cannot
    be drawn; None when the whole range is shown."""
    finite = values[np.isfinite(values)]
    if not len(finite):
        return None
    lo, hi = (float(v) for v in np.percentile(finite, [0.5, 99.5]))
    vmin, vmax = float(finite.min()), float(finite.max())
    with np.errstate(over="ignore", invalid="ignore"):
        span = max(hi - lo, 1e-3)
        spiky = vmin < lo - 2 * span or vmax > hi + 2 * span
        show = (lo - 0.5 * span, hi + 0.5 * span) if spiky else (vmin, vmax)
    if not spiky and -DRAWABLE <= vmin and vmax <= DRAWABLE:
        return None
    a, b = (min(max(v, -DRAWABLE), DRAWABLE) for v in show)
    return (a, b) if a < b else (-DRAWABLE, DRAWABLE)



# ------------------------------------------------------------------ issue 15: target, obstacles


def moving_target(r: RunResult) -> bool:
    """Whether the run's target moved (its path was recorded)."""
    return len(r.target_path) > 0


def target_at_row(r: RunResult, i: int) -> tuple[float, float]:
    """The target's position (m) at recorded row ``i``."""
    if moving_target(r):
        return float(r.target_path[i, 0]), float(r.target_path[i, 1])
    return float(r.target[0]), float(r.target[1])


def draw_target(r: RunResult, ax: Axes, key: Key, upto: int | None = None) -> tuple[float, float]:
    """The target: a star where it is (at row ``upto``, default the last); a moving
    target's path up to there dashed, and a hollow star where it started. Returns where
    the star is (the centre of the desired circles)."""
    if not moving_target(r):
        include(ax, [r.target[0]], [r.target[1]])
        ax.plot(*r.target, "k*", ms=9)
        key.line("target", marker="*", color="k", ms=8, ls="none")
        return float(r.target[0]), float(r.target[1])
    tx, ty = target_track(r)
    end = len(tx) - 1 if upto is None else upto
    ax.plot(tx[: end + 1], ty[: end + 1], color="k", ls="--", lw=0.9)
    include(ax, tx, ty)
    ax.plot(tx[0], ty[0], "*", mfc="none", mec="k", ms=9, ls="none")
    ax.plot(tx[end], ty[end], "k*", ms=9)
    key.line("target's path (dashed)", color="k", ls="--", lw=0.9)
    key.line("target at start", marker="*", mfc="none", mec="k", ms=8, ls="none")
    key.line(("target now" if upto is not None else "target at end")
             + " (the desired circles' centre)", marker="*", color="k", ms=8, ls="none")
    return float(tx[end]), float(ty[end])


def obstacle_outline(g: ObstacleGeometry, points: int = 48) -> FloatArray:
    """The obstacle's outline (K, 2) m, anticlockwise: the circle, the wall's capsule
    (its two ends when zero-width), or the polygon."""
    core = np.asarray(g.points, dtype=np.float64)
    if g.kind == "polygon" or g.radius == 0.0:
        return core
    if len(core) == 1:
        a = np.linspace(0.0, 2 * np.pi, points, endpoint=False)
        return core[0] + g.radius * np.column_stack([np.cos(a), np.sin(a)])
    (x0, y0), (x1, y1) = core
    h = math.atan2(y1 - y0, x1 - x0)
    half = np.linspace(-np.pi / 2, np.pi / 2, points // 2)
    cap_b = core[1] + g.radius * np.column_stack([np.cos(h + half), np.sin(h + half)])
    cap_a = core[0] + g.radius * np.column_stack([np.cos(h + np.pi + half),
                                                   np.sin(h + np.pi + half)])
    return np.vstack([cap_b, cap_a])


def draw_obstacles(r: RunResult, ax: Axes, key: Key | None = None) -> None:
    """Every obstacle, filled grey (a zero-width wall as a grey line), below the agents,
    its name beside it where it has one; and their key entries (:func:`obstacle_key`)."""
    if not r.obstacles:
        return
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Polygon

    outlines = [obstacle_outline(g) for g in r.obstacles]
    thin = [_thin(g) for g in r.obstacles]
    solid = [Polygon(o) for o, t in zip(outlines, thin, strict=True) if not t]
    if solid:
        ax.add_collection(PatchCollection(solid, facecolor=OBSTACLE_FACE,
                                          edgecolor=OBSTACLE_EDGE, lw=0.8, zorder=0.5),
                          autolim=False)
    if any(thin):
        ax.add_collection(LineCollection([o for o, t in zip(outlines, thin, strict=True) if t],
                                         colors=OBSTACLE_EDGE, lw=2.0, zorder=0.5),
                          autolim=False)
    every = np.vstack(outlines)
    include(ax, every[:, 0], every[:, 1])
    for g, o in zip(r.obstacles, outlines, strict=True):
        if g.name:
            # above the obstacle, clear of it, and below every other mark: a name on the
            # obstacle hid its contacts (issue 26 item 14)
            ax.annotate(g.name, _name_place(o), xytext=(0.0, NAME_GAP),
                        textcoords="offset points", ha="center", va="bottom", fontsize=7,
                        color="0.2", style="italic", parse_math=False, zorder=0.6)
    if key is not None:
        obstacle_key(r, key)


def _name_place(outline: FloatArray) -> tuple[float, float]:
    """Where an obstacle's name goes: centred above its bounding box, NAME_GAP points
    up. A contact point lies on the obstacle, so its cross, even at the top, does not
    reach the name."""
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    return float((lo[0] + hi[0]) / 2), float(hi[1])


def _thin(g: ObstacleGeometry) -> bool:
    return g.kind == "segment" and g.radius == 0.0


def obstacle_key(r: RunResult, key: Key) -> None:
    """The key entries of :func:`draw_obstacles`' marks."""
    from matplotlib.patches import Patch

    if any(not _thin(g) for g in r.obstacles):
        key.add("obstacle (grey)", Patch(facecolor=OBSTACLE_FACE, edgecolor=OBSTACLE_EDGE))
    if any(_thin(g) for g in r.obstacles):
        key.line("wall of zero width (grey line)", color=OBSTACLE_EDGE, lw=2.0)
    if any(g.name for g in r.obstacles):
        key.add("italic text: obstacle names")


def contact_agents(c: Any) -> tuple[int, ...]:
    """The agent ids in contact ``c``: both of a pair, or the agent of an agent-obstacle
    contact (``kind == "obstacle"``: ``b`` is then the obstacle's index, not an id)."""
    return (c.a,) if getattr(c, "kind", "agent") == "obstacle" else (c.a, c.b)
