"""The ``circnav`` command.

Exit codes are listed in each subcommand's help (``_RUN_EPILOG``, ``_CHECK_EPILOG`` and
the sweep parser's epilog) and in docs/cli.md.

Heavy modules (numpy, pydantic, pymunk, matplotlib) are imported inside the commands, so
a Ctrl-C while they load ends the command quietly with exit 3, as at any other moment.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from .common import (
    DEFAULT_OUT,
    EXIT_CONTACT,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_STOPPED,
    EXIT_WRITE,
    _emit,
)
from .run import run_command

__all__ = ["main"]

_DESCRIPTION = ("circnav: run multi-agent circumnavigation scenarios on pymunk disks and"
                " check the paper's theorem conditions.")
_RUN_EPILOG = f"""\
exit codes:
  0   completed without contact (SAFE)
  1   completed with contacts (UNSAFE)
  2   invalid scenario or usage, or --out holds another scenario's results (see --force)
  3   stopped early: diverged, aborted, or interrupted (Ctrl-C, SIGTERM)
  +4  added when a figure could not be drawn (4, 5 or 7); every other output is written
  {EXIT_OUTPUT}  --out cannot be used: not a directory, not writable, a symlink loop, or in
      use by another run (checked before simulating)
  {EXIT_WRITE}  the results could not be written (e.g. disk full); the verdict is printed

example:
  circnav run scenarios/paper/case1_static.yaml --out case1 --animate
"""
_CHECK_EPILOG = """\
exit codes:
  0   every counted condition holds
  1   some counted condition fails
  2   invalid scenario or usage
  3   interrupted (Ctrl-C)

example:
  circnav check scenarios/paper/case1_admissible.yaml --json
"""
_LAWS_EPILOG = """\
exit codes:
  0   every law listed could be loaded
  1   an installed package's law could not be loaded, or is shadowed (listed)

A scenario may also name a law by import path: law: "package.module:function".
"""

#: What each contact mode makes of a contact, for the report (docs/physics.md).
def _parser() -> argparse.ArgumentParser:
    from ..version import version

    p = argparse.ArgumentParser(
        prog="circnav", description=_DESCRIPTION,
        epilog="Run 'circnav COMMAND --help' for a command's options, exit codes and an"
               " example.")
    p.add_argument("--version", action="version", version=f"circnav {version()}")
    sub = p.add_subparsers(dest="command", required=True)
    raw = argparse.RawDescriptionHelpFormatter
    run = sub.add_parser("run", help="run a scenario; writes results and figures",
                         description="Run a scenario and write its results and figures"
                                     " into --out;\nthe last line on stderr is the verdict.",
                         epilog=_RUN_EPILOG, formatter_class=raw)
    run.add_argument("scenario", nargs="?", help="scenario YAML (default: bundled default)")
    run.add_argument("--out", default=None, help=f"output directory (default ./{DEFAULT_OUT})")
    run.add_argument("--quiet", action="store_true",
                     help="no progress, report or verdict on stderr (errors still)")
    run.add_argument("--force", action="store_true",
                     help="replace the results of another scenario in --out")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--checkpoint", type=_checkpoint_seconds, default=60.0,
                     metavar="SECONDS",
                     help="on a long run, write the results so far (status running) to"
                          " --out every SECONDS of wall time, so a killed run loses at most"
                          " that much (default 60; 0: never)")
    run.add_argument("--animate", action="store_true",
                     help="also write animation.gif (and .mp4 where ffmpeg exists)")
    check = sub.add_parser("check", help="check the theorems' conditions at t = 0",
                           description="Evaluate every condition of the paper's theorems at"
                                       " t = 0 (docs/conditions.md).",
                           epilog=_CHECK_EPILOG, formatter_class=raw)
    check.add_argument("scenario", help="scenario YAML to check")
    check.add_argument("--json", action="store_true", help="machine-readable output")
    sweep = sub.add_parser(
        "sweep", help="Monte-Carlo sweep of a base scenario (resumable)",
        description="Run a sweep's samples into --out (rerun to resume), or replay one.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="exit codes:\n"
               "  0  every sample asked for finished (--replay: completed without contact)\n"
               "  1  --replay only: the run had contacts\n"
               "  2  invalid input or usage; nothing is run\n"
               "  3  interrupted (SIGINT, SIGTERM): finished samples kept; rerun to resume\n"
               "     (--replay: the run stopped early, interrupted or diverged)\n"
               "  4  failed: a worker died, the scheduler is unreachable or lost, or an\n"
               "     output could not be written; finished samples kept; rerun to resume\n"
               "examples:\n"
               "  circnav sweep scenarios/sweeps/case1_basin.yaml --out basin --samples 56\n"
               "  circnav sweep basin --replay 17 --out basin-17")
    sweep.add_argument("sweep", help="sweep YAML; with --replay, also a sweep's --out"
                                     " directory")
    sweep.add_argument("--out", required=True,
                       help="output directory (rerun to resume); with --replay, the run's")
    sweep.add_argument("--workers", type=int, default=None,
                       help="local worker processes (default: all cores)")
    sweep.add_argument("--scheduler", default=None,
                       help="address of a Dask distributed scheduler, tcp://HOST:PORT")
    sweep.add_argument("--batch", type=int, default=None, metavar="N",
                       help="samples a worker steps together (the same rows; default:"
                            " chosen from the samples, workers and agents; 1: each alone)")
    sweep.add_argument("--samples", type=int, default=None, metavar="N",
                       help="run only the first N samples of the design (a balanced prefix:"
                            " sample i is in cell i mod the number of cells)")
    sweep.add_argument("--replay", type=int, default=None, metavar="INDEX",
                       help="re-run sample INDEX with full recording; writes what circnav"
                            " run writes (and sample.yaml) into --out")
    sweep.add_argument("--quiet", action="store_true", help="no progress or report on stderr")
    sweep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    compare = sub.add_parser(
        "compare", help="laws side by side on the same seeded starts (resumable)",
        description="Run a compare file's entrants (laws) on its sweep's seeded starts,"
                    " one sweep per entrant into --out/NAME; writes compare.csv,"
                    " compare.json and compare.png (docs/laws.md).",
        epilog="exit codes: 0 done, 2 invalid input, 3 interrupted (rerun to resume),"
               " 4 failed\nexample:\n  circnav compare scenarios/compare/case1.yaml --out cmp",
        formatter_class=raw)
    compare.add_argument("compare", help="compare YAML (a sweep and its entrants)")
    compare.add_argument("--out", required=True, help="output directory (rerun to resume)")
    compare.add_argument("--workers", type=int, default=None,
                         help="local worker processes (default: all cores)")
    compare.add_argument("--quiet", action="store_true", help="no report on stderr")
    compare.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    laws = sub.add_parser("laws", help="list the guidance laws a scenario can name",
                          description="List the laws a scenario's `law:` can name: built-in"
                                      " and those installed packages offer (entry-point"
                                      " group circnav_phys.laws).",
                          epilog=_LAWS_EPILOG, formatter_class=raw)
    laws.add_argument("--json", action="store_true", help="machine-readable output")
    return p


def _checkpoint_seconds(text: str) -> float:
    """``--checkpoint``: a finite number of seconds >= 0 (0: never). A negative or NaN
    value would silently mean never, and inf the same; they are usage errors."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(
            f"{text!r}: must be a finite number of seconds >= 0 (0: never)")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code. Ctrl-C or SIGTERM at any moment ends it with
    exit 3."""
    with _sigterm_as_ctrl_c():
        try:
            parser = _parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # argparse: 2 on usage errors, 0 on --help
                return int(exc.code or 0)
            if args.command == "run":
                return run_command(args)
            if args.command == "sweep":
                return _sweep(args)
            if args.command == "laws":
                return _laws(args)
            if args.command == "compare":
                from .compare import compare_command

                return compare_command(args)
            return _check(args)
        except KeyboardInterrupt:
            _emit("circnav: interrupted", sys.stderr)
            return EXIT_STOPPED


@contextmanager
def _sigterm_as_ctrl_c() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt, as Ctrl-C does, until a command installs its own
    handlers: so a SIGTERM while the modules load (a second or more: numpy, pydantic,
    pymunk, the kernels) ends the command with exit 3, not killed by the signal (-15).
    The previous handler comes back unless a command has since set another (a stopped
    sweep leaves the signals ignored on its way out)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        yield
    finally:
        if signal.getsignal(signal.SIGTERM) is signal.default_int_handler:
            signal.signal(signal.SIGTERM, previous)


def _check(args: argparse.Namespace) -> int:
    from ..analysis.checks import check_scenario, format_report
    from ..scenario.model import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        if args.json:
            _emit(json.dumps({"valid": False, "issues": [i._asdict() for i in exc.issues]},
                             indent=2), sys.stdout)
        else:
            _emit(str(exc), sys.stderr)
        return EXIT_INVALID
    report = check_scenario(scenario)
    _emit(json.dumps(report, indent=2) if args.json else format_report(report), sys.stdout)
    return EXIT_OK if report["all_hold"] else EXIT_CONTACT


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import sweep_command  # signals, options, messages and exit codes

    return sweep_command(args)


def _laws(args: argparse.Namespace) -> int:
    from ..laws.registry import catalogue

    laws, problems = catalogue()
    if args.json:
        rows = [{"name": n, "roles": list(law.roles), "source": law.source,
                 "gains": sorted(law.gains.model_fields) if law.gains else None,
                 "doc": law.doc, "citation": law.citation or None}
                for n, law in laws.items()]
        _emit(json.dumps({"laws": rows, "problems": problems}, indent=2), sys.stdout)
    else:
        lines = []
        for name, law in laws.items():
            gains = (f"gains: {', '.join(sorted(law.gains.model_fields))}" if law.gains
                     else "gains: its role's (leader_gains / follower_gains)")
            lines.append(f"{name}  [{'/'.join(law.roles)}; {law.source}; {gains}]")
            if law.doc:
                lines.append(f"    {law.doc}")
            if law.citation:
                lines.append(f"    from: {law.citation}")
        lines += [f"{name}  could not be used: {why}" for name, why in problems.items()]
        lines.append('any importable law: law: "package.module:function" in a scenario')
        _emit("\n".join(lines), sys.stdout)
    return EXIT_CONTACT if problems else EXIT_OK
