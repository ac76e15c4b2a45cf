"""Writing a run's result to disk: summary.json and the tables beside it.

A run returns one immutable :class:`~circnav_phys.sim.records.RunResult`; writing files
is a separate step that takes the result; every file is written to a temporary name and
renamed (:func:`~circnav_phys.results.outdir.atomic_write`), so an interrupted write
never leaves a half file behind, and is created with the permissions the user's umask
gives.

Times on the step grid are written as the shortest decimal of the same step
(:func:`~circnav_phys.sim.records.step_time`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..sim.contacts import Contact
from ..sim.records import MonitorEvent, RunResult, Switch, step_time, verdict
from .outdir import atomic_write

if TYPE_CHECKING:
    from ..analysis.convergence import Tolerances
    from ..scenario.model import Scenario

__all__ = ["convergence_summary", "summary_dict", "write_results"]

FloatArray = npt.NDArray[np.float64]


def _final(col: FloatArray) -> float:
    finite = col[np.isfinite(col)]
    return float(finite[-1]) if len(finite) else math.nan


def _num(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def summary_dict(r: RunResult, version: str, scenario: Scenario | None = None,
                 tolerances: Tolerances | None = None, outside: Sequence[str] = ()
                 ) -> dict[str, Any]:
    """The machine-readable summary (summary.json).

    With the run's ``scenario`` it carries the convergence judgement
    (:func:`circnav_phys.analysis.convergence.judge`, with ``tolerances``); without one,
    ``convergence`` says it was not judged.
    """
    agents: dict[str, Any] = {}
    tx, ty = r.target
    last_u: dict[int, float] = {}
    for k, aid in enumerate(r.ids.tolist()):
        last_u[aid] = _final(r.u[:, k])
    moving = len(r.target_path) > 0
    for k, aid in enumerate(r.ids.tolist()):
        fx, fy = _final(r.x[:, k]), _final(r.y[:, k])
        if moving:  # about the target where it was when the agent was last seen
            seen = np.flatnonzero(np.isfinite(r.x[:, k]))
            tx, ty = ((float(r.target_path[seen[-1], 0]), float(r.target_path[seen[-1], 1]))
                      if len(seen) else (math.nan, math.nan))
        radius = math.hypot(fx - tx, fy - ty)
        desired = r.desired_radius.get(aid, math.nan)
        lead = r.sync_leader.get(aid)
        entry: dict[str, Any] = {
            "role": r.roles[k],
            "final_position": [_num(fx), _num(fy)],
            "final_radius": _num(radius),
            "desired_radius": _num(desired),
            "final_radius_error": _num(radius - desired),
            "final_turn_rate": _num(last_u[aid]),
            "present_at_end": bool(np.isfinite(r.x[-1, k])),
        }
        if r.roles[k] == "follower":
            entry["sync_leader"] = lead
            entry["turn_rate_sync_error"] = (
                _num(last_u[aid] - last_u[lead]) if lead is not None else None
            )
        if aid in r.turn_limit_binds:
            entry["turn_limit_binds"] = r.turn_limit_binds[aid]
        if aid in r.effort:  # issue 25's turn-rate effort: integral of |u| dt, u^2 dt, time
            entry["effort"] = {k: _num(v) for k, v in r.effort[aid]._asdict().items()}
        agents[str(aid)] = entry
    kinds = ("singular_A", "barrier_breach", "leader_saturation", "nonfinite")
    monitors: dict[str, int] = {}
    first: dict[str, dict[str, Any] | None] = {}
    optional = ("no_path", "entry_refused", "filter_infeasible", "filter_uncertified")
    # and every other kind the run logged (neighbour_unseen...): none is left out
    others = tuple(k for k in dict.fromkeys(m.kind for m in r.monitors)
                   if k not in kinds + optional)
    for kind in kinds + optional + others:
        hits = [m for m in r.monitors if m.kind == kind]
        if kind in kinds or hits:
            monitors[kind] = len(hits)
            first[kind] = ({"t": step_time(hits[0].t, r.dt), "agent": hits[0].agent,
                            "detail": hits[0].detail} if hits else None)
    v = verdict(r)
    moved = ({"target_final_position": [_num(float(c)) for c in r.target_path[-1]]}
             if moving else {})
    convergence = convergence_summary(r, scenario, tolerances, outside)
    return {
        "verdict": {"safety": v.safety, "convergence": convergence["verdict"],
                    "text": v.text},
        "convergence": convergence,
        "status": r.status,
        **({"reason": r.reason} if r.reason else {}),
        "contacts": len(r.contacts),
        "contact_mode": r.contact_mode,
        "min_distance": _num(r.min_distance),
        "min_distance_time": _num(r.min_distance_time),
        "safety_distance": 2 * r.safety_radius,
        "first_contact_time": r.contacts[0].start if r.contacts else None,
        "switches": len(r.switches),
        "monitors": monitors,
        "monitors_first": first,
        "agents": agents,
        **moved,
        "duration_simulated": step_time(r.duration_simulated, r.dt),
        "dt": _num(r.dt),
        "wall_time": r.wall_time,
        "scenario": {"name": r.scenario_name, "sha256": r.scenario_digest},
        "checks": _checks_summary(r.checks),
        **({"safety": dict(r.safety)} if r.safety else {}),
        "version": version,
    }


def convergence_summary(r: RunResult, scenario: Scenario | None,
                        tolerances: Tolerances | None = None, outside: Sequence[str] = ()
                        ) -> dict[str, Any]:
    """summary.json's ``convergence``: :func:`circnav_phys.analysis.convergence.judge` as a
    mapping; ``not_judged`` without a scenario, or with the error if the judgement
    could not be made (it never costs the run's other results)."""
    if scenario is None:
        return {"verdict": "not_judged", "text": "NOT JUDGED: no scenario given with the"
                " result"}
    from ..analysis.convergence import judge  # imports scipy: only when it is needed

    try:
        return judge(r, scenario, tolerances, outside).as_dict(r.dt)
    except Exception as exc:  # noqa: BLE001 - reported, like a check that cannot be made
        return {"verdict": "not_judged", "text": f"NOT JUDGED: the judgement failed"
                f" ({type(exc).__name__}: {exc})", "error": f"{type(exc).__name__}: {exc}"}


def _checks_summary(report: Mapping[str, Any]) -> dict[str, Any] | None:
    """The verdict of the t = 0 conditions and the counted ones that fail; the values of
    every condition are in ``circnav check --json`` (too long for 20,000 agents here)."""
    if not report:
        return None
    if "error" in report:
        return {"error": str(report["error"])}
    conds = [(ag["id"], c) for ag in report["agents"] for c in ag["conditions"]]
    conds += [(None, c) for c in report.get("leader_pairs", [])]
    counted = [(aid, c) for aid, c in conds if c.get("counted", True)]
    return {"all_hold": bool(report["all_hold"]), "counted": len(counted),
            "failed": [{"agent": aid, "condition": c["name"]} for aid, c in counted
                       if not c["holds"]]}


def _csv(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row])
    return buf.getvalue().encode()


def write_results(r: RunResult, out: Path, version: str, scenario: Scenario | None = None,
                  tolerances: Tolerances | None = None) -> list[Path]:
    """Write summary.json, trajectory.npz, contacts.csv, monitors.csv, switches.csv.

    ``scenario`` and ``tolerances`` go to :func:`summary_dict` (the convergence
    judgement). Returns the paths written. Figures are drawn separately
    (:mod:`circnav_phys.figures.run`).
    """
    out.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    arrays: dict[str, Any] = dict(t=r.t, x=r.x, y=r.y, gamma=r.gamma, u=r.u, ids=r.ids,
                                  out_neighbour=r.out_neighbour)
    if len(r.target_path):
        arrays["target"] = r.target_path  # (T, 2): a moving target's positions
    if len(r.filter_active):
        arrays["filter_active"] = r.filter_active  # (T,): the filter's changes (issue 22)
    np.savez_compressed(buf, **arrays)
    files = {
        "trajectory.npz": buf.getvalue(),
        "contacts.csv": _csv(Contact._fields, r.contacts),
        "monitors.csv": _csv(MonitorEvent._fields,
                             [m._replace(t=step_time(m.t, r.dt)) for m in r.monitors]),
        "switches.csv": _csv(Switch._fields,
                             [w._replace(t=step_time(w.t, r.dt)) for w in r.switches]),
        "summary.json": (json.dumps(summary_dict(r, version, scenario, tolerances), indent=2,
                                    sort_keys=False) + "\n").encode(),
    }
    written = []
    for name, data in files.items():  # summary last: its presence marks a finished write
        atomic_write(out / name, data)
        written.append(out / name)
    return written
