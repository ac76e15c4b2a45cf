"""The other published laws, compiled (twins of gvf_circle.py, lgvf.py, cyclic_pursuit.py).

:func:`gvf_u`, :func:`lgvf_u` and :func:`pursuit_u` are line-for-line ports of
:func:`circnav_phys.laws.gvf_circle.gvf_turn_rate`,
:func:`circnav_phys.laws.lgvf.lgvf_turn_rate` and
:func:`circnav_phys.laws.cyclic_pursuit.pursuit_turn_rate` (the same operations in the same
order, CPython's ``math.hypot`` as :func:`.laws.py_hypot`), which stay the reference in their
papers' notation. They are kept out of :func:`.laws.guide` on purpose: a kernel is compiled
on its first call, so a run compiles one of these only when an agent of it runs that law
(issue 23: guide is compiled for every run). The world calls them in a Python-evaluated
law's place (``commands.py``); tests/sim/test_published_kernels.py compares each with its
readable twin on random states.
"""

from __future__ import annotations

import math

from . import jit
from .laws import py_hypot, wrap


@jit
def _cross(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


@jit
def gvf_u(x: float, y: float, gamma: float, speed: float, target_x: float, target_y: float,
          radius: float, sigma: float, k_e: float, k_n: float) -> float:
    """u of :func:`~circnav_phys.laws.gvf_circle.gvf_turn_rate` (H25-1..6); nan at the
    centre."""
    s = -sigma
    px = x - target_x
    py = y - target_y
    r2 = radius * radius
    e = (px * px + py * py) / r2 - 1.0
    nx = 2.0 * px / r2
    ny = 2.0 * py / r2
    h = 2.0 / r2
    mdx = s * ny - k_e * e * nx
    mdy = -s * nx - k_e * e * ny
    norm = py_hypot(mdx, mdy)
    if norm == 0.0:
        return math.nan
    vx = speed * math.cos(gamma)
    vy = speed * math.sin(gamma)
    n_dot_v = nx * vx + ny * vy
    ddx = s * h * vy - k_e * e * h * vx - k_e * n_dot_v * nx
    ddy = -s * h * vx - k_e * e * h * vy - k_e * n_dot_v * ny
    theta_d_dot = _cross(mdx, mdy, ddx, ddy) / (norm * norm)
    return theta_d_dot + k_n * _cross(math.cos(gamma), math.sin(gamma), mdx, mdy) / norm


@jit
def lgvf_u(x: float, y: float, gamma: float, speed: float, target_x: float,
           target_y: float, radius: float, sigma: float, k_theta: float) -> float:
    """u of :func:`~circnav_phys.laws.lgvf.lgvf_turn_rate` (H25-8..10); nan at the
    target."""
    px = x - target_x
    py = y - target_y
    r = py_hypot(px, py)
    if r == 0.0:
        return math.nan
    lam = math.atan2(py, px)
    theta_d = lam + math.atan2(sigma * 2.0 * r * radius, radius * radius - r * r)
    phi = gamma - lam
    theta_d_dot = (speed * math.sin(phi) / r
                   + sigma * 2.0 * radius * speed * math.cos(phi) / (r * r + radius * radius))
    err = wrap(theta_d - gamma)
    return theta_d_dot + k_theta * err


@jit
def pursuit_u(gamma: float, prey_bearing: float, k: float) -> float:
    """:func:`~circnav_phys.laws.cyclic_pursuit.pursuit_turn_rate` (H25-11)."""
    return k * wrap(prey_bearing - gamma)
