"""A sweep's success rates and their intervals, against values computed by hand.

``converging / runs``, where runs exclude ``invalid`` and ``error`` samples (they are
not runs of the law) and include ``singular_passage`` and ``slow_escape`` (runs of the
law that did not succeed, whatever their final state), with 95 % Wilson score
intervals; overall, per level, and split inside / outside the admissible set. The table
is synthetic, so every number below is known in advance: the Wilson bounds were
computed from the textbook formula (centre +- half-width, z = 1.96) to four decimals and
are cross-checked here against an implementation written apart from the package.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from circnav_phys.sweep import load_sweep
from circnav_phys.sweep.report import write_outputs
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"
Z = 1.959963984540054


def _textbook_wilson(k: int, n: int) -> tuple[float, float]:
    p = k / n
    den = 1 + Z * Z / n
    centre = (p + Z * Z / (2 * n)) / den
    half = Z / den * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n))
    return centre - half, centre + half


# (mu, outcome, admissible): 19 rows, of which 15 are runs of the law.
ROWS_SPEC = [
    (0.5, "converging", True), (0.5, "converging", True),
    (0.5, "converging", False), (0.5, "contact", True),
    (0.5, "invalid", None), (0.5, "invalid", None), (0.5, "error", None),
    (0.5, "singular_passage", True), (0.5, "slow_escape", False),
    (1.0, "converging", True), (1.0, "converging", False),
    (1.0, "contact", True), (1.0, "contact", True), (1.0, "diverged", False),
    (1.0, "not_converged", True), (1.0, "error", True),
    (1.0, "singular_passage", True), (1.0, "slow_escape", True),
    (1.0, "singular_passage", False),
]

#: (converging, runs, Wilson 95 % low, high), computed by hand from ROWS_SPEC:
#: mu = 0.5 has 6 runs (3 converging, a contact, a singular passage, a slow
#: escape), mu = 1.0 has 9 (2 converging); inside the admissible set 10 runs
#: (3 converging), outside 5 (2).
EXPECTED = {
    "all": (5, 15, 0.1518, 0.5829),
    "mu=0.5": (3, 6, 0.1876, 0.8124),
    "mu=1.0": (2, 9, 0.0632, 0.5474),
    "inside_admissible": (3, 10, 0.1078, 0.6032),
    "outside_admissible": (2, 5, 0.1176, 0.7693),
}


def _rows() -> list[dict[str, Any]]:
    return [{"index": i, "outcome": outcome, "message": "", "param:follower_gains.mu": mu,
             "admissible": admissible, "wall_time": 0.1}
            for i, (mu, outcome, admissible) in enumerate(ROWS_SPEC)]


def _summary(tmp_path: Path) -> dict[str, Any]:
    spec = tmp_path / "sweep.yaml"
    spec.write_text(yaml.safe_dump({"base": str(CASE1), "samples": len(ROWS_SPEC),
                                    "vary": {"follower_gains.mu": {"grid": [0.5, 1.0]}}}))
    sweep = load_sweep(spec)
    out = tmp_path / "out"
    out.mkdir()
    write_outputs(sweep, out, _rows(), complete=True, figures=False, execution={})
    return json.loads((out / "sweep_summary.json").read_text())


def test_the_hand_computed_values_are_wilson_intervals():
    for k, n, lo, hi in EXPECTED.values():
        assert _textbook_wilson(k, n) == pytest.approx((lo, hi), abs=5e-5)


def _check(entry: dict[str, Any], expected: tuple[int, int, float, float]) -> None:
    k, n, lo, hi = expected
    assert entry["converging"] == k
    assert entry["n"] == n
    assert entry["rate"] == pytest.approx(k / n, abs=1e-12)
    assert entry["ci95"] == pytest.approx([lo, hi], abs=5e-5)


def test_rates_exclude_invalid_and_error_samples_from_the_runs(tmp_path):
    summary = _summary(tmp_path)
    assert summary["outcomes"] == {"converging": 5, "contact": 3, "diverged": 1,
                                   "singular_passage": 3, "slow_escape": 2,
                                   "not_converged": 1, "not_judged": 0, "error": 2,
                                   "invalid": 2}
    success = summary["success"]
    _check(success["all"], EXPECTED["all"])
    assert success["all"]["not_run"] == 4
    # every run is counted in exactly one run outcome; a singular passage is a run that
    # failed, not a run left out
    assert success["all"]["outcomes"] == {"converging": 5, "contact": 3, "diverged": 1,
                                          "singular_passage": 3, "slow_escape": 2,
                                          "not_converged": 1, "not_judged": 0}
    assert success["inside_admissible"]["outcomes"]["singular_passage"] == 2
    _check(success["inside_admissible"], EXPECTED["inside_admissible"])
    _check(success["outside_admissible"], EXPECTED["outside_admissible"])
    levels = {entry["value"]: entry for entry in summary["by_level"]["follower_gains.mu"]}
    _check(levels[0.5]["all"], EXPECTED["mu=0.5"])
    _check(levels[1.0]["all"], EXPECTED["mu=1.0"])
