"""Issue 15 in the world: the claims of the issue's "Tests" section, run through
:func:`circnav_phys.sim.world.simulate`; and settings at their defaults, or explicitly off,
change nothing.
"""

from __future__ import annotations

import copy
import csv
import math
from typing import Any

import numpy as np
import pytest
import yaml

from circnav_phys.cli.main import main
from circnav_phys.laws import registry
from circnav_phys.results.summary import summary_dict, write_results
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.scenario.obstacles import geometry
from circnav_phys.scenario.target import pack_target, target_state
from circnav_phys.sim.world import World, simulate
from tests.corpus import CASES
from tests.paths import ROOT


def _case1(duration: float = 10.0, **changes: Any) -> dict[str, Any]:
    data = CASES["case1_admissible"]().model_dump(mode="json")
    data["duration"] = duration
    data.update(copy.deepcopy(changes))
    return data


def _lone_leader(target: Any, duration: float = 10.0, speed: float = 28.0) -> dict[str, Any]:
    return {"name": "lone-leader", "duration": duration, "dt": 0.001, "target": target,
            "agents": [{"id": 1, "role": "leader", "position": [8.0, 0.0], "speed": speed,
                        "heading": math.pi / 2, "radius": 8.0}]}


def _straight(aid: int, role: str, x: float, y: float, heading: float = 0.0,
              speed: float = 10.0) -> dict[str, Any]:
    return {"id": aid, "role": role, "position": [x, y], "speed": speed, "heading": heading,
            "law": "constant_turn", "turn_rate": 0.0}


# ------------------------------------------------------------------ defaults: hold now


def _same_run(a: Any, b: Any) -> None:
    for name in ("x", "y", "gamma", "u", "out_neighbour"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert a.contacts == b.contacts and a.monitors == b.monitors


def test_every_new_setting_explicitly_off_changes_nothing():
    """Delays of 0, no lag or noise (top level and per agent), no obstacles: the same
    bits as the file without them (the regression corpus guards the files themselves)."""
    plain = _case1(2.0)
    off = _case1(2.0, obstacles=[], actuation={"turn_lag": 0.0, "speed_noise": 0.0})
    off["sensor"].update(delay=0.0, communication_delay=0.0)
    for agent in off["agents"]:
        agent.update(turn_lag=0.0, speed_noise=0.0)
    _same_run(simulate(scenario_from_mapping(plain)), simulate(scenario_from_mapping(off)))


def test_an_obstacle_nobody_reaches_or_sees_changes_nothing():
    far = _case1(2.0, obstacles=[{"shape": "polygon", "points": [[500.0, 500.0],
                                                                  [510.0, 500.0],
                                                                  [505.0, 510.0]]}])
    _same_run(simulate(scenario_from_mapping(_case1(2.0))),
              simulate(scenario_from_mapping(far)))


def test_a_target_that_does_not_move_changes_nothing():
    still = _case1(2.0, target={"motion": "linear", "start": [0.0, 0.0], "speed": 0.0})
    _same_run(simulate(scenario_from_mapping(_case1(2.0))),
              simulate(scenario_from_mapping(still)))


# ------------------------------------------------------------------ moving target


def test_a_slow_target_at_constant_velocity_is_circled_at_the_desired_radius():
    """Theorem thm:leader_guidance for a target moving at 0.5 m/s (the leader flies at
    28 m/s): the leader reaches and keeps R_l = 8 m about the moving point."""
    target = {"motion": "linear", "start": [0.0, 0.0], "speed": 0.5, "heading": 0.3}
    r = simulate(scenario_from_mapping(_lone_leader(target)))
    assert r.status == "completed"
    tx, ty, _, _ = target_state(float(r.t[-1]), *pack_target(target))
    assert r.target_path[-1] == pytest.approx([tx, ty])  # the world filled the path
    late = r.t > 5.0
    d = np.hypot(r.x[late, 0] - r.target_path[late, 0], r.y[late, 0] - r.target_path[late, 1])
    assert np.max(np.abs(d - 8.0)) < 0.2
    assert abs(summary_dict(r, "t")["agents"]["1"]["final_radius_error"]) < 0.2
    # it circles the moving point, not where the target started (5 m away by then)
    start = np.hypot(r.x[late, 0], r.y[late, 0])
    assert np.max(np.abs(start - 8.0)) > 2.0


def test_a_clockwise_leader_circles_a_clockwise_moving_target_and_is_judged_so():
    """Issue 26's test net: no moving target was clockwise. The target circles (0, -3)
    clockwise at 0.1 rad/s; the clockwise leader keeps R_l = 8 m about where it is,
    circling it clockwise at about v / R = 3.5 rad/s, and the judgement, which measures
    the radius about the moving point, says converging."""
    from circnav_phys.analysis.convergence import judge

    target = {"motion": "circle", "centre": [0.0, -3.0], "radius": 3.0,
              "angular_speed": -0.1}
    data = _lone_leader(target)
    data["agents"][0].update(direction="cw", heading=-math.pi / 2)
    data["recording"] = {"tail": 5.0}
    s = scenario_from_mapping(data)
    r = simulate(s)
    path = r.target_path
    assert np.all(path[:-1, 0] * np.diff(path[:, 1])
                  - (path[:-1, 1] + 3.0) * np.diff(path[:, 0]) < 0)  # the target: clockwise
    late = r.t > 5.0
    dx, dy = r.x[late, 0] - path[late, 0], r.y[late, 0] - path[late, 1]
    assert np.max(np.abs(np.hypot(dx, dy) - 8.0)) < 0.05
    turned = np.unwrap(np.arctan2(dy, dx))
    assert (turned[-1] - turned[0]) / (r.t[late][-1] - r.t[late][0]) == pytest.approx(
        -28.0 / 8.0, rel=0.01)  # clockwise about the moving point
    assert np.max(np.abs(np.hypot(r.x[late, 0], r.y[late, 0] + 3.0) - 8.0)) > 2.0
    c = judge(r, s)
    assert c.verdict == "converging" and c.agents[0].radius_error.within, c.text


def test_a_target_faster_than_the_leader_is_not_tracked():
    target = {"motion": "linear", "start": [0.0, 0.0], "speed": 40.0, "heading": 0.0}
    r = simulate(scenario_from_mapping(_lone_leader(target)))
    d = np.hypot(r.x[:, 0] - r.target_path[:, 0], r.y[:, 0] - r.target_path[:, 1])
    assert d[-1] > 50.0  # outrun: 12 m/s faster for 10 s, whatever the leader does
    assert summary_dict(r, "t")["agents"]["1"]["final_radius_error"] > 40.0


# ------------------------------------------------------------------ obstacles


def _two_across_a_wall(wall: bool) -> dict[str, Any]:
    data = {"name": "wall", "duration": 0.01, "dt": 0.001, "safety_radius": 1.0,
            "topology": "nearest", "sensor": {"model": "raycast", "range": 30.0},
            "agents": [_straight(1, "leader", 0.0, 0.0), _straight(2, "follower", 10.0, 0.0),
                       _straight(3, "leader", 10.0, 16.0)]}
    if wall:
        data["obstacles"] = [{"shape": "segment", "points": [[5.0, -6.0], [5.0, 6.0]],
                              "thickness": 0.2}]
    return data


def test_a_wall_between_two_agents_hides_one_from_the_other_and_the_graph_says_so():
    """Follower 2 sees leader 1 (10 m) and leader 3 (16 m): it follows the nearer, 1. A
    wall between 1 and 2 hides 1 from 2's sensor: 2 follows 3 instead."""
    open_field = World(scenario_from_mapping(_two_across_a_wall(False)))
    open_field.start()
    assert open_field.graph.out[2] == 1
    walled = World(scenario_from_mapping(_two_across_a_wall(True)))
    walled.start()
    assert walled.graph.out[2] == 3
    assert walled.observation(2).id == 3


def test_a_neighbour_half_behind_a_wall_end_is_seen_partly():
    """The wall's end covers half of agent 1's disk as agent 2 sees it: the ray-cast
    sensor reports the visible half, a smaller angle (so a longer range)."""
    data = _two_across_a_wall(True)
    data["agents"] = data["agents"][:2]
    data["obstacles"][0]["points"] = [[5.0, -6.0], [5.0, 0.0]]
    data["obstacles"][0]["thickness"] = 0.0
    w = World(scenario_from_mapping(data))
    w.start()
    seen = w.observation(2)
    assert seen is not None and seen.id == 1
    full = 2 * math.asin(1.0 / 10.0)
    assert 0.4 * full < seen.alpha < 0.6 * full and seen.range > 15.0


def _into_a_wall(contact: str = "record", y: float = 0.0) -> dict[str, Any]:
    """Agent 1 drives at 10 m/s from (0, y) along +x towards a zero-width wall at x = 5,
    R_s = 1 m; dt = 3 ms, so the contact starts mid-step."""
    return {"name": "into-a-wall", "duration": 0.999, "dt": 0.003, "safety_radius": 1.0,
            "physics": {"contact": contact}, "agents": [_straight(1, "leader", 0.0, y)],
            "obstacles": [{"shape": "segment", "points": [[5.0, -5.0], [5.0, 5.0]]}]}


def test_an_agent_driven_into_a_wall_produces_exactly_one_obstacle_contact(tmp_path):
    r = simulate(scenario_from_mapping(_into_a_wall()))
    assert len(r.contacts) == 1
    c = r.contacts[0]
    assert (c.kind, c.a, c.b) == ("obstacle", 1, 0)  # b: the obstacle's index
    assert c.start == pytest.approx(0.4, abs=1e-9)  # centre 1 m from the wall: x = 4
    assert c.end == pytest.approx(0.6, abs=1e-9)  # record mode: it passes through
    assert c.min_distance == 0.0 and c.penetration == pytest.approx(1.0)
    assert (c.x, c.y) == pytest.approx((5.0, 0.0))
    assert c.detectors == "pymunk+swept"
    write_results(r, tmp_path, "t")
    with (tmp_path / "contacts.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [row["kind"] for row in rows] == ["obstacle"]
    assert summary_dict(r, "t")["contacts"] == 1


def test_an_agent_passing_beside_the_wall_end_has_no_contact():
    """The counterpart that can fail: 1 m + 1 mm clear of the wall's end, nothing."""
    r = simulate(scenario_from_mapping(_into_a_wall(y=6.001)))
    assert r.contacts == ()
    r = simulate(scenario_from_mapping(_into_a_wall(y=5.999)))
    assert len(r.contacts) == 1


def test_in_solid_mode_a_wall_stops_the_agent():
    r = simulate(scenario_from_mapping(_into_a_wall("solid")))
    # held R_s from the wall, to within pymunk's collision slop (0.1 m, docs/physics.md)
    assert np.nanmax(r.x[:, 0]) < 4.0 + 0.1 + 1e-9
    assert r.contacts and r.contacts[0].kind == "obstacle"


def test_the_result_carries_the_obstacles_for_the_figures():
    s = scenario_from_mapping(_into_a_wall())
    assert simulate(s).obstacles == tuple(geometry(o) for o in s.obstacles)


# ------------------------------------------------------------------ delays


def _with_laws(monkeypatch: Any, **laws: tuple[Any, tuple[str, ...]]) -> None:
    """Register ``name=(fn, roles)`` for this test alone."""
    monkeypatch.setattr(registry._REGISTRY, "registered", {})
    for name, (fn, roles) in laws.items():
        registry.register_law(name, fn, roles=roles, doc="t")


def _recording(monkeypatch: Any) -> tuple[list[Any], list[Any]]:
    """Two Python laws that record their inputs and ignore them (so the trajectory does
    not depend on the delay): a leader turning at 0.6 sin(2t) from t = 0.05 s (before,
    0: what a leader with no delayed reading yet holds), a follower at 0.3 rad/s."""
    leader_log: list[Any] = []
    follower_log: list[Any] = []

    def lead(me: Any, seen: Any, p: Any) -> float:
        leader_log.append((round(me.t, 9), p.target[0] - me.x, p.target[1] - me.y))
        return 0.6 * math.sin(2.0 * me.t) if me.t > 0.05 - 1e-9 else 0.0

    def follow(me: Any, seen: Any, p: Any) -> float:
        follower_log.append((round(me.t, 9), None if seen is None else tuple(seen)))
        return 0.3

    _with_laws(monkeypatch, rec_lead=(lead, ("leader",)), rec_follow=(follow, ("follower",)))
    return leader_log, follower_log


def _recorded_pair(sensor: dict[str, Any]) -> dict[str, Any]:
    return {"name": "delayed", "duration": 0.6, "dt": 0.001, "sensor": sensor,
            "target": {"motion": "circle", "centre": [0.0, 0.0], "radius": 2.0,
                       "angular_speed": 1.5},
            "agents": [{"id": 1, "role": "leader", "position": [8.0, 0.0], "speed": 20.0,
                        "heading": 1.6, "law": "rec_lead", "radius": 8.0},
                       {"id": 2, "role": "follower", "position": [4.0, -7.0],
                        "speed": 22.0, "heading": 0.9, "law": "rec_follow"}]}


@pytest.mark.parametrize("sensor", [{"model": "ideal"}, {"model": "raycast"},
                                    {"model": "raycast", "period": 0.01}],
                         ids=["ideal", "raycast", "sampled"])
def test_with_a_delay_the_laws_inputs_at_t_are_the_undelayed_inputs_at_t_minus_d(
        monkeypatch, sensor):
    d, steps = 0.05, 50
    leader_now, follower_now = _recording(monkeypatch)
    plain = simulate(scenario_from_mapping(_recorded_pair(sensor)))
    leader_late, follower_late = _recording(monkeypatch)
    late = simulate(scenario_from_mapping(_recorded_pair({**sensor, "delay": d})))
    assert np.array_equal(plain.x, late.x)  # the laws ignore their inputs
    then = {t: v for t, *v in leader_now}
    assert leader_late[0][0] == pytest.approx(d)  # no reading before d: not called
    for t, dx, dy in leader_late:
        assert (dx, dy) == pytest.approx(then[round(t - d, 9)], abs=1e-9)
    seen_then = dict(follower_now)
    assert all(seen is None for t, seen in follower_late if t < d - 1e-9)
    compared = 0
    for t, seen in follower_late:
        if t >= d - 1e-9:
            assert seen == pytest.approx(seen_then[round(t - d, 9)], abs=1e-9), t
            compared += 1
    assert compared >= 600 - steps - 1


@pytest.mark.parametrize(("comm", "period"), [(0.05, 0.0), (0.0, 0.0), (0.0, 0.01)],
                         ids=["longer", "zero", "zero-sampled"])
def test_a_communication_delay_delays_the_neighbours_turn_rate_alone(monkeypatch, comm,
                                                                     period):
    """sensor.delay 20 ms, communication_delay 50 ms: the geometry is 20 ms old, the
    neighbour's turn rate 50 ms old, and until that rate has arrived (t < 50 ms) the
    follower has no reading at all (scenario/delays.py), though the geometry has been
    there since 20 ms. communication_delay 0 (never run before issue 26's test net): the
    rate is the one of this very step beside the 20 ms old geometry; with a sensing
    period of 10 ms, the rate of the last sample (sample-and-hold, undelayed)."""
    leader_now, follower_now = _recording(monkeypatch)
    simulate(scenario_from_mapping(_recorded_pair({"model": "ideal", "period": period})))
    _, follower_late = _recording(monkeypatch)
    simulate(scenario_from_mapping(_recorded_pair({"model": "ideal", "period": period,
                                                   "delay": 0.02,
                                                   "communication_delay": comm})))
    then = dict(follower_now)
    first = max(0.02, comm)  # the first instant with both the geometry and the rate
    waited = compared = 0
    for t, seen in follower_late:
        if t < first - 1e-9:
            assert seen is None, t  # no reading yet: not the geometry with another rate
            waited += 1
            continue
        geometry_then, rate_then = then[round(t - 0.02, 9)], then[round(t - comm, 9)]
        assert seen[:4] == pytest.approx(geometry_then[:4], abs=1e-9)  # id, r, lambda, alpha
        assert seen[4] == pytest.approx(geometry_then[4], abs=1e-9)  # heading
        assert seen[5] == pytest.approx(rate_then[5], abs=1e-9)  # turn rate
        if comm == 0.0:
            if t >= 0.05 - 1e-9:  # this step's rate, not the geometry's (the leader turns)
                assert seen[5] != pytest.approx(geometry_then[5], abs=1e-6), t
        else:
            assert seen[5] != pytest.approx(then[round(t, 9)][5], abs=1e-6)  # it does differ
        compared += 1
    assert waited == round(first / 0.001) and compared == 600 - waited


# ------------------------------------------------------------------ actuation


def _lagging_turn(start: str | None) -> dict[str, Any]:
    actuation: dict[str, Any] = {"turn_lag": 0.05}
    if start is not None:
        actuation["turn_lag_start"] = start
    return {"name": "lag", "duration": 0.5, "dt": 0.001, "actuation": actuation,
            "agents": [{"id": 1, "role": "leader", "position": [0.0, 0.0], "speed": 10.0,
                        "heading": 0.0, "law": "constant_turn", "turn_rate": 2.0}]}


def test_a_lagging_constant_turn_follows_the_first_order_response():
    """u = 2 rad/s from rest through tau = 50 ms: gamma(t) = u (t - tau (1 - e^(-t/tau)))
    at every step's end, exactly (the lag is integrated exactly over held commands)."""
    r = simulate(scenario_from_mapping(_lagging_turn("rest")))
    t = r.t
    expected = 2.0 * (t - 0.05 * (1.0 - np.exp(-t / 0.05)))
    assert np.max(np.abs(np.unwrap(r.gamma[:, 0]) - expected)) < 1e-9
    assert r.u[0, 0] < 0.05  # from rest: the first step turns at a small part of u


def test_by_default_a_lagging_turn_rate_starts_at_the_first_command():
    """Issue 21: an agent in flight is already turning as commanded: with the default
    turn_lag_start (first_command) the constant command is applied from the first step,
    gamma = u t exactly, unlike from rest (above)."""
    r = simulate(scenario_from_mapping(_lagging_turn(None)))
    assert r.u[0, 0] == 2.0
    assert np.max(np.abs(np.unwrap(r.gamma[:, 0]) - 2.0 * r.t)) < 1e-9


def test_a_lagging_paper_law_applies_its_first_command_over_the_first_step(tmp_path):
    """Case 1's admissible variant with turn_lag 5 ms: trajectory.npz's u[0] is each
    agent's first command (the command the same start gives without a lag); from rest it
    is not (the lag holds the first step's rate at about dt / tau of it)."""
    base = yaml.safe_load((ROOT / "scenarios" / "paper" / "case1_admissible.yaml").read_text())
    base.update(duration=0.01, sensor={"model": "ideal"})
    ideal = simulate(scenario_from_mapping(base)).u[0]
    lagged = {**base, "actuation": {"turn_lag": 0.005}}
    path = tmp_path / "lagged.yaml"
    path.write_text(yaml.safe_dump(lagged))
    out = tmp_path / "lagged"
    main(["run", str(path), "--out", str(out), "--no-figures"])
    with np.load(out / "trajectory.npz") as npz:
        np.testing.assert_array_equal(npz["u"][0], ideal)
        # applied over the first step: each heading turned by u[0] dt in it
        turned = np.remainder(npz["gamma"][1] - npz["gamma"][0] + np.pi, 2 * np.pi) - np.pi
        np.testing.assert_allclose(turned, npz["u"][0] * 0.001, rtol=1e-9, atol=1e-12)
    rest = {**base, "actuation": {"turn_lag": 0.005, "turn_lag_start": "rest"}}
    rest_run = simulate(scenario_from_mapping(rest))
    u_rest = rest_run.u[0]
    rest_turned = np.remainder(rest_run.gamma[1] - rest_run.gamma[0] + np.pi, 2 * np.pi) - np.pi
    assert np.all(np.abs(rest_turned) < 0.2 * np.abs(ideal) * 0.001)  # from rest: far less
    # the leader's first command is its own; a follower's reads its leader's rate
    assert u_rest[0] == pytest.approx(ideal[0] * (1 - 0.005 / 0.001 * -np.expm1(-0.2)),
                                      rel=1e-9)
    assert np.all(np.abs(u_rest) < 0.2 * np.abs(ideal))


def test_speed_noise_is_seeded_and_varies_each_step_by_its_sd():
    noisy = _case1(0.5, actuation={"speed_noise": 0.1})
    a = simulate(scenario_from_mapping(noisy))
    _same_run(a, simulate(scenario_from_mapping(noisy)))  # same seed, same bytes
    assert not np.array_equal(a.x, simulate(scenario_from_mapping({**noisy, "seed": 1})).x)
    # the leader's step lengths vary about v dt with sd 0.1 v dt
    step = np.hypot(np.diff(a.x[:, 0]), np.diff(a.y[:, 0])) / (28.0 * 0.001)
    assert step.mean() == pytest.approx(1.0, abs=0.02)
    assert step.std() == pytest.approx(0.1, rel=0.15)


def test_the_world_moves_each_noisy_agent_by_noisy_speed_clipped_at_standstill():
    """The world's speed noise is actuation.noisy_speed on the draws of the generator
    spawned from the scenario's, step by step: with sd 1 the clip at 0 acts one step in
    six (z < -1), and those steps do not move the agent at all (not backwards). Two
    noisy agents take one draw each per step, in column order; the plain one moves v dt."""
    from circnav_phys.scenario.actuation import noisy_speed

    agents = [_straight(1, "leader", 0.0, 0.0), _straight(2, "leader", 0.0, 20.0, speed=6.0),
              _straight(3, "leader", 0.0, 40.0)]
    agents[0]["speed_noise"], agents[1]["speed_noise"], agents[2]["speed_noise"] = 1.0, 0.4, 0.0
    r = simulate(scenario_from_mapping({"name": "noisy-straight", "duration": 0.3,
                                        "dt": 0.001, "seed": 5, "agents": agents}))
    step = np.diff(r.x, axis=0)  # straight along +x: each step's length
    assert np.allclose(np.diff(r.y, axis=0), 0.0, atol=1e-12)
    z = np.random.default_rng(5).spawn(1)[0].standard_normal((step.shape[0], 2))
    expected = noisy_speed(np.array([10.0, 6.0]), np.array([1.0, 0.4]), z) * 0.001
    np.testing.assert_allclose(step[:, :2], expected, rtol=1e-9, atol=1e-12)
    clipped = z[:, 0] < -1.0
    assert 20 < clipped.sum() < 80  # the clip does act (about 50 of 300 steps)
    assert np.all(step[clipped, 0] == pytest.approx(0.0, abs=1e-12))  # standing, not reversing
    np.testing.assert_allclose(step[:, 2], 10.0 * 0.001, rtol=1e-12)


def test_speed_noise_leaves_the_sensor_noise_draws_alone(monkeypatch):
    """Speed noise draws from a generator spawned from the scenario's: the bearing noise
    the follower's sensor adds at every sample is the same draw with or without it."""
    def bearing_noise(speed_noise: float) -> np.ndarray:
        _, log = _recording(monkeypatch)
        data = _recorded_pair({"model": "raycast", "bearing_noise": 0.01})
        data["target"] = [0.0, 0.0]
        data["agents"][0]["speed_noise"] = speed_noise
        r = simulate(scenario_from_mapping(data))
        rows = {round(float(t), 9): k for k, t in enumerate(r.t)}
        noise = []
        for t, seen in log:
            k = rows[t]
            true = math.atan2(r.y[k, 0] - r.y[k, 1], r.x[k, 0] - r.x[k, 1])
            noise.append(math.remainder(seen[2] - true, 2 * math.pi))
        return np.array(noise)

    without, with_noise = bearing_noise(0.0), bearing_noise(0.2)
    assert np.std(without) == pytest.approx(0.01, rel=0.2)
    assert np.allclose(with_noise, without, atol=1e-6)
