"""Scenario files fail loudly and precisely, naming the YAML path of each problem."""

from __future__ import annotations

import copy

import pytest
import yaml

from circnav_phys.scenario import ScenarioError, parse_scenario, scenario_from_mapping
from tests.conftest import HEAD_ON


def _issues(data) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as info:
        scenario_from_mapping(data)
    return [(i.path, i.message) for i in info.value.issues]


def _with(path: str, value):
    """HEAD_ON with the value at a dotted/indexed path replaced (None deletes it)."""
    data = copy.deepcopy(HEAD_ON)
    node = data
    keys = path.replace("[", ".").replace("]", "").split(".")
    for key in keys[:-1]:
        node = node[int(key)] if key.isdigit() else node[key]
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    elif last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return data


_DELETE = object()


def test_the_issue_example_is_valid():
    s = scenario_from_mapping(HEAD_ON)
    assert s.n_steps == 2000
    assert [a.id for a in s.agents] == [1, 2]


@pytest.mark.parametrize(
    ("path", "value", "expected_path", "fragment"),
    [
        ("agents[1].speed", 0.0, "agents[1].speed", "must be > 0"),
        ("agents[1].speed", -5.0, "agents[1].speed", "must be > 0"),
        ("agents[0].speed", "30", "agents[0].speed", "must be a number"),
        ("agents[0].speed", float("nan"), "agents[0].speed", "finite"),
        ("agents[0].heading", float("inf"), "agents[0].heading", "finite"),
        ("dt", 0.0, "dt", "must be > 0"),
        ("dt", -0.001, "dt", "must be > 0"),
        ("duration", 0.0, "duration", "must be > 0"),
        ("duration", -1.0, "duration", "must be > 0"),
        ("safety_radius", -3.0, "safety_radius", "must be > 0"),
        ("name", _DELETE, "name", "is required"),
        ("agents[1].id", 1, "agents[1].id", "duplicate id 1"),
        ("agents[1].position", [-5.0, 0.0], "agents[1].position", "overlaps agents[0]"),
        ("agents[0].law", "papr", "agents[0].law", "did you mean 'paper'"),
        ("agents[0].role", "captain", "agents[0].role", "must be one of"),
        ("physics.contact", "bouncy", "physics.contact", "must be one of"),
        ("topology", "ring", "topology", "must be one of"),
        ("agents[0].position", [1.0], "agents[0].position", "at least 2"),
        ("agents", [], "agents", "at least 1"),
        ("dt", 3.0, "dt", "must be <= duration"),
    ],
)
def test_each_bad_value_is_reported_at_its_path(path, value, expected_path, fragment):
    issues = _issues(_with(path, value))
    assert any(p == expected_path and fragment in m for p, m in issues), issues


def test_misspelt_keys_get_a_suggestion_at_every_level():
    data = copy.deepcopy(HEAD_ON)
    data["duraton"] = data.pop("duration")
    data["agents"][1]["sped"] = data["agents"][1].pop("speed")
    data["physics"]["contcat"] = "record"
    issues = dict(_issues(data))
    assert "did you mean 'duration'" in issues["duraton"]
    assert "did you mean 'speed'" in issues["agents[1].sped"]
    assert "did you mean 'contact'" in issues["physics.contcat"]
    assert "is required" in issues["duration"]


def test_constant_turn_needs_its_turn_rate():
    issues = _issues(_with("agents[0].turn_rate", _DELETE))
    assert ("agents[0].turn_rate", "is required by law 'constant_turn'") in issues


def test_unknown_per_agent_gain_names_its_path():
    issues = _issues(_with("agents[1].gains", {"kapa": 1.0}))
    assert any(p == "agents[1].gains.kapa" and "did you mean 'kappa'" in m for p, m in issues)


def test_yaml_syntax_error_reports_line_and_column():
    text = "name: x\nduration: 2.0\nagents: [\n  {id: 1\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert "line" in str(info.value) and "column" in str(info.value)


def test_duplicate_yaml_keys_are_refused_not_silently_merged():
    text = yaml.safe_dump(HEAD_ON) + "dt: 0.5\n"
    with pytest.raises(ScenarioError, match="duplicate key 'dt'"):
        parse_scenario(text)


def test_a_non_mapping_document_is_refused():
    with pytest.raises(ScenarioError, match="must be a mapping"):
        parse_scenario("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="empty"):
        parse_scenario("")


def test_events_are_checked_against_the_run():
    data = copy.deepcopy(HEAD_ON)
    data["events"] = [{"time": 5.0, "remove": 2}, {"time": 1.0, "remove": 7},
                      {"time": 0.5, "remove": 1}, {"time": 0.6, "remove": 1}]
    issues = dict(_issues(data))
    assert "after the end of the run" in issues["events[0].time"]
    assert "unknown agent id 7" in issues["events[1].remove"]
    assert "not present" in issues["events[3].remove"]


def test_all_problems_are_reported_together():
    data = copy.deepcopy(HEAD_ON)
    data["dt"] = -1.0
    data["agents"][0]["speed"] = 0.0
    paths = [p for p, _ in _issues(data)]
    assert "dt" in paths and "agents[0].speed" in paths
