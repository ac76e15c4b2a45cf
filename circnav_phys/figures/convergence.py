"""The long-horizon figure: each follower's errors against time on a log scale, from the
ring of the run's last seconds (World.tail; give the run a tail as long as itself).

One column per run. Rows: ``|V - V_s|`` (V_s: where the Euler step lets the pair settle,
:mod:`circnav_phys.analysis.step_equilibrium`; it falls for a pair that converges and grows for
one that leaves), ``|u_i - u_leader|`` (rad/s) and ``|r - R|`` (m). On a log-log column
an algebraic approach (like 1/t, the centre manifold's rate) is a straight line, drawn
as a guide; an exponential one bends down. A contact is a red vertical line, as in
every figure. Headless (Agg), matplotlib imported lazily.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..analysis.convergence import Convergence
from ..sim.records import RunResult
from . import marks as mk

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["HorizonColumn", "plot_long_horizon"]

#: Time (s) at which the 1/t guide meets the first follower's |V - V_s| (*choice*: for
#: the default scenario the curve's log-log slope passes -1 between 20 and 50 s, after
#: the fast modes (e^{-1.3 t}) and before the Euler step's own fixed point takes over).
GUIDE_AT = 30.0


class HorizonColumn(NamedTuple):
    """One run of the figure."""

    title: str
    result: RunResult
    convergence: Convergence
    """The run's judgement (V(eq) and the step's settling point per follower)."""
    log_time: bool = True
    """Logarithmic time axis (an algebraic approach is then a straight line)."""


def _floor(values: np.ndarray) -> np.ndarray:
    """Zeros cannot be drawn on a log axis: they become gaps."""
    out = np.abs(values)
    out[~(out > 0)] = np.nan
    return out


def _draw_column(col: HorizonColumn, axes: Sequence[Axes], key: mk.Key) -> None:
    r = col.result
    t = np.asarray(r.tail["t"])
    colours = mk.agent_colours(r)
    by_id = {a.id: a for a in col.convergence.agents}
    guide_drawn = False
    for k, aid in enumerate(r.ids.tolist()):
        judged = by_id.get(aid)
        if r.roles[k] != "follower" or judged is None:
            continue
        style: dict[str, Any] = {"color": colours[k], "lw": 1.0}
        label = f"follower {aid} (at the end: {judged.verdict.replace('_', ' ')})"
        key.line(label, **style)
        lead = r.sync_leader.get(aid)
        settled = judged.V_eq + judged.settles
        v = np.asarray(r.tail["V"][:, k])
        if math.isfinite(settled):
            axes[0].plot(t, _floor(v - settled), **style)
            at = np.flatnonzero(t >= GUIDE_AT)
            if col.log_time and not guide_drawn and at.size and math.isfinite(
                    v[at[0]] - settled):
                anchor = abs(v[at[0]] - settled) * t[at[0]]
                span = (t >= GUIDE_AT / 10) & (t <= GUIDE_AT * 10)
                axes[0].plot(t[span], anchor / t[span], color="black", lw=0.8, ls=":")
                key.line("guide ∝ 1/t (algebraic)", color="black", lw=0.8, ls=":")
                guide_drawn = True
        synchronised = judged.objective is None or judged.objective.sync_leader
        if lead is not None and lead in r.ids.tolist() and synchronised:  # its objective's
            u_lead = np.asarray(r.tail["u"][:, int(np.flatnonzero(r.ids == lead)[0])])
            axes[1].plot(t, _floor(np.asarray(r.tail["u"][:, k]) - u_lead), **style)
        radius = np.hypot(np.asarray(r.tail["x"][:, k]) - r.target[0],
                          np.asarray(r.tail["y"][:, k]) - r.target[1])
        axes[2].plot(t, _floor(radius - r.desired_radius.get(aid, math.nan)), **style)
    if r.contacts:
        first_contact = min(c.start for c in r.contacts)
        for ax in axes:
            ax.axvline(first_contact, color=mk.CONTACT, lw=1.0)
        key.line("first contact", color=mk.CONTACT, lw=1.0)
    for ax in axes:
        ax.set_yscale("log")
        if col.log_time:
            ax.set_xscale("log")
        if t.size:
            ax.set_xlim(max(t[0], 1e-2) if col.log_time else 0.0, t[-1])
        ax.grid(True, which="major", lw=0.3, alpha=0.5)
    axes[0].set_title(col.title, fontsize=9)
    axes[-1].set_xlabel("t (s)" + (", log scale" if col.log_time else ""))


def plot_long_horizon(columns: Sequence[HorizonColumn]) -> Figure:
    """The figure (module doc): one column per run, three rows of errors, one key."""
    plt = mk.pyplot()
    fig, grid = plt.subplots(3, len(columns), figsize=(4.8 * len(columns) + 1.0, 8.4),
                             layout="constrained", squeeze=False)
    for j, col in enumerate(columns):
        key = mk.Key()
        _draw_column(col, [grid[i][j] for i in range(3)], key)
        # each column's key under it, outside the plotting area
        key.beside(grid[2][j], loc="upper center", bbox_to_anchor=(0.5, -0.32))
    grid[0][0].set_ylabel("|V − V_s|  (V_s: where the\nEuler step settles)")
    grid[1][0].set_ylabel("|u_i − u_leader| (rad/s)")
    grid[2][0].set_ylabel("|r − R| (m)")
    return fig
