"""Measure the safety filter (issue 14) and write docs/safety.md.

The same runs twice, literal law and filtered law (``safety: {filter: cbf}``, every
other setting as the file has it): the basin study of Case 1's admissible variant
(scenarios/sweeps/case1_basin.yaml, its 1,000 samples, each sample's scenario exactly
as ``circnav sweep`` builds it, outcomes classified as the sweep classifies them) and
the paper's verbatim Cases 1-4 (scenarios/paper/). Every number in the report is
produced here; nothing is typed by hand.

    python tools/safety_report.py            # run everything, write docs/safety.md
    python tools/safety_report.py --check    # rerun, fail (exit 1) if it is stale
    python tools/safety_report.py --quick    # the first 70 basin samples; print only

Runs go to a process pool (``--workers``, default 2).
"""

from __future__ import annotations

import argparse
import copy
import difflib
import itertools
import json
import math
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from circnav_phys import __version__  # noqa: E402
from circnav_phys.results.summary import summary_dict  # noqa: E402
from circnav_phys.scenario.model import (  # noqa: E402
    ScenarioError,
    load_scenario,
    scenario_from_mapping,
)
from circnav_phys.scenario.safety import SafetyFilter, describe  # noqa: E402
from circnav_phys.sim.world import simulate  # noqa: E402
from circnav_phys.sweep.load import load_sweep  # noqa: E402
from circnav_phys.sweep.outcome import classify, final_errors  # noqa: E402
from circnav_phys.sweep.sample import sample_job  # noqa: E402
from circnav_phys.sweep.spec import Classify  # noqa: E402
from circnav_phys.sweep.stats import wilson  # noqa: E402
from circnav_phys.sweep.store import LEGACY_OUTCOMES  # noqa: E402

BASIN = ROOT / "scenarios" / "sweeps" / "case1_basin.yaml"
PAPER = ROOT / "scenarios" / "paper"
REPORT = ROOT / "docs" / "safety.md"
#: The filters measured: the collision cone with the scenario block's defaults
#: (docs/scenario.md: neighbours straight, the published construction's assumption),
#: the same with each neighbour's sensed turn rate held (``neighbour_motion: turning``)
#: and with half shares; and the turning-circle backup (issue 22) with half shares (its
#: construction: the two agents' halves add up to the pair's condition), turning right
#: (against Case 1's anticlockwise circulation: docs/safety.md) at W = 10 rad/s, stated
#: so that it is the same W with and without the law's bound; and the same backup with
#: the view that covers its reach (``range: auto``, issue 22: every agent within the
#: backup's reach read exactly, the law's sensing unchanged).
FILTERS = {"straight": SafetyFilter(filter="cbf"),
           "turning": SafetyFilter(filter="cbf", neighbour_motion="turning"),
           "half": SafetyFilter(filter="cbf", share="half"),
           "backup": SafetyFilter(filter="backup", share="half", turn_rate=10.0),
           "view": SafetyFilter(filter="backup", share="half", turn_rate=10.0,
                                range="auto")}
LABELS = {"literal": "literal law", "straight": "cone, neighbours straight",
          "turning": "cone, neighbours turning",
          "half": "cone, neighbours straight, half shares",
          "backup": "backup, right at 10 rad/s, half shares",
          "view": "backup as before, view auto"}
CONFIGS = ("literal", *FILTERS)
CASES = [
    ("case1_static", "Case 1, Table 1 verbatim"),
    ("case2_switching", "Case 2, switching graph"),
    ("case3_entry", "Case 3, agent 5 enters at 1 s"),
    ("case4_two_leaders", "Case 4, Table 2 verbatim"),
    ("case4_two_leaders_corrected", "Case 4, leader 2's heading corrected"),
]
#: The basin is run as published (no turn-rate bound: the filter's command is unbounded
#: too) and with a stated bound on every agent, law and filter alike. A choice: 10 rad/s
#: is about three times Case 1's formation turn rate (omega_l = 3.5 rad/s), and a turn
#: of 0.01 rad per step of 1 ms, where the Euler step follows the filter's continuous-
#: time condition closely; without a bound the filter may ask for 10^6 rad/s, which one
#: Euler step turns into an arbitrary heading.
BOUNDS: tuple[float | None, ...] = (None, 10.0)
QUICK = 70  # basin samples of --quick: a balanced prefix (the design has 28 cells)


def _variant(data: dict[str, Any], config: str, bound: float | None) -> dict[str, Any]:
    """The scenario with a filter (or explicitly without: ``literal``) and, if
    ``bound``, the turn-rate bound of every agent."""
    out = copy.deepcopy(data)
    out["safety"] = FILTERS[config].model_dump() if config in FILTERS else {"filter": "none"}
    if bound is not None:
        out["max_turn_rate"] = {"leader": bound, "follower": bound}
    return out


def judged_run(data: dict[str, Any], name: str, thresholds: dict[str, Any],
               stop_on_contact: bool) -> tuple[Any, Any, dict[str, Any], str]:
    """The scenario ``data`` run and judged as the sweep judges it: (scenario, result,
    summary, outcome). Raises ScenarioError for a scenario the model refuses."""
    scenario = scenario_from_mapping(data, source=name)
    result = simulate(scenario, stop_on_contact=stop_on_contact)
    tolerances = Classify.model_validate(thresholds).tolerances()
    summary = summary_dict(result, __version__, scenario, tolerances)
    outcome, _ = classify(summary)
    return scenario, result, summary, outcome


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows a ``--rows`` file holds, outcomes written before the rename (issue 21)
    read as now."""
    rows = [json.loads(line) for line in path.read_text().splitlines() if line]
    for r in rows:
        r["outcome"] = LEGACY_OUTCOMES.get(r["outcome"], r["outcome"])
    return rows


def _run(job: dict[str, Any]) -> dict[str, Any]:
    """One run: its outcome (the sweep's classification) and the filter's record."""
    try:
        _, _, summary, outcome = judged_run(job["scenario"], job["name"], job["classify"],
                                            job["stop_on_contact"])
    except ScenarioError:  # a sample whose disks overlap at t = 0: the sweep's "invalid"
        return {"name": job["name"], "config": job["config"], "bound": job["bound"],
                "outcome": "invalid"}
    worst_r, _ = final_errors(summary)
    safety = summary.get("safety") or {}
    return {"name": job["name"], "config": job["config"], "bound": job["bound"],
            "outcome": outcome, "contacts": summary["contacts"],
            "first_contact": summary["first_contact_time"],
            "min_distance": summary["min_distance"], "status": summary["status"],
            "convergence": summary["convergence"]["verdict"],
            "radius_error": worst_r if math.isfinite(worst_r) else None,
            "steps": safety.get("steps", 0), "active": safety.get("active_steps", 0),
            "infeasible": safety.get("infeasible_steps", 0),
            "uncertified": safety.get("uncertified_steps", 0),
            "mean_change": safety.get("mean_abs_change", 0.0),
            "max_change": safety.get("max_abs_change", 0.0),
            "first_infeasible": (safety.get("first_infeasible") or {}).get("t"),
            "certified_start": safety.get("certified_start"),
            "certified_entries": safety.get("certified_entries"),
            "uncertified_entries": safety.get("uncertified_entries"),
            "first_uncertified_entry": (safety.get("first_uncertified_entry")
                                        or {}).get("t"),
            "configuration": safety.get("configuration", "")}


#: The order the runs are made in, so that a measurement cut short (``--rows``) has the
#: issue's aim first: the backup at 10 rad/s with the view of its reach and (the
#: control) with the sensor's 15 m, the paper's cases, the literal law beside
#: it, the two cones, then every one of these without a bound, and the half-share cone
#: (not in issue 22's plan) last. Consecutive runs without a bound are made interleaved,
#: sample by sample across their columns, so that a measurement cut short there has the
#: same prefix of the basin in each.
ORDER: list[tuple[str, float | None]] = [
         ("view", 10.0), ("backup", 10.0), ("cases", None), ("literal", 10.0), ("straight", 10.0),
         ("turning", 10.0), ("view", None), ("backup", None), ("literal", None),
         ("straight", None), ("turning", None), ("half", 10.0), ("half", None)]


def _jobs(n_basin: int) -> list[dict[str, Any]]:
    sweep = load_sweep(BASIN)
    samples = [sample_job(sweep, i) for i in range(n_basin)]
    default = Classify().model_dump()
    cases = [(key, load_scenario(PAPER / f"{key}.yaml").model_dump()) for key, _ in CASES]
    jobs: list[dict[str, Any]] = []
    unbounded: list[str] = []

    def basin(i: int, config: str, bound: float | None) -> None:
        jobs.append({"name": f"basin/{i}", "config": config, "bound": bound,
                     "scenario": _variant(samples[i]["scenario"], config, bound),
                     "classify": samples[i]["classify"], "stop_on_contact": True})

    for config, bound in ORDER:
        if config == "cases":
            for key, data in cases:
                for c in CONFIGS:
                    jobs.append({"name": f"case/{key}", "config": c, "bound": None,
                                 "scenario": _variant(data, c, None),
                                 "classify": default, "stop_on_contact": False})
        elif bound is not None:
            for i in range(n_basin):
                basin(i, config, bound)
        elif config not in unbounded:  # a run of consecutive unbounded columns at once
            at = ORDER.index((config, bound))
            unbounded = [c for c, b in itertools.takewhile(
                lambda e: e[1] is None and e[0] != "cases", ORDER[at:])]
            for i in range(n_basin):
                for c in unbounded:
                    basin(i, c, None)
    return jobs


def _key(row: dict[str, Any]) -> tuple[str, str, float | None]:
    return row["name"], row["config"], row["bound"]


def _pct(k: int, n: int) -> str:
    if n == 0:
        return "n/a"
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {k / n:.3f} [{lo:.3f}, {hi:.3f}]"


def _g(v: float | None, digits: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{digits}g}"


def _column(rs: list[dict[str, Any]]) -> dict[str, str]:
    """One configuration's cells of the basin table ("not measured" without rows)."""
    if not rs:
        return {key: "not measured" for _, key in ROWS} | {"rate": "nan"}
    ran = [r for r in rs if r["outcome"] not in ("invalid", "error")]
    contact = sum(r["outcome"] == "contact" for r in ran)
    safe = sum(r["outcome"] == "converging" for r in ran)
    outcomes: dict[str, int] = {}
    for r in ran:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    errs = [r["radius_error"] for r in ran if r["outcome"] != "contact"
            and r["radius_error"] is not None]
    steps = sum(r["steps"] for r in ran)

    def share(key: str) -> str:
        if not steps:
            return "-"
        return (f"{sum(r[key] for r in ran) / steps:.2e} of agent-steps, in"
                f" {sum(r[key] > 0 for r in ran)} runs")

    feasible = [r for r in ran if r["infeasible"] == 0]
    certified = [r for r in feasible if r["uncertified"] == 0]
    started = [r for r in ran if r.get("certified_start")]
    # rows measured before issue 22's entries were recorded have no certified_entries
    recorded = all("certified_entries" in r for r in ran)
    entered = [r for r in ran if r.get("certified_entries")]

    def contacts_in(group: list[dict[str, Any]]) -> str:
        return f"{sum(r['outcome'] == 'contact' for r in group)} of {len(group)}"

    return {
        "runs": f"{len(ran)} ({len(rs) - len(ran)})",
        "contact": _pct(contact, len(ran)),
        "safe": _pct(safe, len(ran)),
        "outcomes": ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items())),
        "active": share("active"),
        "infeasible": share("infeasible"),
        "uncertified": share("uncertified"),
        "feasible": contacts_in(feasible) if steps else "-",
        "certified": contacts_in(certified) if steps else "-",
        "started": (f"{len(started)} of {len(ran)}" if steps else "-"),
        "started_contact": contacts_in(started) if steps else "-",
        "started_safe": (_pct(sum(r["outcome"] == "converging" for r in started),
                              len(started)) if steps else "-"),
        "entered": (f"{len(entered)} of {len(ran)}" if recorded else "not recorded")
        if steps else "-",
        "entered_contact": (contacts_in(entered) if recorded else "not recorded")
        if steps else "-",
        "entered_safe": (_pct(sum(r["outcome"] == "converging" for r in entered),
                              len(entered)) if recorded else "not recorded")
        if steps else "-",
        "change": (f"mean {sum(r['mean_change'] * r['steps'] for r in ran) / steps:.3g},"
                   f" largest {max(r['max_change'] for r in ran):.3g}" if steps else "-"),
        "error": (f"median {statistics.median(errs):.3g} m; {sum(e <= 0.5 for e in errs)}"
                  f" of {len(errs)} within 0.5 m" if errs else "-"),
        "rate": str(contact / len(ran)) if ran else "nan",
    }


ROWS = [
    ("runs (samples not run: disks overlapping at t = 0)", "runs"),
    ("contact rate [95 % Wilson]", "contact"),
    ("safe convergence (converging) [95 % Wilson]", "safe"),
    ("outcomes", "outcomes"),
    ("filter active (command changed)", "active"),
    ("filter_infeasible", "infeasible"),
    ("filter_uncertified (a neighbour sensed inside the barrier)", "uncertified"),
    ("contacts among runs without filter_infeasible", "feasible"),
    ("contacts among runs without either", "certified"),
    ("runs starting certified (every sensed pair h >= 0 at t = 0)", "started"),
    ("contacts among runs starting certified", "started_contact"),
    ("safe convergence among runs starting certified", "started_safe"),
    ("runs staying certified (every pair h >= 0 when it entered the filter's view)",
     "entered"),
    ("contacts among runs staying certified", "entered_contact"),
    ("safe convergence among runs staying certified", "entered_safe"),
    ("turn-rate change, filtered - law's (rad/s)", "change"),
    ("final radius error (max over agents), runs without contact", "error"),
]


def _basin_rows(rows: list[dict[str, Any]]) -> list[str]:
    if not rows:
        return ["Not measured: the measurement stopped before these runs."]
    cols = {c: _column([r for r in rows if r["config"] == c]) for c in CONFIGS}
    head = ["| | " + " | ".join(LABELS[c] for c in CONFIGS) + " |",
        "|---|" + "---|" * len(CONFIGS)]
    body = [f"| {label} | " + " | ".join(cols[c][key] for c in CONFIGS) + " |"
            for label, key in ROWS]
    lit = float(cols["literal"]["rate"])
    ratios = []
    for c in FILTERS:
        f = float(cols[c]["rate"])
        if math.isnan(f) or math.isnan(lit):
            ratios.append(f"{LABELS[c]}: not measured")
        else:
            ratios.append(f"{LABELS[c]} {lit / f:.3g}x" if f > 0 else
                          f"{LABELS[c]}: no contact")
    return head + body + ["", "Contact rate of the literal law over the filtered law's:"
                          f" {'; '.join(ratios)}."]
def _aim(basin: list[dict[str, Any]]) -> list[str]:
    """Issue 22's aim on the basin, configuration by configuration: no contact among the
    runs that start certified (every sensed pair h >= 0), the runs that do not counted
    apart, and the safe-convergence rate beside the literal law's, whatever it is."""
    out = []
    for bound in BOUNDS:
        part = [r for r in basin if r["bound"] == bound and r["outcome"] != "invalid"]
        lit = [r for r in part if r["config"] == "literal"]
        lit_safe = sum(r["outcome"] == "converging" for r in lit)
        where = "no bound" if bound is None else f"bound {bound:g} rad/s"
        for c in FILTERS:
            fil = [r for r in part if r["config"] == c]
            if not fil:
                out.append(f"- {where}, {LABELS[c]}: not measured (see the note above).")
                continue
            started = [r for r in fil if r.get("certified_start")]
            rest = [r for r in fil if not r.get("certified_start")]
            s_c = sum(r["outcome"] == "contact" for r in started)
            r_c = sum(r["outcome"] == "contact" for r in rest)
            safe = sum(r["outcome"] == "converging" for r in fil)
            stay = ""
            if all("certified_entries" in r for r in fil):
                kept = [r for r in fil if r.get("certified_entries")]
                k_c = sum(r["outcome"] == "contact" for r in kept)
                stay = (f"; among the {len(kept)} that also stay certified (every pair"
                        f" h >= 0 when it entered the filter's view): {k_c} (aim: 0,"
                        f" {'met' if k_c == 0 else 'not met'}), among the"
                        f" {len(fil) - len(kept)} that do not: "
                        f"{sum(r['outcome'] == 'contact' for r in fil) - k_c}")
            out.append(
                f"- {where}, {LABELS[c]}: contacts among the {len(started)} runs that start"
                f" certified: {s_c} ({'0, as the aim asks' if s_c == 0 else 'not 0'});"
                f" among the {len(rest)} that do not: {r_c}{stay}; safe convergence"
                f" {_pct(safe, len(fil))} against the literal law's"
                f" {_pct(lit_safe, len(lit))}.")
    return out


def _view_control(basin: list[dict[str, Any]]) -> list[str]:
    """Issue 22's control of the backup's residual contacts, sample by sample: of the
    runs with the sensor's sightings (``backup``) that start certified and end in
    contact, how many had a pair enter the filter's view uncertified before the
    contact, and how the same samples end with the view of the backup's reach
    (``view``), the law's sensing unchanged."""
    out = []
    for bound in BOUNDS:
        part = [r for r in basin if r["bound"] == bound]
        near = {r["name"]: r for r in part if r["config"] == "backup"}
        wide = {r["name"]: r for r in part if r["config"] == "view"}
        hit = [r for r in near.values() if r["outcome"] == "contact"
               and r.get("certified_start") and "certified_entries" in r]
        both = [r for r in hit if r["name"] in wide]
        if not both:
            continue
        before = [r for r in both if not r["certified_entries"]
                  and r.get("first_uncertified_entry") is not None
                  and r["first_contact"] is not None
                  and r["first_uncertified_entry"] <= r["first_contact"]]
        outcomes: dict[str, int] = {}
        for r in both:
            o = wide[r["name"]]["outcome"]
            outcomes[o] = outcomes.get(o, 0) + 1
        where = "no bound" if bound is None else f"bound {bound:g} rad/s"
        out.append(
            f"- Control ({where}): of the {len(both)} runs of {LABELS['backup']} that start"
            f" certified and end in contact (measured in both columns), {len(before)} had a"
            " pair enter the filter's view with h < 0 at or before the first contact; the"
            f" same samples with {LABELS['view']}: "
            + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items())) + ".")
    return out


def _case_rows(rows: list[dict[str, Any]]) -> list[str]:
    out = ["| case | law | contacts (first, s) | min distance (m) | convergence |"
           " final radius error (m) | filter active / infeasible / uncertified"
           " (agent-steps) | turn-rate change mean / largest (rad/s) |",
           "|---|---|---|---|---|---|---|---|"]
    for key, title in CASES:
        for config in CONFIGS:
            r = next((r for r in rows if r["name"] == f"case/{key}" and r["config"] == config),
                     None)
            if r is None:
                out.append(f"| {title} | {LABELS[config]} | not measured | | | | | |")
                continue
            first = f" ({_g(r['first_contact'], 4)})" if r["contacts"] else ""
            if config in FILTERS:
                filt = (f"{r['active']} / {r['infeasible']} / {r['uncertified']} of"
                        f" {r['steps']}")
                change = f"{r['mean_change']:.3g} / {r['max_change']:.3g}"
                law = LABELS[config]
            else:
                filt, change, law = "-", "-", "literal"
            out.append(f"| {title} | {law} | {r['contacts']}{first} |"
                       f" {_g(r['min_distance'], 4)} | {r['convergence']} |"
                       f" {_g(r['radius_error'])} | {filt} | {change} |")
    return out


def _completeness(basin: list[dict[str, Any]], cases: list[dict[str, Any]],
                  n_basin: int) -> list[str]:
    """A paragraph saying which runs of the plan are missing (a measurement cut short:
    ``--rows`` keeps what finished), or nothing when every run was made."""
    missing = []
    for config, bound in ORDER:
        if config == "cases":
            if len(cases) < len(CASES) * len(CONFIGS):
                missing.append(f"the paper's cases ({len(cases)} of"
                               f" {len(CASES) * len(CONFIGS)} runs)")
            continue
        got = sum(r["config"] == config and r["bound"] == bound for r in basin)
        if got < n_basin:
            where = "no bound" if bound is None else f"bound {bound:g} rad/s"
            missing.append(f"{LABELS[config]}, {where} ({got} of {n_basin} samples)")
    if not missing:
        return []
    return ["**Incomplete measurement.** Runs were made in the order of `ORDER` in the"
            " tool (the unbounded columns interleaved, sample by sample) and the"
            " measurement stopped before the end; what is not measured is"
            " marked so, and a column of fewer samples is a prefix of the basin (not a"
            " random subset): " + "; ".join(missing) + ".", ""]


def build_report(rows: list[dict[str, Any]], n_basin: int) -> str:
    basin = [r for r in rows if r["name"].startswith("basin/")]
    cases = [r for r in rows if r["name"].startswith("case/")]
    configs = " and ".join(f"`{describe('paper', f)}`" for f in FILTERS.values())
    lines = [
        "# The safety filter, measured",
        "",
        "Generated by `python tools/safety_report.py` (do not edit; `--check` fails when"
        " this file differs from a fresh run). The construction, its assumptions and what"
        " it promises: [Construction](#construction) below.",
        "",
        f"*Literal law*: `law: paper` as published. *Filtered law*: {configs}: the"
        " scenario block `safety: {filter: cbf}` with its defaults (rate 1/s, margin"
        " 0.02, neighbours straight, whole shares), with `neighbour_motion: turning`, and"
        " with `share: half`; and `safety: {filter: backup, share: half, turn_rate: 10}`"
        " (the turning-circle backup, turning right), with the sensor's sightings and"
        " with `range: auto` (its view the backup's reach, the law's sensing unchanged);"
        " every other setting as the file has"
        " it. The turn-rate bound the filter works in is the scenario's `max_turn_rate`:"
        " none in these files, so the filter's command is unbounded, as the published"
        " law's is; the basin is also run with a stated bound on every agent (the literal"
        " law is then the published law clipped to it).",
        "",
        f"## Basin of Case 1's admissible variant ({n_basin} samples)",
        "",
        "scenarios/sweeps/case1_basin.yaml: each sample's scenario exactly as `circnav"
        " sweep` builds it (10 s, ideal sensing, stop at the first contact), classified as"
        " the sweep classifies it (docs/convergence.md). Rates are over the runs, with 95 %"
        " Wilson score intervals; the filter's counts are agent-steps of all runs.",
        "",
        *_completeness(basin, cases, n_basin),
    ]
    for bound in BOUNDS:
        part = [r for r in basin if r["bound"] == bound]
        lines += [
            "### As published: no turn-rate bound" if bound is None else
            f"### Every agent's turn rate bounded by {bound:g} rad/s (law and filter)",
            "",
            *_basin_rows(part),
            "",
        ]
    lines += ["### Against the issue's aim", "", *_aim(basin), *_view_control(basin), ""]
    lines += [
        "## The paper's verbatim cases",
        "",
        "scenarios/paper/, 10 s each, judged with the default tolerances (docs/"
        "convergence.md); the runs go on after a contact.",
        "",
        *_case_rows(cases),
        "",
    ]
    return "\n".join(lines) + "\n"


#: docs/safety.md is this tool's output down to this line, and written by hand after it
#: (the construction, its assumptions, what it promises): --check compares the first part.
MARKER = "<!-- generated above by tools/safety_report.py; written by hand below -->"


def _generated(text: str) -> str:
    return text.partition(MARKER)[0]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true",
                   help="fail if docs/safety.md differs from a fresh run")
    p.add_argument("--quick", action="store_true",
                   help=f"the first {QUICK} basin samples only; print, do not write")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--rows", type=Path, default=None,
                   help="keep the measured rows in this file (one JSON row a line, written"
                   " as each run finishes); the runs it already holds are not made again"
                   " (not with --check)")
    p.add_argument("--from-rows", action="store_true",
                   help="with --rows: build the report from the file's rows only, making"
                   " no run (what is missing is reported as not measured)")
    args = p.parse_args(argv)
    n_basin = QUICK if args.quick else load_sweep(BASIN).spec.samples
    keep = args.rows is not None and not args.check
    rows = []
    if keep and args.rows.exists():
        rows = read_rows(args.rows)
    if not (keep and args.from_rows):
        done = {_key(r) for r in rows}
        jobs = [j for j in _jobs(n_basin) if _key(j) not in done]
        print(f"running {len(jobs)} runs...", file=sys.stderr)
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for k, row in enumerate(pool.map(_run, jobs, chunksize=4), start=1):
                rows.append(row)
                if keep:
                    with args.rows.open("a") as f:
                        f.write(json.dumps(row) + "\n")
                if k % 500 == 0:
                    print(f"  {k} of {len(jobs)}", file=sys.stderr, flush=True)
    text = build_report(rows, n_basin)
    if args.quick and not args.check:
        print(text)
        return 0
    existing = REPORT.read_text() if REPORT.exists() else ""
    if args.check:
        committed = _generated(existing)
        if args.quick:
            committed = _quick_part(committed)
            text = _quick_part(text)
        if committed != text:
            diff = difflib.unified_diff(committed.splitlines(), text.splitlines(),
                                        "committed", "fresh", lineterm="", n=0)
            print("docs/safety.md is stale:\n" + "\n".join(list(diff)[:60]),
                  file=sys.stderr)
            return 1
        print("docs/safety.md is up to date" + (" (cases only: --quick)" if args.quick
                                                 else ""), file=sys.stderr)
        return 0
    REPORT.write_text(text + MARKER + existing.partition(MARKER)[2])
    print(f"wrote {REPORT.relative_to(ROOT)}", file=sys.stderr)
    return 0


def _quick_part(text: str) -> str:
    """What --check --quick compares: everything but the basin section (its numbers
    need the full 1,000 samples)."""
    head, _, rest = text.partition("## Basin")
    _, _, tail = rest.partition("## The paper's verbatim cases")
    return head + tail


if __name__ == "__main__":
    sys.exit(main())
