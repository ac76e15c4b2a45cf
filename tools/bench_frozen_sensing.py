"""The ray-cast sensing kernel at frozen states (issue 23; docs/performance.md).

    python tools/bench_frozen_sensing.py                 # this tree
    python tools/bench_frozen_sensing.py --tree DIR      # another checkout (e.g. main,
                                                         # exported with git archive)

Prints, for Case 1's admissible variant (ray-cast) at its state after 500 steps: the
sensing kernel's CPU per call from Python (20,000 calls, least of 3) and from a compiled
loop (no call from Python), the rays of each sighting, and whole 10 s runs' CPU per step
(5 runs); for tools/bench.py's N = 1,000 field after 3 steps: the kernel's CPU per call
(compiled loop, least of 25), the candidate search's part of it (the same way), and the
rays per sighting over 5 steps. Run the two trees
one after the other, alternating, on the same load: only ratios are fair.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from pathlib import Path
from typing import Any


def _loop(kernel: Any) -> Any:
    import numba

    @numba.njit
    def loop(st: Any, r: int) -> int:
        n = 0
        for _ in range(r):
            n += kernel(st)
        return n

    return loop


def _candidates_loop(phase: Any) -> Any:
    import numba

    @numba.njit
    def loop(st: Any, r: int) -> int:
        n = 0
        for _ in range(r):
            n += phase(st)[0]
        return n

    return loop


def _least(fn: Any, rounds: int) -> float:
    best = float("inf")
    for _ in range(rounds):
        best = min(best, fn())
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tree", type=Path, default=Path(__file__).resolve().parent.parent)
    tree = p.parse_args().tree.resolve()
    sys.path.insert(0, str(tree))
    sys.path.insert(0, str(tree / "tools"))
    import circnav_phys
    from circnav_phys import load_scenario
    from circnav_phys.sim._kernels import step as kstep
    from circnav_phys.sim.world import World, simulate

    if not Path(circnav_phys.__file__).resolve().is_relative_to(tree):
        raise SystemExit(f"imported {circnav_phys.__file__}, not the tree {tree}")
    from tests.corpus import _field as field

    kernel = kstep.sense_raycast_phase
    loop = _loop(kernel)

    s = load_scenario(tree / "scenarios/paper/case1_admissible.yaml")
    simulate(s.model_copy(update={"duration": 0.05}))
    w = World(s.model_copy(update={"duration": 100.0}))
    w.start()
    for _ in range(500):
        w.step()
    st = w._st

    def from_python(r: int = 20000) -> float:
        t0 = time.process_time()
        for _ in range(r):
            kernel(st)
        return (time.process_time() - t0) / r * 1e6

    def compiled(state: Any, r: int) -> float:
        t0 = time.process_time()
        loop(state, r)
        return (time.process_time() - t0) / r * 1e6

    loop(st, 1)
    py_us = _least(from_python, 3)
    loop_us = _least(lambda: compiled(st, 50000), 5)
    n = kernel(st)
    rays = [int(x) for x in w._s_flags[:n, 2]]
    runs = []
    for _ in range(5):
        t0 = time.process_time()
        simulate(s)
        runs.append((time.process_time() - t0) / s.n_steps * 1e6)
    print(f"tree {tree}")
    print(f"Case 1 admissible, frozen after 500 steps: sensing kernel {py_us:.2f} us per call"
          f" from Python, {loop_us:.2f} from a compiled loop; rays per sighting {rays}")
    print("  whole 10 s runs, us of CPU per step: " + ", ".join(f"{x:.1f}" for x in runs))

    big = World(field(1000, "raycast", duration=60.0))
    big.start()
    for _ in range(3):
        big.step()
    loop(big._st, 1)
    big_us = _least(lambda: compiled(big._st, 20), 25)
    cand_loop = _candidates_loop(kstep._candidates_phase)
    cand_loop(big._st, 1)

    def cand(r: int) -> float:
        t0 = time.process_time()
        cand_loop(big._st, r)
        return (time.process_time() - t0) / r * 1e6

    cand_us = _least(lambda: cand(20), 25)
    hist: collections.Counter[int] = collections.Counter()
    for _ in range(5):
        big.step()
        n = kernel(big._st)
        hist.update(int(x) for x in big._s_flags[:n, 2])
    print(f"N = 1,000 field, frozen after 3 steps: sensing kernel {big_us:.0f} us per call"
          f" (compiled loop), of which the candidate search {cand_us:.0f} us; rays per"
          f" sighting over 5 steps {dict(sorted(hist.items()))}")
    sys.stdout.flush()
    os._exit(0)  # skip numba's and pymunk's teardown


if __name__ == "__main__":
    main()
