"""The world: pymunk bodies driven by guidance laws, one step at a time.

Every agent is a pymunk circle of radius R_s on a dynamic body of mass 1 kg and
infinite moment. One step is, in this order (:meth:`World.step`):

    sense -> graph -> guide -> actuate -> physics step -> contacts -> clock -> events
    -> record

Sensing happens at samples (``sensor.period``; 0 = every step) and the observation is
held in between; see :mod:`circnav_phys.sensor` and docs/physics.md.

*Integration.* Explicit Euler on the unicycle (eq:unicycle_kinematics): over
[t_k, t_k+1) the body moves with velocity v (cos gamma_k, sin gamma_k) and then
gamma_k+1 = gamma_k + u_k dt. pymunk integrates positions with that constant velocity,
so each step is a straight segment, which the swept contact check uses exactly.

*Contact modes* (``physics.contact``):

- ``record``: shapes are pymunk sensors; disks pass through each other, the velocity is
  set every step, and the trajectory is exactly the law's (bit for bit the Euler
  scheme above, to floating-point rounding). Contacts are logged, nothing resists them.
- ``solid``: shapes collide (elasticity 0). Setting the velocity every step would
  cancel the solver's response, so instead each body is driven by a force servo,
  F = m (v_cmd - v) / dt clipped to ``physics.max_force``, applied before the step.
  The contact solver's impulses are not limited, so a disk cannot be pushed through
  another; it is stopped and slides along it. The heading stays the law's (the
  unicycle's commanded heading); the position is what the physics allowed.

Monitors live in :mod:`circnav_phys.monitors`, the recorded arrays in
:mod:`circnav_phys.recorder`, sensing in :mod:`circnav_phys.sensor`, the graph rules in
:mod:`circnav_phys.topology` and the contact log in :mod:`circnav_phys.contacts`.

pymunk's solver is single-threaded here (the threaded solver is not deterministic), so
the same scenario gives the same bytes.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import pymunk
import pymunk.batch as batch

from . import follower, leader
from .angles import wrap_array
from .contacts import ContactLog
from .monitors import MonitorLog
from .recorder import Recorder
from .registry import LAWS, Command, LawParams, Neighbour, SelfState
from .results import RunResult, Switch
from .scenario import Agent, FollowerGains, Scenario
from .sensor import RateEstimator, Reading, Scanner
from .topology import Graph, build_graph, choose_out, nearest

__all__ = ["World", "simulate"]

FloatArray = npt.NDArray[np.float64]
ProgressFn = Callable[[float], None]

#: Collision type shared by every agent shape; the agent-agent handler is registered once.
AGENT_COLLISION_TYPE = 1
_MASS = 1.0


class _Stop(Exception):
    """Raised inside a step to end the run early with a status and a reason."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


class World:
    """Mutable simulation state for one scenario. Use :func:`simulate` to run it."""

    def __init__(self, scenario: Scenario) -> None:
        s = scenario
        self.scenario = s
        self.dt = s.dt
        self.t = 0.0
        self.k = 0
        self.agents: list[Agent] = s.all_agents
        n = len(self.agents)
        self.ids = np.array([a.id for a in self.agents], dtype=np.int64)
        self.col = {a.id: c for c, a in enumerate(self.agents)}
        self.roles = tuple(a.role for a in self.agents)
        self.speed = np.array([a.speed for a in self.agents])
        self.pos = np.full((n, 2), np.nan)
        self.gamma = np.full(n, np.nan)
        self.u = np.zeros(n)
        self.present = np.zeros(n, dtype=bool)
        default_range = s.sensor.range if s.sensor.range is not None else math.inf
        self.ranges = np.array([a.sensor_range or default_range for a in self.agents])
        self.turn_limit = np.array([
            a.max_turn_rate or getattr(s.max_turn_rate, a.role) or math.inf
            for a in self.agents
        ])
        self.gains = [s.gains_for(a) for a in self.agents]
        # Per-step lookups, made once: Python floats and functions by column.
        self._speed_l: list[float] = self.speed.tolist()
        self._turn_limit_l: list[float] = self.turn_limit.tolist()
        self._law_fns = [LAWS[a.law].fn for a in self.agents]
        self._rate_from_body = s.sensor.neighbour_rate == "body"
        self._params_cache: dict[int, LawParams] = {}  # per column; cleared with the graph
        self._link_in: dict[int, int | None] | None = None  # edges the graph was built from
        self.sigma = [1 if a.direction == "ccw" else -1 for a in self.agents]
        self.radius: dict[int, float] = {}
        self.turn_limit_binds: dict[int, int] = {}

        self.space = pymunk.Space()  # threads = 1: deterministic
        self._io = _BodyIO(self.space)
        self.space.on_collision(AGENT_COLLISION_TYPE, AGENT_COLLISION_TYPE,
                                begin=self._on_begin, separate=self._on_separate)
        self.bodies: dict[int, pymunk.Body] = {}
        self._shape_owner: dict[pymunk.Shape, int] = {}
        self._row_col = np.zeros(0, dtype=np.intp)
        self._row_speed = np.zeros(0)
        self._record_mode = s.physics.contact == "record"
        self.contacts = ContactLog(s.safety_radius)
        self.monitors = MonitorLog()
        self.switches: list[Switch] = []
        self.graph = Graph({}, (), {}, {})
        # The one random generator (sensor noise), passed down; no global RNG.
        self.rng = np.random.default_rng(s.seed)
        self.scanner = Scanner(s.sensor, s.safety_radius, self.rng)
        self._fixed: dict[int, int | None] = {}  # static topology: edges fixed at pick
        self._held: dict[int, Neighbour] = {}  # sample-and-hold observation per follower
        self._rates = RateEstimator()  # neighbour_rate: estimate
        self._next_sense = 0.0
        self._sensed_k = -1
        self._sampled = False  # a sensing sample was taken this step
        self._pending = sorted(enumerate(s.events), key=lambda e: (e[1].time, e[0]))
        self.status = "completed"
        self.reason = ""

        for a in s.agents:
            self._add_agent(a, refresh=False)
        self._refresh_rows()  # once: per agent it would make construction O(N^2)
        self._assign_leader_radii()
        self._rec = Recorder(s, n)

    # ------------------------------------------------------------------ the loop

    def start(self) -> None:
        """The state at t = 0: events due then, the first sensing sample and graph, and
        the first frame. :func:`simulate` calls it; ``circnav check`` uses the graph."""
        self._apply_events()
        self._update_graph()
        self._rec.record(self)

    def step(self) -> None:
        """Advance one step of ``dt``. Raises :class:`_Stop` to end the run.

        Events due at the new time are applied before its frame is recorded, so an
        agent entering at t is in the frame at t (and absent from every earlier one).
        """
        if self._sense_due():
            self._update_graph()
        self._sampled = self._sensed_k == self.k
        cmd = self._guide()
        p0 = self.pos[self.present].copy()
        self._actuate(cmd)
        self.space.step(self.dt)
        self._read_positions()
        self.contacts.after_step(self.t, self.dt, self.ids[self.present], p0,
                                 self.pos[self.present])
        self.k += 1
        self.t = self.k * self.dt
        if self._apply_events():
            self._update_graph()  # the graph changes with the agent set: sense now
        self._rec.maybe_record(self)

    # ------------------------------------------------------------------ phases

    def _apply_events(self) -> bool:
        """Apply the events due now; True if the agent set changed."""
        changed = False
        while self._pending and self._pending[0][1].time <= self.t + 1e-12:
            index, event = self._pending.pop(0)
            if event.add is not None:
                self._enter(index, event.add)
            elif event.remove is not None:
                self._leave(event.remove)
            changed = True
        return changed

    def _sense_due(self) -> bool:
        if self.k == self._sensed_k:
            return False  # already sensed at this instant (t = 0, or an event)
        return self.t + 1e-12 >= self._next_sense

    def _update_graph(self) -> None:
        """Sense, then set every follower's out-neighbour and check Assumption 1.

        The topology's edge is the largest sensed subtended angle (``nearest``: at every
        sample; ``static``: picked once, at t = 0 or on entry, and again only if that
        neighbour leaves the run). The *effective* edge, recorded and used for the
        graph, is the topology's edge if that agent is sensed now, else none: a static
        follower whose fixed neighbour is out of range or hidden sees nothing (a
        ``neighbour_unseen`` event) and holds its turn rate.
        """
        self._sensed_k = self.k
        period = self.scenario.sensor.period
        self._next_sense = self.t + period
        present = np.flatnonzero(self.present)
        local = {int(c): k for k, c in enumerate(present)}
        obs = np.array([c for c in present if self.roles[c] == "follower"], dtype=np.intp)
        static = self.scenario.topology == "static"
        fixed = [self._fixed.get(int(self.ids[c])) if static else None for c in obs]
        wanted = np.array([-1 if j is None else local.get(self.col[j], -1) for j in fixed],
                          dtype=np.intp)
        seen = self.scanner.scan(self.pos[present], np.array([local[c] for c in obs],
                                 dtype=np.intp), self.ranges[obs], wanted)
        sensed = {int(self.ids[c]): {int(self.ids[present[k]]): r for k, r in got.items()}
                  for c, got in zip(obs, seen, strict=True)}
        alive = {int(self.ids[c]) for c in present}
        choice = choose_out({i: {j: r.alpha for j, r in got.items()} for i, got in
                             sensed.items()}, static, self._fixed, alive)
        self._fixed = choice.fixed
        for aid in sensed:
            j = choice.unseen.get(aid)
            self._monitor(aid, "neighbour_unseen", math.nan, j is not None,
                          functools.partial(_unseen_text, aid, j))
        out: dict[int, int | None] = dict(choice.out)
        out.update({int(self.ids[c]): None for c in present if self.roles[c] == "leader"})
        readings = {i: sensed[i][j] for i, j in choice.out.items() if j is not None}
        self._link(out)
        self._hold(readings)

    def _link(self, out: dict[int, int | None]) -> None:
        """Install the graph from effective edges ``out``: log switches, check paths.

        Unchanged edges give the same graph, no switch and no monitor change, so the
        graph (and the laws' parameters derived from it) is kept as it is.
        """
        if out == self._link_in:
            return
        self._link_in = out
        self._params_cache.clear()
        old = self.graph.out
        leaders = {i for i in out if self.roles[self.col[i]] == "leader"}
        graph = build_graph(out, leaders)
        for aid, new in graph.out.items():
            if aid in leaders:
                continue
            before = old.get(aid)
            if old and aid in old and before != new:
                self.switches.append(Switch(self.t, aid, before, new))
        for aid in sorted(graph.no_path):
            self._monitor(aid, "no_path", math.nan, True,
                          f"follower {aid} has no path to a leader ({graph.no_path[aid]})")
        for aid in graph.out:
            if aid not in graph.no_path:
                self._monitor(aid, "no_path", math.nan, False, "")
        self.graph = graph

    def _hold(self, readings: dict[int, Reading]) -> None:
        """Freeze each follower's observation until the next sample (sample-and-hold).

        ``neighbour_rate: body`` fills the turn rate in :meth:`_observe` with the
        neighbour's command of this step; ``estimate`` uses the finite difference of
        the neighbour's heading between this sample and the previous one of the same
        neighbour (0 when there is none yet).
        """
        estimate = self.scenario.sensor.neighbour_rate == "estimate"
        self._held = {}
        for aid, r in readings.items():
            j = self.graph.out[aid]
            assert j is not None
            cj = self.col[j]
            gamma_j = float(self.gamma[cj])
            rate = self._rates.update(aid, j, self.t, gamma_j) if estimate else math.nan
            self._held[aid] = Neighbour(j, r.range, r.bearing, r.alpha, gamma_j, rate,
                                        float(self.speed[cj]))

    def _guide(self) -> FloatArray:
        """Evaluate every present agent's law, leaders first, then down the graph.

        State is read from Python lists made once per step (``ndarray.tolist`` gives
        the same floats as indexing, without a numpy scalar per read).
        """
        u = self.u.tolist()
        pos = self.pos.tolist()
        gamma = self.gamma.tolist()
        speed = self._speed_l
        t = self.t
        col = self.col
        try:
            for aid in self.graph.order:
                c = col[aid]
                seen = self._observe(aid, u)
                params = self._params_cache.get(c)
                if params is None:
                    params = self._params_cache[c] = self._params(c)
                me = SelfState(t, pos[c][0], pos[c][1], gamma[c], speed[c], u[c])
                cmd = self._law_fns[c](me, seen, params)
                self._check_command(aid, c, cmd)
                value = cmd.u
                limit = self._turn_limit_l[c]
                if abs(value) > limit:
                    value = math.copysign(limit, value)
                    self.turn_limit_binds[aid] = self.turn_limit_binds.get(aid, 0) + 1
                u[c] = value  # visible to followers evaluated after it this step
        finally:
            self.u = np.array(u, dtype=np.float64)  # also when a command diverged
        return self.u

    def _observe(self, aid: int, u: list[float]) -> Neighbour | None:
        """The follower's held observation of its out-neighbour (None: sees nobody).

        ``u`` holds this step's commands so far (earlier agents in the order)."""
        held = self._held.get(aid)
        if held is None:
            return None
        if self._sampled and self._rate_from_body:
            # j's command of this step: j is evaluated first unless there is a cycle, in
            # which case it is j's previous command (the cycle is reported as no_path).
            held = held._replace(turn_rate=u[self.col[held.id]])
            self._held[aid] = held
        return held

    def _params(self, c: int) -> LawParams:
        a = self.agents[c]
        s = self.scenario
        gains = self.gains[c]
        target = (s.target[0], s.target[1])
        if a.role == "leader":
            return LawParams(target, self.sigma[c], self.radius.get(a.id), gains,
                             a.turn_rate)
        sigma = self.follower_sigma(a.id)
        e2_bar = None
        j_id = self.graph.out.get(a.id)
        if isinstance(gains, FollowerGains) and j_id is not None:
            if gains.e2_bar is not None:
                e2_bar = gains.e2_bar
            else:
                rho = a.speed / float(self.speed[self.col[j_id]])
                e2_bar = follower.derived_e2_bar(rho, gains.e1_bar, sigma)
        return LawParams(target, sigma, None, gains, a.turn_rate, e2_bar)

    def follower_sigma(self, aid: int) -> int:
        """Direction of the leader at the end of the follower's path (else of the first
        leader in the scenario, else anticlockwise)."""
        root = self.graph.root.get(aid)
        if root is not None:
            return self.sigma[self.col[root]]
        for c, role in enumerate(self.roles):
            if role == "leader":
                return self.sigma[c]
        return 1

    def _check_command(self, aid: int, c: int, cmd: Command) -> None:
        terms = cmd.terms
        if isinstance(terms, leader.LeaderTerms):
            self._monitor(aid, "leader_saturation", abs(terms.w) / self._speed_l[c],
                          terms.saturated, lambda: f"leader {aid}: |w| >= v, radial speed"
                          " saturated")
        elif isinstance(terms, follower.FollowerTerms):
            g = self.gains[c]
            assert isinstance(g, FollowerGains)
            thr = self.scenario.monitors.singular_A
            a_abs, z2_abs = abs(terms.A), abs(terms.z2)
            self._monitor(aid, "singular_A", a_abs, a_abs < thr,
                          lambda: f"follower {aid}: |A| = {a_abs:.3g} < {thr} (singular"
                          " control)")
            self._monitor(aid, "barrier_breach", z2_abs, z2_abs >= g.eta,
                          lambda: f"follower {aid}: |z2| = {z2_abs:.4g} >= eta = {g.eta}")
        if not math.isfinite(cmd.u):
            self._monitor(aid, "nonfinite", cmd.u, True, f"agent {aid}: command u = {cmd.u}")
            raise _Stop("diverged", f"non-finite command u = {cmd.u} for agent {aid} at"
                        f" t = {self.t:.6g} s ({self.monitors.first_cause(aid)})")

    def _monitor(self, aid: int, kind: str, value: float, on: bool,
                 detail: str | Callable[[], str]) -> None:
        self.monitors.update(self.t, aid, kind, value, on, detail)

    def _actuate(self, u: FloatArray) -> None:
        g = self.gamma[self._row_col]
        vel = np.empty((len(g), 2))
        np.multiply(self._row_speed, np.cos(g), out=vel[:, 0])
        np.multiply(self._row_speed, np.sin(g), out=vel[:, 1])
        if self._record_mode:
            self._io.set(batch.BodyFields.VELOCITY, vel)
        else:
            current = self._io.get(batch.BodyFields.VELOCITY).reshape(-1, 2)
            force = _MASS * (vel - current) / self.dt
            mag = np.hypot(force[:, 0], force[:, 1])
            cap = self.scenario.physics.max_force
            scale = np.where(mag > cap, cap / np.maximum(mag, 1e-300), 1.0)
            self._io.set(batch.BodyFields.FORCE, force * scale[:, None])
        present = self.present
        self.gamma[present] = wrap_array(self.gamma[present] + u[present] * self.dt)
        self.u = u

    def _read_positions(self) -> None:
        rows = self._io.get(batch.BodyFields.POSITION).reshape(-1, 2)
        self.pos[self._row_col] = rows
        if not np.all(np.isfinite(rows)):
            bad = int(self.ids[self._row_col[np.flatnonzero(~np.isfinite(rows).all(1))[0]]])
            self._monitor(bad, "nonfinite", math.nan, True, f"agent {bad}: position not finite")
            raise _Stop("diverged", f"non-finite position of agent {bad} at t = {self.t:.6g} s")

    # ------------------------------------------------------------------ agents

    def _add_agent(self, a: Agent, refresh: bool = True) -> None:
        c = self.col[a.id]
        body = pymunk.Body(_MASS, math.inf)
        body.position = (a.position[0], a.position[1])
        shape = pymunk.Circle(body, self.scenario.safety_radius)
        shape.collision_type = AGENT_COLLISION_TYPE
        shape.filter = pymunk.ShapeFilter(group=c + 1)  # its own ray casts skip its disk
        shape.elasticity = 0.0
        shape.friction = 0.0
        if self.scenario.physics.contact == "record":
            shape.sensor = True
        else:
            body.velocity = (a.speed * math.cos(a.heading), a.speed * math.sin(a.heading))
        self.space.add(body, shape)
        self.bodies[a.id] = body
        self._shape_owner[shape] = a.id
        self.pos[c] = a.position
        self.gamma[c] = wrap_array(np.array([a.heading]))[0]
        self.u[c] = 0.0
        self.present[c] = True
        if refresh:
            self._refresh_rows()

    def _enter(self, index: int, a: Agent) -> None:
        for c in np.flatnonzero(self.present):
            d = math.dist(self.pos[c], a.position)
            if d < 2 * self.scenario.safety_radius:
                other = int(self.ids[c])
                self._monitor(a.id, "entry_refused", d, True,
                              f"agent {a.id} would overlap agent {other}")
                raise _Stop("aborted", f"events[{index}].add: entering agent {a.id} at"
                            f" t = {self.t:.6g} s overlaps agent {other} (centres {d:.3f} m"
                            f" apart < {2 * self.scenario.safety_radius} m)")
        self._add_agent(a)

    def _leave(self, aid: int) -> None:
        body = self.bodies.pop(aid)
        shapes = list(body.shapes)
        self.space.remove(body, *shapes)
        for sh in shapes:
            self._shape_owner.pop(sh, None)
        c = self.col[aid]
        self.present[c] = False
        self.pos[c] = np.nan
        self.gamma[c] = np.nan
        self.u[c] = np.nan
        self.contacts.remove_agent(aid, self.t)
        self._refresh_rows()

    def _refresh_rows(self) -> None:
        """Map pymunk's native body order to our columns (it changes on add/remove)."""
        ids = self._io.ids()
        by_body = {b.id: self.col[aid] for aid, b in self.bodies.items()}
        self._row_col = np.array([by_body[int(i)] for i in ids], dtype=np.intp)
        self._row_speed = self.speed[self._row_col]

    def _assign_leader_radii(self) -> None:
        """Leaders' radii: explicit, else Proposition propo:leaders_less at t = 0."""
        s = self.scenario
        leaders = [c for c, a in enumerate(self.agents) if a.role == "leader"]
        tx, ty = s.target
        for order, c in enumerate(leaders, start=1):
            a = self.agents[c]
            if a.radius is not None:
                self.radius[a.id] = a.radius
                continue
            if s.leader_radius_rule is None:
                continue  # constant_turn leaders need none
            r0 = math.hypot(a.position[0] - tx, a.position[1] - ty)
            sensed = [(int(self.ids[k]), math.dist(a.position, self.agents[k].position))
                      for k in leaders if k != c and self.present[k]
                      and math.dist(a.position, self.agents[k].position) <= self.ranges[c]]
            j = nearest(sensed)
            r0_j = None
            if j is not None:
                pj = self.agents[self.col[j]].position
                r0_j = math.hypot(pj[0] - tx, pj[1] - ty)
            rule = s.leader_radius_rule
            self.radius[a.id] = leader.leader_radius_rule(r0, r0_j, order, a=rule.a, b=rule.b)

    def desired_radii(self) -> tuple[dict[int, float], dict[int, int | None]]:
        """Leaders' R_l and followers' v_i / |omega| of their path's leader."""
        out: dict[int, float] = {}
        lead: dict[int, int | None] = {}
        for a in self.agents:
            if a.role == "leader":
                out[a.id] = self.radius.get(a.id, math.nan)
                continue
            root = self.graph.root.get(a.id)
            lead[a.id] = root
            if root is None or root not in self.radius:
                out[a.id] = math.nan
                continue
            omega = float(self.speed[self.col[root]]) / self.radius[root]
            out[a.id] = a.speed / omega
        return out, lead

    # ------------------------------------------------------------------ pymunk callbacks

    def _on_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        sa, sb = arbiter.shapes
        self.contacts.pymunk_begin(self._shape_owner[sa], self._shape_owner[sb])

    def _on_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        sa, sb = arbiter.shapes
        a, b = self._shape_owner.get(sa, -1), self._shape_owner.get(sb, -1)
        self.contacts.pymunk_separate(a, b)

    # ------------------------------------------------------------------ result

    def result(self, wall_time: float) -> RunResult:
        """Freeze what has been computed so far."""
        s = self.scenario
        radii, lead = self.desired_radii()
        rec = self._rec
        n = rec.n
        min_d, min_t = self.contacts.min_distance, self.contacts.min_distance_time
        if not math.isfinite(min_d):
            min_d, min_t = rec.sampled_min_distance()
        return RunResult(
            scenario_name=s.name, scenario_digest=s.digest(), status=self.status,
            reason=self.reason, t=rec.t[:n].copy(), x=rec.x[:n].copy(), y=rec.y[:n].copy(),
            gamma=rec.gamma[:n].copy(), u=rec.u[:n].copy(), ids=self.ids.copy(),
            roles=self.roles, out_neighbour=rec.out[:n].copy(), desired_radius=radii,
            sync_leader=lead, contacts=tuple(self.contacts.contacts()),
            monitors=tuple(self.monitors.events), switches=tuple(self.switches),
            min_distance=min_d, min_distance_time=min_t, duration_simulated=self.t,
            wall_time=wall_time, safety_radius=s.safety_radius,
            target=(s.target[0], s.target[1]), contact_mode=s.physics.contact,
            turn_limit_binds=dict(self.turn_limit_binds),
        )


def simulate(
    scenario: Scenario,
    progress: ProgressFn | None = None,
    stop_requested: Callable[[], bool] | None = None,
    stop_on_contact: bool = False,
) -> RunResult:
    """Run ``scenario`` to its end (or until it diverges or is interrupted).

    ``progress`` is called with the fraction done, about a hundred times. Ctrl-C
    (KeyboardInterrupt) or ``stop_requested()`` ends the run with status ``aborted``;
    everything computed so far is in the result. ``stop_on_contact`` ends it, also
    ``aborted``, after the step in which the first contact began (sweeps: the outcome
    is then known).
    """
    start = time.perf_counter()
    world = World(scenario)
    n_steps = scenario.n_steps
    tick = max(1, n_steps // 100)
    try:
        world.start()
        for k in range(n_steps):
            world.step()
            if stop_on_contact and world.contacts.count:
                raise _Stop("aborted", f"stopped at the first contact, t = {world.t:.6g} s")
            if k % tick == 0:
                if progress is not None:
                    progress(k / n_steps)
                if stop_requested is not None and stop_requested():
                    raise _Stop("aborted", f"stopped on request at t = {world.t:.6g} s")
    except _Stop as stop:
        world.status, world.reason = stop.status, stop.reason
    except KeyboardInterrupt:
        world.status, world.reason = "aborted", f"interrupted at t = {world.t:.6g} s"
    world._rec.finish(world)
    if progress is not None:
        progress(1.0)
    return world.result(time.perf_counter() - start)


# ---------------------------------------------------------------------- pymunk batch


class _BodyIO:
    """Batch reads and writes of every body, through buffers reused for the whole run.

    pymunk 7.4's ``batch.Buffer`` allocates C arrays that are never freed: a new Buffer
    per call grows the process by about 0.2 KB per call (300 MB over a 600,000-step
    run). One Buffer per direction, cleared before each read, keeps memory flat.
    """

    def __init__(self, space: pymunk.Space) -> None:
        self._space = space
        self._read = batch.Buffer()
        self._write = batch.Buffer()

    def get(self, fields: batch.BodyFields) -> FloatArray:
        self._read.clear()
        batch.get_space_bodies(self._space, fields, self._read)
        return np.frombuffer(self._read.float_buf(), dtype=np.float64).copy()

    def ids(self) -> list[int]:
        self._read.clear()
        batch.get_space_bodies(self._space, batch.BodyFields.BODY_ID, self._read)
        return np.frombuffer(self._read.int_buf(), dtype=np.uintp).tolist()

    def set(self, fields: batch.BodyFields, values: FloatArray) -> None:
        data = np.ascontiguousarray(values, dtype=np.float64).ravel()
        self._write.set_float_buf(data)
        batch.set_space_bodies(self._space, fields, self._write)


def _unseen_text(aid: int, j: int | None) -> str:
    return (f"follower {aid}: its fixed out-neighbour {j} is not sensed (out of range or"
            " hidden); holding its turn rate")
