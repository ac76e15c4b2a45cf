"""Many runs stepped together: :func:`simulate_batch`, what a sweep's worker does with a
batch of samples (issue 23).

Each run keeps its own :class:`~circnav_phys.sim.world.World` (its own pymunk space, random
generators, logs), so no run can touch another, and each does exactly what it does alone
(:func:`~circnav_phys.sim.world.simulate`). What is shared is the call, in one of two ways.

*Stepped whole* (most runs: :func:`compiled_reason` says which not): a step of every such
run is one compiled call (``kbatch.step_all``): World.step's stages in its order, its
Python stages done on numbers the batch keeps in the state's slots (the clock, the
sampling clock, the recorder's plan, the contact log's empty step: ``_Batch.push`` writes
them from the world, ``_Batch.pull`` back), and pymunk's step made by the C functions its
wrappers call (sim/_kernels/chipmunk.py). The call leaves a run at the first stage after
which World.step would do something in Python (a monitor event, a graph switch, a
contact, a buffer to grow, a non-finite value), and the world's own stages finish that
step (:func:`_finish`).

*Staged* (the others: noise, events, obstacles, solid contacts, ...): the compiled phases
(sense, commit, guide, actuate, physics and after_physics) are called once for all of
them, and the Python between them is the world's own stages (``World._sense_begin``,
``_sensed``, ``_committed``, ``prepare_guide``, ``_guided``, ``_draw_speeds``,
``_plan_end``, ``_end_step``: what ``World.step`` calls, in its order).

A run leaves the batch when it ends: its duration, a first contact with
``stop_on_contact``, divergence. Every run's result is bit for bit its result alone
(tests/sim/test_batch_world.py, tests/sweep/test_batch_rows.py). Runs whose step needs
Python inside the compiled order (a law evaluated in Python: a user's) are stepped one by
one (``World.step``). A batch is of one numba type of compiled state and one sensor
model (one sensing kernel): runs of several are batched by kind, one batch after the
other.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numba
import numpy as np

from ..scenario.model import Scenario
from ._kernels import batch as kbatch
from ._kernels import chipmunk as kchipmunk
from ._kernels import state as kstate
from ._kernels import step as kstep
from .records import RunResult, _Stop
from .sensor import DENSE_MAX
from .world import World

__all__ = ["compiled_reason", "solo_reason", "simulate_batch"]


def solo_reason(world: World) -> str | None:
    """Why ``world`` is stepped on its own rather than in the batch (None: batched)."""
    if world._python:
        return "a law evaluated in Python"
    return None


#: Steps of each world stepped whole per compiled call (the runs are independent: each
#: goes on alone until it needs Python; Ctrl-C is seen between calls, ~0.1 s apart).
STEPS_PER_CALL = 500


def compiled_reason(world: World) -> str | None:
    """Why a batched ``world``'s step is not one compiled call (kbatch.step_all), its
    stages called from Python between the batch's compiled phases (None: it is)."""
    reasons = (
        (world.physics.solid, "solid contacts (the servo is computed in Python)"),
        (world.sensing.noisy, "sensor noise"),
        (bool(world._noisy.size), "speed noise"),
        (world._moving, "a moving target"),
        (bool(world._pending), "events"),
        (bool(world.obstacles), "obstacles"),
        (world.ids.size > DENSE_MAX, f"more than {DENSE_MAX} agents"),
        (not world._rec.summary and world._rec.filter_before is not None,
         "a filter's counts recorded in every frame"),
    )
    return next((why for bad, why in reasons if bad), None)


class _Batch:
    """The worlds still running, and the compiled list of their state bundles."""

    def __init__(self, worlds: Sequence[World]) -> None:
        self.worlds = list(worlds)
        self.type = numba.typeof(self.worlds[0]._st)
        self.states = kbatch.new_batch(self.worlds[0]._st)
        self.bundled = [self.worlds[0]._st]
        for w in self.worlds[1:]:
            kbatch.add(self.states, w._st)
            self.bundled.append(w._st)
        # each space stepped in the batch's compiled call (a solid world's servo: Python)
        self.c_step = np.array([not w.physics.solid for w in self.worlds], dtype=np.int64)
        self.handles = np.stack([
            w.physics.c_handles() if c else np.zeros(kchipmunk.HANDLES, dtype=np.uint64)
            for w, c in zip(self.worlds, self.c_step, strict=True)])
        self.touched = np.zeros(len(self.worlds), dtype=np.int64)  # pymunk's begins
        for i, w in enumerate(self.worlds):
            w.physics.touched = self.touched[i:i + 1]
        # the worlds stepped whole by kbatch.step_all, their numbers in its slots
        self.compiled = [compiled_reason(w) is None for w in self.worlds]
        self.in_slots = [False] * len(self.worlds)
        for i, c in enumerate(self.compiled):
            if c:
                self.push(i)

    def sync(self, i: int) -> bool:
        """After world ``i``'s Python stages: its bundle into the list if it was rebuilt.
        False if the new bundle is of another type (the world then leaves the batch)."""
        st = self.worlds[i]._st
        if st is self.bundled[i]:
            return True
        if numba.typeof(st) != self.type:
            return False
        kbatch.put(self.states, i, st)
        self.bundled[i] = st
        return True

    def push(self, i: int) -> None:
        """World ``i``'s Python numbers into the slots step_all keeps them in: its clock,
        sampling clock, recorder counters and contact log's smallest distance."""
        w = self.worlds[i]
        f, sc, rec, log = w._flags, w._scalars, w._rec, w.contacts
        f[kstate.F_K], sc[kstate.S_CLOCK] = w.k, w.t
        f[kstate.F_SENSED_K], sc[kstate.S_NEXT_SENSE] = w._sensed_k, w._next_sense
        sc[kstate.S_PERIOD] = w.scenario.sensor.period
        f[kstate.F_N_STEPS] = w.scenario.n_steps
        f[kstate.F_TAIL_STRIDE] = w._tail_stride
        f[kstate.F_REC_N], f[kstate.F_REC_LAST_K] = rec.n, rec._last_k
        f[kstate.F_REC_FILLED], f[kstate.F_REC_EVERY] = rec._u_filled, rec.every
        f[kstate.F_SUMMARY] = rec.summary
        f[kstate.F_OPEN] = bool(log._open or log._open_ob)
        sc[kstate.S_MIN_D], sc[kstate.S_MIN_T] = log.min_distance, log.min_distance_time
        self.in_slots[i] = True

    def pull(self, i: int) -> None:
        """World ``i``'s numbers back from the slots (before its Python runs, and when it
        leaves the batch); nothing if they are the world's own already."""
        if not self.in_slots[i]:
            return
        w = self.worlds[i]
        f, sc, rec, log = w._flags, w._scalars, w._rec, w.contacts
        w.k, w.t = int(f[kstate.F_K]), float(sc[kstate.S_CLOCK])
        w._sensed_k, w._next_sense = int(f[kstate.F_SENSED_K]), float(sc[kstate.S_NEXT_SENSE])
        rec.n, rec._last_k = int(f[kstate.F_REC_N]), int(f[kstate.F_REC_LAST_K])
        rec._u_filled = bool(f[kstate.F_REC_FILLED])
        log.min_distance, log.min_distance_time = float(sc[kstate.S_MIN_D]), float(
            sc[kstate.S_MIN_T])
        self.in_slots[i] = False


def simulate_batch(scenarios: Sequence[Scenario], stop_on_contact: bool = False
                   ) -> list[RunResult]:
    """Run every scenario to its end, stepped together; the results in their order.

    The same results as ``[simulate(s, stop_on_contact=stop_on_contact) for s in
    scenarios]`` (bit for bit), except ``wall_time``: each run's is the batch's wall time
    shared equally over its runs. Ctrl-C ends every run still going (``aborted``).
    """
    start = time.perf_counter()
    worlds = [World(s) for s in scenarios]
    if not worlds:
        return []
    running = []
    for w in worlds:
        try:
            w.start()
            running.append(w)
        except _Stop as stop:
            w.status, w.reason = stop.status, stop.reason
    solo = [w for w in running if solo_reason(w) is not None]
    groups: dict[object, list[World]] = {}
    for w in running:  # one batch senses with one model
        if solo_reason(w) is None:
            groups.setdefault((numba.typeof(w._st), w._raycast), []).append(w)
    try:
        for group in groups.values():  # each group a batch of its own, one after the other
            solo += _run_batch(_Batch(group), stop_on_contact) if len(group) > 1 else group
        for w in solo:
            _run_alone(w, stop_on_contact)
    except KeyboardInterrupt:
        for w in running:
            if w.status == "completed" and w.k < w.scenario.n_steps:
                w.status, w.reason = "aborted", f"interrupted at t = {w.t:.6g} s"
    share = (time.perf_counter() - start) / len(worlds)
    results = []
    for w in worlds:
        w._record()  # the final state; its u repeats the last applied command
        results.append(w.result(share, final=True))
    return results


def _run_alone(world: World, stop_on_contact: bool) -> None:
    """The rest of one run, stepped on its own (simulate's loop, from ``world.k``; a
    step the batch began, with its sensing done, is finished by ``world.step``)."""
    try:
        for _ in range(world.k, world.scenario.n_steps):
            world.step()
            if stop_on_contact and world.contacts.count:
                raise _Stop("aborted", f"stopped at the first contact, t = {world.t:.6g} s")
    except _Stop as stop:
        world.status, world.reason = stop.status, stop.reason


def _sense_alone(w: World) -> None:
    """The rest of a sample's sensing, for a world leaving the batch in it."""
    sense = kstep.sense_raycast_phase if w._raycast else kstep.sense_ideal_phase
    w._committed(*kstep.commit(w._st, w._sensed(sense(w._st))))


def _run_batch(batch: _Batch, stop_on_contact: bool) -> list[World]:
    """Step the batch's worlds together until each has ended. Returns the worlds whose
    bundle changed type (not seen: every array keeps its kind), to be finished alone."""
    worlds = batch.worlds
    raycast = worlds[0]._raycast
    steps = [w.scenario.n_steps for w in worlds]
    leave: list[World] = []
    n = len(worlds)
    whole = [i for i in range(n) if batch.compiled[i]]
    staged = [i for i in range(n) if not batch.compiled[i]]
    out = _Out(n)
    try:
        while whole or staged:
            gone: set[int] = set()
            if whole:
                _step_whole(batch, whole, raycast, steps, stop_on_contact, out, gone, leave)
            if staged:
                _step_staged(batch, staged, raycast, steps, stop_on_contact, out, gone, leave)
            if gone:
                whole = [i for i in whole if i not in gone]
                staged = [i for i in staged if i not in gone]
    finally:
        for i in range(n):
            batch.pull(i)
    return leave


class _Out:
    """The compiled calls' outputs, one row per world of a call."""

    def __init__(self, n: int) -> None:
        self.n_s = np.zeros(n, dtype=np.int64)
        self.trio = np.zeros((n, 3), dtype=np.int64)
        self.pair = np.zeros((n, 2), dtype=np.int64)
        self.value = np.zeros(n)
        self.rows = np.zeros(n, dtype=np.int64)
        self.fills = np.zeros(n, dtype=np.int64)
        self.c_step = np.zeros(n, dtype=np.int64)
        self.stage = np.zeros(n, dtype=np.int64)
        self.due: list[bool] = [False] * n


def _end(w: World, stop: _Stop) -> None:
    w.status, w.reason = stop.status, stop.reason


def _check_contact(w: World, stop_on_contact: bool) -> None:
    if stop_on_contact and w.contacts.count:
        raise _Stop("aborted", f"stopped at the first contact, t = {w.t:.6g} s")


def _step_whole(batch: _Batch, whole: list[int], raycast: bool, steps: list[int],
                stop_on_contact: bool, out: _Out, gone: set[int], leave: list[World]) -> None:
    """Up to STEPS_PER_CALL steps of each world stepped whole: one compiled call; Python
    only for a world it left mid-step (its step finished by the world's own stages,
    :func:`_finish`), which the next call takes on from there."""
    idx = np.array(whole, dtype=np.int64)
    kbatch.step_all(batch.states, idx, raycast, batch.handles, batch.touched,
                    STEPS_PER_CALL, out.stage, out.trio, out.value)
    for m in np.flatnonzero(out.stage[:idx.size] != kbatch.DONE).tolist():
        i = whole[m]
        code = int(out.stage[m])
        batch.pull(i)
        if code == kbatch.END:
            gone.add(i)
            continue
        w = batch.worlds[i]
        try:
            _finish(w, code, int(out.trio[m, 0]), int(out.trio[m, 1]), int(out.trio[m, 2]),
                    float(out.value[m]))
            _check_contact(w, stop_on_contact)
        except _Stop as stop:
            _end(w, stop)
            gone.add(i)
            continue
        batch.touched[i] = 0
        if w.k >= steps[i]:
            gone.add(i)
        elif not batch.sync(i):
            gone.add(i)
            leave.append(w)
        else:
            batch.push(i)


def _finish(w: World, stage: int, a: int, b: int, c: int, value: float) -> None:
    """The rest of a step step_all left at ``stage`` (with its outputs ``a, b, c,
    value``), by the world's own stages, as World.step does them."""
    if stage == kbatch.SENSED:
        w._committed(*kstep.commit(w._st, w._sensed(a)))
    elif stage == kbatch.COMMITTED:
        w._committed(a, b, c)
    if stage in (kbatch.SENSED, kbatch.COMMITTED):
        w._guide()  # prepare_guide again changes nothing
    elif stage == kbatch.GUIDED:
        w._guided(a, b, value)
        w._draw_speeds()
        kstep.actuate_phase(w._st)
    if stage == kbatch.AFTER:  # the recorder's plan is done (no event is due)
        w._end_step(a, b, False)
        return
    w.physics.drive(w.dt)
    w.physics.step(w.dt)
    row, fill, event_due = w._plan_end()
    w._end_step(*kstep.after_physics(w._st, row, fill), event_due)


def _step_staged(batch: _Batch, active: list[int], raycast: bool, steps: list[int],
                 stop_on_contact: bool, out: _Out, gone: set[int], leave: list[World]
                 ) -> None:
    """One step of the other worlds: each compiled phase once for them all, each world's
    Python stages between."""
    worlds = batch.worlds
    sense = kbatch.sense_raycast if raycast else kbatch.sense_ideal
    n_s, trio, pair, value = out.n_s, out.trio, out.pair, out.value
    rows, fills, c_step, due = out.rows, out.fills, out.c_step, out.due
    # sense -> graph, for the worlds at a sample
    sensing: list[int] = []
    for i in active:
        w = worlds[i]
        if w.k != w._sensed_k and w.t + 1e-12 >= w._next_sense:  # World._sense_due
            w._sense_begin()
            if not batch.sync(i):
                _sense_alone(w)
                gone.add(i)
                leave.append(w)
                continue
            sensing.append(i)
    if sensing:
        sense(batch.states, np.array(sensing, dtype=np.int64), n_s)
        committing: list[int] = []
        for m, i in enumerate(sensing):
            w = worlds[i]
            count = w._sensed(int(n_s[m]))
            if batch.sync(i):
                n_s[len(committing)] = count  # never ahead of m: read before written
                committing.append(i)
            else:
                w._committed(*kstep.commit(w._st, count))
                gone.add(i)
                leave.append(w)
        kbatch.commit_all(batch.states, np.array(committing, dtype=np.int64), n_s, trio)
        for m, i in enumerate(committing):
            worlds[i]._committed(int(trio[m, 0]), int(trio[m, 1]), int(trio[m, 2]))
    # guide -> actuate
    going = [i for i in active if i not in gone]
    for i in going:
        worlds[i].prepare_guide()
    idx = np.array(going, dtype=np.int64)
    kbatch.guide_all(batch.states, idx, pair, value)
    moving: list[int] = []
    for m, i in enumerate(going):
        try:
            worlds[i]._guided(int(pair[m, 0]), int(pair[m, 1]), float(value[m]))
        except _Stop as stop:
            _end(worlds[i], stop)
            gone.add(i)
            continue
        worlds[i]._draw_speeds()
        moving.append(i)
    idx = np.array(moving, dtype=np.int64)
    kbatch.actuate_all(batch.states, idx)
    # physics, each world's own space (in the compiled call); then the step's end
    for m, i in enumerate(moving):
        w = worlds[i]
        if not batch.c_step[i]:
            w.physics.drive(w.dt)
            w.physics.step(w.dt)
        rows[m], fill, due[m] = w._plan_end()  # reads nothing the physics changes
        fills[m] = fill
        c_step[m] = batch.c_step[i]
    kbatch.physics_all(batch.states, idx, batch.handles, c_step, rows, fills, pair)
    for m, i in enumerate(moving):
        w = worlds[i]
        try:
            w._end_step(int(pair[m, 0]), int(pair[m, 1]), due[m])
            _check_contact(w, stop_on_contact)
        except _Stop as stop:
            _end(w, stop)
            gone.add(i)
            continue
        if w.k >= steps[i]:
            gone.add(i)
        elif not batch.sync(i):
            gone.add(i)
            leave.append(w)
