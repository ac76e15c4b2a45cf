"""A sweep's outputs: the table (Parquet, CSV without pyarrow), ``sweep_summary.json``
with success rates and Wilson intervals (:mod:`circnav_phys.sweep.stats`), and the
figures (drawn by :mod:`circnav_phys.sweep.figures`)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from ..results.outdir import atomic_write
from .figures import save_sweep_figures
from .spec import OUTCOMES, Classify, LoadedSweep
from .stats import rate, split_by_admissible

__all__ = ["Outputs", "columns", "rate", "summarize", "write_outputs", "write_table"]

TABLE_PARQUET = "samples.parquet"
TABLE_CSV = "samples.csv"
SUMMARY_FILE = "sweep_summary.json"


def columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Column order: index, outcome, parameters, then the rest alphabetically."""
    names = sorted({k for r in rows for k in r})
    params = [n for n in names if n.startswith("param:")]
    first = [n for n in ("index", "outcome", "message") if n in names]
    return first + params + [n for n in names if n not in first and n not in params]


def write_table(rows: Sequence[Mapping[str, Any]], out: Path) -> Path:
    """One row per sample, by index: Parquet if pyarrow is installed, else CSV."""
    cols = columns(rows)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float)
                                                     else r[c]) for c in cols])
        (out / TABLE_PARQUET).unlink(missing_ok=True)
        atomic_write(out / TABLE_CSV, buf.getvalue().encode())
        return out / TABLE_CSV
    data = {c: [_cell(r.get(c)) for r in rows] for c in cols}
    table = pa.table({c: pa.array(v) if _uniform(v) else pa.array([None if x is None else
                                                                   str(x) for x in v])
                      for c, v in data.items()})
    sink = io.BytesIO()
    pq.write_table(table, sink)
    atomic_write(out / TABLE_PARQUET, sink.getvalue())
    return out / TABLE_PARQUET


def _cell(v: Any) -> Any:
    return v


def _uniform(values: Sequence[Any]) -> bool:
    """One Arrow type fits every non-null value (ints and floats mix as floats)."""
    kinds = {bool if isinstance(v, bool) else (float if isinstance(v, int | float) else type(v))
             for v in values if v is not None}
    return len(kinds) <= 1


def summarize(sweep: LoadedSweep, rows: Sequence[Mapping[str, Any]], *, complete: bool,
              execution: Mapping[str, Any], files: Mapping[str, str],
              prefix: int | None = None) -> dict[str, Any]:
    """The content of ``sweep_summary.json``; ``prefix`` is how many of the design's
    samples it covers (the first ones; all by default)."""
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    by_level: dict[str, list[dict[str, Any]]] = {}
    for axis in sweep.axes:
        col = f"param:{axis.name}"
        by_level[axis.name] = [
            {"value": v, **split_by_admissible([r for r in rows if r.get(col) == v])}
            for v in axis.values]
    cells = []
    if 2 <= len(sweep.axes):
        a, b = sweep.axes[0], sweep.axes[1]
        for va in a.values:
            for vb in b.values:
                sel = [r for r in rows if r.get(f"param:{a.name}") == va
                       and r.get(f"param:{b.name}") == vb]
                cells.append({a.name: va, b.name: vb, **rate(sel)})
    first_monitors: dict[str, int] = {}
    for r in rows:
        if r.get("first_monitor"):
            first_monitors[r["first_monitor"]] = first_monitors.get(r["first_monitor"], 0) + 1
    configurations: dict[str, int] = {}
    for r in rows:
        if r.get("configuration"):
            configurations[r["configuration"]] = configurations.get(r["configuration"], 0) + 1
    spec = sweep.spec
    return {
        "sweep": {"file": sweep.source, "sha256": sweep.digest, "base": str(sweep.base_path),
                  "samples": spec.samples, "prefix": spec.samples if prefix is None else prefix,
                  "seed": spec.seed, "n_cells": sweep.n_cells,
                  "set": spec.set, "stop_on_contact": spec.stop_on_contact},
        "complete": complete,
        "finished": len(rows),
        "configurations": configurations,
        "outcomes": counts,
        "success": split_by_admissible(rows),
        "thresholds": _thresholds(spec.classify, rows),
        "by_level": by_level,
        "heatmap": cells,
        "first_monitor": first_monitors,
        "execution": dict(execution),
        "wall_time_total": sum(r.get("wall_time") or 0.0 for r in rows),
        "files": dict(files),
    }


def _thresholds(c: Classify, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The outcomes' rules in words, with the sweep's thresholds (docs/performance.md)."""
    singular = sorted({r["singular_A_threshold"] for r in rows
                       if r.get("singular_A_threshold") is not None})
    window = (f"over the last {c.window:g} s of the run (the convergence judgement,"
              " docs/convergence.md)")
    return {
        "contact": "any contact episode: centres closer than 2 R_s at any time (exact"
                   " over each straight step)",
        "diverged": "the run stopped on a non-finite command or position",
        "singular_passage": "no contact and ran to the end, but some follower's |A| came"
                            " below the sample's monitors.singular_A at some step"
                            f" (thresholds in these samples: {singular or 'none ran'}): the"
                            " trajectory after it depends on rounding, so its later outcome"
                            " is not counted as success",
        "not_converged": f"no contact, ran to the end, and {window} some agent's |radius"
                         f" error| > {c.radius_tolerance} m or follower's |u_i - u_leader|"
                         f" > {c.turn_rate_tolerance} rad/s at some sample, an out-neighbour"
                         " changed, or an agent could not be judged (no desired radius)",
        "slow_escape": f"no contact, ran to the end, within those tolerances {window},"
                       " but an error is growing (its least-squares trend over the window"
                       " reaches the tolerance within the run's duration), or min |A| <"
                       f" {c.a_fraction} |A*|, or V - V(eq) is below the Euler step's"
                       " boundary (V never rises, so it cannot converge)",
        "converging": f"no contact, ran to the end, and {window} every agent's |radius"
                          f" error| <= {c.radius_tolerance} m and every follower's |u_i -"
                          f" u_leader| <= {c.turn_rate_tolerance} rad/s at every sample,"
                          f" no error growing, min |A| >= {c.a_fraction} |A*| and V above"
                          " the Euler step's boundary",
        "not_judged": "no contact, ran to the end, judged on safety only: some agent's law"
                      " states no objective and the scenario gives it no desired_radius"
                      " (docs/convergence.md); a run, never a success",
        "invalid": "the perturbed sample is not a valid scenario (e.g. overlapping"
                   " disks); not a run",
        "error": "the sample raised, or stopped for another reason; not a run",
        "rates": "converging / runs, where runs are converging, contact, diverged,"
                 " singular_passage, slow_escape, not_converged and not_judged (invalid and error"
                 " excluded), with 95 % Wilson score intervals",
        "admissible": "circnav check at t = 0: every counted condition of the theorems"
                      " holds (docs/conditions.md)",
    }


class Outputs(NamedTuple):
    """What :func:`write_outputs` wrote."""

    files: list[Path]
    """The table, the figures drawn and ``sweep_summary.json``."""
    figure_error: str | None
    """Why the figures could not be drawn (the other files are written regardless)."""


def write_outputs(sweep: LoadedSweep, out: Path, rows: Sequence[Mapping[str, Any]], *,
                  complete: bool, figures: bool, execution: Mapping[str, Any],
                  prefix: int | None = None) -> Outputs:
    """Table, figures, then ``sweep_summary.json`` (last: it names the others).

    A figure that cannot be drawn does not cost the summary: the error is returned and
    recorded in it (``figure_error``).
    """
    written = [write_table(rows, out)]
    figure_error = None
    if figures and rows:
        try:
            written += save_sweep_figures(sweep, rows, out)
        except Exception as exc:  # noqa: BLE001 - reported; the summary still matters more
            figure_error = f"{type(exc).__name__}: {exc}"
    files = {p.stem: p.name for p in written}
    summary = summarize(sweep, rows, complete=complete, execution=execution, files=files,
                        prefix=prefix)
    if figure_error is not None:
        summary["figure_error"] = figure_error
    atomic_write(out / SUMMARY_FILE, (json.dumps(summary, indent=2, default=str) + "\n")
                  .encode())
    written.append(out / SUMMARY_FILE)
    return Outputs(written, figure_error)
