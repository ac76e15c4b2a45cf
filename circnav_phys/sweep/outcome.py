"""One sample, run and classified: what a worker does with a job from
:func:`~circnav_phys.sweep.sample.sample_job`.

Outcomes, in order of precedence (thresholds in :class:`~circnav_phys.sweep.spec.Classify`;
the convergence verdicts are :func:`circnav_phys.analysis.convergence.judge`'s over the last
``classify.window`` seconds, docs/convergence.md):

- ``contact``: any contact episode (two disks closer than 2 R_s);
- ``diverged``: the run stopped on a non-finite command or position;
- ``error``: the run stopped for another reason, or the sample raised; ``invalid``: not
  a valid scenario (the loader's message is kept); neither is a run, and both are
  excluded from the rates' denominators;
- ``singular_passage``: no contact, ran to the end, but some follower's |A| came below
  the sample's ``monitors.singular_A`` at some step: the trajectory after it depends on
  rounding, so whatever it did later is not counted as success;
- ``not_converged``: an agent outside its tolerance somewhere in the window, its
  out-neighbour changed in it, or an agent that cannot be judged (no desired radius);
- ``slow_escape``: within tolerance over the window, but an error is growing, |A| is
  below ``a_fraction |A*|``, or V is below the Euler step's boundary (it cannot
  converge);
- ``not_judged``: no contact, ran to the end, and judged on safety only: some agent's
  law states no objective and the scenario gives it no ``desired_radius`` (issue 21), so
  nothing says what it should converge to; a run, never a success;
- ``converging``: no contact, and every agent converging by all of those tests.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ..scenario.model import ScenarioError, scenario_from_mapping
from .spec import Classify

if TYPE_CHECKING:
    from ..analysis.convergence import Tolerances
    from ..sim.records import RunResult

__all__ = ["EXTRA_COLUMNS", "classify", "convergence_columns", "effort_columns",
           "final_errors", "rehearse", "run_batch", "run_sample"]

#: Columns issue 25's comparison reads (:func:`effort_columns`), None where not measured.
EXTRA_COLUMNS = ("time_to_converge", "effort_mean_abs_u", "effort_mean_u2", "filter_steps",
                 "filter_active_steps", "filter_infeasible_steps", "filter_uncertified_steps")


#: The convergence verdict of a completed run without contact -> the sweep outcome.
_BY_VERDICT = {"converging": "converging", "singular_passage": "singular_passage",
               "slow_escape": "slow_escape", "not_converged": "not_converged",
               "not_judged": "not_converged"}


def classify(summary: Mapping[str, Any]) -> tuple[str, str]:
    """The outcome of a finished run from its summary (summary.json's fields, with the
    convergence judgement made with the sweep's thresholds), and why."""
    if summary["contacts"]:
        return "contact", f"{summary['contacts']} contact(s), first at" \
                          f" t = {summary['first_contact_time']:.4g} s"
    if summary["status"] == "diverged":
        return "diverged", summary["reason"]
    if summary["status"] != "completed":
        return "error", f"run {summary['status']}: {summary['reason']}"
    convergence = summary["convergence"]
    outcome = _BY_VERDICT.get(convergence["verdict"], "error")
    if convergence["verdict"] == "not_judged" and convergence.get("safety_only"):
        outcome = "not_judged"
    return outcome, "" if outcome == "converging" else convergence["text"]


def convergence_columns(convergence: Mapping[str, Any]) -> dict[str, Any]:
    """The row's summary of the judgement's evidence (None where nothing applies):
    ``window_start`` (s), ``first_singular_time`` (s, earliest over the followers),
    ``min_margin_over_boundary`` (min over paper followers of V - V(eq) minus the Euler
    step's boundary: negative means below it), ``min_A_over_A_star`` (min |A| / |A*|)."""
    followers = [a for a in (convergence.get("agents") or {}).values()
                 if a.get("role") == "follower"]

    def least(values: list[float | None]) -> float | None:
        finite = [v for v in values if v is not None and math.isfinite(v)]
        return min(finite) if finite else None

    window = convergence.get("window") or [None]
    return {
        "convergence": convergence.get("verdict"),
        "window_start": window[0],
        "first_singular_time": least([a.get("first_singular") for a in followers]),
        "min_margin_over_boundary": least([
            a["margin"] - a["boundary"] for a in followers
            if a.get("margin") is not None and a.get("boundary") is not None]),
        "min_A_over_A_star": least([
            a["min_abs_A"] / abs(a["A_star"]) for a in followers
            if a.get("min_abs_A") is not None and a.get("A_star")]),
    }


def effort_columns(result: RunResult, summary: Mapping[str, Any], tail: float,
                   tolerances: Tolerances, outcome: str) -> dict[str, Any]:
    """``time_to_converge`` (s; a ``converging`` run whose tail covers it, else None),
    ``effort_mean_abs_u`` (rad/s) and ``effort_mean_u2`` (rad^2/s^2) per agent-second
    (:mod:`circnav_phys.analysis.settling`), and the safety filter's agent-step counts
    (``summary.json`` ``safety``; None without a filter)."""
    from ..analysis.settling import mean_effort, time_to_converge

    abs_u, u2 = mean_effort(result)
    safety = summary.get("safety") or {}
    return {
        "time_to_converge": time_to_converge(result, tolerances, tail)
        if outcome == "converging" else None,
        "effort_mean_abs_u": abs_u, "effort_mean_u2": u2,
        **{f"filter_{k}": safety.get(k) for k in
           ("steps", "active_steps", "infeasible_steps", "uncertified_steps")}}


def final_errors(summary: Mapping[str, Any]) -> tuple[float, float]:
    """Largest |final radius error| (m) and |turn-rate error| (rad/s) against each present
    agent's objective (issue 21: a follower's turn rate against its path's leader only
    where its objective synchronises with it, against the objective's rate where it gives
    one; an agent with no objective has no error to count); NaN (never within tolerance)
    where one is undefined for an agent that has it. A summary without the judgement's
    objectives: every radius error, and every follower against its leader."""
    judged = (summary.get("convergence") or {}).get("agents") or {}
    worst_r = worst_u = 0.0
    for aid, a in summary["agents"].items():
        if not a["present_at_end"]:
            continue
        objective = (judged.get(aid) or {}).get("objective")
        if objective is not None and objective["source"] == "none":
            continue
        e = a["final_radius_error"]
        worst_r = max(worst_r, math.inf if e is None else abs(e))
        if objective is None or objective["sync_leader"]:
            if a["role"] == "follower":
                s = a.get("turn_rate_sync_error")
                worst_u = max(worst_u, math.inf if s is None else abs(s))
        elif objective["turn_rate"] is not None:
            u = a["final_turn_rate"]
            worst_u = max(worst_u, math.inf if u is None else abs(u - objective["turn_rate"]))
    return worst_r, worst_u


def _begin(job: Mapping[str, Any]) -> tuple[dict[str, Any], Any]:
    """A sample's row before its run: validated and checked. Returns (the row, the
    scenario to run, or None when the row is final: ``invalid``, or ``error`` if the
    check raised)."""
    from ..analysis.checks import check_scenario

    row: dict[str, Any] = {"index": job["index"], "outcome": "error", "message": "",
                           **{f"param:{k}": v for k, v in job["params"].items()}}
    for key in ("seed", "status", "admissible", "failed_conditions", "contacts",
                "min_distance", "min_distance_time", "first_contact_time", "first_monitor",
                "first_monitor_time", "first_monitor_agent", "max_radius_error",
                "max_turn_rate_error", "duration_simulated", "singular_A_threshold",
                "convergence", "window_start", "first_singular_time",
                "min_margin_over_boundary", "min_A_over_A_star", "configuration",
                "certified_start", "certified_entries", *EXTRA_COLUMNS):
        row[key] = None
    row["seed"] = job["scenario"].get("seed")
    try:
        scenario = scenario_from_mapping(job["scenario"], source=f"sample {job['index']}")
    except ScenarioError as exc:
        row["outcome"] = "invalid"
        row["message"] = "; ".join(f"{i.path}: {i.message}" for i in exc.issues)
        return row, None
    row["configuration"] = scenario.configuration()
    try:
        report = check_scenario(scenario)
        row["admissible"] = bool(report["all_hold"])
        row["failed_conditions"] = " ".join(
            [f"{a['id']}:{c['name']}" for a in report["agents"] for c in a["conditions"]
             if c["counted"] and not c["holds"]]
            + [f"leaders:{c['name']}" for c in report["leader_pairs"]
               if c["counted"] and not c["holds"]]
            + [f"run:{c['name']}" for c in report["run_conditions"]
               if c["counted"] and not c["holds"]])
    except Exception as exc:  # noqa: BLE001 - a failing sample is an outcome, not a crash
        row["message"] = f"{type(exc).__name__}: {exc}"
        return row, None
    return row, scenario


def _finish(row: dict[str, Any], job: Mapping[str, Any], scenario: Any, result: Any) -> None:
    """The row's outcome and columns from the run's result."""
    from ..results.summary import summary_dict
    from ..version import version

    try:
        thresholds = Classify.model_validate(job["classify"])
        summary = summary_dict(result, version(), scenario, thresholds.tolerances())
        row["outcome"], row["message"] = classify(summary)
        row["singular_A_threshold"] = scenario.monitors.singular_A
        row.update(convergence_columns(summary["convergence"]))
        firsts = [m for m in result.monitors if m.kind not in ("no_path",)] or list(result.monitors)
        row.update(
            status=summary["status"], contacts=summary["contacts"],
            min_distance=summary["min_distance"], min_distance_time=summary["min_distance_time"],
            first_contact_time=summary["first_contact_time"],
            first_monitor=firsts[0].kind if firsts else None,
            first_monitor_time=firsts[0].t if firsts else None,
            first_monitor_agent=firsts[0].agent if firsts else None,
            duration_simulated=summary["duration_simulated"])
        worst_r, worst_u = final_errors(summary)
        # issue 22: every pair the filter sensed at the start had h >= 0 (None unfiltered)
        row["certified_start"] = (summary.get("safety") or {}).get("certified_start")
        # ... and every pair that came into the filter's view later had h >= 0 too
        row["certified_entries"] = (summary.get("safety") or {}).get("certified_entries")
        row["max_radius_error"] = worst_r if math.isfinite(worst_r) else None
        row["max_turn_rate_error"] = worst_u if math.isfinite(worst_u) else None
        row.update(effort_columns(result, summary, scenario.recording.tail,
                                  thresholds.tolerances(), row["outcome"]))
    except Exception as exc:  # noqa: BLE001 - a failing sample is an outcome, not a crash
        row["outcome"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc}"


def run_sample(job: Mapping[str, Any]) -> dict[str, Any]:
    """Validate, check and run one sample; never raises (an exception is its outcome)."""
    from ..sim.world import simulate

    start = time.perf_counter()
    row, scenario = _begin(job)
    if scenario is not None:
        try:
            result = simulate(scenario, stop_on_contact=bool(job["stop_on_contact"]))
        except Exception as exc:  # noqa: BLE001 - a failing sample is an outcome, not a crash
            row["outcome"] = "error"
            row["message"] = f"{type(exc).__name__}: {exc}"
        else:
            _finish(row, job, scenario, result)
    row["wall_time"] = time.perf_counter() - start
    return row


def run_batch(jobs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Samples of one sweep run together (sim.batch.simulate_batch): the rows
    :func:`run_sample` gives each, in order, except ``wall_time``: each row's own
    the batch's wall time shared equally over its samples. Never raises;
    if the batched run itself raises, every sample of it is run alone instead (so a
    sample that fails says why in its own row, as alone)."""
    from ..sim.batch import simulate_batch

    if not jobs:
        return []
    start = time.perf_counter()
    begun = [_begin(job) for job in jobs]
    runs = [k for k, (_, scenario) in enumerate(begun) if scenario is not None]
    stop = {bool(jobs[k]["stop_on_contact"]) for k in runs}
    try:
        if len(stop) > 1:
            raise ValueError("a batch of samples with and without stop_on_contact")
        results = simulate_batch([begun[k][1] for k in runs], stop_on_contact=stop.pop()
                                 if stop else False)
    except Exception:  # noqa: BLE001 - the samples, alone, say what failed
        return [run_sample(job) for job in jobs]
    rows = [row for row, _ in begun]
    for k, result in zip(runs, results, strict=True):
        _finish(rows[k], jobs[k], begun[k][1], result)
    share = (time.perf_counter() - start) / len(jobs)
    for row in rows:
        row["wall_time"] = share
    return rows


#: Steps each sample of a rehearsal (:func:`rehearse`) runs: every stage of a step is
#: called, the run's start and end included.
REHEARSAL_STEPS = 3


def rehearse(jobs: Sequence[Mapping[str, Any]]) -> None:
    """Do once, in this process, what a worker's first batch pays before its samples'
    own work (issue 23: 0.6-0.8 s of CPU per worker, docs/performance.md, *Sweep
    overhead outside the step*): import the modules a sample's check, run and summary
    import, and load their compiled kernels, the batch's included (compiling what the
    on-disk cache lacks), by running the first two of ``jobs`` for
    :data:`REHEARSAL_STEPS` steps each (as a batch if two; the rows are discarded);
    and import ``scipy.optimize``, which the judgement of a run long enough to be judged
    imports (the Euler step's boundary). Local workers forked after it inherit all of
    it. Never raises: a sample's own problem is said in its row when it really runs."""
    short: list[dict[str, Any]] = []
    for job in jobs[:2]:
        try:
            dt = scenario_from_mapping(job["scenario"], source="rehearsal").dt
        except Exception:  # noqa: BLE001 - invalid: its row says why when it runs
            continue
        short.append({**job, "scenario": {**job["scenario"],
                                          "duration": REHEARSAL_STEPS * dt}})
    try:
        import scipy.optimize  # noqa: F401 - imported here so that no worker imports it
    except ImportError:  # pragma: no cover - scipy is a dependency
        pass
    if len(short) > 1:
        run_batch(short)
    elif short:
        run_sample(short[0])
