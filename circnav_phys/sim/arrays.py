"""The per-column arrays of a world, and their bundle for the compiled phases.

A world keeps its state in arrays indexed by column (one per agent, in scenario order,
entering agents last): the laws' codes and gains, the graph, what each follower holds of
its out-neighbour, the monitors' state, a sample's buffers. ``WorldArrays`` makes them
from the scenario (:meth:`_tables`) and bundles them for the compiled phases
(:meth:`_state`: a :class:`~circnav_phys.sim._kernels.state.StepState` holding the arrays
themselves, rebuilt when the agent set or a buffer changes). World mixes it in.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..laws.registry import LAWS, LawSpec
from ..scenario.actuation import actuation_of
from ..scenario.delays import delay_steps, period_steps, ring_slots
from ..scenario.model import Agent, FollowerGains, LeaderGains, Scenario
from ..scenario.obstacles import geometry, pack_obstacles
from ..scenario.target import target_start
from ._kernels import graph as kgraph
from ._kernels import laws as klaws
from ._kernels import safety as ksafety
from ._kernels import state as kstate
from ._kernels import work as kwork
from .commands import TWIN_LAWS
from .contacts import _BRUTE_FORCE_MAX
from .monitors import KINDS
from .sensor import DENSE_MAX, Sensing

if TYPE_CHECKING:
    from .physics import Physics
    from .recorder import Recorder

__all__ = ["LAW_CODES", "WorldArrays"]

#: Law names the compiled step evaluates itself; any other runs in Python.
LAW_CODES = {"paper": klaws.LAW_PAPER, "constant_turn": klaws.LAW_CONSTANT_TURN}


class WorldArrays:
    """The arrays of :class:`~circnav_phys.sim.world.World` (mixed into it)."""

    scenario: Scenario
    agents: list[Agent]
    ids: np.ndarray
    roles: tuple[str, ...]
    speed: np.ndarray
    pos: np.ndarray
    gamma: np.ndarray
    u: np.ndarray
    present: np.ndarray
    ranges: np.ndarray
    turn_limit: np.ndarray
    gains: list[LeaderGains | FollowerGains]
    sigma: list[int]
    sensing: Sensing
    physics: Physics
    rng: np.random.Generator
    _rec: Recorder
    _live: np.ndarray
    _obs: np.ndarray
    _p0: np.ndarray
    _p1: np.ndarray

    def _tables(self, n: int) -> None:
        """The per-column arrays the compiled step reads (made once)."""
        s = self.scenario
        self._law = np.array([LAW_CODES.get(a.law, klaws.LAW_PYTHON) for a in self.agents],
                             dtype=np.int64)
        # Laws evaluated in Python (not compiled: users' own laws), by column.
        self._python: dict[int, LawSpec] = {c: LAWS[a.law] for c, a in enumerate(self.agents)
                                             if self._law[c] == klaws.LAW_PYTHON}
        self._python_at: list[int] = []  # their positions in the evaluation order
        # ... of which the built-in laws with a compiled twin (commands.py), by column
        self._twins: dict[int, str] = {c: spec.name for c, spec in self._python.items()
                                       if spec.source == "built-in"
                                       and spec.name in TWIN_LAWS}
        self._role = np.array([klaws.ROLE_LEADER if r == "leader" else klaws.ROLE_FOLLOWER
                               for r in self.roles], dtype=np.int64)
        self._lead = np.full((n, 7), np.nan)  # k_r, alpha, k_phi, beta, w_limit, R_l, sigma
        self._fol = np.full((n, 4), np.nan)  # mu, kappa, eta, e1_bar
        self._fol_e2 = np.full(n, np.nan)  # a hand-set e2_bar (nan: derived)
        self._fol_e1 = np.full(n, np.nan)  # e1_bar
        for c, (a, g) in enumerate(zip(self.agents, self.gains, strict=True)):
            self._store_gains(c, g)
            self._lead[c, 6] = self.sigma[c]
            if a.law == "constant_turn":
                self._lead[c, 5] = a.turn_rate  # the constant_turn law's rate
        leaders = [c for c, r in enumerate(self.roles) if r == "leader"]
        # A follower's direction is its path's leader's, else the first leader's.
        self._default_sigma = float(self.sigma[leaders[0]]) if leaders else 1.0
        self._sigma = np.array(self.sigma, dtype=np.float64)
        self._id_order = np.argsort(self.ids, kind="stable").astype(np.int64)
        self._id_rank = np.empty(n, dtype=np.int64)
        self._id_rank[self._id_order] = np.arange(n)
        self._binds = np.zeros(n, dtype=np.int64)
        # The graph: effective out-edges (kgraph.ABSENT: not in it), order, roots.
        self._out = np.full(n, kgraph.ABSENT, dtype=np.int64)
        self._out_id = np.full(n, -1, dtype=np.int64)
        self._order = np.zeros(n, dtype=np.int64)  # evaluation order: F_N_ORDER of them
        self._root = np.full(n, -1, dtype=np.int64)
        self._reason = np.zeros(n, dtype=np.int64)
        self._culprit = np.full(n, -1, dtype=np.int64)
        self._e2_bar = np.full(n, np.nan)
        self._fixed = np.full(n, kgraph.UNSET, dtype=np.int64)  # static topology's edges
        # Sample-and-hold: each follower's reading of its out-neighbour.
        self._held_j = np.full(n, -1, dtype=np.int64)
        self._held = np.full((n, 6), np.nan)
        self._prev = np.full((n, 3), np.nan)  # neighbour_rate: estimate's last sample
        self._on = np.zeros((n, len(KINDS)), dtype=bool)
        # up to four monitor events per agent in one call (two laws', two the filter's)
        self._events = np.zeros((4 * n + 8, 6))
        self._switch_buf = np.zeros((n, 3), dtype=np.int64)
        # A sample's candidates and sightings; grown when a sample needs more.
        self._cand_start = np.zeros(n + 1, dtype=np.int64)
        self._cand_cols = np.zeros(16 * n + 16, dtype=np.int64)
        self._s_start = np.zeros(n + 1, dtype=np.int64)
        self._grow_sightings(16 * n + 16)
        self._best = np.zeros(2)
        self._close = np.zeros((64, 6))
        # The follower laws' A and V of the last step, and the ring of the last seconds.
        self._law_a = np.full(n, np.nan)
        self._law_v = np.full(n, np.nan)
        rec = s.recording
        self._tail_stride = max(1, round(rec.tail_every / s.dt))
        # at most the run's samples: a tail longer than the run keeps the whole run
        size = math.ceil(min(rec.tail / (self._tail_stride * s.dt),
                             s.n_steps // self._tail_stride + 1)) + 1 if rec.tail > 0 else 0
        self._tail = {key: np.full((size, n), np.nan) for key in ("x", "y", "u", "A", "V")}
        self._tail_t = np.full(size, np.nan)
        tx, ty = target_start(s.target)
        self._scalars = np.zeros(kstate.N_SCALARS)
        self._scalars[[kstate.S_DT, kstate.S_TX, kstate.S_TY, kstate.S_THR, kstate.S_RADIUS,
                       kstate.S_DEFAULT_SIGMA]] = (s.dt, tx, ty, s.monitors.singular_A,
                                                   s.safety_radius, self._default_sigma)
        self._safety_tables(n)
        self._flags = np.zeros(kstate.N_FLAGS, dtype=np.int64)
        flags = self._flags
        flags[kstate.F_STATIC] = s.topology == "static"
        flags[kstate.F_ESTIMATE] = s.sensor.neighbour_rate == "estimate"
        flags[kstate.F_RATE_BODY] = s.sensor.neighbour_rate == "body"
        flags[kstate.F_RAYCAST] = s.sensor.model == "raycast"
        flags[kstate.F_SAMPLES] = s.sensor.rays
        flags[kstate.F_DEPTH] = s.sensor.refine_depth
        flags[kstate.F_DENSE_MAX] = DENSE_MAX
        flags[kstate.F_BRUTE_MAX] = _BRUTE_FORCE_MAX
        # Without noise only the sightings that can be an out-neighbour are sensed in full
        # (sensing.sense_raycast): the same graph and readings, much less work.
        # The safety filter reads every sighting, so it turns lazy sensing off.
        flags[kstate.F_LAZY] = not self.sensing.noisy and not self._saf_cfg[:, 0].any()
        self._actuation_tables(n)
        self._delay_tables(n)
        self._obstacle_tables()

    def _store_gains(self, c: int, g: object) -> None:
        """Column ``c``'s paper gains into the arrays the compiled laws read (a law
        with gains of its own has none there)."""
        if isinstance(g, LeaderGains):
            self._lead[c, :5] = (g.k_r, g.alpha, g.k_phi, g.beta, g.w_limit)
        elif isinstance(g, FollowerGains):
            self._fol[c] = (g.mu, g.kappa, g.eta, g.e1_bar)
            self._fol_e2[c] = math.nan if g.e2_bar is None else g.e2_bar
            self._fol_e1[c] = g.e1_bar

    def _safety_tables(self, n: int) -> None:
        """The safety filter's settings and counters per column (_kernels/safety.py). The
        backup's W is its ``turn_rate``, else the agent's bound (scenario/rules.py has
        refused a backup without either); its view is Scenario.safety_view (0: the
        sensor's sightings)."""
        s = self.scenario
        self._saf_cfg = np.zeros((n, ksafety.N_CFG))
        for c, a in enumerate(self.agents):
            f = s.safety_for(a)
            backup = f.filter == "backup"
            w = (f.turn_rate or float(self.turn_limit[c])) if backup else 0.0
            view = s.safety_view(a) if backup else None
            self._saf_cfg[c] = (1.0 if f.enabled else 0.0, f.rate, f.margin,
                                1.0 if f.neighbour_motion == "turning" else 0.0,
                                0.5 if f.share == "half" else 1.0,
                                ksafety.K_BACKUP if backup else ksafety.K_CONE,
                                -w if f.turn == "right" else w,
                                0.0 if view is None else view)
        # the columns N_ACC + j (which neighbours each filtering agent had as constraints)
        # only when some agent filters: n x n would be 200 MB at 5,000 unfiltered agents
        seen = n if self._saf_cfg[:, 0].any() else 0
        self._saf_acc = np.zeros((n, ksafety.N_ACC + seen))
        self._saf_acc[:, ksafety.A_FIRST] = np.nan
        self._saf_acc[:, ksafety.A_ENTRY_T] = np.nan
        self._obs_at = np.full(n, -1, dtype=np.int64)

    def _actuation_tables(self, n: int) -> None:
        """Turn-rate lag and speed noise (circnav_phys.scenario.actuation). Without them the
        commands are the applied rates and the step's speeds the nominal ones: the very
        same arrays, so nothing is computed differently."""
        s = self.scenario
        lag, noise = (np.array(v, dtype=np.float64) for v in zip(
            *(actuation_of(s.actuation, a) for a in self.agents), strict=True)) if n else (
            np.zeros(0), np.zeros(0))
        self._tau = lag
        self._w_rate = np.zeros(n)
        # per column, the applied rate's integral of |u| dt (rad), of u^2 dt (rad^2/s)
        # and the time present (s): the turn-rate effort (RunResult.effort)
        self._effort = np.zeros((n, 3))
        self._u_cmd = self.u if not (lag > 0).any() else np.zeros(n)
        self._speed_sd = noise
        self._noisy = np.flatnonzero(noise > 0).astype(np.int64)
        self._v_act = self.speed if not self._noisy.size else self.speed.copy()
        # Speed noise draws from a generator of its own, spawned from the run's (which
        # draws nothing from it: the sensor's stream is the same with or without).
        self._act_rng = self.rng.spawn(1)[0] if self._noisy.size else None

    def _delay_tables(self, n: int) -> None:
        """Rings of delayed readings (circnav_phys.scenario.delays; _kernels/delays.py). Without a
        delay the laws read the fresh readings themselves (the same arrays)."""
        s = self.scenario
        d = delay_steps(s.sensor.delay, s.dt)
        comm = s.sensor.communication_delay
        c = d if comm is None else delay_steps(comm, s.dt)
        self._flags[kstate.F_DELAY] = d
        self._flags[kstate.F_COMM] = c
        self._flags[kstate.F_DELAY_FIRST] = s.sensor.delay_start == "first_reading"
        if d == 0:
            self._use_j, self._use_held, self._use_e2 = self._held_j, self._held, self._e2_bar
            self._lin = np.zeros((0, 4))
            self._lring = np.zeros((0, 0, 4))
            slots = 0
        else:
            self._use_j = np.full(n, -1, dtype=np.int64)
            self._use_held = np.full((n, 6), np.nan)
            self._use_e2 = np.full(n, np.nan)
            self._lin = np.full((n, 4), np.nan)
            self._lring = np.full((d + 1, n, 4), np.nan)
            event_times = len({e.time for e in s.events})
            slots = ring_slots(max(d, c), period_steps(s.sensor.period, s.dt), event_times)
        self._dl_step = np.full(slots, -1, dtype=np.int64)
        self._dl_j = np.full((slots, n), -1, dtype=np.int64)
        self._dl_held = np.full((slots, n, 6), np.nan)
        self._dl_e2 = np.full((slots, n), np.nan)
        self._dl_u = np.full((slots, n), np.nan)

    def _obstacle_tables(self) -> None:
        """The obstacles, packed for the kernels, with a bounding circle each."""
        self.obstacles = tuple(geometry(o) for o in self.scenario.obstacles)
        self._ob_start, self._ob_pts, self._ob_rad = pack_obstacles(self.obstacles)
        self._ob_box = np.zeros((len(self.obstacles), 3))
        for k, g in enumerate(self.obstacles):
            pts = np.asarray(g.points, dtype=np.float64)
            centre = pts.mean(axis=0)
            self._ob_box[k, :2] = centre
            self._ob_box[k, 2] = float(np.max(np.hypot(*(pts - centre).T))) + g.radius
        self.sensing.obstacles = (self._ob_start, self._ob_pts, self._ob_rad, self._ob_box)
        self._oclose = np.zeros((16 if self.obstacles else 0, 8))

    def _grow_sightings(self, size: int) -> None:
        self._s_col = np.zeros(size, dtype=np.int64)
        self._s_vals = np.zeros((size, 3))
        self._s_flags = np.zeros((size, 3), dtype=np.int64)
        self._s_nbr = np.zeros((size, 3))

    def _state(self) -> None:
        """Bundle the arrays for the compiled phases (after the agent set or a buffer
        changed: the bundle holds the arrays, not copies)."""
        self._st = kstate.new_state(*self._state_arrays())

    def _scratch(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The phases' scratch buffers (_kernels/work.py), grown to what this agent set,
        sensor and sighting buffer take (kept when large enough: a rebundle after an
        agent left allocates nothing)."""
        n = self.ids.shape[0]
        flags = self._flags
        need = (kwork.float_words(n, int(flags[kstate.F_SAMPLES]), int(flags[kstate.F_DEPTH]),
                                  self._s_col.shape[0]),
                kwork.int_words(n, self._ob_box.shape[0]),
                kwork.bool_words(n, int(flags[kstate.F_SAMPLES])))
        have = getattr(self, "_work", None)
        if have is None or any(a.shape[0] < k for a, k in zip(have, need, strict=True)):
            self._work = (np.zeros(need[0]), np.zeros(need[1], dtype=np.int64),
                          np.zeros(need[2], dtype=np.bool_))
        return self._work

    def _state_arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays of the bundle, in :data:`~._kernels.state.FIELDS` order."""
        rec = self._rec
        wk_f, wk_i, wk_b = self._scratch()
        arrays = dict(
            ids=self.ids, pos=self.pos, gamma=self.gamma, u=self.u, speed=self.speed,
            present=self.present, ranges=self.ranges, limit=self.turn_limit, law=self._law,
            role=self._role, lead=self._lead, fol=self._fol, fol_e1=self._fol_e1,
            fol_e2=self._fol_e2, e2_bar=self._e2_bar, sigma=self._sigma,
            id_order=self._id_order, id_rank=self._id_rank, out=self._out, out_id=self._out_id,
            order=self._order, root=self._root, reason=self._reason, culprit=self._culprit,
            fixed=self._fixed, held_j=self._held_j, held=self._held, prev=self._prev,
            binds=self._binds, on=self._on, events=self._events, switches=self._switch_buf,
            live=self._live, obs=self._obs, row_col=self.physics.row_col,
            vel=self.physics.velocities, flat=self.physics.positions,
            cand_start=self._cand_start, cand_cols=self._cand_cols, s_start=self._s_start,
            s_col=self._s_col, s_vals=self._s_vals, s_flags=self._s_flags, p0=self._p0,
            p1=self._p1, best=self._best, close=self._close, rec_t=rec.t, rec_x=rec.x,
            rec_y=rec.y, rec_g=rec.gamma, rec_u=rec.u, rec_out=rec.out, law_a=self._law_a,
            law_v=self._law_v, tail_t=self._tail_t, tail_x=self._tail["x"],
            tail_y=self._tail["y"], tail_u=self._tail["u"], tail_a=self._tail["A"],
            tail_v=self._tail["V"], v_act=self._v_act, u_cmd=self._u_cmd,
            w_rate=self._w_rate, tau=self._tau, use_j=self._use_j, use_held=self._use_held,
            use_e2=self._use_e2, lin=self._lin, lring=self._lring, dl_step=self._dl_step,
            dl_j=self._dl_j, dl_held=self._dl_held, dl_e2=self._dl_e2, dl_u=self._dl_u,
            ob_start=self._ob_start, ob_pts=self._ob_pts, ob_rad=self._ob_rad,
            ob_box=self._ob_box, oclose=self._oclose, saf_cfg=self._saf_cfg,
            obs_at=self._obs_at, s_nbr=self._s_nbr, saf_acc=self._saf_acc,
            effort=self._effort, wk_f=wk_f, wk_i=wk_i, wk_b=wk_b,
            scalars=self._scalars,
            flags=self._flags)
        return tuple(arrays[name] for name in kstate.FIELDS)

