"""The contact log: every time two agent disks come closer than 2 R_s.

Two detectors feed one log.

* **pymunk** — ``space.on_collision(AGENT, AGENT, begin=..., separate=...)``, registered
  once for the agent-agent pair. pymunk tests overlap only at the end of each step.
* **swept** — between two steps every body moves on a straight line (pymunk integrates
  positions with a constant velocity over the step), so the relative position of a
  pair is ``d(s) = d0 + s (d1 - d0)`` for ``s`` in [0, 1] and the set of ``s`` where
  ``|d(s)| < 2 R_s`` is an interval found exactly from a quadratic. This closes the gap
  pymunk leaves: a fast grazing pass that overlaps only mid-step.

A contact is one episode of a pair: it starts at the exact time the centres come within
2 R_s (from the quadratic) and ends when they leave it, with the deepest penetration,
the point where it happened, and which detectors saw it. Candidate pairs for the swept
test come from a k-d tree over the step's start positions, so the check is not O(N^2).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

__all__ = ["Contact", "ContactLog", "segment_min_distance"]

FloatArray = npt.NDArray[np.float64]

#: Below this many active agents every pair is tested directly (cheaper than a tree).
_BRUTE_FORCE_MAX = 48


class Contact(NamedTuple):
    """One contact episode between two agents."""

    a: int
    """Lower agent id of the pair."""
    b: int
    """Higher agent id of the pair."""
    start: float
    """Time (s) at which the centres first came within 2 R_s."""
    end: float
    """Time (s) at which they separated again; NaN if still touching at the end."""
    min_distance: float
    """Smallest centre distance (m) during the episode."""
    penetration: float
    """Deepest overlap (m): 2 R_s - min_distance."""
    x: float
    """Contact point (m) at the deepest moment: midway between the centres."""
    y: float
    """Contact point (m) at the deepest moment: midway between the centres."""
    detectors: str
    """Which detectors saw it: 'pymunk+swept', 'swept' (mid-step only) or 'pymunk'."""


@functools.lru_cache(maxsize=_BRUTE_FORCE_MAX + 1)
def _all_pairs(n: int) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """Every index pair (k < m) of ``n`` agents; cached, read-only (built every step
    before, a fifth of the 4-agent step)."""
    k, m = np.triu_indices(n, 1)
    k.flags.writeable = False
    m.flags.writeable = False
    return k, m


def segment_min_distance(
    d0: FloatArray, d1: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Exact minimum of ``|d0 + s (d1 - d0)|`` over ``s`` in [0, 1], row-wise.

    Returns the minimum distance and the ``s`` where it occurs.
    """
    dd = d1 - d0
    dd2 = np.einsum("ij,ij->i", dd, dd)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(dd2 > 0.0, -np.einsum("ij,ij->i", d0, dd) / dd2, 0.0)
    s = np.clip(s, 0.0, 1.0)
    closest = d0 + s[:, None] * dd
    return np.hypot(closest[:, 0], closest[:, 1]), s


def _inside_interval(d0: FloatArray, dd: FloatArray, limit: float) -> tuple[float, float]:
    """The sub-interval of [0, 1] where ``|d0 + s dd| < limit`` (assumed non-empty)."""
    a = float(dd @ dd)
    b = 2.0 * float(d0 @ dd)
    c = float(d0 @ d0) - limit * limit
    if a == 0.0:
        return 0.0, 1.0
    disc = max(b * b - 4.0 * a * c, 0.0)
    root = math.sqrt(disc)
    lo = (-b - root) / (2.0 * a)
    hi = (-b + root) / (2.0 * a)
    return max(lo, 0.0), min(hi, 1.0)


class _Open:
    """A contact episode still in progress (mutable; private to the log)."""

    __slots__ = ("start", "min_distance", "x", "y", "pymunk", "swept")

    def __init__(self, start: float) -> None:
        self.start = start
        self.min_distance = math.inf
        self.x = math.nan
        self.y = math.nan
        self.pymunk = False
        self.swept = False


class ContactLog:
    """Collects contact episodes from both detectors, step by step."""

    def __init__(self, safety_radius: float) -> None:
        self._limit = 2.0 * safety_radius
        self._open: dict[tuple[int, int], _Open] = {}
        self._closed: list[Contact] = []
        self._pymunk_begins: list[tuple[int, int]] = []
        self.pymunk_begin_count = 0
        #: smallest centre distance (m) over every pair tested so far (exact over each
        #: straight-line step; every pair when few agents, else pairs within reach).
        self.min_distance = math.inf
        self.min_distance_time = math.nan
        self.pymunk_separate_count = 0

    # pymunk callbacks only record; everything else happens after step() returns,
    # because exceptions raised inside a pymunk callback are swallowed.
    def pymunk_begin(self, a: int, b: int) -> None:
        """Record that pymunk reported pair (a, b) touching at the end of this step."""
        self._pymunk_begins.append((min(a, b), max(a, b)))
        self.pymunk_begin_count += 1

    def pymunk_separate(self, a: int, b: int) -> None:
        """Count pymunk's end of a touch (episodes are closed by the exact geometry)."""
        self.pymunk_separate_count += 1

    @property
    def count(self) -> int:
        """Episodes so far, finished or not."""
        return len(self._closed) + len(self._open)

    def after_step(
        self,
        t0: float,
        dt: float,
        ids: npt.NDArray[np.int64],
        p0: FloatArray,
        p1: FloatArray,
    ) -> None:
        """Test every nearby pair over the straight-line step from ``p0`` to ``p1``.

        ``ids``, ``p0`` and ``p1`` hold the agents present during the whole step.
        """
        seen = set(self._pymunk_begins)
        self._pymunk_begins.clear()
        touching: set[tuple[int, int]] = set()
        kk, mm = self._candidate_pairs(p0, p1)
        d0s, d1s = p0[mm] - p0[kk], p1[mm] - p1[kk]
        dists, ss = segment_min_distance(d0s, d1s)
        if len(dists):
            q = int(np.argmin(dists))
            if dists[q] < self.min_distance:
                self.min_distance = float(dists[q])
                self.min_distance_time = t0 + float(ss[q]) * dt
        for q in np.flatnonzero(dists < self._limit).tolist():
            k, m = int(kk[q]), int(mm[q])
            d0, d1, dist, sq = d0s[q], d1s[q], float(dists[q]), float(ss[q])
            a, b = int(min(ids[k], ids[m])), int(max(ids[k], ids[m]))
            s_in, s_out = _inside_interval(d0, d1 - d0, self._limit)
            episode = self._open.get((a, b))
            if episode is None:
                episode = self._open[(a, b)] = _Open(t0 + s_in * dt)
            episode.swept = True
            if dist < episode.min_distance:
                mid = 0.5 * ((p0[k] + sq * (p1[k] - p0[k])) + (p0[m] + sq * (p1[m] - p0[m])))
                episode.min_distance = dist
                episode.x, episode.y = float(mid[0]), float(mid[1])
            if (a, b) in seen:
                episode.pymunk = True
            if s_out < 1.0:
                self._close((a, b), t0 + s_out * dt)
            else:
                touching.add((a, b))
        # pymunk saw a pair the exact test did not (a tie at exactly 2 R_s): still log it.
        for pair in seen - touching:
            touching.add(pair)
            if pair in self._open:
                self._open[pair].pymunk = True
                continue
            k, m = (int(np.flatnonzero(ids == q)[0]) for q in pair)
            episode = self._open[pair] = _Open(t0 + dt)
            episode.pymunk = True
            episode.min_distance = float(np.hypot(*(p1[m] - p1[k])))
            episode.x, episode.y = (float(v) for v in 0.5 * (p1[k] + p1[m]))
        for pair in [p for p in self._open if p not in touching]:
            self._close(pair, t0 + dt)

    def remove_agent(self, agent_id: int, t: float) -> None:
        """Close the episodes of an agent that leaves the scene."""
        for pair in [p for p in self._open if agent_id in p]:
            self._close(pair, t)

    def contacts(self) -> list[Contact]:
        """All episodes, finished ones first then open ones (end NaN), by start time."""
        out = list(self._closed) + [self._freeze(p, e, math.nan) for p, e in self._open.items()]
        return sorted(out, key=lambda c: (c.start, c.a, c.b))

    # ------------------------------------------------------------------ private

    def _close(self, pair: tuple[int, int], end: float) -> None:
        episode = self._open.pop(pair)
        self._closed.append(self._freeze(pair, episode, end))

    def _freeze(self, pair: tuple[int, int], e: _Open, end: float) -> Contact:
        detectors = "+".join(n for n, on in (("pymunk", e.pymunk), ("swept", e.swept)) if on)
        return Contact(pair[0], pair[1], e.start, end, e.min_distance,
                       self._limit - e.min_distance, e.x, e.y, detectors)

    def _candidate_pairs(
        self, p0: FloatArray, p1: FloatArray
    ) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
        """Index pairs that may come within 2 R_s during the step (all, when few)."""
        n = len(p0)
        if n <= _BRUTE_FORCE_MAX:
            return _all_pairs(n)
        step = np.hypot(*(p1 - p0).T)
        reach = self._limit + 2.0 * float(step.max())
        pairs = cKDTree(p0).query_pairs(reach, output_type="ndarray")
        return pairs[:, 0], pairs[:, 1]
