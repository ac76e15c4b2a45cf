"""Where the kernels' first compile goes: CPU seconds per kernel, from an empty cache.

    python tools/bench_compile.py                      # warm_up() of every kernel
    python tools/bench_compile.py --scenario FILE      # warm_up(scenario), then its run
    python tools/bench_compile.py --parts              # sim.warmup's parts, one
                                                       # after another
    python tools/bench_compile.py --scenario FILE --processes 2   # as circnav run
                                                       # compiles on two cores

Each measurement runs in a fresh process with ``NUMBA_CACHE_DIR`` an empty temporary
directory, so every kernel is compiled. It listens to numba's ``numba:compile`` events
(one per kernel signature compiled; a kernel's callees compile inside its own typing) and
``numba:run_pass`` events, and times each with CPU time (``time.process_time``), which a
shared machine moves less than wall time: *exclusive* is a kernel's own compile, without
the callees compiled inside it. Prints the kernels by exclusive CPU, the compiler passes,
and the totals (CPU and wall). ``--processes 2`` lets the warm-up compile in two
processes (the default is one, so that every compile is seen here): the kernels listed
are then this process's alone, and the warm-up's report gives each process's CPU and
the wall time that would take on idle cores (the longer process's CPU, then this
one's after it). Not a test; figures go in docs/performance.md with the machine's
load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _profile(scenario_file: str | None, parts: list[str] | None,
             processes: int) -> dict[str, Any]:
    """In this process (an empty cache): compile, and record each compile."""
    from numba.core import event as ev

    stack: list[dict[str, Any]] = []
    done: list[dict[str, Any]] = []

    class Compiles(ev.Listener):  # type: ignore[misc]
        def on_start(self, event: Any) -> None:
            d = event.data["dispatcher"]
            stack.append({"name": f"{d.py_func.__module__}.{d.py_func.__qualname__}",
                          "args": str(event.data["args"]), "cpu0": time.process_time(),
                          "child": 0.0, "depth": len(stack), "passes": defaultdict(float)})

        def on_end(self, event: Any) -> None:
            rec = stack.pop()
            rec["cpu"] = time.process_time() - rec.pop("cpu0")
            rec["excl"] = rec["cpu"] - rec["child"]
            if stack:
                stack[-1]["child"] += rec["cpu"]
            done.append(rec)

    open_passes: list[tuple[str, float, float, Any]] = []

    class Passes(ev.Listener):  # type: ignore[misc]
        def on_start(self, event: Any) -> None:
            top = stack[-1] if stack else None
            open_passes.append((event.data["name"].split(" [")[0], time.process_time(),
                                top["child"] if top else 0.0, top))

        def on_end(self, event: Any) -> None:
            name, t0, child0, top = open_passes.pop()
            if top is not None:
                top["passes"][name] += time.process_time() - t0 - (top["child"] - child0)

    ev.register("numba:compile", Compiles())
    ev.register("numba:run_pass", Passes())
    from circnav_phys.scenario.model import load_scenario
    from circnav_phys.sim import warmup
    from circnav_phys.sim.world import simulate

    phases: dict[str, dict[str, Any]] = {}

    def timed(name: str, fn: Any) -> Any:
        n0, c0, w0 = len(done), time.process_time(), time.perf_counter()
        out = fn()
        phases[name] = {"cpu": time.process_time() - c0, "wall": time.perf_counter() - w0,
                        "compiles": len(done) - n0}
        if isinstance(out, dict) and "cpu_each" in out:
            phases[name]["warm_up"] = out
        return out

    if parts is not None:
        # each part's own cost: the common phases with ideal sensing first (a run needs
        # both), then each other part added to what is compiled already
        for part in ("ideal", "raycast", "obstacles", "delays"):
            timed(part, lambda part=part: warmup.warm_up(None, parts=("common", part),
                                                         processes=processes))
    elif scenario_file is None:
        timed("warm_up()", lambda: warmup.warm_up(processes=processes))
    else:
        scenario = load_scenario(scenario_file)
        timed("warm_up(scenario)", lambda: warmup.warm_up(scenario, processes=processes))
        timed("the run", lambda: simulate(scenario))
    by: dict[str, dict[str, float]] = defaultdict(lambda: {"sigs": 0, "excl": 0.0})
    passes: dict[str, float] = defaultdict(float)
    for r in done:
        by[r["name"]]["sigs"] += 1
        by[r["name"]]["excl"] += r["excl"]
        for k, v in r["passes"].items():
            passes[k] += v
    return {"phases": phases, "kernels": dict(by), "passes": dict(passes),
            "top": [(r["name"], r["cpu"]) for r in done if r["depth"] == 0]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", help="warm_up(scenario), then run it (as circnav run does)")
    p.add_argument("--parts", action="store_true",
                   help="the parts of sim.warmup.ENTRY_POINTS one after another: the common"
                   " phases with ideal sensing, then ray-cast sensing, obstacles, delays")
    p.add_argument("--processes", type=int, default=1,
                   help="processes the warm-up compiles in (default 1: every compile seen"
                   " here; circnav run uses sim.warmup.default_processes())")
    p.add_argument("--json", help="also write the figures here")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        parts = ["parts"] if args.parts else None
        print(json.dumps(_profile(args.scenario, parts, args.processes)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        cmd = [sys.executable, __file__, "--child", "--processes", str(args.processes)] + (
            ["--parts"] if args.parts else [])
        if args.scenario:
            cmd += ["--scenario", args.scenario]
        load0 = os.getloadavg()
        t0 = time.perf_counter()
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=ROOT)
        if done.returncode != 0:
            sys.exit(f"bench_compile: the measuring process failed:\n{done.stderr}")
        out = done.stdout
        wall = time.perf_counter() - t0
    r = json.loads(out)
    r["load"] = [load0, os.getloadavg()]
    r["process_wall"] = wall
    total = sum(k["excl"] for k in r["kernels"].values())
    print(f"{'kernel (exclusive CPU s)':58} {'sigs':>4} {'CPU s':>7} {'share':>6}")
    for name, k in sorted(r["kernels"].items(), key=lambda kv: -kv[1]["excl"]):
        print(f"{name.replace('circnav_phys.sim._kernels.', ''):58} {k['sigs']:4d}"
              f" {k['excl']:7.2f} {100 * k['excl'] / total:5.1f}%")
    sigs = sum(k["sigs"] for k in r["kernels"].values())
    print(f"{'all compiles':58} {sigs:4d} {total:7.2f}")
    print("\nentry points (inclusive CPU s):")
    for name, cpu in r["top"]:
        print(f"  {name.replace('circnav_phys.sim._kernels.', ''):56} {cpu:7.2f}")
    print("\ncompiler passes (exclusive CPU s):")
    for name, cpu in sorted(r["passes"].items(), key=lambda kv: -kv[1])[:6]:
        print(f"  {name:56} {cpu:7.2f}")
    print("\nphases:")
    for name, ph in r["phases"].items():
        print(f"  {name:24} {ph['cpu']:7.2f} s CPU {ph['wall']:7.2f} s wall"
              f" ({ph['compiles']} compiles here)")
        w = ph.get("warm_up")
        if w:
            each = w["cpu_each"]
            idle = max(each) + ph["cpu"] - each[0]
            print(f"    in {w['processes']} processes: {w['compiled']} compiled, CPU s each"
                  f" {', '.join(f'{c:.2f}' for c in each)} (the others' from their start),"
                  f" {w['cpu']:.2f} in all; on idle cores about {idle:.1f} s wall")
            for i, g in enumerate(w["groups"]):
                print(f"      process {i + 1}: {', '.join(g)}")
    print(f"\nwhole process {wall:.1f} s wall; load average {load0[0]:.2f} before,"
          f" {r['load'][1][0]:.2f} after ({os.cpu_count()} cores)")
    if args.json:
        Path(args.json).write_text(json.dumps(r, indent=1))


if __name__ == "__main__":
    main()
