"""Issue 15's scenario settings fail loudly and precisely, and leave every existing file
exactly as it was: a moving target, obstacles, delays and imperfect actuation."""

from __future__ import annotations

import copy
import hashlib
import math
import re
from typing import Any

import pytest

from circnav_phys.scenario.actuation import actuation_of
from circnav_phys.scenario.model import ScenarioError, load_scenario, scenario_from_mapping
from circnav_phys.scenario.obstacles import MAX_OBSTACLES, geometry
from circnav_phys.scenario.target import (
    CircleTarget,
    LinearTarget,
    WaypointsTarget,
    target_start,
)
from tests.conftest import HEAD_ON
from tests.paths import ROOT


def _with(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(HEAD_ON)
    data.update(copy.deepcopy(changes))
    return data


def _issues(data: dict[str, Any]) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as info:
        scenario_from_mapping(data)
    return [(i.path, i.message) for i in info.value.issues]


def _one(data: dict[str, Any], path: str, fragment: str) -> None:
    issues = _issues(data)
    assert any(p == path and fragment in m for p, m in issues), issues


# ------------------------------------------------------------------ defaults change nothing

#: sha256 of these files as validated by the version that landed before this round of
#: work (917cb0b, summary.json's scenario.sha256): settings added since (issue 15's, the
#: recording tail) are left out of the digest at their defaults, so reruns into an
#: existing --out still recognise the scenario.
DIGESTS_BEFORE = {
    "scenarios/examples/head_on.yaml":
        "faf4025a24f672fe084ed197ea948a44fe26169a150580933b6fbb984ed14900",
    "scenarios/paper/case1_admissible.yaml":
        "deeb6735dd5ca4daeea1cc941318ea53030630be80845c7a52ba999ea0cd3a40",
    "scenarios/paper/case1_static.yaml":
        "023b303167900f90c46b0f878b2e90a528dfa52af10ae2a1083eb5aa49ddcb6b",
}


@pytest.mark.parametrize("name", sorted(DIGESTS_BEFORE))
def test_existing_files_keep_their_digest(name):
    assert load_scenario(ROOT / name).digest() == DIGESTS_BEFORE[name]


@pytest.mark.parametrize("change", [
    {"obstacles": [{"shape": "circle", "centre": [0.0, 20.0], "radius": 1.0}]},
    {"actuation": {"turn_lag": 0.01}},
    {"sensor": {"model": "ideal", "delay": 0.01}},
    {"sensor": {"model": "ideal", "communication_delay": 0.0}},
    {"target": {"motion": "linear", "start": [0.0, 0.0], "speed": 0.0}},
], ids=["obstacles", "actuation", "delay", "communication_delay", "target"])
def test_a_new_setting_away_from_its_default_is_part_of_the_digest(change):
    assert scenario_from_mapping(_with(**change)).digest() != \
        scenario_from_mapping(_with()).digest()


def test_an_agents_own_actuation_is_part_of_the_digest():
    data = _with()
    data["agents"][1]["turn_lag"] = 0.0  # set, even to the scenario's value: it is stated
    assert scenario_from_mapping(data).digest() != scenario_from_mapping(_with()).digest()


def test_defaults_are_off():
    s = scenario_from_mapping(_with())
    assert s.obstacles == [] and s.target == [0.0, 0.0]
    assert s.sensor.delay == 0.0 and s.sensor.communication_delay is None
    assert all(actuation_of(s.actuation, a) == (0.0, 0.0) for a in s.agents)


def test_the_digest_is_the_plain_dump_when_no_new_setting_is_used():
    """The exclusion only removes the new keys: the rest is the same JSON as before."""
    s = scenario_from_mapping(_with())
    text = s.model_dump_json()
    for key in ("obstacles", "actuation", "delay", "communication_delay", "delay_start",
                "turn_lag", "speed_noise", "tail", "tail_every", "safety", "desired_radius"):
        text = re.sub(rf',"{key}":(\[\]|null|0\.05|0\.0|5\.0|"hold"|\{{[^}}]*\}})', "",
                      text)
    assert hashlib.sha256(text.encode()).hexdigest() == s.digest()


# ------------------------------------------------------------------ target


def test_a_fixed_point_target_loads_as_before():
    s = scenario_from_mapping(_with(target=[1.5, -2.0]))
    assert s.target == [1.5, -2.0] and target_start(s.target) == (1.5, -2.0)


@pytest.mark.parametrize(("target", "model"), [
    ({"motion": "linear", "start": [0.0, 0.0], "speed": 2.0, "heading": 0.5}, LinearTarget),
    ({"motion": "waypoints", "points": [[0.0, 0.0], [10.0, 0.0]], "times": [0.0, 2.0]},
     WaypointsTarget),
    ({"motion": "circle", "centre": [0.0, 0.0], "radius": 5.0, "angular_speed": 0.5},
     CircleTarget),
])
def test_each_motion_loads(target, model):
    s = scenario_from_mapping(_with(target=target))
    assert isinstance(s.target, model)


@pytest.mark.parametrize(("target", "path", "fragment"), [
    ({"motion": "lienar", "start": [0.0, 0.0], "speed": 1.0}, "target.motion",
     "did you mean 'linear'"),
    ({"start": [0.0, 0.0], "speed": 1.0}, "target.motion", "is required"),
    ({"motion": "linear", "start": [0.0, 0.0], "speed": -1.0}, "target.speed", ">= 0"),
    ({"motion": "linear", "start": [0.0], "speed": 1.0}, "target.start", "at least 2"),
    ({"motion": "linear", "start": [0.0, 0.0], "sped": 1.0}, "target.sped",
     "did you mean 'speed'"),
    ({"motion": "circle", "centre": [0.0, 0.0], "radius": 0.0, "angular_speed": 1.0},
     "target.radius", "> 0"),
    ({"motion": "circle", "centre": [0.0, 0.0], "radius": 1.0, "angular_sped": 1.0},
     "target.angular_sped", "did you mean 'angular_speed'"),
    ({"motion": "circle", "centre": [0.0, 0.0], "radius": 1.0, "angular_speed": 4000.0},
     "target.angular_speed", "more than pi"),
    ({"motion": "waypoints", "points": [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
      "times": [0.0, 2.0, 1.0]}, "target.times[2]", "later than times[1]"),
    ({"motion": "waypoints", "points": [[0.0, 0.0], [1.0, 0.0]], "times": [0.0, 1.0, 2.0]},
     "target.times", "one time per point"),
    ({"motion": "waypoints", "points": [[0.0, 0.0], [1.0, 0.0]], "times": [-1.0, 1.0]},
     "target.times[0]", ">= 0"),
    ({"motion": "linear", "start": [0.0, 0.0], "speed": 1e12}, "target.speed",
     "reaches |coordinate|"),
    ("north", "target", "must be a list"),
])
def test_a_bad_target_is_reported_at_its_path(target, path, fragment):
    _one(_with(target=target), path, fragment)


def test_an_unknown_key_of_one_motion_lists_that_motions_keys_only():
    issues = _issues(_with(target={"motion": "circle", "centre": [0.0, 0.0], "radius": 1.0,
                                   "angular_speed": 1.0, "speed": 2.0}))
    (msg,) = [m for p, m in issues if p == "target.speed"]
    assert "angular_speed, centre, motion, phase, radius" in msg and "heading" not in msg


def test_a_target_path_is_part_of_the_field_a_step_may_not_jump():
    """A step longer than the field is refused; the target's path widens the field."""
    slow = {"motion": "linear", "start": [0.0, 0.0], "speed": 1e4, "heading": 1.0}
    data = _with(dt=0.5, duration=1.0)
    for a in data["agents"]:
        a["speed"] = 100.0
    _one(data, "agents[0].speed", "longer than the whole field")
    assert scenario_from_mapping({**data, "target": slow}).target.speed == 1e4


# ------------------------------------------------------------------ obstacles


def _obstacles(*obs: dict[str, Any]) -> dict[str, Any]:
    return _with(obstacles=list(obs))


def test_each_obstacle_shape_loads_and_normalises():
    s = scenario_from_mapping(_obstacles(
        {"shape": "circle", "centre": [0.0, 20.0], "radius": 2.0, "name": "pillar"},
        {"shape": "segment", "points": [[-5.0, 30.0], [5.0, 30.0]], "thickness": 0.4},
        {"shape": "segment", "points": [[-5.0, -30.0], [5.0, -30.0]]},
        {"shape": "polygon", "points": [[0.0, 40.0], [0.0, 45.0], [5.0, 40.0]]}))
    g = [geometry(o) for o in s.obstacles]
    assert [x.kind for x in g] == ["circle", "segment", "segment", "polygon"]
    assert [x.radius for x in g] == [2.0, 0.2, 0.0, 0.0]
    assert g[0].name == "pillar"
    (ax, ay), (bx, by), (cx, cy) = g[3].points  # given clockwise, now anticlockwise
    assert (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) > 0
    assert set(g[3].points) == {(0.0, 40.0), (5.0, 40.0), (0.0, 45.0)}


@pytest.mark.parametrize(("obstacle", "path", "fragment"), [
    ({"shape": "cirle", "centre": [0.0, 20.0], "radius": 1.0}, "obstacles[0].shape",
     "did you mean 'circle'"),
    ({"centre": [0.0, 20.0], "radius": 1.0}, "obstacles[0].shape", "is required"),
    ({"shape": "circle", "centre": [0.0, 20.0], "radius": -1.0}, "obstacles[0].radius",
     "> 0"),
    ({"shape": "circle", "center": [0.0, 20.0], "radius": 1.0}, "obstacles[0].center",
     "did you mean 'centre'"),
    ({"shape": "segment", "points": [[0.0, 20.0]]}, "obstacles[0].points", "at least 2"),
    ({"shape": "segment", "points": [[0.0, 20.0], [0.0, 20.0]]}, "obstacles[0].points",
     "same point"),
    ({"shape": "segment", "points": [[0.0, 20.0], [1.0, 20.0]], "thickness": -0.1},
     "obstacles[0].thickness", ">= 0"),
    ({"shape": "polygon", "points": [[0.0, 20.0], [1.0, 20.0]]}, "obstacles[0].points",
     "at least 3"),
    ({"shape": "polygon", "points": [[0.0, 20.0], [4.0, 20.0], [1.0, 21.0], [0.0, 24.0]]},
     "obstacles[0].points[2]", "not convex"),
    ({"shape": "polygon", "points": [[0.0, 20.0], [1.0, 20.0], [2.0, 20.0], [0.0, 22.0]]},
     "obstacles[0].points[1]", "degenerate"),
    ({"shape": "polygon", "points": [[math.cos(a), 20 + math.sin(a)] for a in
                                     [0.0, 2.513, 5.027, 1.257, 3.770]]},
     "obstacles[0].points", "more than once"),
    ({"shape": "polygon", "points": [[0.0, 20.0], [1.0, 20.0], [0.0, 21.0]],
      "thickness": 1.0}, "obstacles[0].thickness", "allowed: name, points, shape"),
    ({"shape": "circle", "centre": [2e12, 20.0], "radius": 1.0}, "obstacles[0].centre",
     "exceeds"),
])
def test_a_bad_obstacle_is_reported_at_its_path(obstacle, path, fragment):
    _one(_obstacles(obstacle), path, fragment)


def test_an_obstacle_over_a_starting_disk_names_both():
    issues = _issues(_obstacles({"shape": "segment", "points": [[10.0, -5.0], [10.0, 5.0]],
                                 "name": "east wall"}))
    assert issues == [("agents[1].position", "disk (agent 2) overlaps obstacles[0] (east"
                       " wall): its centre is 0.000 m from the obstacle < safety_radius ="
                       " 3.0 m")]


def test_an_obstacle_just_clear_of_a_disk_is_accepted_and_just_over_it_is_not():
    clear = {"shape": "circle", "centre": [10.0, 4.0 + 1e-9], "radius": 1.0}
    assert scenario_from_mapping(_obstacles(clear)).obstacles
    over = {"shape": "circle", "centre": [10.0, 4.0 - 1e-9], "radius": 1.0}
    _one(_obstacles(over), "agents[1].position", "overlaps obstacles[0]")


def test_an_obstacle_over_an_entering_agent_names_the_event():
    data = _obstacles({"shape": "polygon", "points": [[-1.0, 19.0], [1.0, 19.0], [0.0, 21.0]]})
    data["events"] = [{"time": 1.0, "add": {"id": 3, "role": "follower",
                                            "position": [0.0, 22.0], "speed": 30.0,
                                            "heading": 0.0, "law": "constant_turn",
                                            "turn_rate": 0.0}}]
    _one(data, "events[0].add.position", "(agent 3) at its entry overlaps obstacles[0]")


def test_obstacle_overlaps_are_checked_when_other_parts_have_type_errors():
    data = _obstacles({"shape": "circle", "centre": [-10.0, 1.0], "radius": 1.0})
    data["agents"][1]["speed"] = "fast"
    issues = _issues(data)
    assert ("agents[1].speed", "must be a number, got str") in issues
    assert any(p == "agents[0].position" and "overlaps obstacles[0]" in m for p, m in issues)


def test_too_many_obstacles_are_refused():
    far = [{"shape": "circle", "centre": [1000.0 + 3 * k, 1000.0], "radius": 1.0}
           for k in range(MAX_OBSTACLES + 1)]
    _one(_with(obstacles=far), "obstacles", f"at most {MAX_OBSTACLES}")


# ------------------------------------------------------------------ delays, actuation


@pytest.mark.parametrize(("sensor", "path", "fragment"), [
    ({"delay": -0.01}, "sensor.delay", ">= 0"),
    ({"delay": 0.0105}, "sensor.delay", "not a whole number of steps"),
    ({"delay": 2.0}, "sensor.delay", "not shorter than the run"),
    ({"communication_delay": 0.0005}, "sensor.communication_delay", "whole number"),
    ({"communication_delay": 0.01, "neighbour_rate": "estimate"},
     "sensor.communication_delay", "neighbour_rate: body only"),
    ({"dealy": 0.01}, "sensor.dealy", "did you mean 'delay'"),
])
def test_a_bad_delay_is_reported_at_its_path(sensor, path, fragment):
    _one(_with(sensor={"model": "ideal", **sensor}), path, fragment)


def test_whole_step_delays_load():
    s = scenario_from_mapping(_with(sensor={"model": "raycast", "delay": 0.05,
                                            "communication_delay": 0.1, "period": 0.01}))
    assert (s.sensor.delay, s.sensor.communication_delay) == (0.05, 0.1)


def _many(n: int, role: str) -> list[dict[str, Any]]:
    return [{"id": k, "role": role, "position": [10.0 * k, 0.0], "speed": 1.0,
             "heading": 0.0, "law": "constant_turn", "turn_rate": 0.0} for k in range(n)]


def test_a_delay_whose_buffers_would_not_fit_is_refused():
    data = _with(agents=_many(200, "follower"), duration=200.0,
                 sensor={"model": "ideal", "delay": 100.0})
    _one(data, "sensor.delay", "20,000,200 buffered readings (100,001 per follower, 100,001"
         " per leader), more than the 10,000,000 accepted")
    data["sensor"]["period"] = 0.1  # one slot per sample, not per step: it fits
    assert scenario_from_mapping(data).sensor.delay == 100.0
    # a leader measures the target every step: the period does not shrink its buffer
    data["agents"] = _many(200, "leader")
    _one(data, "sensor.delay", "(1,002 per follower, 100,001 per leader)")


def test_actuation_top_level_and_per_agent():
    data = _with(actuation={"turn_lag": 0.02, "speed_noise": 0.05})
    data["agents"][1].update(turn_lag=0.0, speed_noise=0.2)
    s = scenario_from_mapping(data)
    assert actuation_of(s.actuation, s.agents[0]) == (0.02, 0.05)
    assert actuation_of(s.actuation, s.agents[1]) == (0.0, 0.2)


@pytest.mark.parametrize(("where", "key", "value", "fragment"), [
    ("top", "turn_lag", -0.01, ">= 0"),
    ("top", "speed_noise", 1.5, "<= 1.0"),
    ("top", "turn_lagg", 0.01, "did you mean 'turn_lag'"),
    ("agent", "speed_noise", -0.1, ">= 0"),
    ("agent", "turn_lag", "fast", "must be a number"),
])
def test_a_bad_actuation_is_reported_at_its_path(where, key, value, fragment):
    data = _with()
    if where == "top":
        data["actuation"] = {key: value}
        path = f"actuation.{key}"
    else:
        data["agents"][0][key] = value
        path = f"agents[0].{key}"
    _one(data, path, fragment)
