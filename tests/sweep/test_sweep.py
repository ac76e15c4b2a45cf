"""Sweeps: samples are seeded and reproducible, outcomes are classified right, a sweep
resumes where it stopped, and the local pool and a Dask cluster give the same table."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from circnav_phys.cli.main import main
from circnav_phys.results.summary import summary_dict
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.world import simulate
from circnav_phys.sweep import (
    ROWS_FILE,
    Classify,
    SweepError,
    classify,
    load_sweep,
    run_sample,
    run_sweep,
    sample_job,
    wilson,
)
from tests.conftest import HEAD_ON
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"


def _sweep_file(tmp_path: Path, **changes: Any) -> Path:
    """A tiny sweep of Case 1's admissible variant: 0.3 s runs with ideal sensing."""
    data: dict[str, Any] = {
        "base": str(CASE1), "samples": 6, "seed": 3,
        "set": {"duration": 0.3, "sensor.model": "ideal"},
        "vary": {"perturb_position": {"sd": [0.0, 0.05]},
                 "perturb_heading": {"offset": [-0.2, 0.0, 0.2], "sd": 0.01}},
    }
    data.update(changes)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _comparable(rows: Any) -> list[dict[str, Any]]:
    """Rows without the timing, which is the only thing allowed to differ."""
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def _job(mapping: dict[str, Any], **classify_: Any) -> dict[str, Any]:
    return {"index": 0, "params": {}, "scenario": mapping,
            "classify": Classify(**classify_).model_dump(), "stop_on_contact": False}


def _case1(**changes: Any) -> dict[str, Any]:
    data = yaml.safe_load(CASE1.read_text())
    data.update(changes)
    data["sensor"] = {**data["sensor"], "model": "ideal"}
    return data


# ------------------------------------------------------------------ classification


def test_head_on_run_is_a_contact() -> None:
    row = run_sample(_job(copy.deepcopy(HEAD_ON)))
    assert row["outcome"] == "contact"
    assert row["contacts"] == 1 and row["min_distance"] < 6.0
    assert row["first_contact_time"] == pytest.approx((20.0 - 6.0) / 60.0, abs=1e-3)


def test_formation_start_converges_safely_and_a_heading_offset_does_not() -> None:
    # judged over the last 5 s (classify.window): a 10 s run, past the transient
    good = run_sample(_job(_case1(duration=10.0)))
    assert good["outcome"] == "converging", good["message"]
    assert good["admissible"] is True and good["max_radius_error"] < 0.5
    assert good["convergence"] == "converging" and good["window_start"] == pytest.approx(5.0)
    bad = _case1(duration=0.5)
    for a in bad["agents"][1:]:
        a["heading"] -= 0.2
    row = run_sample(_job(bad))
    assert row["outcome"] == "not_converged"
    assert "radius error up to" in row["message"]
    assert row["admissible"] is False and "in_admissible_set" in row["failed_conditions"]


def test_overlapping_sample_is_invalid_with_the_loaders_message() -> None:
    data = _case1(duration=0.1)
    data["agents"][1]["position"] = [8.0, 1.0]  # on the leader
    row = run_sample(_job(data))
    assert row["outcome"] == "invalid"
    assert "agents[1].position: disk overlaps" in row["message"]


def test_a_sample_that_raises_is_an_error_not_a_crash() -> None:
    job = _job(_case1(duration=0.1))
    job["classify"] = {"radius_tolerance": -1.0}  # fails inside the worker
    row = run_sample(job)
    assert row["outcome"] == "error" and "ValidationError" in row["message"]


def test_diverged_and_stopped_runs_from_their_summaries() -> None:
    scenario = scenario_from_mapping(_case1(duration=0.05))
    strict = Classify(radius_tolerance=1e-9).tolerances()
    base = summary_dict(simulate(scenario), "t", scenario, strict)
    diverged = {**base, "status": "diverged", "reason": "non-finite command"}
    assert classify(diverged) == ("diverged", "non-finite command")
    aborted = {**base, "status": "aborted", "reason": "stopped"}
    assert classify(aborted)[0] == "error"
    assert classify(base)[0] == "not_converged"


def test_summary_recording_keeps_the_summary_and_two_frames() -> None:
    data = _case1(duration=0.2)
    full = simulate(scenario_from_mapping(data))
    data["recording"] = {"keep": "summary"}
    short = simulate(scenario_from_mapping(data))
    assert len(short.t) == 2 and len(full.t) == 201
    scenario = scenario_from_mapping(data)
    a, b = summary_dict(full, "t", scenario), summary_dict(short, "t", scenario)
    a.pop("wall_time"), b.pop("wall_time")
    a.pop("scenario"), b.pop("scenario")
    assert a == b
    assert list(short.u[0]) == list(full.u[0])


def test_wilson_interval() -> None:
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson(5, 10)
    assert (lo, hi) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert all(math.isnan(v) for v in wilson(0, 0))
    for n in range(1, 40):  # the point estimate is inside its interval, exactly at 0 and 1
        for k in (0, n):
            lo, hi = wilson(k, n)
            assert lo <= k / n <= hi


# ------------------------------------------------------------------ the sweep file


def test_samples_are_seeded_by_index_and_cells_are_even(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep_file(tmp_path))
    assert sweep.n_cells == 6
    jobs = [sample_job(sweep, i) for i in range(12)]
    assert jobs[3] == sample_job(sweep, 3)
    assert jobs[0]["scenario"] != jobs[6]["scenario"]  # same cell, other draws
    assert jobs[0]["params"] == jobs[6]["params"]
    cells = {(j["params"]["perturb_position.sd"], j["params"]["perturb_heading.offset"])
             for j in jobs[:6]}
    assert len(cells) == 6
    assert jobs[0]["scenario"]["recording"]["keep"] == "summary"
    leader = jobs[1]["scenario"]["agents"][0]
    assert leader["position"] == [8.0, 0.0] and leader["heading"] == 1.5708


@pytest.mark.parametrize(("vary", "expected"), [
    ({"follower_gains.muu": {"grid": [1.0]}}, "did you mean 'mu'"),
    ({"agents[9].speed": {"grid": [1.0]}}, "has 4 item(s), no [9]"),
    ({"perturb_positon": {"sd": 0.1}}, "did you mean 'perturb_position'"),
    ({"follower_gains.mu": {"grid": [1.0], "uniform": [0, 1]}}, "exactly one of"),
    ({"perturb_heading": {"sd": -1.0}}, "sd must be >= 0"),
])
def test_bad_sweep_files_name_the_path(tmp_path: Path, vary: dict[str, Any],
                                       expected: str) -> None:
    with pytest.raises(SweepError) as err:
        load_sweep(_sweep_file(tmp_path, vary=vary))
    assert expected in str(err.value)


def test_dotted_paths_reach_gains_and_agents(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep_file(tmp_path, vary={
        "follower_gains.mu": {"grid": [0.05, 2.0]},
        "agents[2].speed": {"uniform": [35.0, 37.0]},
        "agents[3].gains.kappa": {"choice": [1.0, 3.0]}}))
    job = sample_job(sweep, 1)
    s = job["scenario"]
    assert s["follower_gains"]["mu"] == 2.0
    assert 35.0 <= s["agents"][2]["speed"] <= 37.0
    assert s["agents"][3]["gains"]["kappa"] in (1.0, 3.0)
    scenario_from_mapping(s)


# ------------------------------------------------------------------ execution


def test_resume_runs_only_the_missing_samples(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep_file(tmp_path))
    first = run_sweep(sweep, tmp_path / "a", workers=2, limit=4, figures=False)
    assert first.ran == 4 and not first.complete
    with (tmp_path / "a" / ROWS_FILE).open("a") as fh:
        fh.write('{"index": 5, "outc')  # a torn line, as a kill mid-write leaves
    second = run_sweep(sweep, tmp_path / "a", workers=2, figures=False)
    assert second.ran == 2 and second.complete
    fresh = run_sweep(sweep, tmp_path / "b", workers=1, figures=False)
    assert _comparable(second.rows) == _comparable(fresh.rows)
    summary = json.loads((tmp_path / "a" / "sweep_summary.json").read_text())
    assert summary["complete"] and summary["finished"] == 6
    assert sum(summary["outcomes"].values()) == 6


def test_a_log_written_before_the_rename_reads_converged_safe_as_converging(
        tmp_path: Path) -> None:
    """Issue 21: one word per outcome; older samples.jsonl files say ``converged_safe``
    where today's say ``converging``."""
    sweep = load_sweep(_sweep_file(tmp_path))
    first = run_sweep(sweep, tmp_path / "a", workers=1, figures=False)
    log = tmp_path / "a" / ROWS_FILE
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    rows[0]["outcome"] = "converged_safe"  # sample 0 as an older sweep wrote it
    log.write_text("".join(json.dumps(r) + "\n" for r in rows))
    again = run_sweep(sweep, tmp_path / "a", workers=1, figures=False)
    assert again.ran == 0  # nothing rerun: an old row is a whole row
    expected = _comparable(first.rows)
    expected[0]["outcome"] = "converging"
    assert _comparable(again.rows) == expected
    summary = json.loads((tmp_path / "a" / "sweep_summary.json").read_text())
    assert "converged_safe" not in summary["outcomes"]
    assert summary["outcomes"]["converging"] == sum(
        r["outcome"] == "converging" for r in expected) >= 1


def test_another_sweep_is_refused_in_the_same_directory(tmp_path: Path) -> None:
    run_sweep(load_sweep(_sweep_file(tmp_path)), tmp_path / "out", workers=1, limit=1,
              figures=False)
    other = load_sweep(_sweep_file(tmp_path, seed=4))
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(other, tmp_path / "out", workers=1)


def test_cli_sweep_writes_table_summary_and_figures(tmp_path: Path) -> None:
    code = main(["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"),
                 "--workers", "2", "--quiet"])
    assert code == 0
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {"sweep_summary.json", "basin.png", "heatmap.png", ROWS_FILE} <= names
    assert names & {"samples.parquet", "samples.csv"}
    summary = json.loads((tmp_path / "o" / "sweep_summary.json").read_text())
    levels = summary["by_level"]["perturb_heading.offset"]
    assert [lv["value"] for lv in levels] == [-0.2, 0.0, 0.2]
    rule = summary["thresholds"]["converging"]  # the sweep's tolerances, stated
    assert "|radius error| <= 0.5 m" in rule and "u_leader| <= 0.05 rad/s" in rule
    assert main(["sweep", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "x")]) == 2


def test_local_pool_and_dask_cluster_give_the_same_table(tmp_path: Path) -> None:
    distributed = pytest.importorskip(
        "dask.distributed", reason="dask is not installed: pip install 'circnav-phys[dask]'")
    sweep = load_sweep(_sweep_file(tmp_path, samples=4))
    local = run_sweep(sweep, tmp_path / "local", workers=2, figures=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = run_sweep(sweep, tmp_path / "dask", scheduler=cluster.scheduler_address,
                           figures=False)
        batched = run_sweep(sweep, tmp_path / "dask3", scheduler=cluster.scheduler_address,
                            figures=False, batch=3)  # a batch of 3 and one alone (issue 23)
    assert remote.complete and batched.complete
    assert _comparable(local.rows) == _comparable(remote.rows) == _comparable(batched.rows)


def test_every_row_and_the_summary_say_which_law_and_filter_ran(tmp_path: Path) -> None:
    """A sweep's table names the configuration as summary.json's ``safety`` does: the
    literal law, the filtered law, and a mix when only some agents filter."""
    literal = run_sample(_job(_case1(duration=0.05)))
    assert literal["configuration"] == "law paper"
    filtered = run_sample(_job(_case1(duration=0.05, safety={"filter": "cbf"})))
    words = "law paper + safety cbf (rate 1/s, margin 0.02, neighbours straight)"
    assert filtered["configuration"] == words
    mixed = _case1(duration=0.05)
    mixed["agents"][3]["safety"] = {"filter": "cbf", "neighbour_motion": "turning"}
    assert run_sample(_job(mixed))["configuration"] == (
        "law paper; law paper + safety cbf (rate 1/s, margin 0.02, neighbours turning)")
    sweep = load_sweep(_sweep_file(tmp_path, set={"duration": 0.05, "sensor.model": "ideal",
                                                  "safety.filter": "cbf"}))
    run_sweep(sweep, tmp_path / "out", workers=1, limit=2, figures=False)
    summary = json.loads((tmp_path / "out" / "sweep_summary.json").read_text())
    assert summary["configurations"] == {words: 2}
