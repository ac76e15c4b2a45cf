"""Python laws in combinations never run before issue 26's test net: through a turn-rate
lag, loaded by import path or entry point as a ``Law`` with its own time limit, and
returning a bool (which is not a turn rate: the run ends with status ``error``, as for
any other non-number; ``True`` is not taken as 1 rad/s)."""

from __future__ import annotations

import math
import sys
import textwrap
from typing import Any

import numpy as np
import pytest

import circnav_phys as cn
from circnav_phys.laws import registry
from circnav_phys.scenario.actuation import lag_step
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim import world

LAWS = textwrap.dedent('''
    import time

    import circnav_phys as cn


    def stalls(me, seen, params):
        """Straight on; one call at t = 2 ms takes 50 ms."""
        if 0.002 - 1e-9 <= me.t < 0.003 - 1e-9:
            time.sleep(0.05)
        return 0.0


    strict = cn.Law(stalls, time_limit=0.01)  # its own limit, stricter than the default 1 s
''')


@pytest.fixture(autouse=True)
def _own_registry(monkeypatch):
    monkeypatch.setattr(registry._REGISTRY, "registered", {})


def _lone(law: str, duration: float = 0.3, **extra: Any) -> dict[str, Any]:
    return {"name": "lone", "duration": duration, "dt": 0.001, **extra,
            "agents": [{"id": 1, "role": "leader", "position": [8.0, 0.0], "speed": 20.0,
                        "heading": 1.0, "law": law}]}


def test_a_python_laws_command_goes_through_the_turn_rate_lag():
    """tau = 50 ms from rest: the applied rate is lag_step's mean over each step of the
    law's command (1 rad/s, then -1 rad/s from t = 0.1 s), not the command itself."""
    cn.register_law("switches", lambda me, seen, p: 1.0 if me.t < 0.1 - 1e-9 else -1.0)
    r = world.simulate(scenario_from_mapping(_lone(
        "switches", actuation={"turn_lag": 0.05, "turn_lag_start": "rest"})))
    assert r.status == "completed"
    w, want = 0.0, []
    for t in r.t[:-1]:
        w, mean = lag_step(w, 1.0 if t < 0.1 - 1e-9 else -1.0, 0.001, 0.05)
        want.append(mean)
    np.testing.assert_allclose(r.u[:-1, 0], want, rtol=1e-12, atol=0.0)
    assert r.u[0, 0] == pytest.approx(1.0 * (1.0 - 0.05 / 0.001 * -math.expm1(-0.02)))
    assert r.u[99, 0] < 0.9 and r.u[100, 0] > 0.8  # lagging behind both commands


@pytest.fixture
def laws_on_path(tmp_path, monkeypatch):
    (tmp_path / "h26_laws.py").write_text(LAWS)
    dist = tmp_path / "h26_laws-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: h26-laws\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[circnav_phys.laws]\nstrict_ep = h26_laws:strict\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("h26_laws", None)
    yield
    sys.modules.pop("h26_laws", None)


@pytest.mark.parametrize("name", ["h26_laws:strict", "strict_ep"],
                         ids=["import path", "entry point"])
def test_a_law_loaded_by_name_keeps_its_own_time_limit(laws_on_path, name):
    r = world.simulate(scenario_from_mapping(_lone(name, duration=0.01)))
    assert r.status == "error", r.reason
    assert f"law {name!r} of agent 1 at t = 0.002 s took" in r.reason
    assert "more than its limit of 0.01 s per call" in r.reason
    # the control: the same function as a bare function has the default limit (1 s)
    plain = world.simulate(scenario_from_mapping(_lone("h26_laws:stalls", duration=0.01)))
    assert plain.status == "completed", plain.reason


@pytest.mark.parametrize("value", [True, np.True_, cn.Command(False)],
                         ids=["True", "numpy True", "Command(False)"])
def test_a_law_returning_a_bool_ends_the_run_with_status_error(value):
    cn.register_law("yes", lambda me, seen, p: value if me.t >= 0.005 - 1e-9 else 0.0)
    r = world.simulate(scenario_from_mapping(_lone("yes", duration=0.01)))
    assert r.status == "error"
    assert "law 'yes' of agent 1 at t = 0.005 s returned" in r.reason
    assert "not a turn rate (a number or a Command)" in r.reason
    assert r.duration_simulated == pytest.approx(0.005)
