"""Where a batched sample's step goes (issue 23; docs/performance.md, *Batched runs
stepped whole*).

    python tools/batch_profile.py            # the kernels at a frozen state, and the batch
    python tools/batch_profile.py --lengths  # also 8 samples at 0.01, 1 and 10 s, batched and alone
    python tools/batch_profile.py --overhead # a sweep's CPU outside the step, per stage and process
    python tools/batch_profile.py --scratch  # the phases with the world's scratch and without

The bench sweep's samples (tools/bench.py: Case 1's admissible variant, ray-cast, 10 s,
heading jitter sd 0.005 rad). Each kernel is called ``--calls`` times in a compiled loop
at the state of sample 1's run after 500 steps (so without the call from Python); the
whole step is a batch of 8 (``run_batch``) over its 10,000 steps, per sample. CPU time
(``time.process_time``), the least of ``--rounds``: the load only ever adds.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numba

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench  # noqa: E402

from circnav_phys.scenario.model import scenario_from_mapping  # noqa: E402
from circnav_phys.sim._kernels import chipmunk as kchipmunk  # noqa: E402
from circnav_phys.sim._kernels import state as kstate  # noqa: E402
from circnav_phys.sim._kernels import step as kstep  # noqa: E402
from circnav_phys.sim.world import World  # noqa: E402
from circnav_phys.sweep import load_sweep  # noqa: E402
from circnav_phys.sweep.outcome import run_batch, run_sample  # noqa: E402
from circnav_phys.sweep.sample import sample_job  # noqa: E402


@numba.njit
def _sense(st: Any, n: int) -> int:
    total = 0
    for _ in range(n):
        total += kstep.sense_raycast_phase(st)
    return total


@numba.njit
def _commit(st: Any, n_s: int, n: int) -> int:
    total = 0
    for _ in range(n):
        total += kstep.commit(st, n_s)[0]
    return total


@numba.njit
def _guide(st: Any, n: int) -> int:
    total = 0
    for _ in range(n):
        total += kstep.guide_phase(st, 0, st.flags[kstate.F_N_ORDER])[0]
    return total


@numba.njit
def _actuate(st: Any, n: int) -> None:
    for _ in range(n):
        kstep.actuate_phase(st)


@numba.njit
def _after(st: Any, n: int) -> int:
    total = 0
    for _ in range(n):
        total += kstep.after_physics(st, -1, False)[1]
    return total


@numba.njit
def _space(h: Any, dt: float, n: int) -> None:
    for _ in range(n):
        kchipmunk.step_space(h, dt)


def _jobs(count: int) -> list[dict[str, Any]]:
    with tempfile.TemporaryDirectory() as tmp:
        sweep = load_sweep(bench._sweep_file(tmp, count))
        return [sample_job(sweep, i) for i in range(count)]


def profile(rounds: int, calls: int) -> dict[str, float]:
    """us per call of each kernel at the frozen state; us per sample step of the batch."""
    jobs = _jobs(8)
    scenario = scenario_from_mapping(jobs[1]["scenario"])
    best: dict[str, float] = {}

    def keep(name: str, us: float) -> None:
        best[name] = min(best.get(name, math.inf), us)

    for _ in range(rounds):
        w = World(scenario)
        w.start()
        for _ in range(500):
            w.step()
        st = w._st
        n_s = kstep.sense_raycast_phase(st)
        for name, fn, args in (
                ("sensing kernel (sense_raycast_phase)", _sense, (st,)),
                ("commit", _commit, (st, n_s)), ("guide", _guide, (st,)),
                ("actuate", _actuate, (st,)), ("after_physics", _after, (st,)),
                ("pymunk's three calls, from compiled code", _space,
                 (w.physics.c_handles(), w.dt))):
            fn(*args, 10)  # compiled
            t0 = time.process_time()
            fn(*args, calls)
            keep(name, (time.process_time() - t0) / calls * 1e6)
        t0 = time.process_time()
        run_batch(jobs)
        keep("the whole step, 8 batched (run_batch, per-run costs included)",
             (time.process_time() - t0) / 8 / scenario.n_steps * 1e6)
    return best


def scratch(rounds: int, calls: int) -> dict[str, tuple[float, float]]:
    """us per call of the phases that take scratch (_kernels/work.py), at the frozen
    state, in this process: (with the world's scratch, with none: every ``take`` a fresh
    array, as each phase allocated before the scratch existed); the least of ``rounds``,
    the two worlds interleaved."""
    import numpy as np

    scenario = scenario_from_mapping(_jobs(2)[1]["scenario"])
    worlds = []
    for empty in (False, True):
        w = World(scenario)
        w.start()
        for _ in range(500):
            w.step()
        if empty:
            none = (np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.bool_))
            w._scratch = lambda none=none: none  # type: ignore[method-assign]
            w._state()
        worlds.append(w)
    best: dict[tuple[str, int], float] = {}
    for _ in range(rounds):
        for k, w in enumerate(worlds):
            st = w._st
            n_s = kstep.sense_raycast_phase(st)
            for name, fn, args in (("sensing", _sense, (st,)), ("commit", _commit, (st, n_s)),
                                   ("guide", _guide, (st,))):
                fn(*args, 10)
                t0 = time.process_time()
                fn(*args, calls)
                us = (time.process_time() - t0) / calls * 1e6
                best[name, k] = min(best.get((name, k), math.inf), us)
    return {name: (best[name, 0], best[name, 1]) for name in ("sensing", "commit", "guide")}


def lengths(rounds: int) -> dict[float, tuple[float, float]]:
    """ms of CPU per run of 8 samples at 0.01, 1 and 10 s: (batched, alone)."""
    jobs = _jobs(8)
    out: dict[float, tuple[float, float]] = {}
    for duration in (0.01, 1.0, 10.0):
        chunk = [{**j, "scenario": {**j["scenario"], "duration": duration}} for j in jobs]
        run_batch(chunk[:2])
        b = a = math.inf
        for _ in range(rounds):
            t0 = time.process_time()
            run_batch(chunk)
            b = min(b, (time.process_time() - t0) / len(chunk) * 1e3)
            t0 = time.process_time()
            for job in chunk[:4]:
                run_sample(job)
            a = min(a, (time.process_time() - t0) / 4 * 1e3)
        out[duration] = (b, a)
    return out


#: (module, class or "", function, label) of the stages of a sample outside its steps,
#: timed by :func:`stages` (a nested stage's time is inside its parent's too).
_STAGES = (
    ("circnav_phys.sweep.outcome", "", "scenario_from_mapping", "the scenario validated"),
    ("circnav_phys.analysis.checks", "", "check_scenario", "the admissibility check"),
    ("circnav_phys.analysis.checks", "", "World", "  of which its World built"),
    ("circnav_phys.sim.batch", "", "World", "the run's World built"),
    ("circnav_phys.sim.batch", "", "_run_batch", "the steps (the batch's compiled calls)"),
    ("circnav_phys.sim.world", "World", "result", "the run's result (World.result)"),
    ("circnav_phys.results.summary", "", "summary_dict", "the summary"),
    ("circnav_phys.analysis.convergence", "", "judge", "  of which the convergence judgement"),
    ("circnav_phys.version", "", "version", "version()"),
    ("circnav_phys.sweep.outcome", "", "effort_columns", "the effort columns"),
)


def stages(rounds: int) -> dict[str, float]:
    """ms of CPU per sample of each stage of a batch of 8 (run_batch, 10 s runs), in this
    warm process, the least of ``rounds``; with ``sample_job`` (the parent's)."""
    import importlib

    jobs = _jobs(8)
    run_batch(jobs[:2])  # warm: every module a judged run imports, every kernel loaded
    spent: dict[str, float] = defaultdict(float)
    for module, cls, name, label in _STAGES:
        owner: Any = importlib.import_module(module)
        owner = getattr(owner, cls) if cls else owner
        fn = getattr(owner, name)

        def timed(*a: Any, _fn: Any = fn, _label: str = label, **k: Any) -> Any:
            t0 = time.process_time()
            try:
                return _fn(*a, **k)
            finally:
                spent[_label] += time.process_time() - t0
        setattr(owner, name, timed)
    parent = "the job built (sample_job, in the parent)"
    best = dict.fromkeys([parent, *(label for *_, label in _STAGES),
                          "the whole batch (run_batch)"], math.inf)
    for _ in range(rounds):
        spent.clear()
        with tempfile.TemporaryDirectory() as tmp:
            sweep = load_sweep(bench._sweep_file(tmp, 8))
            t1 = time.process_time()
            for i in range(8):
                sample_job(sweep, i)
            spent[parent] = time.process_time() - t1
        t1 = time.process_time()
        run_batch(jobs)
        spent["the whole batch (run_batch)"] = time.process_time() - t1
        for k in best:
            best[k] = min(best[k], spent.get(k, 0.0) / 8 * 1e3)
    return best


_SWEEP = """
import json, os, resource, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, sys.argv[1]); sys.path.insert(0, os.path.join(sys.argv[1], "tools"))
import bench
from circnav_phys.sweep import backends, load_sweep, run_sweep
ask = json.loads(sys.argv[2])
if not ask["rehearse"]:
    backends._rehearsed = lambda jobs, stop: True
plain = backends._run_jobs
def _run_jobs(jobs):
    t0 = time.process_time()
    rows = plain(jobs)
    with open(ask["log"], "a") as fh:
        fh.write(json.dumps({"pid": os.getpid(), "cpu": time.process_time() - t0,
                             "end": time.process_time(), "n": len(jobs)}) + "\\n")
    return rows
_run_jobs.__qualname__, _run_jobs.__module__ = "_run_jobs", backends.__name__
backends._run_jobs = _run_jobs
def cpu(who):
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime
with tempfile.TemporaryDirectory() as tmp:
    sweep = load_sweep(bench._sweep_file(tmp, ask["samples"]))
    s0, k0 = cpu(resource.RUSAGE_SELF), cpu(resource.RUSAGE_CHILDREN)
    run_sweep(sweep, Path(tmp) / "out", workers=2, figures=False)
    s1, k1 = cpu(resource.RUSAGE_SELF), cpu(resource.RUSAGE_CHILDREN)
print(json.dumps({"parent": s1 - s0, "workers": k1 - k0}))
"""


def sweep_processes(samples: int, rehearse: bool) -> dict[str, Any]:
    """One sweep of the bench's samples on 2 workers (the default batch), in a fresh
    process: CPU seconds of the parent (from the sweep file loaded to the outputs
    written), of all workers, and of each worker's batches (the first holds the worker's
    start-up unless the parent rehearsed it)."""
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "tasks.jsonl"
        ask = {"samples": samples, "rehearse": rehearse, "log": str(log)}
        out = subprocess.run([sys.executable, "-c", _SWEEP, str(bench.ROOT), json.dumps(ask)],
                             capture_output=True, text=True, check=True).stdout
        got: dict[str, Any] = json.loads(out.splitlines()[-1])
        tasks = [json.loads(line) for line in log.read_text().splitlines()]
    by: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for t in tasks:
        by[t["pid"]].append(t)
    got["batches"] = [[(t["n"], t["cpu"]) for t in ts] for ts in by.values()]
    got["worker_end"] = [ts[-1]["end"] for ts in by.values()]
    return got


def overhead(rounds: int, samples: int) -> None:
    """Print where a sweep's CPU goes outside the step: per sample, and per process."""
    print(f"per sample of a batch of 8 (10 s runs), one warm process, least of {rounds}:")
    for label, ms in stages(rounds).items():
        print(f"  {label:52s} {ms:7.2f} ms")
    print(f"\na {samples}-sample sweep on 2 workers, each in a fresh process,"
          " rounds interleaved (CPU s):")
    for _ in range(rounds):
        for rehearse in (True, False):
            got = sweep_processes(samples, rehearse)
            total = got["parent"] + got["workers"]
            print(f"  {'rehearsed' if rehearse else 'not rehearsed':14s} parent"
                  f" {got['parent']:.2f}, workers {got['workers']:.2f}, per run"
                  f" {total / samples:.3f}; each worker's batches: " + "; ".join(
                      " ".join(f"{n}x {c:.2f}" for n, c in ts) for ts in got["batches"]))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--calls", type=int, default=20_000)
    p.add_argument("--lengths", action="store_true", help="also the runs at three lengths")
    p.add_argument("--overhead", action="store_true",
                   help="only a sweep's CPU outside the step, per stage and per process")
    p.add_argument("--samples", type=int, default=48, help="the --overhead sweep's samples")
    p.add_argument("--scratch", action="store_true",
                   help="only the phases with the world's scratch and with none")
    args = p.parse_args()
    if args.overhead:
        overhead(args.rounds, args.samples)
        return 0
    if args.scratch:
        got = scratch(args.rounds, args.calls)
        for name, (kept, fresh) in got.items():
            print(f"{name:8s} with scratch {kept:6.3f} us, fresh arrays {fresh:6.3f} us:"
                  f" {fresh - kept:+.3f} us")
        kept, fresh = (sum(v[i] for v in got.values()) for i in (0, 1))
        print(f"{'together':8s} with scratch {kept:6.3f} us, fresh arrays {fresh:6.3f} us:"
              f" {fresh - kept:+.3f} us a sample step")
        return 0
    for name, us in profile(args.rounds, args.calls).items():
        print(f"{name:64s} {us:7.2f} us")
    if args.lengths:
        for duration, (b, a) in lengths(args.rounds).items():
            print(f"{duration:5g} s: batch of 8 {b:8.2f} ms a run, alone {a:8.2f} ms,"
                  f" {b / a:.2f} of alone")
    return 0


if __name__ == "__main__":
    sys.exit(main())
