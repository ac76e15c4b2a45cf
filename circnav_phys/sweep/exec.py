"""Running a sweep into an output directory: resume, a prefix of the design, the time
estimate, and the outputs of whatever finished however the run ended.

:func:`run_sweep` never loses a finished row: an interrupt, a dead worker, a lost
scheduler all end in the same place, the table and ``sweep_summary.json`` of the rows
finished (so far, by anyone), and a :class:`SweepRun` that says how it ended.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..validation import Issue
from .backends import SweepFailure, run_dask, run_local, scheduler_problem
from .report import write_outputs
from .sample import prefix_note, sample_job
from .spec import LoadedSweep, SweepError
from .store import ROWS_FILE, RowLog, claimed, prepare_out

__all__ = ["SweepRun", "batch_size", "format_duration", "run_sweep"]


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_sweep` did."""

    rows: tuple[dict[str, Any], ...]
    """Every finished row of the samples asked for, by sample index."""
    ran: int
    """Samples run now (the others were finished before)."""
    complete: bool
    """All samples asked for finished."""
    interrupted: bool
    """Stopped by a stop request (a signal) or Ctrl-C."""
    files: tuple[Path, ...]
    failure: str | None = None
    """Why the sweep could not go on (a worker died, the scheduler is unreachable)."""
    figure_error: str | None = None
    """Why the figures could not be drawn (the table and summary are written)."""
    samples: int = 0
    """How many samples were asked for: the first ``samples`` of the design."""


def format_duration(seconds: float) -> str:
    """``4.2 s``, ``42 s``, ``12 min``, ``3.4 h``: an estimate's precision, not a clock's."""
    if seconds < 10:
        return f"{seconds:.1f} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


#: Bytes of memory one local worker is taken to need (*choice*, above the 200 MB peak
#: resident size measured for a 10 s run of case1_admissible in a fresh process): the
#: local pool is capped at the machine's available memory over this.
WORKER_MEMORY = 256 * 2**20


def available_memory() -> int | None:
    """Bytes of memory available to new processes (MemAvailable), None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def local_workers(asked: int | None, todo: int,
                  notify: Callable[[str], None] | None = None) -> int:
    """How many local worker processes to start: ``asked`` (default: one per core), at
    most one per sample still to run and at most what the available memory holds
    (:data:`WORKER_MEMORY` each), at least 1. An ``asked`` number that is cut is said
    through ``notify``: 100,000 forks would end with the OOM killer, not a message."""
    n = asked or os.cpu_count() or 1
    memory = available_memory()
    held = max(1, memory // WORKER_MEMORY) if memory is not None else n
    capped = max(1, min(n, todo, held))
    if asked is not None and 0 < todo and capped < asked and notify is not None:
        why = [f"{todo} sample(s) to run"] if capped == todo else []
        if capped == held and memory is not None:
            why.append(f"{memory / 2**30:.1f} GiB of memory available, about"
                       f" {WORKER_MEMORY // 2**20} MiB per worker")
        notify(f"--workers {asked}: using {capped} ({'; '.join(why) or 'at least 1'})")
    return capped


#: Samples a worker steps together at most (*choice*: docs/performance.md, the CPU per
#: run fell to 0.90 of alone in batches of 4, 0.77 of 8, 0.78 of 16; smaller batches
#: share the work between the workers more evenly, and a batch's rows arrive together).
BATCH_MAX = 8
#: Agents in one batch at most, over its samples' starting agents (*choice*: a batch
#: saves the call from Python per sample and phase, which matters for small runs; a large
#: run's step is its own work, and its memory would be held once per sample).
BATCH_AGENTS = 256


def batch_size(asked: int | None, todo: int, workers: int, agents: int) -> int:
    """Samples per batch: ``asked``, or at most :data:`BATCH_MAX`, at most
    :data:`BATCH_AGENTS` agents, and few enough that every worker gets two batches."""
    if asked is not None:
        return asked
    return max(1, min(BATCH_MAX, todo // (2 * workers), BATCH_AGENTS // max(agents, 1)))


def run_sweep(
    sweep: LoadedSweep,
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = False,
    figures: bool = True,
    limit: int | None = None,
    samples: int | None = None,
    stop_requested: Callable[[], bool] | None = None,
    notify: Callable[[str], None] | None = None,
    batch: int | None = None,
) -> SweepRun:
    """Run the unfinished samples of ``sweep`` into ``out``, then write the table,
    ``sweep_summary.json`` and the figures of the finished ones.

    ``samples`` runs the first that many of the design (sample i is in cell
    ``i mod n_cells``, so a prefix is balanced: cells differ by at most one sample) and the
    outputs cover those; ``limit`` runs at most that many now. ``stop_requested()`` is
    polled (a signal handler's flag); Ctrl-C (KeyboardInterrupt) stops as well.
    ``notify`` receives, for a prefix, how balanced it is, and the time estimate, once,
    after the first samples finish. ``batch``: samples a worker steps together
    (sim.batch; the same rows), default :func:`batch_size`'s choice; 1 runs each alone.
    Raises :class:`SweepError` (before ``out`` is touched where it can) for an unusable
    scheduler address, ``samples`` or ``out``.
    """
    if scheduler is not None and (problem := scheduler_problem(scheduler)):
        raise SweepError([Issue("--scheduler", problem)], "circnav sweep")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError([Issue("workers", f"must be a whole number >= 1 (None: one per"
                                f" core), got {workers!r}")], "circnav sweep")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int)
                              or batch < 1):
        raise SweepError([Issue("batch", f"must be a whole number >= 1 (None: chosen"
                                f" automatically), got {batch!r}")], "circnav sweep")
    n = sweep.spec.samples if samples is None else samples
    if not 1 <= n <= sweep.spec.samples:
        raise SweepError([Issue("--samples", f"must be in 1..{sweep.spec.samples} (the"
                                f" sweep file's samples), not {n}")], "circnav sweep")
    with claimed(out):  # held until the outputs are written
        done = prepare_out(sweep, out)
        todo = [i for i in range(n) if i not in done]
        if limit is not None:
            todo = todo[:limit]
        n_workers = local_workers(workers, len(todo), notify)
        size = batch_size(batch, len(todo), 8 if scheduler else n_workers,
                          len(sweep.base.get("agents") or []))
        stop = stop_requested or (lambda: False)
        if notify is not None and n < sweep.spec.samples:
            notify(prefix_note(sweep, n))
        bar = None
        if progress and todo:
            from tqdm import tqdm

            bar = tqdm(total=n, initial=sum(i < n for i in done), unit="run", desc="sweep",
                       smoothing=0.05, mininterval=1.0)
        # The estimate waits for a few rows per worker (the first ones also pay start-up),
        # and is only worth printing when at least as many samples are still to come.
        estimate_after = max(4, 2 * n_workers if not scheduler else 8)
        if estimate_after > len(todo) // 2:
            estimate_after = 0  # never reached: ran counts from 1
        ran = 0
        start = time.perf_counter()
        interrupted = False
        failure = None

        def tell(message: str) -> None:
            if notify is None:
                return
            if bar is None:
                notify(message)
            else:
                with bar.external_write_mode():
                    notify(message)

        try:
            with RowLog(out) as log:

                def on_row(row: dict[str, Any]) -> None:
                    nonlocal ran
                    log.append(row)
                    done[row["index"]] = row
                    ran += 1
                    if bar is not None:
                        bar.update(1)
                    if ran == estimate_after:
                        elapsed = time.perf_counter() - start
                        where = f"{n_workers} worker(s)" if not scheduler else "the cluster"
                        tell(f"estimate: about {format_duration(elapsed * len(todo) / ran)} for"
                             f" the {len(todo)} sample(s) to run on {where} (the first {ran}"
                             f" took {format_duration(elapsed)})")

                jobs = (sample_job(sweep, i) for i in todo)
                if not todo or stop():
                    pass
                elif scheduler:
                    run_dask(jobs, scheduler, on_row, stop, size)
                else:
                    run_local(jobs, n_workers, on_row, stop, size)
        except KeyboardInterrupt:
            interrupted = True
        except SweepFailure as exc:
            failure = str(exc)
        except OSError as exc:  # the row log could not be written: keep what is on disk
            failure = f"cannot append to {out / ROWS_FILE}: {exc.strerror or exc}"
        finally:
            if bar is not None:
                bar.close()
        interrupted = interrupted or stop()
        rows = tuple(done[i] for i in sorted(done) if i < n)
        complete = len(rows) == n
        stopped = "interrupted" if interrupted else failure
        outputs = write_outputs(sweep, out, rows, complete=complete, figures=figures, prefix=n,
                                execution={"workers": None if scheduler else n_workers,
                                           "scheduler": scheduler, "batch": size,
                                           "ran_now": ran,
                                           "wall_time_now": time.perf_counter() - start,
                                           "stopped": stopped})
        return SweepRun(rows, ran, complete, interrupted, tuple(outputs.files), failure,
                        outputs.figure_error, n)
