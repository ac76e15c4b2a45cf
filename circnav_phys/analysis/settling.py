"""How long a run took to converge, and how hard its agents turned (``circnav compare``).

*Time to converge* (s): the earliest time from which every judged agent stays within the
convergence judgement's tolerances (docs/convergence.md: ``|r - R| <= radius`` for every
agent with an objective, and ``|u - u_ref| <= turn_rate`` where its objective gives a turn
rate or a leader to synchronise with) at every sample of the tail until the run's end.
It is read from the tail (``RunResult.tail``, sampled every ``recording.tail_every``), so
it is known only when the tail reaches back to the run's start (``recording.tail`` at
least the run's duration: ``circnav compare`` sets it), and to the tail's resolution: the
first tail sample after the last one outside a tolerance (the first sample, at
``tail_every``, when none is).

*Turn-rate effort*: :class:`~circnav_phys.sim.records.Effort`, the applied turn rate
integrated over every step (not sampled), summed over the agents and divided by their
total time present: mean ``|u|`` (rad/s) and mean ``u^2`` (rad^2/s^2) per agent-second.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from ..sim.records import RunResult
    from .convergence import Tolerances

__all__ = ["mean_effort", "settling_time", "time_to_converge"]

FloatArray = npt.NDArray[np.float64]


def settling_time(t: FloatArray, error: FloatArray, tolerance: float) -> float | None:
    """The first time of ``t`` after which ``error`` never exceeds ``tolerance`` (nan
    counts as exceeding); None when its last value does."""
    bad = ~(np.asarray(error) <= tolerance)
    if bad.size == 0 or bad[-1]:
        return None
    outside = np.flatnonzero(bad)
    return float(t[0] if outside.size == 0 else t[outside[-1] + 1])


def time_to_converge(r: RunResult, tolerances: Tolerances, tail: float) -> float | None:
    """The run's time to converge (module docstring), the latest over its judged agents;
    None when the tail (``tail`` s long, the scenario's ``recording.tail``) does not
    reach back to the start, no agent is judged, or an agent ends outside a tolerance."""
    t = np.asarray(r.tail.get("t", np.zeros(0)), dtype=np.float64)
    if t.size == 0 or tail < r.duration_simulated:
        return None
    col = {int(aid): k for k, aid in enumerate(r.ids.tolist())}
    tx = np.asarray(r.tail["tx"]) if "tx" in r.tail else np.full(t.shape, r.target[0])
    ty = np.asarray(r.tail["ty"]) if "ty" in r.tail else np.full(t.shape, r.target[1])
    times = []
    for aid, k in col.items():
        objective = r.objectives.get(aid)
        if objective is None or objective.source == "none":
            continue
        x, y, u = (np.asarray(r.tail[key][:, k]) for key in ("x", "y", "u"))
        errors = [(np.abs(np.hypot(x - tx, y - ty) - objective.desired_radius),
                   tolerances.radius)]
        lead = r.sync_leader.get(aid)
        if objective.sync_leader and lead is not None and lead in col:
            errors.append((np.abs(u - np.asarray(r.tail["u"][:, col[lead]])),
                           tolerances.turn_rate))
        elif objective.turn_rate is not None:
            errors.append((np.abs(u - objective.turn_rate), tolerances.turn_rate))
        for error, tolerance in errors:
            settled = settling_time(t, error, tolerance)
            if settled is None:
                return None
            times.append(settled)
    return max(times) if times else None


def mean_effort(r: RunResult) -> tuple[float | None, float | None]:
    """Mean |u| (rad/s) and mean u^2 (rad^2/s^2) per agent-second over the whole run
    (None without an effort record or time present)."""
    time = sum(e.time for e in r.effort.values())
    if not r.effort or not time > 0 or not math.isfinite(time):
        return None, None
    return (sum(e.abs_u for e in r.effort.values()) / time,
            sum(e.u_squared for e in r.effort.values()) / time)
