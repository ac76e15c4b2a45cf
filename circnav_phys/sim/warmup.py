"""Compiling the kernels ahead of a run: :func:`warm_up` compiles the entry points (the
kernels the world calls) that a run of the scenario about to run needs, given its
features (its sensor model, obstacles, delays), and only those, then runs a tiny world
with those features so that everything is loaded before the run a user waits for; it
reports how long that took. What is not in the on-disk cache yet is compiled in two
processes where this one may use two cores (:func:`split`: each compiles a group of
entry points into the same cache, and this one loads the other's). :func:`uncached`
says which parts the cache lacks, :func:`cache_directory` where it is,
:func:`expected_seconds` the CPU and :func:`expected_wall` the wall seconds compiling
them costs, :func:`compile_estimate` says so in words for this machine."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from numba import typeof
from numba.core import types
from numba.core.registry import CPUDispatcher

from ..scenario.delays import delay_steps
from ..scenario.model import Scenario, scenario_from_mapping
from ._kernels import (
    candidates,
    cells,
    contacts,
    delays,
    events,
    graph,
    laws,
    motion,
    obstacles,
    rays,
    safety,
    sensing,
    state,
    step,
)
from .world import World, simulate

__all__ = ["cache_directory", "compile_estimate", "cores", "default_processes",
           "expected_seconds", "expected_wall", "features", "split", "uncached", "warm_up"]

_MODULES = (candidates, cells, contacts, delays, events, graph, laws, motion, obstacles, rays,
            safety, sensing, state, step)

#: The parts of the compiled step a run may need: every run compiles ``common``; then its
#: sensor model's sensing, and the obstacles' and the delays' kernels if it has them.
#: The entry points (the kernels the world calls) of each.
ENTRY_POINTS = {
    "common": ("commit", "guide_phase", "actuate_phase", "after_physics", "record_phase",
               "tail_phase"),
    "ideal": ("sense_ideal_phase",),
    "raycast": ("sense_raycast_phase",),
    "obstacles": ("swept_obstacles_phase",),
    "delays": ("pre_guide",),
}

#: The arguments after the state (``st``) each entry point is called with by world.py
#: (a Python int is int64 to numba, a bool boolean); the others take ``st`` alone.
_ARGS = {"commit": (types.int64,), "guide_phase": (types.int64, types.int64),
         "after_physics": (types.int64, types.boolean),
         "record_phase": (types.int64, types.boolean)}

#: CPU seconds compiling each entry point (and the kernels it calls that are not
#: compiled yet) costs on an idle core from an empty cache, ``new_state`` (the
#: bundle's constructor, the world's first compiled call) first: the first run after
#: installation. Measured with ``python tools/bench_compile.py --scenario`` and
#: ``--parts`` (docs/performance.md).
ENTRY_SECONDS = {"new_state": 3.5, "commit": 7.8, "guide_phase": 9.7, "actuate_phase": 1.2,
                 "after_physics": 3.6, "record_phase": 0.7, "tail_phase": 0.3,
                 "sense_ideal_phase": 7.4, "sense_raycast_phase": 25.0,
                 "swept_obstacles_phase": 4.0, "pre_guide": 2.0}

#: CPU seconds compiling each part of :data:`ENTRY_POINTS` costs (``common`` with
#: ``new_state``): :data:`ENTRY_SECONDS` summed.
COMPILE_SECONDS = {part: sum(ENTRY_SECONDS[name] for name in names)
                   + (ENTRY_SECONDS["new_state"] if part == "common" else 0.0)
                   for part, names in ENTRY_POINTS.items()}

#: CPU seconds a compiling process takes to start (Python, numba, the package
#: imported) before it compiles: what a second process adds.
START_SECONDS = 2.0


def features(scenario: Scenario | None) -> tuple[str, ...]:
    """The parts of :data:`ENTRY_POINTS` a run of ``scenario`` uses (every part for
    None: any run)."""
    if scenario is None:
        return tuple(ENTRY_POINTS)
    parts = ["common", scenario.sensor.model]
    if scenario.obstacles:
        parts.append("obstacles")
    if delay_steps(scenario.sensor.delay, scenario.dt) > 0:
        parts.append("delays")
    return tuple(parts)


def expected_seconds(scenario: Scenario | None = None,
                     parts: tuple[str, ...] | None = None) -> float:
    """CPU seconds compiling the kernels of ``scenario``'s run (every kernel for None;
    or of ``parts``) costs from an empty cache (:data:`COMPILE_SECONDS`)."""
    return sum(COMPILE_SECONDS[part] for part in (features(scenario) if parts is None
                                                 else parts))


def _cache_path() -> Path | None:
    """The directory the kernels' on-disk cache is in (numba chose it when the kernels
    were defined: ``NUMBA_CACHE_DIR``, next to the sources, or the user-wide one)."""
    kernel: Any = step.after_physics
    path = getattr(kernel._cache, "cache_path", None)
    return Path(path) if path else None


def uncached(scenario: Scenario | None = None,
             parts: tuple[str, ...] | None = None) -> tuple[str, ...]:
    """The parts a run of ``scenario`` uses (every part for None; or ``parts``) with an
    entry point that the on-disk cache does not hold, for the signature the run calls
    it with and these sources (an entry compiled from other sources does not count:
    numba would compile it again)."""
    parts = features(scenario) if parts is None else parts
    missing = {name for name, kernel, sig in _plan(parts) if not _cached(kernel, sig)}
    return tuple(part for part in parts if missing.intersection(_names((part,))))


def cache_directory(scenario: Scenario | None = None) -> tuple[Path | None, bool]:
    """Where the kernels are cached, and whether the kernels a run of ``scenario`` calls
    (every one for None) are there already (:func:`uncached`)."""
    return _cache_path(), not uncached(scenario)


def _tiny(model: str, with_obstacles: bool, with_delays: bool) -> Scenario:
    """Two agents for two steps, with the given features."""
    sensor: dict[str, Any] = {"model": model}
    if with_delays:
        sensor["delay"] = 0.001
    data: dict[str, Any] = {
        "name": "warm-up", "duration": 0.002, "dt": 0.001, "sensor": sensor,
        "recording": {"tail_every": 0.001},  # the ring of the last seconds, every step
        "agents": [
            {"id": 1, "role": "leader", "position": [8.0, 0.0], "speed": 28.0,
             "heading": 1.5708, "radius": 8.0},
            {"id": 2, "role": "follower", "position": [6.3, -6.5], "speed": 32.0,
             "heading": 0.75}]}
    if with_obstacles:
        data["obstacles"] = [{"shape": "circle", "centre": [100.0, 100.0], "radius": 1.0}]
    return scenario_from_mapping(data)


def _counts() -> tuple[int, int]:
    compiled = from_cache = 0
    for module in _MODULES:
        for obj in vars(module).values():
            if isinstance(obj, CPUDispatcher):
                compiled += sum(obj.stats.cache_misses.values())
                from_cache += sum(obj.stats.cache_hits.values())
    return compiled, from_cache


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _names(parts: tuple[str, ...]) -> list[str]:
    """The entry points of ``parts`` (``new_state`` with ``common``), in the world's
    order of first calls."""
    names = ["new_state"] if "common" in parts else []
    return names + [name for part in parts for name in ENTRY_POINTS[part]]


def split(names: list[str], processes: int) -> list[list[str]]:
    """``names`` (entry points) in ``processes`` groups that take about equally long to
    compile (:data:`ENTRY_SECONDS`): the longest first, each into the group that would
    finish first, the groups after the first (the other processes) starting
    :data:`START_SECONDS` late. The first group is this process's; empty groups are
    left out."""
    groups: list[list[str]] = [[] for _ in range(max(processes, 1))]
    done = [0.0] + [START_SECONDS] * (len(groups) - 1)
    for name in sorted(names, key=lambda n: -ENTRY_SECONDS[n]):
        i = min(range(len(groups)), key=done.__getitem__)
        groups[i].append(name)
        done[i] += ENTRY_SECONDS[name]
    return [groups[0]] + [g for g in groups[1:] if g]


def expected_wall(scenario: Scenario | None = None, parts: tuple[str, ...] | None = None,
                  processes: int | None = None) -> float:
    """Wall seconds compiling the kernels of ``scenario``'s run (or of ``parts``) from an
    empty cache takes on an idle machine, in ``processes`` processes (None: as
    :func:`warm_up` would, :func:`processes`)."""
    parts = features(scenario) if parts is None else parts
    n = default_processes() if processes is None else processes
    groups = split(_names(parts), n)
    return max(sum(ENTRY_SECONDS[name] for name in g) + (START_SECONDS if i else 0.0)
               for i, g in enumerate(groups))


def default_processes() -> int:
    """How many processes :func:`warm_up` compiles in: two where this process may use
    two cores or more and the load average (over a minute) leaves one free, else one.
    (More would share the entry points' common callees less well than they gain on
    this package's eleven entry points. On a busy machine a second process gained
    nothing and cost about a tenth more CPU, measured: docs/performance.md.)"""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    return 2 if cores() >= 2 and load < cores() - 0.5 else 1


def compile_estimate(parts: tuple[str, ...], processes: int | None = None) -> str:
    """How long compiling ``parts`` from an empty cache will take here, in words: the
    wall seconds on this machine's cores when idle (:func:`expected_wall`),
    and whether its load average says other work shares them now. (No figure for a
    busy machine: where the scheduler shares the cores between sessions, as Linux's
    autogroups do, a session gets its share however many processes it runs, so the
    load average does not say how long; docs/performance.md.)"""
    n = default_processes() if processes is None else processes
    used = len(split(_names(parts), n))
    idle = expected_wall(parts=parts, processes=n)
    where = (f"in {used} processes on this machine's {cores()} cores" if used > 1
             else "on one core")
    text = f"about {idle:.0f} s {where} when idle"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    # busy: the other work fills a core beyond those the compile leaves free (at a load
    # of 0.7 the default run's two processes took 15 s where the message said 18:
    # docs/performance.md, "Measured on quiet cores")
    if load >= cores() - used + 1.0:
        text += (f"; longer now: other work keeps the cores busy (load average {load:.1f}"
                 f" on {cores()} core{'s' if cores() > 1 else ''})")
    return text


class _Typing(World):
    """A world that types its arrays instead of bundling them, so that building it
    compiles nothing: what the phases are compiled for (``state_type``)."""

    def _state(self) -> None:
        self.arrays = self._state_arrays()
        self.state_type = state.state_type(self.arrays)


def _models(parts: tuple[str, ...]) -> list[str]:
    return [model for model in ("ideal", "raycast") if model in parts] or ["ideal"]


def _plan(parts: tuple[str, ...]) -> list[tuple[str, Any, tuple[Any, ...]]]:
    """(name, kernel, signature) of every entry point of ``parts``, for the tiny worlds
    :func:`warm_up` runs (one per sensor model)."""
    plan: dict[tuple[str, tuple[Any, ...]], Any] = {}
    for model in _models(parts):
        world = _Typing(_tiny(model, "obstacles" in parts, "delays" in parts))
        own = tuple(p for p in parts if p not in ("ideal", "raycast") or p == model)
        for name in _names(own):
            if name == "new_state":
                kernel: Any = state.new_state
                sig = tuple(typeof(a) for a in world.arrays)
            else:
                kernel = getattr(step, name)
                sig = (world.state_type, *_ARGS.get(name, ()))
            plan.setdefault((name, sig), kernel)
    return [(name, kernel, sig) for (name, sig), kernel in plan.items()]


def _cached(kernel: Any, sig: tuple[Any, ...]) -> bool:
    """Whether the on-disk cache holds ``kernel`` for ``sig`` (numba's index)."""
    try:
        cache = kernel._cache
        key = cache._index_key(sig, kernel.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # numba's internals moved: say no, and compile here
        return False


_CHILD = ("import sys; sys.path.insert(0, sys.argv[2]); "
          "from circnav_phys.sim.warmup import _child; _child(sys.argv[1])")


def _start(parts: tuple[str, ...], names: list[str]) -> subprocess.Popen[str]:
    """A process compiling ``names`` (of ``parts``' plan) into this one's cache (with
    this one's environment, the same package and the same cache directory, which it
    checks before it compiles)."""
    here = Path(__file__).resolve()
    return subprocess.Popen(
        [sys.executable, "-c", _CHILD, json.dumps({"parts": parts, "names": names,
                                                   "file": str(here),
                                                   "cache": str(_cache_path())}),
         str(here.parents[2])],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _child(request: str) -> None:
    """In another process: compile the entry points named in ``request`` (into the
    cache, as every kernel is), print what it did as JSON."""
    asked = json.loads(request)
    if Path(__file__).resolve() != Path(asked["file"]):
        sys.exit(f"warm-up: this is {__file__}, not {asked['file']}")
    if str(_cache_path()) != asked["cache"]:
        sys.exit(f"warm-up: this process's cache is {_cache_path()}, not {asked['cache']}")
    compiled0, _ = _counts()
    for name, kernel, sig in _plan(tuple(asked["parts"])):
        if name in asked["names"]:
            kernel.compile(sig)
    print(json.dumps({"compiled": _counts()[0] - compiled0, "cpu": time.process_time()}))


def _finish(child: subprocess.Popen[str]) -> dict[str, Any]:
    out, err = child.communicate()
    if child.returncode != 0:
        return {"compiled": 0, "cpu": 0.0, "error": err.strip()[-2000:]}
    got: dict[str, Any] = json.loads(out.splitlines()[-1])
    return got


def warm_up(scenario: Scenario | None = None, parts: tuple[str, ...] | None = None,
            processes: int | None = None) -> dict[str, Any]:
    """Compile (or load from the cache) the kernels a run of ``scenario`` uses (every
    kernel a run can use for None; ``parts`` names the parts of :data:`ENTRY_POINTS`
    instead), then run a tiny world with those features to check it; report the
    seconds and the cache's use.

    The entry points not in the on-disk cache yet are compiled in ``processes``
    processes at once (None: :func:`default_processes`, two where two cores are
    free to this process), split by :func:`split`: this one compiles its group
    while the others compile theirs into the same cache, then it loads theirs from
    the cache (the tiny world's run). The cache's files are written under a lock
    (``_kernels._LockedIndex``), so that the processes cannot mix them up. Without a
    cache directory, or with one process, all is compiled here, in the run.

    Returns ``{"seconds", "compiled", "from_cache", "processes", "cpu"}``:
    ``compiled`` counts kernel signatures compiled by this call (in any of its
    processes; a first run after install), ``from_cache`` those this process loaded
    from the on-disk cache (including those another process compiled during the
    call), ``processes`` the processes that compiled, ``cpu`` their CPU seconds
    (the others' from their start); with more than one process, ``groups`` the
    entry points each compiled (this one's first) and ``cpu_each`` the CPU seconds
    of each until its group was compiled (what the wall time would be on idle
    cores, with the tiny run after it); ``errors`` what a failed process said (its
    entry points were then compiled here).
    """
    parts = features(scenario) if parts is None else parts
    n = default_processes() if processes is None else processes
    compiled0, from_cache0 = _counts()
    start, cpu0 = time.perf_counter(), time.process_time()
    children: list[subprocess.Popen[str]] = []
    results: list[dict[str, Any]] = []
    groups: list[list[str]] = []
    own = 0.0
    try:
        if n > 1 and _cache_path() is not None:
            plan = [entry for entry in _plan(parts) if not _cached(entry[1], entry[2])]
            groups = split([name for name, _, _ in plan], n)
            children = [_start(parts, group) for group in groups[1:]]
            for name, kernel, sig in plan:
                if name in groups[0]:
                    kernel.compile(sig)
            own = time.process_time() - cpu0
            results = [_finish(child) for child in children]
        for model in _models(parts):
            simulate(_tiny(model, "obstacles" in parts, "delays" in parts))
    finally:
        for child in children:
            if child.poll() is None:  # interrupted: stop it too
                child.kill()
                child.wait()
    seconds = time.perf_counter() - start
    compiled, from_cache = _counts()
    report: dict[str, Any] = {
        "seconds": seconds,
        "compiled": compiled - compiled0 + sum(r["compiled"] for r in results),
        "from_cache": from_cache - from_cache0, "processes": 1 + len(children),
        "cpu": time.process_time() - cpu0 + sum(r["cpu"] for r in results)}
    if children:
        report.update(groups=groups, cpu_each=[own] + [r["cpu"] for r in results])
    errors = [r["error"] for r in results if "error" in r]
    if errors:
        report["errors"] = errors
    return report
