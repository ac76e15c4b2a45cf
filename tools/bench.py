"""Benchmarks of the full world step against its limits (issue 7), printed as tables.

Run: ``python tools/bench.py`` (``--quick`` for a shorter pass). Every ratio is measured
in the same run, on the same bodies, with CPU time (``time.process_time``), so a busy
machine moves the absolute figures more than the ratios. Results go in
docs/performance.md.

1. Full step (ray-cast sensing, graph, laws, pymunk step, contacts, record) for N agents
   in a field where each senses several neighbours, against (a) a bare pymunk
   ``space.step`` over the same bodies and (b) a vectorised numpy unicycle update.
2. Sweep throughput: Case 1's admissible variant (10 s simulated), runs per minute with
   one worker and with every core.
3. Memory: peak RSS of a 5,000-agent run with decimated, summary-only recording (in a
   child process, so its peak is its own).
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pymunk

from circnav_phys.scenario import Scenario, scenario_from_mapping
from circnav_phys.world import World

ROOT = Path(__file__).resolve().parent.parent
R_S = 0.5
RANGE = 5.0
#: Grid spacing (m): with range 5 m each agent has ~6 centres within range (*choice*).
SPACING = 3.6


def field(n: int, model: str = "raycast", duration: float = 10.0, dt: float = 0.001,
          every: int = 1, keep: str = "full") -> Scenario:
    """N agents on a jittered square grid: one leader per 50, the rest followers."""
    rng = np.random.default_rng(1)
    side = math.ceil(math.sqrt(n))
    agents = []
    for k in range(n):
        x = (k % side) * SPACING + rng.uniform(-0.3, 0.3)
        y = (k // side) * SPACING + rng.uniform(-0.3, 0.3)
        leader = k % 50 == 0
        agents.append({"id": k, "role": "leader" if leader else "follower",
                       "position": [float(x), float(y)], "speed": 1.0 + 0.01 * (k % 7),
                       "heading": float(rng.uniform(-math.pi, math.pi)),
                       **({"radius": 20.0} if leader else {})})
    c = side * SPACING / 2
    return scenario_from_mapping({
        "name": f"bench-{n}", "duration": duration, "dt": dt, "target": [c, c],
        "safety_radius": R_S, "topology": "nearest",
        "sensor": {"model": model, "range": RANGE},
        "recording": {"every": every, "keep": keep}, "agents": agents})


def _cpu(fn: Any, repeat: int) -> float:
    t0 = time.process_time()
    for _ in range(repeat):
        fn()
    return (time.process_time() - t0) / repeat


def bench_step(n: int, steps: int, model: str = "raycast") -> dict[str, float]:
    """CPU seconds per step: full world step, bare pymunk step, numpy unicycle."""
    world = World(field(n, model))
    world.start()
    world.step()  # warm-up
    full = _cpu(world.step, steps)

    space = pymunk.Space()
    for p in world.pos:
        body = pymunk.Body(1.0, math.inf)
        body.position = (float(p[0]), float(p[1]))
        body.velocity = (1.0, 0.0)
        shape = pymunk.Circle(body, R_S)
        shape.sensor = True
        space.add(body, shape)
    space.step(0.001)
    bare = _cpu(lambda: space.step(0.001), max(steps, 20))

    x, y = world.pos[:, 0].copy(), world.pos[:, 1].copy()
    g, v, u = world.gamma.copy(), world.speed.copy(), np.full(n, 0.1)

    def unicycle() -> None:
        nonlocal g
        x[:] += v * np.cos(g) * 0.001
        y[:] += v * np.sin(g) * 0.001
        g = g + u * 0.001

    vec = _cpu(unicycle, max(steps, 200))
    return {"full": full, "pymunk": bare, "numpy": vec}


def bench_sweep(workers: int, samples: int) -> float:
    """Runs per minute of Case 1's admissible variant (10 s) through ``circnav sweep``."""
    from circnav_phys.sweep import load_sweep, run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "s.yaml"
        spec.write_text(f"base: {ROOT / 'scenarios/paper/case1_admissible.yaml'}\n"
                        f"samples: {samples}\nseed: 0\n")
        sweep = load_sweep(spec)
        t0 = time.perf_counter()
        run_sweep(sweep, Path(tmp) / "out", workers=workers, figures=False)
        return samples / (time.perf_counter() - t0) * 60.0


def peak_rss_child(n: int, duration: float, dt: float, every: int) -> tuple[float, float]:
    """Peak RSS (MB) and wall time (s) of an N-agent run in a fresh process."""
    code = (
        "import resource, sys, time\n"
        f"sys.path.insert(0, {str(ROOT / 'tools')!r})\n"
        "from bench import field\n"
        "from circnav_phys.world import simulate\n"
        f"s = field({n}, duration={duration}, dt={dt}, every={every}, keep='full')\n"
        "t0 = time.perf_counter(); simulate(s)\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,"
        " time.perf_counter() - t0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    return float(out[0]), float(out[1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer steps and samples")
    p.add_argument("--no-sweep", action="store_true")
    p.add_argument("--no-memory", action="store_true")
    args = p.parse_args()
    q = args.quick
    sizes = {4: 400 if q else 2000, 100: 40 if q else 200, 1000: 5 if q else 20,
             5000: 2 if q else 5}
    print(f"CPU time per step (process_time); {os.cpu_count()} cores;"
          f" field: spacing {SPACING} m, range {RANGE} m, R_s {R_S} m")
    print(f"{'N':>6} {'full ms':>9} {'steps/s':>9} {'us/agent':>9} {'pymunk ms':>10}"
          f" {'numpy ms':>9} {'full/pymunk':>12} {'full/numpy':>11}")
    per_agent: dict[int, float] = {}
    results: dict[int, dict[str, float]] = {}
    for n, steps in sizes.items():
        r = bench_step(n, steps)
        results[n] = r
        per_agent[n] = r["full"] / n
        print(f"{n:>6} {r['full'] * 1e3:>9.3f} {1 / r['full']:>9.0f} {per_agent[n] * 1e6:>9.1f}"
              f" {r['pymunk'] * 1e3:>10.4f} {r['numpy'] * 1e3:>9.4f}"
              f" {r['full'] / r['pymunk']:>12.0f} {r['full'] / r['numpy']:>11.0f}")
    ideal = bench_step(4, sizes[4], model="ideal")
    print(f"     4 (ideal sensing) {ideal['full'] * 1e3:.3f} ms, {1 / ideal['full']:.0f} steps/s")
    print("\ntargets")
    ratio = results[1000]["full"] / results[1000]["pymunk"]
    print(f"  N = 1000: full / bare pymunk = {ratio:.0f}x (target <= 4x):"
          f" {'met' if ratio <= 4 else 'missed'}")
    sps = 1 / results[4]["full"]
    print(f"  N = 4: {sps:.0f} steps/s with raycast, {1 / ideal['full']:.0f} with ideal"
          f" (target >= 20,000): {'met' if sps >= 20000 else 'missed'}")
    growth = per_agent[5000] / per_agent[100]
    print(f"  cost per agent N = 100 -> 5000: x{growth:.2f} (target <= 1.5x):"
          f" {'met' if growth <= 1.5 else 'missed'}")
    if not args.no_sweep:
        cores = os.cpu_count() or 1
        samples = 2 * cores if q else 4 * cores
        one = bench_sweep(1, samples)
        every = bench_sweep(cores, samples)
        print(f"\nsweep, Case 1 admissible (raycast, 10 s), {samples} runs: {one:.1f} runs/min"
              f" with 1 worker, {every:.1f} with {cores}; speed-up x{every / one:.2f}")
    if not args.no_memory:
        duration = 1.0 if q else 10.0
        rss, wall = peak_rss_child(5000, duration, 0.01, 100)
        base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"\nmemory: 5,000 agents, {duration:g} s at dt = 0.01 (raycast), recording every"
              f" 100 steps: peak RSS {rss:.0f} MB, {wall:.0f} s wall (this process: {base:.0f} MB)")


if __name__ == "__main__":
    main()
