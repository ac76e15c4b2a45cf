"""Sweeps a user can size and revisit: ``--samples`` runs a balanced prefix, an estimate
of the time comes after the first samples, the progress bar only on a terminal, and
``--replay`` re-runs one sample with the outputs of ``circnav run``."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest
import yaml

from circnav_phys.cli.main import main
from circnav_phys.scenario.model import load_scenario
from circnav_phys.sweep import ROWS_FILE, load_sweep, run_sweep
from circnav_phys.sweep.figures import basin_figure, heatmap_figure
from tests.conftest import HEAD_ON
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"


def _sweep_file(tmp_path: Path, name: str = "sweep.yaml", **changes: Any) -> Path:
    """Case 1's admissible variant, 0.2 s runs with ideal sensing: 6 cells, 12 samples."""
    data: dict[str, Any] = {
        "base": str(CASE1), "samples": 12, "seed": 3,
        "set": {"duration": 0.2, "sensor.model": "ideal"},
        "vary": {"perturb_position": {"sd": [0.0, 0.05]},
                 "perturb_heading": {"offset": [-0.2, 0.0, 0.2], "sd": 0.01}},
    }
    data.update(changes)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _rows(out: Path) -> dict[int, dict[str, Any]]:
    lines = (out / ROWS_FILE).read_text().splitlines()
    return {r["index"]: r for r in map(json.loads, lines)}


# ------------------------------------------------------------------ --samples


def test_samples_runs_a_balanced_prefix_and_says_so(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, out = _sweep_file(tmp_path), tmp_path / "o"
    assert main(["sweep", str(path), "--out", str(out), "--samples", "6", "--workers", "2",
                 "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "the first 6 of the sweep's 12 samples: a balanced prefix" in err
    assert "each of the 6 cell(s) gets 1" in err
    assert "6/6 samples" in err
    rows = _rows(out)
    assert sorted(rows) == list(range(6))
    cells = {(r["param:perturb_position.sd"], r["param:perturb_heading.offset"])
             for r in rows.values()}
    assert len(cells) == 6  # one sample in every cell
    summary = json.loads((out / "sweep_summary.json").read_text())
    assert summary["complete"] and summary["finished"] == 6
    assert summary["sweep"]["prefix"] == 6 and summary["sweep"]["samples"] == 12
    # the whole design afterwards: only the other six run
    run = run_sweep(load_sweep(path), out, workers=2, figures=False)
    assert run.ran == 6 and run.complete and len(run.rows) == 12


def test_an_uneven_prefix_says_cells_differ_by_one_and_a_short_one_says_it_is_short(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _sweep_file(tmp_path)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--samples", "8",
                 "--workers", "2", "--no-figures"]) == 0
    assert "each of the 6 cell(s) gets 1 or 2" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(tmp_path / "p"), "--samples", "4",
                 "--workers", "2", "--no-figures"]) == 0
    assert "4 of the 6 cells, one sample each" in capsys.readouterr().err


@pytest.mark.parametrize("n", ["0", "13"])
def test_samples_outside_the_design_is_refused_before_out_is_created(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], n: str) -> None:
    out = tmp_path / "o"
    assert main(["sweep", str(_sweep_file(tmp_path)), "--out", str(out), "--samples", n]) == 2
    assert "--samples: must be in 1..12" in capsys.readouterr().err
    assert not out.exists()


# ------------------------------------------------------------------ what is printed


def test_an_estimate_of_the_time_follows_the_first_samples(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"),
                 "--workers", "2", "--no-figures"]) == 0
    err = capsys.readouterr().err
    estimate = [line for line in err.splitlines() if "estimate:" in line]
    assert len(estimate) == 1
    assert "for the 12 sample(s) to run" in estimate[0]
    assert "the first 4 took" in estimate[0]
    assert err.index("estimate:") < err.index("12/12 samples")


def test_quiet_prints_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"),
                 "--samples", "8", "--workers", "2", "--no-figures", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_the_progress_bar_is_drawn_only_on_a_terminal(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    path = _sweep_file(tmp_path, samples=2)
    assert main(["sweep", str(path), "--out", str(tmp_path / "a"), "--workers", "1",
                 "--no-figures"]) == 0
    assert "run/s" not in capsys.readouterr().err  # stderr is captured: not a terminal
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["sweep", str(path), "--out", str(tmp_path / "b"), "--workers", "1",
                 "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "sweep:" in err and "2/2" in err  # tqdm's bar: "sweep: 100%|...| 2/2 [...]"


# ------------------------------------------------------------------ --replay


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A finished 6-sample sweep, shared (read only): (its sweep file, its directory)."""
    tmp = tmp_path_factory.mktemp("swept")
    path, out = _sweep_file(tmp, samples=6), tmp / "swept"
    run_sweep(load_sweep(path), out, workers=2, figures=False)
    return path, out


def test_replay_reruns_one_sample_with_full_recording_and_the_outputs_of_run(
        tmp_path: Path, swept: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    _, out = swept
    run = tmp_path / "run"
    code = main(["sweep", str(out), "--replay", "4", "--out", str(run)])
    row = _rows(out)[4]
    assert code == (1 if row["contacts"] else 0)
    err = capsys.readouterr().err
    assert f"sample 4 of {swept[0]}: {row['outcome']}" in err
    assert "the same as the sweep's row" in err
    summary = json.loads((run / "summary.json").read_text())
    for key in ("status", "contacts", "min_distance", "min_distance_time"):
        assert summary[key] == row[key], key
    with np.load(run / "trajectory.npz") as npz:
        assert len(npz["t"]) == 201  # every step of 0.2 s, not the sweep's two frames
    assert (run / "overview.png").is_file() and (run / "contacts.csv").is_file()
    sample = load_scenario(run / "sample.yaml")  # circnav run can run it as it is
    assert sample.digest() == summary["scenario"]["sha256"]
    assert sample.seed == row["seed"] and sample.recording.keep == "full"


def test_replay_names_what_it_did_not_reproduce(
        tmp_path: Path, swept: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "swept"
    shutil.copytree(swept[1], out)
    rows = _rows(out)
    rows[3]["min_distance"] += 1.0  # as if the code had changed since the sweep
    (out / ROWS_FILE).write_text("".join(json.dumps(r) + "\n" for r in rows.values()))
    main(["sweep", str(out), "--replay", "3", "--out", str(tmp_path / "run"), "--quiet",
          "--no-figures"])
    err = capsys.readouterr().err
    assert "sample 3 did not reproduce the sweep's row (min_distance: " in err
    assert "status" not in err.split("(", 1)[1]  # only what differs is named


def test_replay_from_the_sweep_file_gives_the_same_run(
        tmp_path: Path, swept: tuple[Path, Path]) -> None:
    path, out = swept
    main(["sweep", str(out), "--replay", "2", "--out", str(tmp_path / "a"), "--quiet",
          "--no-figures"])
    main(["sweep", str(path), "--replay", "2", "--out", str(tmp_path / "b"), "--quiet",
          "--no-figures"])
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    a.pop("wall_time"), b.pop("wall_time")
    assert a == b


def test_replay_of_a_contact_sample_exits_1_and_says_the_sweep_stopped_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "head_on.yaml").write_text(yaml.safe_dump(HEAD_ON))
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"base": "head_on.yaml", "samples": 2,
                                    "stop_on_contact": True,
                                    "vary": {"perturb_heading": {"sd": 0.001}}}))
    out, run = tmp_path / "o", tmp_path / "run"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert main(["sweep", str(out), "--replay", "1", "--out", str(run), "--no-figures"]) == 1
    assert "sample 1 of" in capsys.readouterr().err
    summary = json.loads((run / "summary.json").read_text())
    assert summary["contacts"] == 1 and summary["status"] == "aborted"  # as in the sweep
    assert "stopped samples at their first contact" in (run / "sample.yaml").read_text()


@pytest.mark.parametrize(("args", "expected"), [
    (["--replay", "6"], "sample 6 is not in the design (0..5)"),
    (["--replay", "1", "--workers", "2"], "--workers does not apply"),
])
def test_replay_usage_errors(tmp_path: Path, swept: tuple[Path, Path],
                             capsys: pytest.CaptureFixture[str], args: list[str],
                             expected: str) -> None:
    assert main(["sweep", str(swept[1]), *args, "--out", str(tmp_path / "run")]) == 2
    assert expected in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_replay_refuses_an_out_holding_something_else(
        tmp_path: Path, swept: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert main(["sweep", str(swept[1]), "--replay", "1", "--out", str(other)]) == 2
    assert "holds no replay of this sample" in capsys.readouterr().err
    assert (other / "notes.txt").read_text() == "mine"


def test_replay_refuses_a_sweep_file_changed_since_the_sweep(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o"
    run_sweep(load_sweep(_sweep_file(tmp_path, samples=2)), out, workers=1, figures=False)
    _sweep_file(tmp_path, samples=2, seed=4)  # rewrites the file the sweep was run from
    assert main(["sweep", str(out), "--replay", "1", "--out", str(tmp_path / "r")]) == 2
    assert "changed since" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


# ------------------------------------------------------------------ figures


def test_sweep_figures_give_units_on_their_axes(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep_file(tmp_path, vary={
        "perturb_position": {"sd": [0.0, 0.05]},
        "perturb_heading": {"offset": [-0.2, 0.2]},
        "follower_gains.mu": {"grid": [0.5, 1.0]}}))
    rows = [{"outcome": "converging", "admissible": True,
             "param:perturb_position.sd": sd, "param:perturb_heading.offset": off,
             "param:follower_gains.mu": mu}
            for sd in (0.0, 0.05) for off in (-0.2, 0.2) for mu in (0.5, 1.0)]
    basin = basin_figure(sweep, rows)
    assert sorted(ax.get_xlabel() for ax in basin.axes) == [
        "follower_gains.mu",  # a gain has no unit to give
        "perturb_heading.offset (rad)", "perturb_position.sd (m)"]
    heat = heatmap_figure(sweep, rows).axes[0]  # the first two axes, in the file's order
    assert (heat.get_ylabel(), heat.get_xlabel()) == ("follower_gains.mu",
                                                      "perturb_heading.offset (rad)")
    two = load_sweep(_sweep_file(tmp_path, vary={
        "perturb_heading": {"offset": [-0.2, 0.2]}, "perturb_position": {"sd": [0.0, 0.05]}}))
    heat = heatmap_figure(two, rows).axes[0]
    assert (heat.get_ylabel(), heat.get_xlabel()) == ("perturb_heading.offset (rad)",
                                                      "perturb_position.sd (m)")
    plt.close("all")


def test_a_basin_of_samples_none_of_which_ran_says_so_without_a_warning(
        tmp_path: Path) -> None:
    """Every sample invalid (a `set` whose duration is not a whole number of steps):
    the basin has no curve; it says so, and matplotlib has no empty key to warn about."""
    import warnings

    sweep = load_sweep(_sweep_file(tmp_path))
    rows = [{"outcome": "invalid", "message": "duration: is not a whole number of steps",
             "param:perturb_position.sd": 0.0, "param:perturb_heading.offset": 0.0}]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = basin_figure(sweep, rows)
        fig.canvas.draw()
    assert fig.axes[0].get_legend() is None
    assert any("no sample ran" in t.get_text() for t in fig.axes[0].texts)
    plt.close("all")


def test_a_sweep_directory_without_replay_says_how_to_replay(
        tmp_path: Path, swept: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(swept[1]), "--out", str(tmp_path / "x")]) == 2
    assert "add --replay INDEX" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
