"""Write the measured part of docs/laws.md from ``circnav compare`` runs (issue 25).

Every number between the ``measured`` markers of docs/laws.md is produced here by running
the compare files under scenarios/compare/ (their seeded sweeps); nothing is typed by hand.
Two sections: *quick* (the first QUICK_SAMPLES samples of each compare: what CI reruns)
and *full* (each file's own ``samples``). The text around them is written by hand.

    python tools/laws_report.py                  # run both, rewrite both sections
    python tools/laws_report.py --check          # rerun both, exit 1 if either is stale
    python tools/laws_report.py --quick [--check]  # the quick section only (CI)

Runs go to a temporary directory, one worker per ``--workers`` (default 1).
"""

from __future__ import annotations

import argparse
import difflib
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "laws.md"
COMPARES = ("case1.yaml", "lone_leader.yaml")
#: samples per compare in the quick section (*choice*: two cells of Case 1's design per
#: entrant would be 56; 8 keeps CI's share to about a minute on a loaded 2-core machine)
QUICK_SAMPLES = 8


def _fmt(x: Any, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def _table(name: str, rows: list[dict[str, Any]], samples: int) -> list[str]:
    lines = [f"`scenarios/compare/{name}`, first {samples} samples:", "",
             "| entrant | runs | converging | 95 % Wilson | with contact | 95 % Wilson |"
             " closest approach min / median (m) | other outcomes |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        others = ", ".join(f"{k.split(':', 1)[1]} {v}" for k, v in r.items()
                           if k.startswith("outcome:") and v and k != "outcome:converging")
        lines.append(
            f"| {r['entrant']} | {r['n']} | {r['converging']} |"
            f" [{_fmt(r['safe_ci95_low'])}, {_fmt(r['safe_ci95_high'])}] |"
            f" {r['with_contact']} |"
            f" [{_fmt(r['contact_ci95_low'])}, {_fmt(r['contact_ci95_high'])}] |"
            f" {_fmt(r['min_distance_min'], 2)} / {_fmt(r['min_distance_median'], 2)} |"
            f" {others or '-'} |")
    return [*lines, ""]


def section(quick: bool, workers: int) -> str:
    """The measured section's text (markdown), from fresh compare runs."""
    from circnav_phys.sweep.compare import load_compare, run_compare

    out: list[str] = []
    with tempfile.TemporaryDirectory(prefix="laws-report-") as tmp:
        for name in COMPARES:
            path = ROOT / "scenarios" / "compare" / name
            spec, loaded = load_compare(path, Path(tmp) / "probe" / name)
            n = QUICK_SAMPLES if quick else (spec.samples or
                                             next(iter(loaded.values())).spec.samples)
            table, runs = run_compare(path, Path(tmp) / name, workers=workers, samples=n,
                                      figures=False)
            if not all(r.complete for r in runs.values()):
                raise SystemExit(f"laws_report: {name} did not finish")
            out += _table(name, table, n)
    return "\n".join(out).rstrip() + "\n"


def _markers(kind: str) -> tuple[str, str]:
    return (f"<!-- measured:{kind} begin (tools/laws_report.py writes this) -->",
            f"<!-- measured:{kind} end -->")


def _replace(doc: str, kind: str, body: str) -> str:
    begin, end = _markers(kind)
    if begin not in doc or end not in doc:
        raise SystemExit(f"laws_report: {DOC} has no {begin!r} ... {end!r} section")
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{body}{end}{tail}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if docs/laws.md is stale")
    p.add_argument("--quick", action="store_true", help="the quick section only")
    p.add_argument("--workers", type=int, default=1)
    args = p.parse_args(argv)
    doc = DOC.read_text()
    new = doc
    for kind in (("quick",) if args.quick else ("quick", "full")):
        new = _replace(new, kind, section(kind == "quick", args.workers))
    if args.check:
        if new != doc:
            sys.stdout.writelines(difflib.unified_diff(
                doc.splitlines(True), new.splitlines(True), "docs/laws.md", "fresh run"))
            print("laws_report: docs/laws.md is stale: run python tools/laws_report.py",
                  file=sys.stderr)
            return 1
        print("laws_report: docs/laws.md matches a fresh run")
        return 0
    DOC.write_text(new)
    print(f"laws_report: wrote {DOC}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
