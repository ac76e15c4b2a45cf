"""tools/safety_report.py (issue 22): the aim counts the runs that start uncertified
apart from the others, and a measurement cut short says what it did not measure
instead of reporting it as zero."""

from __future__ import annotations

from typing import Any

from tests.paths import tool


def _tool() -> Any:
    return tool("safety_report")


def _row(i: int, config: str, outcome: str, certified: bool | None) -> dict[str, Any]:
    return {"name": f"basin/{i}", "config": config, "bound": 10.0, "outcome": outcome,
            "contacts": int(outcome == "contact"), "first_contact": None,
            "min_distance": 7.0, "status": "completed", "convergence": "converged",
            "radius_error": 0.1, "steps": 100, "active": 1, "infeasible": 0,
            "uncertified": 0 if certified else 1, "mean_change": 0.1, "max_change": 1.0,
            "first_infeasible": None, "configuration": config,
            "certified_start": certified}


def test_the_aim_counts_uncertified_starts_apart_and_names_what_was_not_measured():
    tool = _tool()
    rows = [_row(0, "backup", "contact", False), _row(1, "backup", "converging", True),
            _row(2, "backup", "contact", True), _row(0, "literal", "contact", None),
            _row(1, "literal", "converging", None), _row(2, "literal", "contact", None)]
    text = tool.build_report(rows, 3)
    aim = next(line for line in text.splitlines()
               if line.startswith("- bound 10 rad/s, backup"))
    assert "among the 2 runs that start certified: 1 (aim: 0, not met)" in aim
    assert "among the 1 that do not: 1" in aim
    assert "safe convergence 1/3" in aim
    assert "**Incomplete measurement.**" in text
    assert "cone, neighbours straight, bound 10 rad/s (0 of 3 samples)" in text
    assert "- bound 10 rad/s, cone, neighbours straight: not measured" in text
    assert "| Case 1, Table 1 verbatim | literal law | not measured |" in text
