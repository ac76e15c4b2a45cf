"""The compiled step takes its temporary arrays from the world's scratch (_kernels/work.py):
a step allocates nothing once the run is under way, alone or batched, with or without the
safety filter, and the sizes sim/arrays.py gives the buffers are enough for the phases.
Counted by numba's own allocation statistics (NUMBA_NRT_STATS, in a fresh process: they
must be switched on before numba starts), not timed."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim._kernels import state as kstate
from circnav_phys.sim._kernels import step as kstep
from circnav_phys.sim.world import World
from tests.paths import ROOT

_CHILD = """
import json, sys
import yaml
from numba.core.runtime import rtsys
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.batch import compiled_reason, simulate_batch
from circnav_phys.sim.world import World, simulate
with open(sys.argv[1]) as fh:
    base = {**yaml.safe_load(fh), **json.loads(sys.argv[2])}
def run(duration, batched):
    s = scenario_from_mapping({**base, "duration": duration})
    simulate_batch([s, s]) if batched else simulate(s)
def count(duration, batched):
    before = rtsys.get_allocation_stats().alloc
    run(duration, batched)
    return rtsys.get_allocation_stats().alloc - before
got = {}
for batched in (False, True):
    run(0.02, batched)  # the kernels loaded (and numba's runtime started)
    got[str(batched)] = [count(d, batched) for d in (0.1, 0.3)]
got["staged"] = compiled_reason(World(scenario_from_mapping(base)))
print(json.dumps(got))
"""


def _allocations(scenario: str, changes: dict) -> dict[str, object]:
    env = {**os.environ, "NUMBA_NRT_STATS": "1"}
    out = subprocess.run([sys.executable, "-c", _CHILD, str(ROOT / scenario),
                          json.dumps(changes)], capture_output=True, text=True, env=env,
                         cwd=ROOT, check=True).stdout
    return json.loads(out.splitlines()[-1])


@pytest.mark.parametrize(("scenario", "changes"), [
    ("scenarios/paper/case1_admissible.yaml", {}),
    ("scenarios/paper/case1_admissible.yaml", {"safety": {"filter": "cbf"}}),
    ("scenarios/paper/case1_admissible.yaml", {"sensor": {"model": "ideal", "range": 15.0}}),
    ("scenarios/paper/case1_admissible.yaml",
     {"sensor": {"model": "raycast", "range": 15.0, "alpha_noise": 0.01}}),
    ("scenarios/paper/case1_admissible.yaml",
     {"sensor": {"model": "raycast", "range": 15.0, "delay": 0.005}}),
], ids=["static", "filtered", "ideal", "noise", "delay"])
def test_a_step_allocates_nothing(scenario, changes):
    """200 more steps (0.1 s -> 0.3 s at dt = 1 ms) cost no more allocations: none per
    step. A run's own set-up allocates (the control: its count is not zero), so the
    statistics are on and counting. A batch whose step is staged (sim/batch.py's
    compiled_reason: noise, a filter's counts in every frame, ...) calls its phases from
    Python, and every array passed in from Python is wrapped by numba (an allocation of
    its own, of the call, not of the step): there only the run alone is counted. (A graph
    whose edges change rebuilds its order in arrays of its own, graph.build_graph, once
    per change, not per step; these runs keep their graph.)"""
    got = _allocations(scenario, changes)
    for batched in ("False", "True") if got["staged"] is None else ("False",):
        short, long = got[batched]
        assert short > 0, batched
        assert long == short, (batched, short, long)
    assert (got["staged"] is None) == (not changes or "filter" not in str(changes)
                                       and "noise" not in str(changes))


PATTERNS = ((np.nan, 0, True), (1e300, -7, False))


def _same(a, b) -> bool:
    return all(x == y or x != x and y != y for x, y in zip(a, b, strict=True)) \
        if isinstance(a, tuple) else a == b


def _checked(phase, worlds, calls):
    """``phase`` as the world calls it, but run twice from the same state, the scratch
    filled with each of :data:`PATTERNS` first; both calls must return the same and leave
    every array of the bundle (the scratch aside) the same, bit for bit. Every fifth
    call (copying the bundle costs more than the step); the others pass through."""

    def call(st, *args):
        calls.append(phase)
        if len(calls) % 5:
            return phase(st, *args)
        world = worlds[0]
        assert world._st is st
        arrays = [a for name, a in zip(kstate.FIELDS, world._state_arrays(), strict=True)
                  if not name.startswith("wk_")]
        before = [a.copy() for a in arrays]
        got = []
        for fill in PATTERNS:
            for a, b in zip(arrays, before, strict=True):
                a[...] = b
            for buf, value in zip(world._work, fill, strict=True):
                buf[:] = value
            got.append((phase(st, *args), [a.copy() for a in arrays]))
        (r_a, a), (r_b, b) = got
        assert _same(r_a, r_b), (phase, r_a, r_b)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        return r_b

    return call


@pytest.mark.parametrize(("scenario", "changes"), [
    ("case1_admissible", {}), ("case2_switching", {}),
    ("case1_admissible", {"safety": {"filter": "cbf"}}),
    ("case1_admissible", {"sensor": {"model": "raycast", "range": 15.0, "delay": 0.01}}),
    ("case1_admissible", {"sensor": {"model": "ideal", "range": 15.0}}),
    ("case3_entry", {}),
], ids=["static", "switching", "filtered", "delay", "ideal", "entry"])
def test_no_phase_reads_scratch_it_did_not_write(scenario, changes, monkeypatch):
    """Each phase that takes scratch (sensing, the graph's commit, the laws), called as
    the world calls it but twice, from the same state, the scratch full of a different
    garbage pattern each time, returns the same and leaves every array of the world the
    same, bit for bit: it reads only what it wrote. Over 1.1 s of each run (case 3's
    agent enters at 1 s, its column absent before)."""
    with open(ROOT / f"scenarios/paper/{scenario}.yaml", encoding="utf-8") as fh:
        world = World(scenario_from_mapping({**yaml.safe_load(fh), **changes,
                                             "duration": 1.1}))
    calls: list = []
    for name in ("sense_raycast_phase", "sense_ideal_phase", "commit", "guide_phase"):
        monkeypatch.setattr(kstep, name, _checked(getattr(kstep, name), [world], calls))
    world.start()
    for _ in range(1100):
        world.step()
    assert len(calls) >= 3 * 1100  # every step sensed, committed and guided
