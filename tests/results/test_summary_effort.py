"""summary.json carries each agent's turn-rate effort (issue 25's ``RunResult.effort``;
issue 21's closing note: it was not written): ``agents.<id>.effort`` with ``abs_u``
(rad), ``u_squared`` (rad^2/s) and ``time`` (s). Hand-checkable: a constant -0.4 rad/s
for 3 s is 1.2 rad and 0.48 rad^2/s. A saved result reopens with it, and a summary.json
written before the key existed (no ``effort``) still reopens, with no effort (not made
up)."""

from __future__ import annotations

import json

import pytest
import yaml

import circnav_phys as cn
from circnav_phys.results.summary import summary_dict
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.records import Effort
from tests.paths import ROOT

LONE = yaml.safe_load((ROOT / "scenarios" / "examples" / "lone_leader.yaml").read_text())


def _turning(duration: float = 3.0) -> cn.Scenario:
    data = {**LONE, "duration": duration}
    data["agents"] = [{**LONE["agents"][0], "law": "constant_turn", "turn_rate": -0.4}]
    return scenario_from_mapping(data)


def test_summary_json_holds_each_agents_effort_as_integrated_over_every_step():
    s = _turning()
    r = cn.run(s)
    (aid,) = r.record.effort
    effort = r.summary["agents"][str(aid)]["effort"]
    assert effort == {"abs_u": pytest.approx(1.2, rel=1e-12),
                      "u_squared": pytest.approx(0.48, rel=1e-12),
                      "time": pytest.approx(3.0, rel=1e-12)}
    assert effort == r.record.effort[aid]._asdict()  # the record's numbers, as written
    # the opposite: a producer with no effort record writes no key (none made up)
    bare = summary_dict(r.record.__class__(**{**r.record.__dict__, "effort": {}}), "t", s)
    assert "effort" not in bare["agents"][str(aid)]


def test_a_saved_run_reopens_with_its_effort_and_an_older_file_without_it(tmp_path):
    s = _turning(1.0)
    r = cn.run(s)
    r.save(tmp_path / "a", figures=False)
    back = cn.Result.load(tmp_path / "a", s)
    assert dict(back.record.effort) == dict(r.record.effort)
    assert all(isinstance(e, Effort) for e in back.record.effort.values())
    # a summary.json from before the key: it reopens, and its effort is empty
    path = tmp_path / "a" / "summary.json"
    old = json.loads(path.read_text())
    for entry in old["agents"].values():
        del entry["effort"]
    path.write_text(json.dumps(old, indent=2) + "\n")
    older = cn.Result.load(tmp_path / "a", s)
    assert older.record.effort == {} and older.summary == old
    assert older.verdict == r.verdict
