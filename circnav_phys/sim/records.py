"""What a run produces, as data: the :class:`RunResult`, its monitor events and graph
switches, and the one-line safety :func:`verdict`.

The simulation builds these; the results layer writes them and the figures draw them.

Times on the step grid (t = k dt, computed as ``k * dt``: 43 * 0.001 is
0.043000000000000003) are written as the shortest decimal of the same step
(:func:`step_time`: 0.043); the simulator's float is ``round(t / dt) * dt``. Contact
times are exact crossing times, written at full precision.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from decimal import Decimal
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from ..scenario.obstacles import ObstacleGeometry
from .contacts import Contact

__all__ = ["AgentObjective", "Effort", "MonitorEvent", "RunResult", "Switch", "Verdict",
           "step_time", "target_track", "verdict"]

FloatArray = npt.NDArray[np.float64]


class MonitorEvent(NamedTuple):
    """Something a runtime monitor saw."""

    t: float
    """Time (s)."""
    agent: int
    """Agent id."""
    kind: str
    """singular_A | barrier_breach | leader_saturation | nonfinite | no_path |
    neighbour_unseen | entry_refused | filter_infeasible | filter_uncertified."""
    value: float
    """The monitored quantity (|A|, |z2|, |w|/v, u ...), NaN where none applies."""
    detail: str
    """Words for a person."""


class Switch(NamedTuple):
    """A change of a follower's out-neighbour."""

    t: float
    """Time (s)."""
    agent: int
    """The follower."""
    old: int | None
    """Previous out-neighbour (None: none)."""
    new: int | None
    """New out-neighbour (None: none)."""


class Effort(NamedTuple):
    """One agent's turn-rate effort over the run: the applied turn rate u (after the
    turn-rate limit, the safety filter and the lag) integrated over every step it was
    present (exact: u is constant over each step)."""

    abs_u: float
    """Integral of |u| dt (rad): the total heading change commanded."""
    u_squared: float
    """Integral of u^2 dt (rad^2/s)."""
    time: float
    """Time present (s)."""


class AgentObjective(NamedTuple):
    """What the convergence judgement holds one agent to (issue 21, docs/convergence.md)."""

    source: str
    """``paper`` (the paper's formation: leaders' R_l, followers' v_i / |omega| of their
    path's leader), ``scenario`` (its ``desired_radius``, or a leader's ``radius`` under
    a law that states no objective), ``law`` (its law's ``objective``) or ``none``
    (judged on safety only)."""
    desired_radius: float
    """m about the target; NaN for none (or a paper follower without a path to a
    leader with a radius)."""
    turn_rate: float | None = None
    """rad/s the agent should hold (its law's objective); None: not judged on it, unless
    ``sync_leader``."""
    sync_leader: bool = False
    """Its turn rate is judged against the leader its path ends at (the paper's
    followers: synchronised with that leader's turn rate)."""
    reason: str = ""
    """For ``none``: why the agent is judged on safety only."""


@dataclass(frozen=True)
class RunResult:
    """Everything a run produced. Arrays have one column per agent (``ids``)."""

    scenario_name: str
    scenario_digest: str
    status: str
    """completed | diverged | aborted."""
    reason: str
    """Why the run stopped early; empty when completed."""
    t: FloatArray
    """Recorded times (s), shape (T,)."""
    x: FloatArray
    """Positions (m), shape (T, N); NaN where an agent is absent."""
    y: FloatArray
    gamma: FloatArray
    """Headings (rad), wrapped to (-pi, pi]."""
    u: FloatArray
    """Turn rate (rad/s) applied over [t_k, t_k+1); the last row repeats the last one."""
    ids: npt.NDArray[np.int64]
    roles: tuple[str, ...]
    out_neighbour: npt.NDArray[np.int64]
    """Out-neighbour id at each recorded time, -1 for none, shape (T, N)."""
    desired_radius: Mapping[int, float]
    """Desired radius (m) per agent id, about the target: its objective's (``objectives``;
    for the paper's laws leaders' R_l and followers' v_i/|omega| of the leader their path
    ends at), NaN when it has none."""
    sync_leader: Mapping[int, int | None]
    """The leader each follower's path ends at, at the end of the run."""
    contacts: tuple[Contact, ...]
    monitors: Sequence[MonitorEvent]
    """In the order they happened: a tuple, or (from a run) a sim.monitors.EventTable,
    which keeps them as numbers and formats each event's words when it is read."""
    switches: Sequence[Switch]
    """In the order they happened (from a run: a sim.monitors.SwitchTable)."""
    min_distance: float
    """Smallest centre distance (m) of any pair at any time (exact over straight steps)."""
    min_distance_time: float
    """When it happened (s)."""
    duration_simulated: float
    """Time reached (s)."""
    wall_time: float
    """Seconds of computation."""
    safety_radius: float
    target: tuple[float, float]
    contact_mode: str
    turn_limit_binds: Mapping[int, int] = field(default_factory=dict)
    """Steps on which max_turn_rate bound, per agent id."""
    checks: Mapping[str, Any] = field(default_factory=dict)
    """The report of :func:`circnav_phys.analysis.checks.check_scenario` (the theorems' conditions
    at t = 0) when the caller computed it (``circnav run`` does), else empty; a report
    that could not be made is ``{"error": ...}``."""
    dt: float = math.nan
    """The step (s)."""
    tail: Mapping[str, FloatArray] = field(default_factory=dict)
    """The last ``recording.tail`` seconds (World.tail): t, x, y, u, and the followers'
    A and V, oldest first."""
    """Step (s); NaN when the producer did not set it (then times are written as is)."""
    target_path: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    """A moving target's position (m) at each recorded time ``t``, shape (T, 2); empty
    (0, 2) when the target is fixed at ``target`` (issue 15)."""
    obstacles: tuple[ObstacleGeometry, ...] = ()
    """The scenario's obstacles in their normal form, for the figures (issue 15)."""
    safety: Mapping[str, Any] = field(default_factory=dict)
    """The safety filter's record (issue 14; ``summary.json`` ``safety``), empty when no
    agent had a filter: the configuration that ran and what the filter did."""
    objectives: Mapping[int, AgentObjective] = field(default_factory=dict)
    """What each agent aims at (issue 21): ``desired_radius`` is their radii. Empty from
    a producer that did not set it: then every agent is taken to aim at the paper's
    formation (``desired_radius``), as before issue 21."""
    formation_radius: Mapping[int, float] = field(default_factory=dict)
    """The paper's formation radius per agent id (leaders' R_l, followers' v_i / |omega|
    of their path's leader), whatever the objective: where the paper's law takes a pair
    (the judgement's pair evidence). Empty: ``desired_radius``."""
    filter_active: npt.NDArray[np.int64] = field(
        default_factory=lambda: np.zeros(0, dtype=np.int64))
    """Agent-steps in which the safety filter changed a command (issue 22), per recorded
    row: over the steps from row i's time to row i+1's (the last row's: to the end of the
    run), shape (T,); they add up to ``safety["active_steps"]``. Empty (0,) when no agent
    had a filter."""
    gains: Mapping[int, Any] = field(default_factory=dict)
    """The gains in force at the end, per agent id (its law's model or its role's paper
    gains: the scenario's unless ``World.set_gains`` changed them). The judgement's A*,
    |A| floor and V(eq) are of these. Empty (a producer that did not set it): the
    scenario's."""
    effort: Mapping[int, Effort] = field(default_factory=dict)
    """Each agent's turn-rate effort over the whole run, by id (every step, not only the
    recorded ones); empty from a producer that did not measure it (a loaded result)."""


class Verdict(NamedTuple):
    """What a person reads first about a run (``summary.json`` ``verdict``).

    Safety only; convergence is judged from the run and its scenario
    (:func:`circnav_phys.analysis.convergence.judge`), ``verdict.convergence`` in summary.json.
    """

    safety: str
    """``safe``: completed without contact; ``unsafe``: at least one contact;
    ``incomplete``: stopped early (diverged, aborted) without contact so far."""
    text: str
    """One line, e.g. ``SAFE: no contact in 10 s`` or
    ``UNSAFE: 23 contacts, first at 0.02187 s (1-2)``."""


def verdict(r: RunResult) -> Verdict:
    """The run's safety verdict. A contact is a pair of disks closer than 2 R_s."""
    simulated = f"{step_time(r.duration_simulated, r.dt):g} s"
    stopped = f"run {r.status} at {simulated} ({r.reason})" if r.status != "completed" \
        else ""
    if r.contacts:
        first = min(r.contacts, key=lambda c: c.start)
        n = len(r.contacts)
        text = (f"UNSAFE: {n} contact{'s' if n > 1 else ''}, {'first ' if n > 1 else ''}at"
                f" {first.start:.4g} s ({_pair_words(first)})")
        return Verdict("unsafe", text + (f"; {stopped}" if stopped else ""))
    if stopped:
        return Verdict("incomplete", f"INCOMPLETE: no contact in the {simulated} simulated;"
                       f" {stopped}")
    return Verdict("safe", f"SAFE: no contact in {simulated}")


def _pair_words(c: Contact) -> str:
    """``1-2`` for agents 1 and 2; ``1-obstacles[0]`` for agent 1 and the first obstacle."""
    return f"{c.a}-obstacles[{c.b}]" if c.kind == "obstacle" else f"{c.a}-{c.b}"


def step_time(t: float, dt: float) -> float:
    """``t`` as it is written: a time on the step grid, ``t == k * dt`` in floating point
    as the simulator computes it, becomes the shortest decimal of step k
    (``43 * 0.001`` -> 0.043, rounded to the decimals of dt), from which the simulator's
    float is ``round(t / dt) * dt`` again; any other time is returned unchanged."""
    if not (math.isfinite(t) and math.isfinite(dt) and dt > 0):
        return t
    k = round(t / dt)
    if k * dt != t:
        return t
    places = max(0, -int(Decimal(repr(dt)).normalize().as_tuple().exponent))
    shown = round(t, places)
    return shown if round(shown / dt) * dt == t else t


def target_track(r: RunResult) -> tuple[FloatArray, FloatArray]:
    """The target's x and y (m) at every recorded time, (T,) each: ``target_path``, or
    the fixed ``target`` repeated."""
    if len(r.target_path):
        return r.target_path[:, 0], r.target_path[:, 1]
    return np.full(len(r.t), float(r.target[0])), np.full(len(r.t), float(r.target[1]))


class _Stop(Exception):
    """Raised inside a step to end the run early with a status and a reason."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason
