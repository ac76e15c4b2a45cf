"""The paper's laws for all agents in one pass (compiled twin of leader.py / follower.py).

:func:`leader_u` and :func:`follower_u` are line-for-line ports of
:func:`circnav_phys.laws.leader.leader_turn_rate` and
:func:`circnav_phys.laws.follower.follower_turn_rate` (same operations in the same order);
:func:`guide` evaluates every agent's law in graph order, so each follower sees its
out-neighbour's command of this step, applies the turn-rate limits and the turn-rate lag
(:func:`lag_step`, twin of :func:`circnav_phys.scenario.actuation.lag_step`), and updates the
runtime monitors. tests/sim/test_kernels.py compares the ports with the readable laws on
random states.
"""

from __future__ import annotations

import math

import numpy as np

from . import jit
from .events import event
from .safety import filter_command, filter_rows

PI = math.pi
TWO_PI = 2.0 * math.pi

# Law codes (World: LAW_CODES maps registry names to these).
LAW_PAPER = 0
LAW_CONSTANT_TURN = 1
LAW_PYTHON = 2  # evaluated by the world in Python, not here
ROLE_LEADER = 0
ROLE_FOLLOWER = 1

# Leader gains columns, follower gains columns.
LK_R, LALPHA, LK_PHI, LBETA, LW_LIMIT = 0, 1, 2, 3, 4
FMU, FKAPPA, FETA = 0, 1, 2

# Held observation columns (what a follower senses of its out-neighbour).
H_RANGE, H_BEARING, H_ALPHA, H_HEADING, H_RATE, H_SPEED = 0, 1, 2, 3, 4, 5

# Monitor kinds evaluated here (columns of the monitor on-state).
MON_SATURATION, MON_SINGULAR, MON_BARRIER = 0, 1, 2


@jit
def wrap(angle: float) -> float:
    """:func:`circnav_phys.laws.angles.wrap`."""
    wrapped = np.fmod(angle + PI, TWO_PI)
    if wrapped <= 0.0:
        wrapped += TWO_PI
    return wrapped - PI


@jit
def _dl_mul(x: float, y: float) -> tuple[float, float]:
    """x * y and its exact rounding error (Dekker's split: the same bits as fma)."""
    z = x * y
    t = x * 134217729.0  # Veltkamp's constant, 2**27 + 1
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    return z, ((xh * yh - z) + xh * yl + xl * yh) + xl * yl


@jit
def _fast_sum(a: float, b: float) -> tuple[float, float]:
    x = a + b
    return x, (a - x) + b


@jit
def py_hypot(a: float, b: float) -> float:
    """CPython's ``math.hypot`` (its ``vector_norm``: lossless scaling, exact squares,
    compensated sums, a differential correction of the root), not libm's, whose last bit
    differs in ~0.4 % of cases: the readable leader law uses ``math.hypot``, and at its
    circle the law's |eps|^(alpha-1) feed-forward turns that bit into a visible turn."""
    a = abs(a)
    b = abs(b)
    if math.isinf(a) or math.isinf(b):
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return math.nan
    big = max(a, b)
    if big == 0.0:
        return big
    e = math.frexp(big)[1]
    if e < -1023:
        tiny = 2.2250738585072014e-308  # DBL_MIN: make subnormals normal
        return tiny * py_hypot(a / tiny, b / tiny)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for x in (a * scale, b * scale):
        hi, lo = _dl_mul(x, x)
        csum, low = _fast_sum(csum, hi)
        frac1 += lo
        frac2 += low
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _dl_mul(-h, h)
    csum, low = _fast_sum(csum, hi)
    frac1 += lo
    frac2 += low
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale


@jit
def _sgn(x: float) -> float:
    return float((x > 0.0) - (x < 0.0))


@jit
def _div(num: float, den: float) -> float:
    if den != 0.0:
        return num / den
    if num == 0.0 or math.isnan(num):
        return math.nan
    return math.copysign(math.inf, num) * math.copysign(1.0, den)


@jit
def leader_u(x: float, y: float, gamma: float, speed: float, tx: float, ty: float,
             radius: float, sigma: float, k_r: float, alpha: float, k_phi: float,
             beta: float, w_limit_fraction: float) -> tuple[float, float, bool]:
    """(u, w, saturated) of eq:leader_guidance_law; u is nan at the target."""
    dx = x - tx
    dy = y - ty
    r = py_hypot(dx, dy)
    eps = r - radius
    if r == 0.0:
        return math.nan, math.nan, False
    lam = math.atan2(dy, dx)
    phi = wrap(gamma - lam)
    w_limit = w_limit_fraction * speed
    w = -k_r * (abs(eps) ** alpha * _sgn(eps))
    saturated = abs(w) >= w_limit
    if saturated:
        w = _sgn(w) * w_limit
    s = math.sqrt(speed * speed - w * w)
    phi_star = math.atan2(sigma * s, w)
    phi_tilde = wrap(phi - phi_star)
    if saturated or eps == 0.0:
        phi_star_dot = 0.0
    else:
        w_prime = -k_r * alpha * abs(eps) ** (alpha - 1.0)
        phi_star_dot = -sigma * w_prime * speed * math.cos(phi) / s
    u = ((speed / r) * math.sin(phi) + phi_star_dot
         - k_phi * (abs(phi_tilde) ** beta * _sgn(phi_tilde)))
    return u, w, saturated


@jit
def follower_u(gamma_i: float, speed_i: float, gamma_j: float, speed_j: float,
               gamma_j_dot: float, r_ij: float, lambda_ij: float, e1_bar: float,
               e2_bar: float, mu: float, kappa: float, eta: float
               ) -> tuple[float, float, float, float]:
    """(u, A, z2, V) of eq:guidance_law_symmetric, unguarded as published; V is the BLF
    (eq:Vi_candidate_symmetric), +inf outside the barrier."""
    e1 = wrap(gamma_j - gamma_i)
    e2 = wrap(lambda_ij - gamma_i)
    z1 = wrap(e1 - e1_bar)
    z2 = e2
    zeta2 = z2 - e2_bar
    phi = _div(speed_j * math.sin(gamma_j - lambda_ij)
               - speed_i * math.sin(gamma_i - lambda_ij), r_ij)
    d = (z2 - e2_bar) + _div(2.0 * mu * z2, eta * eta - z2 * z2)
    a = z1 + d
    c = d * phi
    u = _div(c + z1 * gamma_j_dot + kappa * (z1 * z1 + zeta2 * zeta2), a)
    if abs(z2) >= eta:
        v = math.inf
    else:
        v = 0.5 * z1 * z1 + 0.5 * zeta2 * zeta2 - mu * math.log(1.0 - (z2 / eta) ** 2)
    return u, a, z2, v


@jit
def derived_e2_bar(rho: float, e1_bar: float, sigma: float) -> float:
    """:func:`circnav_phys.laws.follower.derived_e2_bar`, with CPython's complex arithmetic
    written out (``1 - rho exp(-i e1)``); nan where it is undefined (i on j)."""
    qr = 1.0 - rho * math.cos(-e1_bar)
    qi = 0.0 - rho * math.sin(-e1_bar)
    if math.hypot(qr, qi) < 1e-12:
        return math.nan
    return wrap(math.atan2(qi, qr) + e1_bar - sigma * PI / 2.0)


@jit
def _monitor(on: np.ndarray, c: int, kind: int, state: bool, t: float, value: float,
             events: np.ndarray, n_ev: int) -> int:
    """MonitorLog.update for one monitor: an event when it turns on; returns n_ev."""
    if state:
        if not on[c, kind]:
            on[c, kind] = True
            n_ev = event(events, n_ev, t, c, kind, value, 0.0, 0.0)
    else:
        on[c, kind] = False
    return n_ev


@jit
def lag_step(w: float, u: float, dt: float, tau: float) -> tuple[float, float]:
    """Compiled twin of :func:`circnav_phys.scenario.actuation.lag_step`: (the body's turn rate at
    the step's end, its mean over the step) for the command ``u`` held from rate ``w``
    (NaN: the lag starts at its first command, ``turn_lag_start: first_command``)."""
    if tau <= 0.0 or math.isnan(w):
        return u, u
    x = dt / tau
    decay = math.exp(-x)
    gain = -math.expm1(-x)  # 1 - exp(-x), exact for small steps
    mean = gain / x if x > 0.0 else 1.0  # dt/tau below float range: the rate holds
    return u + (w - u) * decay, u + (w - u) * mean


@jit
def guide(order: np.ndarray, law: np.ndarray, role: np.ndarray, pos: np.ndarray,
          gamma: np.ndarray, speed: np.ndarray, lead: np.ndarray, fol: np.ndarray,
          held_j: np.ndarray, held: np.ndarray, use_j: np.ndarray, use_held: np.ndarray,
          use_e2: np.ndarray, lin: np.ndarray, u: np.ndarray, u_cmd: np.ndarray,
          w_rate: np.ndarray, tau: np.ndarray, limit: np.ndarray, binds: np.ndarray,
          on: np.ndarray, events: np.ndarray, scalars: np.ndarray, rate_from_body: bool,
          sampled: bool, delayed: bool, rate_now: bool, law_a: np.ndarray,
          law_v: np.ndarray, safety: tuple,  # type: ignore[type-arg]
          work: np.ndarray, at: int) -> tuple[int, int, float]:
    """Every agent's command in ``order`` (leaders first, then down the graph).

    ``u`` holds the rates applied over the previous step on entry and this step's on
    return, ``u_cmd`` the commands (the same array unless some agent's turn rate lags:
    ``tau`` > 0, ``w_rate`` its body's rate); an agent later in the order reads the
    rates of those before it. ``lead`` (n, 7): k_r, alpha, k_phi, beta, w_limit, R_l,
    sigma; ``fol`` (n, 4): mu, kappa, eta, e1_bar; for constant_turn agents
    ``lead[:, 5]`` holds the turn rate. ``scalars``: t, target x, target y, singular_A
    threshold, dt.

    ``held_j``/``held`` are each follower's fresh reading of its out-neighbour (its turn
    rate is filled in here at a sample); the law uses ``use_j``/``use_held``/``use_e2``,
    which are the same arrays unless readings are delayed (``delayed``: then a leader
    measures the target as ``lin`` (x, y, target x, target y) says, nan before its first
    delayed reading; ``rate_now``: the neighbour's turn rate is communicated without
    delay, read here at a sample). ``law_a``/``law_v`` receive each paper follower's A
    and V of this step (nan where none was evaluated). ``safety`` (issue 14): the
    filter's settings, column -> observer index, the held sample's sightings (start,
    columns, values, neighbour state) and counters, the safety radius and which columns
    are present (a filter's view, issue 22); an agent with
    the filter on has its limited command filtered (safety.filter_command), its rows
    taken from the float scratch ``work`` from offset ``at`` (work.py). Returns
    (number of monitor events written, the column whose command was not finite or -1,
    that command); on a
    non-finite command the loop stops there and that agent's command is left as it was
    (the world ends the run).
    """
    t = scalars[0]
    tx = scalars[1]
    ty = scalars[2]
    thr = scalars[3]
    dt = scalars[4]
    n_ev = 0
    saf_cfg, obs_at, s_start, s_col, s_vals, s_nbr, saf_acc, radius, present = safety
    filtering = False
    for c in order:
        if saf_cfg[c, 0] > 0.0:
            filtering = True
    n_sc = max(s_col.shape[0], pos.shape[0]) if filtering else 0
    sc_a, sc_b, sc_nb = filter_rows(work, at, n_sc)
    for c in order:
        if role[c] == ROLE_FOLLOWER and sampled and rate_from_body:
            if held_j[c] >= 0:
                held[c, H_RATE] = u[held_j[c]]  # j's rate of this step (earlier in order)
            if rate_now and use_j[c] >= 0:
                use_held[c, H_RATE] = u[use_j[c]]
        code = law[c]
        if code == LAW_PYTHON:
            continue
        value = u_cmd[c]
        if code == LAW_CONSTANT_TURN:
            value = lead[c, 5]
        elif role[c] == ROLE_LEADER:
            if not delayed:
                value, w, saturated = leader_u(
                    pos[c, 0], pos[c, 1], gamma[c], speed[c], tx, ty, lead[c, 5],
                    lead[c, 6], lead[c, LK_R], lead[c, LALPHA], lead[c, LK_PHI],
                    lead[c, LBETA], lead[c, LW_LIMIT])
                n_ev = _monitor(on, c, MON_SATURATION, saturated, t, abs(w) / speed[c],
                                events, n_ev)
            elif not math.isnan(lin[c, 0]):  # the target as measured a delay ago
                value, w, saturated = leader_u(
                    lin[c, 0], lin[c, 1], gamma[c], speed[c], lin[c, 2], lin[c, 3],
                    lead[c, 5], lead[c, 6], lead[c, LK_R], lead[c, LALPHA],
                    lead[c, LK_PHI], lead[c, LBETA], lead[c, LW_LIMIT])
                n_ev = _monitor(on, c, MON_SATURATION, saturated, t, abs(w) / speed[c],
                                events, n_ev)
            # else: no measurement of the target has arrived yet: hold the last command
        else:
            j = use_j[c]
            law_a[c] = math.nan
            law_v[c] = math.nan
            if j >= 0 and not math.isnan(use_e2[c]):
                value, a, z2, v = follower_u(
                    gamma[c], speed[c], use_held[c, H_HEADING], use_held[c, H_SPEED],
                    use_held[c, H_RATE], use_held[c, H_RANGE], use_held[c, H_BEARING],
                    fol[c, 3], use_e2[c], fol[c, FMU], fol[c, FKAPPA], fol[c, FETA])
                law_a[c] = a
                law_v[c] = v
                a_abs = abs(a)
                z2_abs = abs(z2)
                n_ev = _monitor(on, c, MON_SINGULAR, a_abs < thr, t, a_abs, events, n_ev)
                n_ev = _monitor(on, c, MON_BARRIER, z2_abs >= fol[c, FETA], t, z2_abs,
                                events, n_ev)
            # else: no out-neighbour (or no reading yet): nothing in the paper applies;
            # hold the last command
        if not math.isfinite(value):
            return n_ev, c, value
        if abs(value) > limit[c]:
            value = math.copysign(limit[c], value)
            binds[c] += 1
        if saf_cfg[c, 0] > 0.0:
            value, n_ev = filter_command(c, value, limit[c], t, pos, present, gamma,
                                         speed, radius, saf_cfg, obs_at, s_start, s_col,
                                         s_vals, s_nbr, saf_acc, on, events, n_ev, sc_a,
                                         sc_b, sc_nb)
        u_cmd[c] = value
        if tau[c] > 0.0:
            w_rate[c], u[c] = lag_step(w_rate[c], value, dt, tau[c])
        else:
            u[c] = value
    return n_ev, -1, 0.0
