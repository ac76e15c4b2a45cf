"""What an agent measures of the others (SPEC section 6).

Two models, chosen by ``sensor.model``:

- ``ideal`` reads the true geometry: every agent whose *centre* is within the observer's
  range, with the exact range, bearing and subtended angle ``2 asin(R_s / r)``. It lets
  the laws be verified independently of any sensor.
- ``raycast`` reports what rays against the disks see (the method and its error bound
  are in :mod:`circnav_phys.sim.raycast`): every disk with some visible part within range,
  its *visible* subtended angle, the bisector of the visible edges as the bearing, and
  the range inferred from the angle, ``R_s / sin(alpha / 2)``. A partly occluded or
  range-clipped disk therefore shows a smaller angle and a larger range than its true
  ones; that is the honest behaviour of such a sensor, and it is flagged. Gaussian noise
  (``bearing_noise``, ``alpha_noise``) is added to each sighting from the one generator
  the world holds, in a fixed order (observer, then candidate).

A sample is computed for all observers at once by the compiled kernels of
:mod:`circnav_phys.sim._kernels.sensing` (tested against raycast.py's numpy reference);
candidates come from a spatial query, so a sample costs O(N M) for M candidates per
agent. :class:`Sensing` is the world's; :class:`Scanner` gives the same sample as
dictionaries, for tests and tools.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from ..laws.angles import wrap_array
from ..scenario.model import Sensor
from ._kernels import candidates as _kc
from ._kernels import sensing as _k
from ._kernels import work as _kw

__all__ = ["Reading", "Scanner", "Sensing", "Sightings", "candidates"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

#: Up to this many present agents the candidate search tests every pair (cheaper than
#: building a grid); beyond it a uniform grid is scanned.
DENSE_MAX = 64
#: With unlimited range and many agents, candidates are this many nearest centres
#: (*choice*): listing everyone would make each sample O(N^2), and the nearest disk is
#: always at least partly visible, so the largest sensed angle is among the nearest few.
UNLIMITED_K = 32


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


class Sightings(NamedTuple):
    """One sample: observer ``b``'s sightings are rows ``start[b]:start[b+1]``."""

    start: IntArray
    col: IntArray
    """The sighted agent's column."""
    vals: FloatArray
    """(S, 3): range (m), bearing (rad), alpha (rad)."""
    flags: IntArray
    """(S, 3): occluded, clipped, rays cast."""


class Sensing:
    """The sensor of one run: settings, the run's random generator, reusable buffers."""

    def __init__(self, config: Sensor, safety_radius: float, rng: np.random.Generator
                 ) -> None:
        self.config = config
        self.radius = safety_radius
        self.rng = rng
        self._raycast = config.model == "raycast"
        #: noise is added to the sightings (``add_noise``) after they are sensed
        self.noisy = self._raycast and (config.alpha_noise > 0 or config.bearing_noise > 0)
        self._cols = np.zeros(256, dtype=np.int64)
        self._start = np.zeros(1, dtype=np.int64)
        self._s_start = np.zeros(1, dtype=np.int64)
        self._s_col = np.zeros(0, dtype=np.int64)
        self._s_vals = np.zeros((0, 3))
        self._s_flags = np.zeros((0, 3), dtype=np.int64)
        #: the obstacles that stop rays (and, ideal, lines of sight), packed as the
        #: kernels take them: start, points, radius, bounding circles (none by default)
        self.obstacles: tuple[IntArray, FloatArray, FloatArray, FloatArray] = (
            np.zeros(1, dtype=np.int64), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 3)))

    def sample(self, pos: FloatArray, present: BoolArray, obs: IntArray, ranges: FloatArray,
               wanted: IntArray) -> Sightings:
        """What each observer (column ``obs[b]``, range ``ranges[b]``) senses now.

        ``wanted[b]``: a column to measure even if the spatial query would not list it
        (a static graph's fixed neighbour), -1 for none.
        """
        b = obs.shape[0]
        if self._start.shape[0] < b + 1:
            self._start = np.zeros(b + 1, dtype=np.int64)
            self._s_start = np.zeros(b + 1, dtype=np.int64)
        start = self._start[: b + 1]
        reach = ranges + self.radius if self._raycast else ranges
        total = self._candidates(pos, present, obs, reach, wanted, start)
        if self._s_col.shape[0] < total:
            size = max(total, 2 * self._s_col.shape[0])
            self._s_col = np.zeros(size, dtype=np.int64)
            self._s_vals = np.zeros((size, 3))
            self._s_flags = np.zeros((size, 3), dtype=np.int64)
        s_start = self._s_start[: b + 1]
        if self._raycast:
            cfg = self.config
            n = _k.sense_raycast(pos, obs, ranges, start, self._cols, self.radius, cfg.rays,
                                 cfg.refine_depth, s_start, self._s_col, self._s_vals,
                                 self._s_flags, wanted, False, self.obstacles,
                                 _kw.no_scratch())
        else:
            n = _k.sense_ideal(pos, obs, ranges, start, self._cols, self.radius, s_start,
                               self._s_col, self._s_vals, self._s_flags, self.obstacles,
                               _kw.no_scratch())
        vals = self._s_vals[:n]
        if self.noisy and n:
            self.add_noise(vals)
        return Sightings(s_start, self._s_col[:n], vals, self._s_flags[:n])

    def add_noise(self, vals: FloatArray) -> None:
        """Gaussian noise on every sighting, alpha first, then bearing, in sighting order
        (observer, then candidate), so a seed fixes every draw."""
        cfg = self.config
        alpha = vals[:, _k.V_ALPHA]
        if cfg.alpha_noise > 0:
            alpha = alpha + self.rng.normal(0.0, cfg.alpha_noise, alpha.size)
        if cfg.bearing_noise > 0:
            vals[:, _k.V_BEARING] = wrap_array(
                vals[:, _k.V_BEARING] + self.rng.normal(0.0, cfg.bearing_noise, alpha.size))
        alpha = np.clip(alpha, _k.ALPHA_MIN, math.pi)
        vals[:, _k.V_ALPHA] = alpha
        vals[:, _k.V_RANGE] = self.radius / np.sin(0.5 * alpha)

    def _candidates(self, pos: FloatArray, present: BoolArray, obs: IntArray,
                    reach: FloatArray, wanted: IntArray, start: IntArray) -> int:
        n_live = int(np.count_nonzero(present))
        unlimited = ~np.isfinite(reach)
        if n_live > DENSE_MAX and unlimited.any():
            return self._candidates_unlimited(pos, present, obs, reach, wanted, start)
        while True:
            total = _kc.candidates(pos, present, obs, reach, wanted, DENSE_MAX, start,
                                  self._cols, np.empty(present.shape[0], dtype=np.int64))
            if total >= 0:
                return int(total)
            self._cols = np.zeros(2 * self._cols.shape[0], dtype=np.int64)

    def _candidates_unlimited(self, pos: FloatArray, present: BoolArray, obs: IntArray,
                              reach: FloatArray, wanted: IntArray, start: IntArray) -> int:
        cols = self.unlimited_candidates(pos, present, obs, reach, wanted, start)
        if self._cols.shape[0] < cols.size:
            self._cols = np.zeros(cols.size, dtype=np.int64)
        self._cols[: cols.size] = cols
        return int(cols.size)

    def unlimited_candidates(self, pos: FloatArray, present: BoolArray, obs: IntArray,
                             reach: FloatArray, wanted: IntArray, start: IntArray
                             ) -> IntArray:
        """Many agents and some unlimited ranges: the UNLIMITED_K nearest for those
        (a k-d tree), the grid query for the others. Returns the candidates of every
        observer in order (``start`` receives the offsets)."""
        live = np.flatnonzero(present)
        finite = np.isfinite(reach)
        lists: list[list[int]] = [[] for _ in range(obs.shape[0])]
        if finite.any():
            sub = np.flatnonzero(finite)
            sub_start = np.zeros(sub.size + 1, dtype=np.int64)
            while _kc.candidates(pos, present, obs[sub], reach[sub], wanted[sub], DENSE_MAX,
                                sub_start, self._cols,
                                np.empty(present.shape[0], dtype=np.int64)) < 0:
                self._cols = np.zeros(2 * self._cols.shape[0], dtype=np.int64)
            for m, row in enumerate(sub.tolist()):
                lists[row] = self._cols[sub_start[m]:sub_start[m + 1]].tolist()
        if (~finite).any():
            tree = cKDTree(pos[live])
            rows = np.flatnonzero(~finite)
            k = min(live.size, UNLIMITED_K + 1)
            _, near = tree.query(pos[obs[rows]], k=k)
            for row, found in zip(rows.tolist(), np.atleast_2d(near), strict=True):
                i = int(obs[row])
                cols = sorted(int(live[x]) for x in found if int(live[x]) != i)
                j = int(wanted[row])
                if j >= 0 and j != i and j not in cols:
                    cols.append(j)
                lists[row] = cols
        start[0] = 0
        for row, cols in enumerate(lists):
            start[row + 1] = start[row] + len(cols)
        flat = [c for cols in lists for c in cols]
        return np.array(flat, dtype=np.int64)


class Scanner:
    """A sample as dictionaries: ``scan`` gives, per observer, ``{index: Reading}``.

    For tests and tools; the world uses :class:`Sensing` directly.
    """

    def __init__(self, config: Sensor, safety_radius: float, rng: np.random.Generator) -> None:
        self._sensing = Sensing(config, safety_radius, rng)

    def scan(self, pos: FloatArray, observers: npt.ArrayLike, ranges: FloatArray,
             wanted: npt.ArrayLike | None = None) -> list[dict[int, Reading]]:
        """What each observer (an index into ``pos``, with range ``ranges[b]``, ``inf``
        unlimited) senses of the others; ``wanted[b]``: an index to measure even if the
        spatial query would not list it (-1 none)."""
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        obs = np.asarray(observers, dtype=np.int64)
        want = (np.full(obs.shape, -1, dtype=np.int64) if wanted is None
                else np.asarray(wanted, dtype=np.int64))
        present = np.ones(len(pos), dtype=bool)
        s = self._sensing.sample(pos, present, obs, np.asarray(ranges, dtype=np.float64),
                                 want)
        out: list[dict[int, Reading]] = []
        for b in range(obs.shape[0]):
            got = {}
            for q in range(int(s.start[b]), int(s.start[b + 1])):
                r, lam, a = (float(v) for v in s.vals[q])
                got[int(s.col[q])] = Reading(r, lam, a, bool(s.flags[q, 0]),
                                             bool(s.flags[q, 1]))
            out.append(got)
        return out


def candidates(pos: FloatArray, reach: FloatArray, observers: npt.ArrayLike
               ) -> tuple[npt.NDArray[np.intp], BoolArray]:
    """Agents whose centre lies within ``reach[b]`` of observer ``observers[b]``.

    Returns ``idx, valid`` (B, M): candidate indices into ``pos``, padded to a common M,
    and which are real. Up to DENSE_MAX agents every pair is tested, beyond it a grid;
    an unlimited reach with more agents returns the UNLIMITED_K nearest.
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    obs = np.asarray(observers, dtype=np.int64)
    sensing = Sensing(Sensor(model="ideal"), 0.0, np.random.default_rng(0))
    start = np.zeros(obs.size + 1, dtype=np.int64)
    sensing._candidates(pos, np.ones(len(pos), dtype=bool), obs,
                        np.asarray(reach, dtype=np.float64),
                        np.full(obs.size, -1, dtype=np.int64), start)
    counts = np.diff(start)
    m = int(counts.max(initial=0))
    idx = np.zeros((obs.size, m), dtype=np.intp)
    valid = np.zeros((obs.size, m), dtype=bool)
    for b in range(obs.size):
        idx[b, : counts[b]] = sensing._cols[start[b]:start[b + 1]]
        valid[b, : counts[b]] = True
    return idx, valid
