"""Reading a saved run back: the files ``circnav run`` / ``Result.save`` wrote, as the
record they were written from (:meth:`circnav_phys.Result.load`).

Every value comes from the files; nothing is simulated again. The record read back is
the written one except what the files do not hold: the ring of the last seconds
(``tail``, empty) and the full report of the t = 0 conditions (``checks``: summary.json
keeps its verdict, which the loaded summary carries). A directory that is not a complete
result set (a file missing, a file its manifest lists gone, a file that does not parse)
is refused with a :class:`ResultFilesError` naming the problem.
"""

from __future__ import annotations

import csv
import io
import json
import math
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..scenario.model import Scenario
from ..scenario.obstacles import geometry
from ..scenario.target import target_start
from ..sim.contacts import Contact
from ..sim.records import Effort, MonitorEvent, RunResult, Switch
from .outdir import MANIFEST_NAME

__all__ = ["DATA_FILES", "ResultFilesError", "read_results"]

#: The files of every result set (figures are drawn again on demand).
DATA_FILES = ("summary.json", "trajectory.npz", "contacts.csv", "monitors.csv",
              "switches.csv")
_ARRAYS = ("t", "x", "y", "gamma", "u", "ids", "out_neighbour")


class ResultFilesError(ValueError):
    """The directory is not a complete, readable result set; the message says why."""


def read_results(path: Path, scenario: Scenario) -> tuple[RunResult, dict[str, Any]]:
    """The record written into ``path`` and its summary.json as written.

    ``scenario`` must be the one that ran (its digest is summary.json's): it gives what
    the files do not repeat (the target's start, the obstacles)."""
    if not path.is_dir():
        raise ResultFilesError(f"{path}: not a directory of results")
    listed = _manifest(path)
    missing = [n for n in dict.fromkeys((*DATA_FILES, *listed)) if not (path / n).is_file()]
    if missing:
        raise ResultFilesError(f"{path} is not a complete result: {', '.join(missing)}"
                               " missing (a run or a save writes "
                               f"{', '.join(DATA_FILES)})")
    summary = _read(path / "summary.json", lambda raw: json.loads(raw))
    if not isinstance(summary, dict):
        raise ResultFilesError(f"{path / 'summary.json'}: not a summary (a JSON object)")
    try:
        return _record(path, summary, scenario), summary
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, ResultFilesError):
            raise
        raise ResultFilesError(f"{path}: a file does not hold what a run writes"
                               f" ({type(exc).__name__}: {exc})") from None


def _manifest(path: Path) -> list[str]:
    """The files the result set's manifest lists (none without one)."""
    try:
        listed = json.loads((path / MANIFEST_NAME).read_text())
    except FileNotFoundError:
        return []
    except (OSError, ValueError) as exc:
        raise ResultFilesError(f"{path / MANIFEST_NAME}: unreadable ({exc})") from None
    if not isinstance(listed, list):
        raise ResultFilesError(f"{path / MANIFEST_NAME}: not a list of files")
    return [n for n in listed if isinstance(n, str) and n == Path(n).name]


def _read(file: Path, parse: Callable[[bytes], Any]) -> Any:
    try:
        return parse(file.read_bytes())
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ResultFilesError(f"{file}: unreadable ({type(exc).__name__}: {exc})") from None


def _record(path: Path, summary: Mapping[str, Any], scenario: Scenario) -> RunResult:
    digest = summary["scenario"]["sha256"]
    if digest != scenario.digest():
        raise ResultFilesError(f"{path} holds the results of scenario"
                               f" {summary['scenario']['name']!r} (sha256 {digest[:12]}...),"
                               f" not of {scenario.name!r} (sha256 {scenario.digest()[:12]}...)")
    arrays = _read(path / "trajectory.npz", _npz)
    absent = [k for k in _ARRAYS if k not in arrays]
    if absent:
        raise ResultFilesError(f"{path / 'trajectory.npz'}: no {', '.join(absent)}")
    ids = arrays["ids"].astype(np.int64)
    agents = summary["agents"]
    if sorted(agents, key=int) != sorted(str(i) for i in ids.tolist()):
        raise ResultFilesError(f"{path}: summary.json's agents are not trajectory.npz's")
    entries = dict(zip(ids.tolist(), (agents[str(i)] for i in ids.tolist()), strict=True))
    return RunResult(
        scenario_name=summary["scenario"]["name"], scenario_digest=digest,
        status=summary["status"], reason=summary.get("reason", ""),
        t=arrays["t"], x=arrays["x"], y=arrays["y"], gamma=arrays["gamma"], u=arrays["u"],
        ids=ids, roles=tuple(e["role"] for e in entries.values()),
        out_neighbour=arrays["out_neighbour"].astype(np.int64),
        desired_radius={i: _float(e["desired_radius"]) for i, e in entries.items()},
        sync_leader={i: e["sync_leader"] for i, e in entries.items()
                     if e["role"] == "follower"},
        contacts=tuple(_rows(path / "contacts.csv", Contact._fields, _contact)),
        monitors=tuple(_rows(path / "monitors.csv", MonitorEvent._fields, _monitor)),
        switches=tuple(_rows(path / "switches.csv", Switch._fields, _switch)),
        min_distance=_float(summary["min_distance"]),
        min_distance_time=_float(summary["min_distance_time"]),
        duration_simulated=float(summary["duration_simulated"]),
        wall_time=float(summary["wall_time"]), safety_radius=scenario.safety_radius,
        target=target_start(scenario.target), contact_mode=summary["contact_mode"],
        turn_limit_binds={i: int(e["turn_limit_binds"]) for i, e in entries.items()
                          if "turn_limit_binds" in e},
        dt=_float(summary["dt"]),
        target_path=arrays.get("target", np.zeros((0, 2))),
        filter_active=arrays.get("filter_active", np.zeros(0)).astype(np.int64),
        obstacles=tuple(geometry(o) for o in scenario.obstacles),
        safety=summary.get("safety", {}),
        effort={i: Effort(*(_float(e["effort"][k]) for k in Effort._fields))
                for i, e in entries.items() if "effort" in e},  # absent in older files
    )


def _npz(raw: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(raw), allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def _float(v: Any) -> float:
    """A number of summary.json (null: not finite, written as NaN)."""
    return math.nan if v is None else float(v)


def _rows(file: Path, fields: tuple[str, ...],
          make: Callable[[dict[str, str]], Any]) -> list[Any]:
    reader = csv.DictReader(io.StringIO(_read(file, bytes.decode)))
    if reader.fieldnames != list(fields):
        raise ResultFilesError(f"{file}: columns {', '.join(reader.fieldnames or ['none'])},"
                               f" expected {', '.join(fields)}")
    return [make(row) for row in reader]


def _id(v: str) -> int | None:
    return None if v == "" else int(v)


def _contact(r: dict[str, str]) -> Contact:
    return Contact(int(r["a"]), int(r["b"]), float(r["start"]), float(r["end"]),
                   float(r["min_distance"]), float(r["penetration"]), float(r["x"]),
                   float(r["y"]), r["detectors"], r["kind"])


def _monitor(r: dict[str, str]) -> MonitorEvent:
    return MonitorEvent(float(r["t"]), int(r["agent"]), r["kind"], float(r["value"]),
                        r["detail"])


def _switch(r: dict[str, str]) -> Switch:
    return Switch(float(r["t"]), int(r["agent"]), _id(r["old"]), _id(r["new"]))
