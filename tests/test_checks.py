"""``circnav check``: each theorem condition at t = 0, with values and pass/fail."""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import pytest
import yaml

from circnav_phys.checks import check_scenario
from circnav_phys.cli import main
from circnav_phys.scenario import scenario_from_mapping

TABLE_1 = {
    "name": "table-1", "duration": 1.0, "dt": 0.001,
    "follower_gains": {"mu": 0.5, "kappa": 2.0, "eta": 0.65, "oplus": 2.0, "e1_bar": 0.8},
    "agents": [
        {"id": 1, "role": "leader", "position": [8, 0], "speed": 28, "heading": -2.44,
         "radius": 8},
        {"id": 2, "role": "follower", "position": [5.1, -5.6], "speed": 32, "heading": -1.48},
        {"id": 3, "role": "follower", "position": [-2, -8.3], "speed": 36, "heading": 0.61},
        {"id": 4, "role": "follower", "position": [-9.4, -4.5], "speed": 40, "heading": -1.19},
    ],
}


def _default_path():
    """A fixed near-formation scenario (every counted condition holds at t = 0)."""
    return str(Path(__file__).parent / "data" / "near_formation.yaml")


def _conditions(report, agent):
    ag = next(a for a in report["agents"] if a["id"] == agent)
    return {c["name"]: c for c in ag["conditions"]}


def test_near_formation_scenario_satisfies_every_counted_condition(capsys):
    assert main(["check", _default_path()]) == 0
    assert "all conditions hold" in capsys.readouterr().out


def test_bundled_default_scenario_satisfies_every_counted_condition(capsys):
    default = str(resources.files("circnav_phys").joinpath("data/default.yaml"))
    assert main(["check", default]) == 0


def test_table_1_fails_and_names_follower_2s_barrier(capsys, tmp_path):
    path = tmp_path / "t1.yaml"
    path.write_text(yaml.safe_dump(TABLE_1))
    assert main(["check", str(path), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["all_hold"] is False
    z2 = _conditions(report, 2)["z2_inside_barrier"]
    assert z2["holds"] is False
    assert z2["values"]["z2"] == pytest.approx(2.573, abs=1e-3)  # SPEC 7: e2 = 2.57 rad
    assert [a["out_neighbour"] for a in report["agents"]] == [None, 1, 2, 3]


def test_invalid_file_exits_2(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\n")
    assert main(["check", str(path)]) == 2


def test_derived_e2_bar_matches_the_formation_and_a_hand_set_one_is_reported():
    s = scenario_from_mapping(yaml.safe_load(open(_default_path())))
    cond = _conditions(check_scenario(s), 2)["e2_bar_consistent"]
    assert cond["holds"] is True
    data = yaml.safe_load(open(_default_path()))
    data["agents"][1]["gains"] = {"e2_bar": 0.3}
    cond = _conditions(check_scenario(scenario_from_mapping(data)), 2)["e2_bar_consistent"]
    assert cond["holds"] is False and cond["values"]["derived"] == pytest.approx(0.5564,
                                                                                 abs=1e-4)


def test_both_alpha_bar_definitions_are_reported():
    s = scenario_from_mapping(yaml.safe_load(open(_default_path())))
    c = _conditions(check_scenario(s), 2)
    assert c["eta_below_alpha_bar_kinematic"]["values"]["alpha_bar"] == pytest.approx(
        math.acos(28 / 32))
    assert c["eta_below_alpha_bar_kinematic"]["counted"] is False
    assert c["eta_below_alpha_bar_geometric"]["counted"] is True


def test_leader_conditions_and_interval_separation():
    data = {"name": "two-leaders", "duration": 1.0, "dt": 0.001,
            "leader_radius_rule": {"a": 0.36, "b": 1.039},
            "agents": [
                {"id": 1, "role": "leader", "position": [-20.4, 0], "speed": 28,
                 "heading": -1.56},
                {"id": 2, "role": "leader", "position": [9.35, 0], "speed": 32,
                 "heading": -1.58}]}
    report = check_scenario(scenario_from_mapping(data))
    pair = report["leader_pairs"][0]
    assert pair["name"] == "leader_intervals_1_2"
    c1, c2 = _conditions(report, 1), _conditions(report, 2)
    assert c1["radius"]["values"]["radius"] == pytest.approx(20.0, abs=0.02)
    # Table 2's leader 2 heads clockwise (-1.58) but circulates anticlockwise: phi~(0) is
    # near pi, T_phi is long and its radial interval swallows leader 1's.
    assert c2["finite_time_bound"]["values"]["T_phi"] > c1["finite_time_bound"]["values"][
        "T_phi"]
    assert c2["radial_interval"]["values"]["low"] < 0
    assert pair["holds"] is False and pair["values"]["distance"] == 0.0
    data["agents"][0]["position"] = [-60.0, 0.0]
    far = check_scenario(scenario_from_mapping(data))["leader_pairs"][0]
    assert far["holds"] is True and far["values"]["distance"] > 6.0


def test_a_follower_without_a_path_to_a_leader_fails_assumption_1():
    data = yaml.safe_load(open(_default_path()))
    data["agents"] = data["agents"][1:]  # no leader left
    c = _conditions(check_scenario(scenario_from_mapping(data)), 3)
    assert c["path_to_leader"]["holds"] is False


@pytest.mark.parametrize(("v_i", "v_j"), [(32, 28), (36, 32), (40, 36)])
def test_kinematic_alpha_bar_is_infeasible_for_table_1_speeds(v_i, v_j):
    """Why eta < arccos(v_j/v_i) is reported but not counted: with v_i > v_j no phase
    offset e1_bar gives |e2_bar| < arccos(v_j/v_i), so no eta can satisfy both
    |e2_bar| < eta and eta < alpha_bar_kinematic (docs/conditions.md)."""
    import numpy as np

    from circnav_phys.follower import alpha_bar_kinematic, derived_e2_bar

    rho = v_i / v_j
    e1 = np.linspace(-math.pi, math.pi, 20001)[1:-1]
    e1 = e1[np.abs(e1) > 1e-6]
    e2 = np.array([abs(derived_e2_bar(rho, x, 1)) for x in e1])
    assert e2.min() > alpha_bar_kinematic(v_i, v_j)
