"""Issue 22: `circnav check` says when the backup filter's view (``safety.range``, else
the sensing range) is shorter than the backup's reach (h >= d - r - 2 (v_i + v_j) / W):
the certificate then does not hold for pairs entering the view."""

from __future__ import annotations

import pytest

from circnav_phys.analysis.checks import check_scenario
from circnav_phys.scenario.model import load_scenario
from tests.paths import ROOT


def _reach(sensing: float, view: float | str | None) -> dict:
    s = load_scenario(ROOT / "scenarios/paper/case1_admissible.yaml").with_({
        "safety": {"filter": "backup", "turn_rate": 10.0, "range": view},
        "sensor": {"model": "ideal", "range": sensing}})
    return next(c for c in check_scenario(s)["run_conditions"] if c["name"] == "backup_reach")


@pytest.mark.parametrize(("sensing", "view", "holds"), [
    (15.0, None, False), (25.0, None, True),  # the sensor's sightings: its range
    (15.0, "auto", True), (15.0, 25.0, True),  # a view of the reach, sensing unchanged
    (25.0, 15.0, False)])  # the view, not the sensor, is what the filter sees
def test_the_backup_reach_is_checked_against_the_filters_view(sensing, view, holds):
    cond = _reach(sensing, view)
    # the fastest pair, 36 and 40 m/s at W = 10 rad/s: 6.12 + 2 * 76 / 10 = 21.32 m
    assert cond["holds"] is holds and cond["values"]["required"] == pytest.approx(21.32)
    assert holds or "set safety.range: auto" in cond["hint"]


def test_auto_is_the_reach_and_one_steps_closing():
    assert _reach(15.0, "auto")["values"]["view"] == pytest.approx(21.32 + 76 * 0.001)


def test_the_cone_filter_has_no_reach_condition():
    s = load_scenario(ROOT / "scenarios/paper/case1_admissible.yaml").with_({
        "safety": {"filter": "cbf"}})
    assert not [c for c in check_scenario(s)["run_conditions"] if c["name"] == "backup_reach"]
