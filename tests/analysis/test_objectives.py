"""A law states what it aims at, and is judged against that (issue 21).

The claims: a constant-turn follower circling the target at exactly 20 m is judged
converging when the scenario says ``desired_radius: 20``, not converged with 28, and
with neither it is judged on safety only (``not_judged``, with the reason), never against
the paper's rule (which would ask for v_i / |omega| = 2.86 m here); a sweep says the
same. A registered law's ``objective`` is used the same way; a failing objective is
reported, not guessed around; the paper's laws keep the paper's formation exactly.
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from circnav_phys import simulate
from circnav_phys.analysis.convergence import judge
from circnav_phys.laws.registry import Objective, register_law, unregister_law
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sweep import Classify, run_sample
from tests.paths import ROOT

DEFAULT = ROOT / "circnav_phys" / "data" / "default.yaml"
# leader: constant turn on its own circle (R = 8 m, 28 m/s, 3.5 rad/s); follower: 10 m/s
# turning at 0.5 rad/s, i.e. a circle of exactly 20 m about the target
V_F, R_F = 10.0, 20.0


def _orbit(follower_changes: dict[str, Any] | None = None,
           **top: Any) -> dict[str, Any]:
    follower = {"id": 2, "role": "follower", "position": [R_F, 0.0], "speed": V_F,
                "heading": math.pi / 2, "law": "constant_turn", "turn_rate": V_F / R_F}
    follower.update(follower_changes or {})
    data: dict[str, Any] = {
        "name": "orbits", "duration": 8.0, "dt": 0.001, "topology": "static",
        "sensor": {"model": "ideal", "range": 30.0},
        "recording": {"keep": "summary", "tail": 5.0},
        "agents": [
            {"id": 1, "role": "leader", "position": [8.0, 0.0], "speed": 28.0,
             "heading": math.pi / 2, "radius": 8.0, "law": "constant_turn",
             "turn_rate": 3.5},
            follower]}
    data.update(top)
    return data


def _judged(data: dict[str, Any]) -> tuple[Any, Any]:
    s = scenario_from_mapping(data)
    r = simulate(s)
    return r, judge(r, s)


def _sample(data: dict[str, Any]) -> dict[str, Any]:
    return run_sample({"index": 0, "params": {}, "scenario": data,
                       "classify": Classify().model_dump(), "stop_on_contact": False})


def test_the_stated_desired_radius_is_what_the_follower_is_judged_against():
    r, c = _judged(_orbit({"desired_radius": 20.0}))
    assert not r.contacts and r.status == "completed"
    assert c.verdict == "converging", c.text
    follower = c.agents[1]
    assert follower.objective.source == "scenario" and follower.objective.desired_radius == 20
    assert follower.radius_error.max < 0.05
    assert r.desired_radius[2] == 20.0
    row = _sample(_orbit({"desired_radius": 20.0}))
    assert row["outcome"] == "converging" and row["max_radius_error"] < 0.05


def test_the_same_orbit_with_desired_radius_28_is_not_converged():
    r, c = _judged(_orbit({"desired_radius": 28.0}))
    assert not r.contacts
    assert c.verdict == "not_converged"
    assert c.agents[1].radius_error.max == pytest.approx(8.0, abs=0.05)
    assert "radius error up to 8" in c.text
    row = _sample(_orbit({"desired_radius": 28.0}))
    assert row["outcome"] == "not_converged"
    assert row["max_radius_error"] == pytest.approx(8.0, abs=0.05)


def test_without_an_objective_it_is_judged_on_safety_only_not_on_the_papers_rule():
    r, c = _judged(_orbit())
    assert not r.contacts
    follower = c.agents[1]
    assert follower.verdict == "not_judged" and follower.radius_error is None
    assert follower.objective.source == "none"
    assert "judged on safety only" in follower.reasons[0]
    assert "constant_turn" in follower.reasons[0]
    assert c.verdict == "not_judged" and c.safety_only
    assert math.isnan(r.desired_radius[2])  # not the paper's v_i/|omega| = 2.86 m
    assert "radius error" not in c.text
    row = _sample(_orbit())
    assert row["outcome"] == "not_judged"
    assert "safety only" in row["message"]
    # the leader's own radius is what the scenario states it circles: it is judged
    assert c.agents[0].verdict == "converging"


def test_a_run_of_the_orbits_that_collides_is_a_contact_whatever_the_objective():
    # the follower on the leader's circle, a quarter turn ahead, circling the other way
    # (the control for the "no contact" assertions above: the contact log fires here)
    data = _orbit({"position": [0.0, 8.0], "heading": 0.0, "speed": 28.0,
                   "turn_rate": -3.5, "desired_radius": 8.0})
    r, _ = _judged(data)
    assert r.contacts
    assert _sample(data)["outcome"] == "contact"


def _orbit_law(me: Any, seen: Any, params: Any) -> float:
    """Circle the target at the agent's ``turn_rate`` (a scripted orbit)."""
    return float(params.turn_rate)


def _orbit_objective(agent: Any, params: Any, scenario: Any) -> Objective:
    return Objective(agent.speed / abs(params.turn_rate), params.turn_rate)


@pytest.fixture
def orbit_law():
    register_law("orbit21", _orbit_law, objective=_orbit_objective)
    register_law("orbit21_wrong", _orbit_law,
                 objective=lambda a, p, s: Objective(a.speed / abs(p.turn_rate) + 8.0))
    register_law("orbit21_broken", _orbit_law, objective=lambda a, p, s: 1 / 0)
    register_law("orbit21_none", _orbit_law, objective=lambda a, p, s: None)
    yield
    for name in ("orbit21", "orbit21_wrong", "orbit21_broken", "orbit21_none"):
        unregister_law(name)


def test_a_registered_law_is_judged_against_its_own_objective(orbit_law):
    r, c = _judged(_orbit({"law": "orbit21"}))
    follower = c.agents[1]
    assert follower.objective.source == "law"
    assert follower.objective.desired_radius == pytest.approx(R_F)
    assert follower.turn_rate_error.max < 1e-9  # it turns at exactly its objective's rate
    assert c.verdict == "converging", c.text
    _, wrong = _judged(_orbit({"law": "orbit21_wrong"}))
    assert wrong.verdict == "not_converged"
    assert wrong.agents[1].radius_error.max == pytest.approx(8.0, abs=0.05)
    # the scenario's desired_radius overrides the law's radius, keeps its turn rate
    _, over = _judged(_orbit({"law": "orbit21_wrong", "desired_radius": 20.0}))
    assert over.verdict == "converging" and over.agents[1].objective.source == "scenario"


def test_an_objective_that_fails_or_gives_none_is_reported_not_guessed(orbit_law):
    r, broken = _judged(_orbit({"law": "orbit21_broken"}))
    assert r.status == "completed"  # the run itself is kept
    reason = broken.agents[1].reasons[0]
    assert broken.verdict == "not_judged" and "ZeroDivisionError" in reason
    _, none = _judged(_orbit({"law": "orbit21_none"}))
    assert none.verdict == "not_judged" and "gave None" in none.agents[1].reasons[0]


def test_an_objective_must_be_a_function():
    with pytest.raises(TypeError, match="objective must be a function"):
        register_law("orbit21_bad", _orbit_law, objective=3.0)  # type: ignore[arg-type]


def test_the_papers_laws_keep_the_papers_formation():
    import yaml

    data = yaml.safe_load(DEFAULT.read_text())
    data.update(duration=1.0, recording={"keep": "summary"})
    s = scenario_from_mapping(data)
    r = simulate(s)
    assert {o.source for o in r.objectives.values()} == {"paper"}
    assert dict(r.desired_radius) == dict(r.formation_radius)
    leaders = [a for a in s.agents if a.role == "leader"]
    assert r.desired_radius[leaders[0].id] == leaders[0].radius
    for a in s.agents:
        if a.role == "follower":
            assert r.objectives[a.id].sync_leader
            assert r.desired_radius[a.id] == pytest.approx(a.speed / (28.0 / 8.0))
