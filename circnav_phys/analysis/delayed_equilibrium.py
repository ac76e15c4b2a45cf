"""Where a follower pair can rest when its readings are late (``sensor.delay``, issue 21).

:mod:`step_equilibrium` finds the Euler step's fixed points of a pair whose follower
senses its out-neighbour as it is. With ``sensor.delay`` = d = n dt, the follower's
law uses the reading taken n steps ago. In a formation that turns rigidly at omega the
whole geometry a reading shows is the present one turned back by omega d: the
out-neighbour's heading is gamma_j - omega d and the bearing lambda_ij - omega d, while
the follower's own heading is current. The law depends only on differences of those
angles (e1, e2 and the LOS rate, eq. (30)), so it sees the present state as if its own
heading were gamma_i + omega d. In the pair frame of :mod:`equilibrium` the delayed
step's fixed points are therefore the roots of

    g(e1) = u_i(p(e1), gamma_i = -e1 + omega d) - omega,

with ``p(e1)`` the step's position fixed point (:func:`step_equilibrium.step_p`). At
d = 0 this is step_equilibrium's function, whose formation is a double root (split by
the step into ``settles`` and ``boundary``); a delay adds a term of order omega d, so the
roots move by about sqrt(omega d): the stable one meets another root and both vanish.
For Case 1's admissible pairs that happens at d = 0.51, 0.79 and 1.06 ms with the shift
omega d taken as continuous at dt = 1 ms (docs/convergence.md; a simulated delay is a
whole number of steps: at dt = 1 ms, one step leaves only the pair 4->3 a point, two
steps none); from then on a pair has no collision-free place to rest.

Stability is decided by the map itself, not by V (with a delay V can rise): the step
``X_{k+1} = F(X_k, X_{k-n})`` of ``X = (x, y, e1)`` is linearised at each root by central
differences, and the companion matrix of the delayed recursion (size 3 (n + 1)) must have
every eigenvalue inside the unit circle. The out-neighbour is modelled as turning
steadily at omega (its own delayed equilibrium moves a paper leader's circle by
about (v sin(omega d) / k_r)^2, 2 mm at 1 ms for Case 1's leader, which is not modelled),
and the turn rate the follower is told is omega (a communication delay changes nothing
at a steady turn, but the stability is computed for ``communication_delay`` = d only).
"""

from __future__ import annotations

import cmath
import math
from typing import Any, NamedTuple

import numpy as np

from ..laws import follower
from .equilibrium import PairEquilibrium
from .step_equilibrium import step_p

__all__ = ["DelayedEquilibria", "DelayedPoint", "MAX_STABILITY_STEPS", "delayed_equilibria"]

#: Largest delay (steps) whose fixed points get a stability verdict (*choice*: the
#: companion matrix has 3 (n + 1) rows; at 200 steps its eigenvalues take ~0.1 s).
MAX_STABILITY_STEPS = 200
#: Grid of e1 on which g is scanned for roots (*choice*: 4,000 points over 2 pi, 1.6 mrad
#: apart; a pair of roots closer than that is found by minimising |g| between points).
_GRID = 4000


class DelayedPoint(NamedTuple):
    """One fixed point of the delayed step (pair frame of :mod:`equilibrium`)."""

    e1: float
    """Heading error gamma_j - gamma_i there (rad)."""
    x: float
    """Follower relative to its out-neighbour, along the out-neighbour's velocity (m)."""
    y: float
    """... and to its left (m)."""
    distance: float
    """|p|, the pair's centre distance (m)."""
    margin: float
    """V - V(equilibrium) of the law's reading there (rad^2)."""
    stable: bool | None
    """Every eigenvalue of the linearised delayed map inside the unit circle; None when
    the delay is longer than :data:`MAX_STABILITY_STEPS` steps (not computed)."""
    collision_free: bool
    """``distance > 2 R_s``."""


class DelayedEquilibria(NamedTuple):
    """The delayed step's fixed points of one pair within the barrier |z2| < eta."""

    delay: float
    """s: the delay modelled (whole steps)."""
    points: tuple[DelayedPoint, ...]
    """Every fixed point found, by increasing e1."""
    collision_free: bool | None
    """Some fixed point is stable and collision-free: a formation the pair can rest in.
    None when stability was not computed and a collision-free point exists."""
    note: str
    """What was not computed, else empty."""

    def as_dict(self) -> dict[str, Any]:
        """JSON form (``circnav check --json`` ``delayed_equilibria``; summary.json's
        convergence evidence): distances in m, angles in rad, margins in rad^2."""
        return {"delay": self.delay, "collision_free": self.collision_free,
                "note": self.note,
                "points": [{"e1": p.e1, "x": p.x, "y": p.y, "distance": p.distance,
                            "margin": p.margin if math.isfinite(p.margin) else None,
                            "stable": p.stable, "collision_free": p.collision_free}
                           for p in self.points]}


def _law(eq: PairEquilibrium, gamma_i: float, rel: complex, shift: float, mu: float,
         kappa: float, eta: float) -> follower.FollowerTerms:
    """The law for the follower at heading ``gamma_i`` reading ``rel`` (= p of the
    reading, j's frame) with j's heading ``-shift`` (the reading's age times omega)."""
    return follower.follower_turn_rate(
        gamma_i, eq.v_i, gamma_j=-shift, speed_j=eq.v_j, gamma_j_dot=eq.omega,
        r_ij=abs(rel), lambda_ij=math.atan2(-rel.imag, -rel.real) - shift, e1_bar=eq.e1_bar,
        e2_bar=eq.e2_bar, mu=mu, kappa=kappa, eta=eta)


def _stable(eq: PairEquilibrium, point: tuple[float, float, float], n: int, dt: float,
            mu: float, kappa: float, eta: float) -> bool:
    """The linearised ``X_{k+1} = F(X_k, X_{k-n})`` at the fixed point is stable."""
    w = eq.omega
    turn = cmath.exp(-1j * w * dt)

    def f(now: np.ndarray, old: np.ndarray) -> np.ndarray:
        p = complex(now[0], now[1])
        e1 = float(now[2])
        terms = _law(eq, -e1, complex(old[0], old[1]), w * n * dt, mu, kappa, eta)
        q = turn * (p + dt * (eq.v_i * cmath.exp(-1j * e1) - eq.v_j))
        return np.array([q.real, q.imag, e1 + dt * (w - terms.u)])

    x0 = np.array(point)
    scale = np.array([1e-6 * max(1.0, abs(point[0]) + abs(point[1]))] * 2 + [1e-7])
    j_now = np.zeros((3, 3))
    j_old = np.zeros((3, 3))
    for k in range(3):
        dx = np.zeros(3)
        dx[k] = scale[k]
        j_now[:, k] = (f(x0 + dx, x0) - f(x0 - dx, x0)) / (2 * scale[k])
        j_old[:, k] = (f(x0, x0 + dx) - f(x0, x0 - dx)) / (2 * scale[k])
    if n == 0:
        m = j_now + j_old
    else:
        m = np.zeros((3 * (n + 1), 3 * (n + 1)))
        m[:3, :3] = j_now
        m[:3, 3 * n:] = j_old
        m[3:, :-3] = np.eye(3 * n)
    if not np.all(np.isfinite(m)):
        return False
    return bool(np.max(np.abs(np.linalg.eigvals(m))) < 1.0)


def delayed_equilibria(eq: PairEquilibrium, *, mu: float, kappa: float, eta: float,
                       dt: float, delay: float, safety_radius: float) -> DelayedEquilibria:
    """Every fixed point of the pair's delayed Euler step with ``|z2| < eta`` (module
    doc), with its distance and stability; ``delay`` is a whole number of steps."""
    from scipy.optimize import brentq, minimize_scalar  # scipy is slow to import

    n = round(delay / dt)
    shift = eq.omega * n * dt

    def terms(e1: float) -> follower.FollowerTerms:
        return _law(eq, -e1, step_p(eq, e1, dt), shift, mu, kappa, eta)

    def g(e1: float) -> float:
        return terms(e1).u - eq.omega

    def inside(e1: float) -> bool:
        return abs(terms(e1).z2) < eta

    grid = eq.e1_bar + np.linspace(-math.pi, math.pi, _GRID + 1)
    vals = np.array([g(float(e)) if inside(float(e)) else math.nan for e in grid])
    roots: list[float] = []
    for k in range(_GRID):
        a, b = float(grid[k]), float(grid[k + 1])
        ga, gb = vals[k], vals[k + 1]
        if not (math.isfinite(ga) and math.isfinite(gb)):
            continue
        if ga == 0.0:
            roots.append(a)
        elif ga * gb < 0.0:
            mid = brentq(g, a, b, xtol=1e-15)
            if abs(g(mid)) < 1e-6 * max(1.0, abs(eq.omega)):  # a root, not a pole
                roots.append(mid)
        elif k > 0 and vals[k - 1] * ga > 0.0 and abs(ga) < abs(vals[k - 1]) \
                and abs(ga) <= abs(gb):
            # |g| has a local minimum near a: two roots may hide between grid points
            sign = math.copysign(1.0, ga)
            lo, hi = float(grid[k - 1]), b
            vertex = minimize_scalar(lambda e, sign=sign: sign * g(e), bounds=(lo, hi),
                                     method="bounded", options={"xatol": 1e-13})
            e_v = float(vertex.x)
            if sign * g(e_v) < 0.0:
                roots += [brentq(g, lo, e_v, xtol=1e-15), brentq(g, e_v, hi, xtol=1e-15)]
    v_eq = follower.lyapunov(0.0, eq.e2_bar, e2_bar=eq.e2_bar, mu=mu, eta=eta)
    points = []
    check = n <= MAX_STABILITY_STEPS
    for e1 in sorted(set(roots)):
        p = step_p(eq, e1, dt)
        t = terms(e1)
        stable = _stable(eq, (p.real, p.imag, e1), n, dt, mu, kappa, eta) if check else None
        points.append(DelayedPoint(e1, p.real, p.imag, abs(p), t.V - v_eq, stable,
                                   abs(p) > 2.0 * safety_radius))
    free = [pt for pt in points if pt.collision_free]
    if any(pt.stable for pt in free):
        exists: bool | None = True
    elif free and not check:
        exists = None
    else:
        exists = False
    note = "" if check else (f"stability not computed: {n} steps of delay is more than"
                             f" {MAX_STABILITY_STEPS}")
    return DelayedEquilibria(n * dt, tuple(points), exists, note)
