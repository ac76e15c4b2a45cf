"""Where a pair can rest when its readings are late (issue 21).

The claims: without a delay the delayed step's fixed points are the Euler step's
(step_equilibrium: settles stable, boundary unstable); a delay d turns the geometry a
follower reads back by omega d, and the formation's double root splits and moves until
the stable, collision-free fixed point meets another and vanishes: for Case 1's three
pairs between 0.4 and 0.6, 0.7 and 0.9, 1.0 and 1.1 ms (issue 21: about 0.5, 0.8 and
1.05 ms); the simulated pair does rest at the fixed point called stable and leaves the one
called unstable; a delayed run without a collision-free formation is never judged
converging, and ``circnav check --json`` says why, per pair.
"""

from __future__ import annotations

import cmath
import json
import math
from typing import Any

import numpy as np
import pytest
import yaml

from circnav_phys import simulate
from circnav_phys.analysis.convergence import judge
from circnav_phys.analysis.delayed_equilibrium import delayed_equilibria
from circnav_phys.analysis.equilibrium import pair_equilibrium
from circnav_phys.analysis.step_equilibrium import step_fixed_points
from circnav_phys.cli.main import main
from circnav_phys.laws import follower
from circnav_phys.scenario.model import scenario_from_mapping
from tests.paths import ROOT

GAINS = {"mu": 0.5, "kappa": 2.0, "eta": 0.65, "e1_bar": 0.8, "oplus": 2.0}
OMEGA = 3.5
PAIRS = ((32.0, 28.0), (36.0, 32.0), (40.0, 36.0))  # Case 1: (v_i, v_j), R_j = v_j / omega
CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"


def _eq(v_i: float, v_j: float) -> Any:
    e2_bar = follower.derived_e2_bar(v_i / v_j, GAINS["e1_bar"], 1)
    return pair_equilibrium(v_i, v_j, v_j / OMEGA, 1, GAINS["e1_bar"], e2_bar)


def _delayed(v_i: float, v_j: float, delay: float, dt: float = 0.001) -> Any:
    return delayed_equilibria(_eq(v_i, v_j), mu=GAINS["mu"], kappa=GAINS["kappa"],
                              eta=GAINS["eta"], dt=dt, delay=delay, safety_radius=3.0)


@pytest.mark.parametrize(("v_i", "v_j"), PAIRS)
def test_without_a_delay_they_are_the_euler_steps_fixed_points(v_i, v_j):
    fixed = step_fixed_points(_eq(v_i, v_j), mu=GAINS["mu"], kappa=GAINS["kappa"],
                              eta=GAINS["eta"], dt=0.001)
    d = _delayed(v_i, v_j, 0.0)
    assert len(d.points) == 2 and d.collision_free is True
    unstable, stable = d.points  # by increasing e1: the boundary lies below
    assert not unstable.stable and stable.stable
    assert stable.margin == pytest.approx(fixed.settles, abs=1e-9)
    assert unstable.margin == pytest.approx(fixed.boundary, abs=1e-9)


@pytest.mark.parametrize(("pair", "still", "gone"), [(0, 0.0004, 0.0006), (1, 0.0007, 0.0009),
                                                    (2, 0.0010, 0.0011)])
def test_the_stable_collision_free_fixed_point_vanishes_at_a_delay_per_pair(pair, still,
                                                                             gone):
    v_i, v_j = PAIRS[pair]
    before = _delayed(v_i, v_j, still, dt=0.0001)
    after = _delayed(v_i, v_j, gone, dt=0.0001)
    assert before.collision_free is True
    assert after.collision_free is False
    # what is left is unstable or closer than 2 R_s (a collision)
    assert all(not p.stable or not p.collision_free for p in after.points)


def test_from_about_1_ms_no_pair_of_case_1_can_rest_collision_free():
    at_1ms = [_delayed(v_i, v_j, 0.001).collision_free for v_i, v_j in PAIRS]
    assert at_1ms == [False, False, True]  # the last pair's vanishes at ~1.06 ms
    assert [_delayed(v_i, v_j, 0.002).collision_free for v_i, v_j in PAIRS] == [False] * 3


def _pair_world(v_i: float, v_j: float, point: Any, delay: float,
                duration: float) -> Any:
    """The pair started at a delayed fixed point: a leader turning at exactly OMEGA on
    its circle and the paper's follower, sensing it ``delay`` late."""
    radius = v_j / OMEGA
    gamma_j = math.pi / 2
    p_i = complex(radius, 0.0) + cmath.exp(1j * gamma_j) * complex(point.x, point.y)
    s = scenario_from_mapping({
        "name": "delayed-pair", "duration": duration, "dt": 0.001, "topology": "static",
        "sensor": {"model": "ideal", "delay": delay}, "follower_gains": GAINS,
        "recording": {"keep": "summary", "tail": duration, "tail_every": 0.1},
        "agents": [
            {"id": 1, "role": "leader", "position": [radius, 0.0], "speed": v_j,
             "heading": gamma_j, "radius": radius, "law": "constant_turn",
             "turn_rate": OMEGA},
            {"id": 2, "role": "follower", "position": [p_i.real, p_i.imag], "speed": v_i,
             "heading": gamma_j - point.e1}]})
    return s, simulate(s)


def test_the_simulated_pair_rests_at_the_stable_point_and_leaves_the_unstable_ones():
    """The control for the model: pair 3 at 1 ms has four fixed points; started at each
    collision-free one, the world's delayed pair returns only to the one called stable
    (it is kicked off it at the start: before the first delayed reading arrives the
    follower holds u = 0 for a step) and leaves the others (one to a contact)."""
    v_i, v_j = PAIRS[2]
    d = _delayed(v_i, v_j, 0.001)
    assert [p.stable for p in d.points].count(True) == 1
    tried = 0
    for point in d.points:
        if not point.collision_free:
            continue
        tried += 1
        s, r = _pair_world(v_i, v_j, point, 0.001, duration=20.0)
        gap = np.hypot(r.tail["x"][:, 0] - r.tail["x"][:, 1],
                       r.tail["y"][:, 0] - r.tail["y"][:, 1])
        err = np.abs(gap - point.distance)
        at_5, at_20 = float(err[49]), float(err[-1])
        if point.stable:
            assert not r.contacts
            assert at_20 < 0.02 and at_20 < at_5 / 3, (point, at_5, at_20)
            c = judge(r, s)
            assert c.agents[1].delayed.collision_free is True
            assert "delayed step" in c.agents[1].boundary_model
        else:
            assert r.contacts or at_20 > 1.0, (point, at_5, at_20)
    assert tried == 3


def _case1(delay: float, duration: float = 10.0) -> dict[str, Any]:
    data = yaml.safe_load(CASE1.read_text())
    data.update(duration=duration, recording={"keep": "summary"})
    data["sensor"] = {**data["sensor"], "model": "ideal", "delay": delay}
    return data


def test_a_delayed_run_without_a_collision_free_formation_is_never_converging():
    s = scenario_from_mapping(_case1(0.001))
    r = simulate(s)
    c = judge(r, s)
    assert c.verdict != "converging"
    followers = {a.id: a for a in c.agents if a.role == "follower"}
    assert followers[2].delayed.collision_free is False
    assert followers[2].verdict in ("slow_escape", "not_converged", "singular_passage")
    assert any("no stable collision-free fixed point" in w for w in followers[2].reasons) or \
        followers[2].verdict == "singular_passage"
    # the opposite: the same start without a delay is judged converging at 60 s
    s0 = scenario_from_mapping(_case1(0.0, 60.0))
    c0 = judge(simulate(s0), s0)
    assert c0.verdict == "converging", c0.text
    assert all(a.delayed is None for a in c0.agents)


def test_circnav_check_json_reports_the_delayed_equilibria_per_pair(tmp_path, capsys):
    path = tmp_path / "delayed.yaml"
    path.write_text(yaml.safe_dump(_case1(0.002)))
    main(["check", str(path), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert report["delayed_formation"] == {"delay": 0.002, "pairs": 3,
                                           "collision_free": False}
    pairs = [ag for ag in report["agents"] if ag["role"] == "follower"]
    assert len(pairs) == 3
    for ag in pairs:
        d = ag["delayed_equilibria"]
        assert d["collision_free"] is False and d["points"]
        assert all({"distance", "stable", "collision_free", "e1"} <= set(p) for p in d["points"])
    # and in words, with the opposite case: without a delay nothing of it is reported
    main(["check", str(path)])
    text = capsys.readouterr().out
    assert "NO collision-free formation exists" in text
    path.write_text(yaml.safe_dump(_case1(0.0)))
    main(["check", str(path), "--json"])
    plain = json.loads(capsys.readouterr().out)
    assert "delayed_formation" not in plain
    assert all("delayed_equilibria" not in ag for ag in plain["agents"])


def test_the_basins_starts_that_converge_without_a_delay_do_not_with_one():
    """Issue 21's done-when on the basin's samples 2, 3 and 9 (converging at 10 s
    without a delay; all of its first 50 are measured in docs/convergence.md): with
    sensor.delay = 1 ms none is judged converging."""
    from circnav_phys.sweep import load_sweep, run_sample
    from circnav_phys.sweep.sample import sample_job

    basin = load_sweep(ROOT / "scenarios" / "sweeps" / "case1_basin.yaml")
    for index in (2, 3, 9):
        job = sample_job(basin, index)
        assert run_sample(job)["outcome"] == "converging", index
        job["scenario"]["sensor"] = {**job["scenario"].get("sensor", {}), "delay": 0.001}
        row = run_sample(job)
        assert row["outcome"] != "converging" and row["convergence"] != "converging"


def _default(duration: float = 2.0, **changes: Any) -> dict[str, Any]:
    data = yaml.safe_load((ROOT / "circnav_phys" / "data" / "default.yaml").read_text())
    data.update(duration=duration, recording={"keep": "summary"}, **changes)
    return data


@pytest.mark.parametrize(("changes", "words"), [
    ({"sensor": {"model": "ideal", "communication_delay": 0.002}},
     "sensor.communication_delay"),
    ({"safety": {"filter": "cbf"}}, "a safety filter"),
    ({"target": {"motion": "linear", "start": [0.0, 0.0], "speed": 0.5, "heading": 0.3}},
     "a moving target"),
])
def test_where_the_euler_boundary_does_not_describe_the_step_it_is_not_used(changes, words):
    s = scenario_from_mapping(_default(**changes))
    c = judge(simulate(s), s)
    for a in c.agents:
        if a.role == "follower":
            assert a.boundary_model.startswith("not used: ") and words in a.boundary_model
            assert math.isnan(a.boundary) and a.delayed is None
    # the opposite: in the paper's setting the boundary is the Euler step's, and used
    plain = scenario_from_mapping(_default())
    c0 = judge(simulate(plain), plain)
    assert {a.boundary_model for a in c0.agents if a.role == "follower"} == {"exact"}
    assert all(a.boundary < 0 for a in c0.agents if a.role == "follower")


def test_summary_json_carries_the_delayed_equilibria_as_evidence():
    from circnav_phys.results.summary import summary_dict

    s = scenario_from_mapping(_default(1.0, sensor={"model": "ideal", "delay": 0.002}))
    summary = summary_dict(simulate(s), "test", s)
    for agent in summary["convergence"]["agents"].values():
        if agent["role"] == "follower":
            d = agent["delayed_equilibria"]
            assert d["delay"] == 0.002 and d["collision_free"] is False
            assert agent["boundary"] is None and "delayed step" in agent["boundary_model"]
    plain = scenario_from_mapping(_default(1.0))
    summary0 = summary_dict(simulate(plain), "test", plain)
    assert all("delayed_equilibria" not in a for a in summary0["convergence"]["agents"].values())
