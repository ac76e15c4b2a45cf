"""Where a batched sample's step goes (issue 23; docs/performance.md, *Batched runs
stepped whole*).

    python tools/batch_profile.py            # the kernels at a frozen state, and the batch
    python tools/batch_profile.py --lengths  # also 8 samples at 0.01, 1 and 10 s, batched and alone

The bench sweep's samples (tools/bench.py: Case 1's admissible variant, ray-cast, 10 s,
heading jitter sd 0.005 rad). Each kernel is called ``--calls`` times in a compiled loop
at the state of sample 1's run after 500 steps (so without the call from Python); the
whole step is a batch of 8 (``run_batch``) over its 10,000 steps, per sample. CPU time
(``time.process_time``), the least of ``--rounds``: the load only ever adds.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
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


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--calls", type=int, default=20_000)
    p.add_argument("--lengths", action="store_true", help="also the runs at three lengths")
    args = p.parse_args()
    for name, us in profile(args.rounds, args.calls).items():
        print(f"{name:64s} {us:7.2f} us")
    if args.lengths:
        for duration, (b, a) in lengths(args.rounds).items():
            print(f"{duration:5g} s: batch of 8 {b:8.2f} ms a run, alone {a:8.2f} ms,"
                  f" {b / a:.2f} of alone")
    return 0


if __name__ == "__main__":
    sys.exit(main())
