"""The first run's compile in two processes (issue 23): from an empty cache,
``warm_up`` compiles its group of entry points while a second process compiles the
other group into the same cache; this process then loads the second group from the
cache, compiling none of it again, and runs bit-identically to kernels compiled
another way. Each case compiles from an empty cache (about 40 s of CPU): the
default-suite test compares with this test process's kernels; the slow one (``-m
slow``) with kernels compiled in one process from another empty cache, the control
that the test process's kernels might not be."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from circnav_phys.scenario.model import load_scenario
from circnav_phys.sim.warmup import cores
from circnav_phys.sim.world import simulate
from tests.paths import ROOT

_DEFAULT = ROOT / "circnav_phys" / "data" / "default.yaml"
_CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"
_ARRAYS = ("t", "x", "y", "gamma", "u", "out_neighbour")
_SECONDS = 2.0

_PROBE = textwrap.dedent("""
    import json, sys
    import numpy as np
    from circnav_phys.scenario.model import load_scenario
    from circnav_phys.sim import warmup
    from circnav_phys.sim.world import simulate

    scenario = load_scenario(sys.argv[1])
    processes = int(sys.argv[3])
    parts = warmup.features(scenario)
    plan = warmup._plan(parts)
    groups = warmup.split([name for name, _, _ in plan], processes)
    before = warmup.uncached(scenario)
    report = warmup.warm_up(scenario, processes=processes)
    counts = {name: [kernel.stats.cache_hits.get(sig, 0), kernel.stats.cache_misses.get(sig, 0)]
              for name, kernel, sig in plan}
    start = warmup._counts()
    result = simulate(scenario.with_(duration=float(sys.argv[4])))
    run = [a - b for a, b in zip(warmup._counts(), start)]
    np.savez(sys.argv[2], **{k: getattr(result, k) for k in sys.argv[5].split(",")})
    print(json.dumps({"groups": groups, "before": before, "after": warmup.uncached(scenario),
                      "report": report, "counts": counts, "run": run,
                      "events": len(result.monitors), "status": result.status}))
""")


def _fresh(scenario: Path, cache: Path, out: Path, processes: int) -> dict:  # type: ignore[type-arg]
    """Warm up for ``scenario`` in a fresh process with an empty cache, then run it."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-c", _PROBE, str(scenario), str(out),
                           str(processes), str(_SECONDS), ",".join(_ARRAYS)],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    got: dict = json.loads(done.stdout.splitlines()[-1])  # type: ignore[type-arg]
    return got


def _same(a: Path, b: dict) -> list[str]:  # type: ignore[type-arg]
    """The arrays that differ in any bit (NaN where the other has NaN is the same)."""
    with np.load(a) as z:
        return [k for k in _ARRAYS
                if not np.array_equal(z[k], b[k], equal_nan=z[k].dtype.kind == "f")]


def _parallel(tmp_path: Path, scenario: Path) -> tuple[dict, Path]:  # type: ignore[type-arg]
    got = _fresh(scenario, tmp_path / "cache", tmp_path / "parallel.npz", 2)
    mine, theirs = got["groups"]
    assert mine and theirs and not set(mine) & set(theirs)
    assert got["before"] and got["after"] == []
    assert got["report"]["processes"] == 2 and "errors" not in got["report"]
    for name in mine:  # compiled here, once
        assert got["counts"][name] == [0, 1], name
    for name in theirs:  # compiled by the other process: loaded here, not compiled
        assert got["counts"][name] == [1, 0], name
    assert got["run"] == [0, 0]  # the run after the warm-up compiles and loads nothing
    assert got["status"] == "completed"
    return got, tmp_path / "parallel.npz"


@pytest.mark.skipif(cores() < 2, reason="the warm-up compiles in one process on one core")
def test_the_second_process_fills_the_cache_and_this_one_loads_it_unchanged(tmp_path):
    got, arrays = _parallel(tmp_path, _DEFAULT)
    here = simulate(load_scenario(_DEFAULT).with_(duration=_SECONDS))
    assert got["events"] == len(here.monitors)
    assert _same(arrays, {k: getattr(here, k) for k in _ARRAYS}) == []
    # the control: the comparison sees a run that differs
    other = simulate(load_scenario(_DEFAULT).with_(duration=_SECONDS, dt=0.002))
    assert _same(arrays, {k: getattr(other, k) for k in _ARRAYS}) != []


@pytest.mark.slow
@pytest.mark.skipif(cores() < 2, reason="the warm-up compiles in one process on one core")
@pytest.mark.parametrize("scenario", [_DEFAULT, _CASE1], ids=["default", "case1_raycast"])
def test_kernels_compiled_in_two_processes_run_as_those_compiled_in_one(tmp_path, scenario):
    _, arrays = _parallel(tmp_path, scenario)
    one = _fresh(scenario, tmp_path / "cache1", tmp_path / "one.npz", 1)
    assert one["report"]["processes"] == 1 and one["run"] == [0, 0]
    with np.load(tmp_path / "one.npz") as z:
        assert _same(arrays, {k: z[k] for k in _ARRAYS}) == []
