"""A sweep's output directory: ``sweep.json`` says which sweep it holds, ``samples.jsonl``
is the resume log (one JSON line per finished sample, appended and flushed as each
finishes), so a rerun skips the finished samples and an interrupt or a kill loses at most
the samples in flight and a torn last line, which is cut off before appending again.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from ..results.outdir import OutputError, atomic_write, lock_dir, path_problem, unlock
from ..validation import Issue
from .spec import LoadedSweep, SweepError

__all__ = ["MANIFEST_FILE", "ROWS_FILE", "RowLog", "prepare_out", "read_manifest", "read_rows"]

ROWS_FILE = "samples.jsonl"
MANIFEST_FILE = "sweep.json"
#: Outcome words of older logs -> today's (issue 21: one word per outcome; a sweep
#: written before it calls a safe, converging sample ``converged_safe``).
LEGACY_OUTCOMES = {"converged_safe": "converging"}


def read_rows(path: Path) -> dict[int, dict[str, Any]]:
    """Finished rows by index (older outcome words read as today's:
    :data:`LEGACY_OUTCOMES`); a line that is not a whole row (torn) is ignored. Two
    lines of one index raise :class:`SweepError`: the sweep writes one line per finished
    sample, so the log was edited or mixed with another, and which line is the sample's
    cannot be told."""
    rows: dict[int, dict[str, Any]] = {}
    lines: dict[int, int] = {}
    if not path.is_file():
        return rows
    with path.open(encoding="utf-8") as fh:
        for number, line in enumerate(fh, 1):
            try:
                row = json.loads(line)
            except ValueError:
                continue
            if isinstance(row, dict) and isinstance(row.get("index"), int):
                index = row["index"]
                if row.get("outcome") in LEGACY_OUTCOMES:
                    row["outcome"] = LEGACY_OUTCOMES[row["outcome"]]
                if index in lines:
                    raise SweepError([Issue("", f"line {number} is sample {index} again"
                                            f" (first on line {lines[index]}): the log has"
                                            " one line per finished sample, so it was edited"
                                            " or mixed with another; keep the right line and"
                                            " run again")], str(path))
                rows[index], lines[index] = row, number
    return rows


def _cut_torn_tail(path: Path) -> None:
    """Truncate ``path`` after its last newline: an append cut short by a kill leaves a
    partial line, which the next append would otherwise extend into a corrupt one."""
    if not path.is_file():
        return
    with path.open("rb+") as fh:
        size = fh.seek(0, os.SEEK_END)
        if size == 0:
            return
        fh.seek(size - 1)
        if fh.read(1) == b"\n":
            return
        pos, keep = size, 0
        while pos > 0 and not keep:
            step = min(pos, 1 << 16)
            pos -= step
            fh.seek(pos)
            chunk = fh.read(step)
            nl = chunk.rfind(b"\n")
            if nl >= 0:
                keep = pos + nl + 1
        fh.truncate(keep)


def _manifest(sweep: LoadedSweep) -> dict[str, Any]:
    return {"sweep": sweep.source, "sweep_path": str(Path(sweep.source).resolve()),
            "sha256": sweep.digest, "samples": sweep.spec.samples,
            "base": str(sweep.base_path)}


def read_manifest(out: Path) -> Mapping[str, Any] | None:
    """The ``sweep.json`` of ``out`` (None if there is none or it is unreadable)."""
    try:
        data = json.loads((out / MANIFEST_FILE).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


@contextmanager
def claimed(out: Path) -> Iterator[None]:
    """Hold ``out`` for one sweep: create it if needed and lock it as ``circnav run``
    locks its --out (outdir.lock_dir), so a second sweep (or run) into it is refused at
    once instead of appending the same samples to one log, or another sweep's rows among
    them. Raises :class:`SweepError` naming ``--out``."""
    problem = path_problem(out)  # a symlink loop or a dangling link, named as run does
    if problem is not None:
        raise SweepError([Issue("--out", problem)], str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = lock_dir(out)
    except OSError as exc:
        raise SweepError([Issue("--out", f"cannot write to {out}: {exc.strerror or exc}")],
                         str(out)) from None
    except OutputError as exc:
        raise SweepError([Issue("--out", str(exc))], str(out)) from None
    try:
        yield
    finally:
        if fd is not None:
            unlock(fd)


def prepare_out(sweep: LoadedSweep, out: Path) -> dict[int, dict[str, Any]]:
    """Create ``out`` or check it holds this sweep; return the rows already finished.

    Raises :class:`SweepError` (naming ``--out``) for a directory that holds something
    else or cannot be written.
    """
    manifest = out / MANIFEST_FILE
    problem = path_problem(out)  # a symlink loop or a dangling link, named as run does
    if problem is not None:
        raise SweepError([Issue("--out", problem)], str(out))
    if manifest.is_file():
        previous = read_manifest(out)
        if previous is None or previous.get("sha256") != sweep.digest:
            raise SweepError([Issue("--out", f"{out} holds results of a different sweep (use"
                                    " another --out)")], str(out))
    elif out.exists() and any(not e.name.startswith(".") for e in out.iterdir()):
        raise SweepError([Issue("--out", f"{out} is not empty and holds no sweep")], str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not manifest.is_file():
            atomic_write(manifest, (json.dumps(_manifest(sweep), indent=2) + "\n").encode())
        _cut_torn_tail(out / ROWS_FILE)
    except OSError as exc:
        raise SweepError([Issue("--out", f"cannot write to {out}: {exc.strerror or exc}")],
                         str(out)) from None
    return read_rows(out / ROWS_FILE)


class RowLog:
    """``samples.jsonl`` opened for appending: one whole, flushed line per finished row."""

    def __init__(self, out: Path) -> None:
        self._fh: IO[str] = (out / ROWS_FILE).open("a", encoding="utf-8")

    def append(self, row: Mapping[str, Any]) -> None:
        # One write per finished sample, flushed: a crash loses at most a torn last
        # line, which the next prepare_out cuts off.
        self._fh.write(json.dumps(row, sort_keys=True) + "\n")
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> RowLog:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
