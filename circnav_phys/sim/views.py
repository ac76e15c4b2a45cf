"""What a world can be asked between steps, and its result.

``WorldViews`` (mixed into :class:`~circnav_phys.sim.world.World`) reads the world's arrays
back as the graph by agent id, each follower's observation, the desired radii, the
ring of the last seconds, and freezes it all into a :class:`~circnav_phys.sim.records.RunResult`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..laws.registry import LawParams, Neighbour, Objective, SelfState, find_law
from ..scenario.model import Agent, Scenario
from ..scenario.obstacles import ObstacleGeometry
from ..scenario.target import is_moving, pack_target, target_start, target_state
from ._kernels import graph as kgraph
from ._kernels import safety as ksafety
from ._kernels import state as kstate
from .records import AgentObjective, Effort, RunResult, step_time
from .topology import Graph

if TYPE_CHECKING:
    from .contacts import ContactLog
    from .monitors import MonitorLog, SwitchLog, SwitchTable
    from .recorder import Recorder

__all__ = ["NO_PATH_REASONS", "Observation", "Sighting", "TargetReading", "WorldViews"]

FloatArray = np.ndarray
#: The words of the graph kernel's no_path reasons ('follows <id>' is built from its column).
NO_PATH_REASONS = {kgraph.NP_CYCLE: "cycle", kgraph.NP_NO_NEIGHBOUR: "no neighbour"}


class Sighting(NamedTuple):
    """One disk an agent's sensor reports at its current sample (sensor.py's reading)."""

    id: int
    """The agent sensed."""
    range: float
    """r_ij (m), from the subtended angle: R_s / sin(alpha_ij / 2) (with noise, if any)."""
    bearing: float
    """lambda_ij (rad, world frame): direction of P_j - P_i."""
    alpha: float
    """Subtended angle alpha_ij (rad): of the visible part (ray-cast), else the whole disk."""
    occluded: bool
    """Part of the disk was hidden by another disk or an obstacle (ray-cast only)."""


class TargetReading(NamedTuple):
    """What a leader's law measures of the target (with ``sensor.delay``: a delay ago)."""

    range: float
    """|T - P| (m)."""
    bearing: float
    """Direction of T - P (rad, world frame)."""


class Observation(NamedTuple):
    """What an agent's law receives at the next step (:meth:`WorldViews.observe`)."""

    me: SelfState
    """Its own state (never delayed), as a Python law is called with it."""
    neighbour: Neighbour | None
    """A follower's reading of its out-neighbour, the one its law uses (None: none, and
    always for a leader). At a sample with ``sensor.neighbour_rate: body`` the law reads
    the neighbour's turn rate *of the same step* (the neighbour is evaluated first);
    ``turn_rate`` here is its rate over the last step."""
    sightings: tuple[Sighting, ...]
    """Every disk its sensor reported at the current sample, in the sensor's order (what
    the safety filter reads): only followers, and leaders with a safety filter, sense;
    without noise and filter, the ray-cast sensor lists only the disks that can be the
    out-neighbour unless every disk is sensed (World(..., sense_all=True))."""
    target: TargetReading | None
    """A leader's measurement of the target (None: a follower, or no delayed
    measurement has arrived yet)."""


class WorldViews:
    """Read-only views of :class:`~circnav_phys.sim.world.World` (mixed into it)."""

    scenario: Scenario
    agents: list[Agent]
    ids: np.ndarray
    col: dict[int, int]
    roles: tuple[str, ...]
    speed: np.ndarray
    sigma: list[int]
    radius: dict[int, float]
    gains: list[Any]
    status: str
    reason: str
    t: float
    contacts: ContactLog
    monitors: MonitorLog
    _switch_log: SwitchLog
    _rec: Recorder
    _live: np.ndarray
    _out: np.ndarray
    _order: np.ndarray
    _root: np.ndarray
    _reason: np.ndarray
    _culprit: np.ndarray
    _held_j: np.ndarray
    _held: np.ndarray
    _saf_cfg: np.ndarray
    _saf_acc: np.ndarray
    _effort: np.ndarray
    _use_j: np.ndarray
    _use_held: np.ndarray
    _u_cmd: np.ndarray
    _obs_at: np.ndarray
    _s_start: np.ndarray
    _s_col: np.ndarray
    _s_vals: np.ndarray
    _s_flags: np.ndarray
    _lin: np.ndarray
    _scalars: np.ndarray
    pos: np.ndarray
    gamma: np.ndarray
    obstacles: tuple[ObstacleGeometry, ...]
    _binds: np.ndarray
    _flags: np.ndarray
    _default_sigma: float
    _tail: dict[str, np.ndarray]
    _tail_t: np.ndarray

    def _record(self) -> None:
        raise NotImplementedError  # World's

    @property
    def switches(self) -> SwitchTable:
        """The graph's switches so far, in order (each a records.Switch when read)."""
        return self._switch_log.switches

    def _id(self, c: int) -> int | None:
        return None if c < 0 else int(self.ids[c])

    @property
    def graph(self) -> Graph:
        """The interaction graph now, by agent id (built from the step's arrays)."""
        live = [int(c) for c in self._live]
        followers = [c for c in live if self.roles[c] == "follower"]
        leaders = [c for c in live if self.roles[c] == "leader"]
        out = {int(self.ids[c]): self._id(int(self._out[c])) for c in followers + leaders
               if self._out[c] != kgraph.ABSENT}
        order = tuple(int(self.ids[c]) for c in self._order[: self._flags[kstate.F_N_ORDER]])
        root = {aid: self._id(int(self._root[self.col[aid]])) for aid in out}
        no_path = {}
        for aid in sorted(out):
            c = self.col[aid]
            code = int(self._reason[c])
            if code != kgraph.NP_NONE:
                no_path[aid] = NO_PATH_REASONS.get(
                    code, f"follows {self._id(int(self._culprit[c]))}")
        return Graph(out, order, root, no_path)

    def observation(self, aid: int) -> Neighbour | None:
        """What follower ``aid``'s law uses of its out-neighbour now (None: nobody): the
        reading it holds, or with ``sensor.delay`` the one taken a delay ago."""
        c = self.col[aid]
        j = int(self._use_j[c])
        if j < 0:
            return None
        r, lam, a, heading, rate, speed = (float(v) for v in self._use_held[c])
        return Neighbour(int(self.ids[j]), r, lam, a, heading, rate, speed)

    def observe(self, aid: int) -> Observation:
        """What agent ``aid``'s law receives at the next step, read from the arrays the
        step uses (call :meth:`sense_if_due` and :meth:`prepare_guide` first)."""
        c = self.col[aid]
        me = SelfState(self.t, float(self.pos[c, 0]), float(self.pos[c, 1]),
                       float(self.gamma[c]), float(self.speed[c]), float(self._u_cmd[c]))
        leader = self.roles[c] == "leader"
        m = int(self._obs_at[c])
        sightings: tuple[Sighting, ...] = ()
        if m >= 0:
            a, b = int(self._s_start[m]), int(self._s_start[m + 1])
            sightings = tuple(
                Sighting(int(self.ids[j]), r, lam, alpha, bool(hidden))
                for j, (r, lam, alpha), hidden in zip(
                    self._s_col[a:b].tolist(), self._s_vals[a:b].tolist(),
                    self._s_flags[a:b, 0].tolist(), strict=True))
        target = None
        if leader:
            if self._flags[kstate.F_DELAY] > 0:
                x, y, tx, ty = (float(v) for v in self._lin[c])
            else:
                x, y = me.x, me.y
                tx, ty = float(self._scalars[kstate.S_TX]), float(self._scalars[kstate.S_TY])
            if not math.isnan(x):
                target = TargetReading(math.hypot(tx - x, ty - y), math.atan2(ty - y, tx - x))
        return Observation(me, None if leader else self.observation(aid), sightings, target)

    def target_now(self) -> tuple[float, float]:
        """Where the target is now (m): a moving target where its motion has it at t."""
        if is_moving(self.scenario.target):
            x, y, _, _ = target_state(self.t, *pack_target(self.scenario.target))
            return float(x), float(y)
        return target_start(self.scenario.target)

    def follower_sigma(self, aid: int) -> int:
        """Direction of the leader at the end of the follower's path (else of the first
        leader in the scenario, else anticlockwise)."""
        root = int(self._root[self.col[aid]])
        return self.sigma[root] if root >= 0 else int(self._default_sigma)

    def desired_radii(self) -> tuple[dict[int, float], dict[int, int | None]]:
        """The paper's formation radii, whatever the agents' objectives: leaders' R_l and
        followers' v_i / |omega| of their path's leader; and that leader per follower.
        omega is the formation turn rate the followers track (:meth:`formation_rate`):
        a leader whose law's objective states a turn rate turns at that, so its radius
        here is v_l / |omega| (R_l itself for gvf_circle and lgvf, which state v / R_l)."""
        out: dict[int, float] = {}
        lead: dict[int, int | None] = {}
        roots = self.graph.root
        rates = {a.id: self.formation_rate(a.id) for a in self.agents if a.role == "leader"}
        for a in self.agents:
            if a.role == "leader":
                omega, stated = rates[a.id]
                radius = self.radius.get(a.id, math.nan)
                # R_l where the stated rate is v / R_l (bit for bit), else v / |omega|
                out[a.id] = radius if stated is None or omega == a.speed / radius else (
                    a.speed / omega)
                continue
            root = roots.get(a.id)
            lead[a.id] = root
            omega = rates[root][0] if root in rates else math.nan
            out[a.id] = a.speed / omega if omega > 0 else math.nan
        return out, lead

    def formation_rate(self, leader: int) -> tuple[float, float | None]:
        """|omega| (rad/s) of the formation behind ``leader`` (nan: none), and the turn
        rate its law's objective states (None: it states none). Where the objective
        states one the leader is held to it (docs/convergence.md), so the followers track
        that rate; else v_l / R_l, the paper leader's steady rate on its circle."""
        c = self.col[leader]
        a = self.agents[c]
        law = find_law(a.law)[0]
        stated = None
        if a.law != "paper" and law is not None and law.objective is not None:
            got = self._law_objective(c, a, law.objective)
            if isinstance(got, AgentObjective) and got.turn_rate:
                stated = got.turn_rate
        if stated is not None:
            return abs(stated), stated
        radius = self.radius.get(leader)
        return (float(self.speed[c]) / radius if radius else math.nan), None

    def objectives(self) -> dict[int, AgentObjective]:
        """What each agent aims at, the first that applies (docs/convergence.md): its
        ``desired_radius``; the paper's formation under ``law: paper``; its law's
        ``objective`` (called with the agent's parameters as at t = 0); a leader's
        ``radius``; else none (judged on safety only)."""
        paper, _ = self.desired_radii()
        out: dict[int, AgentObjective] = {}
        for c, a in enumerate(self.agents):
            law = find_law(a.law)[0]
            stated = self._law_objective(c, a, law.objective) if (
                law is not None and law.objective is not None and a.law != "paper") else None
            if a.law == "paper":
                obj = AgentObjective("paper", paper.get(a.id, math.nan),
                                     sync_leader=a.role == "follower")
            elif isinstance(stated, AgentObjective):
                obj = stated
            elif a.role == "leader" and a.radius is not None:
                obj = AgentObjective("scenario", float(a.radius))
            else:
                why = stated if isinstance(stated, str) else (
                    f"law {a.law!r} states no objective (register it with objective=...,"
                    " or give the agent desired_radius)")
                obj = AgentObjective("none", math.nan, reason=why)
            if a.desired_radius is not None:
                obj = obj._replace(source="scenario", desired_radius=float(a.desired_radius),
                                   reason="")
            out[a.id] = obj
        return out

    def _law_objective(self, c: int, a: Agent, objective: Any) -> AgentObjective | str:
        """The law's ``objective`` for column ``c``, or why there is none."""
        sigma = self.sigma[c] if a.role == "leader" else self.follower_sigma(a.id)
        params = LawParams(target_start(self.scenario.target), sigma, self.radius.get(a.id),
                           self.gains[c], a.turn_rate, None)
        try:
            got = objective(a, params, self.scenario)
        except Exception as exc:  # noqa: BLE001 - a user's function: its failure is the reason
            return f"law {a.law!r}'s objective raised {type(exc).__name__}: {exc}"
        if got is None:
            return f"law {a.law!r} states no objective for this agent (its objective gave None)"
        if not isinstance(got, Objective):
            return (f"law {a.law!r}'s objective returned {type(got).__name__}, not an"
                    " Objective or None")
        radius, rate = got.desired_radius, got.turn_rate
        if not (isinstance(radius, int | float) and math.isfinite(radius) and radius > 0) or (
                rate is not None and not (isinstance(rate, int | float) and math.isfinite(rate))):
            return (f"law {a.law!r}'s objective gave {got!r}: desired_radius must be a finite"
                    " number > 0 (m) and turn_rate a finite number (rad/s) or None")
        return AgentObjective("law", float(radius), None if rate is None else float(rate))

    @property
    def turn_limit_binds(self) -> dict[int, int]:
        """Steps on which max_turn_rate bound, per agent id (those where it did)."""
        return {int(self.ids[c]): int(self._binds[c]) for c in np.flatnonzero(self._binds)}

    # ------------------------------------------------------------------ result

    def result(self, wall_time: float, final: bool = False) -> RunResult:
        """Freeze what has been computed so far. ``final``: the world is not used again
        (simulate's end), so the recording and the tail are handed over without a copy
        (the tail's ring put in order in place)."""
        s = self.scenario
        radii, lead = self.desired_radii()
        objectives = self.objectives()
        rec = self._rec
        n = rec.n

        def out(a: np.ndarray) -> np.ndarray:
            return a[:n] if final else a[:n].copy()

        min_d, min_t = self.contacts.min_distance, self.contacts.min_distance_time
        if not math.isfinite(min_d):
            min_d, min_t = rec.sampled_min_distance()
        return RunResult(
            scenario_name=s.name, scenario_digest=s.digest(), status=self.status,
            reason=self.reason, t=out(rec.t), x=out(rec.x), y=out(rec.y),
            gamma=out(rec.gamma), u=out(rec.u), ids=self.ids.copy(),
            roles=self.roles, out_neighbour=out(rec.out),
            desired_radius={aid: o.desired_radius for aid, o in objectives.items()},
            sync_leader=lead, contacts=tuple(self.contacts.contacts()),
            monitors=self.monitors.events, switches=self.switches,
            min_distance=min_d, min_distance_time=min_t, duration_simulated=self.t,
            wall_time=wall_time, safety_radius=s.safety_radius,
            target=target_start(s.target), contact_mode=s.physics.contact,
            turn_limit_binds=self.turn_limit_binds, dt=s.dt, tail=self.tail(final),
            target_path=self._target_path(rec.t[:n]), obstacles=self.obstacles,
            safety=self.safety_record(), objectives=objectives, formation_radius=radii,
            filter_active=self._filter_active(n),
            gains={int(aid): self.gains[c] for c, aid in enumerate(self.ids.tolist())},
            effort={int(aid): Effort(*map(float, self._effort[c]))
                    for c, aid in enumerate(self.ids.tolist())},
        )

    def _filter_active(self, n: int) -> np.ndarray:
        """RunResult.filter_active of the first ``n`` rows: each row's agent-steps with a
        command the filter changed, up to the next row (the last: up to now)."""
        before = self._rec.filter_before
        if before is None:
            return np.zeros(0, dtype=np.int64)
        total = self._saf_acc[:, ksafety.A_ACTIVE].sum()
        return np.diff(np.r_[before[:n], total]).astype(np.int64)

    def safety_record(self) -> dict[str, Any]:
        """What the safety filter did (summary.json ``safety``), empty without one.

        Counts are agent-steps of the filtered agents: ``active_steps`` changed the
        law's command, ``infeasible_steps`` met no command within the bound,
        ``uncertified_steps`` sensed a neighbour the barrier does not certify (inside the
        cone's radius, a backup barrier h < 0, a constraint not a number); the change
        is |filtered - law's command (after the turn-rate limit)| in rad/s.
        ``certified_start``: every pair each filtered agent sensed at its first filtered
        step had h >= 0 (outside the cone's radius too; issue 22), and
        ``uncertified_start_agents`` the agents whose first step had not.
        ``certified_entries``: every neighbour entered each filtered agent's constraints
        (at its first step, or later: a pair coming into the filter's view, issue 22)
        certified, h >= 0; ``uncertified_entries`` counts those that did not (agent-
        neighbour entries), ``first_uncertified_entry`` the first (time, agent), and
        ``view`` is the filter's view (m; None: the sensor's sightings)."""
        s = self.scenario
        cols = [c for c in range(len(self.agents)) if self._saf_cfg[c, 0] > 0.0]
        if not cols:
            return {}
        acc = self._saf_acc
        steps = int(acc[cols, ksafety.A_STEPS].sum())

        def earliest(column: int) -> dict[str, Any] | None:
            """The first (time, agent) of a time counter (NaN: never), ties by id."""
            timed = [c for c in cols if not math.isnan(acc[c, column])]
            if not timed:
                return None
            c0 = min(timed, key=lambda c: (acc[c, column], int(self.ids[c])))
            return {"t": step_time(float(acc[c0, column]), s.dt), "agent": int(self.ids[c0])}

        first = earliest(ksafety.A_FIRST)
        entry = earliest(ksafety.A_ENTRY_T)
        views = [float(self._saf_cfg[c, ksafety.C_VIEW]) or None for c in cols]
        return {
            "configuration": s.configuration(),
            "agents": [int(self.ids[c]) for c in cols],
            "steps": steps,
            "active_steps": int(acc[cols, ksafety.A_ACTIVE].sum()),
            "infeasible_steps": int(acc[cols, ksafety.A_INFEASIBLE].sum()),
            "uncertified_steps": int(acc[cols, ksafety.A_UNCERTIFIED].sum()),
            "mean_abs_change": float(acc[cols, ksafety.A_SUM].sum()) / steps if steps
            else 0.0,
            "max_abs_change": float(acc[cols, ksafety.A_MAX].max()),
            "first_infeasible": first,
            "certified_start": not acc[cols, ksafety.A_START].any(),
            "uncertified_start_agents": [int(self.ids[c]) for c in cols
                                         if acc[c, ksafety.A_START] > 0.0],
            "certified_entries": not acc[cols, ksafety.A_ENTRIES].any(),
            "uncertified_entries": int(acc[cols, ksafety.A_ENTRIES].sum()),
            "first_uncertified_entry": entry,
            "view": views[0] if len(set(views)) == 1 else views,
        }

    def _target_path(self, times: FloatArray) -> FloatArray:
        """A moving target's position at each time, (T, 2); (0, 2) for a fixed one."""
        s = self.scenario
        if not is_moving(s.target):
            return np.zeros((0, 2))
        packed = pack_target(s.target)
        return np.array([target_state(float(t), *packed)[:2] for t in times]).reshape(-1, 2)

    def snapshot(self, wall_time: float) -> RunResult:
        """The result so far of a run still going (status ``running``): the frames
        recorded, and the current state as the last frame."""
        rec = self._rec
        saved = (rec.n, rec._last_k, rec._u_filled)
        self._record()  # the current state as a last frame, then forget it
        result = self.result(wall_time)
        rec.n, rec._last_k, rec._u_filled = saved
        return dataclasses.replace(result, status="running",
                                   reason=f"a checkpoint at t = {self.t:.6g} s: the run was"
                                   " still going")

    def tail(self, final: bool = False) -> dict[str, FloatArray]:
        """The ring of the last ``recording.tail`` seconds, oldest first: ``t`` (T,) and
        per agent ``x``, ``y`` (m), ``u`` (rad/s), and each paper follower's ``A`` and
        ``V`` (its law's denominator and BLF) of that step (NaN where none applies); with
        a moving target, also its ``tx``, ``ty`` (m) at each time. ``final``: the ring's
        own arrays, put in order in place (the world's ring is then used up)."""
        count = int(self._flags[kstate.F_TAIL_COUNT])
        size = self._tail_t.size
        rings = {"t": self._tail_t, **self._tail}
        if final:
            kept = min(count, size)
            for ring in rings.values():
                _rotate_rows(ring, count % size if size and count > size else 0)
            out = {key: ring[:kept] for key, ring in rings.items()}
        else:
            order = (np.arange(count - min(count, size), count) % size if size
                     else np.zeros(0, int))
            out = {key: ring[order] for key, ring in rings.items()}  # indexing copies
        if is_moving(self.scenario.target):
            path = self._target_path(out["t"])
            out["tx"], out["ty"] = path[:, 0].copy(), path[:, 1].copy()
        return out


def _rotate_rows(a: np.ndarray, shift: int) -> None:
    """``a[:] = concatenate((a[shift:], a[:shift]))`` in place, moving one row at a time
    (one row of scratch: the cycle-leader rotation), so no copy of ``a`` is made."""
    n = a.shape[0]
    if n == 0 or shift % n == 0:
        return
    shift %= n
    for first in range(math.gcd(n, shift)):
        held = a[first].copy()
        i = first
        while True:
            j = (i + shift) % n
            if j == first:
                break
            a[i] = a[j]
            i = j
        a[i] = held
