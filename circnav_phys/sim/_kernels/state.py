"""The world's arrays as one compiled object, so that a phase is one call with one argument.

numba checks and unboxes every argument of every call (~0.2 us per array): a phase with
thirty arrays would spend more time being called than computing. A ``StepState`` bundles
the arrays (the same memory the world's numpy arrays hold: writing either writes both)
and costs one unboxing per call. Fields are named as the world names its arrays; the
scalar slots ``scalars`` and ``flags`` are indexed by the constants below.
"""

from __future__ import annotations

from typing import Any

from numba import typeof, types
from numba.experimental import structref

from . import jit

__all__ = ["FIELDS", "StepState", "new_state", "state_type"]

# scalars (float64)
S_T, S_DT, S_TX, S_TY, S_THR, S_RADIUS, S_DEFAULT_SIGMA, S_T_NEW = range(8)
# ... and the slots only a batch's compiled step uses (sim/batch.py writes them from the
# world before it and reads them back after; a run alone keeps these in Python): the
# clock, the next sample's time and the sensor's period, the contact log's smallest
# distance and its time
S_CLOCK, S_NEXT_SENSE, S_PERIOD, S_MIN_D, S_MIN_T = range(8, 13)
N_SCALARS = 13
# flags (int64)
(F_STATIC, F_ESTIMATE, F_RATE_BODY, F_RAYCAST, F_SAMPLES, F_DEPTH, F_N_ORDER, F_SAMPLED,
 F_DENSE_MAX, F_BRUTE_MAX, F_N_OBS, F_N_LIVE, F_GIVEN, F_LAZY, F_TAIL_STRIDE,
 F_TAIL_COUNT, F_STEP, F_DELAY, F_COMM, F_DL_COUNT, F_RATE_NOW) = range(21)
# ... the batch's (as above): the step count, the step last sensed, the run's steps; the
# recorder's rows, last recorded step, whether the previous row's command is filled,
# its every and summary mode; whether the contact log has an episode open
(F_K, F_SENSED_K, F_N_STEPS, F_REC_N, F_REC_LAST_K, F_REC_FILLED, F_REC_EVERY,
 F_SUMMARY, F_OPEN) = range(21, 30)
# ... and sensor.delay_start: 1 for first_reading (the laws read t = 0's readings until
# one is a delay old), 0 for hold
F_DELAY_FIRST = 30
N_FLAGS = 31

#: The fields, in constructor order.
FIELDS = (
    # state of every column (agent)
    "ids", "pos", "gamma", "u", "speed", "present", "ranges", "limit",
    # laws: codes, gains, the current pair's e2_bar, directions
    "law", "role", "lead", "fol", "fol_e1", "fol_e2", "e2_bar", "sigma",
    # the graph
    "id_order", "id_rank", "out", "out_id", "order", "root", "reason", "culprit", "fixed",
    # what each follower holds of its out-neighbour, the rate estimator, turn-limit binds
    "held_j", "held", "prev", "binds",
    # monitors: on/off state, event rows, switch rows
    "on", "events", "switches",
    # present columns, observers, pymunk's body order, its velocity and position buffers
    "live", "obs", "row_col", "vel", "flat",
    # a sample: candidates and sightings
    "cand_start", "cand_cols", "s_start", "s_col", "s_vals", "s_flags",
    # a step's start and end positions (present agents), the swept test's outputs
    "p0", "p1", "best", "close",
    # the recorder's arrays, and its ring of the last seconds (with each follower's A, V)
    "rec_t", "rec_x", "rec_y", "rec_g", "rec_u", "rec_out", "law_a", "law_v", "tail_t",
    "tail_x", "tail_y", "tail_u", "tail_a", "tail_v",
    # imperfect actuation: the step's speeds, the commands, the lagging rates and lags
    "v_act", "u_cmd", "w_rate", "tau",
    # delays: the readings the laws use, a leader's delayed inputs and ring, the
    # followers' ring (a slot per sample: its step, neighbour, reading, e2_bar, rates)
    "use_j", "use_held", "use_e2", "lin", "lring", "dl_step", "dl_j", "dl_held", "dl_e2",
    "dl_u",
    # obstacles: packed (start, points, radius), bounding circles, the swept test's rows
    "ob_start", "ob_pts", "ob_rad", "ob_box", "oclose",
    # the safety filter (issue 14): settings per column, column -> observer index, each
    # sighting's neighbour heading and speed, the filter's counters
    "saf_cfg", "obs_at", "s_nbr", "saf_acc",
    # each agent's turn-rate effort: integral of |u| dt, of u^2 dt, and its time present
    "effort",
    # the phases' scratch memory: floats, integers, booleans (work.py)
    "wk_f", "wk_i", "wk_b",
    # scalars and flags
    "scalars", "flags",
)


@structref.register
class StepStateType(types.StructRef):
    def preprocess_fields(self, fields):  # type: ignore[no-untyped-def]
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class StepState(structref.StructRefProxy):  # type: ignore[misc]
    """The arrays of one world; built by :meth:`circnav_phys.sim.world.World._state`."""


structref.define_proxy(StepState, StepStateType, list(FIELDS))


def state_type(arrays: tuple[Any, ...]) -> StepStateType:
    """numba's type of the :class:`StepState` that :func:`new_state` makes of ``arrays``
    (in :data:`FIELDS` order), without compiling anything: what the phases are
    compiled for (sim/warmup.py compiles them ahead of a run)."""
    return StepStateType([(name, typeof(a)) for name, a in zip(FIELDS, arrays, strict=True)])


@jit
def new_state(ids, pos, gamma, u, speed, present, ranges, limit, law, role, lead, fol,
              fol_e1, fol_e2, e2_bar, sigma, id_order, id_rank, out, out_id, order, root,
              reason, culprit, fixed, held_j, held, prev, binds, on, events, switches,
              live, obs, row_col, vel, flat, cand_start, cand_cols, s_start, s_col, s_vals,
              s_flags, p0, p1, best, close, rec_t, rec_x, rec_y, rec_g, rec_u, rec_out,
              law_a, law_v, tail_t, tail_x, tail_y, tail_u, tail_a, tail_v, v_act, u_cmd,
              w_rate, tau, use_j, use_held, use_e2, lin, lring, dl_step, dl_j, dl_held,
              dl_e2, dl_u, ob_start, ob_pts, ob_rad, ob_box, oclose, saf_cfg, obs_at, s_nbr,
              saf_acc, effort, wk_f, wk_i, wk_b, scalars, flags):  # type: ignore[no-untyped-def]
    """A StepState from its arrays (compiled and cached: the proxy's own constructor is
    compiled anew in every process, which costs seconds)."""
    return StepState(ids, pos, gamma, u, speed, present, ranges, limit, law, role, lead,
                     fol, fol_e1, fol_e2, e2_bar, sigma, id_order, id_rank, out, out_id,
                     order, root, reason, culprit, fixed, held_j, held, prev, binds, on,
                     events, switches, live, obs, row_col, vel, flat, cand_start,
                     cand_cols, s_start, s_col, s_vals, s_flags, p0, p1, best, close,
                     rec_t, rec_x, rec_y, rec_g, rec_u, rec_out, law_a, law_v, tail_t,
                     tail_x, tail_y, tail_u, tail_a, tail_v, v_act, u_cmd, w_rate, tau,
                     use_j, use_held, use_e2, lin, lring, dl_step, dl_j, dl_held, dl_e2,
                     dl_u, ob_start, ob_pts, ob_rad, ob_box, oclose, saf_cfg, obs_at,
                     s_nbr, saf_acc, effort, wk_f, wk_i, wk_b, scalars, flags)
