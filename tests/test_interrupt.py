"""SIGINT / SIGTERM during `circnav run` stop it cleanly: valid files, status aborted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml


def _wait_for_cpu(pid: int, seconds: float, timeout: float = 120.0) -> None:
    """Wait until process ``pid`` has used ``seconds`` of CPU (Linux /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / tick >= seconds:
            return
        time.sleep(0.1)
    raise AssertionError("the run never got going")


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
    _wait_for_cpu(proc.pid, seconds=3.0)  # past the imports, into the run, however loaded
    proc.send_signal(sig)
    assert proc.wait(timeout=120) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "aborted"
    assert 0 < summary["duration_simulated"] < 600.0
    with np.load(out / "trajectory.npz") as npz:
        assert np.isfinite(npz["x"]).all()
        assert npz["t"][-1] == pytest.approx(summary["duration_simulated"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left
