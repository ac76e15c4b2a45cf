"""The large-N sensing's cheap tests decide what their exact forms decide (issue 23, item
2, branch h27b): the candidate search's squared-distance test (``candidates.within``)
is ``math.hypot(dx, dy) <= reach`` and the grid lists every column the brute-force
hypot rule lists; the lazy sensing's relevant set (``sensing._relevant``, which rules
disks out from the angle between directions before computing their geometry) is the
set the exact rule gives on every disk. Each on many random scenes with points at the
range's edge or the rule's threshold (ties, one ulp or 1e-12 either side), and the
scenes are shown to contain the cases a wrong cheap test would get wrong."""

from __future__ import annotations

import math

import numba
import numpy as np

from circnav_phys.sim._kernels import candidates as kc
from circnav_phys.sim._kernels import sensing

RADIUS = 0.5


@numba.njit
def _hypot(dx: float, dy: float) -> float:
    """math.hypot as the kernels compute it (libm's; CPython's own can differ by an ulp)."""
    return math.hypot(dx, dy)


def _edge_offsets(rng: np.random.Generator, reach: float, n: int) -> np.ndarray:
    """n offsets (dx, dy): a third at distance ``reach`` or one ulp either side,
    a third within 1e-9 (relative) of it, the rest anywhere up to 2 reach."""
    out = np.empty((n, 2))
    for k in range(n):
        a = rng.uniform(-math.pi, math.pi)
        kind = k % 3
        if kind == 0:
            r = [reach, math.nextafter(reach, 0.0), math.nextafter(reach, math.inf)][k % 9 // 3]
        elif kind == 1:
            r = reach * (1.0 + rng.uniform(-2e-9, 2e-9))
        else:
            r = rng.uniform(0.0, 2.0 * reach)
        out[k] = r * math.cos(a), r * math.sin(a)
    return out


def test_within_is_the_hypot_rule_at_the_edge_of_reach() -> None:
    rng = np.random.default_rng(23)
    near_edge = 0
    for reach in (5.5, 1.0, 1e-3, 1e-150, 1e150, 0.0):
        for dx, dy in _edge_offsets(rng, reach, 3000):
            want = _hypot(dx, dy) <= reach
            assert kc.within(dx, dy, reach) == want, (dx, dy, reach)
            near_edge += abs(_hypot(dx, dy) - reach) <= 1e-9 * reach
    for reach in (math.inf, math.nan, -1.0):
        for dx, dy in ((0.0, 0.0), (3.0, 4.0), (1e300, 1e300)):
            assert kc.within(dx, dy, reach) == (_hypot(dx, dy) <= reach)
    assert near_edge > 5000  # the band where hypot decides was exercised


def _brute(pos: np.ndarray, present: np.ndarray, obs: np.ndarray, reach: np.ndarray,
           wanted: np.ndarray) -> list[list[int]]:
    """The candidate lists as the docstring defines them, with the kernels' hypot."""
    lists = []
    for b, i in enumerate(obs):
        row = [j for j in range(len(pos)) if present[j] and j != i
               and _hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1]) <= reach[b]]
        if wanted[b] >= 0 and wanted[b] != i and wanted[b] not in row:
            row.append(int(wanted[b]))
        lists.append(row)
    return lists


def test_the_grid_lists_what_the_hypot_rule_lists() -> None:
    """Fields beyond the dense limit (the grid) and within it, points placed at the
    observers' reach (exactly, one ulp either side, within 1e-9), some absent, some
    observers with a wanted column far away."""
    rng = np.random.default_rng(7)
    at_edge = 0
    for trial in range(12):
        n = (40, 300, 900)[trial % 3]
        side = math.sqrt(n) * 3.6
        pos = rng.uniform(0.0, side, (n, 2))
        present = rng.random(n) > 0.05
        obs = np.flatnonzero(rng.random(n) < 0.5).astype(np.int64)
        reach = np.where(rng.random(obs.size) < 0.5, 5.5, rng.uniform(2.0, 6.0, obs.size))
        # move some points onto an observer's reach
        for b in rng.choice(obs.size, size=obs.size // 3, replace=False):
            j = int(rng.integers(n))
            if j == obs[b]:
                continue
            dx, dy = _edge_offsets(rng, float(reach[b]), 3)[int(rng.integers(3))]
            pos[j] = pos[obs[b]] + (dx, dy)
        wanted = np.where(rng.random(obs.size) < 0.2, rng.integers(0, n, obs.size), -1)
        start = np.zeros(obs.size + 1, np.int64)
        cols = np.zeros(64 * obs.size + 64, np.int64)
        total = kc.candidates(pos, present, obs, reach, wanted.astype(np.int64), 64, start,
                              cols, np.empty(n, np.int64))
        assert total >= 0
        got = [list(cols[start[b]:start[b + 1]]) for b in range(obs.size)]
        assert got == _brute(pos, present, obs, reach, wanted)
        for b, i in enumerate(obs):
            d = np.array([_hypot(x - pos[i, 0], y - pos[i, 1]) for x, y in pos])
            at_edge += int(np.sum(np.abs(d - reach[b]) <= 1e-9 * reach[b]))
    assert at_edge > 200  # points at the edge of reach (365 with this seed)


def _disks(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Disks around an observer at the origin, clear of it, clustered in angle: each
    placed at a random distance and at an angle near another's, often just inside or
    outside the relevance rule's threshold (ties included)."""
    gap = 2.0 / 8
    xs: list[float] = []
    ys: list[float] = []
    while len(xs) < n:
        d = rng.uniform(0.55, 5.5)
        if xs and rng.random() < 0.7:
            k = int(rng.integers(len(xs)))
            dk = math.hypot(xs[k], ys[k])
            thr = math.asin(RADIUS / d) + math.asin(RADIUS / dk) * (1.0 + gap)
            a = math.atan2(ys[k], xs[k]) + thr * rng.choice(
                [1.0, 1.0 - 1e-12, 1.0 + 1e-12, rng.uniform(0.5, 3.0)]) * rng.choice([-1, 1])
        else:
            a = rng.uniform(-math.pi, math.pi)
        xs.append(d * math.cos(a))
        ys.append(d * math.sin(a))
    return np.array(xs), np.array(ys)


def _relevant_both_ways(rx: np.ndarray, ry: np.ndarray, m: int,
                        max_range: float) -> tuple[list[int], list[int]]:
    """(_relevant with only disk m's geometry known, as the lazy sensing calls it;
    _relevant with every disk's geometry known: the exact rule on each)."""
    n = rx.size
    gap = 2.0 / 8
    d2 = rx * rx + ry * ry
    key = np.where(d2 > RADIUS ** 2, RADIUS ** 2 / d2, -1.0)
    results = []
    for all_known in (False, True):
        dist = np.zeros(n)
        phi = np.zeros(n)
        beta = np.zeros(n)
        known = np.zeros(n, np.bool_)
        ok = np.zeros(n, np.bool_)
        for q in (range(n) if all_known else (m,)):
            sensing._geometry(q, rx, ry, dist, phi, beta, known, ok, RADIUS, max_range)
        rel = np.zeros(n, np.int64)
        k = sensing._relevant(m, n, rx, ry, d2, dist, phi, beta, known, ok, key, RADIUS,
                              max_range, gap, rel)
        results.append(sorted(rel[:k].tolist()))
    return results[0], results[1]


def test_the_relevant_sets_rejection_keeps_every_relevant_disk() -> None:
    rng = np.random.default_rng(11)
    related = 0
    for _ in range(400):
        rx, ry = _disks(rng, int(rng.integers(2, 12)))
        for m in range(rx.size):
            lazy, exact = _relevant_both_ways(rx, ry, m, 5.0)
            assert lazy == exact, (m, rx.tolist(), ry.tolist())
            related += len(exact) > 1
    assert related > 1000  # many disks had another in their window
