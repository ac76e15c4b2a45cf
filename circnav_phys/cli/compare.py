"""The ``circnav compare`` command: laws side by side on the same seeded starts
(:func:`~circnav_phys.sweep.compare.run_compare`), one resumable sweep per entrant.

Exit codes: 0 every entrant's samples finished; 2 invalid input (the compare file, an
entrant's overrides, starts that would differ between entrants, ``--workers``), nothing
run; 3 interrupted (the finished samples are kept: rerun to resume); 4 failed for a reason
outside the input (a worker died, an output could not be written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .sweep import EXIT_FAILED, stop_on_signals

__all__ = ["compare_command"]

EXIT_OK, EXIT_INVALID, EXIT_STOPPED = 0, 2, 3


def compare_command(args: argparse.Namespace) -> int:
    """``circnav compare``; returns the exit code."""
    from ..sweep.compare import run_compare
    from ..sweep.spec import SweepError

    def say(message: str) -> None:
        if not args.quiet:
            print(message, file=sys.stderr)

    if args.workers is not None and args.workers < 1:
        print("circnav compare: --workers must be >= 1", file=sys.stderr)
        return EXIT_INVALID
    with stop_on_signals() as stop:
        try:
            table, runs = run_compare(args.compare, Path(args.out), workers=args.workers,
                                      figures=not args.no_figures, notify=say,
                                      stop_requested=stop)
        except SweepError as exc:
            print(exc, file=sys.stderr)
            return EXIT_INVALID
    for row in table:
        low, high = row["safe_ci95_low"], row["safe_ci95_high"]
        interval = f"[{low:.3f}, {high:.3f}]" if low is not None else "[-]"
        say(f"{row['entrant']}: {row['converging']}/{row['n']} converging"
            f" {interval}, {row['with_contact']} with contact")
    if any(r.interrupted for r in runs.values()):
        say("circnav compare: interrupted; rerun with the same --out to resume")
        return EXIT_STOPPED
    if any(r.failure for r in runs.values()) or not all(r.complete for r in runs.values()):
        return EXIT_FAILED
    return EXIT_OK
