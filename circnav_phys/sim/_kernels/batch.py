"""The phases of step.py called once for a batch of worlds (sim/batch.py, sweeps).

A batch is a numba typed ``List`` of the worlds' :class:`~.state.StepState` bundles (one
type: the batch is grouped by it), made and kept here so that the list's own code is
compiled and cached with the kernels. Each phase below loops over the positions
``idx`` in the list and calls step.py's phase on each world, writing what the phase
returns into the ``out`` arrays at the same position: the very calls a world makes
alone, in the same order for each world, so each world's arithmetic is unchanged; what
is saved is the call from Python (checking and unboxing the arguments) per world.

Nothing here runs for a plain run: these are compiled on a sweep's first batch
(cached on disk after, as every kernel).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import typed

from . import jit
from .state import F_N_ORDER
from .step import (
    actuate_phase,
    after_physics,
    commit,
    guide_phase,
    sense_ideal_phase,
    sense_raycast_phase,
)


@jit
def new_batch(st: Any) -> Any:
    """A batch holding ``st`` (the others are added with :func:`add`)."""
    states = typed.List()
    states.append(st)
    return states


@jit
def add(states: Any, st: Any) -> None:
    states.append(st)


@jit
def put(states: Any, i: int, st: Any) -> None:
    """World ``i``'s new bundle (its arrays were replaced: a buffer grew, agents entered)."""
    states[i] = st


@jit
def sense_raycast(states: Any, idx: np.ndarray, n_s: np.ndarray) -> None:
    for m in range(idx.size):
        n_s[m] = sense_raycast_phase(states[idx[m]])


@jit
def sense_ideal(states: Any, idx: np.ndarray, n_s: np.ndarray) -> None:
    for m in range(idx.size):
        n_s[m] = sense_ideal_phase(states[idx[m]])


@jit
def commit_all(states: Any, idx: np.ndarray, n_s: np.ndarray, out: np.ndarray) -> None:
    """commit for each: ``out[m]`` = (len(order) or -1, events, switches)."""
    for m in range(idx.size):
        out[m, 0], out[m, 1], out[m, 2] = commit(states[idx[m]], n_s[m])


@jit
def guide_all(states: Any, idx: np.ndarray, out: np.ndarray, value: np.ndarray) -> None:
    """Every world's laws over its whole order (no law evaluated in Python: those worlds
    are not batched), as World._guide calls guide_phase: ``out[m]`` = (events, bad
    column or -1), ``value[m]`` the bad command."""
    for m in range(idx.size):
        st = states[idx[m]]
        stop = st.flags[F_N_ORDER]
        if stop > 0:
            out[m, 0], out[m, 1], value[m] = guide_phase(st, 0, stop)
        else:
            out[m, 0], out[m, 1], value[m] = 0, -1, 0.0


@jit
def actuate_all(states: Any, idx: np.ndarray) -> None:
    for m in range(idx.size):
        actuate_phase(states[idx[m]])


@jit
def after_physics_all(states: Any, idx: np.ndarray, row: np.ndarray, fill: np.ndarray,
                      out: np.ndarray) -> None:
    """after_physics for each with its frame row (-1: none) and fill flag: ``out[m]`` =
    (a column whose position is not finite or -1, the number of close pairs)."""
    for m in range(idx.size):
        out[m, 0], out[m, 1] = after_physics(states[idx[m]], row[m], fill[m] == 1)
