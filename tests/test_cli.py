"""The circnav command: exit codes, files written, refusal to clobber, determinism."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import yaml

from circnav_phys.cli import main
from tests.conftest import HEAD_ON

OUTPUTS = {"summary.json", "trajectory.npz", "contacts.csv", "monitors.csv", "switches.csv",
           "trajectories.png", "inter_agent_distances.png", "distance_from_target.png",
           "control_inputs.png", "overview.png"}


def _write(tmp_path: Path, data=HEAD_ON, name="s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_head_on_file_exits_1_with_one_contact_logged(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path)), "--out", str(out), "--quiet"]) == 1
    assert OUTPUTS <= {p.name for p in out.iterdir()}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["contacts"] == 1
    for key in ("min_distance", "min_distance_time", "agents", "duration_simulated",
                "wall_time", "scenario", "version"):
        assert key in summary
    assert summary["scenario"]["name"] == "head-on"
    rows = list(csv.DictReader((out / "contacts.csv").open()))
    assert len(rows) == 1 and rows[0]["detectors"] == "pymunk+swept"


def test_no_contact_run_exits_0_and_contacts_csv_has_its_header(tmp_path):
    data = json.loads(json.dumps(HEAD_ON))
    data["agents"][1]["position"] = [10.0, 8.0]  # passes 8 m apart
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, data)), "--out", str(out), "--quiet",
                 "--no-figures"]) == 0
    assert (out / "contacts.csv").read_text().startswith("a,b,start,end,")


def test_invalid_file_exits_2_and_names_the_path(tmp_path, capsys):
    data = json.loads(json.dumps(HEAD_ON))
    data["agents"][1]["speed"] = 0
    assert main(["run", str(_write(tmp_path, data)), "--out", str(tmp_path / "o")]) == 2
    assert "agents[1].speed: must be > 0" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_usage_error_exits_2():
    assert main(["frobnicate"]) == 2


def test_refuses_to_overwrite_another_scenarios_results(tmp_path, capsys):
    out = tmp_path / "out"
    first = _write(tmp_path)
    assert main(["run", str(first), "--out", str(out), "--quiet", "--no-figures"]) == 1
    other = json.loads(json.dumps(HEAD_ON))
    other["name"] = "something-else"
    second = _write(tmp_path, other, "t.yaml")
    assert main(["run", str(second), "--out", str(out), "--quiet", "--no-figures"]) == 2
    assert "different scenario" in capsys.readouterr().err
    assert json.loads((out / "summary.json").read_text())["scenario"]["name"] == "head-on"
    # the same scenario may be rerun in place, and --force overrides
    assert main(["run", str(first), "--out", str(out), "--quiet", "--no-figures"]) == 1
    assert main(["run", str(second), "--out", str(out), "--quiet", "--no-figures",
                 "--force"]) == 1


def test_default_scenario_runs_into_circnav_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet"]) == 0
    summary = json.loads((tmp_path / "circnav-out" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["contacts"] == 0


def _run_in_process(scenario: Path, out: Path) -> None:
    subprocess.run([sys.executable, "-m", "circnav_phys", "run", str(scenario), "--out",
                    str(out), "--quiet", "--no-figures"], check=False, timeout=300)


def test_same_scenario_and_seed_give_identical_bytes_across_processes(tmp_path):
    scenario = _write(tmp_path)
    _run_in_process(scenario, tmp_path / "a")
    _run_in_process(scenario, tmp_path / "b")
    for name in ("trajectory.npz", "contacts.csv", "monitors.csv", "switches.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    sa, sb = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    sa.pop("wall_time")
    sb.pop("wall_time")
    assert sa == sb


def test_a_diverged_run_exits_3_and_writes_everything_computed(tmp_path):
    from importlib import resources

    data = yaml.safe_load(resources.files("circnav_phys").joinpath("data/default.yaml")
                          .read_text())
    data["duration"] = 1.0
    data["events"] = [{"time": 0.25, "add": {"id": 9, "role": "leader", "position": [0, 0],
                                             "speed": 20.0, "heading": 0.0, "radius": 5.0}}]
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, data)), "--out", str(out), "--quiet"]) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "diverged"
    assert "agent 9" in summary["reason"]
    assert summary["monitors"]["nonfinite"] == 1
    assert summary["monitors_first"]["nonfinite"]["agent"] == 9
    assert (out / "overview.png").is_file()


def test_animate_writes_a_gif_within_the_frame_budget(tmp_path, monkeypatch):
    from PIL import Image

    from circnav_phys import render

    monkeypatch.setattr(render, "MAX_FRAMES", 12)  # 2,001 recorded states, 12 frames
    out = tmp_path / "out"
    main(["run", str(_write(tmp_path)), "--out", str(out), "--quiet", "--no-figures",
          "--animate"])
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames == 12
