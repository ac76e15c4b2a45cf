"""The safety filter in the world step (compiled twin of circnav_phys/laws/safety.py).

:func:`barrier_constraint`, :func:`backup_constraint` and :func:`solve_turn_rate` are
line-for-line ports of their namesakes in :mod:`circnav_phys.laws.safety`;
:func:`filter_command` builds one agent's constraints from every sighting of its held
sensor sample and applies the solution, with the filter's counters and its
``filter_infeasible`` and ``filter_uncertified`` monitors. tests/laws/test_safety.py
compares the ports with the readable module on random inputs.
"""

from __future__ import annotations

import math

import numpy as np

from . import jit
from .events import event
from .work import take

BOUND = -1
NONE = -2
TIE = 1e-9  # circnav_phys.laws.safety.TIE

# Monitor kind set here (a column of the world's monitor on-state, after graph.py's).
MON_FILTER_INFEASIBLE = 5
# ... and when a sighting is inside the barrier's radius (the cone is undefined there:
# the certificate does not cover the state; value: its range, extra: its column).
MON_FILTER_UNCERTIFIED = 6
# ... whose extra2 column says why (issue 22): a sighting inside the cone's radius
# (NONE), a backup barrier h < 0 (U_BACKUP), a constraint that is not a number
# (U_NONFINITE; value: nan).
U_BACKUP, U_NONFINITE = 1, 2
# Per-agent settings columns (cfg): enabled (0/1), rate k (1/s), margin (of 2 R_s),
# neighbour_motion turning (0/1), the share of each constraint taken (1 or 0.5), the
# barrier (K_CONE or K_BACKUP), the backup's signed turn rate s W (rad/s), the filter's
# view (m; 0: the held sample's sightings, else every present agent within it, read
# exactly: safety.range, issue 22).
C_ON, C_RATE, C_MARGIN, C_TURNING, C_SHARE, C_KIND, C_TURN, C_VIEW = range(8)
N_CFG = 8
K_CONE, K_BACKUP = 0.0, 1.0
# Per-agent counters (acc): filtered steps, active steps (command changed), infeasible
# steps, sum |change| (rad/s), max |change| (rad/s), first infeasible time (s; nan),
# uncertified steps (a sighting the barrier does not certify), whether the agent's
# first filtered step was uncertified (0/1: issue 22's certified start), how many
# neighbours entered its view uncertified (the first step's included), and the time of
# the first such entry (s; nan). Columns N_ACC + j (one per agent column j): the number
# (1, 2, ...) of the agent's last filtered step that had j among its constraints (0:
# none), which is how an entry into view is told from a neighbour already seen: j was
# seen at the previous filtered step if its column holds that step's number, A_STEPS.
# (A number, not a 0/1 flag, so that nothing is cleared per step: clearing n flags per
# filtering agent made the step O(n^2) in the team's size.)
(A_STEPS, A_ACTIVE, A_INFEASIBLE, A_SUM, A_MAX, A_FIRST, A_UNCERTIFIED, A_START,
 A_ENTRIES, A_ENTRY_T) = range(10)
N_ACC = 10
# Sighting neighbour state (s_nbr columns) at the sample: heading (rad), speed (m/s),
# turn rate (rad/s: the body's over the last step; 0 with neighbour_rate estimate).
N_HEADING, N_SPEED, N_RATE = 0, 1, 2


@jit
def _sided(g: float, px: float, py: float) -> float:
    """:func:`circnav_phys.laws.safety._sided`."""
    limit = TIE * math.hypot(px, py)
    if abs(g) <= limit:
        return limit
    return g


@jit
def barrier_constraint(px: float, py: float, vx: float, vy: float, ax: float,
                       ay: float, gamma: float, speed: float, r: float, k: float,
                       contact: float) -> tuple[float, float, float, bool]:
    """(a, b, h, inside): :func:`circnav_phys.laws.safety.barrier_constraint`."""
    vn = math.hypot(vx, vy)
    pv = px * vx + py * vy
    nx = -math.sin(gamma)
    ny = math.cos(gamma)
    pn = px * nx + py * ny
    if vn == 0.0:
        return 0.0, 0.0, 0.0, False
    p2 = px * px + py * py
    inside = not p2 > r * r
    s2 = p2 - r * r if not inside else p2 - contact * contact
    if s2 > 0.0:
        s = math.sqrt(s2)
        h = pv + vn * s
        vnn = vx * nx + vy * ny
        a = -speed * _sided(pn + s * vnn / vn, px, py)
        b = (vn * vn + vn * pv / s + (px + s * vx / vn) * ax + (py + s * vy / vn) * ay
             + k * h)
        return a, b, h, inside
    h = pv
    a = -speed * _sided(pn, px, py)
    b = vn * vn + px * ax + py * ay + k * h
    return a, b, h, True


@jit
def backup_constraint(px: float, py: float, gamma_j: float, speed_j: float,
                      gamma: float, speed: float, turn: float, r: float, k: float
                      ) -> tuple[float, float, float, bool]:
    """(a, b, h, inside): :func:`circnav_phys.laws.safety.backup_constraint`."""
    dx = -speed_j * math.sin(gamma_j) + speed * math.sin(gamma)
    dy = speed_j * math.cos(gamma_j) - speed * math.cos(gamma)
    mx = -dx / turn
    my = -dy / turn
    cx = px - mx
    cy = py - my
    c_len = math.hypot(cx, cy)
    m_len = math.hypot(mx, my)
    h = c_len - m_len - r
    ux = (cx / c_len if c_len > 0.0 else 0.0) + (mx / m_len if m_len > 0.0 else 0.0)
    uy = (cy / c_len if c_len > 0.0 else 0.0) + (my / m_len if m_len > 0.0 else 0.0)
    a = (speed / turn) * (ux * math.cos(gamma) + uy * math.sin(gamma))
    return a, k * h - a * turn, h, not h >= 0.0


@jit
def solve_turn_rate(u: float, a: np.ndarray, b: np.ndarray, m_count: int,
                    limit: float) -> tuple[float, bool, float, int, int, bool]:
    """(w, feasible, violation, conflict 0, conflict 1, finite) for ``a[:m_count]``,
    ``b[:m_count]``: :func:`circnav_phys.laws.safety.solve_turn_rate`."""
    lo_end = -math.inf
    hi_end = math.inf
    lo_arg = NONE
    hi_arg = NONE
    flat = NONE
    undefined = NONE
    for m in range(m_count):
        if not (math.isfinite(a[m]) and math.isfinite(b[m])):
            if undefined == NONE:
                undefined = m
            continue
        x = -b[m] / a[m] if a[m] != 0.0 else math.nan
        if not math.isfinite(x):
            if b[m] < 0.0 and flat == NONE:
                flat = m
        elif a[m] > 0.0:
            if x > lo_end:
                lo_end = x
                lo_arg = m
        elif x < hi_end:
            hi_end = x
            hi_arg = m
    finite = undefined == NONE and not math.isnan(u) and not math.isnan(limit)
    if math.isnan(limit):
        limit = math.inf
    lo = max(lo_end, -limit)
    hi = min(hi_end, limit)
    if lo <= hi:
        w = min(max(u, lo), hi)
        if not finite:
            return w, False, math.nan, undefined, NONE, False
        if flat == NONE:
            return w, True, 0.0, NONE, NONE, True
        return w, False, 0.0, flat, NONE, True
    if lo_end > hi_end:
        w = min(max(0.5 * (lo_end + hi_end), -limit), limit)
        c0, c1 = lo_arg, hi_arg
    elif lo_end > limit:
        w = limit
        c0, c1 = lo_arg, BOUND
    else:
        w = -limit
        c0, c1 = BOUND, hi_arg
    violation = max(lo_end - w, w - hi_end, 0.0)
    if not finite:
        return w, False, math.nan, undefined, NONE, False
    return w, False, violation, c0, c1, True


@jit
def filter_rows(work: np.ndarray, at: int, n: int) -> tuple[np.ndarray, np.ndarray,
                                                               np.ndarray]:
    """:func:`filter_command`'s scratch rows for ``n`` constraints (``a``, ``b``, ``nb``)
    taken from the float scratch ``work`` from offset ``at`` (work.py)."""
    a, at = take(work, at, n)
    b, at = take(work, at, n)
    nb, _ = take(work, at, 2 * n)
    return a, b, nb.reshape((n, 2))


@jit
def filter_command(c: int, u: float, limit: float, t: float, pos: np.ndarray,
                   present: np.ndarray, gamma: np.ndarray, speed: np.ndarray,
                   radius: float, cfg: np.ndarray, obs_at: np.ndarray,
                   s_start: np.ndarray, s_col: np.ndarray, s_vals: np.ndarray,
                   s_nbr: np.ndarray, acc: np.ndarray, on: np.ndarray, events: np.ndarray,
                   n_ev: int, a: np.ndarray, b: np.ndarray, nb: np.ndarray
                   ) -> tuple[float, int]:
    """Agent ``c``'s command ``u`` (its law's, after the turn-rate limit ``limit``)
    through the filter: (the command to apply, n_ev).

    The neighbours: with no view (cfg C_VIEW = 0) every sighting of the held sample
    (``s_start``/``s_col``/``s_vals``: range and bearing as sensed; ``s_nbr``: the
    neighbour's heading, speed and turn rate at the sample); with a view, every present
    agent within it, its position (``pos``), heading and speed now. The agent's own
    heading and speed are now's. ``a``, ``b``: scratch arrays, ``nb`` (.., 2) scratch of
    each constraint's column and range, all at least as long as the agent's sightings
    and the number of columns. Counts the step in ``acc`` and sets the
    ``filter_infeasible`` monitor (value: the violation in rad/s; extra columns: the
    neighbours' columns in conflict, BOUND or NONE) and the ``filter_uncertified`` one
    (a neighbour the barrier does not certify: within the cone's radius, or with a
    backup barrier h < 0; or a constraint that is not a number, when the step is never
    feasible). The cone's barrier is that of ``barrier_constraint`` (its radius r, the
    cone of 2 R_s inside r), the backup's that of ``backup_constraint`` with the agent's
    share of k. ``A_START`` records whether the agent's first filtered step had a
    neighbour with h < 0 or uncertified, ``A_ENTRIES`` how many neighbours were so at
    the step they entered its constraints (issue 22)."""
    m_count = 0
    worst_m = -1  # the uncertified neighbour reported: the nearest
    start_bad = False  # some neighbour with h < 0 or not certified (for A_START)
    view = cfg[c, C_VIEW]
    ob = obs_at[c]
    r = 2.0 * radius * (1.0 + cfg[c, C_MARGIN])
    k = cfg[c, C_RATE]
    backup = cfg[c, C_KIND] == K_BACKUP
    g = gamma[c]
    v = speed[c]
    vix = v * math.cos(g)
    viy = v * math.sin(g)
    n_q = 0
    first = 0
    if view > 0.0:
        n_q = pos.shape[0]
    elif ob >= 0:
        first = s_start[ob]
        n_q = s_start[ob + 1] - first
    for q in range(n_q):
        if view > 0.0:
            j = q
            if j == c or not present[j]:
                continue
            px = pos[j, 0] - pos[c, 0]
            py = pos[j, 1] - pos[c, 1]
            rng = math.hypot(px, py)
            if not rng <= view:
                continue
            gj = gamma[j]
            vj = speed[j]
            wj_rate = 0.0
        else:
            j = s_col[first + q]
            rng = s_vals[first + q, 0]
            brg = s_vals[first + q, 1]
            gj = s_nbr[first + q, N_HEADING]
            vj = s_nbr[first + q, N_SPEED]
            wj_rate = s_nbr[first + q, N_RATE]
            px = rng * math.cos(brg)
            py = rng * math.sin(brg)
        if backup:
            # the share applies to the class-K term: a (w - s W) + share k h >= 0
            ca, cb, ch, inside = backup_constraint(px, py, gj, vj, g, v, cfg[c, C_TURN],
                                                   r, k * cfg[c, C_SHARE])
        else:
            cj = math.cos(gj)
            sj = math.sin(gj)
            wj = vj * wj_rate if cfg[c, C_TURNING] > 0.0 else 0.0
            ca, cb, ch, inside = barrier_constraint(
                px, py, vj * cj - vix, vj * sj - viy, -wj * sj, wj * cj, g, v, r, k,
                2.0 * radius)
            cb = cb * cfg[c, C_SHARE]  # a half share: a w >= -b / 2
        bad = inside or not ch >= 0.0
        if bad:
            start_bad = True
        if inside and (worst_m < 0 or rng < nb[worst_m, 1]):
            worst_m = m_count
        last = acc[c, N_ACC + j]  # seen at the previous filtered step: its number
        if not (last > 0.0 and last == acc[c, A_STEPS]) and (
                bad or not (math.isfinite(ca) and math.isfinite(cb))):
            acc[c, A_ENTRIES] += 1.0  # j enters the agent's constraints uncertified
            if math.isnan(acc[c, A_ENTRY_T]):
                acc[c, A_ENTRY_T] = t
        a[m_count] = ca
        b[m_count] = cb
        nb[m_count, 0] = j
        nb[m_count, 1] = rng
        m_count += 1
    for m in range(m_count):
        acc[c, N_ACC + int(nb[m, 0])] = acc[c, A_STEPS] + 1.0  # this step's number
    w, feasible, violation, c0, c1, finite = solve_turn_rate(u, a, b, m_count, limit)
    change = abs(w - u)
    if acc[c, A_STEPS] == 0.0 and (start_bad or not finite):
        acc[c, A_START] = 1.0
    acc[c, A_STEPS] += 1.0
    if w != u:
        acc[c, A_ACTIVE] += 1.0
    acc[c, A_SUM] += change
    acc[c, A_MAX] = max(acc[c, A_MAX], change)
    if not feasible:
        acc[c, A_INFEASIBLE] += 1.0
        if math.isnan(acc[c, A_FIRST]):
            acc[c, A_FIRST] = t
        if not on[c, MON_FILTER_INFEASIBLE] and finite:
            on[c, MON_FILTER_INFEASIBLE] = True
            # extra columns: the constraints in conflict (neighbour columns, BOUND, NONE)
            n_ev = event(events, n_ev, t, c, MON_FILTER_INFEASIBLE, violation,
                         nb[c0, 0] if c0 >= 0 else c0, nb[c1, 0] if c1 >= 0 else c1)
    else:
        on[c, MON_FILTER_INFEASIBLE] = False
    if worst_m >= 0 or not finite:
        acc[c, A_UNCERTIFIED] += 1.0
        if not on[c, MON_FILTER_UNCERTIFIED]:
            on[c, MON_FILTER_UNCERTIFIED] = True
            if not finite:
                n_ev = event(events, n_ev, t, c, MON_FILTER_UNCERTIFIED, math.nan,
                             nb[c0, 0] if c0 >= 0 else NONE, U_NONFINITE)
            else:
                n_ev = event(events, n_ev, t, c, MON_FILTER_UNCERTIFIED, nb[worst_m, 1],
                             nb[worst_m, 0], U_BACKUP if backup else NONE)
    else:
        on[c, MON_FILTER_UNCERTIFIED] = False
    return w, n_ev
