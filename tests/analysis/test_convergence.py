"""Convergence judged over a run's final window, with evidence (issue 11).

The claims: a run that converges is judged converging; a start that looks converged at
10 s but sits below the boundary V cannot cross back over is judged a slow escape (and
does collide later); a run whose |A| came below the singular threshold is a singular
passage whatever it did afterwards, and a sweep does not count it as a success; the
margin V - V(eq) is judged against the boundary of the simulator's own Euler step,
which the world follows exactly: below it V falls away, above it V rises back (which
continuous time forbids), at its stable fixed point V stays put.
"""

from __future__ import annotations

import cmath
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from circnav_phys import load_scenario, simulate
from circnav_phys.analysis import equilibrium
from circnav_phys.analysis.convergence import Tolerances, judge, trend
from circnav_phys.analysis.step_equilibrium import step_fixed_points, step_p
from circnav_phys.cli.main import main
from circnav_phys.laws import follower
from circnav_phys.results.summary import summary_dict
from circnav_phys.scenario.model import Scenario, scenario_from_mapping
from circnav_phys.sweep import Classify, run_sample
from tests.paths import ROOT

DEFAULT = ROOT / "circnav_phys" / "data" / "default.yaml"
NEAR = ROOT / "tests" / "data" / "near_formation.yaml"

# one Table 1 pair: follower 32 m/s behind a 28 m/s leader turning at 3.5 rad/s (R = 8 m)
V_I, V_J, RADIUS, OMEGA, DT = 32.0, 28.0, 8.0, 3.5, 0.001
GAINS = {"mu": 0.5, "kappa": 2.0, "eta": 0.65, "e1_bar": 0.8, "oplus": 2.0}


def _run(path: Path, duration: float, **changes: Any) -> tuple[Scenario, Any]:
    data = yaml.safe_load(path.read_text())
    data.update(duration=duration, **changes)
    data["recording"] = {"keep": "summary"}
    s = scenario_from_mapping(data)
    return s, simulate(s)


def _pair() -> tuple[equilibrium.PairEquilibrium, Any]:
    e2_bar = follower.derived_e2_bar(V_I / V_J, GAINS["e1_bar"], 1)
    eq = equilibrium.pair_equilibrium(V_I, V_J, RADIUS, 1, GAINS["e1_bar"], e2_bar)
    return eq, step_fixed_points(eq, mu=GAINS["mu"], kappa=GAINS["kappa"], eta=GAINS["eta"],
                                 dt=DT)


def _pair_world(e1: float, duration: float = 10.0) -> tuple[Scenario, Any]:
    """The pair started where the Euler step keeps the follower for heading error e1:
    a leader turning at exactly OMEGA (constant_turn) and the paper's follower."""
    eq, _ = _pair()
    gamma_j = math.pi / 2
    p_i = complex(RADIUS, 0.0) + cmath.exp(1j * gamma_j) * step_p(eq, e1, DT)
    s = scenario_from_mapping({
        "name": "pair", "duration": duration, "dt": DT, "topology": "static",
        "sensor": {"model": "ideal"}, "follower_gains": GAINS,
        "recording": {"keep": "summary", "tail": duration, "tail_every": 0.1},
        "agents": [
            {"id": 1, "role": "leader", "position": [RADIUS, 0.0], "speed": V_J,
             "heading": gamma_j, "radius": RADIUS, "direction": "ccw",
             "law": "constant_turn", "turn_rate": OMEGA},
            {"id": 2, "role": "follower", "position": [p_i.real, p_i.imag], "speed": V_I,
             "heading": gamma_j - e1}]})
    return s, simulate(s)


def _margin(r: Any, v_eq: float) -> np.ndarray:
    return r.tail["V"][:, 1] - v_eq


# ------------------------------------------------------------------ converging


def test_a_converging_run_is_judged_converging_with_its_evidence():
    s, r = _run(DEFAULT, 20.0)
    c = judge(r, s)
    assert c.verdict == "converging", c.text
    assert c.window == pytest.approx((15.0, 20.0))
    for a in c.agents:
        assert a.verdict == "converging" and a.reasons == ()
        assert a.radius_error.within and not a.radius_error.growing
        if a.role == "follower":
            assert a.turn_rate_error.max < 0.01
            assert a.margin > 0 > a.boundary
            assert a.min_abs_A >= a.A_floor == pytest.approx(0.5 * abs(a.A_star))
            assert a.boundary_model == "exact"


def test_the_same_run_is_not_yet_converged_at_10_s():
    # at 10 s follower 4's turn-rate error was still 0.011 rad/s at the window's start:
    # "within tolerance over the window" fails, though its final value is 0.005
    s, r = _run(DEFAULT, 10.0)
    c = judge(r, s)
    assert c.verdict == "not_converged"
    four = next(a for a in c.agents if a.id == 4)
    assert four.turn_rate_error.max > 0.01 > four.turn_rate_error.last
    assert four.turn_rate_error.slope < 0 and "falling" in four.reasons[0]


# ------------------------------------------------------------------ escaping


def test_a_start_that_escapes_late_is_a_slow_escape_at_10_s():
    s, r = _run(NEAR, 10.0)
    c = judge(r, s)
    assert c.verdict == "slow_escape", c.text
    by_id = {a.id: a for a in c.agents}
    for aid in (3, 4):  # V below the boundary: it cannot come back
        a = by_id[aid]
        assert a.verdict == "slow_escape"
        assert a.margin < a.boundary < 0
        assert "cannot converge" in a.reasons[0]
        # an end-time tolerance would call it converged: the errors are tiny and falling
        assert a.radius_error.last < 0.005 and a.turn_rate_error.last < 0.005
        assert a.radius_error.slope < 0
    assert by_id[2].verdict == "converging" and by_id[2].margin > 0


@pytest.mark.slow
def test_the_slow_escape_does_leave_contact_3_4_near_60_6_s():
    # 61 s simulated (about 2-5 s here); docs/reproduction.md shows the same run
    s, _ = _run(NEAR, 61.0)
    late = simulate(s, stop_on_contact=True)
    assert late.contacts and {late.contacts[0].a, late.contacts[0].b} == {3, 4}
    assert 60.0 < late.contacts[0].start < 61.0


def test_the_trend_rule_growing_means_reaching_the_tolerance_within_the_horizon():
    t = np.linspace(0.0, 5.0, 501)
    rising = trend(t, 0.01 + 0.004 * t, tolerance=0.05, horizon=10.0)
    assert rising.growing and rising.within
    assert rising.slope == pytest.approx(0.004) and rising.time_to_tolerance == pytest.approx(5.0)
    creeping = trend(t, 1e-4 + 1e-5 * t, tolerance=0.05, horizon=10.0)  # towards an offset
    assert creeping.slope > 0 and not creeping.growing
    falling = trend(t, 0.04 / (1.0 + t), tolerance=0.05, horizon=10.0)
    assert not falling.growing and falling.time_to_tolerance == math.inf
    outside = trend(t, 0.06 - 0.001 * t, tolerance=0.05, horizon=10.0)
    assert not outside.within and not outside.growing


# ------------------------------------------------------------------ the margin and the step


def test_the_step_fixed_points_lie_below_V_eq_and_scale_with_dt():
    eq, fp = _pair()
    assert fp.found and fp.boundary < fp.settles < 0
    coarse = step_fixed_points(eq, mu=GAINS["mu"], kappa=GAINS["kappa"], eta=GAINS["eta"],
                               dt=2 * DT)
    # O(dt): halving the step halves both offsets (to within 3 %)
    assert coarse.settles / fp.settles == pytest.approx(2.0, rel=0.03)
    assert coarse.boundary / fp.boundary == pytest.approx(2.0, rel=0.03)
    # the continuous formation is the limit
    fine = step_fixed_points(eq, mu=GAINS["mu"], kappa=GAINS["kappa"], eta=GAINS["eta"],
                             dt=1e-6)
    assert abs(fine.settles) < 1e-5 and abs(fine.boundary) < 1e-4


def test_a_negative_margin_above_the_step_boundary_is_converging():
    _, fp = _pair()
    s, r = _pair_world(fp.states[0][2])  # the step's stable fixed point: V < V(eq)
    margin = _margin(r, fp.v_eq)
    assert np.ptp(margin) < 1e-6 and margin[-1] == pytest.approx(fp.settles, abs=1e-6)
    c = judge(r, s)
    follower_ = c.agents[1]
    assert follower_.margin < 0 and follower_.margin > follower_.boundary
    assert follower_.verdict == "converging", follower_.reasons


def test_below_the_step_boundary_V_falls_away_and_above_it_V_rises_back():
    _, fp = _pair()
    e_s, e_u = fp.states[0][2], fp.states[1][2]
    s_below, below = _pair_world(e_u - 0.3 * (e_s - e_u))
    _, above = _pair_world(e_u + 0.3 * (e_s - e_u))
    m_below, m_above = _margin(below, fp.v_eq), _margin(above, fp.v_eq)
    assert m_below[-1] < m_below[0] < fp.boundary  # leaving
    assert fp.boundary < m_above[0] < m_above[-1] < fp.settles  # back towards settling
    c = judge(below, s_below)
    assert c.agents[1].verdict == "slow_escape" and c.verdict == "slow_escape"


# ------------------------------------------------------------------ singular passage


def _sample(mapping: dict[str, Any]) -> dict[str, Any]:
    return run_sample({"index": 0, "params": {}, "scenario": mapping,
                       "classify": Classify().model_dump(), "stop_on_contact": False})


def test_a_singular_passage_is_counted_as_such_not_as_success():
    data = yaml.safe_load(DEFAULT.read_text())
    assert _sample(data)["outcome"] == "converging"
    # the same run with a threshold the sweep states above |A| (about 3.5-5 here):
    # |A| came below it, so whatever happened later is not a success
    data["monitors"] = {"singular_A": 10.0}
    row = _sample(data)
    assert row["outcome"] == "singular_passage", row["message"]
    assert row["singular_A_threshold"] == 10.0 and row["first_singular_time"] == 0.0
    assert "|A| < 10.0" in row["message"]


def test_a_real_singular_passage_decides_before_the_final_state():
    s, r = _run(ROOT / "scenarios" / "paper" / "case1_static.yaml", 1.0)
    c = judge(r, s)
    assert c.verdict == "singular_passage"
    two = next(a for a in c.agents if a.id == 2)
    assert two.verdict == "singular_passage" and two.first_singular == pytest.approx(0.002)


# ------------------------------------------------------------------ the summary


def test_summary_json_carries_the_convergence_verdict_with_units(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["run", str(DEFAULT), "--out", str(out), "--no-figures"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    conv = summary["convergence"]
    assert summary["verdict"]["convergence"] == conv["verdict"] == "not_converged"
    assert summary["verdict"]["safety"] == "safe"
    assert conv["window"] == pytest.approx([5.0, 10.0])
    assert conv["tolerances"] == {"radius": 0.05, "turn_rate": 0.01, "window": 5.0,
                                  "a_fraction": 0.5, "horizon": 10.0}
    two = conv["agents"]["2"]
    assert set(two) >= {"verdict", "reasons", "radius_error", "turn_rate_error",
                        "min_abs_A", "A_floor", "A_star", "V", "V_eq", "margin",
                        "boundary", "settles", "boundary_model", "first_singular"}
    assert two["margin"] == pytest.approx(two["V"] - two["V_eq"])
    assert "convergence: NOT CONVERGED over t = 5-10 s" in capsys.readouterr().err


def test_without_a_scenario_or_a_tail_nothing_is_claimed():
    s, r = _run(DEFAULT, 1.0)
    assert summary_dict(r, "t")["convergence"]["verdict"] == "not_judged"
    data = yaml.safe_load(DEFAULT.read_text())
    data.update(duration=1.0, recording={"tail": 0.0})
    s0 = scenario_from_mapping(data)
    c = judge(simulate(s0), s0)
    assert c.verdict == "not_judged" and "recording.tail = 0" in c.agents[0].reasons[0]


def test_a_run_that_stopped_is_not_judged_converging():
    s = load_scenario(DEFAULT).model_copy(update={"duration": 10.0})
    r = simulate(s, stop_requested=lambda: True)
    assert r.status == "aborted"
    assert judge(r, s, Tolerances(window=0.05)).verdict == "stopped"
