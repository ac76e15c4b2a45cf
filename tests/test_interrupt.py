"""SIGINT / SIGTERM during `circnav run` stop it cleanly: valid files, status aborted."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from importlib import resources

import numpy as np
import pytest
import yaml


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_run_leaves_valid_results_marked_aborted(tmp_path, sig):
    data = yaml.safe_load(resources.files("circnav_phys").joinpath("data/default.yaml")
                          .read_text())
    data["duration"] = 600.0  # far longer than the test waits
    scenario = tmp_path / "long.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "circnav_phys", "run", str(scenario),
                             "--out", str(out), "--quiet", "--no-figures"])
    time.sleep(4.0)  # imports, then some simulated time
    proc.send_signal(sig)
    assert proc.wait(timeout=120) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "aborted"
    assert 0 < summary["duration_simulated"] < 600.0
    with np.load(out / "trajectory.npz") as npz:
        assert np.isfinite(npz["x"]).all()
        assert npz["t"][-1] == pytest.approx(summary["duration_simulated"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left
