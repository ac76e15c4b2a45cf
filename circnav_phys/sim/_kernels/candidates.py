"""Who each observer might see: every agent whose centre lies within its reach.

The dense or spatial query of :func:`circnav_phys.sim.sensor.candidates`, with a uniform grid
(cells.py) instead of a k-d tree; the fixed neighbour an observer is told to follow is
always listed.
"""

from __future__ import annotations

import math

import numpy as np

from . import cells, jit

__all__ = ["candidates"]


@jit
def candidates(pos: np.ndarray, present: np.ndarray, obs: np.ndarray, reach: np.ndarray,
               wanted: np.ndarray, dense_max: int, start: np.ndarray,
               cols: np.ndarray, live: np.ndarray) -> int:
    """Per observer ``obs[b]``: every other present column whose centre is within
    ``reach[b]`` (finite), ascending, then ``wanted[b]`` if it is a column not listed
    (-1: none). Writes ``cols[start[b]:start[b+1]]``; returns the total, or -1 if
    ``cols`` is too small (the caller grows it and calls again).

    Up to ``dense_max`` present agents every pair is tested; beyond, a uniform grid of
    cells at least as wide as the largest reach is scanned (3 x 3 cells per observer).
    ``live``: scratch of at least ``len(present)`` integers (the present columns go there).
    """
    n_live = 0
    for c in range(present.shape[0]):
        if present[c]:
            live[n_live] = c
            n_live += 1
    live = live[:n_live]
    total = 0
    start[0] = 0
    cap = cols.shape[0]
    if live.shape[0] <= dense_max:
        for b in range(obs.shape[0]):
            i = obs[b]
            for j in live:
                if j == i:
                    continue
                if within(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], reach[b]):
                    if total >= cap:
                        return -1
                    cols[total] = j
                    total += 1
            total = _add_wanted(cols, start[b], total, wanted[b], i, cap)
            if total < 0:
                return -1
            start[b + 1] = total
        return total
    # A grid of cells at least as wide as the largest reach: 3 x 3 cells per observer.
    h_min = 0.0
    for b in range(obs.shape[0]):
        h_min = max(h_min, reach[b])
    h, x0, y0, nx, ny, cell_start, cell_items = cells.build(pos[:, 0], pos[:, 1], live,
                                                            h_min)
    found = np.empty(live.shape[0], np.int64)
    for b in range(obs.shape[0]):
        i = obs[b]
        cx, cy = cells.cell_of(pos[i, 0], pos[i, 1], h, x0, y0)
        n_found = 0
        for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
            for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                c = gx * ny + gy
                for q in range(cell_start[c], cell_start[c + 1]):
                    j = cell_items[q]
                    if j != i and within(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1],
                                         reach[b]):
                        found[n_found] = j
                        n_found += 1
        cells.insertion_sort(found, n_found)
        if total + n_found > cap:
            return -1
        for m in range(n_found):
            cols[total] = found[m]
            total += 1
        total = _add_wanted(cols, start[b], total, wanted[b], i, cap)
        if total < 0:
            return -1
        start[b + 1] = total
    return total


@jit
def within(dx: float, dy: float, reach: float) -> bool:
    """``math.hypot(dx, dy) <= reach``, decided from ``dx^2 + dy^2`` unless that is
    within 1e-9 (relative) of ``reach^2``. Outside that band the answer is the same:
    the sum of squares and the square are each within 3 * 2**-53 of their exact values
    and hypot within one ulp of the exact distance, so the two sides cannot swap. (A
    reach that is not positive and normal squared, or not a number, is decided by
    hypot.)"""
    if reach > 1e-145:
        d2 = dx * dx + dy * dy
        r2 = reach * reach
        if d2 < r2 * (1.0 - 1e-9):
            return True
        if d2 > r2 * (1.0 + 1e-9):
            return False
    return math.hypot(dx, dy) <= reach


@jit
def _add_wanted(cols: np.ndarray, first: int, total: int, wanted: int, i: int,
                cap: int) -> int:
    if wanted < 0 or wanted == i:
        return total
    for m in range(first, total):
        if cols[m] == wanted:
            return total
    if total >= cap:
        return -1
    cols[total] = wanted
    return total + 1
