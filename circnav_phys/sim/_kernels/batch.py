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
from .chipmunk import step_space
from .state import (
    F_DELAY,
    F_GIVEN,
    F_K,
    F_N_ORDER,
    F_N_STEPS,
    F_OPEN,
    F_REC_EVERY,
    F_REC_FILLED,
    F_REC_LAST_K,
    F_REC_N,
    F_SAMPLED,
    F_SENSED_K,
    F_STEP,
    F_SUMMARY,
    F_TAIL_STRIDE,
    S_CLOCK,
    S_DT,
    S_MIN_D,
    S_MIN_T,
    S_NEXT_SENSE,
    S_PERIOD,
    S_T,
    S_T_NEW,
)
from .step import (
    actuate_phase,
    after_physics,
    commit,
    guide_phase,
    pre_guide,
    sense_ideal_phase,
    sense_raycast_phase,
    tail_phase,
)

#: Where step_all left a world (``stage[m]``): its step done; done and its run at its
#: last step; or stopped for Python after the sensing kernel (``vals[m, 0]`` its count),
#: after commit (``vals[m]`` its three counts), after the laws (``vals[m, :2]`` events
#: and bad column, ``value[m]`` the bad command), after after_physics (``vals[m, :2]``
#: its bad column and close pairs). Python finishes such a step (sim/batch.py).
DONE, END, SENSED, COMMITTED, GUIDED, AFTER = range(6)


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
def physics_all(states: Any, idx: np.ndarray, handles: np.ndarray, c_step: np.ndarray,
                row: np.ndarray, fill: np.ndarray, out: np.ndarray) -> None:
    """Each world's pymunk step, then after_physics with its frame row (-1: none) and fill
    flag: ``out[m]`` = (a column whose position is not finite or -1, the number of close
    pairs). World ``i = idx[m]``'s space is stepped here from its row ``handles[i]``
    (chipmunk.step_space) if ``c_step[m]``, else it was stepped in Python (a ``solid``
    world's servo)."""
    for m in range(idx.size):
        st = states[idx[m]]
        if c_step[m] == 1:
            step_space(handles[idx[m]], st.scalars[S_DT])
        out[m, 0], out[m, 1] = after_physics(st, row[m], fill[m] == 1)


@jit
def step_all(states: Any, idx: np.ndarray, raycast: bool, handles: np.ndarray,
             touched: np.ndarray, steps: int, stage: np.ndarray, vals: np.ndarray,
             value: np.ndarray) -> None:
    """Up to ``steps`` whole steps of each world ``idx[m]`` whose step needs no Python
    unless something happens (sim/batch.py's ``compiled_reason``: no noise, no events,
    ...): :func:`_step_whole` until it leaves the world or the steps are done
    (``stage[m]`` DONE). The worlds are independent: each goes on alone, in its order."""
    for m in range(idx.size):
        i = idx[m]
        st = states[i]
        h = handles[i]
        stage[m] = DONE
        for _ in range(steps):
            stage[m] = _step_whole(st, raycast, h, touched, i, vals[m], value, m)
            if stage[m] != DONE:
                break


@jit
def _step_whole(st: Any, raycast: bool, h: np.ndarray, touched: np.ndarray, i: int,
                vals: np.ndarray, value: np.ndarray, m: int) -> int:
    """One whole step of a world: World.step's stages in its order, the Python ones done
    here on the batch's slots (S_CLOCK, F_K, ...: the clock, the sampling clock, the
    recorder's plan, the contact log's empty step). Returns DONE or END, or the stage
    after which World.step would do something in Python (monitor events, a graph switch,
    a buffer to grow, a non-finite value, a contact, pymunk's touch: ``touched[i]``),
    with its outputs in ``vals`` and ``value[m]``."""
    flags = st.flags
    sc = st.scalars
    k = flags[F_K]
    t = sc[S_CLOCK]
    vals[0], vals[1], vals[2], value[m] = 0, 0, 0, 0.0
    if k != flags[F_SENSED_K] and t + 1e-12 >= sc[S_NEXT_SENSE]:  # World._sense
        flags[F_SENSED_K] = k
        sc[S_NEXT_SENSE] = t + sc[S_PERIOD]
        sc[S_T] = t
        flags[F_GIVEN] = 0
        n_s = sense_raycast_phase(st) if raycast else sense_ideal_phase(st)
        if n_s < 0:
            vals[0] = n_s
            return SENSED
        n_order, n_ev, n_sw = commit(st, n_s)
        if n_ev > 0 or n_sw > 0:
            vals[0], vals[1], vals[2] = n_order, n_ev, n_sw
            return COMMITTED
    sc[S_T] = t  # World.prepare_guide
    flags[F_SAMPLED] = 1 if flags[F_SENSED_K] == k else 0
    flags[F_STEP] = k
    if flags[F_DELAY] > 0:
        pre_guide(st)
    stop = flags[F_N_ORDER]
    if stop > 0:
        n_ev, bad, v = guide_phase(st, 0, stop)
        if n_ev > 0 or bad >= 0:
            vals[0], vals[1], value[m] = n_ev, bad, v
            return GUIDED
    actuate_phase(st)
    step_space(h, sc[S_DT])
    k_new = k + 1  # World._plan_end (no event is pending)
    t_new = k_new * sc[S_DT]
    row = -1
    fill = False
    if flags[F_SUMMARY] == 1:  # Recorder.due, then .row
        if flags[F_REC_N] == 1 and flags[F_REC_FILLED] == 0:
            for c in range(st.u.shape[0]):
                st.rec_u[0, c] = st.u[c] if np.isfinite(st.rec_x[0, c]) else np.nan
            flags[F_REC_FILLED] = 1
    elif k_new % flags[F_REC_EVERY] == 0 and k_new != flags[F_REC_LAST_K]:
        flags[F_REC_LAST_K] = k_new
        row = flags[F_REC_N]
        fill = row > 0 and flags[F_REC_FILLED] == 0
        flags[F_REC_FILLED] = 0
        flags[F_REC_N] += 1
    sc[S_T_NEW] = t_new
    bad, n_close = after_physics(st, row, fill)
    if bad >= 0 or n_close > 0 or touched[i] != 0 or flags[F_OPEN] != 0:
        vals[0], vals[1] = bad, n_close
        return AFTER
    if st.best[0] < sc[S_MIN_D]:  # ContactLog.add_step of a step without contact
        sc[S_MIN_D] = st.best[0]
        sc[S_MIN_T] = t + st.best[1] * sc[S_DT]
    if k_new % flags[F_TAIL_STRIDE] == 0:
        tail_phase(st)
    flags[F_K] = k_new  # the clock
    sc[S_CLOCK] = t_new
    return END if k_new >= flags[F_N_STEPS] else DONE
