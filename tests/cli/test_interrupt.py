"""SIGINT / SIGTERM during `circnav run` stop it cleanly: valid files, status aborted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml

from circnav_phys.results.outdir import LOCK_NAME, MANIFEST_NAME
from tests.paths import ROOT


@pytest.fixture(scope="module", autouse=True)
def _kernels_compiled():
    """Compile (or load) the kernels here first, so that no test below waits through a
    first compile (about a minute, more on a loaded machine) in its child process."""
    from circnav_phys.sim.warmup import warm_up

    warm_up()


def _wait_for_checkpoint(proc: subprocess.Popen, out: Path, timeout: float = 120.0) -> None:
    """Wait until the run has written a checkpoint (it is in its simulation loop)."""
    deadline = time.monotonic() + timeout
    while not (out / "summary.json").exists():
        assert time.monotonic() < deadline, "no checkpoint was written"
        assert proc.poll() is None, "the run ended before its first checkpoint"
        time.sleep(0.05)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_run_leaves_valid_results_marked_aborted(tmp_path, sig):
    data = yaml.safe_load(resources.files("circnav_phys").joinpath("data/default.yaml")
                          .read_text())
    data["duration"] = 600.0  # far longer than the test waits
    scenario = tmp_path / "long.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "circnav_phys", "run", str(scenario),
                             "--out", str(out), "--quiet", "--no-figures", "--checkpoint",
                             "0.2"])
    _wait_for_checkpoint(proc, out)  # the run is simulating, however loaded the machine
    proc.send_signal(sig)
    assert proc.wait(timeout=120) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "aborted"
    assert 0 < summary["duration_simulated"] < 600.0
    with np.load(out / "trajectory.npz") as npz:
        assert np.isfinite(npz["x"]).all()
        assert npz["t"][-1] == pytest.approx(summary["duration_simulated"])
    hidden = {p.name for p in out.iterdir() if p.name.startswith(".")}
    assert hidden == {LOCK_NAME, MANIFEST_NAME}  # no temporary file or staging left


def test_ctrl_c_while_the_modules_load_ends_quietly_with_exit_3(tmp_path):
    # A KeyboardInterrupt raised as numpy starts to load: what Ctrl-C does in the second
    # or so that `circnav` spends importing numpy, pydantic, pymunk and scipy.
    child = textwrap.dedent(f"""
        import sys

        class Interrupt:
            def find_spec(self, name, path=None, target=None):
                if name == "numpy":
                    raise KeyboardInterrupt

        sys.meta_path.insert(0, Interrupt())
        from circnav_phys.cli.main import main
        sys.exit(main(["run", "--out", {str(tmp_path / "out")!r}, "--quiet"]))
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 3
    assert done.stderr == "circnav: interrupted\n"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["run", "check", "sweep"])
def test_sigterm_while_the_modules_load_ends_quietly_with_exit_3(tmp_path, command):
    """A container's SIGTERM in the second or more that a command spends loading numpy,
    pydantic, pymunk and the kernels (docs/cli.md: exit 3 "also while modules load"): it
    killed the process (-15) before the command's handlers were installed."""
    args = {"run": ["run", "--out", str(tmp_path / "out"), "--quiet"],
            "check": ["check", str(resources.files("circnav_phys") / "data" / "default.yaml")],
            "sweep": ["sweep", str(ROOT / "scenarios" / "sweeps"
                                   / "beyond_delay.yaml"), "--out", str(tmp_path / "out")]}
    child = textwrap.dedent(f"""
        import os, signal, sys

        class Terminate:
            def find_spec(self, name, path=None, target=None):
                if name == "numpy":
                    os.kill(os.getpid(), signal.SIGTERM)  # as `docker stop` would

        sys.meta_path.insert(0, Terminate())
        import runpy
        sys.argv = ["circnav", *{args[command]!r}]
        runpy.run_module("circnav_phys", run_name="__main__", alter_sys=True)
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 3, (done.returncode, done.stderr)
    assert done.stderr in ("circnav: interrupted\n",
                           "circnav sweep: interrupted before starting\n")
    assert not (tmp_path / "out").exists()


def _head_on(tmp_path: Path) -> Path:
    from tests.conftest import HEAD_ON

    path = tmp_path / "head_on.yaml"
    path.write_text(yaml.safe_dump({**HEAD_ON, "duration": 0.5}))
    return path


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_figures_are_drawn_stops_them_with_exit_3(tmp_path, monkeypatch,
                                                                  capsys, sig):
    from circnav_phys.cli.main import main
    from circnav_phys.figures import run as render

    drawn = []

    def slow_figures(result, out, ranges=None):
        os.kill(os.getpid(), sig)  # Ctrl-C (or a container's SIGTERM) while drawing
        for _ in range(300):
            time.sleep(0.01)
        drawn.append("finished")  # only if the signal was ignored

    monkeypatch.setattr(render, "save_figures", slow_figures)
    out = tmp_path / "out"
    assert main(["run", str(_head_on(tmp_path)), "--out", str(out)]) == 3
    assert drawn == []
    err = capsys.readouterr().err
    assert "interrupted while drawing figures" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["contacts"] == 1
    assert (out / "contacts.csv").is_file()


def _long_run(tmp_path: Path, *extra: str) -> tuple[subprocess.Popen, Path]:
    data = yaml.safe_load(resources.files("circnav_phys").joinpath("data/default.yaml")
                          .read_text())
    data["duration"] = 50_000.0  # 5e7 steps: far longer than the test waits
    data["recording"] = {"keep": "summary"}
    scenario = tmp_path / "very_long.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "circnav_phys", "run", str(scenario),
                             "--out", str(out), "--no-figures", *extra],
                            stderr=subprocess.PIPE, text=True)
    return proc, out


def test_a_stop_request_is_honoured_within_a_fraction_of_a_second_on_a_huge_run(tmp_path):
    """Issue 16 item 3: a 5e7-step run took 185 s to stop (the request was looked at every
    n_steps / 100 steps); it is looked at every 0.1 s of wall time."""
    proc, out = _long_run(tmp_path, "--checkpoint", "0.2")
    _wait_for_checkpoint(proc, out)
    time.sleep(1.5)  # past the estimate of its length
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 3
    assert time.monotonic() - sent < 5.0  # writing the results included, on a busy machine
    assert json.loads((out / "summary.json").read_text())["status"] == "aborted"
    err = proc.stderr.read()
    assert "this run will take about" in err and "stops it cleanly" in err


#: A child running ``circnav run`` whose second checkpoint is killed by SIGKILL between
#: two renames of its commit: after the data files are moved into --out, before
#: summary.json is.
_KILLED_MID_COMMIT = textwrap.dedent("""
    import os, runpy, signal, sys
    out = os.path.abspath(sys.argv[2])
    real_replace = os.replace
    commits = []

    def replace(src, dst):
        dst = os.fspath(dst)
        if os.path.dirname(os.path.abspath(dst)) == out and dst.endswith("summary.json"):
            commits.append(dst)
            if len(commits) == 2:
                os.kill(os.getpid(), signal.SIGKILL)
        return real_replace(src, dst)

    os.replace = replace
    sys.argv = ["circnav", "run", sys.argv[1], "--out", out, "--checkpoint", "0.1",
                "--quiet", "--no-figures"]
    runpy.run_module("circnav_phys", run_name="__main__", alter_sys=True)
""")


def test_a_run_killed_between_the_renames_of_a_commit_keeps_a_readable_set(tmp_path):
    """SIGKILL, which no program can catch, in the middle of a checkpoint's commit, at
    the one moment that tells the commit order (it was only reached when a timed kill
    happened to land there): the data files are one checkpoint newer than summary.json,
    never older, since summary.json is moved in last (docs/cli.md); every file is
    readable and listed in the manifest, so the next commit clears the set."""
    data = yaml.safe_load(resources.files("circnav_phys").joinpath("data/default.yaml")
                          .read_text())
    data.update(duration=50_000.0, recording={"keep": "summary"})  # far longer than needed
    scenario = tmp_path / "very_long.yaml"
    scenario.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-c", _KILLED_MID_COMMIT, str(scenario), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == -signal.SIGKILL, done.stderr
    summary = json.loads((out / "summary.json").read_text())  # the first checkpoint's
    assert summary["status"] == "running" and "checkpoint" in summary["reason"]
    assert summary["duration_simulated"] > 0
    with np.load(out / "trajectory.npz") as npz:  # the second checkpoint's
        assert npz["t"][-1] > summary["duration_simulated"] + 1e-9
        assert np.isfinite(npz["x"]).all()
    listed = set(json.loads((out / MANIFEST_NAME).read_text()))
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} <= listed


def test_a_stop_request_is_looked_at_every_tenth_of_a_second_of_wall_time():
    """Issue 16 item 3, in process: the gaps between the run's looks at a stop request
    (what a SIGINT / SIGTERM sets) are about POLL_INTERVAL = 0.1 s of wall time however
    many steps the run has (a 5e7-step run looked every 5e5 steps, minutes apart), so a
    request is seen within 0.2 s (docs/cli.md). Gaps, not one latency, are measured: a loaded
    machine may stall a few of them, never most."""
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate

    data = yaml.safe_load(resources.files("circnav_phys").joinpath("data/default.yaml")
                          .read_text())
    data.update(duration=50_000.0, recording={"keep": "summary"})  # 5e7 steps
    looks: list[float] = []

    def stop() -> bool:
        looks.append(time.perf_counter())
        return looks[-1] - looks[0] >= 1.5  # requested 1.5 s after the first look

    r = simulate(scenario_from_mapping(data), stop_requested=stop)
    assert r.status == "aborted" and "stopped on request" in r.reason
    gaps = np.diff(looks)
    assert len(gaps) >= 5, gaps
    assert np.median(gaps) <= 0.15, gaps
    assert np.mean(gaps <= 0.2) >= 0.75, gaps
