"""The phases of a world step as compiled calls on one :class:`~.state.StepState`
(typed ``Any`` here: its fields are known to numba, not to mypy).

Each is the array kernels of laws.py, graph.py, candidates.py, sensing.py, rays.py,
contacts.py and motion.py called on the world's arrays; world.py's
:meth:`~circnav_phys.sim.world.World.step` calls them in its order (sense -> graph -> guide
-> actuate -> physics -> contacts -> record).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import jit
from .candidates import candidates
from .contacts import swept
from .delays import leader_inputs, pull, push
from .graph import commit_sample
from .laws import guide
from .motion import accumulate_effort, actuate, read_positions, record
from .obstacles import swept_all
from .safety import N_HEADING, N_RATE, N_SPEED, filter_command, filter_rows
from .sensing import sense_ideal, sense_raycast
from .state import (
    F_BRUTE_MAX,
    F_COMM,
    F_DELAY,
    F_DELAY_FIRST,
    F_DENSE_MAX,
    F_DEPTH,
    F_DL_COUNT,
    F_ESTIMATE,
    F_GIVEN,
    F_LAZY,
    F_N_LIVE,
    F_N_OBS,
    F_N_ORDER,
    F_RATE_BODY,
    F_RATE_NOW,
    F_RAYCAST,
    F_SAMPLED,
    F_SAMPLES,
    F_STATIC,
    F_STEP,
    F_TAIL_COUNT,
    S_DEFAULT_SIGMA,
    S_DT,
    S_RADIUS,
    S_T,
    S_T_NEW,
    S_THR,
    S_TX,
    S_TY,
)
from .work import take

CANDIDATES_TOO_MANY = -1  # grow cand_cols and call again
SIGHTINGS_TOO_MANY = -2  # grow the sighting buffers and call again


@jit
def _candidates_phase(st: Any) -> tuple[int, np.ndarray, np.ndarray, int, int]:
    """Every follower's candidates (the first stage of sensing, either model). Returns
    (the number of candidates, or CANDIDATES_TOO_MANY / SIGHTINGS_TOO_MANY; the
    observers' ranges; each observer's wanted column, -1 for none; the next free offsets
    of the float and integer scratch, work.py, where the ranges and wanted are taken)."""
    flags = st.flags
    b = flags[F_N_OBS]
    obs = st.obs[:b]
    radius = st.scalars[S_RADIUS]
    ranges, f_at = take(st.wk_f, 0, b)
    reach, f_at = take(st.wk_f, f_at, b)
    wanted, i_at = take(st.wk_i, 0, b)
    raycast = flags[F_RAYCAST] == 1
    for m in range(b):
        c = obs[m]
        ranges[m] = st.ranges[c]
        reach[m] = ranges[m] + radius if raycast else ranges[m]
        j = st.fixed[c]
        wanted[m] = -1
        if flags[F_STATIC] == 1 and j >= 0 and st.present[j]:
            wanted[m] = j  # a static graph's fixed neighbour is measured even if far
    start = st.cand_start[: b + 1]
    if flags[F_GIVEN] == 0:
        live, _ = take(st.wk_i, i_at, st.present.shape[0])
        total = candidates(st.pos, st.present, obs, reach, wanted, flags[F_DENSE_MAX], start,
                           st.cand_cols, live)
        if total < 0:
            return CANDIDATES_TOO_MANY, ranges, wanted, f_at, i_at
    else:
        total = start[b]
    if total > st.s_col.shape[0]:
        return SIGHTINGS_TOO_MANY, ranges, wanted, f_at, i_at
    return total, ranges, wanted, f_at, i_at


# Sensing is two phases, one per sensor model, so that a run compiles only its model's
# (the ray-cast one is a third of all the kernels' compile time): the world calls one.


@jit
def sense_raycast_phase(st: Any) -> int:
    """Every follower senses with the ray-cast sensor: candidates, then rays. Returns the
    number of sightings (in ``s_*``), or one of the negative codes above."""
    total, ranges, wanted, f_at, i_at = _candidates_phase(st)
    if total < 0:
        return total
    flags = st.flags
    b = flags[F_N_OBS]
    geo = (st.ob_start, st.ob_pts, st.ob_rad, st.ob_box)
    return sense_raycast(st.pos, st.obs[:b], ranges, st.cand_start[: b + 1], st.cand_cols,
                         st.scalars[S_RADIUS], flags[F_SAMPLES], flags[F_DEPTH],
                         st.s_start[: b + 1], st.s_col, st.s_vals, st.s_flags, wanted,
                         flags[F_LAZY] == 1, geo, (st.wk_f, st.wk_i, st.wk_b, f_at, i_at))


@jit
def sense_ideal_phase(st: Any) -> int:
    """Every follower senses with the ideal sensor: candidates, then the exact geometry.
    Returns the number of sightings (in ``s_*``), or one of the negative codes above."""
    total, ranges, wanted, f_at, i_at = _candidates_phase(st)
    if total < 0:
        return total
    b = st.flags[F_N_OBS]
    geo = (st.ob_start, st.ob_pts, st.ob_rad, st.ob_box)
    return sense_ideal(st.pos, st.obs[:b], ranges, st.cand_start[: b + 1], st.cand_cols,
                       st.scalars[S_RADIUS], st.s_start[: b + 1], st.s_col, st.s_vals,
                       st.s_flags, geo, (st.wk_f, st.wk_i, st.wk_b, f_at, i_at))


@jit
def commit(st: Any, n_s: int) -> tuple[int, int, int]:
    """Out-edges from the sample, the graph if they changed, the held readings: see
    graph.commit_sample. Returns (len(order) or -1 if unchanged, events, switches)."""
    flags = st.flags
    b = flags[F_N_OBS]
    n_order, n_ev, n_sw = commit_sample(
        st.scalars[S_T], st.obs[:b], st.s_start[: b + 1], st.s_col[:n_s], st.s_vals[:n_s],
        st.present, st.role, st.id_order, st.id_rank, flags[F_STATIC] == 1, st.fixed, st.out,
        st.gamma, st.speed, flags[F_ESTIMATE] == 1, st.prev, st.held_j, st.held, st.order,
        st.root, st.reason, st.culprit, st.fol_e1, st.fol_e2, st.sigma,
        st.scalars[S_DEFAULT_SIGMA], st.e2_bar, st.on, st.events, st.switches, st.wk_i)
    for q in range(n_s):  # what the safety filter reads of each sighting (issue 14)
        j = st.s_col[q]
        st.s_nbr[q, N_HEADING] = st.gamma[j]
        st.s_nbr[q, N_SPEED] = st.speed[j]
        st.s_nbr[q, N_RATE] = st.u[j] if flags[F_RATE_BODY] == 1 else 0.0
    if n_order >= 0:
        flags[F_N_ORDER] = n_order
        for c in range(st.out.shape[0]):
            j = st.out[c]
            st.out_id[c] = st.ids[j] if j >= 0 else -1
    return n_order, n_ev, n_sw


@jit
def pre_guide(st: Any) -> None:
    """With delayed readings (``F_DELAY`` steps): the leaders' delayed target inputs and
    the followers' delayed readings for this step's laws (delays.py). The world calls
    it only with a delay, so a run without one does not compile it."""
    flags = st.flags
    delay = flags[F_DELAY]
    if delay == 0:
        return
    k = flags[F_STEP]
    first = flags[F_DELAY_FIRST] == 1
    leader_inputs(k, delay, first, st.role, st.present, st.pos, st.scalars[S_TX],
                  st.scalars[S_TY], st.lring, st.lin)
    now = pull(k, delay, flags[F_COMM], first, flags[F_RATE_BODY] == 1,
               flags[F_SAMPLED] == 1, st.dl_step, st.dl_j, st.dl_held, st.dl_e2, st.dl_u,
               st.held_j, st.held, st.e2_bar, st.use_j, st.use_held, st.use_e2)
    flags[F_RATE_NOW] = 1 if now else 0


@jit
def guide_phase(st: Any, start: int, stop: int) -> tuple[int, int, float]:
    """The laws of ``order[start:stop]`` (laws.guide): (events, bad column, its command)."""
    scalars, f_at = take(st.wk_f, 0, 5)
    scalars[0] = st.scalars[S_T]
    scalars[1] = st.scalars[S_TX]
    scalars[2] = st.scalars[S_TY]
    scalars[3] = st.scalars[S_THR]
    scalars[4] = st.scalars[S_DT]
    flags = st.flags
    return guide(st.order[start:stop], st.law, st.role, st.pos, st.gamma, st.speed, st.lead,
                 st.fol, st.held_j, st.held, st.use_j, st.use_held, st.use_e2, st.lin, st.u,
                 st.u_cmd, st.w_rate, st.tau, st.limit, st.binds, st.on, st.events, scalars,
                 flags[F_RATE_BODY] == 1, flags[F_SAMPLED] == 1, flags[F_DELAY] > 0,
                 flags[F_RATE_NOW] == 1, st.law_a, st.law_v,
                 (st.saf_cfg, st.obs_at, st.s_start, st.s_col, st.s_vals, st.s_nbr,
                  st.saf_acc, st.scalars[S_RADIUS], st.present), st.wk_f, f_at)


@jit
def filter_phase(st: Any, c: int, value: float) -> tuple[float, int]:
    """One agent's (limited) command through the safety filter: a law evaluated in
    Python goes through the same filter as a compiled one. Returns (command, events)."""
    n_sc = max(st.s_col.shape[0], st.pos.shape[0])
    sc_a, sc_b, sc_nb = filter_rows(st.wk_f, 0, n_sc)  # as laws.guide's
    return filter_command(c, value, st.limit[c], st.scalars[S_T], st.pos, st.present,
                          st.gamma, st.speed, st.scalars[S_RADIUS], st.saf_cfg, st.obs_at,
                          st.s_start, st.s_col, st.s_vals, st.s_nbr, st.saf_acc, st.on,
                          st.events, 0, sc_a, sc_b, sc_nb)


@jit
def actuate_phase(st: Any) -> None:
    """After the laws: a sample's fresh readings into the delay ring (with a delay); then
    velocities for pymunk's bodies from the headings (at the step's speeds), and the
    headings advance; each agent's effort adds the step's turn rate."""
    flags = st.flags
    if flags[F_DELAY] > 0 and flags[F_SAMPLED] == 1:
        flags[F_DL_COUNT] = push(flags[F_STEP], flags[F_DL_COUNT], st.dl_step, st.held_j,
                                 st.held, st.e2_bar, st.u, st.dl_j, st.dl_held, st.dl_e2,
                                 st.dl_u)
    actuate(st.row_col, st.v_act, st.gamma, st.u, st.present, st.scalars[S_DT], st.vel)
    accumulate_effort(st.u, st.present, st.scalars[S_DT], st.effort)


@jit
def after_physics(st: Any, row: int, fill_previous: bool) -> tuple[int, int]:
    """pymunk's positions read back, the step's swept contact test of the pairs, and
    (``row`` >= 0) the frame at the step's end. Returns (a column whose position is not
    finite or -1, the number of close pairs in ``close``; the buffer is too small if the
    count exceeds its length). With obstacles the world then calls
    :func:`swept_obstacles_phase` (a separate kernel, so that a run without obstacles
    does not compile their tests)."""
    m = st.flags[F_N_LIVE]
    p0 = st.p0[:m]
    p1 = st.p1[:m]
    bad = read_positions(st.row_col, st.flat, st.pos, p0, st.live[:m], p1)
    if bad >= 0:
        return bad, 0
    n_close = swept(p0, p1, 2.0 * st.scalars[S_RADIUS], st.flags[F_BRUTE_MAX], st.best,
                    st.close)
    if row >= 0:
        record(row, st.scalars[S_T_NEW], st.present, st.pos, st.gamma, st.u, st.out_id,
               fill_previous, st.rec_t, st.rec_x, st.rec_y, st.rec_g, st.rec_u, st.rec_out)
    return -1, n_close


@jit
def tail_phase(st: Any) -> None:
    """The state at the step's end into the ring of the last seconds (its next slot):
    positions, the command of the step, and each follower's A and V of the step."""
    size = st.tail_t.shape[0]
    if size == 0:
        return
    i = st.flags[F_TAIL_COUNT] % size
    st.flags[F_TAIL_COUNT] += 1
    st.tail_t[i] = st.scalars[S_T_NEW]
    for c in range(st.present.shape[0]):
        here = st.present[c]
        st.tail_x[i, c] = st.pos[c, 0] if here else np.nan
        st.tail_y[i, c] = st.pos[c, 1] if here else np.nan
        st.tail_u[i, c] = st.u[c] if here else np.nan
        st.tail_a[i, c] = st.law_a[c] if here else np.nan
        st.tail_v[i, c] = st.law_v[c] if here else np.nan


@jit
def swept_phase(st: Any) -> int:
    """The swept test again (after the close-pair buffer grew)."""
    m = st.flags[F_N_LIVE]
    return swept(st.p0[:m], st.p1[:m], 2.0 * st.scalars[S_RADIUS], st.flags[F_BRUTE_MAX],
                 st.best, st.close)


@jit
def swept_obstacles_phase(st: Any) -> int:
    """The step's swept test of agents against obstacles (after :func:`after_physics`):
    the number of close agent-obstacle pairs in ``oclose`` (the buffer is too small if
    it exceeds its length)."""
    m = st.flags[F_N_LIVE]
    return swept_all(st.p0[:m], st.p1[:m], st.scalars[S_RADIUS], st.ob_start, st.ob_pts,
                     st.ob_rad, st.oclose)


@jit
def record_phase(st: Any, row: int, fill_previous: bool) -> None:
    """A frame outside a step (t = 0, after events, the end)."""
    record(row, st.scalars[S_T_NEW], st.present, st.pos, st.gamma, st.u, st.out_id,
           fill_previous, st.rec_t, st.rec_x, st.rec_y, st.rec_g, st.rec_u, st.rec_out)
