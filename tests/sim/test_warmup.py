"""The first run's compile (issue 23): a run compiles only the kernels its scenario needs,
the warm-up compiles exactly those, and a call with a constant argument compiles no
extra copy of its callee. (How long compiling takes is measured by
tools/bench_compile.py, not here.)"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numba
from numba.core import types

from circnav_phys.sim._kernels import _Kernel
from circnav_phys.sim.warmup import ENTRY_POINTS, expected_seconds, features
from tests.paths import ROOT

_OPTIONS = {"nopython": True, "error_model": "numpy", "nogil": True}


def _add(x, k):  # type: ignore[no-untyped-def]
    return x + k


def _calls_with_constants(inner):  # type: ignore[no-untyped-def]
    def outer(x):  # type: ignore[no-untyped-def]
        return inner(x, 0) + inner(x, 1)
    return outer


def _literal_signatures(dispatcher) -> list[tuple]:  # type: ignore[no-untyped-def,type-arg]
    return [sig for sig in dispatcher.signatures
            if any(isinstance(a, types.Literal) for a in sig)]


def test_a_constant_argument_compiles_the_callee_once_for_its_type():
    """Called with the constants 0 and 1 from a kernel, a kernel compiles once, for
    int64; numba's own dispatcher (the control) compiles a copy per constant."""
    inner = _Kernel(_add, targetoptions=_OPTIONS)
    outer = _Kernel(_calls_with_constants(inner), targetoptions=_OPTIONS)
    assert outer(2.5) == 6.0
    assert inner.signatures == [(types.float64, types.int64)]
    plain = numba.njit(_add)
    plain_outer = numba.njit(_calls_with_constants(plain))
    assert plain_outer(2.5) == 6.0
    assert len(_literal_signatures(plain)) == 2  # the control: Literal[int](0) and (1)


def test_a_scenario_needs_its_sensor_models_kernels_and_its_obstacles_and_delays():
    from circnav_phys.scenario.model import load_scenario

    default = load_scenario(ROOT / "circnav_phys" / "data" / "default.yaml")
    case1 = load_scenario(ROOT / "scenarios" / "paper" / "case1_admissible.yaml")
    assert features(default) == ("common", "ideal")
    assert features(case1) == ("common", "raycast")
    assert features(default.with_(obstacles=[{"shape": "circle", "centre": [90.0, 0.0],
                                              "radius": 1.0}])) == (
        "common", "ideal", "obstacles")
    assert features(default.with_(sensor={"model": "ideal", "delay": 0.002})) == (
        "common", "ideal", "delays")
    assert features(None) == tuple(ENTRY_POINTS)
    assert expected_seconds(default) < expected_seconds(case1) < expected_seconds(None)


_PROBE = textwrap.dedent("""
    import json, sys
    from circnav_phys.scenario.model import load_scenario
    from circnav_phys.sim import warmup
    from circnav_phys.sim._kernels import step
    from circnav_phys.sim.world import simulate

    def loaded():
        return {name: len(getattr(step, name).overloads) for part in warmup.ENTRY_POINTS
                for name in warmup.ENTRY_POINTS[part]}

    out = {}
    scenarios = [load_scenario(path).with_(**changes)
                 for path, changes in json.loads(sys.argv[1])]
    warmup.warm_up(scenarios[0])
    out["after_warm_up"] = loaded()
    before = warmup._counts()
    simulate(scenarios[0].with_(duration=0.05))
    out["run_same"] = [a - b for a, b in zip(warmup._counts(), before)]
    for s in scenarios[1:]:
        before = warmup._counts()
        simulate(s.with_(duration=0.05))
        out.setdefault("run_other", []).append(
            [a - b for a, b in zip(warmup._counts(), before)])
    print(json.dumps(out))
""")


_DEFAULT = str(ROOT / "circnav_phys" / "data" / "default.yaml")
_CASE1 = str(ROOT / "scenarios" / "paper" / "case1_admissible.yaml")


def _probe(*runs: tuple[str, dict]) -> dict:  # type: ignore[type-arg]
    """Warm up for the first scenario (a file and changes to it), run it, then the
    others, in a fresh process; what the warm-up loaded and each run added."""
    done = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(runs)],
                          capture_output=True, text=True, cwd=ROOT, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def test_the_warm_up_loads_what_the_run_needs_and_nothing_else():
    """In a fresh process: after warm_up(default) (ideal sensing), the ray-cast, obstacle
    and delay entry points are not loaded, and running the default scenario compiles or
    loads no further kernel; running a ray-cast scenario then does load one (the
    control: the count sees a kernel the warm-up left out)."""
    got = _probe((_DEFAULT, {}), (_CASE1, {}))
    loaded = got["after_warm_up"]
    for name in ENTRY_POINTS["common"] + ENTRY_POINTS["ideal"]:
        assert loaded[name] == 1, name
    for part in ("raycast", "obstacles", "delays"):
        for name in ENTRY_POINTS[part]:
            assert loaded[name] == 0, name
    assert got["run_same"] == [0, 0]
    (compiled, from_cache), = got["run_other"]
    assert compiled + from_cache >= 1


def test_the_warm_up_of_a_scenario_with_obstacles_and_delays_covers_its_run():
    """The same for ray-cast sensing with an obstacle and delayed readings:
    the run after its warm-up compiles and loads nothing more."""
    pillar = {"shape": "circle", "centre": [0.0, 60.0], "radius": 1.0}
    got = _probe((_CASE1, {"obstacles": [pillar], "sensor": {
        "model": "raycast", "range": 15.0, "delay": 0.002}}))
    assert all(n == 1 for n in got["after_warm_up"].values() if n) and got[
        "after_warm_up"]["swept_obstacles_phase"] == got["after_warm_up"]["pre_guide"] == 1
    assert got["after_warm_up"]["sense_ideal_phase"] == 0
    assert got["run_same"] == [0, 0]


def test_the_expected_time_counts_only_the_parts_not_cached_yet(tmp_path, monkeypatch):
    """With the common phases and ideal sensing in the cache (their index entries, for
    the signatures a run calls them with and these sources), a ray-cast run is expected
    to compile the ray-cast part alone; with an empty cache, all of its parts; an entry
    written by other sources does not count."""
    from numba.core import config
    from numba.core.registry import CPUDispatcher

    from circnav_phys.scenario.model import load_scenario
    from circnav_phys.sim import _kernels, warmup

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    for module in warmup._MODULES:  # every kernel's cache in tmp_path
        for kernel in vars(module).values():
            if isinstance(kernel, CPUDispatcher):
                monkeypatch.setattr(kernel, "_cache", _kernels._Cache(kernel.py_func))
    case1 = load_scenario(_CASE1)
    path = warmup._cache_path()
    assert path is not None and str(path).startswith(str(tmp_path))
    assert warmup.uncached(case1) == ("common", "raycast")
    assert warmup.cache_directory(case1) == (path, False)
    path.mkdir(parents=True, exist_ok=True)

    def index(kernel, sig, stamp=None):  # type: ignore[no-untyped-def]
        cache = kernel._cache
        files = cache._cache_file if stamp is None else _kernels._LockedIndex(
            cache_path=cache.cache_path, filename_base=cache._impl.filename_base,
            source_stamp=stamp)
        files._save_index({cache._index_key(sig, kernel.targetctx.codegen()): "k.1.nbc"})

    plan = warmup._plan(("common", "ideal"))
    for _, kernel, sig in plan:
        index(kernel, sig)
    assert warmup.uncached(case1) == ("raycast",)
    assert warmup.expected_seconds(parts=("raycast",)) < expected_seconds(case1)
    assert warmup.cache_directory(load_scenario(_DEFAULT)) == (path, True)
    _, kernel, sig = plan[-1]
    index(kernel, sig, stamp="other sources")
    assert warmup.uncached(load_scenario(_DEFAULT)) == ("ideal",)


def test_the_entry_points_split_into_groups_of_about_equal_compile_time():
    from circnav_phys.sim import warmup

    names = warmup._names(warmup.features(None))
    assert "new_state" in names and len(names) == len(set(names)) == len(warmup.ENTRY_SECONDS)
    one, two = warmup.split(names, 2)
    assert sorted(one + two) == sorted(names)
    cost = [sum(warmup.ENTRY_SECONDS[n] for n in g) for g in (one, two)]
    # the longest first, each into the group done first: they end within the longest one
    # of each other (the second group starting START_SECONDS late)
    assert abs(cost[0] - (cost[1] + warmup.START_SECONDS)) <= max(warmup.ENTRY_SECONDS.values())
    assert max(cost) < 0.6 * sum(cost)
    assert warmup.split(names, 1) == [sorted(names, key=lambda n: -warmup.ENTRY_SECONDS[n])]
    assert warmup.split(["commit"], 2) == [["commit"]]  # no empty second process
    parts = ("common", "ideal")
    assert warmup.expected_wall(parts=parts, processes=1) == expected_seconds(parts=parts)
    assert (expected_seconds(parts=parts) / 2 <= warmup.expected_wall(parts=parts, processes=2)
            < 0.7 * expected_seconds(parts=parts))


def test_the_message_states_the_time_on_this_machines_cores_and_whether_they_are_busy(monkeypatch):
    from circnav_phys.sim import warmup

    monkeypatch.setattr(warmup, "cores", lambda: 2)
    parts = ("common", "ideal")
    idle = warmup.expected_wall(parts=parts, processes=2)
    monkeypatch.setattr(os, "getloadavg", lambda: (0.3, 0.1, 0.1))
    assert warmup.compile_estimate(parts) == (
        f"about {idle:.0f} s in 2 processes on this machine's 2 cores when idle")
    assert warmup.default_processes() == 2
    monkeypatch.setattr(os, "getloadavg", lambda: (0.7, 0.1, 0.1))  # measured: not longer
    assert warmup.compile_estimate(parts) == (
        f"about {idle:.0f} s in 2 processes on this machine's 2 cores when idle")
    monkeypatch.setattr(os, "getloadavg", lambda: (1.0, 0.1, 0.1))  # a core's worth of other work
    assert warmup.compile_estimate(parts, processes=2).endswith("(load average 1.0 on 2 cores)")
    monkeypatch.setattr(os, "getloadavg", lambda: (6.0, 6.0, 6.0))
    assert warmup.default_processes() == 1  # no core free: one process
    assert warmup.compile_estimate(parts, processes=2).endswith(
        "; longer now: other work keeps the cores busy (load average 6.0 on 2 cores)")
    monkeypatch.setattr(warmup, "cores", lambda: 1)
    assert warmup.compile_estimate(parts, processes=1) == (
        f"about {expected_seconds(parts=parts):.0f} s on one core when idle; longer now:"
        " other work keeps the cores busy (load average 6.0 on 1 core)")


def test_a_large_test_run_compiles_the_missing_kernels_first_and_a_small_one_does_not(
        monkeypatch):
    """tests/conftest.py: a session of WARM_UP_FROM tests or more warms up every part
    once before its tests, saying so; a smaller one, a collect-only one or one whose
    kernels are all cached does not."""
    from types import SimpleNamespace

    from circnav_phys.sim import warmup
    from tests import conftest

    calls: list[object] = []
    lines: list[str] = []
    missing: tuple[str, ...] = ("common", "raycast")
    monkeypatch.setattr(warmup, "uncached", lambda scenario=None: missing)
    monkeypatch.setattr(warmup, "warm_up", lambda scenario=None: calls.append(scenario) or {
        "seconds": 20.0, "cpu": 40.0, "processes": 2})
    reporter = SimpleNamespace(write_line=lines.append)

    def session(n: int, collect_only: bool = False) -> SimpleNamespace:
        return SimpleNamespace(items=[None] * n, config=SimpleNamespace(
            option=SimpleNamespace(collectonly=collect_only),
            pluginmanager=SimpleNamespace(get_plugin=lambda name: reporter)))

    conftest.pytest_collection_finish(session(conftest.WARM_UP_FROM - 1))
    conftest.pytest_collection_finish(session(conftest.WARM_UP_FROM, collect_only=True))
    assert calls == [] and lines == []
    conftest.pytest_collection_finish(session(conftest.WARM_UP_FROM))
    assert calls == [None]
    assert lines[0].startswith("compiling the simulation kernels first, once (common, raycast;")
    assert lines[1] == "compiled the simulation kernels in 20 s (40 s of CPU in 2 processes)"
    missing = ()
    conftest.pytest_collection_finish(session(conftest.WARM_UP_FROM))
    assert calls == [None]


_SIGNATURES = textwrap.dedent("""
    import json
    from circnav_phys.sim import warmup
    from circnav_phys.sim.world import simulate

    parts = warmup.features(None)
    for model in ("ideal", "raycast"):  # as a run calls them, nothing planned
        simulate(warmup._tiny(model, True, True))
    print(json.dumps([[name, sig in kernel.overloads, len(kernel.overloads)]
                      for name, kernel, sig in warmup._plan(parts)]))
""")


def test_the_planned_signatures_are_those_the_world_calls():
    """In a fresh process, after worlds with every feature ran (no warm-up): each entry
    point was called with exactly the signature the warm-up compiles it for."""
    done = subprocess.run([sys.executable, "-c", _SIGNATURES], capture_output=True,
                          text=True, cwd=ROOT, check=True)
    got = json.loads(done.stdout.splitlines()[-1])
    assert {name for name, _, _ in got} == {"new_state"}.union(*ENTRY_POINTS.values())
    assert all(found and n == 1 for _, found, n in got), got
