"""The ``circnav sweep`` command: its options to :func:`~circnav_phys.sweep.exec.run_sweep`
or :func:`~circnav_phys.sweep.replay.replay_sample`, stop requests from signals, and
what a person reads: the time estimate, the end state, errors as messages.

Exit codes (documented in docs/performance.md):

- 0: every sample asked for finished (``--replay``: the run completed without contact);
- 1: ``--replay`` only: the run had contacts;
- 2: invalid input or usage (the sweep file, ``--out``, ``--scheduler``'s address,
  ``--samples``, ``--replay``'s index); nothing is run;
- 3: interrupted (SIGINT or SIGTERM, any number of them; ``--replay``: stopped early,
  also when it diverged); the finished samples are kept: rerun to resume;
- 4: failed for a reason outside the input: a worker process died, the Dask scheduler
  cannot be reached or was lost, an output could not be written or a figure drawn; the
  table and summary of the finished samples are still written: rerun to resume.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from .common import distance_text

if TYPE_CHECKING:
    from ..sweep.exec import SweepRun
    from ..sweep.spec import LoadedSweep

__all__ = ["EXIT_FAILED", "stop_on_signals", "sweep_command"]

EXIT_OK, EXIT_CONTACT, EXIT_INVALID, EXIT_STOPPED, EXIT_FAILED = 0, 1, 2, 3, 4
_PROG = "circnav sweep"

Say = Callable[[str], None]


@contextmanager
def stop_on_signals() -> Iterator[Callable[[], bool]]:
    """SIGINT and SIGTERM only set a flag that the sweep polls: no exception can tear
    a cleanup, however many arrive. After a stop they stay ignored (the command is
    ending; a late Ctrl-C must not turn exit 3 into a traceback); otherwise the previous
    handlers come back."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False  # signals are the main thread's; Ctrl-C semantics apply
        return
    count = [0]

    def handler(signum: int, frame: FrameType | None) -> None:
        count[0] += 1

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield lambda: count[0] > 0
    finally:
        for s, h in previous.items():
            signal.signal(s, signal.SIG_IGN if count[0] else h)


def sweep_command(args: argparse.Namespace) -> int:
    """``circnav sweep``; returns the exit code."""
    with stop_on_signals() as stop:
        say: Say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
        if args.replay is not None:
            return _replay(args, stop, say)
        return _sweep(args, stop, say)


def _error(message: str) -> None:
    print(f"{_PROG}: {message}", file=sys.stderr)


def _show_progress(quiet: bool) -> bool:
    """As ``circnav run``: a bar only on a terminal, and not with --quiet."""
    return not quiet and sys.stderr.isatty()


def _sweep(args: argparse.Namespace, stop: Callable[[], bool], say: Say) -> int:
    from ..sweep.backends import scheduler_problem
    from ..sweep.exec import run_sweep
    from ..sweep.load import load_sweep
    from ..sweep.spec import SweepError

    if args.workers is not None and args.workers < 1:
        _error("--workers must be >= 1")
        return EXIT_INVALID
    if args.batch is not None and args.batch < 1:
        _error("--batch must be >= 1")
        return EXIT_INVALID
    if args.scheduler is not None and (problem := scheduler_problem(args.scheduler)):
        _error(f"--scheduler: {problem}")
        return EXIT_INVALID
    if Path(args.sweep).is_dir():
        _error(f"{args.sweep} is a directory: a sweep runs from its YAML file (to re-run one"
               " sample of a sweep's output directory, add --replay INDEX)")
        return EXIT_INVALID
    try:
        sweep = load_sweep(args.sweep)
    except SweepError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    if stop():
        say(f"{_PROG}: interrupted before starting")
        return EXIT_STOPPED
    try:
        run = run_sweep(sweep, Path(args.out), workers=args.workers, scheduler=args.scheduler,
                        progress=_show_progress(args.quiet), figures=not args.no_figures,
                        samples=args.samples, stop_requested=stop, batch=args.batch,
                        notify=lambda m: say(f"{_PROG}: {m}"))
    except SweepError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # the table or summary could not be written
        _error(f"cannot write the outputs in {args.out}: {exc}")
        return EXIT_FAILED
    return _report(sweep, run, args.out, say)


def _report(sweep: LoadedSweep, run: SweepRun, out: str, say: Say) -> int:
    from ..sweep.sample import prefix_note

    counts: dict[str, int] = {}
    for row in run.rows:
        counts[row["outcome"]] = counts.get(row["outcome"], 0) + 1
    state = ("complete" if run.complete and not (run.failure or run.figure_error)
             else "interrupted: rerun to resume" if run.interrupted
             else "failed: rerun to resume" if run.failure else "incomplete")
    lines = [f"{len(run.rows)}/{run.samples} samples ({run.ran} now; {state}): "
             + (", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none finished")]
    if run.samples < sweep.spec.samples:
        lines.append(f"  {prefix_note(sweep, run.samples)}")
    lines.append(f"  results in {out}/")
    say("\n".join(lines))
    if run.interrupted:
        say(f"{_PROG}: interrupted; the {len(run.rows)} finished sample(s) are kept")
        return EXIT_STOPPED
    if run.failure:
        _error(f"{run.failure}. The table and summary of the {len(run.rows)} finished"
               " sample(s) are written; rerun the same command to resume")
        return EXIT_FAILED
    if run.figure_error:
        _error(f"the figures could not be drawn ({run.figure_error}); the table and"
               " summary are written")
        return EXIT_FAILED
    return EXIT_OK if run.complete else EXIT_STOPPED


# ------------------------------------------------------------------ --replay


def _run_progress(quiet: bool) -> tuple[Callable[[float], None] | None, Callable[[], None]]:
    if not _show_progress(quiet):
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=100, unit="%", desc="replaying", delay=2.0, file=sys.stderr,
               bar_format="{l_bar}{bar}| {n:.0f}% [{elapsed}<{remaining}]")

    def update(fraction: float) -> None:
        bar.update(round(100 * fraction) - bar.n)

    return update, bar.close


def _replay(args: argparse.Namespace, stop: Callable[[], bool], say: Say) -> int:
    from ..sweep.replay import load_replay_source, replay_sample
    from ..sweep.spec import SweepError

    extra = [name for name, value in (("--scheduler", args.scheduler),
                                      ("--workers", args.workers),
                                      ("--batch", args.batch),
                                      ("--samples", args.samples)) if value is not None]
    if extra:
        _error(f"--replay runs one sample here: {', '.join(extra)} does not apply")
        return EXIT_INVALID
    try:
        sweep, rows = load_replay_source(args.sweep)
    except SweepError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    progress, close = _run_progress(args.quiet)
    try:
        rep = replay_sample(sweep, args.replay, Path(args.out), rows=rows,
                            figures=not args.no_figures, progress=progress,
                            stop_requested=stop)
    except SweepError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:
        _error(f"cannot write the replay in {args.out}: {exc}")
        return EXIT_FAILED
    finally:
        close()
    r = rep.result
    params = ", ".join(f"{k}={_short(v)}" for k, v in rep.params.items())
    lines = [f"sample {rep.index} of {sweep.source}: {rep.outcome}"
             + (f" ({rep.message})" if rep.message else ""),
             f"  parameters: {params or 'none vary'}",
             f"  {r.status}{' (' + r.reason + ')' if r.reason else ''}; simulated"
             f" {r.duration_simulated:.4g} s, {len(r.t)} recorded frames, minimum distance"
             f" {distance_text(r.min_distance, 2 * r.safety_radius)} m (2 R_s ="
             f" {2 * r.safety_radius:g} m)"]
    if rep.recorded is not None and not rep.differences:
        lines.append("  the same as the sweep's row")
    lines.append(f"  results in {args.out}/ ({Path(args.out) / 'sample.yaml'} runs with"
                 " circnav run)")
    say("\n".join(lines))
    interrupted = stop()
    if rep.differences and not interrupted:
        _error(f"sample {rep.index} did not reproduce the sweep's row ("
               + "; ".join(rep.differences) + "): the code or the files changed since")
    for failure in rep.figure_failures:
        _error(f"figure not drawn: {failure}")
    if rep.figure_failures:
        return EXIT_FAILED
    if interrupted:
        return EXIT_STOPPED
    if r.contacts:
        return EXIT_CONTACT
    return EXIT_OK if r.status == "completed" else EXIT_STOPPED


def _short(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)
