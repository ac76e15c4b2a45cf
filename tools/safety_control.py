"""The control behind docs/safety.md's reading of the backup's contacts (issue 22): the
basin's first samples with the backup filter at 10 rad/s, at the basin's sensing range
(15 m) and at one above the backup's reach r + 2 (v_i + v_j) / W (21.3 m for the basin's
fastest pair), everything else equal. Prints the counts; writes nothing.

    python tools/safety_control.py --samples 160 --range 25
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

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


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=160)
    p.add_argument("--range", type=float, default=25.0, dest="reach")
    args = p.parse_args(argv)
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
