"""Actuation, reading pymunk's positions back, and recording a frame (compiled).

Explicit Euler on the unicycle (eq:unicycle_kinematics), as world.py documents: over
[t_k, t_k+1) each body moves with velocity v (cos gamma_k, sin gamma_k), which
:func:`actuate` writes for pymunk in its native body order, then advances the heading,
gamma_k+1 = wrap(gamma_k + u_k dt).
"""

from __future__ import annotations

import math

import numpy as np

from . import jit
from .laws import wrap


@jit
def actuate(row_col: np.ndarray, speed: np.ndarray, gamma: np.ndarray, u: np.ndarray,
            present: np.ndarray, dt: float, vel: np.ndarray) -> None:
    """Commanded velocities into ``vel`` (x, y per pymunk row), then the headings."""
    for r in range(row_col.shape[0]):
        c = row_col[r]
        if c < 0:  # not an agent: the obstacles' static body
            vel[2 * r] = 0.0
            vel[2 * r + 1] = 0.0
            continue
        vel[2 * r] = speed[c] * math.cos(gamma[c])
        vel[2 * r + 1] = speed[c] * math.sin(gamma[c])
    for c in range(gamma.shape[0]):
        if present[c]:
            gamma[c] = wrap(gamma[c] + u[c] * dt)


@jit
def accumulate_effort(u: np.ndarray, present: np.ndarray, dt: float,
                      effort: np.ndarray) -> None:
    """The step's share of each present agent's turn-rate effort: ``effort[c]`` holds
    the integral of |u| dt (rad), of u^2 dt (rad^2/s) and the time present (s), exact
    for the piecewise-constant command of explicit Euler."""
    for c in range(u.shape[0]):
        if present[c]:
            effort[c, 0] += abs(u[c]) * dt
            effort[c, 1] += u[c] * u[c] * dt
            effort[c, 2] += dt


@jit
def read_positions(row_col: np.ndarray, flat: np.ndarray, pos: np.ndarray,
                   before: np.ndarray, live: np.ndarray, after: np.ndarray) -> int:
    """pymunk's positions (``flat``: x, y per row) into ``pos`` by column; ``before`` /
    ``after`` receive the step's start and end positions of the present agents, in
    column order (``live``). Returns the first column whose position is not finite, or
    -1."""
    for m in range(live.shape[0]):
        before[m, 0] = pos[live[m], 0]
        before[m, 1] = pos[live[m], 1]
    bad = -1
    for r in range(row_col.shape[0]):
        c = row_col[r]
        if c < 0:
            continue
        x = flat[2 * r]
        y = flat[2 * r + 1]
        pos[c, 0] = x
        pos[c, 1] = y
        if bad < 0 and not (math.isfinite(x) and math.isfinite(y)):
            bad = c
    for m in range(live.shape[0]):
        after[m, 0] = pos[live[m], 0]
        after[m, 1] = pos[live[m], 1]
    return bad


@jit
def record(i: int, t: float, present: np.ndarray, pos: np.ndarray, gamma: np.ndarray,
           u: np.ndarray, out_id: np.ndarray, fill_previous: bool, times: np.ndarray,
           x: np.ndarray, y: np.ndarray, g: np.ndarray, uu: np.ndarray,
           out: np.ndarray) -> None:
    """Row ``i`` of the recorded arrays (NaN where absent); ``fill_previous`` also sets
    row i - 1's command, which is the one applied over [t_{i-1}, t_i)."""
    times[i] = t
    for c in range(present.shape[0]):
        if present[c]:
            x[i, c] = pos[c, 0]
            y[i, c] = pos[c, 1]
            g[i, c] = gamma[c]
            uu[i, c] = u[c]
            out[i, c] = out_id[c]
        else:
            x[i, c] = math.nan
            y[i, c] = math.nan
            g[i, c] = math.nan
            uu[i, c] = math.nan
        if fill_previous:
            uu[i - 1, c] = u[c] if math.isfinite(x[i - 1, c]) else math.nan
