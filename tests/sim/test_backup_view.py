"""Issue 22: the backup filter's view (``safety.range``). A pair whose backup barrier is
already negative when it comes into the filter's view is outside the certificate: the
run's summary says so (``certified_entries``), and the contact log fires. With the view
of the backup's reach (``range: auto``) the same run, the laws' sensing unchanged, keeps
every pair certified from the moment it is seen and has no contact."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from circnav_phys.scenario.model import ScenarioError, scenario_from_mapping
from circnav_phys.sim.world import simulate
from circnav_phys.sweep.outcome import run_sample
from circnav_phys.sweep.spec import Classify
from tests.conftest import HEAD_ON


def _pair(view: float | str | None = None, filtered: bool = True) -> dict[str, Any]:
    """Two agents at 40 m/s, 50 m apart, each on a constant turn that brings them into
    contact; ideal sensing within 15 m; the backup at W = 5 rad/s (its reach for the
    pair, r + 2 (v_i + v_j) / W = 6.12 + 32 = 38.12 m, is beyond the sensing range)."""
    data = copy.deepcopy(HEAD_ON)
    data["duration"] = 2.5
    data["sensor"] = {"model": "ideal", "range": 15.0}
    data["max_turn_rate"] = {"leader": 5.0, "follower": 5.0}
    data["agents"] = [
        {"id": 1, "role": "leader", "position": [0.0, 0.0], "speed": 40.0,
         "heading": 0.95, "law": "constant_turn", "turn_rate": -1.5},
        {"id": 2, "role": "leader", "position": [49.8, 5.6], "speed": 40.0,
         "heading": 0.55, "law": "constant_turn", "turn_rate": -2.3}]
    if filtered:
        data["safety"] = {"filter": "backup", "share": "half", "turn_rate": 5.0,
                          "range": view}
    return data


def _run(data: dict[str, Any]) -> Any:
    return simulate(scenario_from_mapping(data))


def test_the_pair_collides_without_a_filter():
    assert _run(_pair(filtered=False)).contacts


def test_a_pair_entering_the_sensors_view_uncertified_is_recorded_and_touches():
    r = _run(_pair())
    s = r.safety
    # certified at t = 0 (50 m apart, nothing sensed), not when the pair came into view
    assert s["certified_start"] and not s["certified_entries"]
    # one entry each: each agent sees the other come into view once, and it stays in
    # view (uncertified) up to the contact; an entry is counted when it enters, not at
    # every step it is there (the run has 5,000 filtered steps)
    assert s["uncertified_entries"] == 2 and s["view"] is None
    entry = s["first_uncertified_entry"]["t"]
    assert entry > 0.0
    first = [m for m in r.monitors if m.kind == "filter_uncertified"]
    assert first and first[0].t == pytest.approx(entry, abs=1e-9)
    assert "backup barrier h < 0" in first[0].detail and first[0].value <= 15.0
    assert r.contacts and r.contacts[0].start > entry  # the contact log fires, after it


def test_the_view_of_the_backups_reach_keeps_the_same_pair_certified_without_contact():
    r = _run(_pair("auto"))
    s = r.safety
    assert s["view"] == pytest.approx(6.12 + 2 * 80 / 5 + 80 * 0.001)
    assert s["certified_start"] and s["certified_entries"] and s["uncertified_entries"] == 0
    assert s["first_uncertified_entry"] is None
    assert s["uncertified_steps"] == 0 and s["infeasible_steps"] == 0
    assert s["active_steps"] > 0  # the filter did act
    assert not r.contacts and r.min_distance > 2 * r.safety_radius


def test_a_view_shorter_than_the_reach_is_as_uncertified_as_the_sensor():
    # the view replaces the sensor's sightings whatever its length: 15 m exactly is
    # the sensor's range here, and the pair enters it uncertified as before
    r = _run(_pair(15.0))
    assert r.safety["view"] == 15.0 and not r.safety["certified_entries"]
    assert r.contacts


def test_the_view_does_not_change_what_the_laws_sense():
    # a follower law reads its sensor: a scenario with a filter view of 40 m and a
    # sensor of 15 m gives the follower the same neighbour and readings as without the
    # view; checked on the recorded out-neighbours of the bundled head-on pair, which
    # starts 20 m apart (beyond the sensor), followed only once within 15 m
    data = copy.deepcopy(HEAD_ON)
    data["sensor"] = {"model": "ideal", "range": 15.0}
    data["max_turn_rate"] = {"leader": 10.0, "follower": 10.0}
    plain = _run({**data, "safety": {"filter": "backup", "share": "half"}})
    wide = _run({**data, "safety": {"filter": "backup", "share": "half", "range": 40.0}})
    assert wide.safety["view"] == 40.0
    n = min(plain.out_neighbour.shape[0], wide.out_neighbour.shape[0], 200)
    np.testing.assert_array_equal(plain.out_neighbour[:n], wide.out_neighbour[:n])
    assert (plain.out_neighbour[:n, 1] < 0).any()  # not seen at first: the sensor's range


def test_a_range_on_the_cone_filter_is_refused():
    data = copy.deepcopy(HEAD_ON)
    data["safety"] = {"filter": "cbf", "range": 20.0}
    with pytest.raises(ScenarioError) as err:
        scenario_from_mapping(data)
    assert any("safety.range is the backup filter's view" in i.message
               for i in err.value.issues)


def test_a_file_without_a_range_keeps_its_digest():
    data = copy.deepcopy(HEAD_ON)
    data["safety"] = {"filter": "backup", "share": "half", "turn_rate": 5.0}
    explicit = copy.deepcopy(data)
    explicit["safety"]["range"] = None
    assert (scenario_from_mapping(data).digest()
            == scenario_from_mapping(explicit).digest())
    explicit["safety"]["range"] = "auto"
    assert scenario_from_mapping(data).digest() != scenario_from_mapping(explicit).digest()


@pytest.mark.parametrize(("view", "entries"), [(None, False), ("auto", True)])
def test_the_sweep_row_records_whether_every_pair_entered_the_view_certified(view, entries):
    row = run_sample({"index": 0, "params": {}, "scenario": _pair(view),
                      "classify": Classify().model_dump(), "stop_on_contact": True})
    assert row["certified_start"] is True and row["certified_entries"] is entries
    assert (row["outcome"] == "contact") is not entries
    assert ("run:backup_reach" in row["failed_conditions"]) is not entries
