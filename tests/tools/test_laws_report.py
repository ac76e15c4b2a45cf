"""tools/laws_report.py writes docs/laws.md's measured tables from compare rows, only
between its markers, and says so when the markers are missing (issue 25)."""

from __future__ import annotations

from typing import Any

import pytest

from circnav_phys.sweep.compare import compare_rows, load_compare
from tests.paths import ROOT, tool


def _tool() -> Any:
    return tool("laws_report")


def _row(outcome: str, contacts: int, d: float) -> dict[str, Any]:
    return {"outcome": outcome, "contacts": contacts, "min_distance": d}


def test_the_table_shows_the_rows_counts_and_wilson_intervals():
    rows = compare_rows({"a": [_row("converging", 0, 7.0), _row("contact", 2, 1.0),
                               _row("invalid", 0, None)]})
    text = "\n".join(_tool()._table("x.yaml", rows, 3))
    assert "| a | 2 | 1 | [0.095, 0.905] | 1 | [0.095, 0.905] | 1.00 / 4.00 |" in text
    assert "contact 1" in text  # the other outcomes are listed


def test_only_the_marked_section_is_replaced_and_missing_markers_are_an_error():
    tool = _tool()
    begin, end = tool._markers("quick")
    doc = f"intro\n{begin}\nold\n{end}\noutro\n"
    assert tool._replace(doc, "quick", "new\n") == f"intro\n{begin}\nnew\n{end}\noutro\n"
    with pytest.raises(SystemExit, match="no .*measured:full"):
        tool._replace(doc, "full", "x\n")


def test_docs_laws_md_has_both_sections_and_the_compare_files_load(tmp_path):
    doc = (ROOT / "docs" / "laws.md").read_text()
    tool = _tool()
    for kind in ("quick", "full"):
        for marker in tool._markers(kind):
            assert doc.count(marker) == 1
    for name in tool.COMPARES:
        _, loaded = load_compare(ROOT / "scenarios" / "compare" / name, tmp_path / name)
        assert len(loaded) >= 3
