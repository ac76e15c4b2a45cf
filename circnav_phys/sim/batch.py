"""Many runs stepped together: :func:`simulate_batch`, what a sweep's worker does with a
batch of samples (issue 23).

Each run keeps its own :class:`~circnav_phys.sim.world.World` (its own pymunk space, random
generators, logs), so no run can touch another, and each does exactly what it does alone
(:func:`~circnav_phys.sim.world.simulate`). What is shared is the call: at every step the
compiled phases (sense, commit, guide, actuate, after_physics) are called once for all the
runs still going (sim/_kernels/batch.py), in place of one call from Python per run and
phase, and the Python between them is the world's own stages (``World._sense_begin``,
``_sensed``, ``_committed``, ``prepare_guide``, ``_guided``, ``_draw_speeds``,
``_plan_end``, ``_end_step``: what ``World.step`` calls, in its order). A run leaves the
batch when it ends: its duration, a first contact with ``stop_on_contact``, divergence.

Every run's result is bit for bit its result alone (tests/sweep/test_batch.py). Runs
whose step needs Python inside the compiled order (a law evaluated in Python: a user's)
are stepped one by one (``World.step``). A batch is of one numba type of compiled state
and one sensor model (one sensing kernel): runs of several are batched by kind, one
batch after the other.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numba
import numpy as np

from ..scenario.model import Scenario
from ._kernels import batch as kbatch
from ._kernels import step as kstep
from .records import RunResult, _Stop
from .world import World

__all__ = ["solo_reason", "simulate_batch"]


def solo_reason(world: World) -> str | None:
    """Why ``world`` is stepped on its own rather than in the batch (None: batched)."""
    if world._python:
        return "a law evaluated in Python"
    return None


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
    sense = kbatch.sense_raycast if raycast else kbatch.sense_ideal
    steps = [w.scenario.n_steps for w in worlds]
    leave: list[World] = []
    active = list(range(len(worlds)))
    n = len(worlds)
    n_s = np.zeros(n, dtype=np.int64)
    trio = np.zeros((n, 3), dtype=np.int64)
    pair = np.zeros((n, 2), dtype=np.int64)
    value = np.zeros(n)
    rows = np.zeros(n, dtype=np.int64)
    fills = np.zeros(n, dtype=np.int64)
    due: list[bool] = [False] * n

    def end(i: int, stop: _Stop) -> None:
        worlds[i].status, worlds[i].reason = stop.status, stop.reason

    while active:
        gone: set[int] = set()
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
                end(i, stop)
                gone.add(i)
                continue
            worlds[i]._draw_speeds()
            moving.append(i)
        idx = np.array(moving, dtype=np.int64)
        kbatch.actuate_all(batch.states, idx)
        # physics, each world's own space; then the step's end
        for m, i in enumerate(moving):
            w = worlds[i]
            w.physics.drive(w.dt)
            w.physics.step(w.dt)
            rows[m], fill, due[m] = w._plan_end()
            fills[m] = fill
        kbatch.after_physics_all(batch.states, idx, rows, fills, pair)
        for m, i in enumerate(moving):
            w = worlds[i]
            try:
                w._end_step(int(pair[m, 0]), int(pair[m, 1]), due[m])
                if stop_on_contact and w.contacts.count:
                    raise _Stop("aborted", f"stopped at the first contact, t = {w.t:.6g} s")
            except _Stop as stop:
                end(i, stop)
                gone.add(i)
                continue
            if w.k >= steps[i]:
                gone.add(i)
            elif not batch.sync(i):
                gone.add(i)
                leave.append(w)
        if gone:
            active = [i for i in active if i not in gone]
    return leave
