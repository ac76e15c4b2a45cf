"""Issue 22: where the safety filter was active is recorded per recorded row
(``RunResult.filter_active``): the agent-steps in which it changed a command, which add
up to summary.json's ``safety.active_steps`` however the run is recorded; a run without
a filter records nothing new, and its files are as they were."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.world import simulate
from tests.conftest import HEAD_ON


def _grazing(filter_: str = "cbf", **top: Any) -> dict[str, Any]:
    """The grazing pass of tests/laws/test_safety.py: collides without the filter, and
    with it at 3 rad/s the filter turns both agents away."""
    data = copy.deepcopy(HEAD_ON)
    data["duration"] = 0.8
    data["safety"] = {"filter": filter_}
    data["max_turn_rate"] = {"leader": 3.0, "follower": 3.0}
    data["agents"][1]["position"] = [10.0, 0.5]
    data.update(top)
    return data


@pytest.mark.parametrize("recording", [None, {"every": 7}, {"keep": "summary"}],
                         ids=["every-step", "every-7", "summary"])
def test_the_filters_activity_adds_up_to_its_active_steps(recording):
    data = _grazing() if recording is None else _grazing(recording=recording)
    r = simulate(scenario_from_mapping(data))
    active = r.filter_active
    assert active.dtype == np.int64 and len(active) == len(r.t)
    assert r.safety["active_steps"] > 0  # the filter acted: the test can fail
    assert int(active.sum()) == r.safety["active_steps"]
    assert active.min() >= 0
    if recording is None:  # one step per row: at most both agents in a step
        assert active.max() <= 2 and not r.contacts
        # it acts from the start, before the unfiltered pair's contact at 0.234 s
        assert r.t[int(np.flatnonzero(active)[0])] < 0.2


def test_a_run_without_a_filter_records_no_activity():
    r = simulate(scenario_from_mapping(_grazing("none")))
    assert r.contacts  # the same pass collides unfiltered
    assert r.filter_active.shape == (0,) and r.safety == {}

