"""Where a sweep's samples run: a local process pool or a Dask distributed cluster.

Both take the jobs, a callback for each finished row, and ``stop()``, a stop request
polled every :data:`POLL` seconds (the command's signal handlers set it; nothing here
raises out of a signal). When asked to stop, or when the pool breaks, the samples in
flight are dropped (a resume runs them again) and every worker is ended, so the caller
can write the outputs of the finished rows and exit promptly.

The local workers ignore SIGINT (a terminal's Ctrl-C reaches the whole process group;
the parent decides), keep SIGTERM's default action (the pool's own ``terminate()`` must
end them), and exit by themselves within :data:`PARENT_POLL` seconds of their parent's
death, since nothing else would tell a worker blocked on its queue that the parent was
SIGKILLed.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from ..validation import Issue
from .outcome import rehearse, run_batch, run_sample
from .spec import SweepError

__all__ = ["POLL", "SweepFailure", "batches", "run_dask", "run_local", "scheduler_problem"]

#: s: how often a waiting parent looks at the stop request (the stop latency's floor).
POLL = 0.2
#: s: how often a worker checks that its parent is alive (*choice*: cheap, and bounds
#: how long an orphaned worker keeps its memory).
PARENT_POLL = 0.5
#: s: after a broken pool, how long to wait for the stop signal that may have killed the
#: workers (``timeout`` and systemd signal the whole group: that is a stop, not a crash).
_SIGNAL_GRACE = 0.3

Row = dict[str, Any]
OnRow = Callable[[Row], None]
StopFn = Callable[[], bool]


class SweepFailure(RuntimeError):
    """The sweep could not go on for a reason outside its input (a worker died, the
    scheduler is unreachable or was lost); the message says which, for a person."""


def batches(jobs: Iterable[Row], size: int) -> Iterator[list[Row]]:
    """The jobs in consecutive batches of ``size`` (the last may be shorter)."""
    it = iter(jobs)
    while chunk := list(itertools.islice(it, size)):
        yield chunk


def _run_jobs(jobs: list[Row]) -> list[Row]:
    """A worker's task: one sample alone (the per-sample path), or a batch stepped
    together (outcome.run_batch)."""
    return [run_sample(jobs[0])] if len(jobs) == 1 else run_batch(jobs)


# ------------------------------------------------------------------ local pool


def _exit_with_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)  # orphaned: the sample in flight has no one to report to


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler: a stop ends us
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True,
                     name="circnav-parent-watch").start()


def _dead_worker_message(pool: ProcessPoolExecutor) -> str:
    """Which worker died and how, as far as the pool still knows (the others it ends
    itself, with SIGTERM)."""
    procs = (getattr(pool, "_processes", None) or {}).values()
    codes = [p.exitcode for p in procs if p.exitcode not in (None, 0, -signal.SIGTERM)]
    how = ""
    if codes and codes[0] is not None and codes[0] < 0:
        how = f" (killed by {signal.Signals(-codes[0]).name}"
        how += ", e.g. by the out-of-memory killer)" if codes[0] == -signal.SIGKILL else ")"
    elif codes:
        how = f" (exit code {codes[0]})"
    return f"a worker process died{how}; its sample and those in flight were not finished"


def _end_pool(pool: ProcessPoolExecutor, pending: Iterable[Future[list[Row]]]) -> None:
    """Cancel what is queued, SIGKILL the workers (whatever they are doing or have
    inherited), then let the pool notice and shut down."""
    for f in pending:
        f.cancel()
    # ProcessPoolExecutor has no public way to stop a running call.
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.kill()
    pool.shutdown(wait=True, cancel_futures=True)


def _rehearsed(jobs: list[Row], stop: StopFn) -> bool:
    """outcome.rehearse(jobs) (the workers' start-up, once, here: every worker forked
    after it inherits it), in a thread so that a stop request is still seen every
    :data:`POLL` seconds (on a cold cache it compiles the kernels: minutes). False if a
    stop came first: the thread is abandoned and no worker may be forked."""
    thread = threading.Thread(target=rehearse, args=(jobs,), daemon=True,
                              name="circnav-rehearsal")
    thread.start()
    while thread.is_alive():
        thread.join(POLL)
        if stop():
            return False
    return True


def run_local(jobs: Iterable[Row], workers: int, on_row: OnRow, stop: StopFn,
              batch: int = 1) -> None:
    """Run ``jobs`` on ``workers`` processes, in batches of ``batch`` samples stepped
    together (1: each alone), at most ``2 * workers`` batches queued at once.

    Where the workers are forked (the start method ``fork``: Linux's default before
    Python 3.14), this process first rehearses the first batch (outcome.rehearse: the
    modules and compiled kernels a worker's first batch would load), so that each worker
    inherits them instead of loading them itself.

    Returns when every job has a row or ``stop()`` is true; raises :class:`SweepFailure`
    if a worker dies (unless a stop request explains it).
    """
    it = batches(jobs, batch)
    first = list(itertools.islice(it, 2 * workers))
    if first and multiprocessing.get_start_method() == "fork" and not _rehearsed(first[0], stop):
        return  # asked to stop during the rehearsal: nothing ran
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init)
    pending: set[Future[list[Row]]] = set()
    finished = False
    try:
        for chunk in first:
            pending.add(pool.submit(_run_jobs, chunk))
        while pending and not stop():
            done, pending = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
            broken = False
            for f in done:  # keep every row that did finish before reporting a break
                if f.exception() is None:
                    for row in f.result():
                        on_row(row)
                else:
                    broken = True
            if broken:
                time.sleep(_SIGNAL_GRACE)  # a group-wide signal reaches us as well
                if stop():
                    break
                raise SweepFailure(_dead_worker_message(pool))
            for _ in done:
                following = next(it, None)
                if following is not None:
                    pending.add(pool.submit(_run_jobs, following))
        finished = not pending
    except BrokenProcessPool:  # submit() on a pool that broke between two waits
        if not stop():
            raise SweepFailure(_dead_worker_message(pool)) from None
    finally:
        if finished:
            pool.shutdown()
        else:
            _end_pool(pool, pending)


# ------------------------------------------------------------------ Dask

_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def scheduler_problem(address: str) -> str | None:
    """Why ``address`` is not a Dask scheduler address (None: it looks like one).

    Checked before anything is created, so a typo costs nothing; whether a scheduler
    answers there is only known on connecting.
    """
    scheme, sep, loc = address.strip().rpartition("://")
    scheme = scheme if sep else "tcp"
    if scheme not in _SCHEMES:
        return f"unknown scheme '{scheme}://' (known: {', '.join(_SCHEMES)})"
    if scheme == "inproc":
        return None if loc else "inproc:// needs an address"
    host, colon, port = loc.rpartition(":")
    if not colon or not host or any(c.isspace() or c in "/?#@" for c in host):
        return f"'{address}' is not HOST:PORT (e.g. tcp://10.0.0.5:8786)"
    if not port.isdigit() or not 0 < int(port) < 65536:
        return f"port '{port}' of '{address}' is not a number in 1..65535"
    return None


def _connect(client_type: Any, address: str, stop: StopFn) -> Any:
    """A connected Client, or None if a stop came first: connecting can take Dask's whole
    timeout, so it runs in a daemon thread and a stop request abandons it."""
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = client_type(address)
        except Exception as exc:  # noqa: BLE001 - reported below, in the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=connect, daemon=True, name="circnav-dask-connect")
    thread.start()
    while thread.is_alive():
        thread.join(POLL)
        if stop():
            return None
    if "error" in box:
        raise SweepFailure(f"cannot reach the Dask scheduler at {address}: {box['error']}")
    return box["client"]


def run_dask(jobs: Iterable[Row], address: str, on_row: OnRow, stop: StopFn,
             batch: int = 1) -> None:
    """Run ``jobs`` on the Dask cluster whose scheduler is at ``address``, in batches of
    ``batch`` samples stepped together (1: each alone).

    The connection timeout is Dask's (``distributed.comm.timeouts.connect``, 30 s by
    default). Raises :class:`SweepFailure` if the scheduler cannot be reached or is lost.
    """
    try:
        from dask.distributed import Client
        from dask.distributed import wait as dask_wait
    except ImportError:
        raise SweepError([Issue("--scheduler", "needs dask: pip install 'circnav-phys[dask]'")],
                         "circnav sweep") from None
    client = _connect(Client, address, stop)
    if client is None:
        return
    with client:
        pending = set(client.map(_run_jobs, list(batches(jobs, batch)), pure=False))
        try:
            while pending and not stop():
                try:
                    done, pending = dask_wait(pending, timeout=POLL,
                                              return_when=FIRST_COMPLETED)
                except TimeoutError:
                    continue
                except Exception as exc:  # noqa: BLE001 - the connection or scheduler failed
                    raise SweepFailure(f"lost the Dask scheduler at {address}:"
                                       f" {type(exc).__name__}: {exc}") from None
                for f in done:
                    try:
                        rows = f.result()
                    except Exception as exc:  # noqa: BLE001 - run_sample never raises: the
                        # cluster failed it (its worker was killed, the scheduler is gone)
                        raise SweepFailure(f"the Dask cluster at {address} failed a sample:"
                                           f" {type(exc).__name__}: {exc}") from None
                    for row in rows:
                        on_row(row)
        finally:
            if pending:
                try:
                    client.cancel(list(pending))
                except Exception:  # noqa: BLE001, S110 - a lost scheduler drops them anyway
                    pass
