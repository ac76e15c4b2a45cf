"""``circnav run``: simulate a scenario, write its results into ``--out``, draw the
figures, and end with the verdict (exit codes in :mod:`.common` and the command's help).
Signals during the run request a clean stop; the data files are committed before any
figure is drawn."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from .common import (
    DEFAULT_OUT,
    EXIT_CONTACT,
    EXIT_FIGURE_FAILED,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_STOPPED,
    EXIT_WRITE,
    _emit,
    _load,
    distance_text,
)

if TYPE_CHECKING:
    from ..scenario.model import Scenario
    from ..sim.records import RunResult

__all__ = ["run_command"]

_CONTACT_MODES = {
    "record": "disks pass through each other: a contact is logged, not prevented, and the"
              " trajectories are the law's own",
    "solid": "disks resist overlap: a contact is a collision that the physics resolved",
}


class _Signals:
    """SIGINT/SIGTERM while ``circnav run`` holds results. During the simulation they
    request a clean stop (the run ends 'aborted' and is written); while a figure is
    drawn (:attr:`raise_now`) the first one raises KeyboardInterrupt to stop drawing;
    while files are written they are only counted, so no write is cut short."""

    def __init__(self) -> None:
        self.count = 0
        self.raise_now = False

    def handle(self, signum: int, frame: FrameType | None) -> None:
        self.count += 1
        if self.raise_now:
            self.raise_now = False
            raise KeyboardInterrupt

    @contextmanager
    def installed(self) -> Iterator[_Signals]:
        previous = {s: signal.signal(s, self.handle) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for s, h in previous.items():
                signal.signal(s, h)


def _progress(quiet: bool) -> tuple[Callable[[float], None] | None, Callable[[], None]]:
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=100, unit="%", desc="simulating", delay=2.0, file=sys.stderr,
               bar_format="{l_bar}{bar}| {n:.0f}% [{elapsed}<{remaining}]")

    def update(fraction: float) -> None:
        bar.update(round(100 * fraction) - bar.n)

    return update, bar.close


@dataclass(frozen=True)
class _Failure:
    """A figure that was not drawn (render.FigureFailure has the same fields)."""

    name: str
    reason: str


#: A run expected to take longer than this (s of wall time) says so when it starts.
LONG_RUN = 60.0


def _warn_if_long(progress: Callable[[float], None] | None, quiet: bool,
                  checkpoint: float) -> Callable[[float], None] | None:
    """Wrap ``progress``: once about a second has passed, estimate the run's wall time
    and, if long, say how long and how to stop it safely."""
    if quiet:
        return progress
    import time

    start = time.perf_counter()
    said = False

    def update(fraction: float) -> None:
        nonlocal said
        if progress is not None:
            progress(fraction)
        elapsed = time.perf_counter() - start
        if said or elapsed < 1.0 or fraction <= 0.0:
            return
        said = True
        total = elapsed / fraction
        if total > LONG_RUN:
            every = (f"; results so far are written to --out every {checkpoint:g} s"
                     if checkpoint > 0 else "")
            _emit(f"circnav: this run will take about {total / 60:.0f} min of wall time;"
                  f" Ctrl-C or SIGTERM stops it cleanly, writing everything computed{every}",
                  sys.stderr)

    return update


def _load_kernels(scenario: Scenario, quiet: bool) -> None:
    """Load the compiled kernels a run of ``scenario`` needs, compiling those this
    installation has not yet (once; then cached on disk): say so, how long it is
    expected to take on this machine, and how long it took."""
    from ..sim.warmup import cache_directory, compile_estimate, uncached, warm_up

    missing = uncached(scenario)
    if missing and not quiet:
        where, _ = cache_directory(scenario)
        _emit("circnav: compiling the simulation kernels this scenario needs (once after"
              f" installation; {compile_estimate(missing)}; cached in {where})", sys.stderr)
    report = warm_up(scenario)
    if report["compiled"] and not quiet:
        _emit(f"circnav: compiled the simulation kernels in {report['seconds']:.0f} s"
              f" ({report['cpu']:.0f} s of CPU in {report['processes']}"
              f" process{'es' if report['processes'] > 1 else ''}); later runs load them"
              " from the cache", sys.stderr)


def run_command(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..results.outdir import OutputError, claim, results_problem
    from ..results.summary import write_results
    from ..scenario.model import ScenarioError
    from ..sim.world import simulate
    from ..version import version

    try:
        scenario = _load(args.scenario)
    except ScenarioError as exc:
        _emit(str(exc), sys.stderr)
        return EXIT_INVALID
    out = Path(args.out or DEFAULT_OUT)
    try:
        claimed = claim(out)
    except OutputError as exc:
        _emit(f"circnav: cannot write results: {exc}", sys.stderr)
        return EXIT_OUTPUT
    with claimed:
        problem = results_problem(out, scenario.digest())
        if problem and not args.force:
            _emit(f"circnav: refusing to write: {problem} (use --force, or another --out)",
                  sys.stderr)
            return EXIT_INVALID
        _load_kernels(scenario, args.quiet)
        checks = _checks(scenario)
        progress, close = _progress(args.quiet)
        progress = _warn_if_long(progress, args.quiet, args.checkpoint)
        signals = _Signals()

        def checkpoint(partial: RunResult) -> None:
            try:
                write_results(replace(partial, checks=checks, dt=scenario.dt),
                              claimed.staging, version())
                claimed.commit()
            except OSError as exc:  # the run goes on; its end tries the write again
                _emit(f"circnav: checkpoint not written: {exc}", sys.stderr)

        with signals.installed():
            result = simulate(scenario, progress=progress,
                              stop_requested=lambda: signals.count > 0,
                              checkpoint=checkpoint if args.checkpoint > 0 else None,
                              checkpoint_every=max(args.checkpoint, 0.1))
            close()
            seen = signals.count
            result = replace(result, checks=checks, dt=scenario.dt)
            try:
                write_results(result, claimed.staging, version(), scenario)
                claimed.commit()  # the data are safe before any figure is drawn
                claimed.ready()
                failures, interrupted = _draw(args, result, scenario, claimed.staging,
                                              signals, seen)
                claimed.commit()
            except OSError as exc:
                claimed.ready(keep=False)  # no second try on the way out
                return _unwritten(args, result, out, exc)
    for f in failures:
        _emit(f"circnav: figure {f.name} not drawn: {f.reason}", sys.stderr)
    if interrupted:
        _emit("circnav: interrupted while drawing figures; the other results are written",
              sys.stderr)
    if not args.quiet:
        _report(result, out, scenario)
    code = EXIT_STOPPED if result.status != "completed" or interrupted else (
        EXIT_CONTACT if result.contacts else EXIT_OK)
    return code + (EXIT_FIGURE_FAILED if failures else 0)


def _checks(scenario: Scenario) -> dict[str, Any]:
    """The theorems' conditions at t = 0, for summary.json; never stops a run."""
    from ..analysis.checks import check_scenario

    try:
        return check_scenario(scenario)
    except Exception as exc:  # noqa: BLE001 - a report that cannot be made is reported
        return {"error": f"{type(exc).__name__}: {exc}"}


def _draw(args: argparse.Namespace, result: RunResult, scenario: Scenario, where: Path,
          signals: _Signals, seen: int) -> tuple[list[_Failure], bool]:
    """Draw the figures and the animation asked for into ``where``.

    Returns the figures that failed and whether a signal stopped the drawing (one that
    came after the simulation ended: ``signals.count > seen``; a run stopped by a signal
    still gets its figures, and a second signal stops them). render returns its
    failures (``list[FigureFailure]``); ``None`` or a list of paths (what render.py
    returned before) means none. An exception is reported as a failure too, so no
    figure can lose the results of a finished run.
    """
    from ..figures.run import animate, save_figures

    jobs: list[tuple[str, Callable[[], object]]] = []
    if not args.no_figures:
        jobs.append(("figures", lambda: save_figures(result, where, ranges=_ranges(scenario))))
    if args.animate:
        jobs.append(("animation", lambda: _animate(args, result, where, animate)))
    failures: list[_Failure] = []
    for name, job in jobs:
        if signals.count > seen:
            return failures, True
        try:
            signals.raise_now = True
            returned = job()
        except KeyboardInterrupt:
            return failures, True
        except Exception as exc:  # noqa: BLE001 - see the docstring
            failures.append(_Failure(name, f"{type(exc).__name__}: {exc}"))
            continue
        finally:
            signals.raise_now = False
        failures += _failures_of(returned)
    return failures, signals.count > seen


def _animate(args: argparse.Namespace, result: RunResult, where: Path,
             animate: Callable[..., object]) -> object:
    """The animation, which takes far longer than the run (~80 s for 150 frames where
    the run took 1 s): the verdict is said first, the frames are counted on a terminal,
    and a missing ffmpeg is named (only the GIF is then written)."""
    from ..figures.animation import ffmpeg_available
    from ..sim.records import verdict

    if not args.quiet:
        _emit(f"{verdict(result).text} (drawing the animation now; the report follows)",
              sys.stderr)
        if not ffmpeg_available():
            _emit("circnav: animation.mp4 not written: ffmpeg is not installed (the GIF"
                  " is written)", sys.stderr)
    if args.quiet or not sys.stderr.isatty():
        return animate(result, where)
    from tqdm import tqdm

    bars: dict[str, Any] = {}

    def progress(name: str, done: int, total: int) -> None:
        if name not in bars:
            bars[name] = tqdm(total=total, unit="frame", desc=name, file=sys.stderr)
        bars[name].update(done - bars[name].n)

    try:
        return animate(result, where, progress=progress)
    finally:
        for bar in bars.values():
            bar.close()


def _failures_of(returned: object) -> list[_Failure]:
    if not isinstance(returned, list):
        return []
    return [_Failure(str(f.name), str(f.reason)) for f in returned if hasattr(f, "reason")]


def _unwritten(args: argparse.Namespace, result: RunResult, out: Path, exc: OSError) -> int:
    _emit(f"circnav: cannot write results into {out}/: {exc.strerror or exc}", sys.stderr)
    if not args.quiet:
        from ..sim.records import verdict

        _emit(verdict(result).text, sys.stderr)
    return EXIT_WRITE


def _ranges(scenario: Scenario) -> list[float]:
    default = scenario.sensor.range if scenario.sensor.range is not None else float("inf")
    return [a.sensor_range or default for a in scenario.all_agents]


def _report(r: RunResult, out: Path, scenario: Scenario) -> None:
    """A few lines on stderr, ending with the verdict, the line a person reads first."""
    from ..results.summary import convergence_summary
    from ..sim.records import verdict

    lines = [
        f"{r.scenario_name}: {r.status}{' (' + r.reason + ')' if r.reason else ''}",
        f"  simulated {r.duration_simulated:.4g} s in {r.wall_time:.3g} s of computation",
        f"  contacts: {len(r.contacts)}; minimum distance"
        f" {distance_text(r.min_distance, 2 * r.safety_radius)} m at"
        f" t = {r.min_distance_time:.4g} s (2 R_s = {2 * r.safety_radius:g} m)",
    ]
    for c in r.contacts[:5]:
        lines.append(f"    contact {c.a}-{c.b} from t = {c.start:.4f} s, depth"
                     f" {c.penetration:.3g} m, seen by {c.detectors}")
    if len(r.contacts) > 5:
        lines.append(f"    ... {len(r.contacts) - 5} more in contacts.csv")
    if r.monitors:
        kinds: dict[str, int] = {}
        for m in r.monitors:
            kinds[m.kind] = kinds.get(m.kind, 0) + 1
        lines.append("  monitors: " + ", ".join(f"{k} x{v}" for k, v in kinds.items())
                     + f" (first: {r.monitors[0].detail} at t = {r.monitors[0].t:.4g} s)")
    lines.append("  safety filter: " + (r.safety["configuration"] if r.safety else
                                          "none (the law as it is)"))
    lines.append(f"  theorem conditions at t = 0: {_conditions_text(r.checks)}")
    lines.append(f"  convergence: {convergence_summary(r, scenario)['text']}")
    mode = _CONTACT_MODES.get(r.contact_mode)
    lines.append(f"  contact mode {r.contact_mode}" + (f": {mode}" if mode else ""))
    lines.append(f"  results in {out}/")
    lines.append(verdict(r).text)
    _emit("\n".join(lines), sys.stderr)


def _conditions_text(report: Any) -> str:
    if not report:
        return "not evaluated"
    if "error" in report:
        return f"not evaluated ({report['error']})"
    counted = [c for ag in report["agents"] for c in ag["conditions"] if c["counted"]]
    counted += [c for c in report.get("leader_pairs", []) if c.get("counted", True)]
    failed = sum(1 for c in counted if not c["holds"])
    if not counted:
        return "none counted (no theorem applies to these laws)"
    if not failed:
        return (f"{'all ' if len(counted) > 1 else ''}{len(counted)} counted"
                f" condition{'s hold' if len(counted) > 1 else ' holds'} (circnav check)")
    return f"{failed} of {len(counted)} counted conditions fail (circnav check for which)"
