"""Issue 25's comparison columns, each against a case whose value is known by hand: the
turn-rate effort of a constant turn, the time to converge against the full trajectory,
the safety filter's counts against summary.json, and the per-law aggregates of
:func:`~circnav_phys.sweep.compare.compare_rows` on rows written out here."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
import yaml

from circnav_phys.analysis.convergence import Tolerances
from circnav_phys.analysis.settling import settling_time, time_to_converge
from circnav_phys.results.summary import summary_dict
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.world import simulate
from circnav_phys.sweep.compare import compare_rows
from circnav_phys.sweep.outcome import EXTRA_COLUMNS, run_sample
from circnav_phys.sweep.spec import Classify
from tests.paths import ROOT

LONE = yaml.safe_load((ROOT / "scenarios" / "examples" / "lone_leader.yaml").read_text())
HEAD_ON = yaml.safe_load((ROOT / "scenarios" / "examples" / "head_on.yaml").read_text())


def _job(scenario: dict[str, Any], **classify: Any) -> dict[str, Any]:
    return {"index": 0, "params": {}, "scenario": scenario, "stop_on_contact": False,
            "classify": Classify.model_validate(classify).model_dump()}


def test_settling_time_is_the_first_sample_after_the_last_one_outside():
    t = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    assert settling_time(t, np.array([1.0, 0.5, 0.01, 0.2, 0.01]), 0.05) == 0.5
    assert settling_time(t, np.array([1.0, 0.01, 0.01, 0.01, 0.01]), 0.05) == 0.2
    assert settling_time(t, np.full(5, 0.01), 0.05) == 0.1  # never outside: the first
    assert settling_time(t, np.array([0.01, 0.01, 0.01, 0.01, 1.0]), 0.05) is None
    assert settling_time(t, np.array([0.01, math.nan, 0.01, 0.01, 0.01]), 0.05) == 0.3


def test_the_effort_of_a_constant_turn_is_its_rate_and_its_square():
    s = copy.deepcopy(LONE)
    s["duration"] = 3.0
    s["agents"][0].update(law="constant_turn", turn_rate=-0.4)
    row = run_sample(_job(s))
    assert row["effort_mean_abs_u"] == pytest.approx(0.4, rel=1e-12)
    assert row["effort_mean_u2"] == pytest.approx(0.16, rel=1e-12)
    r = simulate(scenario_from_mapping(s))
    (effort,) = r.effort.values()
    assert effort.time == pytest.approx(3.0, rel=1e-12)  # every step, not the frames
    assert effort.abs_u == pytest.approx(1.2, rel=1e-12)
    assert effort.u_squared == pytest.approx(0.48, rel=1e-12)


def test_time_to_converge_agrees_with_the_full_trajectory_and_needs_the_whole_tail():
    """Control: the same run recorded at every step gives the last time the radius error
    was outside 5 cm; the tail's answer is within one tail sample (0.05 s) after it."""
    s = copy.deepcopy(LONE)
    s.update(duration=20.0, recording={"tail": 1e12, "every": 1})
    s["agents"][0].update(law="gvf_circle", position=[16.0, 3.0], heading=2.0)
    r = simulate(scenario_from_mapping(s))
    tol = Tolerances(radius=0.05, turn_rate=0.02)
    t_star = time_to_converge(r, tol, 1e12)
    err = np.abs(np.hypot(r.x[:, 0], r.y[:, 0]) - 10.0)
    outside = np.flatnonzero(err > 0.05)
    t_full = float(r.t[outside[-1] + 1])
    assert t_star is not None and 2.0 < t_full <= t_star <= t_full + 0.05 + 1e-9
    assert time_to_converge(r, tol._replace(radius=0.5), 1e12) < t_star  # looser: earlier
    assert time_to_converge(r, tol, 5.0) is None  # a 5 s tail does not reach t = 0
    s["recording"] = {"tail": 5.0}
    short = run_sample(_job(s, radius_tolerance=0.05, turn_rate_tolerance=0.02))
    assert short["outcome"] == "converging" and short["time_to_converge"] is None
    s["recording"] = {"tail": 1e12}
    row = run_sample(_job(s, radius_tolerance=0.05, turn_rate_tolerance=0.02))
    assert row["time_to_converge"] == pytest.approx(t_star)
    # the whole-run tail compare keeps changes nothing else in the row
    same = {k for k in row if k not in ("time_to_converge", "wall_time")}
    assert {k: row[k] for k in same} == {k: short[k] for k in same}


def test_the_filter_columns_are_summary_json_s_counts_and_empty_without_a_filter():
    s = copy.deepcopy(HEAD_ON)
    s["duration"] = 1.0
    row = run_sample(_job(s))
    assert [row[f"filter_{k}"] for k in ("steps", "active_steps", "infeasible_steps",
                                         "uncertified_steps")] == [None] * 4
    s["safety"] = {"filter": "cbf"}
    s["max_turn_rate"] = {"leader": 3.0, "follower": 3.0}
    row = run_sample(_job(s))
    safety = summary_dict(simulate(scenario_from_mapping(s)), "x",
                          scenario_from_mapping(s))["safety"]
    counts = [safety[k] for k in ("active_steps", "infeasible_steps", "uncertified_steps")]
    assert len(set(counts)) == 3 and min(counts) > 0  # a swap of two would show
    for k in ("steps", "active_steps", "infeasible_steps", "uncertified_steps"):
        assert row[f"filter_{k}"] == safety[k]
    assert row["filter_steps"] == 2 * 1000  # two filtered agents, every step


def _row(outcome: str, **kw: Any) -> dict[str, Any]:
    base = {"outcome": outcome, "contacts": 0, "min_distance": 7.0,
            **dict.fromkeys(EXTRA_COLUMNS), "certified_start": None}
    return {**base, **kw}


def test_compare_rows_aggregates_the_columns_as_stated():
    rows = [_row("converging", time_to_converge=2.0, effort_mean_abs_u=1.0,
                 effort_mean_u2=2.0, filter_steps=100, filter_active_steps=10,
                 filter_infeasible_steps=0, filter_uncertified_steps=5,
                 certified_start=True),
            _row("converging", time_to_converge=4.0, effort_mean_abs_u=3.0,
                 effort_mean_u2=10.0, filter_steps=300, filter_active_steps=30,
                 filter_infeasible_steps=4, filter_uncertified_steps=0,
                 certified_start=False),
            _row("converging", time_to_converge=9.0, effort_mean_abs_u=2.0,
                 effort_mean_u2=3.0, filter_steps=100, filter_active_steps=0,
                 filter_infeasible_steps=0, filter_uncertified_steps=0,
                 certified_start=True),
            _row("contact", contacts=1, time_to_converge=None, effort_mean_abs_u=6.0,
                 effort_mean_u2=40.0, filter_steps=500, filter_active_steps=60,
                 filter_infeasible_steps=6, filter_uncertified_steps=15,
                 certified_start=False),
            _row("invalid", effort_mean_abs_u=1e9, filter_steps=10 ** 6,
                 filter_active_steps=10 ** 6)]  # not a run: counts nowhere
    (row,) = compare_rows({"a+cbf": rows}, {"a+cbf": "cbf"})
    assert row["filter"] == "cbf" and row["n"] == 4 and row["not_run"] == 1
    assert (row["time_to_converge_n"], row["time_to_converge_median"],
            row["time_to_converge_max"]) == (3, 4.0, 9.0)
    assert row["effort_mean_abs_u"] == pytest.approx((1 + 3 + 2 + 6) / 4)
    assert row["effort_mean_u2"] == pytest.approx((2 + 10 + 3 + 40) / 4)
    assert row["filter_agent_steps"] == 1000
    assert row["filter_active_share"] == pytest.approx(100 / 1000)
    assert row["filter_infeasible_share"] == pytest.approx(10 / 1000)
    assert row["filter_uncertified_share"] == pytest.approx(20 / 1000)
    assert row["filter_uncertified_starts"] == 2
    (plain,) = compare_rows({"a": [_row("converging", effort_mean_abs_u=1.0)]})
    assert plain["filter"] == "-" and plain["filter_active_share"] is None
    assert plain["filter_uncertified_starts"] is None
    assert plain["time_to_converge_median"] is None and plain["time_to_converge_n"] == 0
