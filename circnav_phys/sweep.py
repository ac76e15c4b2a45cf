"""Monte-Carlo sweeps: many seeded runs of one base scenario, classified (``circnav sweep``).

A sweep file names a base scenario and what varies (docs/performance.md has the format):

    base: ../paper/case1_admissible.yaml
    samples: 1000
    seed: 7
    vary:
      perturb_position: {sd: [0.0, 0.1, 0.3, 1.0]}   # m, Gaussian, per follower
      perturb_heading: {offset: [-0.1, 0.0, 0.1]}    # rad, added to every follower
      follower_gains.mu: {grid: [0.05, 0.5, 2.0]}

*Levels* (``grid`` lists, and list-valued ``sd`` / ``offset`` of a perturbation) are
crossed into cells; sample i belongs to cell ``i mod n_cells``, so every cell gets
samples evenly. *Draws* (``choice``, ``uniform``, ``normal``, and the Gaussian parts of
perturbations) come from the sample's own generator, seeded by
``SeedSequence(sweep seed, spawn_key=(i,))``: a sample is the same whichever process,
machine or order runs it. Each sample's mapping is built here and validated by
:func:`~circnav_phys.scenario.scenario_from_mapping` in the worker, so a sample made
impossible by its perturbation (overlapping disks) is recorded as ``invalid`` with the
loader's message, and one that raises as ``error``; neither stops the sweep.

Outcomes, in order of precedence (thresholds in :class:`Classify`):

- ``contact``: any contact episode (two disks closer than 2 R_s);
- ``diverged``: the run stopped on a non-finite command or position;
- ``converged_safe``: no contact, ran to the end, every agent's final radius error and
  every follower's final turn-rate error against its leader within tolerance;
- ``not_converged``: no contact, ran to the end, outside those tolerances;
- ``error`` / ``invalid``: see above (excluded from the rates' denominators).

Execution (:func:`run_sweep`) is a local process pool or a Dask cluster; finished rows
are appended to ``samples.jsonl`` one line each, so a rerun into the same directory
skips them and an interrupt loses only the samples in flight.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .scenario import Scenario, ScenarioError, load_scenario, scenario_from_mapping
from .validation import (
    InputError,
    Issue,
    allowed_keys,
    format_path,
    issues_from_pydantic,
    read_yaml_file,
    suggest,
)

__all__ = [
    "OUTCOMES",
    "Classify",
    "LoadedSweep",
    "Sweep",
    "SweepError",
    "classify",
    "load_sweep",
    "run_sample",
    "run_sweep",
    "sample_job",
    "wilson",
]

OUTCOMES = ("converged_safe", "contact", "diverged", "not_converged", "error", "invalid")
#: Outcomes that are runs of the law (the denominators of success rates).
RUN_OUTCOMES = ("converged_safe", "contact", "diverged", "not_converged")
ROWS_FILE = "samples.jsonl"
MANIFEST_FILE = "sweep.json"
PERTURBATIONS = ("perturb_position", "perturb_heading")
_Z95 = 1.959963984540054  # two-sided 95 % normal quantile, for Wilson intervals


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


Scalar = float | int | str | bool
Level = float | list[float]


class Values(_Model):
    """How one scenario value varies: exactly one of the four keys."""

    grid: Annotated[list[Scalar], Field(min_length=1)] | None = None
    """Levels, crossed with the other levels into cells."""
    choice: Annotated[list[Scalar], Field(min_length=1)] | None = None
    """Drawn uniformly per sample."""
    uniform: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None
    """[low, high], drawn per sample."""
    normal: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None
    """[mean, sd], drawn per sample."""

    @model_validator(mode="after")
    def _one(self) -> Values:
        given = [k for k in ("grid", "choice", "uniform", "normal") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("needs exactly one of grid, choice, uniform, normal")
        if self.uniform is not None and not self.uniform[0] <= self.uniform[1]:
            raise ValueError("uniform: [low, high] needs low <= high")
        if self.normal is not None and self.normal[1] < 0:
            raise ValueError("normal: [mean, sd] needs sd >= 0")
        return self


class Perturbation(_Model):
    """A perturbation of starting states: Gaussian ``sd`` (m or rad) per agent, plus a
    common ``offset`` (headings only, rad). A list is a set of levels."""

    sd: Level = 0.0
    offset: Level = 0.0
    agents: Literal["followers", "all"] | list[int] = "followers"

    @model_validator(mode="after")
    def _check(self) -> Perturbation:
        for v in _as_list(self.sd):
            if v < 0:
                raise ValueError("sd must be >= 0")
        if isinstance(self.sd, list) and not self.sd or isinstance(self.offset, list) and not \
                self.offset:
            raise ValueError("a list of levels must not be empty")
        return self


class Classify(_Model):
    """Thresholds of the outcome classification (*choice*, stated in every summary)."""

    radius_tolerance: Annotated[float, Field(gt=0)] = 0.5
    """m: |final radius - desired radius| of every agent at the end."""
    turn_rate_tolerance: Annotated[float, Field(gt=0)] = 0.05
    """rad/s: |u_i - u_leader| of every follower at the end."""


class Sweep(_Model):
    """A validated sweep file."""

    base: Annotated[str, Field(min_length=1)]
    samples: Annotated[int, Field(ge=1, le=10_000_000)]
    seed: Annotated[int, Field(ge=0)] = 0
    description: str = ""
    set: dict[str, Any] = Field(default_factory=dict)
    """Fixed overrides of the base, by dotted path, applied before ``vary``."""
    vary: dict[str, dict[str, Any]] = Field(default_factory=dict)
    classify: Classify = Field(default_factory=Classify)
    stop_on_contact: bool = False
    """End a sample's run at its first contact (its outcome is known; saves time)."""


class SweepError(InputError):
    """A sweep file or output directory that cannot be used, with every problem."""


@dataclass(frozen=True)
class Axis:
    """One level axis: a column name and its values."""

    name: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class LoadedSweep:
    """A sweep with its base mapping, paths resolved, and its level axes."""

    spec: Sweep
    source: str
    base_path: Path
    base: Mapping[str, Any]
    values: Mapping[str, Values]
    perturbations: Mapping[str, Perturbation]
    paths: Mapping[str, tuple[int | str, ...]]
    axes: tuple[Axis, ...]
    digest: str

    @property
    def n_cells(self) -> int:
        return math.prod(len(a.values) for a in self.axes)


# ------------------------------------------------------------------ loading


def _as_list(v: Level) -> list[float]:
    return list(v) if isinstance(v, list) else [v]


_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def parse_path(text: str) -> tuple[int | str, ...] | None:
    """``agents[2].speed`` -> ("agents", 2, "speed"); None if malformed."""
    parts: list[int | str] = []
    pos = 0
    while pos < len(text):
        if parts and text[pos] == ".":
            pos += 1
        m = _TOKEN.match(text, pos)
        if m is None:
            return None
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    return tuple(parts) if parts and isinstance(parts[0], str) else None


def _path_problem(base: Mapping[str, Any], parts: Sequence[int | str]) -> str | None:
    """Why ``parts`` names no value of a scenario like ``base`` (None: it does)."""
    node: Any = base
    loc: list[int | str] = []
    for part in parts:
        where = format_path(loc) or "the scenario"
        if isinstance(part, int):
            if not isinstance(node, list):
                return f"{where} is not a list"
            if part >= len(node):
                return f"{where} has {len(node)} item(s), no [{part}]"
            node = node[part]
        elif loc and loc[-1] == "gains":  # per-agent gain overrides: any name
            node = node.get(part) if isinstance(node, Mapping) else None
        else:
            allowed = allowed_keys(Scenario, loc)
            if part not in allowed:
                return (f"unknown key '{part}' in {where}{suggest(part, allowed)}"
                        + (f" (allowed: {', '.join(allowed)})" if allowed else ""))
            node = node.get(part) if isinstance(node, Mapping) else None
        loc.append(part)
    return None


def load_sweep(path: str | Path) -> LoadedSweep:
    """Read and validate a sweep file and its base scenario; raise :class:`SweepError`."""
    p = Path(path)
    source = str(p)
    data = read_yaml_file(p, SweepError)
    if not isinstance(data, Mapping):
        raise SweepError([Issue("", "must be a mapping of keys")], source)
    try:
        spec = Sweep.model_validate(dict(data))
    except ValidationError as exc:
        raise SweepError(issues_from_pydantic(exc, dict(data), Sweep), source) from None
    base_path = (p.parent / spec.base).resolve()
    try:
        load_scenario(base_path)
    except ScenarioError as exc:
        raise SweepError([Issue("base", f"{spec.base}: {exc}")], source) from None
    base = read_yaml_file(base_path, SweepError)
    assert isinstance(base, Mapping)  # load_scenario accepted it: a mapping
    issues: list[Issue] = []
    values: dict[str, Values] = {}
    perturbations: dict[str, Perturbation] = {}
    paths: dict[str, tuple[int | str, ...]] = {}
    axes: list[Axis] = []
    for key in spec.set:
        parts = parse_path(key)
        problem = "not a dotted path" if parts is None else _path_problem(base, parts)
        if problem:
            issues.append(Issue(f"set.{key}", problem))
        else:
            assert parts is not None
            paths[key] = parts
    for key, entry in spec.vary.items():
        model: type[Values] | type[Perturbation] = Perturbation if key in PERTURBATIONS else Values
        parts = parse_path(key)
        if model is Values:
            problem = "not a dotted path" if parts is None else _path_problem(base, parts)
            if problem:
                single = parts is not None and len(parts) == 1
                hint = suggest(key, PERTURBATIONS) if single and "did you" not in problem else ""
                issues.append(Issue(f"vary.{key}", problem + hint))
                continue
        try:
            parsed = model.model_validate(entry)
        except ValidationError as exc:
            for i in issues_from_pydantic(exc, entry, model):
                issues.append(Issue(f"vary.{key}" + (f".{i.path}" if i.path else ""), i.message))
            continue
        if isinstance(parsed, Perturbation):
            if key == "perturb_position" and parsed.offset != 0.0:
                issues.append(Issue(f"vary.{key}.offset", "applies to perturb_heading only"))
            perturbations[key] = parsed
            for sub in ("sd", "offset"):
                level = getattr(parsed, sub)
                if isinstance(level, list):
                    axes.append(Axis(f"{key}.{sub}", tuple(level)))
            continue
        assert parts is not None
        paths[key] = parts
        values[key] = parsed
        if parsed.grid is not None:
            axes.append(Axis(key, tuple(parsed.grid)))
    if issues:
        raise SweepError(issues, source)
    digest = hashlib.sha256(json.dumps(
        {"sweep": spec.model_dump(exclude={"description"}), "base": base},
        sort_keys=True, default=str).encode()).hexdigest()
    loaded = LoadedSweep(spec, source, base_path, base, values, perturbations, paths,
                         tuple(axes), digest)
    try:  # the first sample, unperturbed draws aside, must at least be a scenario
        scenario_from_mapping(sample_job(loaded, 0)["scenario"], source=f"{source}: sample 0")
    except ScenarioError as exc:
        if not spec.vary:
            raise SweepError([Issue("set", str(exc))], source) from None
    return loaded


# ------------------------------------------------------------------ samples


def _set_path(data: Any, parts: Sequence[int | str], value: Any) -> None:
    node = data
    for part, nxt in itertools.pairwise(parts):
        if isinstance(part, int):
            node = node[part]
        else:
            if not isinstance(node.get(part), dict | list):
                node[part] = [] if isinstance(nxt, int) else {}
            node = node[part]
    node[parts[-1]] = value


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return v


def sample_job(sweep: LoadedSweep, index: int) -> dict[str, Any]:
    """Sample ``index``: its scenario mapping and the parameter values it was given."""
    spec = sweep.spec
    ss = np.random.SeedSequence(spec.seed, spawn_key=(index,))
    run_ss, draw_ss = ss.spawn(2)
    rng = np.random.default_rng(draw_ss)
    data = copy.deepcopy(dict(sweep.base))
    cell: dict[str, Any] = {}
    rest = index % max(sweep.n_cells, 1)
    for axis in reversed(sweep.axes):  # mixed radix, last axis fastest
        rest, k = divmod(rest, len(axis.values))
        cell[axis.name] = axis.values[k]
    params: dict[str, Any] = dict(cell)
    if "seed" not in spec.set and "seed" not in spec.vary:
        data["seed"] = int(run_ss.generate_state(1)[0])
    for key, value in spec.set.items():
        _set_path(data, sweep.paths[key], copy.deepcopy(value))
    for key, v in sweep.values.items():
        if v.grid is not None:
            value = cell[key]
        elif v.choice is not None:
            value = v.choice[int(rng.integers(len(v.choice)))]
        elif v.uniform is not None:
            lo, hi = v.uniform
            value = float(rng.uniform(lo, hi))
        else:
            assert v.normal is not None
            mean, sd = v.normal
            value = float(rng.normal(mean, sd))
        value = _plain(value)
        _set_path(data, sweep.paths[key], value)
        params[key] = value
    for key, pert in sweep.perturbations.items():
        sd = cell.get(f"{key}.sd", pert.sd)
        offset = cell.get(f"{key}.offset", pert.offset)
        params[f"{key}.sd"], params[f"{key}.offset"] = sd, offset
        for agent in data.get("agents", []):
            chosen = (pert.agents == "all" or (pert.agents == "followers"
                      and agent.get("role") == "follower")
                      or (isinstance(pert.agents, list) and agent.get("id") in pert.agents))
            z = rng.standard_normal(2)  # drawn for every agent: cells share the stream
            if not chosen:
                continue
            if key == "perturb_position":
                agent["position"] = [float(agent["position"][0] + sd * z[0]),
                                     float(agent["position"][1] + sd * z[1])]
            else:
                agent["heading"] = float(agent["heading"] + offset + sd * z[0])
    data["recording"] = {**data.get("recording", {}), "keep": "summary"}
    return {"index": index, "params": params, "scenario": data,
            "classify": spec.classify.model_dump(), "stop_on_contact": spec.stop_on_contact}


# ------------------------------------------------------------------ one sample


def classify(summary: Mapping[str, Any], thresholds: Classify) -> tuple[str, str]:
    """The outcome of a finished run from its summary (summary.json's fields), and why."""
    if summary["contacts"]:
        return "contact", f"{summary['contacts']} contact(s), first at" \
                          f" t = {summary['first_contact_time']:.4g} s"
    if summary["status"] == "diverged":
        return "diverged", summary["reason"]
    if summary["status"] != "completed":
        return "error", f"run {summary['status']}: {summary['reason']}"
    worst_r, worst_u = _final_errors(summary)
    if not worst_r <= thresholds.radius_tolerance:
        return "not_converged", f"radius error {worst_r:.3g} m > {thresholds.radius_tolerance}"
    if not worst_u <= thresholds.turn_rate_tolerance:
        return "not_converged", (f"turn-rate error {worst_u:.3g} rad/s >"
                                 f" {thresholds.turn_rate_tolerance}")
    return "converged_safe", ""


def _final_errors(summary: Mapping[str, Any]) -> tuple[float, float]:
    """Largest |final radius error| (m) and follower |turn-rate error| (rad/s); NaN
    (never within tolerance) where one is undefined for a present agent."""
    worst_r = worst_u = 0.0
    for a in summary["agents"].values():
        if not a["present_at_end"]:
            continue
        e = a["final_radius_error"]
        worst_r = max(worst_r, math.inf if e is None else abs(e))
        if a["role"] == "follower":
            s = a.get("turn_rate_sync_error")
            worst_u = max(worst_u, math.inf if s is None else abs(s))
    return worst_r, worst_u


def run_sample(job: Mapping[str, Any]) -> dict[str, Any]:
    """Validate, check and run one sample; never raises (an exception is its outcome)."""
    from . import __version__
    from .checks import check_scenario
    from .results import summary_dict
    from .world import simulate

    start = time.perf_counter()
    row: dict[str, Any] = {"index": job["index"], "outcome": "error", "message": "",
                           **{f"param:{k}": v for k, v in job["params"].items()}}
    for key in ("seed", "status", "admissible", "failed_conditions", "contacts",
                "min_distance", "min_distance_time", "first_contact_time", "first_monitor",
                "first_monitor_time", "first_monitor_agent", "max_radius_error",
                "max_turn_rate_error", "duration_simulated"):
        row[key] = None
    row["seed"] = job["scenario"].get("seed")
    try:
        scenario = scenario_from_mapping(job["scenario"], source=f"sample {job['index']}")
    except ScenarioError as exc:
        row["outcome"] = "invalid"
        row["message"] = "; ".join(f"{i.path}: {i.message}" for i in exc.issues)
        row["wall_time"] = time.perf_counter() - start
        return row
    try:
        report = check_scenario(scenario)
        row["admissible"] = bool(report["all_hold"])
        row["failed_conditions"] = " ".join(
            f"{a['id']}:{c['name']}" for a in report["agents"] for c in a["conditions"]
            if c["counted"] and not c["holds"]) + "".join(
            f" leaders:{c['name']}" for c in report.get("pairs", []) if c.get("counted")
            and not c.get("holds"))
        result = simulate(scenario, stop_on_contact=bool(job["stop_on_contact"]))
        summary = summary_dict(result, __version__)
        thresholds = Classify.model_validate(job["classify"])
        row["outcome"], row["message"] = classify(summary, thresholds)
        firsts = [m for m in result.monitors if m.kind not in ("no_path",)] or list(result.monitors)
        row.update(
            status=summary["status"], contacts=summary["contacts"],
            min_distance=summary["min_distance"], min_distance_time=summary["min_distance_time"],
            first_contact_time=summary["first_contact_time"],
            first_monitor=firsts[0].kind if firsts else None,
            first_monitor_time=firsts[0].t if firsts else None,
            first_monitor_agent=firsts[0].agent if firsts else None,
            duration_simulated=summary["duration_simulated"])
        worst_r, worst_u = _final_errors(summary)
        row["max_radius_error"] = worst_r if math.isfinite(worst_r) else None
        row["max_turn_rate_error"] = worst_u if math.isfinite(worst_u) else None
    except Exception as exc:  # noqa: BLE001 - a failing sample is an outcome, not a crash
        row["outcome"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc}"
    row["wall_time"] = time.perf_counter() - start
    return row


# ------------------------------------------------------------------ execution


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C


def _run_local(jobs: Iterable[dict[str, Any]], workers: int,
               on_row: Callable[[dict[str, Any]], None]) -> None:
    """A process pool; at most ``2 * workers`` samples are queued at once."""
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
    pending: set[Future[dict[str, Any]]] = set()
    it: Iterator[dict[str, Any]] = iter(jobs)
    try:
        for job in itertools.islice(it, 2 * workers):
            pending.add(pool.submit(run_sample, job))
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                on_row(f.result())
                following = next(it, None)
                if following is not None:
                    pending.add(pool.submit(run_sample, following))
    except BaseException:
        for f in pending:
            f.cancel()
        # Samples in flight are dropped (a rerun does them): stop their processes now
        # rather than wait for them. ProcessPoolExecutor has no public terminate.
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _run_dask(jobs: Iterable[dict[str, Any]], address: str,
              on_row: Callable[[dict[str, Any]], None]) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise SweepError([Issue("--scheduler", "needs dask: pip install 'circnav-phys[dask]'")],
                         "circnav sweep") from None
    with Client(address) as client:
        futures = client.map(run_sample, list(jobs), pure=False)
        try:
            for f in as_completed(futures):
                on_row(f.result())
        except BaseException:
            client.cancel(futures)
            raise


def _read_rows(path: Path) -> dict[int, dict[str, Any]]:
    """Finished rows by index; a torn last line (an interrupted append) is ignored."""
    rows: dict[int, dict[str, Any]] = {}
    if not path.is_file():
        return rows
    with path.open(encoding="utf-8") as fh:
        for line in fh:
            try:
                row = json.loads(line)
            except ValueError:
                continue
            if isinstance(row, dict) and isinstance(row.get("index"), int):
                rows[row["index"]] = row
    return rows


def _manifest(sweep: LoadedSweep) -> dict[str, Any]:
    return {"sweep": sweep.source, "sha256": sweep.digest, "samples": sweep.spec.samples,
            "base": str(sweep.base_path)}


def prepare_out(sweep: LoadedSweep, out: Path) -> dict[int, dict[str, Any]]:
    """Create ``out`` or check it holds this sweep; return the rows already finished."""
    manifest = out / MANIFEST_FILE
    if out.exists() and not out.is_dir():
        raise SweepError([Issue("--out", f"{out} exists and is not a directory")], str(out))
    if manifest.is_file():
        try:
            previous = json.loads(manifest.read_text())["sha256"]
        except (OSError, ValueError, KeyError, TypeError):
            previous = None
        if previous != sweep.digest:
            raise SweepError([Issue("--out", f"{out} holds results of a different sweep (use"
                                    " another --out)")], str(out))
    elif out.exists() and any(not e.name.startswith(".") for e in out.iterdir()):
        raise SweepError([Issue("--out", f"{out} is not empty and holds no sweep")], str(out))
    out.mkdir(parents=True, exist_ok=True)
    if not manifest.is_file():
        from .results import atomic_write

        atomic_write(manifest, (json.dumps(_manifest(sweep), indent=2) + "\n").encode())
    return _read_rows(out / ROWS_FILE)


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_sweep` did."""

    rows: tuple[dict[str, Any], ...]
    """Every finished row, by sample index."""
    ran: int
    """Samples run now (the others were finished before)."""
    complete: bool
    """All samples finished."""
    interrupted: bool
    files: tuple[Path, ...]


def run_sweep(
    sweep: LoadedSweep,
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = False,
    figures: bool = True,
    limit: int | None = None,
) -> SweepRun:
    """Run the unfinished samples of ``sweep`` into ``out``, then write the table,
    ``sweep_summary.json`` and the figures. ``limit`` runs at most that many now."""
    from .sweep_report import write_outputs

    done = prepare_out(sweep, out)
    todo = [i for i in range(sweep.spec.samples) if i not in done]
    if limit is not None:
        todo = todo[:limit]
    n_workers = workers or os.cpu_count() or 1
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=sweep.spec.samples, initial=len(done), unit="run", desc="sweep",
                   smoothing=0.05, mininterval=1.0)
    ran = 0
    start = time.perf_counter()
    interrupted = False
    with (out / ROWS_FILE).open("a", encoding="utf-8") as fh:

        def on_row(row: dict[str, Any]) -> None:
            nonlocal ran
            # One write per finished sample, flushed: a crash loses at most a torn
            # last line, which _read_rows ignores.
            fh.write(json.dumps(row, sort_keys=True) + "\n")
            fh.flush()
            done[row["index"]] = row
            ran += 1
            if bar is not None:
                bar.update(1)

        jobs = (sample_job(sweep, i) for i in todo)
        try:
            if scheduler:
                _run_dask(jobs, scheduler, on_row)
            else:
                _run_local(jobs, n_workers, on_row)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if bar is not None:
                bar.close()
    rows = tuple(done[i] for i in sorted(done))
    complete = len(rows) == sweep.spec.samples
    files = write_outputs(sweep, out, rows, complete=complete, figures=figures,
                          execution={"workers": None if scheduler else n_workers,
                                     "scheduler": scheduler, "ran_now": ran,
                                     "wall_time_now": time.perf_counter() - start})
    return SweepRun(rows, ran, complete, interrupted, tuple(files))


def wilson(k: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval for k successes in n trials (95 % by default)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (0.0 if k == 0 else max(0.0, centre - half),
            1.0 if k == n else min(1.0, centre + half))
