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
95 % Wilson intervals) and ``compare.png`` draws them side by side.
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
from ..validation import Issue, issues_from_pydantic, read_yaml_file
from .exec import SweepRun, run_sweep
from .load import load_sweep
from .sample import sample_scenario
from .spec import RUN_OUTCOMES, LoadedSweep, SweepError, _Model
from .stats import rate, wilson

__all__ = ["COMPARE_FILE", "Compare", "Entrant", "compare_rows", "load_compare",
           "run_compare"]

COMPARE_FILE = "compare.json"


class Entrant(_Model):
    """One law (or law mix) in the comparison."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$", max_length=64)]
    """Its name: the folder of its sweep under ``--out`` and its row in the table."""
    set: dict[str, Any] = Field(default_factory=dict)
    """Overrides of the base by dotted path, on top of the sweep's ``set``."""
    description: str = ""


class Compare(_Model):
    """A validated compare file."""

    sweep: Annotated[str, Field(min_length=1)]
    """The sweep file (relative to the compare file): the seeded starts."""
    entrants: Annotated[list[Entrant], Field(min_length=1)]
    samples: Annotated[int, Field(ge=1)] | None = None
    """Run the first this many samples of the design (default: all)."""
    description: str = ""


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
    sweep_path = (p.parent / spec.sweep).resolve()
    base = read_yaml_file(sweep_path, SweepError)
    if not isinstance(base, Mapping) or "base" not in base:
        raise SweepError([Issue("sweep", f"{spec.sweep}: not a sweep file (no base)")], source)
    inputs.mkdir(parents=True, exist_ok=True)
    loaded: dict[str, LoadedSweep] = {}
    for k, entrant in enumerate(spec.entrants):
        mapping = copy.deepcopy(dict(base))
        mapping["base"] = str((sweep_path.parent / str(base["base"])).resolve())
        mapping["set"] = {**dict(mapping.get("set") or {}), **entrant.set}
        file = inputs / f"{entrant.name}.yaml"
        atomic_write(file, json.dumps(mapping, indent=1).encode())  # JSON is YAML
        try:
            loaded[entrant.name] = load_sweep(file)
        except SweepError as exc:
            raise SweepError([Issue(f"entrants[{k}]({entrant.name}).{i.path}", i.message)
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


def compare_rows(runs: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """One row per entrant: safe convergence and contact among the samples that ran,
    each with its 95 % Wilson interval, how the runs ended, and the closest approach."""
    table = []
    for name, rows in runs.items():
        ran = [r for r in rows if r["outcome"] in RUN_OUTCOMES]
        ok = rate(rows)
        k_contact = sum(bool(r.get("contacts")) for r in ran)
        lo, hi = wilson(k_contact, len(ran))
        dist = _finite([r.get("min_distance") for r in ran])
        table.append({
            "entrant": name, "n": ok["n"], "not_run": ok["not_run"],
            "converging": ok["converging"], "safe_rate": ok["rate"],
            "safe_ci95_low": ok["ci95"][0], "safe_ci95_high": ok["ci95"][1],
            "with_contact": k_contact,
            "contact_rate": k_contact / len(ran) if ran else None,
            "contact_ci95_low": lo if ran else None, "contact_ci95_high": hi if ran else None,
            "min_distance_min": min(dist) if dist else None,
            "min_distance_median": statistics.median(dist) if dist else None,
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
    done: dict[str, SweepRun] = {}
    for name, sweep in loaded.items():
        if notify is not None:
            notify(f"entrant {name}: sweep into {out / name}")
        done[name] = run_sweep(sweep, out / name, workers=workers, progress=progress,
                               figures=figures, samples=spec.samples,
                               stop_requested=stop_requested)
        if done[name].interrupted or done[name].failure:
            break
    table = compare_rows({n: r.rows for n, r in done.items()})
    complete = len(done) == len(loaded) and all(r.complete for r in done.values())
    atomic_write(out / "compare.csv", _csv(table))
    summary = {"description": spec.description, "sweep": spec.sweep, "complete": complete,
               "samples": spec.samples or next(iter(loaded.values())).spec.samples,
               "entrants": {e.name: {"set": e.set, "description": e.description}
                            for e in spec.entrants}, "table": table}
    atomic_write(out / COMPARE_FILE, (json.dumps(summary, indent=2) + "\n").encode())
    if figures and table:
        from .figures import save_compare_figure

        save_compare_figure(table, out)
    return table, done
