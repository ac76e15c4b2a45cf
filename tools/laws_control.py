"""The control behind docs/laws.md's reading of the Case 1 starts whose outcome differs
between leader laws (issue 25): each such start rerun under each leader law, with the
judgement's evidence per follower, and reruns with the leader's heading changed by a
rounding-sized amount.

    python tools/laws_control.py                 # samples 14 17 29 32 38 39 43
    python tools/laws_control.py 14 43 --nudge 1e-9 3e-9 1e-7

For every (sample, law): the outcome, and per follower ``margin`` (V - V(eq) at the end),
the Euler step's ``boundary`` where the judgement uses it (None where it does not) and
the largest turn-rate error over the window (rad/s). With ``--nudge``, each run is
repeated with the leader's starting heading changed by each amount (rad): the outcome
and the first contact's time. With ``--leader T``, the leader's path alone over the first T
seconds of each sample under each law: its largest |r - R| and how far its position gets
from the paper leader's (recorded every 10 steps).
"""

from __future__ import annotations

import argparse
import copy
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAWS = ("paper", "gvf_circle", "lgvf")


def _run(mapping: dict, classify: dict) -> tuple[str, str, dict]:
    from circnav_phys.results.summary import summary_dict
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate
    from circnav_phys.sweep.outcome import classify as outcome_of
    from circnav_phys.sweep.spec import Classify

    tol = Classify.model_validate(classify).tolerances()
    scenario = scenario_from_mapping(mapping)
    summary = summary_dict(simulate(scenario, stop_on_contact=True), "control", scenario,
                           tol)
    outcome, message = outcome_of(summary)
    evidence = {aid: (a.get("margin"), a.get("boundary"),
                      (a.get("turn_rate_error") or {}).get("max"))
                for aid, a in summary["convergence"]["agents"].items()
                if a.get("role") == "follower"}
    return outcome, message, evidence


def _fmt(v: float | None) -> str:
    return "None" if v is None else f"{v:.4g}"


def _leader_paths(loaded: dict, i: int, duration: float) -> None:
    import numpy as np

    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate
    from circnav_phys.sweep.sample import sample_job

    paths = {}
    for law in LAWS:
        mapping = sample_job(loaded[law], i)["scenario"]
        mapping.update(duration=duration, recording={"every": 10})
        r = simulate(scenario_from_mapping(mapping))
        radius = r.desired_radius[int(r.ids[0])]
        paths[law] = np.column_stack([r.x[:, 0], r.y[:, 0]])
        gap = float(np.nanmax(np.hypot(*(paths[law] - paths["paper"]).T)))
        err = float(np.nanmax(np.abs(np.hypot(r.x[:, 0], r.y[:, 0]) - radius)))
        print(f"sample {i} {law}: leader max |r - R| {err:.3g} m over 0-{duration:g} s,"
              f" max distance from the paper leader {gap:.3g} m", flush=True)


def main(argv: list[str] | None = None) -> int:
    from circnav_phys.sweep.compare import load_compare
    from circnav_phys.sweep.sample import sample_job

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("samples", nargs="*", type=int, default=[14, 17, 29, 32, 38, 39, 43])
    p.add_argument("--nudge", nargs="*", type=float, default=[])
    p.add_argument("--leader", type=float, default=None, metavar="T")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        _, loaded = load_compare(ROOT / "scenarios" / "compare" / "case1.yaml", Path(tmp))
    for i in args.samples:
        if args.leader is not None:
            _leader_paths(loaded, i, args.leader)
            continue
        for law in LAWS:
            job = sample_job(loaded[law], i)
            outcome, message, evidence = _run(job["scenario"], job["classify"])
            per = "; ".join(f"follower {a}: margin {_fmt(m)}, boundary {_fmt(b)}, max"
                            f" turn-rate error {_fmt(e)}" for a, (m, b, e) in evidence.items())
            print(f"sample {i} {law}: {outcome} ({message[:90]}) | {per}", flush=True)
            for nudge in args.nudge:
                mapping = copy.deepcopy(job["scenario"])
                mapping["agents"][0]["heading"] += nudge
                o, m, _ = _run(mapping, job["classify"])
                print(f"    leader heading {nudge:+g} rad: {o} ({m[:70]})", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
