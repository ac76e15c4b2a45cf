"""Benchmarks of the world step against issue 10's targets, printed as a targets table.

    python tools/bench.py            # the full pass (a few minutes)
    python tools/bench.py --quick    # fewer steps and samples

Every ratio is measured in the same run on the same bodies, with CPU time
(``time.process_time``), so a busy machine moves the absolute figures more than the
ratios. The figures and the command go in docs/performance.md.

1. N = 4: Case 1's admissible variant (dt = 1 ms, 10 s), steps per second, ray-cast and
   ideal sensing, whole runs through ``simulate``.
2. N = 100 ... 5,000: a field where each agent senses several neighbours (the issue 7
   field, frozen in tests/corpus.py), the full step against a bare pymunk step over the
   same bodies; the growth of the cost per agent from 100 to 5,000.
3. Sweeps: runs per minute of Case 1's admissible variant (10 s, ray-cast) through
   ``circnav sweep`` with 1 and with 2 workers, and the speed-up, in the same run; and
   (issue 23) on 2 workers with the samples batched (the default batch size) against
   each alone (``batch=1``), with the CPU time of every process of the sweep per run
   over the CPU time of one run of the same sample alone (``simulate`` and its
   summary in a warm process: the run's own work, without ``circnav run``'s start-up
   and figures, which would flatter the sweep). Each sweep runs in a fresh process
   (nothing an earlier one loaded is inherited); the kernels are loaded, or compiled
   where the cache lacks them, in another fresh process first, and that is printed, so
   that no timed sweep compiles; the batched sweep is timed in rounds interleaved with
   the same sweep without the parent's rehearsal (branch h27a); then once with ten times
   the samples (480: a basin study's size, where the sweep's start-up is a few per cent).
4. Memory: the peak RSS of the 5,000-agent, 10 s run recording every 100 steps, in a
   fresh process started for it, read as the process's own high-water mark
   (``VmHWM``), not ``ru_maxrss``: Linux carries a parent's peak into a child across
   fork and exec, which is how a 2 GB figure was once reported for a 200 MB run.
5. Start-up: ``circnav run`` of the default scenario end to end with figures, wall time,
   in a fresh process, with the kernels loaded from their on-disk cache; and what
   compiling them costs once per install (a fresh cache directory).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np
import pymunk

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from circnav_phys import load_scenario  # noqa: E402
from circnav_phys.sim.world import World, simulate  # noqa: E402
from tests.corpus import _field as field  # noqa: E402

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"

# The targets (issue 10, "What to reach").
TARGET_STEPS_RAYCAST = 20_000
TARGET_STEPS_IDEAL = 30_000
TARGET_RATIO_1000 = 10.0
STRETCH_RATIO_1000 = 4.0
TARGET_GROWTH = 1.3
TARGET_RUNS_PER_MIN = 100.0
TARGET_SPEEDUP = 1.8
TARGET_PEAK_MB = 300.0
# issue 23's
TARGET_SWEEP_RUNS = 1000.0
STRETCH_SWEEP_RUNS = 2000.0
TARGET_SWEEP_CPU_RATIO = 0.25
#: The larger sweep's runs, in units of the sweep above's (48, or 16 with --quick).
LARGE_SWEEP = 10


def _cpu(fn: Any, repeat: int) -> float:
    fn()  # warm: caches, first-call costs
    t0 = time.process_time()
    for _ in range(repeat):
        fn()
    return (time.process_time() - t0) / repeat


def bench_case1(model: str, repeat: int) -> float:
    """Steps per second (CPU) of Case 1's admissible variant, 10 s, whole runs."""
    s = load_scenario(CASE1)
    s = s.model_copy(update={"sensor": s.sensor.model_copy(update={"model": model})})
    best = math.inf
    simulate(s.model_copy(update={"duration": 0.01}))
    for _ in range(repeat):
        t0 = time.process_time()
        simulate(s)
        best = min(best, time.process_time() - t0)
    return s.n_steps / best


def bench_field(n: int, steps: int) -> dict[str, float]:
    """CPU seconds per step of the field: full world step and a bare pymunk step."""
    world = World(field(n, "raycast", duration=60.0))
    world.start()
    full = _cpu(world.step, steps)
    space = pymunk.Space()
    for p in world.pos:
        body = pymunk.Body(1.0, math.inf)
        body.position = (float(p[0]), float(p[1]))
        body.velocity = (1.0, 0.0)
        shape = pymunk.Circle(body, 0.5)
        shape.sensor = True
        space.add(body, shape)
    bare = _cpu(lambda: space.step(0.001), max(5 * steps, 50))
    return {"full": full, "pymunk": bare}


def bench_phases(n: int, steps: int) -> dict[str, float]:
    """CPU seconds per step of each phase of the field's step (each phase wrapped in a
    timer, so the sum is a little above the unwrapped step)."""
    from circnav_phys.sim._kernels import step as kstep

    world = World(field(n, "raycast", duration=60.0))
    world.start()
    spent = dict.fromkeys(("sense + graph", "guide", "actuate", "pymunk step",
                           "swept contacts + record", "contact log"), 0.0)

    def timed(name: str, fn: Any) -> Any:
        def call(*a: Any) -> Any:
            t0 = time.process_time()
            try:
                return fn(*a)
            finally:
                spent[name] += time.process_time() - t0
        return call

    after_physics = kstep.after_physics
    world._sense = timed("sense + graph", world._sense)  # type: ignore[method-assign]
    world._guide = timed("guide", world._guide)  # type: ignore[method-assign]
    world.physics.drive = timed("actuate", world.physics.drive)  # type: ignore[method-assign]
    world.physics.step = timed("pymunk step", world.physics.step)  # type: ignore[method-assign]
    world._contacts = timed("contact log", world._contacts)  # type: ignore[method-assign]
    kstep.after_physics = timed("swept contacts + record", after_physics)
    try:
        world.step()
        for key in spent:
            spent[key] = 0.0
        t0 = time.process_time()
        for _ in range(steps):
            world.step()
        total = time.process_time() - t0
    finally:
        kstep.after_physics = after_physics
    out = {k: v / steps for k, v in spent.items()}
    out["other"] = max(total / steps - sum(out.values()), 0.0)
    return out


def bench_field_period(n: int, steps: int, period: float) -> float:
    """CPU seconds per step of the field sensing every ``period`` seconds."""
    s = field(n, "raycast", duration=60.0)
    s = s.model_copy(update={"sensor": s.sensor.model_copy(update={"period": period})})
    world = World(s)
    world.start()
    return _cpu(world.step, steps)


def _sweep_file(tmp: str, samples: int) -> Path:
    spec = Path(tmp) / "s.yaml"
    spec.write_text(f"base: {CASE1}\nsamples: {samples}\nseed: 0\n"
                    "vary: {perturb_heading: {sd: 0.005}}\n")
    return spec


_SWEEP_CHILD = """
import json, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, str(Path(sys.argv[1]) / "tools"))
imports = time.process_time()
import bench  # what this bench's own process imports (as before h27a)
import circnav_phys.sim.world
from circnav_phys.sweep import backends, load_sweep, run_sweep
try:  # what writing the table imports (pyarrow imports pandas): an earlier sweep's
    import pandas, pyarrow.parquet
except ImportError:
    pass
imports = time.process_time() - imports
ask = json.loads(sys.argv[2])
if not ask["rehearse"]:  # the workers load what they need themselves (before h27a)
    backends._rehearsed = lambda jobs, stop: True
with tempfile.TemporaryDirectory() as tmp:
    before, t0 = bench._cpu_all(), time.perf_counter()
    run_sweep(load_sweep(ask["spec"]), Path(tmp) / "out", workers=ask["workers"],
              figures=False, batch=ask["batch"])
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": bench._cpu_all() - before,
                      "imports": imports}))
"""


def bench_sweep(workers: int, samples: int, batch: int | None = 1,
                rehearse: bool = True) -> tuple[float, float]:
    """Runs per minute (wall time) of Case 1's admissible variant (10 s, ray-cast), and
    the CPU seconds per run of every process of the sweep (its parent and its workers,
    ``RUSAGE_CHILDREN`` once the pool has ended), from loading the sweep file to the
    outputs written. Each sweep runs in a fresh process, as ``circnav sweep`` does, so
    that no kernel an earlier sweep loaded is inherited; the imports this bench's own
    process had made before it timed a sweep (the package, the world, and pyarrow and
    pandas, which the first sweep's table imports) are made before the clock, as they
    were when the sweeps ran in this process (:data:`IMPORTS` keeps their CPU seconds).
    ``batch`` as ``circnav sweep --batch`` (None: its default); ``rehearse=False`` skips
    the parent's rehearsal (sweep.backends: the workers then load their modules and
    kernels themselves, as before branch h27a)."""
    with tempfile.TemporaryDirectory() as tmp:
        ask = {"spec": str(_sweep_file(tmp, samples)), "workers": workers, "batch": batch,
               "rehearse": rehearse}
        out = subprocess.run([sys.executable, "-c", _SWEEP_CHILD, str(ROOT), json.dumps(ask)],
                             capture_output=True, text=True, check=True).stdout
        got = json.loads(out.splitlines()[-1])
        IMPORTS.append(got["imports"])
        return samples / got["wall"] * 60.0, got["cpu"] / samples


#: CPU seconds of each timed sweep's process's imports before its clock (bench_sweep).
IMPORTS: list[float] = []


def kernels_ready() -> tuple[float, int]:
    """CPU seconds a fresh process takes to load (or compile, where the on-disk cache
    lacks them) the kernels of the bench sweep's runs, alone and batched, and how many
    signatures it compiled: run before the timed sweeps, so that none of them compiles
    (a user's first sweep after install pays this once; it is printed)."""
    code = textwrap.dedent(f"""
        import json, sys, tempfile, time
        sys.path.insert(0, {str(ROOT)!r})
        sys.path.insert(0, {str(ROOT / "tools")!r})
        import bench
        from circnav_phys.sim import warmup
        from circnav_phys.sim._kernels import batch as kbatch
        from circnav_phys.sim._kernels import chipmunk as kchipmunk
        from circnav_phys.sweep import load_sweep
        from circnav_phys.sweep.outcome import rehearse
        from circnav_phys.sweep.sample import sample_job
        with tempfile.TemporaryDirectory() as tmp:
            jobs = [sample_job(load_sweep(bench._sweep_file(tmp, 2)), i) for i in (0, 1)]
        t0 = time.process_time()
        rehearse(jobs[:1])  # a few steps alone, then as a batch: what the sweeps load
        rehearse(jobs)
        misses = sum(sum(k.stats.cache_misses.values()) for m in (kbatch, kchipmunk)
                     for k in vars(m).values() if hasattr(k, "stats"))
        print(json.dumps({{"cpu": time.process_time() - t0,
                          "compiled": warmup._counts()[0] + misses}}))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    got = json.loads(out.splitlines()[-1])
    return got["cpu"], got["compiled"]


def _cpu_all() -> float:
    """CPU seconds of this process and its finished children."""
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def batch_cpu(rounds: int, sizes: tuple[int, ...] = (4, 8, 16)) -> dict[str, float]:
    """CPU seconds per run in one warm process: 8 samples of the sweep above run alone
    (run_sample), and batches of each size (run_batch), interleaved over ``rounds``; the
    least per mode (the load only ever adds)."""
    from circnav_phys.sweep import load_sweep
    from circnav_phys.sweep.outcome import run_batch, run_sample
    from circnav_phys.sweep.sample import sample_job

    with tempfile.TemporaryDirectory() as tmp:
        sweep = load_sweep(_sweep_file(tmp, max(sizes + (8,))))
        jobs = [sample_job(sweep, i) for i in range(max(sizes + (8,)))]
    short = [{**j, "scenario": {**j["scenario"], "duration": 0.02}} for j in jobs[:2]]
    run_batch(short)  # warm: the batch's kernels
    run_sample(short[0])
    best = dict.fromkeys(["alone", *map(str, sizes)], math.inf)
    for _ in range(rounds):
        for mode in best:
            chunk = jobs[:8] if mode == "alone" else jobs[:int(mode)]
            t0 = time.process_time()
            if mode == "alone":
                for job in chunk:
                    run_sample(job)
            else:
                run_batch(chunk)
            best[mode] = min(best[mode], (time.process_time() - t0) / len(chunk))
    return best


def single_run_cpu(repeat: int) -> float:
    """CPU seconds of one sample of the sweep above run alone (run_sample: its check,
    ``simulate`` and summary) in a warm process, the least of ``repeat``."""
    from circnav_phys.sweep import load_sweep
    from circnav_phys.sweep.outcome import run_sample
    from circnav_phys.sweep.sample import sample_job

    with tempfile.TemporaryDirectory() as tmp:
        job = sample_job(load_sweep(_sweep_file(tmp, 4)), 1)
    run_sample({**job, "scenario": {**job["scenario"], "duration": 0.01}})  # warm
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        run_sample(job)
        best = min(best, time.process_time() - t0)
    return best


def peak_rss_fresh(n: int, duration: float, dt: float, every: int) -> tuple[float, float]:
    """Peak RSS (MB, VmHWM) and wall time (s) of an N-agent run in a fresh process."""
    code = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from tests.corpus import _field
        from circnav_phys.scenario.model import scenario_from_mapping
        from circnav_phys.sim.world import simulate
        data = _field({n}, "raycast", duration={duration}).model_dump(mode="json")
        data.update(dt={dt}, recording={{"every": {every}}})
        s = scenario_from_mapping(data)
        t0 = time.perf_counter()
        simulate(s)
        wall = time.perf_counter() - t0
        hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM")][0].split()[1]
        print(int(hwm) / 1024, wall)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    return float(out[0]), float(out[1])


def startup(fresh_cache: bool) -> float:
    """Wall time (s) of ``circnav run`` (default scenario, with figures) in a new process;
    with ``fresh_cache`` the kernels are compiled first (an empty cache directory)."""
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as tmp:
        if fresh_cache:
            env["NUMBA_CACHE_DIR"] = tmp + "/cache"  # an empty cache: compile everything
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "circnav_phys", "run", "--out", tmp + "/out",
                        "--quiet"], check=False, env=env, cwd=tmp)
        return time.perf_counter() - t0


def _verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"



def _steps(rows: list[tuple[str, str, str, str]], q: bool) -> None:
    """Items 1 and 2: N = 4 runs, the field's step against bare pymunk."""
    raycast = bench_case1("raycast", 1 if q else 3)
    ideal = bench_case1("ideal", 1 if q else 3)
    print(f"\nCase 1 admissible, N = 4, dt = 1 ms, 10 s: {raycast:,.0f} steps/s ray-cast"
          f" ({10000 / raycast:.2f} s of CPU), {ideal:,.0f} ideal")
    rows.append(("N = 4, ray-cast", f">= {TARGET_STEPS_RAYCAST:,} steps/s",
                 f"{raycast:,.0f} steps/s", _verdict(raycast >= TARGET_STEPS_RAYCAST)))
    rows.append(("N = 4, ideal", f">= {TARGET_STEPS_IDEAL:,} steps/s", f"{ideal:,.0f} steps/s",
                 _verdict(ideal >= TARGET_STEPS_IDEAL)))

    sizes = {100: 100 if q else 400, 1000: 10 if q else 40, 5000: 3 if q else 8}
    print(f"\n{'N':>6} {'full ms':>9} {'us/agent':>9} {'pymunk ms':>10} {'full/pymunk':>12}")
    per_agent: dict[int, float] = {}
    ratio: dict[int, float] = {}
    r1000: dict[str, float] = {}
    for n, steps in sizes.items():
        r = bench_field(n, steps)
        if n == 1000:
            r1000 = r
        per_agent[n] = r["full"] / n
        ratio[n] = r["full"] / r["pymunk"]
        print(f"{n:>6} {r['full'] * 1e3:>9.3f} {per_agent[n] * 1e6:>9.2f}"
              f" {r['pymunk'] * 1e3:>10.4f} {ratio[n]:>12.1f}")
    phases = bench_phases(1000, sizes[1000])
    total = sum(phases.values())
    print("\nN = 1000, the step by phase (CPU per step):")
    for name, sec in phases.items():
        print(f"  {name:<24} {sec * 1e3:7.3f} ms  {100 * sec / total:5.1f} %")
    period = 10 * field(1000).dt
    sparse = bench_field_period(1000, 10 * sizes[1000], period)
    print(f"\nN = 1000 sensing every {period * 1e3:g} ms (sensor.period; not the target's"
          f" setting): {sparse * 1e3:.3f} ms per step, {sparse / r1000['pymunk']:.1f}x"
          " bare pymunk")
    rows.append(("N = 1000, full / bare pymunk step", f"<= {TARGET_RATIO_1000:g}x"
                 f" (stretch {STRETCH_RATIO_1000:g}x)", f"{ratio[1000]:.1f}x",
                 _verdict(ratio[1000] <= TARGET_RATIO_1000)))
    growth = per_agent[5000] / per_agent[100]
    rows.append(("cost per agent, N = 100 -> 5000", f"<= x{TARGET_GROWTH}", f"x{growth:.2f}",
                 _verdict(growth <= TARGET_GROWTH)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer steps and samples")
    p.add_argument("--no-sweep", action="store_true")
    p.add_argument("--no-memory", action="store_true")
    p.add_argument("--no-startup", action="store_true")
    p.add_argument("--sweep-only", action="store_true",
                   help="only the sweep figures (issue 23's batched sweep among them)")
    args = p.parse_args()
    if args.sweep_only:
        args.no_memory = args.no_startup = True
    q = args.quick
    print(f"{os.cpu_count()} cores; CPU time (process_time) unless stated; numpy"
          f" {np.__version__}, pymunk {pymunk.version}")
    rows: list[tuple[str, str, str, str]] = []

    if not args.sweep_only:
        _steps(rows, q)
    if not args.no_sweep:
        from circnav_phys.sweep.exec import batch_size

        samples = 16 if q else 48
        ready, compiled = kernels_ready()
        print(f"\nkernels of the sweep's runs, alone and batched: {ready:.1f} s of CPU in a"
              " fresh process, before any timed sweep, "
              + (f"COMPILING {compiled} signature(s) the cache lacked (a user's first sweep"
                 " after install pays this once)" if compiled else "loaded from the cache"))
        one, _ = bench_sweep(1, samples)
        two, cpu_two = bench_sweep(2, samples)
        speedup = two / one
        print(f"\nsweep, Case 1 admissible (10 s, ray-cast), {samples} runs, each alone:"
              f" {one:.0f} runs/min with 1 worker, {two:.0f} with 2 (x{speedup:.2f})")
        rows.append(("sweep, 2 workers", f">= {TARGET_RUNS_PER_MIN:g} runs/min",
                     f"{two:.0f} runs/min", _verdict(two >= TARGET_RUNS_PER_MIN)))
        rows.append(("sweep, 2-worker speed-up", f">= x{TARGET_SPEEDUP}", f"x{speedup:.2f}",
                     _verdict(speedup >= TARGET_SPEEDUP)))
        size = batch_size(None, samples, 2, 4)
        # rounds interleaving the sweep as it runs (the parent rehearses the first batch
        # before forking the workers, branch h27a) and without the rehearsal (each
        # worker loads its modules and kernels itself); the best of each
        runs = {True: 0.0, False: 0.0}
        cpus = {True: math.inf, False: math.inf}
        for _ in range(1 if q else 2):
            for rehearse in (True, False):
                r, c = bench_sweep(2, samples, None, rehearse)
                runs[rehearse], cpus[rehearse] = max(runs[rehearse], r), min(cpus[rehearse], c)
        batched, cpu_batched = runs[True], cpus[True]
        alone = single_run_cpu(1 if q else 3)
        ratio = cpu_batched / alone
        print(f"sweep batched ({size} samples per batch, the default), 2 workers:"
              f" {batched:.0f} runs/min ({batched / two:.2f}x each alone); CPU per run"
              f" {cpu_batched:.3f} s batched, {cpu_two:.3f} s each alone; one sample run"
              f" alone {alone:.3f} s (warm process, run_sample)")
        print(f"  each sweep in a fresh process; its imports before the clock (the package,"
              f" pyarrow, pandas) took {min(IMPORTS):.2f}-{max(IMPORTS):.2f} s of CPU, not counted")
        print(f"  without the parent's rehearsal (each worker loading its own kernels):"
              f" {runs[False]:.0f} runs/min, {cpus[False]:.3f} s CPU per run"
              f" ({cpus[False] / alone:.2f} of alone)")
        per_run = batch_cpu(1 if q else 3)
        print("CPU per run in one process, interleaved: " + ", ".join(
            f"{k if k == 'alone' else 'batch of ' + k} {v:.3f} s" for k, v in per_run.items()))
        rows.append(("sweep batched, 2 workers (issue 23)", f">= {TARGET_SWEEP_RUNS:,.0f}"
                     f" runs/min (stretch {STRETCH_SWEEP_RUNS:,.0f})", f"{batched:.0f} runs/min",
                     _verdict(batched >= TARGET_SWEEP_RUNS)))
        rows.append(("sweep CPU per run / one run alone", f"<= {TARGET_SWEEP_CPU_RATIO:g}",
                     f"{ratio:.2f} ({cpu_two / alone:.2f} each alone)",
                     _verdict(ratio <= TARGET_SWEEP_CPU_RATIO)))
        # A basin study is hundreds of runs (issue 23: Case 1's 1,000): the sweep's own
        # start-up (the rehearsal: numba's first compile-or-load in the process, ~0.8 s
        # wall, docs/performance.md) is a quarter of the sweep above and a few per cent
        # of this one; both are printed, each with its verdict.
        large = LARGE_SWEEP * samples
        big, cpu_big = bench_sweep(2, large, None)
        print(f"sweep batched, {large} runs, 2 workers: {big:.0f} runs/min; CPU per run"
              f" {cpu_big:.3f} s ({cpu_big / alone:.2f} of alone)")
        rows.append((f"  the same, {large} runs", f">= {TARGET_SWEEP_RUNS:,.0f} runs/min",
                     f"{big:.0f} runs/min", _verdict(big >= TARGET_SWEEP_RUNS)))
        rows.append((f"  its CPU per run / one run alone, {large} runs",
                     f"<= {TARGET_SWEEP_CPU_RATIO:g}", f"{cpu_big / alone:.2f}",
                     _verdict(cpu_big / alone <= TARGET_SWEEP_CPU_RATIO)))

    if not args.no_memory:
        duration = 1.0 if q else 10.0
        mb, wall = peak_rss_fresh(5000, duration, 0.01, 100)
        print(f"\nmemory: 5,000 agents, {duration:g} s at dt = 0.01 (ray-cast), recording"
              f" every 100 steps, fresh process: peak RSS (VmHWM) {mb:.0f} MB, {wall:.0f} s")
        rows.append((f"memory, 5,000 agents, {duration:g} s", f"<= {TARGET_PEAK_MB:g} MB",
                     f"{mb:.0f} MB", _verdict(mb <= TARGET_PEAK_MB)))

    if not args.no_startup:
        cached = startup(fresh_cache=False)
        compiling = startup(fresh_cache=True)
        print(f"\nstart-up: `circnav run` (default scenario, figures) {cached:.1f} s wall with"
              f" the kernels cached; {compiling:.1f} s the first time after install"
              " (compiling them, once)")
        rows.append(("start-up, `circnav run` default", "compile once per install, reported",
                     f"{cached:.1f} s ({compiling:.0f} s once)", "met"))

    width = [max(len(row[i]) for row in rows) for i in range(4)]
    print("\ntargets")
    for row in rows:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(row, width, strict=True)))


if __name__ == "__main__":
    main()
