"""The control behind docs/safety.md's reading of the backup's contacts (issue 22): the
basin's first samples with the backup filter at 10 rad/s, at the basin's sensing range
(15 m) and at one above the backup's reach r + 2 (v_i + v_j) / W (21.3 m for the basin's
fastest pair), everything else equal. Prints the counts; writes nothing.

    python tools/safety_control.py --samples 160 --range 25

With ``--unconverged ROWS`` (a rows file of tools/safety_report.py) it examines instead
why the backup with the view of its reach (10 rad/s) leaves runs ``not_converged``:
each such run again, with the reason its judgement gives (the first failing agent's),
then every ``--every``-th of them and as many ``converging`` runs (the control) at a
``--horizon`` of 40 s, judged over its own last 5 s as the 10 s runs are.

    python tools/safety_control.py --unconverged ROWS --every 6 --horizon 40

With ``--unbounded ROWS`` it re-runs the backup's unbounded contacts among runs that
start and stay certified with turn-rate bounds (``--bounds``, ``--first`` of them).

    python tools/safety_control.py --unbounded ROWS --first 20 --bounds 1000 100 10
    python tools/safety_control.py --unbounded ROWS --first 20 --bounds 1000 --dt 1e-3 1e-4
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import safety_report as sr  # noqa: E402


def _counts(rows: list[dict[str, Any]]) -> str:
    ran = [r for r in rows if r["outcome"] != "invalid"]
    cert = [r for r in ran if r.get("certified_start")]
    return (f"{len(ran)} runs, {len(cert)} start certified; contacts"
            f" {sum(r['outcome'] == 'contact' for r in ran)} (among certified starts"
            f" {sum(r['outcome'] == 'contact' for r in cert)}); runs with filter_uncertified"
            f" {sum(r.get('uncertified', 0) > 0 for r in ran)}, with filter_infeasible"
            f" {sum(r.get('infeasible', 0) > 0 for r in ran)}; converging"
            f" {sum(r['outcome'] == 'converging' for r in ran)}")


def _judged(sweep: Any, name: str, horizon: float | None
            ) -> tuple[str, str, float, float]:
    """A basin sample under the backup with its view at 10 rad/s: the sweep's outcome,
    the judgement's reason, in words (``graph split``: an agent with no path to a leader,
    so no objective; ``turn rate``; ``radius``; the reason itself otherwise), and the
    share of the judgement window's agent-steps in which the filter changed a command
    and the least pair distance over that window less the barrier's radius r (m: 0 is a
    pair held at the barrier; both nan for a run stopped before the window)."""
    i = int(name.split("/")[1])
    job = sr.sample_job(sweep, i)
    data = sr._variant(job["scenario"], "view", 10.0)
    if horizon is not None:
        data["duration"] = horizon
    scenario, result, summary, outcome = sr.judged_run(data, name, job["classify"], True)
    conv = summary["convergence"]
    reasons = [r for a in conv.get("agents", {}).values() for r in a.get("reasons", [])]
    first = reasons[0] if reasons else ""
    kind = ("graph split" if "no path to a leader" in first else "turn rate"
            if first.startswith("turn-rate") else "radius" if first.startswith("radius")
            else first or "-")
    share = gap = math.nan
    if conv.get("window") and len(result.filter_active):
        w0, w1 = conv["window"]
        steps = round((w1 - w0) / scenario.dt) * len(result.ids)
        late = result.t > w0 + 1e-9
        share = float(result.filter_active[late].sum()) / steps
        x, y = result.x[late], result.y[late]  # the least pair distance over the window,
        gap = min(float(np.nanmin(np.hypot(x[:, i] - x[:, j], y[:, i] - y[:, j])))  # minus r
                  for i in range(x.shape[1]) for j in range(i)) - 2 * scenario.safety_radius * (
                      1.0 + sr.FILTERS["view"].margin)
    return outcome, kind, share, gap


def unconverged(rows_file: Path, every: int, horizon: float) -> None:
    sweep = sr.load_sweep(sr.BASIN)
    rows = sr.read_rows(rows_file)
    view = [r for r in rows if r["config"] == "view" and r["bound"] == 10.0]
    stuck = [r["name"] for r in view if r["outcome"] == "not_converged"]
    good = [r["name"] for r in view if r["outcome"] == "converging"]
    literal = {r["name"]: r["outcome"] for r in rows
               if r["config"] == "literal" and r["bound"] == 10.0}
    if literal:
        print(f"the same samples under the literal law (the rows'):"
              f" {dict(Counter(literal[n] for n in stuck if n in literal))}", flush=True)
    kinds = {name: _judged(sweep, name, None) for name in stuck}
    print(f"{len(stuck)} not_converged of {len(view)} runs (view auto, 10 rad/s, 10 s):"
          f" outcome on re-run {dict(Counter(o for o, _, _, _ in kinds.values()))}; reasons"
          f" {dict(Counter(k for _, k, _, _ in kinds.values()))}; over the last 5 s, the"
          f" filter active in a median {_median([f for _, _, f, _ in kinds.values()])} of"
          f" the agent-steps and the least pair distance r + (median)"
          f" {_median([g for _, _, _, g in kinds.values()])} m", flush=True)
    for label, names in (("not_converged at 10 s", stuck[::every]),
                         ("control, converging at 10 s", good[::max(1, len(good) * every
                                                              // max(1, len(stuck)))])):
        names = names[:len(stuck[::every])]
        out: Counter[str] = Counter()
        shares: dict[str, list[tuple[float, float]]] = {}
        for name in names:
            o, k, f, g = _judged(sweep, name, horizon)
            key = f"{o}" + (f" ({k})" if o == "not_converged" else "")
            out[key] += 1
            shares.setdefault(key, []).append((f, g))
        active = "; ".join(f"{key} {_median([f for f, _ in v])}, r + {_median([g for _, g in v])} m"
                           for key, v in shares.items())
        print(f"{label}: {len(names)} of them at {horizon:g} s -> {dict(out)}"
              f" (samples {', '.join(n.split('/')[1] for n in names)}); the filter"
              f" active in the last 5 s (median share of agent-steps) and the least pair"
              f" distance then: {active}", flush=True)


def _median(values: list[float]) -> str:
    got = [v for v in values if math.isfinite(v)]
    return f"{statistics.median(got):.3f}" if got else "n/a"


def unbounded(rows_file: Path, bounds: list[float], first: int,
              dts: list[float | None]) -> None:
    """The backup with its view and no bound: its first ``first`` runs that start and
    stay certified yet touch, run again with each turn-rate bound in ``bounds`` (law and
    filter alike, the backup's W = 10 rad/s unchanged) at each time step in ``dts``
    (None: the sample's own): whether the contact goes with the turn one Euler step
    can make, w dt (the same bound at a smaller dt is the control: it keeps every
    command the bound allows and makes the step's turn smaller)."""
    sweep = sr.load_sweep(sr.BASIN)
    rows = sr.read_rows(rows_file)
    touched = [r["name"] for r in rows if r["config"] == "view" and r["bound"] is None
               and r["name"].startswith("basin/") and r["outcome"] == "contact"
               and r.get("certified_start") and r.get("certified_entries")][:first]
    print(f"{len(touched)} runs of the backup with its view, no bound, that start and stay"
          f" certified and touch (samples {', '.join(n.split('/')[1] for n in touched)})")
    for dt in dts:
        for bound in bounds:
            got: Counter[str] = Counter()
            steps: set[float] = set()
            for name in touched:
                job = sr.sample_job(sweep, int(name.split("/")[1]))
                data = sr._variant(job["scenario"], "view", bound)
                if dt is not None:
                    data["dt"] = dt
                steps.add(float(data["dt"]))
                row = sr._run({"name": name, "config": "view", "bound": bound,
                               "scenario": data, "classify": job["classify"],
                               "stop_on_contact": True})
                got[row["outcome"]] += 1
            shown = ", ".join(f"{s:g}" for s in sorted(steps)) or "-"
            print(f"  bound {bound:g} rad/s, dt {shown} s ({bound * max(steps, default=0.0):g}"
                  f" rad per step at most): {dict(got)}", flush=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=160)
    p.add_argument("--range", type=float, default=25.0, dest="reach")
    p.add_argument("--unconverged", type=Path, default=None, metavar="ROWS")
    p.add_argument("--every", type=int, default=6)
    p.add_argument("--horizon", type=float, default=40.0)
    p.add_argument("--unbounded", type=Path, default=None, metavar="ROWS")
    p.add_argument("--bounds", type=float, nargs="+", default=[1000.0, 100.0, 10.0])
    p.add_argument("--first", type=int, default=20)
    p.add_argument("--dt", type=float, nargs="+", default=[None], dest="dts",
                   help="time steps for --unbounded (default: the sample's own)")
    args = p.parse_args(argv)
    if args.unbounded is not None:
        unbounded(args.unbounded, args.bounds, args.first, args.dts)
        return 0
    if args.unconverged is not None:
        unconverged(args.unconverged, args.every, args.horizon)
        return 0
    sweep = sr.load_sweep(sr.BASIN)
    for reach in (None, args.reach):
        rows = []
        for i in range(args.samples):
            job = sr.sample_job(sweep, i)
            data = sr._variant(job["scenario"], "backup", 10.0)
            if reach is not None:
                data["sensor"] = {**data["sensor"], "range": reach}
            rows.append(sr._run({"name": f"basin/{i}", "config": "backup", "bound": 10.0,
                                 "scenario": data, "classify": job["classify"],
                                 "stop_on_contact": True}))
        where = "the basin's range" if reach is None else f"range {reach:g} m"
        print(f"samples 0-{args.samples - 1}, {where}: {_counts(rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
