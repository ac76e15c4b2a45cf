"""tools/safety_report.py (issue 22): the aim counts the runs that start uncertified,
and those in which a pair entered the filter's view uncertified, apart from the others;
rows measured before entries were recorded say so; and a measurement cut short says
what it did not measure instead of reporting it as zero."""

from __future__ import annotations

from typing import Any

from tests.paths import tool


def _tool() -> Any:
    return tool("safety_report")


def _row(i: int, config: str, outcome: str, certified: bool | None,
         entries: bool | None = None) -> dict[str, Any]:
    row = {"name": f"basin/{i}", "config": config, "bound": 10.0, "outcome": outcome,
            "contacts": int(outcome == "contact"), "first_contact": None,
            "min_distance": 7.0, "status": "completed", "convergence": "converged",
            "radius_error": 0.1, "steps": 100, "active": 1, "infeasible": 0,
            "uncertified": 0 if certified else 1, "mean_change": 0.1, "max_change": 1.0,
            "first_infeasible": None, "configuration": config,
            "certified_start": certified}
    if entries is not None:
        row["certified_entries"] = entries
    return row


def test_the_aim_counts_uncertified_starts_apart_and_names_what_was_not_measured():
    tool = _tool()
    rows = [_row(0, "backup", "contact", False), _row(1, "backup", "converging", True),
            _row(2, "backup", "contact", True), _row(0, "literal", "contact", None),
            _row(1, "literal", "converging", None), _row(2, "literal", "contact", None)]
    text = tool.build_report(rows, 3)
    aim = next(line for line in text.splitlines()
               if line.startswith("- bound 10 rad/s, backup"))
    assert "among the 2 runs that start certified: 1 (not 0)" in aim
    assert "stay certified" not in aim  # rows without certified_entries
    assert "| runs staying certified (every pair h >= 0 when it entered the filter's" in text
    assert "| not recorded |" in text
    assert "among the 1 that do not: 1" in aim
    assert "safe convergence 1/3" in aim
    assert "**Incomplete measurement.**" in text
    assert "cone, neighbours straight, bound 10 rad/s (0 of 3 samples)" in text
    assert "- bound 10 rad/s, cone, neighbours straight: not measured" in text
    assert "| Case 1, Table 1 verbatim | literal law | not measured |" in text


def test_the_aim_counts_runs_whose_pairs_entered_the_view_uncertified_apart():
    tool = _tool()
    rows = [_row(0, "view", "contact", True, False),
            _row(1, "view", "converging", True, True),
            _row(2, "view", "not_converged", True, True),
            _row(3, "view", "contact", False, False)]
    rows += [_row(i, "literal", "contact", None) for i in range(4)]
    aim = next(line for line in tool.build_report(rows, 4).splitlines()
               if line.startswith("- bound 10 rad/s, backup as before, view auto"))
    assert "among the 3 runs that start certified: 1 (not 0)" in aim
    assert ("among the 2 that also stay certified (every pair h >= 0 when it entered the"
            " filter's view): 0 (aim: 0, met), among the 2 that do not: 2") in aim
    rows[1]["outcome"] = "contact"
    aim = next(line for line in tool.build_report(rows, 4).splitlines()
               if line.startswith("- bound 10 rad/s, backup as before, view auto"))
    assert "stay certified (every pair h >= 0 when it entered the filter's view): 1 (aim:" \
        " 0, not met)" in aim


def test_the_control_pairs_the_backups_contacts_with_the_view_of_its_reach():
    tool = _tool()
    rows = [_row(0, "backup", "contact", True, False), _row(1, "backup", "contact", True, True),
            _row(2, "backup", "contact", False, False), _row(3, "backup", "converging", True, True),
            _row(0, "view", "converging", True, True), _row(1, "view", "contact", True, True),
            _row(2, "view", "contact", False, False), _row(3, "view", "converging", True, True)]
    rows[0].update(first_uncertified_entry=6.2, first_contact=6.5)
    rows[1].update(first_uncertified_entry=None, first_contact=3.0)
    line = next(line for line in tool.build_report(rows, 4).splitlines()
                if line.startswith("- Control (bound 10 rad/s)"))
    assert "of the 2 runs of backup, right at 10 rad/s, half shares that start" in line
    assert "1 had a pair enter the filter's view with h < 0 at or before" in line
    assert line.endswith("view auto: contact 1, converging 1.")
