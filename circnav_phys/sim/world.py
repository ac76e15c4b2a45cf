"""The world: pymunk bodies driven by guidance laws, one step at a time.

Every agent is a pymunk disk (:mod:`circnav_phys.sim.physics`). One step is, in this order
(:meth:`World.step`):

    sense -> graph -> guide -> actuate -> physics step -> contacts -> clock -> events
    -> record

*Sense and graph* happen at samples (``sensor.period``; 0 = every step, and at every
event): every follower senses (:mod:`circnav_phys.sim.sensor`), picks its out-neighbour,
the graph is rebuilt if an edge changed (:mod:`circnav_phys.sim.topology`'s rules) and each
follower holds its reading of its out-neighbour until the next sample. *Guide*
evaluates every law leaders first, then down the graph, so a follower uses its
out-neighbour's turn rate of this step; then the turn-rate limits and the monitors.
*Actuate* commands each body's velocity from its heading; *physics* is pymunk's step;
*contacts* the exact swept test of the step (:mod:`circnav_phys.sim.contacts`). The state is
arrays indexed by column (one per agent, in scenario order, entering agents last), and
each phase is one compiled call over all agents (:mod:`circnav_phys.sim._kernels`).

*Integration.* Explicit Euler on the unicycle (eq:unicycle_kinematics): over
[t_k, t_k+1) the body moves with velocity v (cos gamma_k, sin gamma_k) and then
gamma_k+1 = gamma_k + u_k dt. pymunk integrates positions with that constant velocity,
so each step is a straight segment, which the swept contact check uses exactly.

*Contact modes* (``physics.contact``, docs/physics.md): ``record`` disks pass through
each other and the trajectory is exactly the law's; ``solid`` disks resist overlap
through a force servo towards the commanded velocity.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping

import numpy as np

from ..scenario.actuation import noisy_speed
from ..scenario.model import Agent, Scenario
from ..scenario.target import is_moving, pack_target, target_state
from ._kernels import laws as klaws
from ._kernels import state as kstate
from ._kernels import step as kstep
from .arrays import WorldArrays
from .commands import WorldCommands
from .contacts import ContactLog
from .interventions import WorldInterventions
from .membership import WorldMembership
from .monitors import KINDS, MonitorLog, SwitchLog
from .physics import Physics
from .recorder import Recorder
from .records import RunResult, _Stop
from .sensor import DENSE_MAX, Sensing
from .views import NO_PATH_REASONS, WorldViews

__all__ = ["World", "simulate"]

ProgressFn = Callable[[float], None]
FloatArray = np.ndarray

#: How often (s of wall time) a run reports progress and looks for a stop request.
POLL_INTERVAL = 0.1
#: How often (s of wall time) a long run hands what it has so far to ``checkpoint``.
CHECKPOINT_INTERVAL = 60.0
#: No column commanded from outside (read-only: shared by every step without commands).
_NO_COLUMNS = np.zeros(0, dtype=np.int64)
_NO_COLUMNS.flags.writeable = False


class World(WorldArrays, WorldViews, WorldMembership, WorldInterventions, WorldCommands):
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
        self.speed = np.array([a.speed for a in self.agents], dtype=np.float64)
        self.pos = np.full((n, 2), np.nan)
        self.gamma = np.full(n, np.nan)
        self.u = np.zeros(n)
        self.present = np.zeros(n, dtype=bool)
        default_range = s.sensor.range if s.sensor.range is not None else math.inf
        self.ranges = np.array([a.sensor_range or default_range for a in self.agents])
        self.turn_limit = np.array([
            a.max_turn_rate or getattr(s.max_turn_rate, a.role) or math.inf
            for a in self.agents])
        self.gains = [s.gains_for(a) for a in self.agents]
        self.sigma = [1 if a.direction == "ccw" else -1 for a in self.agents]
        self.radius: dict[int, float] = {}
        # The one random generator (sensor noise), passed down; no global RNG.
        self.rng = np.random.default_rng(s.seed)
        self.sensing = Sensing(s.sensor, s.safety_radius, self.rng)
        # one sensing kernel per model: a run compiles only its own (_kernels/step.py)
        self._raycast = s.sensor.model == "raycast"
        self._tables(n)

        self.physics = Physics(s.safety_radius, s.physics.contact, s.physics.max_force)
        self.physics.add_obstacles(self.obstacles)
        self._moving = is_moving(s.target)
        self._target = pack_target(s.target)
        self.contacts = ContactLog(s.safety_radius)
        self.monitors = MonitorLog(self.ids, s.monitors.singular_A, NO_PATH_REASONS)
        self._switch_log = SwitchLog()
        self._next_sense = 0.0
        self._sensed_k = -1
        # Events at one instant: removals first, then additions, each by agent id; so
        # the order in the file does not matter (an agent may enter where another
        # leaves at that instant).
        self._pending = sorted(
            enumerate(s.events),
            key=lambda e: (e[1].time, e[1].add is not None,
                           e[1].remove if e[1].add is None else e[1].add.id))
        self.status = "completed"
        self.reason = ""

        filtered = bool(self._saf_cfg[:, 0].any())  # rows count the filter's changes
        self._rec = Recorder(s, n, self._saf_acc if filtered else None)
        for a in s.agents:
            self._add_agent(a)
        self._assign_leader_radii()
        self._refresh()  # once: per agent it would make construction O(N^2)

    # ------------------------------------------------------------------ the loop

    def start(self) -> None:
        """The state at t = 0: events due then, the first sensing sample and graph, and
        the first frame. :func:`simulate` calls it; ``circnav check`` uses the graph."""
        self._apply_events()
        self._sense()
        self._record()

    def step(self, commands: Mapping[int, float] | None = None) -> None:
        """Advance one step of ``dt``. Raises :class:`_Stop` to end the run.

        ``commands`` (column -> turn rate, rad/s, finite; present agents): those agents'
        laws are not evaluated this step, and each command goes through the turn-rate
        limit, the safety filter and the lag as a law's does (:meth:`_outside_command`).
        Events due at the new time are applied before its frame is recorded, so an
        agent entering at t is in the frame at t (and absent from every earlier one).
        """
        self.sense_if_due()  # sense -> graph
        self._guide(commands)  # guide -> actuate: laws, turn-rate limits, monitors, velocities
        self.physics.drive(self.dt)
        self.physics.step(self.dt)  # physics
        row, fill, event_due = self._plan_end()
        self._end_step(*kstep.after_physics(self._st, row, fill), event_due)

    # The step's stages after the physics, also called by sim.batch (which runs the
    # compiled calls between them for a batch of worlds at once).

    def _plan_end(self) -> tuple[int, bool, bool]:
        """Before after_physics: the frame row the step's end goes in (-1: none), whether
        to fill the previous row's command, and whether an event is due at the new time."""
        k_new = self.k + 1
        t_new = k_new * self.dt
        event_due = bool(self._pending) and self._pending[0][1].time <= t_new + 1e-12
        plan = None if event_due or not self._rec.due(k_new, self.u) else self._rec.row(k_new)
        self._scalars[kstate.S_T_NEW] = t_new
        return (-1, False, event_due) if plan is None else (plan[0], plan[1], event_due)

    def _end_step(self, bad: int, n_close: int, event_due: bool) -> None:
        """After after_physics (its results): contacts, the tail, the clock, events."""
        if bad >= 0:
            self._stop_nonfinite_position(bad)
        k_new = self.k + 1
        t_new = k_new * self.dt
        n_oclose = kstep.swept_obstacles_phase(self._st) if self.obstacles else 0
        self._contacts(n_close, n_oclose)  # contacts (the swept tests ran above)
        if k_new % self._tail_stride == 0:
            kstep.tail_phase(self._st)  # the ring of the last seconds
        self.k = k_new  # clock
        self.t = t_new
        if event_due:
            if self._apply_events():  # events
                self._sense()  # the graph changes with the agent set: sense now
            if self._rec.due(self.k, self.u):  # record
                self._record()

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

    def sense_everything(self) -> None:
        """From the next sample on, the ray-cast sensor reports every disk in view, not
        only the disks that can be the out-neighbour (the lazy sensing of a world without
        noise and safety filter): the same graph and readings (sensing.sense_raycast),
        for a caller that reads every sighting (World.observe)."""
        self._flags[kstate.F_LAZY] = 0

    def sense_if_due(self) -> None:
        """Sense now if this instant is a sample and it has not been sensed yet: what a
        step does first, so doing it before the step changes nothing (observe())."""
        if self._sense_due():
            self._sense()

    def _sense_due(self) -> bool:
        if self.k == self._sensed_k:
            return False  # already sensed at this instant (t = 0, or an event)
        return self.t + 1e-12 >= self._next_sense

    def _sense(self) -> None:
        """Sense, then set every follower's out-neighbour and check Assumption 1.

        The topology's edge is the largest sensed subtended angle (``nearest``: at every
        sample; ``static``: picked once, at t = 0 or on entry, and again only if that
        neighbour leaves the run). The *effective* edge, recorded and used for the
        graph, is the topology's edge if that agent is sensed now, else none: a static
        follower whose fixed neighbour is out of range or hidden sees nothing (a
        ``neighbour_unseen`` event) and holds its turn rate.
        """
        self._sense_begin()
        sense = kstep.sense_raycast_phase if self._raycast else kstep.sense_ideal_phase
        n_s = self._sensed(sense(self._st))
        self._committed(*kstep.commit(self._st, n_s))

    # _sense's stages, also called by sim.batch around its compiled calls.

    def _sense_begin(self) -> None:
        self._sensed_k = self.k
        self._next_sense = self.t + self.scenario.sensor.period
        self._scalars[kstate.S_T] = self.t
        self._flags[kstate.F_GIVEN] = self._unlimited_candidates()

    def _sensed(self, n_s: int) -> int:
        """After the sensing kernel returned ``n_s``: while a buffer was too small, grow it
        and sense again; then the noise. Returns the number of sightings."""
        sense = kstep.sense_raycast_phase if self._raycast else kstep.sense_ideal_phase
        while n_s < 0:  # a buffer was too small: grow it
            if n_s == kstep.CANDIDATES_TOO_MANY:
                self._cand_cols = np.zeros(2 * self._cand_cols.size, dtype=np.int64)
            else:
                self._grow_sightings(2 * self._s_col.size)
            self._state()
            self._flags[kstate.F_GIVEN] = self._unlimited_candidates()
            n_s = sense(self._st)
        if self.sensing.noisy and n_s:
            self.sensing.add_noise(self._s_vals[:n_s])
        return n_s

    def _committed(self, n_order: int, n_ev: int, n_sw: int) -> None:
        """After commit: its events, the Python laws' places in the order, switches."""
        if n_ev:
            self._log_events(n_ev)
        if n_order >= 0 and self._python:
            self._python_at = [p for p in range(n_order) if int(self._order[p]) in self._python]
        if n_sw:
            self._switch_log.add_rows(self.t, self._as_ids(self._switch_buf[:n_sw]))

    def _unlimited_candidates(self) -> bool:
        """Many agents and unlimited ranges: the candidates come from a k-d tree (the
        nearest UNLIMITED_K, sensor.py), filled in here; False if the kernel finds them."""
        if self._live.size <= DENSE_MAX:
            return False
        obs = self._obs
        reach = self.ranges[obs]
        if np.isfinite(reach).all():
            return False
        wanted = np.full(obs.size, -1, dtype=np.int64)
        if self.scenario.topology == "static":
            fixed = self._fixed[obs]
            ok = fixed >= 0
            ok[ok] = self.present[fixed[ok]]
            wanted[ok] = fixed[ok]
        if self.sensing.config.model == "raycast":
            reach = reach + self.scenario.safety_radius
        cols = self.sensing.unlimited_candidates(self.pos, self.present, obs, reach, wanted,
                                                 self._cand_start)
        if cols.size > self._cand_cols.size:
            self._cand_cols = np.zeros(2 * cols.size, dtype=np.int64)
            self._state()
        self._cand_cols[: cols.size] = cols
        return True

    def prepare_guide(self) -> None:
        """What the laws of this step read before any is evaluated: the time, whether it
        is a sample, a moving target's position, the delayed readings. Doing it again at
        the same instant changes nothing (observe() does it before the step)."""
        self._scalars[kstate.S_T] = self.t
        self._flags[kstate.F_SAMPLED] = self._sensed_k == self.k
        self._flags[kstate.F_STEP] = self.k
        if self._moving:
            self._scalars[kstate.S_TX], self._scalars[kstate.S_TY], _, _ = target_state(
                self.t, *self._target)
        if self._flags[kstate.F_DELAY] > 0:  # not compiled for a run without delays
            kstep.pre_guide(self._st)

    def _guide(self, commands: Mapping[int, float] | None = None) -> None:
        """Every present agent's command, leaders first, then down the graph; then the
        velocities and headings (explicit Euler). Compiled laws run in one call; a law
        evaluated in Python (a user's) runs in its place in the order, between calls.
        A moving target is where its motion has it at t; delayed readings are those of
        a delay ago; speed noise draws the step's speeds. ``commands`` (column -> turn
        rate): agents commanded from outside, in their law's place in the order."""
        self.prepare_guide()
        outside = self._python_at
        cols = laws = _NO_COLUMNS
        if commands:
            cols = np.fromiter(commands, dtype=np.int64, count=len(commands))
            laws = self._law[cols]  # a copy (fancy indexing)
            n_order = int(self._flags[kstate.F_N_ORDER])
            rank = np.full(self.ids.size, -1, dtype=np.int64)  # column -> place in order
            rank[self._order[:n_order]] = np.arange(n_order)
            where = rank[cols]
            if (where < 0).any():
                raise ValueError("a commanded agent is not in the run now")  # World checks
            outside = sorted({*self._python_at, *where.tolist()})
            self._law[cols] = klaws.LAW_PYTHON  # the compiled laws pass them by
        try:
            start = 0
            for at in [*outside, None]:
                stop = int(self._flags[kstate.F_N_ORDER]) if at is None else at
                if stop > start:
                    self._guided(*kstep.guide_phase(self._st, start, stop))
                if at is not None:
                    c = int(self._order[at])
                    if commands and c in commands:
                        self._outside_command(c, commands[c])
                    else:
                        self._python_law(c)
                    start = at + 1
        finally:
            if cols.size:
                self._law[cols] = laws
        self._draw_speeds()
        kstep.actuate_phase(self._st)

    def _guided(self, n_ev: int, bad: int, value: float) -> None:
        """After a guide_phase call: its events; a non-finite command ends the run."""
        if n_ev:
            self._log_events(n_ev)
        if bad >= 0:
            self._stop_nonfinite_command(bad, value)

    def _draw_speeds(self) -> None:
        """With speed noise, the step's speeds (before actuate_phase)."""
        if self._noisy.size:
            live = self._noisy[self.present[self._noisy]]
            z = self._act_rng.standard_normal(live.size)  # type: ignore[union-attr]
            self._v_act[live] = noisy_speed(self.speed[live], self._speed_sd[live], z)

    def _stop_nonfinite_command(self, c: int, value: float) -> None:
        aid = int(self.ids[c])
        self.monitors.update(self.t, aid, "nonfinite", value, True,
                             f"agent {aid}: command u = {value}")
        raise _Stop("diverged", f"non-finite command u = {value} for agent {aid} at"
                    f" t = {self.t:.6g} s ({self.monitors.first_cause(aid)})")

    def _record(self) -> None:
        """A frame of the current state outside a step (t = 0, after events, the end)."""
        plan = self._rec.row(self.k)
        if plan is not None:
            self._scalars[kstate.S_T_NEW] = self.t
            kstep.record_phase(self._st, *plan)

    def _contacts(self, n_close: int, n_oclose: int) -> None:
        """The contact log after a step: pymunk's begins and the swept tests' pairs (of
        agents, and of agents and obstacles)."""
        if n_close > self._close.shape[0]:  # more close pairs than the buffer: test again
            self._close = np.zeros((2 * n_close, 6))
            self._state()
            n_close = kstep.swept_phase(self._st)
        begins = self.physics.begins
        for a, b in begins:
            self.contacts.pymunk_begin(int(self.ids[a]), int(self.ids[b]))
        begins.clear()
        self.contacts.add_step(self.t, self.dt, self._live_ids, self._p0, self._p1,
                               self._best, self._close[:n_close])
        if self.obstacles:
            if n_oclose > self._oclose.shape[0]:
                self._oclose = np.zeros((2 * n_oclose, 8))
                self._state()
                n_oclose = kstep.swept_obstacles_phase(self._st)
            touched = self.physics.obstacle_begins
            for c, k in touched:
                self.contacts.pymunk_obstacle_begin(int(self.ids[c]), k)
            touched.clear()
            self.contacts.add_obstacle_step(self.t, self.dt, self._live_ids,
                                            self._oclose[:n_oclose])

    def _log_events(self, count: int) -> None:
        """Monitor events the compiled step wrote, kept as numbers with what their words
        quote that can change during a run (monitors.EventTable words them when read):
        a barrier breach's eta, an infeasible filter's turn-rate limit, an uncertified
        filter's barrier radius."""
        rows = self._events[:count]
        param = np.full(count, np.nan)
        for k, (c, kind) in enumerate(rows[:, 1:3].astype(np.int64).tolist()):
            name = KINDS[kind]
            if name == "barrier_breach":
                param[k] = self.gains[c].eta  # type: ignore[union-attr]
            elif name == "filter_infeasible":
                param[k] = self.turn_limit[c]
            elif name == "filter_uncertified":
                param[k] = 2 * self.scenario.safety_radius * (1 + float(self._saf_cfg[c, 2]))
        self.monitors.add_rows(rows, param)

    def _as_ids(self, cols: np.ndarray) -> np.ndarray:
        """Columns (-1: none) as agent ids (-1: none)."""
        return np.where(cols >= 0, self.ids[np.maximum(cols, 0)], -1)

    def _stop_nonfinite_position(self, c: int) -> None:
        aid = int(self.ids[c])
        self.monitors.update(self.t, aid, "nonfinite", math.nan, True,
                             f"agent {aid}: position not finite")
        raise _Stop("diverged", f"non-finite position of agent {aid} at t = {self.t:.6g} s")


def simulate(
    scenario: Scenario,
    progress: ProgressFn | None = None,
    stop_requested: Callable[[], bool] | None = None,
    stop_on_contact: bool = False,
    checkpoint: Callable[[RunResult], None] | None = None,
    checkpoint_every: float = CHECKPOINT_INTERVAL,
) -> RunResult:
    """Run ``scenario`` to its end (or until it diverges or is interrupted).

    ``progress`` is called with the fraction done, and ``stop_requested()`` polled,
    every POLL_INTERVAL seconds of wall time. Ctrl-C (KeyboardInterrupt) or
    ``stop_requested()`` ends the run with status ``aborted``; everything computed so
    far is in the result. ``stop_on_contact`` ends it, also ``aborted``, after the step
    in which the first contact began (sweeps: the outcome is then known).
    ``checkpoint``, if given, receives the result so far (status ``running``) every
    ``checkpoint_every`` seconds of wall time, so that a process killed outright loses
    at most that much (``circnav run`` writes it to ``--out``).
    """
    start = time.perf_counter()
    world = World(scenario)
    n_steps = scenario.n_steps
    next_poll = start + POLL_INTERVAL
    next_checkpoint = start + checkpoint_every
    try:
        world.start()
        for k in range(n_steps):
            world.step()
            if stop_on_contact and world.contacts.count:
                raise _Stop("aborted", f"stopped at the first contact, t = {world.t:.6g} s")
            now = time.perf_counter()
            if now >= next_poll:
                next_poll = now + POLL_INTERVAL
                if progress is not None:
                    progress(k / n_steps)
                if stop_requested is not None and stop_requested():
                    raise _Stop("aborted", f"stopped on request at t = {world.t:.6g} s")
                if checkpoint is not None and now >= next_checkpoint:
                    checkpoint(world.snapshot(now - start))
                    next_checkpoint = time.perf_counter() + checkpoint_every
    except _Stop as stop:
        world.status, world.reason = stop.status, stop.reason
    except KeyboardInterrupt:
        world.status, world.reason = "aborted", f"interrupted at t = {world.t:.6g} s"
    world._record()  # the final state; its u repeats the last applied command
    if progress is not None:
        progress(1.0)
    return world.result(time.perf_counter() - start, final=True)
