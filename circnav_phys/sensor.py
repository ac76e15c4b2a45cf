"""What an agent measures of the others (SPEC section 6).

Two models, chosen by ``sensor.model``:

- ``ideal`` reads the true geometry: every agent whose *centre* is within the observer's
  range, with the exact range, bearing and subtended angle ``2 asin(R_s / r)``. It lets
  the laws be verified independently of any sensor.
- ``raycast`` reports what rays against the disks see (:mod:`circnav_phys.raycast`):
  every disk with some visible part within range, its *visible* subtended angle, the
  bisector of the visible edges as the bearing, and the range inferred from the angle,
  ``R_s / sin(alpha / 2)``. A partly occluded or range-clipped disk therefore shows a
  smaller angle and a larger range than its true ones; that is the honest behaviour of
  such a sensor, and it is flagged. Gaussian noise (``bearing_noise``,
  ``alpha_noise``) is added to each sighting from the one generator the world holds.

Candidates come from a spatial query (:func:`candidates`), never all pairs once there
are many agents, so a sensing sample costs O(N M) for M candidates per agent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from .angles import wrap, wrap_array
from .raycast import sense_disks_batch
from .scenario import Sensor

__all__ = ["Measurement", "RateEstimator", "Reading", "Scanner", "candidates", "measure_ideal",
           "within_range"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]
BoolArray = npt.NDArray[np.bool_]

#: Up to this many present agents the candidate search is a dense distance matrix
#: (cheaper than building a k-d tree); beyond it a cKDTree is built per sample.
_DENSE_MAX = 64
#: With unlimited range and many agents, candidates are this many nearest centres
#: (*choice*): listing everyone would make each sample O(N^2), and the nearest disk is
#: always at least partly visible, so the largest sensed angle is among the nearest few.
_UNLIMITED_K = 32
#: Observers per ray-casting batch (*choice*): large enough that numpy's per-call
#: overhead is shared (~7 us per agent), small enough to bound the batch's memory.
_CHUNK = 256
#: Noisy subtended angles are clipped to [_ALPHA_MIN, pi] so the inferred range stays
#: finite and positive.
_ALPHA_MIN = 1e-9


class Measurement(NamedTuple):
    """One agent's measurement of another disk."""

    range: float
    """r_ij (m) = R_s / sin(alpha_ij / 2)."""
    bearing: float
    """lambda_ij (rad): direction of P_j - P_i."""
    alpha: float
    """Subtended angle alpha_ij (rad)."""


class Reading(NamedTuple):
    """One sighting at a sensing sample, as the sensor reports it."""

    range: float
    """Inferred range R_s / sin(alpha / 2) (m)."""
    bearing: float
    """Bearing (rad, world frame, wrapped to (-pi, pi])."""
    alpha: float
    """Subtended angle (rad); raycast: the visible part, with noise."""
    occluded: bool
    """Part of the disk is hidden by a nearer one (raycast only)."""
    clipped: bool
    """Part of the disk lies beyond the sensing range (raycast only)."""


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
    obs = np.asarray(observers, dtype=np.intp)
    idx, valid = candidates(pos, ranges[obs], obs)
    out = []
    for b, i in enumerate(obs):
        ks = idx[b][valid[b]]
        d = np.hypot(*(pos[ks] - pos[i]).T)
        keep = d <= ranges[i]
        out.append([(int(k), float(x)) for k, x in zip(ks[keep], d[keep], strict=True)])
    return out


def candidates(pos: FloatArray, reach: FloatArray, observers: IntArray) -> tuple[IntArray,
                                                                                 BoolArray]:
    """Agents whose centre lies within ``reach[b]`` of observer ``observers[b]``.

    Parameters
    ----------
    pos : (n, 2) array
        Centres of the present agents (m).
    reach : (B,) array
        Query radius per observer (m); ``inf`` is unlimited.
    observers : (B,) int array
        Indices into ``pos`` of the observers (never their own candidate).

    Returns
    -------
    idx, valid : (B, M) arrays
        Candidate indices into ``pos``, padded to a common M, and which are real.
        Up to ``_DENSE_MAX`` agents the query is a dense distance matrix; beyond it a
        k-d tree, and an unlimited reach returns the ``_UNLIMITED_K`` nearest.
    """
    n, b = len(pos), len(observers)
    if n <= _DENSE_MAX:
        diff = pos[None, :, :] - pos[observers][:, None, :]
        mask = np.hypot(diff[..., 0], diff[..., 1]) <= reach[:, None]
        mask[np.arange(b), observers] = False
        m = int(mask.sum(axis=1).max(initial=0))
        idx = np.argsort(~mask, axis=1, kind="stable")[:, :m]
        return idx.astype(np.intp), np.take_along_axis(mask, idx, axis=1)
    tree = cKDTree(pos)
    finite = np.isfinite(reach)
    lists: list[list[int]] = [[] for _ in range(b)]
    if finite.any():
        hits = tree.query_ball_point(pos[observers[finite]], reach[finite])
        for row, h in zip(np.flatnonzero(finite).tolist(), hits, strict=True):
            lists[row] = sorted(h)
    if (~finite).any():
        k = min(n, _UNLIMITED_K + 1)
        _, near = tree.query(pos[observers[~finite]], k=k)
        for row, h in zip(np.flatnonzero(~finite).tolist(), np.atleast_2d(near), strict=True):
            lists[row] = sorted(int(x) for x in h)
    for row, i in enumerate(observers):
        if lists[row] and int(i) in lists[row]:
            lists[row].remove(int(i))
    m = max((len(x) for x in lists), default=0)
    idx = np.zeros((b, m), dtype=np.intp)
    valid = np.zeros((b, m), dtype=bool)
    for row, h in enumerate(lists):
        idx[row, : len(h)] = h
        valid[row, : len(h)] = True
    return idx, valid


class Scanner:
    """One sensing sample for many observers at once.

    Holds the sensor settings and the world's random generator (the only source of
    noise, seeded by the scenario's ``seed``); all observers share each numpy call,
    because per-call overhead, not arithmetic, dominates small scenes.
    """

    def __init__(self, config: Sensor, safety_radius: float, rng: np.random.Generator) -> None:
        self.config = config
        self.radius = safety_radius
        self.rng = rng

    def scan(
        self,
        pos: FloatArray,
        observers: IntArray,
        ranges: FloatArray,
        wanted: IntArray | None = None,
    ) -> list[dict[int, Reading]]:
        """What each observer senses now.

        Parameters
        ----------
        pos : (n, 2) array
            Centres of the present agents (m).
        observers : (B,) int array
            Indices into ``pos`` of the agents that sense.
        ranges : (B,) array
            Each observer's sensing range (m, ``inf`` unlimited).
        wanted : (B,) int array, optional
            An index into ``pos`` to add to each observer's candidates (-1: none): a
            static graph's fixed neighbour, so it is measured even if the spatial query
            would not list it.

        Returns
        -------
        list of dict
            Per observer, ``{index into pos: Reading}`` of every agent it senses.
        """
        b = len(observers)
        if b == 0:
            return []
        raycast = self.config.model == "raycast"
        reach = ranges + self.radius if raycast else ranges
        idx, valid = candidates(pos, reach, observers)
        if wanted is not None:
            extra = (wanted >= 0) & (wanted != observers)
            extra &= ~np.any(valid & (idx == wanted[:, None]), axis=1)
            idx = np.column_stack([idx, np.maximum(wanted, 0)])
            valid = np.column_stack([valid, extra])
        if raycast:
            return self._raycast(pos, observers, ranges, idx, valid)
        return self._ideal(pos, observers, ranges, idx, valid)

    def _ideal(self, pos: FloatArray, observers: IntArray, ranges: FloatArray, idx: IntArray,
               valid: BoolArray) -> list[dict[int, Reading]]:
        rel = pos[idx] - pos[observers][:, None, :]
        r = np.hypot(rel[..., 0], rel[..., 1])
        ok = valid & (r <= ranges[:, None]) & (r > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = 2.0 * np.arcsin(np.minimum(1.0, self.radius / r))
        bearing = np.arctan2(rel[..., 1], rel[..., 0])
        out: list[dict[int, Reading]] = [{} for _ in observers]
        rows, ks = np.nonzero(ok)
        for row, j, rr, lam, a in zip(rows.tolist(), idx[rows, ks].tolist(),
                                      r[rows, ks].tolist(), bearing[rows, ks].tolist(),
                                      alpha[rows, ks].tolist(), strict=True):
            out[row][j] = Reading(rr, lam, a, False, False)
        return out

    def _raycast(self, pos: FloatArray, observers: IntArray, ranges: FloatArray,
                 idx: IntArray, valid: BoolArray) -> list[dict[int, Reading]]:
        cfg = self.config
        sightings: list[list] = [[] for _ in observers]
        # sense_disks_batch takes one range: batches per distinct range (usually one).
        chunks = [rows[k:k + _CHUNK] for value in np.unique(ranges)
                  for rows in [np.flatnonzero(ranges == value)]
                  for k in range(0, len(rows), _CHUNK)]
        for rows in chunks:
            value = ranges[rows[0]]
            got = sense_disks_batch(pos[observers[rows]], pos[idx[rows]], self.radius,
                                    max_range=float(value), valid=valid[rows],
                                    refine_depth=cfg.refine_depth, samples=cfg.rays)
            for row, s in zip(rows, got, strict=True):
                sightings[row] = s
        flat = [(row, s) for row, ss in enumerate(sightings) for s in ss]
        alpha = np.array([s.alpha for _, s in flat])
        bearing = np.array([s.bearing for _, s in flat])
        # Draw in a fixed order (observer, then candidate) so a seed fixes every draw.
        if cfg.alpha_noise > 0 and flat:
            alpha = alpha + self.rng.normal(0.0, cfg.alpha_noise, alpha.size)
        if cfg.bearing_noise > 0 and flat:
            bearing = wrap_array(bearing + self.rng.normal(0.0, cfg.bearing_noise,
                                                           bearing.size))
        alpha = np.clip(alpha, _ALPHA_MIN, math.pi)
        rng_inf = self.radius / np.sin(0.5 * alpha)
        out: list[dict[int, Reading]] = [{} for _ in observers]
        for n, (row, s) in enumerate(flat):
            out[row][int(idx[row, s.disk])] = Reading(
                float(rng_inf[n]), float(bearing[n]), float(alpha[n]), s.occluded, s.clipped)
        return out


class RateEstimator:
    """``neighbour_rate: estimate``: a neighbour's turn rate from successive sensed
    headings, ``wrap(gamma_j(t) - gamma_j(t_prev)) / (t - t_prev)`` between two samples
    of the same neighbour. It lags the true rate by one sample (with ``period: 0``, it
    is exactly the neighbour's command of the previous step); 0 until a second sample
    of that neighbour exists (a new neighbour starts again from 0)."""

    def __init__(self) -> None:
        self._prev: dict[int, tuple[int, float, float]] = {}  # observer: (j, t, gamma_j)

    def update(self, observer: int, neighbour: int, t: float, heading: float) -> float:
        """Record this sample of ``neighbour`` by ``observer``; return the estimate."""
        prev = self._prev.get(observer)
        self._prev[observer] = (neighbour, t, heading)
        if prev is None or prev[0] != neighbour or not t > prev[1]:
            return 0.0
        return wrap(heading - prev[2]) / (t - prev[1])
