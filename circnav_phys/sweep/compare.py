"""Laws side by side on the same seeded starts (``circnav compare``, issue 25).

A compare file names one sweep (the design: base scenario, samples, seed, what varies,
how a run is classified) and the *entrants*, each a set of overrides of the base by
dotted path (``agents[0].law: gvf_circle``) applied on top of the sweep's own ``set``::

    description: Case 1's admissible basin, leader law swapped
    sweep: ../sweeps/case1_basin.yaml
    samples: 56            # optional: the first 56 of the design (a balanced prefix)
    entrants:
      - {name: paper}
      - {name: gvf_leader, set: {"agents[0].law": gvf_circle}}

Each entrant is run as a sweep of its own into ``OUT/<name>/`` (batched and resumable as
every sweep; its table, summary and basin figure are that sweep's), so sample i of every
entrant is the same start: the same perturbation draws of the same seed. That is checked
before anything runs: every sample's starting positions and headings must agree across
the entrants, or the comparison is refused (an entrant that changes the agents would get
other draws). Then ``compare.csv`` / ``compare.json`` hold one row per entrant (rates with
95 % Wilson intervals, time to converge, turn-rate effort, the safety filter's shares:
:func:`compare_rows`) and ``compare.png`` draws them side by side.

``safety`` (optional) is a list of safety filters (a scenario's ``safety`` block,
docs/scenario.md, with an optional ``name``): every entrant also runs once with each,
as ``<entrant>+<name>`` (default name: the filter's, e.g. ``paper+cbf``), the block set
as the scenario's ``safety`` after the entrant's own overrides (an agent's own
``safety`` block in the base still wins for that agent)::

    safety:
      - {filter: cbf}
      - {filter: backup, name: backup5, turn_rate: 5.0}

Every sample keeps its tail for the whole run (``recording.tail``, set to
:data:`WHOLE_RUN`), so that the time to converge is measured from t = 0; the tail's length
changes no outcome and no other column (a test).
"""

from __future__ import annotations

import copy
import csv
import io
import json
import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, ValidationError

from ..results.outdir import atomic_write
from ..scenario.safety import SafetyFilter
from ..validation import Issue, issues_from_pydantic, read_yaml_file
from .exec import SweepRun, run_sweep
from .load import load_sweep
from .sample import sample_scenario
from .spec import RUN_OUTCOMES, LoadedSweep, SweepError, _Model
from .stats import rate, wilson

__all__ = ["COMPARE_FILE", "WHOLE_RUN", "Compare", "CompareFilter", "Entrant", "compare_rows",
           "load_compare", "run_compare"]

COMPARE_FILE = "compare.json"
#: s: the tail every compare sample keeps (``recording.tail``): longer than any run, so
#: the tail holds the whole run (its memory is sized by the run, docs/scenario.md).
WHOLE_RUN = 1e12


class Entrant(_Model):
    """One law (or law mix) in the comparison."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$", max_length=64)]
    """Its name: the folder of its sweep under ``--out`` and its row in the table."""
    set: dict[str, Any] = Field(default_factory=dict)
    """Overrides of the base by dotted path, on top of the sweep's ``set``."""
    description: str = ""


class CompareFilter(SafetyFilter):
    """A safety filter every entrant also runs with: a scenario ``safety`` block."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$", max_length=64)] \
        | None = None
    """The suffix of its rows' names (``<entrant>+<name>``); default: ``filter``."""

    def block(self) -> dict[str, Any]:
        """The scenario's ``safety`` block: the keys given, without ``name``."""
        return self.model_dump(exclude_unset=True, exclude={"name"})


class Compare(_Model):
    """A validated compare file."""

    sweep: Annotated[str, Field(min_length=1)]
    """The sweep file (relative to the compare file): the seeded starts."""
    entrants: Annotated[list[Entrant], Field(min_length=1)]
    samples: Annotated[int, Field(ge=1)] | None = None
    """Run the first this many samples of the design (default: all)."""
    safety: list[CompareFilter] = Field(default_factory=list)
    """Filters every entrant also runs with, each as a row of its own."""
    description: str = ""

    def runs(self) -> list[tuple[str, dict[str, Any], str]]:
        """Every (name, overrides, filter) that runs: each entrant as it is, then with
        each filter of ``safety`` (its block set last)."""
        out = [(e.name, dict(e.set), "-") for e in self.entrants]
        for f in self.safety:
            out += [(f"{e.name}+{f.name or f.filter}", {**e.set, "safety": f.block()},
                     f.name or f.filter) for e in self.entrants]
        return out


def load_compare(path: str | Path, inputs: Path, samples: int | None = None
                 ) -> tuple[Compare, dict[str, LoadedSweep]]:
    """Read ``path`` and make each entrant's sweep file in ``inputs`` (then load it);
    raise :class:`SweepError` naming the entrant for anything unusable, and when the
    entrants' samples would not start from the same states. ``samples`` replaces the
    file's ``samples`` (a prefix of the design)."""
    p = Path(path)
    source = str(p)
    data = read_yaml_file(p, SweepError)
    if not isinstance(data, Mapping):
        raise SweepError([Issue("", "must be a mapping of keys")], source)
    try:
        spec = Compare.model_validate(dict(data))
    except ValidationError as exc:
        raise SweepError(issues_from_pydantic(exc, dict(data), Compare), source) from None
    if samples is not None:
        if samples < 1:
            raise SweepError([Issue("--samples", f"must be >= 1, not {samples}")], source)
        spec = spec.model_copy(update={"samples": samples})
    names = [e.name for e in spec.entrants]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise SweepError([Issue("entrants", f"names must differ; repeated: {dup}")], source)
    for k, f in enumerate(spec.safety):
        if not f.enabled:
            raise SweepError([Issue(f"safety[{k}].filter", "is none: every entrant already"
                                    " runs without a filter")], source)
    suffixes = [f.name or f.filter for f in spec.safety]
    if len(set(suffixes)) != len(suffixes):
        dup = sorted({n for n in suffixes if suffixes.count(n) > 1})
        raise SweepError([Issue("safety", f"two filters would name their rows alike"
                                f" ({dup}): give each a different name")], source)
    runs = spec.runs()
    names = [name for name, _, _ in runs]
    sweep_path = (p.parent / spec.sweep).resolve()
    base = read_yaml_file(sweep_path, SweepError)
    if not isinstance(base, Mapping) or "base" not in base:
        raise SweepError([Issue("sweep", f"{spec.sweep}: not a sweep file (no base)")], source)
    inputs.mkdir(parents=True, exist_ok=True)
    loaded: dict[str, LoadedSweep] = {}
    for k, (name, changes, _) in enumerate(runs):
        mapping = copy.deepcopy(dict(base))
        mapping["base"] = str((sweep_path.parent / str(base["base"])).resolve())
        mapping["set"] = {**dict(mapping.get("set") or {}), "recording.tail": WHOLE_RUN,
                          **changes}
        file = inputs / f"{name}.yaml"
        atomic_write(file, json.dumps(mapping, indent=1).encode())  # JSON is YAML
        try:
            loaded[name] = load_sweep(file)
        except SweepError as exc:
            where = (f"entrants[{k}]" if k < len(spec.entrants) else
                     f"safety[{(k - len(spec.entrants)) // len(spec.entrants)}]")
            raise SweepError([Issue(f"{where}({name}).{i.path}", i.message)
                              for i in exc.issues], source) from None
    first = next(iter(loaded.values()))
    n = spec.samples or first.spec.samples
    for name, sweep in loaded.items():
        if n > sweep.spec.samples:
            raise SweepError([Issue("samples", f"{n} > the sweep's {sweep.spec.samples}")],
                             source)
        for i in range(n):
            if _starts(sample_scenario(sweep, i)) != _starts(sample_scenario(first, i)):
                raise SweepError([Issue(f"entrants({name})", (
                    f"sample {i} starts elsewhere than for {names[0]!r}: an entrant may"
                    " change laws and gains, not the agents or what varies"))], source)
    return spec, loaded


def _starts(scenario: Mapping[str, Any]) -> list[tuple[Any, ...]]:
    return [(a.get("id"), tuple(a.get("position", ())), a.get("heading"))
            for a in scenario.get("agents", [])]


def _finite(values: Sequence[Any]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]


def compare_rows(runs: Mapping[str, Sequence[Mapping[str, Any]]],
                 filters: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """One row per entrant (``filters``: the safety filter each ran with, ``-`` for none):
    among the samples that ran, safe convergence and contact with their 95 % Wilson
    intervals, how the runs ended and the closest approach; ``time_to_converge`` median
    and max (s) over the converging runs that have one; the turn-rate effort, the
    mean over the runs of each run's mean |u| (rad/s) and u^2 (rad^2/s^2) per
    agent-second; and the filter's shares of the filtered agent-steps, pooled over the
    runs (active: the filter changed the command; infeasible: no command within the
    bound; uncertified: a neighbour the barrier does not certify), with the runs whose
    start was not certified (None without a filter)."""
    table = []
    for name, rows in runs.items():
        ran = [r for r in rows if r["outcome"] in RUN_OUTCOMES]
        ok = rate(rows)
        k_contact = sum(bool(r.get("contacts")) for r in ran)
        lo, hi = wilson(k_contact, len(ran))
        dist = _finite([r.get("min_distance") for r in ran])
        settle = _finite([r.get("time_to_converge") for r in ran
                          if r["outcome"] == "converging"])
        abs_u = _finite([r.get("effort_mean_abs_u") for r in ran])
        u2 = _finite([r.get("effort_mean_u2") for r in ran])
        steps = sum(r.get("filter_steps") or 0 for r in ran)
        share = {k: sum(r.get(f"filter_{k}_steps") or 0 for r in ran) / steps if steps
                 else None for k in ("active", "infeasible", "uncertified")}
        table.append({
            "entrant": name, "filter": (filters or {}).get(name, "-"), "n": ok["n"],
            "not_run": ok["not_run"],
            "converging": ok["converging"], "safe_rate": ok["rate"],
            "safe_ci95_low": ok["ci95"][0], "safe_ci95_high": ok["ci95"][1],
            "with_contact": k_contact,
            "contact_rate": k_contact / len(ran) if ran else None,
            "contact_ci95_low": lo if ran else None, "contact_ci95_high": hi if ran else None,
            "min_distance_min": min(dist) if dist else None,
            "min_distance_median": statistics.median(dist) if dist else None,
            "time_to_converge_n": len(settle),
            "time_to_converge_median": statistics.median(settle) if settle else None,
            "time_to_converge_max": max(settle) if settle else None,
            "effort_mean_abs_u": statistics.fmean(abs_u) if abs_u else None,
            "effort_mean_u2": statistics.fmean(u2) if u2 else None,
            "filter_agent_steps": steps,
            **{f"filter_{k}_share": v for k, v in share.items()},
            "filter_uncertified_starts": sum(r.get("certified_start") is False for r in ran)
            if steps else None,
            **{f"outcome:{o}": c for o, c in ok["outcomes"].items()}})
    return table


def _csv(table: Sequence[Mapping[str, Any]]) -> bytes:
    buf = io.StringIO()
    cols = list(table[0]) if table else ["entrant"]
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in table:
        w.writerow(["" if r.get(c) is None else (f"{r[c]:.6g}" if isinstance(r[c], float)
                                                 else r[c]) for c in cols])
    return buf.getvalue().encode()


def run_compare(path: str | Path, out: Path, *, workers: int | None = None,
                samples: int | None = None, progress: bool = False, figures: bool = True,
                notify: Callable[[str], None] | None = None,
                stop_requested: Callable[[], bool] | None = None
                ) -> tuple[list[dict[str, Any]], dict[str, SweepRun]]:
    """Run every entrant's sweep into ``out/<name>`` (resuming what is there), then write
    ``compare.csv``, ``compare.json`` and (``figures``) ``compare.png`` in ``out``;
    ``samples`` replaces the file's (the first that many of the design)."""
    spec, loaded = load_compare(path, out / "inputs", samples)
    filters = {name: f for name, _, f in spec.runs()}
    done: dict[str, SweepRun] = {}
    for name, sweep in loaded.items():
        if notify is not None:
            notify(f"entrant {name}: sweep into {out / name}")
        done[name] = run_sweep(sweep, out / name, workers=workers, progress=progress,
                               figures=figures, samples=spec.samples,
                               stop_requested=stop_requested)
        if done[name].interrupted or done[name].failure:
            break
    table = compare_rows({n: r.rows for n, r in done.items()}, filters)
    complete = len(done) == len(loaded) and all(r.complete for r in done.values())
    atomic_write(out / "compare.csv", _csv(table))
    summary = {"description": spec.description, "sweep": spec.sweep, "complete": complete,
               "samples": spec.samples or next(iter(loaded.values())).spec.samples,
               "entrants": {e.name: {"set": e.set, "description": e.description}
                            for e in spec.entrants},
               "safety": [f.model_dump(exclude_unset=True) for f in spec.safety],
               "table": table}
    atomic_write(out / COMPARE_FILE, (json.dumps(summary, indent=2) + "\n").encode())
    if figures and table:
        from .figures import save_compare_figure

        save_compare_figure(table, out)
    return table, done
