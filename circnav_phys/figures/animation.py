"""The animation of a run: one frame per evenly spaced recorded state, with the figures'
palette and key. Called through :func:`circnav_phys.figures.run.animate`, which keeps a
failure here from ending a finished run."""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..sim.records import RunResult, target_track
from . import marks as mk

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["MAX_FRAMES", "ffmpeg_available", "frame_figure", "frame_rows", "view_limits",
           "write_animation"]

FloatArray = npt.NDArray[np.float64]

#: 8.6 x 6.4 in at 100 dpi: 860 x 640 px, the plot square on the left, the key beside it.
_SIZE, _DPI = (8.6, 6.4), 100
#: Frame budget of an animation, whatever the run's length: memory stays bounded.
MAX_FRAMES = 150
#: The view follows the agents (:func:`view_limits`, *choices*): smoothed over this
#: fraction of the frames either side, with this margin (of the span, plus 2 R_s), and at
#: least this many R_s across.
VIEW_WINDOW, VIEW_MARGIN, VIEW_MIN = 0.04, 0.08, 8.0


def _frame_key(r: RunResult, trail_s: float) -> mk.Key:
    key = mk.Key()
    mk.agent_key(r, key, mk.agent_colours(r))
    key.disk("R_s disk", color="0.5", alpha=0.35)
    key.line(f"trail (last {trail_s:.3g} s)", color="0.3", lw=0.8)
    if any(math.isfinite(v) for v in r.desired_radius.values()):
        key.disk(mk.DESIRED_KEY, fill=False, ls=":", ec="0.3")
    mk.undrawn_radii_key(r, key, range(len(r.ids)))
    if (r.out_neighbour >= 0).any():
        key.line("→ out-neighbour", color="black", lw=0.8)
    if mk.moving_target(r):
        key.line("target's path so far (dashed)", color="k", ls="--", lw=0.9)
        key.line("target at start", marker="*", mfc="none", mec="k", ms=8, ls="none")
        key.line("target now (the desired\ncircles' centre)", marker="*", color="k", ms=8,
                 ls="none")
    else:
        key.line("target", marker="*", color="k", ms=8, ls="none")
    mk.obstacle_key(r, key)
    if r.contacts:
        key.disk("in contact (red outline;\ntitle counts contacts)", fill=False,
                 ec=mk.CONTACT, lw=2.0)
    if mk.keyed(r):
        key.add("numbers: agent ids")
    key.add("the view follows the agents")
    return key


def _row_extents(r: RunResult) -> FloatArray:
    """(T, 4): x0, x1, y0, y1 (m) of the agents present at each row (inf where none)."""
    ok = np.isfinite(r.x) & np.isfinite(r.y)
    return np.column_stack([np.where(ok, r.x, np.inf).min(axis=1, initial=np.inf),
                            np.where(ok, r.x, -np.inf).max(axis=1, initial=-np.inf),
                            np.where(ok, r.y, np.inf).min(axis=1, initial=np.inf),
                            np.where(ok, r.y, -np.inf).max(axis=1, initial=-np.inf)])


def _extent(r: RunResult, rows: FloatArray, i: int, trail: int) -> FloatArray | None:
    """(x0, x1, y0, y1) m of what frame ``i`` must show: the present agents' disks,
    their trails and the target now; None when no agent is present. ``rows``: the
    :func:`_row_extents`."""
    seen = rows[max(0, i - trail): i + 1]
    if not np.isfinite(seen[:, 0]).any():
        return None
    at = mk.target_at_row(r, i)
    s = r.safety_radius
    return np.array([min(seen[:, 0].min(), at[0]) - s, max(seen[:, 1].max(), at[0]) + s,
                     min(seen[:, 2].min(), at[1]) - s, max(seen[:, 3].max(), at[1]) + s])


def view_limits(r: RunResult, frames: Sequence[int] | npt.NDArray[np.intp], trail: int
                ) -> FloatArray:
    """The view of each frame, (F, 3): centre x, centre y and half-span (m) of a square
    that follows the agents (issue 26 item 14: with the whole run's extent fixed, early
    contacts were tiny). Each frame gets the square about the union of the extents
    (:func:`_extent`) of the frames within ``VIEW_WINDOW`` of it; the squares are
    averaged over that window, so that the view moves and zooms smoothly. Every square
    averaged holds the frame's own extent (its union window reaches the frame), so their
    average does too: nothing present is outside the view. Then a margin of
    ``VIEW_MARGIN`` of the half-span plus 2 R_s, and at least ``VIEW_MIN`` R_s across.
    A frame with no agent shows the target's track and the obstacles."""
    rows = _row_extents(r)
    boxes = [_extent(r, rows, int(i), trail) for i in frames]
    fallback = _field(r)
    raw = np.array([b if b is not None else fallback for b in boxes]).reshape(-1, 4)
    n = len(raw)
    w = max(1, round(VIEW_WINDOW * n))
    union = np.array([np.r_[raw[max(0, f - w): f + w + 1, [0, 2]].min(axis=0),
                            raw[max(0, f - w): f + w + 1, [1, 3]].max(axis=0)]
                      for f in range(n)]).reshape(-1, 4)  # x0, y0, x1, y1
    centre = (union[:, :2] + union[:, 2:]) / 2
    half = (union[:, 2:] - union[:, :2]).max(axis=1) / 2
    smooth = np.array([np.r_[centre[max(0, f - w): f + w + 1].mean(axis=0),
                             half[max(0, f - w): f + w + 1].mean()]
                       for f in range(n)]).reshape(-1, 3)
    pad = VIEW_MARGIN * smooth[:, 2] + 2 * r.safety_radius
    smooth[:, 2] = np.maximum(smooth[:, 2] + pad, VIEW_MIN * r.safety_radius / 2)
    return smooth


def _field(r: RunResult) -> FloatArray:
    """(x0, x1, y0, y1) of the target's track and the obstacles."""
    tx, ty = target_track(r) if mk.moving_target(r) else ([r.target[0]], [r.target[1]])
    shapes = np.vstack([np.zeros((0, 2))] + [mk.obstacle_outline(g) for g in r.obstacles])
    xs, ys = np.r_[tx, shapes[:, 0]], np.r_[ty, shapes[:, 1]]
    return np.array([xs.min(), xs.max(), ys.min(), ys.max()])


def frame_rows(r: RunResult, budget: int = MAX_FRAMES) -> npt.NDArray[np.intp]:
    """The recorded rows drawn: at most ``budget``, evenly spaced, first and last."""
    return np.unique(np.linspace(0, len(r.t) - 1, max(1, min(budget, len(r.t)))).astype(int))


def _draw(r: RunResult, ax: Axes, i: int, trail: int, view: FloatArray) -> None:
    ax.clear()
    cx, cy, h = (float(v) for v in view)
    ax.set_xlim(cx - h, cx + h)
    ax.set_ylim(cy - h, cy + h)
    ax.set_aspect("equal")
    colours = mk.agent_colours(r)
    here = np.flatnonzero(np.isfinite(r.x[i]) & np.isfinite(r.y[i]))
    cs = [colours[k] for k in here]
    mk.draw_obstacles(r, ax)
    at = mk.target_at_row(r, i)
    radii = mk.desired_radii(r, here.tolist())
    if radii:
        mk.disks(ax, np.tile(np.asarray(at, float), (len(radii), 1)),
                 [v for v, _ in radii], {"edgecolors": [c for _, c in radii],
                                         "linestyles": ":", "lw": 0.5})
    rows = slice(max(0, i - trail), i + 1)
    if len(here):
        mk.line_collection(ax, r.x[rows][:, here], r.y[rows][:, here], cs, 1, lw=0.8)
    xy = np.column_stack([r.x[i], r.y[i]])
    mk.disks(ax, xy[here], r.safety_radius, {"facecolors": cs, "edgecolors": cs,
                                             "alpha": 0.35})
    t = float(r.t[i])
    live = [c for c in r.contacts
            if c.start <= t and (c.end >= t or not math.isfinite(c.end))]
    touching = sorted({mk.column(r, a) for c in live for a in mk.contact_agents(c)} - {-1})
    if touching:
        mk.disks(ax, xy[touching], r.safety_radius, {"edgecolors": mk.CONTACT, "lw": 2.0})
    src = [k for k in here if mk.column(r, int(r.out_neighbour[i, k])) in set(here)]
    if src:
        dst = [mk.column(r, int(r.out_neighbour[i, k])) for k in src]
        v = xy[dst] - xy[src]
        ax.quiver(xy[src, 0], xy[src, 1], v[:, 0], v[:, 1], angles="xy", scale_units="xy",
                  scale=1, width=0.003, color="black")
    if mk.keyed(r):
        for k in here:
            ax.annotate(str(int(r.ids[k])), tuple(xy[k]), ha="center", va="center",
                        fontsize=7)
    if mk.moving_target(r):
        tx, ty = target_track(r)
        ax.plot(tx[: i + 1], ty[: i + 1], color="k", ls="--", lw=0.9)
        ax.plot(tx[0], ty[0], "*", mfc="none", mec="k", ms=9, ls="none")
    ax.plot(*at, "k*", ms=9)
    ax.set_title(f"{r.scenario_name}  t = {t:.2f} s"
                 + (f"  CONTACT ×{len(live)}" if live else ""),
                 color=mk.CONTACT if live else "black", fontsize=10, parse_math=False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def ffmpeg_available() -> bool:
    """Whether matplotlib can write MP4 here."""
    mk.pyplot()
    from matplotlib import animation

    return bool(animation.writers.is_available("ffmpeg"))


def _frame(r: RunResult, frames: npt.NDArray[np.intp]) -> tuple[Figure, Callable[[int], None]]:
    """A figure with the key beside the plot square, and a function drawing the f-th of
    ``frames`` (recorded rows) on it, in its view (:func:`view_limits`)."""
    if len(r.t) == 0:
        raise ValueError("the run recorded no states to animate")
    n = len(r.t)
    trail = max(1, n // 20)
    fig = mk.pyplot().figure(figsize=_SIZE, dpi=_DPI)
    ax = fig.add_axes((0.09, 0.09, 0.58, 0.82))
    _frame_key(r, trail * float(r.t[-1] - r.t[0]) / max(1, n - 1)).on(
        fig, loc="center left", bbox_to_anchor=(0.70, 0.5), fontsize=8)
    views = view_limits(r, frames, trail)
    return fig, lambda f: _draw(r, ax, int(frames[f]), trail, views[f])


def frame_figure(r: RunResult, i: int, budget: int = MAX_FRAMES) -> Figure:
    """The animation's frame of recorded row ``i`` (in the view it has among the
    ``budget`` frames of the animation, and row ``i``), as a figure (the caller closes
    it)."""
    frames = np.union1d(frame_rows(r, budget), [i]) if len(r.t) else np.zeros(0, np.intp)
    fig, draw = _frame(r, frames)
    draw(int(np.flatnonzero(frames == i)[0]))
    return fig


def write_animation(r: RunResult, path: Path, budget: int, fps: int,
                    progress: Callable[[int, int], None] | None = None) -> None:
    """Write at most ``budget`` evenly spaced frames to ``path``: a GIF (each frame
    quantised to 256 colours as soon as it is drawn, so memory stays bounded) or, for a
    ``.mp4`` path, a movie through ffmpeg. ``progress(done, total)`` is called after
    each frame drawn."""
    plt = mk.pyplot()
    if len(r.t) == 0:
        raise ValueError("the run recorded no states to animate")
    frames = frame_rows(r, budget)
    fig, draw = _frame(r, frames)
    try:
        if path.suffix == ".mp4":
            from matplotlib import animation

            anim = animation.FuncAnimation(fig, draw, frames=len(frames))
            anim.save(path, writer="ffmpeg", fps=fps, progress_callback=progress)
            return
        from PIL import Image

        images: list[Any] = []
        canvas: Any = fig.canvas  # Agg: has buffer_rgba
        for done in range(1, len(frames) + 1):
            draw(done - 1)
            canvas.draw()
            rgba = np.asarray(canvas.buffer_rgba())
            images.append(Image.fromarray(rgba[..., :3]).quantize(colors=256))
            if progress is not None:
                progress(done, len(frames))
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)
        path.write_bytes(buf.getvalue())
    finally:
        plt.close(fig)
