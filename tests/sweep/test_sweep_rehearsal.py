"""A local sweep's workers start with what a worker's first batch would load (issue 23):
the parent rehearses the first batch before it forks them (sweep.outcome.rehearse,
sweep.backends.run_local), which changes no row and never delays a stop."""

from __future__ import annotations

import json
import multiprocessing
import subprocess
import sys
import textwrap
import threading
from pathlib import Path
from typing import Any

import pytest
import yaml

from circnav_phys.sweep import ROWS_FILE, backends, load_sweep, run_sample, run_sweep
from circnav_phys.version import version
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"

fork_only = pytest.mark.skipif(multiprocessing.get_start_method() != "fork",
                               reason="the rehearsal is for forked workers")


def _sweep_file(tmp_path: Path, duration: float = 0.3) -> Path:
    data: dict[str, Any] = {"base": str(CASE1), "samples": 6, "seed": 3,
                            "stop_on_contact": True, "set": {"duration": duration},
                            "vary": {"perturb_heading": {"sd": 0.01}}}
    if duration < 1:
        data["classify"] = {"window": 0.2}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_after_the_rehearsal_a_batch_imports_and_loads_nothing_more(tmp_path):
    """In a fresh process: the rehearsal loads the batch's compiled entry points, and a
    real batch after it (10 s runs near the formation: judged, the Euler step's boundary
    computed) imports no module it did not. Without the rehearsal the same batch imports
    dozens (the control), scipy.optimize among them."""
    code = textwrap.dedent(f"""
        import json, sys
        from circnav_phys.sim._kernels import batch as kbatch
        from circnav_phys.sweep import load_sweep
        from circnav_phys.sweep.outcome import rehearse, run_batch
        from circnav_phys.sweep.sample import sample_job
        sweep = load_sweep({str(_sweep_file(tmp_path, 10.0))!r})
        jobs = [sample_job(sweep, i) for i in range(4)]
        rehearsed = sys.argv[1] == "yes"
        if rehearsed:
            rehearse(jobs[:2])
        loaded = len(kbatch.step_all.signatures)
        before = set(sys.modules)
        rows = run_batch(jobs[2:])
        print(json.dumps({{"loaded": loaded, "new": sorted(set(sys.modules) - before),
                          "outcomes": [r["outcome"] for r in rows],
                          "convergence": [r["convergence"] for r in rows]}}))
    """)
    got = {}
    for arm in ("yes", "no"):
        out = subprocess.run([sys.executable, "-c", code, arm], capture_output=True,
                             text=True, check=True, cwd=ROOT).stdout
        got[arm] = json.loads(out.splitlines()[-1])
    assert got["yes"]["loaded"] >= 1 and got["yes"]["new"] == []
    assert all(c is not None for c in got["yes"]["convergence"])  # the judge ran
    assert got["no"]["loaded"] == 0 and len(got["no"]["new"]) > 10
    assert "scipy.optimize" in got["no"]["new"]  # the judgement's, not the short runs'
    assert got["yes"]["outcomes"] == got["no"]["outcomes"]


def _rows(out: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in (out / ROWS_FILE).read_text().splitlines()]
    return sorted(({k: v for k, v in r.items() if k != "wall_time"} for r in rows),
                  key=lambda r: r["index"])


@fork_only
def test_a_rehearsed_sweep_on_two_workers_writes_the_rows_of_each_sample_alone(
        tmp_path, monkeypatch):
    sweep = load_sweep(_sweep_file(tmp_path))
    calls: list[int] = []
    real = backends.rehearse
    monkeypatch.setattr(backends, "rehearse", lambda jobs: (calls.append(len(jobs)),
                                                            real(jobs)))
    run_sweep(sweep, tmp_path / "out", workers=2, figures=False, batch=3)
    assert calls == [3]
    from circnav_phys.sweep.sample import sample_job

    alone = [{k: v for k, v in run_sample(sample_job(sweep, i)).items() if k != "wall_time"}
             for i in range(6)]
    assert _rows(tmp_path / "out") == alone


@fork_only
def test_a_stop_during_the_rehearsal_ends_the_sweep_without_forking(monkeypatch):
    release = threading.Event()
    started = threading.Event()

    def slow(jobs: Any) -> None:  # a rehearsal compiling on a cold cache
        started.set()
        release.wait(30)

    monkeypatch.setattr(backends, "rehearse", slow)
    rows: list[Any] = []
    forked: list[Any] = []
    monkeypatch.setattr(backends, "ProcessPoolExecutor",
                        lambda *a, **k: forked.append(1))  # would fail if called
    try:
        backends.run_local(iter([{"index": 0}, {"index": 1}]), 2, rows.append,
                           lambda: started.is_set(), batch=1)
        assert started.is_set() and not release.is_set()  # returned mid-rehearsal
    finally:
        release.set()
    assert rows == [] and forked == []


def test_the_version_is_read_once_per_process():
    version.cache_clear()
    first = version()
    assert version() is first and version.cache_info().hits >= 1
