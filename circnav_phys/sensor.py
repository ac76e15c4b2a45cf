"""What an agent measures of the others (SPEC section 6).

``ideal`` reads the true state: exact range, bearing, subtended angle, heading, speed
and turn rate, so the laws can be verified independently of any sensor model. The
ray-cast model lives in :mod:`circnav_phys.raycast`; this module holds what both share:
who is within whose range (from a spatial query, never all pairs when many agents).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

__all__ = ["Measurement", "measure_ideal", "within_range"]

FloatArray = npt.NDArray[np.float64]

#: Up to this many present agents the candidate search is a dense distance matrix.
_DENSE_MAX = 64


class Measurement(NamedTuple):
    """One agent's measurement of another disk."""

    range: float
    """r_ij (m) = R_s / sin(alpha_ij / 2)."""
    bearing: float
    """lambda_ij (rad): direction of P_j - P_i."""
    alpha: float
    """Subtended angle alpha_ij (rad)."""


def measure_ideal(p_i: FloatArray, p_j: FloatArray, safety_radius: float) -> Measurement:
    """Exact measurement of disk j from the centre of disk i (eq:alpha_ij)."""
    dx, dy = float(p_j[0] - p_i[0]), float(p_j[1] - p_i[1])
    r = math.hypot(dx, dy)
    alpha = 2.0 * math.asin(min(1.0, safety_radius / r)) if r > 0 else math.pi
    return Measurement(r, math.atan2(dy, dx), alpha)


def within_range(
    pos: FloatArray, ranges: FloatArray, observers: Sequence[int]
) -> list[list[tuple[int, float]]]:
    """For each observer index, the ``(index, centre distance)`` of every other present
    agent whose centre lies within the observer's range (``inf`` for unlimited)."""
    n = len(pos)
    if n <= _DENSE_MAX:
        diff = pos[None, :, :] - pos[:, None, :]
        dist = np.hypot(diff[..., 0], diff[..., 1])
        out = []
        for i in observers:
            row = dist[i]
            near = np.flatnonzero(row <= ranges[i])
            out.append([(int(k), float(row[k])) for k in near if k != i])
        return out
    tree = cKDTree(pos)
    finite = np.isfinite(ranges)
    out = []
    for i in observers:
        if finite[i]:
            hits = tree.query_ball_point(pos[i], float(ranges[i]))
        else:
            hits = range(n)
        out.append([(int(k), float(math.dist(pos[i], pos[k]))) for k in hits if k != i])
    return out
