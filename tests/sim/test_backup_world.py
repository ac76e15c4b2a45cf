"""Issue 22: the turning-circle backup filter in the world, judged by the contact log. A
dense crossing of 8 agents collides without a filter and not with the backup; the joint
backup itself is never corrected; a start that the barrier does not certify is reported
(and recorded as such), as is a constraint that is not a number; a backup the agents
cannot all fly is refused at load."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest

from circnav_phys.scenario.model import ScenarioError, scenario_from_mapping
from circnav_phys.sim._kernels import safety as ksafety
from circnav_phys.sim.world import simulate
from tests.conftest import HEAD_ON

BACKUP = {"filter": "backup", "share": "half"}


def _crossing(n: int = 8, radius: float = 24.0, safety: dict[str, Any] | None = None,
              turn: float = 0.0) -> dict[str, Any]:
    """``n`` agents evenly on a circle, each heading for the antipode: every path
    crosses every other at the centre at the same instant."""
    data = copy.deepcopy(HEAD_ON)
    data["duration"] = 2.5
    data["max_turn_rate"] = {"leader": 10.0, "follower": 10.0}
    data["agents"] = [
        {"id": k + 1, "role": "leader", "speed": 30.0 + k % 2,  # two speeds: no symmetry
         "position": [radius * math.cos(2 * math.pi * k / n),
                      radius * math.sin(2 * math.pi * k / n)],
         "heading": 2 * math.pi * k / n + math.pi, "law": "constant_turn",
         "turn_rate": turn} for k in range(n)]
    if safety is not None:
        data["safety"] = safety
    return data


def _run(data: dict[str, Any]) -> Any:
    return simulate(scenario_from_mapping(data))


def test_the_dense_crossing_collides_without_a_filter():
    r = _run(_crossing())
    assert r.contacts and not r.safety


def test_the_backup_filter_crosses_eight_agents_without_contact():
    r = _run(_crossing(safety=BACKUP))
    assert not r.contacts and r.min_distance > 2 * r.safety_radius
    assert r.safety["certified_start"] and r.safety["uncertified_start_agents"] == []
    assert r.safety["active_steps"] > 0 and r.safety["infeasible_steps"] == 0
    assert r.safety["uncertified_steps"] == 0
    assert r.safety["max_abs_change"] <= 20.0  # |u| <= 10 both before and after


def test_the_joint_backup_is_never_corrected():
    # every agent already flies the backup (turning right at W = 10 rad/s): every
    # pair's h is constant, so the filter meets its own manoeuvre and never acts, and the
    # run is the unfiltered one bit for bit
    literal = _run(_crossing(turn=-10.0))
    filtered = _run(_crossing(turn=-10.0, safety=BACKUP))
    assert filtered.safety["steps"] > 0 and filtered.safety["active_steps"] == 0
    for name in ("t", "x", "y", "gamma", "u"):
        np.testing.assert_array_equal(getattr(literal, name), getattr(filtered, name))
    assert not literal.contacts and not filtered.contacts


def test_a_start_the_backup_does_not_certify_is_reported_and_recorded():
    # two agents 7 m apart side by side, heading the same way: turning right, the left
    # one's circle comes within r of the right one's (h < 0) though they are 7 m apart
    data = copy.deepcopy(HEAD_ON)
    data["max_turn_rate"] = {"leader": 10.0, "follower": 10.0}
    data["safety"] = BACKUP
    data["agents"][0].update(position=[0.0, 0.0], heading=0.0)
    data["agents"][1].update(position=[0.0, 7.0], heading=0.0, speed=40.0)
    r = _run(data)
    first = [m for m in r.monitors if m.kind == "filter_uncertified"]
    assert first and first[0].t == 0.0 and "backup barrier h < 0" in first[0].detail
    assert not r.safety["certified_start"]
    assert sorted(r.safety["uncertified_start_agents"]) == [1, 2]
    far = copy.deepcopy(data)
    far["agents"][1]["position"] = [0.0, 30.0]
    r = _run(far)
    assert r.safety["certified_start"]
    assert not [m for m in r.monitors if m.kind == "filter_uncertified"]


def test_a_cone_start_inside_the_cone_is_an_uncertified_start():
    # the head-on pair 20 m apart closing: h < 0 from the start (inside the cone), the
    # start is not certified; 12 m off the line it is
    data = copy.deepcopy(HEAD_ON)
    data["safety"] = {"filter": "cbf"}
    data["max_turn_rate"] = {"leader": 3.0, "follower": 3.0}
    assert not _run(data).safety["certified_start"]
    data["agents"][1]["position"] = [10.0, 12.0]
    assert _run(data).safety["certified_start"]


def test_a_constraint_that_is_not_a_number_is_uncertified_never_feasible():
    # one agent, one sighting whose range is nan: the step is not feasible and a
    # filter_uncertified event says why (extra2 U_NONFINITE)
    cfg = np.zeros((2, ksafety.N_CFG))
    cfg[0, [ksafety.C_ON, ksafety.C_RATE, ksafety.C_SHARE]] = 1.0
    acc = np.zeros((2, ksafety.N_ACC + 2))
    acc[:, ksafety.A_FIRST] = np.nan
    on = np.zeros((2, 8), dtype=np.bool_)
    events = np.zeros((4, 6))
    for kind, turn in ((ksafety.K_CONE, 0.0), (ksafety.K_BACKUP, -10.0)):
        cfg[0, ksafety.C_KIND], cfg[0, ksafety.C_TURN] = kind, turn
        acc[0, :] = 0.0
        on[:] = False
        w, n_ev = ksafety.filter_command(
            0, 0.5, 10.0, 0.0, np.zeros((2, 2)), np.ones(2, dtype=np.bool_),
            np.array([0.0, math.pi]), np.array([30.0, 30.0]), 3.0, cfg,
            np.array([0, -1]), np.array([0, 1]), np.array([1]), np.array([[math.nan, 0.0]]),
            np.array([[math.pi, 30.0, 0.0]]), acc, on, events, 0, np.empty(2), np.empty(2),
            np.empty((2, 2)))
        assert acc[0, ksafety.A_INFEASIBLE] == 1.0 and acc[0, ksafety.A_UNCERTIFIED] == 1.0
        assert acc[0, ksafety.A_START] == 1.0 and acc[0, ksafety.A_ENTRIES] == 1.0
        assert n_ev == 1 and events[0, 2] == ksafety.MON_FILTER_UNCERTIFIED
        assert events[0, 5] == ksafety.U_NONFINITE and math.isnan(events[0, 3])
        assert w == 0.5  # the law's command, the nan constraint left out


@pytest.mark.parametrize(("change", "path", "words"), [
    ({}, "safety.turn_rate", "needs its manoeuvre's turn rate W"),
    ({"max_turn_rate": {"leader": 5.0, "follower": 5.0}, "safety": {**BACKUP,
      "turn_rate": 10.0}}, "safety.turn_rate", "exceeds"),
    ({"max_turn_rate": {"leader": 5.0, "follower": 10.0}}, "safety",
     "the same way at the same rate W"),
])
def test_a_backup_the_agents_cannot_all_fly_is_refused(change, path, words):
    data = copy.deepcopy(HEAD_ON)
    data["safety"] = BACKUP
    data.update(change)
    with pytest.raises(ScenarioError) as err:
        scenario_from_mapping(data)
    assert any(i.path == path and words in i.message for i in err.value.issues)
