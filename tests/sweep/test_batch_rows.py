"""A sweep's samples run in batches (sweep.outcome.run_batch, sim.batch) give the rows
each gives alone, and `--replay` of a batched row says it reproduced it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from circnav_phys.cli.main import main
from circnav_phys.sweep import ROWS_FILE, Classify, load_sweep, run_sample, run_sweep
from circnav_phys.sweep.exec import BATCH_AGENTS, BATCH_MAX, batch_size
from circnav_phys.sweep.outcome import run_batch
from circnav_phys.sweep.replay import replay_sample
from tests.paths import ROOT
from tests.sim.batch_cases import mixed

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"


def _jobs(mappings: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{"index": k, "params": {"k": k}, "scenario": m,
             "classify": Classify(window=0.2).model_dump(), "stop_on_contact": True}
            for k, m in enumerate(mappings)]


def _comparable(rows: Any) -> list[dict[str, Any]]:
    """Rows without the timing, which is the only thing allowed to differ."""
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def test_a_batch_gives_the_rows_of_the_samples_alone():
    mappings = mixed(28)
    overlap = json.loads(json.dumps(mappings[0]))
    overlap["agents"][1]["position"] = overlap["agents"][0]["position"]  # disks overlap
    jobs = _jobs([*mappings, overlap])
    together = run_batch(jobs)
    alone = [run_sample(job) for job in jobs]
    assert _comparable(together) == _comparable(alone)
    outcomes = {r["outcome"] for r in together}
    assert {"contact", "invalid"} <= outcomes and len(outcomes) >= 3
    assert all(r["wall_time"] > 0 for r in together)


def test_a_batch_that_cannot_run_together_runs_each_alone(monkeypatch):
    from circnav_phys.sim import batch as sbatch

    def broken(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("batch broke")

    monkeypatch.setattr(sbatch, "simulate_batch", broken)
    jobs = _jobs(mixed(3))
    assert _comparable(run_batch(jobs)) == _comparable([run_sample(j) for j in jobs])


def test_the_batch_size_is_chosen_from_the_samples_workers_and_agents():
    assert batch_size(5, 1000, 2, 4) == 5  # asked
    assert batch_size(None, 1000, 2, 4) == BATCH_MAX
    assert batch_size(None, 24, 2, 4) == 6  # two batches per worker
    assert batch_size(None, 3, 2, 4) == 1
    assert batch_size(None, 1000, 2, 100) == BATCH_AGENTS // 100
    assert batch_size(None, 1000, 2, 5000) == 1


def _sweep_file(tmp_path: Path) -> Path:
    data = {"base": str(CASE1), "samples": 12, "seed": 4, "stop_on_contact": True,
            "set": {"duration": 0.3, "sensor.bearing_noise": 0.002},
            "vary": {"perturb_heading": {"offset": [-0.2, 0.0, 0.2], "sd": 0.01}},
            "classify": {"window": 0.2}}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _rows(out: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in (out / ROWS_FILE).read_text().splitlines()]
    return sorted(rows, key=lambda r: r["index"])


def test_a_batched_sweep_writes_the_rows_of_a_sample_by_sample_one(tmp_path):
    sweep = load_sweep(_sweep_file(tmp_path))
    run_sweep(sweep, tmp_path / "batched", workers=1, figures=False, batch=5)
    run_sweep(sweep, tmp_path / "alone", workers=1, figures=False, batch=1)
    batched = _rows(tmp_path / "batched")
    assert _comparable(batched) == _comparable(_rows(tmp_path / "alone"))
    summary = json.loads((tmp_path / "batched" / "sweep_summary.json").read_text())
    assert summary["execution"]["batch"] == 5
    # --replay's comparison of a rerun with the row says each reproduced it
    recorded = {r["index"]: r for r in batched}
    for i in (0, 7, 11):
        rep = replay_sample(sweep, i, tmp_path / f"replay{i}", rows=recorded, figures=False)
        assert rep.recorded is not None and rep.differences == ()


def test_batch_must_be_a_whole_number_of_at_least_one(tmp_path, capsys):
    path = _sweep_file(tmp_path)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--batch", "0"]) == 2
    assert "--batch must be >= 1" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    with pytest.raises(Exception, match="batch"):
        run_sweep(load_sweep(path), tmp_path / "p", batch=0)


@pytest.mark.slow
def test_a_few_hundred_batched_samples_give_the_rows_alone():
    jobs = _jobs(mixed(280, duration=1.0))
    for start in range(0, len(jobs), 16):
        chunk = jobs[start:start + 16]
        assert _comparable(run_batch(chunk)) == _comparable([run_sample(j) for j in chunk])
