"""Safety filters for any law: two control barrier functions, each solved for one input
in closed form (issues 14 and 22; docs/safety.md).

**The collision cone** (``filter: cbf``). The construction is the collision-cone CBF of
Thontepu et al., "Collision Cone Control Barrier Functions for Kinematic Obstacle
Avoidance in UGVs" (ACC 2023), written for a constant-speed unicycle whose only input
is its turn rate ``w``. For one sensed disk, with ``p`` the neighbour's centre relative
to the agent's and ``v`` its velocity relative to the agent's,

    h = p . v + |v| sqrt(|p|^2 - r^2),     r = 2 R_s (1 + margin),

is >= 0 exactly when ``v`` points outside the cone of directions along which the
neighbour, moving straight on, would come within ``r`` (the cone's half-angle is
asin(r / |p|)). The agent's own velocity turns with ``w`` (``v_i' = v_i w n_i``,
``n_i = (-sin gamma, cos gamma)``); the neighbour's acceleration ``a_j`` is zero as
in the published construction (its velocity held: ``neighbour_motion: straight``), or
its sensed turn rate held (``a_j = v_j w_j n_j``, ``turning``: the paper's follower
senses its neighbour's turn rate; docs/safety.md measures both). So ``h`` has relative
degree one in ``w``:

    h' = |v|^2 + |v| (p . v) / S + (p + S v / |v|) . a_j
         - v_i w (p . n_i + S (v . n_i) / |v|),          S = sqrt(|p|^2 - r^2),

and the barrier condition h' >= -k h is one half-line ``a w + b >= 0`` on the agent's
turn rate (:func:`barrier_constraint`). Inside ``r`` the cone of radius ``r`` is
undefined; the cone of the contact radius 2 R_s still is (until the disks touch), and
it is the one used there (issue 22: the condition of h = p . v used before could stay
idle while the law turned the pair into contact); such a sighting is uncertified.

**The turning-circle backup** (``filter: backup``, :func:`backup_constraint`; Squires,
Pierpaoli, Konda, Coogan and Egerstedt, "Composition of safety constraints with
applications to decentralized fixed-wing collision avoidance", IEEE TCST, and their
constructive barrier certificates, CCTA 2018; backup CBFs: Gurriet et al., IEEE Access
2020). The backup manoeuvre is every agent turning at ``turn`` = s W (rad/s, one sign s
agreed by all, the same W for all). Agent i then circles the fixed centre
c_i = x_i + (v_i / turn) n_i with the arm m_i = x_i - c_i, and every arm rotates at the
same rate: M = m_j - m_i keeps its length and C = c_j - c_i is fixed, so the pair's
distance over the manoeuvre is |C + M(t)|, whose minimum over a turn is exactly
| |C| - |M| |. The barrier

    h = |C| - |M| - r

is >= 0 only if the joint backup never brings the pair within r, and the joint backup
keeps h constant. Its derivative is linear in each agent's deviation from the backup:

    h' = a_i (w_i - turn) + a_j (w_j - turn),   a_i = (v_i / turn) (C/|C| + M/|M|) . t_i

(t_i the agent's heading; a_j the same seen from j, with C and M reversed), so the
half-line each agent meets, a_i (w_i - turn) + k_share h >= 0, is met by the backup
command itself wherever h >= 0: within any bound >= W, for every neighbour at once.
With half shares (k_share = k / 2) the two agents' halves add up to the pair's
condition h' >= -k h; with whole shares to h' >= -2 k h, a barrier condition too.

Every sensed disk gives one half-line; intersected with the turn-rate bound they leave
an interval, and the filter applies the point of it nearest the law's command
(:func:`solve_turn_rate`): a command that meets every constraint is applied unchanged,
bit for bit.

When the interval is empty the least-violating command is applied: the one that
minimises the largest violation, each constraint's violation measured in rad/s (how far
``w`` is from its half-line). In closed form: with L the largest lower end and H the
smallest upper end, w = (L + H) / 2 if L > H, else the bound nearest the half-lines;
clipped to the bound either way. A constraint whose end -b / a is not a finite number
(``a`` zero, or so small that the end overflows) cannot be moved by turning: it is in
conflict if ``b < 0``. A constraint, command or bound that is not a number (nan; an
infinite ``a`` or ``b``) leaves nothing to certify: the solution is then never
feasible and says so (``Solution.finite``).

In an exactly symmetric approach (head-on along the line of centres) turning either way
helps the cone alike and its ``a`` is zero up to rounding, whose sign would then choose
each agent's side at random, so that two agents may turn into each other. This module
adds a convention to the published construction there: a bracket of ``a`` within
``TIE |p|`` of zero is taken as ``TIE |p|``, asking for a turn to the agent's right
(clockwise), as both ships do in a head-on encounter at sea (COLREG rule 14).

With ``share: half`` (Wang, Ames and Egerstedt, "Safety barrier certificates for
collisions-free multirobot systems", IEEE Transactions on Robotics 33(3), 2017: the
decentralised split) each agent meets ``a w + b / 2 >= 0`` of the cone: two agents that
both filter, each assuming the other straight, then meet the whole condition together
(h is the same seen from either agent), which the whole share does not promise.

These are the readable reference; the compiled twin the world step uses
(:mod:`circnav_phys.sim._kernels.safety`) is tested against this module on random inputs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

__all__ = ["BOUND", "NONE", "TIE", "Constraint", "Solution", "backup_constraint",
           "backup_reach", "barrier_constraint", "solve_turn_rate"]

#: The side convention's threshold (relative to |p|): an approach symmetric to this
#: tolerance has no side that the geometry prefers (module docstring).
TIE = 1e-9
#: ``Solution.conflict`` entries: the turn-rate bound, or no constraint.
BOUND = -1
NONE = -2


class Constraint(NamedTuple):
    """One sensed disk's barrier condition ``a w + b >= 0`` on the agent's turn rate."""

    a: float
    """Coefficient of w (m^2/s^2 per rad/s for the cone; m per rad for the backup)."""
    b: float
    """The rest (m^2/s^2; m/s for the backup), the class-K term included."""
    h: float
    """The barrier's value (m^2/s for the cone, m for the backup); >= 0 where the
    certificate holds."""
    inside: bool
    """The state is outside what the barrier certifies: for the cone, the centres within
    r (the cone of 2 R_s is used instead, or, once the disks touch, the condition of
    h = p . v: move apart); for the backup, h < 0."""


class Solution(NamedTuple):
    """The filtered command."""

    w: float
    """The turn rate to apply (rad/s), within the bound."""
    feasible: bool
    """Every constraint met within the bound (never with a non-finite input)."""
    violation: float
    """The largest violation of the applied command (rad/s); 0 when feasible, and 0
    when only a zero-coefficient constraint is violated."""
    conflict: tuple[int, int]
    """The constraints in conflict when infeasible (indices into the list given, or
    BOUND for the turn-rate bound); (NONE, NONE) when feasible. With a non-finite
    constraint: (its index, NONE)."""
    finite: bool = True
    """Every constraint, the command and the bound were numbers (the bound may be
    inf); False: the certificate could not be evaluated (a ``filter_uncertified``
    event), the non-finite constraints left out of the solution."""


def _sided(g: float, px: float, py: float) -> float:
    """The bracket of ``a`` (= -v_i g), with the side convention: within rounding of
    zero (|g| <= TIE |p|) it is taken as +TIE |p|, so the constraint asks for a turn to
    the agent's right (clockwise)."""
    limit = TIE * math.hypot(px, py)
    if abs(g) <= limit:
        return limit
    return g


def barrier_constraint(px: float, py: float, vx: float, vy: float, ax: float,
                       ay: float, gamma: float, speed: float, r: float, k: float,
                       contact: float) -> Constraint:
    """The collision cone's half-line ``a w + b >= 0`` of one neighbour.

    ``(px, py)`` (m): the neighbour's centre relative to the agent's (range and bearing
    as sensed); ``(vx, vy)`` (m/s): its velocity relative to the agent's (its sensed
    heading and speed, the agent's own); ``(ax, ay)`` (m/s^2): its acceleration (its
    sensed turn rate held); ``gamma`` (rad), ``speed`` (m/s): the agent's
    heading and speed; ``r`` (m): the barrier's radius; ``k`` (1/s): the class-K gain;
    ``contact`` (m, <= r): the contact distance 2 R_s, whose cone is used inside ``r``.
    With no relative velocity (|v| = 0) nothing approaches: the constraint is empty
    (a = b = 0).
    """
    vn = math.hypot(vx, vy)
    pv = px * vx + py * vy
    nx = -math.sin(gamma)
    ny = math.cos(gamma)
    pn = px * nx + py * ny
    if vn == 0.0:
        return Constraint(0.0, 0.0, 0.0, False)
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
        return Constraint(a, b, h, inside)
    h = pv
    a = -speed * _sided(pn, px, py)
    b = vn * vn + px * ax + py * ay + k * h
    return Constraint(a, b, h, True)


def backup_constraint(px: float, py: float, gamma_j: float, speed_j: float,
                      gamma: float, speed: float, turn: float, r: float,
                      k: float) -> Constraint:
    """The turning-circle backup's half-line ``a w + b >= 0`` of one neighbour.

    ``(px, py)`` (m): the neighbour's centre relative to the agent's; ``gamma_j`` (rad),
    ``speed_j`` (m/s): its sensed heading and speed; ``gamma``, ``speed``: the agent's;
    ``turn`` (rad/s, nonzero): the backup turn rate s W every agent agrees on; ``r``
    (m): the barrier's radius; ``k`` (1/s): the class-K gain times the agent's share
    (k / 2 for half shares). The condition is a (w - turn) + k h >= 0, so
    b = k h - a turn: the backup command meets it wherever h >= 0.
    """
    # D = v_j n_j - v_i n_i; the arms are m = -(v / turn) n, so M = -D / turn and
    # C = p - M = p + D / turn.
    dx = -speed_j * math.sin(gamma_j) + speed * math.sin(gamma)
    dy = speed_j * math.cos(gamma_j) - speed * math.cos(gamma)
    mx = -dx / turn
    my = -dy / turn
    cx = px - mx
    cy = py - my
    c_len = math.hypot(cx, cy)
    m_len = math.hypot(mx, my)
    h = c_len - m_len - r
    # unit vectors; a zero vector (C = 0 only with h < 0; M = 0: equal arms, which the
    # agent's own turn cannot shorten) contributes nothing
    ux = (cx / c_len if c_len > 0.0 else 0.0) + (mx / m_len if m_len > 0.0 else 0.0)
    uy = (cy / c_len if c_len > 0.0 else 0.0) + (my / m_len if m_len > 0.0 else 0.0)
    a = (speed / turn) * (ux * math.cos(gamma) + uy * math.sin(gamma))
    return Constraint(a, k * h - a * turn, h, not h >= 0.0)


def backup_reach(speed_i: float, speed_j: float, turn_rate: float, r: float) -> float:
    """The distance (m) beyond which a pair's backup barrier cannot be negative:
    r + 2 (v_i + v_j) / W. With rho = v / W the turning radius, |C| >= d - rho_i - rho_j
    and |M| <= rho_i + rho_j, so h = |C| - |M| - r >= d - r - 2 (rho_i + rho_j) (issue 22;
    tested against random states): a filter that sees every pair from this distance on
    sees it while h >= 0."""
    return r + 2.0 * (speed_i + speed_j) / turn_rate


def solve_turn_rate(u: float, a: Sequence[float], b: Sequence[float],
                    limit: float) -> Solution:
    """The turn rate nearest the law's command ``u`` (rad/s, within ``[-limit,
    limit]``) that meets every ``a[k] w + b[k] >= 0``; if none does, the
    least-violating one (module docstring)."""
    lo_end = -math.inf
    hi_end = math.inf
    lo_arg = NONE
    hi_arg = NONE
    flat = NONE  # a violated constraint that turning cannot move
    undefined = NONE  # the first constraint that is not a pair of finite numbers
    for m in range(len(a)):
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
            return Solution(w, False, math.nan, (undefined, NONE), False)
        if flat == NONE:
            return Solution(w, True, 0.0, (NONE, NONE))
        return Solution(w, False, 0.0, (flat, NONE))
    if lo_end > hi_end:
        w = min(max(0.5 * (lo_end + hi_end), -limit), limit)
        pair = (lo_arg, hi_arg)
    elif lo_end > limit:
        w = limit
        pair = (lo_arg, BOUND)
    else:
        w = -limit
        pair = (BOUND, hi_arg)
    violation = max(lo_end - w, w - hi_end, 0.0)
    if not finite:
        return Solution(w, False, math.nan, (undefined, NONE), False)
    return Solution(w, False, violation, pair)
