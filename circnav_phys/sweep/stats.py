"""Success rates of sweep rows with 95 % Wilson score intervals: the one statistic the
summary (:mod:`circnav_phys.sweep.report`) and the figures
(:mod:`circnav_phys.sweep.figures`) both report."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .spec import RUN_OUTCOMES

__all__ = ["rate", "split_by_admissible", "wilson"]

_Z95 = 1.959963984540054  # two-sided 95 % normal quantile, for Wilson intervals


def wilson(k: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval for k successes in n trials (95 % by default)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (0.0 if k == 0 else max(0.0, centre - half),
            1.0 if k == n else min(1.0, centre + half))


def _num(v: float) -> float | None:
    return v if math.isfinite(v) else None


def rate(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Success (converging) among the rows that ran, with a 95 % Wilson interval,
    and how the runs ended (``outcomes``: every run outcome, summing to ``n``)."""
    ran = [r for r in rows if r["outcome"] in RUN_OUTCOMES]
    k = sum(r["outcome"] == "converging" for r in ran)
    lo, hi = wilson(k, len(ran))
    return {"n": len(ran), "converging": k, "rate": _num(k / len(ran) if ran else math.nan),
            "ci95": [_num(lo), _num(hi)], "not_run": len(rows) - len(ran),
            "outcomes": {o: sum(r["outcome"] == o for r in ran) for o in RUN_OUTCOMES}}


def split_by_admissible(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """:func:`rate` of all rows, and of those whose start was inside / outside the
    admissible set (``circnav check`` at t = 0)."""
    return {"all": rate(rows),
            "inside_admissible": rate([r for r in rows if r.get("admissible") is True]),
            "outside_admissible": rate([r for r in rows if r.get("admissible") is False])}
