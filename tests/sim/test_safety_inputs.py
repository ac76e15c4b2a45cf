"""What the world's safety filter reads (issue 26's test net): the compiled filter is
compared with the readable one on random inputs (tests/laws/test_safety.py), and here the
inputs the step builds for it are checked against the readable formula, step by step: the
neighbour's acceleration under ``neighbour_motion: turning`` (a_j = v_j w_j n_j, w_j the
body's turn rate over the last step), and which sighting a monitor event names."""

from __future__ import annotations

import copy
import math
import re
from typing import Any

import numpy as np
import pytest

from circnav_phys.laws import safety
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.world import simulate
from tests.conftest import HEAD_ON

R = 2.0 * 3.0 * 1.02  # the barrier's radius: 2 R_s (1 + margin)


def _turning_neighbour(motion: str) -> dict[str, Any]:
    """Agent 1 circles at 2 rad/s (30 m/s, a 15 m circle) unfiltered; agent 2, whose law
    says fly straight, filters with the cone under the assumption ``motion``."""
    data = copy.deepcopy(HEAD_ON)
    data.update(duration=1.0, max_turn_rate={"leader": 3.0, "follower": 3.0},
                safety={"filter": "cbf", "neighbour_motion": motion})
    data["agents"][0].update(turn_rate=2.0, safety={"filter": "none"})
    data["agents"][1]["position"] = [10.0, 8.0]
    return data


def _readable_commands(r: Any, turning: bool) -> np.ndarray:
    """Agent 2's command at every step by laws.safety from the recorded states: its law's
    0 filtered by the cone of the sensed pair (ideal sensor, sensing every step)."""
    out = []
    for k in range(r.u.shape[0] - 1):
        g1, g2 = r.gamma[k, 0], r.gamma[k, 1]
        w1 = r.u[k - 1, 0] if k else 0.0  # the neighbour's rate over the last step
        v1 = (30.0 * math.cos(g1), 30.0 * math.sin(g1))
        a1 = (30.0 * w1 * -math.sin(g1), 30.0 * w1 * math.cos(g1)) if turning else (0.0, 0.0)
        con = safety.barrier_constraint(
            r.x[k, 0] - r.x[k, 1], r.y[k, 0] - r.y[k, 1], v1[0] - 30.0 * math.cos(g2),
            v1[1] - 30.0 * math.sin(g2), *a1, g2, 30.0, R, 1.0, 6.0)
        out.append(safety.solve_turn_rate(0.0, [con.a], [con.b], 3.0).w)
    return np.array(out)


def test_a_turning_neighbours_acceleration_is_its_speed_times_its_turn_rate_normal():
    """With ``neighbour_motion: turning`` the world's command is the readable filter's
    with a_j = v_j w_j n_j, at every step; the straight assumption's differs wherever the
    filter acts, and (the control) it lets this pair touch while the turning one keeps
    it apart: the contact log does fire here."""
    turning = simulate(scenario_from_mapping(_turning_neighbour("turning")))
    want = _readable_commands(turning, turning=True)
    np.testing.assert_allclose(turning.u[:-1, 1], want, rtol=0.0, atol=1e-9)
    active = want != 0.0
    assert active.sum() > 100  # the filter did act, for a third of the run
    held = _readable_commands(turning, turning=False)
    assert np.all(np.abs(held - want)[active] > 1e-6)  # the acceleration term matters
    assert not turning.contacts and turning.min_distance > 6.0

    straight = simulate(scenario_from_mapping(_turning_neighbour("straight")))
    np.testing.assert_allclose(straight.u[:-1, 1], _readable_commands(straight, False),
                               rtol=0.0, atol=1e-9)
    assert straight.contacts and straight.contacts[0].min_distance < 6.0


def test_with_estimated_neighbour_rates_the_turning_assumption_is_the_straight_one():
    """scenario/safety.py: with ``neighbour_rate: estimate`` nothing tells the filter a
    neighbour's body rate, so ``turning`` holds its velocity straight: the same run, bit
    for bit (here the pair touches, as the straight assumption's run above)."""
    runs = []
    for motion in ("turning", "straight"):
        data = _turning_neighbour(motion)
        data["sensor"] = {"model": "ideal", "neighbour_rate": "estimate"}
        runs.append(simulate(scenario_from_mapping(data)))
    np.testing.assert_array_equal(runs[0].u, runs[1].u)
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    assert runs[0].contacts


def _triangle() -> dict[str, Any]:
    """Three filtered agents, every pair inside the barrier's radius 6.12 m: 1-2 6.05 m,
    1-3 6.04 m, 2-3 6.10 m. The nearest sighting is agent 1's last (by id) and agents 2's
    and 3's first, so neither 'the first' nor 'the last' passes for 'the nearest'."""
    x3 = (6.04**2 - 6.10**2 + 6.05**2) / (2 * 6.05)
    pos = {1: (0.0, 0.0), 2: (6.05, 0.0), 3: (x3, math.sqrt(6.04**2 - x3**2))}
    data = copy.deepcopy(HEAD_ON)
    data.update(duration=0.002, topology="nearest", safety={"filter": "cbf"},
                max_turn_rate={"leader": 3.0, "follower": 3.0})
    data["agents"] = [{"id": i, "role": "leader" if i == 1 else "follower",
                       "position": list(p), "speed": 1.0, "heading": h,
                       "law": "constant_turn", "turn_rate": 0.0}
                      for (i, p), h in zip(pos.items(), (0.0, 2.0, -1.5), strict=True)]
    return data


def test_filter_uncertified_names_the_nearest_sighting_inside_the_barrier():
    data = _triangle()
    pos = {a["id"]: a["position"] for a in data["agents"]}
    r = simulate(scenario_from_mapping(data))
    uncertified = {m.agent: m for m in r.monitors if m.kind == "filter_uncertified"}
    assert sorted(uncertified) == [1, 2, 3]
    for agent, m in uncertified.items():
        others = {j: math.dist(pos[agent], pos[j]) for j in pos if j != agent}
        nearest = min(others, key=others.__getitem__)
        assert m.t == 0.0 and m.value == pytest.approx(others[nearest], abs=1e-9)
        assert re.search(rf"agent {agent}: neighbour {nearest} sensed at", m.detail), m.detail
    assert [uncertified[a].detail.split()[3] for a in (1, 2, 3)] == ["3", "1", "1"]


def _pentagon() -> dict[str, Any]:
    """Five filtered agents on a pentagon of side 6.05 m, each heading about the centre
    at its own speed: no turn rate within 3 rad/s meets all four of an agent's cones."""
    rad = 6.05 / (2.0 * math.sin(math.pi / 5.0))
    data = copy.deepcopy(HEAD_ON)
    data.update(duration=0.002, topology="nearest", safety={"filter": "cbf"},
                max_turn_rate={"leader": 3.0, "follower": 3.0})
    data["agents"] = [
        {"id": k + 1, "role": "leader" if k == 0 else "follower",
         "position": [rad * math.cos(2 * math.pi * k / 5), rad * math.sin(2 * math.pi * k / 5)],
         "speed": 1.0 + 0.1 * k, "heading": 2 * math.pi * k / 5 + math.pi + 0.2 * (k - 2),
         "law": "constant_turn", "turn_rate": 0.0} for k in range(5)]
    return data


def test_filter_infeasible_names_the_constraints_the_readable_solution_has_in_conflict():
    """Each agent's event at t = 0 names the two constraints laws.safety.solve_turn_rate
    finds in conflict among that agent's own four sightings (its own sightings, whichever
    place its sample holds in the step's arrays)."""
    data = _pentagon()
    agents = {a["id"]: a for a in data["agents"]}
    r = simulate(scenario_from_mapping(data))
    events = {m.agent: m.detail for m in r.monitors
              if m.kind == "filter_infeasible" and m.t == 0.0}
    assert sorted(events) == [1, 2, 3, 4, 5]
    for i, me in agents.items():
        others = [j for j in agents if j != i]
        a, b = [], []
        for j in others:
            you = agents[j]
            con = safety.barrier_constraint(
                you["position"][0] - me["position"][0], you["position"][1] - me["position"][1],
                you["speed"] * math.cos(you["heading"]) - me["speed"] * math.cos(me["heading"]),
                you["speed"] * math.sin(you["heading"]) - me["speed"] * math.sin(me["heading"]),
                0.0, 0.0, me["heading"], me["speed"], R, 1.0, 6.0)
            a.append(con.a)
            b.append(con.b)
        sol = safety.solve_turn_rate(0.0, a, b, 3.0)
        assert not sol.feasible and safety.BOUND not in sol.conflict
        named = [int(n) for n in re.findall(r"neighbour (\d+)", events[i])]
        assert sorted(named) == sorted(others[c] for c in sol.conflict), events[i]
