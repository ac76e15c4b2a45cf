"""Scratch memory of the compiled step, taken from a world's own buffers.

A phase's temporary arrays (a sensing call's per-candidate geometry, the graph's new
edges, the safety filter's rows) were each a fresh ``np.empty``: 32 allocations per step
of a four-agent world, 3-5 % of its batched step (docs/performance.md, *Scratch memory,
and the sweep at a basin's size*). Instead each phase takes consecutive slices of
the world's three scratch buffers (``wk_f``, ``wk_i``, ``wk_b`` of its StepState,
sim/arrays.py sizes them for its agents, sensor and sightings): :func:`take` hands out
``buf[at:at + size]`` and the next free offset. A buffer that is too short (a sighting
buffer that grew, a caller without scratch) gets a fresh array instead, so the result
never depends on the sizing: only the speed does. Every value a phase reads from its
scratch it has written first in the same call, as it did with ``np.empty``.

The phases of a step run one after another and keep nothing in scratch between calls,
so each starts at offset 0; a phase that hands scratch to another (sensing: the
observers' ranges to the ray-cast sensor) passes the next free offsets on.
"""

from __future__ import annotations

import numpy as np

from . import jit

__all__ = ["bool_words", "float_words", "int_words", "no_scratch", "take"]


@jit
def take(buf: np.ndarray, at: int, size: int) -> tuple[np.ndarray, int]:
    """``buf[at:at + size]`` (a fresh array of ``buf``'s type if it is too short) and
    ``at + size``. The contents are whatever was there: write before reading."""
    if at + size <= buf.shape[0]:
        return buf[at:at + size], at + size
    return np.empty(size, buf.dtype), at + size


def float_words(n: int, samples: int, depth: int, sightings: int) -> int:
    """Floats of scratch the phases of a world with ``n`` columns take at most (sensing:
    2 per observer, 14 per candidate, 3 per ray sample and the bisection's fractions; the
    laws: 5, and 4 per sighting or column where a safety filter runs)."""
    return max(2 * n + 14 * n + 3 * (samples + 2) + 9 + depth,
               5 + 4 * max(sightings, n))


def int_words(n: int, obstacles: int) -> int:
    """Integers of scratch (sensing: 2 per observer and 3 per candidate, 1 per obstacle;
    the graph: 2 per column)."""
    return 2 * n + 3 * n + obstacles


def bool_words(n: int, samples: int) -> int:
    """Booleans of scratch (sensing: 4 per candidate and 1 per ray sample)."""
    return 4 * n + samples + 2


def no_scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int]:
    """Scratch for a caller that keeps none (sensing.sense_raycast's ``work`` from outside
    a world: sim/sensor.py, the tests): every array is then freshly allocated."""
    return (np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.bool_), 0, 0)
