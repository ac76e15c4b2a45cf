"""The animation of a run: one frame per evenly spaced recorded state, with the figures'
palette and key. Called through :func:`circnav_phys.figures.run.animate`, which keeps a
failure here from ending a finished run."""

from __future__ import annotations

import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sim.records import RunResult, target_track
from . import marks as mk

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["ffmpeg_available", "frame_figure", "write_animation"]

#: 8.6 x 6.4 in at 100 dpi: 860 x 640 px, the plot square on the left, the key beside it.
_SIZE, _DPI = (8.6, 6.4), 100


def _frame_key(r: RunResult, trail_s: float) -> mk.Key:
    key = mk.Key()
    mk.agent_key(r, key, mk.agent_colours(r))
    key.disk("R_s disk", color="0.5", alpha=0.35)
    key.line(f"trail (last {trail_s:.3g} s)", color="0.3", lw=0.8)
    if any(math.isfinite(v) for v in r.desired_radius.values()):
        key.disk("desired radius about the target now (dotted)" if mk.moving_target(r)
                 else "desired radius (dotted)", fill=False, ls=":", ec="0.3")
    mk.undrawn_radii_key(r, key, range(len(r.ids)))
    if (r.out_neighbour >= 0).any():
        key.line("→ out-neighbour", color="black", lw=0.8)
    if mk.moving_target(r):
        key.line("target's path so far (dashed)", color="k", ls="--", lw=0.9)
        key.line("target at start", marker="*", mfc="none", mec="k", ms=8, ls="none")
        key.line("target now", marker="*", color="k", ms=8, ls="none")
    else:
        key.line("target", marker="*", color="k", ms=8, ls="none")
    mk.obstacle_key(r, key)
    if r.contacts:
        key.disk("in contact (red outline;\ntitle counts contacts)", fill=False,
                 ec=mk.CONTACT, lw=2.0)
    if mk.keyed(r):
        key.add("numbers: agent ids")
    return key


def _limits(r: RunResult) -> tuple[float, float]:
    """One range for both axes: every position, the target and the desired circles."""
    tx, ty = target_track(r) if mk.moving_target(r) else ([r.target[0]], [r.target[1]])
    shapes = np.vstack([np.zeros((0, 2))] + [mk.obstacle_outline(g) for g in r.obstacles])
    xs = np.r_[r.x[np.isfinite(r.x)], tx, shapes[:, 0]]
    ys = np.r_[r.y[np.isfinite(r.y)], ty, shapes[:, 1]]
    radii = [v for v in r.desired_radius.values() if math.isfinite(v)]
    reach = max(radii, default=0.0)
    lo = min(xs.min(), ys.min(), min(tx) - reach, min(ty) - reach)
    hi = max(xs.max(), ys.max(), max(tx) + reach, max(ty) + reach)
    pad = 2 * r.safety_radius
    return lo - pad, hi + pad


def _draw(r: RunResult, ax: Axes, i: int, trail: int, lim: tuple[float, float]) -> None:
    ax.clear()
    ax.set_xlim(*lim)
    ax.set_ylim(*lim)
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


def _frame(r: RunResult) -> tuple[Figure, Callable[[int], None]]:
    """A figure with the key beside the plot square, and a function drawing row i on it."""
    if len(r.t) == 0:
        raise ValueError("the run recorded no states to animate")
    n = len(r.t)
    trail = max(1, n // 20)
    fig = mk.pyplot().figure(figsize=_SIZE, dpi=_DPI)
    ax = fig.add_axes((0.09, 0.09, 0.58, 0.82))
    _frame_key(r, trail * float(r.t[-1] - r.t[0]) / max(1, n - 1)).on(
        fig, loc="center left", bbox_to_anchor=(0.70, 0.5), fontsize=8)
    lim = _limits(r)
    return fig, lambda i: _draw(r, ax, i, trail, lim)


def frame_figure(r: RunResult, i: int) -> Figure:
    """The animation's frame of recorded row ``i``, as a figure (the caller closes it)."""
    fig, draw = _frame(r)
    draw(i)
    return fig


def write_animation(r: RunResult, path: Path, budget: int, fps: int,
                    progress: Callable[[int, int], None] | None = None) -> None:
    """Write at most ``budget`` evenly spaced frames to ``path``: a GIF (each frame
    quantised to 256 colours as soon as it is drawn, so memory stays bounded) or, for a
    ``.mp4`` path, a movie through ffmpeg. ``progress(done, total)`` is called after
    each frame drawn."""
    plt = mk.pyplot()
    fig, draw = _frame(r)
    frames = np.unique(np.linspace(0, len(r.t) - 1, max(1, min(budget, len(r.t)))).astype(int))
    try:
        if path.suffix == ".mp4":
            from matplotlib import animation

            anim = animation.FuncAnimation(fig, lambda f: draw(int(frames[f])),
                                           frames=len(frames))
            anim.save(path, writer="ffmpeg", fps=fps, progress_callback=progress)
            return
        from PIL import Image

        images: list[Any] = []
        canvas: Any = fig.canvas  # Agg: has buffer_rgba
        for done, i in enumerate(frames, 1):
            draw(int(i))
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
