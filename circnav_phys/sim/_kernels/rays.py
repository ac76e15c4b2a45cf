"""One disk seen by the ray-cast sensor: its real rays and their emulation.

:func:`sense_candidate` traces raycast.py's rays for one candidate (samples + 2 *
refine_depth of them, :func:`sense_rays`), unless :func:`sense_certified` decides it:
the same samples and bisection run against exact geometry, for a disk alone in its
window or partly hidden by nearer disks, each edge then certified by two real rays
(sensing.py's docstring says why that is the same reading).
"""

from __future__ import annotations

import math

import numpy as np

from . import jit
from .obstacles import ray_hit

#: An emulated ray decision closer than this (rad) to a transition is not trusted: the
#: candidate is sensed with real rays instead (rounding could decide it either way).
MARGIN = 4e-13


@jit
def _root(cos_t: float, sin_t: float, x: float, y: float, r2: float) -> float:
    """First root of the unit ray (cos_t, sin_t) against the disk centred at (x, y)
    relative to the origin (raycast._roots with the conjugated centre): nan on a miss or
    behind the origin."""
    re = cos_t * x - sin_t * (-y)
    im = cos_t * (-y) + sin_t * x
    root = re - math.sqrt(r2 - im * im)
    return root if root > 0.0 else math.nan


@jit
def _first_is_own(cos_t: float, sin_t: float, rx: np.ndarray, ry: np.ndarray,
                  rel: np.ndarray, n_rel: int, own: int, r2: float, max_range: float,
                  ob: tuple) -> tuple[bool, float]:  # type: ignore[type-arg]
    """raycast._first_is_own for one ray against the relevant disks ``rel[:n_rel]`` and
    the relevant obstacles (``ob``: see :func:`sense_candidate`); an obstacle at the
    disk's own distance hides it."""
    own_root = _root(cos_t, sin_t, rx[own], ry[own], r2)
    nearest = max_range
    for m in range(n_rel):
        k = rel[m]
        root = own_root if k == own else _root(cos_t, sin_t, rx[k], ry[k], r2)
        if root < nearest:  # nan never is
            nearest = root
    hit = own_root <= nearest
    ox, oy, ob_start, ob_pts, ob_rad, ob_rel, n_ob = ob
    if hit and n_ob > 0:
        for m in range(n_ob):
            q = ob_rel[m]
            if ray_hit(ox, oy, cos_t, sin_t, max_range, ob_pts[ob_start[q]:ob_start[q + 1]],
                       ob_rad[q]) <= own_root:
                return False, own_root
    return hit, own_root


@jit
def _bisect_real(inn0: float, step0: float, out_root0: float, fracs: np.ndarray,
                 rx: np.ndarray, ry: np.ndarray, rel: np.ndarray, n_rel: int, own: int,
                 r2: float, max_range: float, ob: tuple) -> tuple[float, float]:  # type: ignore[type-arg]
    """raycast.py's edge bisection with real rays: (edge angle, own root just outside)."""
    depth = fracs.shape[0]
    ray_c = math.cos(inn0)
    ray_s = math.sin(inn0)
    total = 0.0
    out_root = out_root0
    for level in range(depth):
        step = fracs[level] * step0
        tc = math.cos(step)
        ts = math.sin(step)
        mid_c = ray_c * tc - ray_s * ts
        mid_s = ray_c * ts + ray_s * tc
        hit, own_root = _first_is_own(mid_c, mid_s, rx, ry, rel, n_rel, own, r2, max_range,
                                      ob)
        if hit:
            ray_c = mid_c
            ray_s = mid_s
            total += step
        else:
            out_root = own_root
    last_step = fracs[depth - 1] * step0 if depth > 0 else step0
    return (inn0 + total) + 0.5 * last_step, out_root


@jit
def _visible_half_width(d: float, beta: float, radius: float, max_range: float) -> float:
    """Half-width (rad) of an isolated disk's visible interval about its bearing: the
    tangent half-angle, or where the range circle meets the disk; -1 if the range is
    within rounding of the tangent distance (decided by real rays instead)."""
    tangent = math.sqrt(d * d - radius * radius)
    if tangent <= max_range * (1.0 - 1e-12):
        return beta
    if tangent < max_range * (1.0 + 1e-12):
        return -1.0
    cos_psi = (max_range * max_range + d * d - radius * radius) / (2.0 * max_range * d)
    return math.acos(min(1.0, max(-1.0, cos_psi)))


@jit
def _unwrapped(angle: float, about: float) -> float:
    """``angle`` moved by a turn, if need be, to lie within pi of ``about``."""
    diff = angle - about
    if diff > math.pi:
        diff -= 2.0 * math.pi
    elif diff < -math.pi:
        diff += 2.0 * math.pi
    return about + diff


@jit
def _bisect_emulated(inn0: float, outer: float, transition: float, inward: float,
                     fracs: np.ndarray, avoid_1: float,
                     avoid_2: float) -> tuple[float, float, float, bool, bool]:
    """The bisection of raycast.py against an exact transition angle.

    ``inward`` is +1 when angles above ``transition`` see the disk (a left edge), -1 for
    a right edge. Returns (edge, the seeing and the blind end of the final bracket,
    whether the blind end moved from ``outer``, ok); ok is False if a decision fell
    within MARGIN of the transition or of ``avoid_1`` or ``avoid_2`` (other angles in
    the bracket where a real ray's outcome changes; nan: none): rounding could decide
    it either way.
    """
    depth = fracs.shape[0]
    step0 = outer - inn0
    total = 0.0
    blind = outer
    moved = False
    guarded = avoid_1 == avoid_1  # not nan: some angle to keep away from
    for level in range(depth):
        step = fracs[level] * step0
        mid = (inn0 + total) + step
        gap = (mid - transition) * inward
        if abs(gap) < MARGIN:
            return 0.0, 0.0, 0.0, False, False
        if guarded and (abs(mid - avoid_1) < MARGIN or abs(mid - avoid_2) < MARGIN):
            return 0.0, 0.0, 0.0, False, False
        if gap > 0.0:
            total += step
        else:
            blind = mid
            moved = True
    last_step = fracs[depth - 1] * step0 if depth > 0 else step0
    return (inn0 + total) + 0.5 * last_step, inn0 + total, blind, moved, True


@jit
def sense_candidate(k: int, phi: np.ndarray, beta: np.ndarray, dist: np.ndarray,
                     rx: np.ndarray, ry: np.ndarray, rel: np.ndarray, n_rel: int,
                     u: np.ndarray, fracs: np.ndarray, radius: float, max_range: float,
                     offsets: np.ndarray, own_root: np.ndarray, sees: np.ndarray,
                     edges: np.ndarray, out: np.ndarray,
                     ob: tuple) -> bool:  # type: ignore[type-arg]
    """Sense candidate ``k``; False if it is not visible. ``out``: left edge, right
    edge, occluded, clipped, rays. ``ob`` = (observer x, y, the packed obstacles'
    start, points, radius, the indices of those that may hide this disk, their number):
    with any, the disk is sensed with real rays, each stopped by the obstacles.
    ``offsets``, ``own_root``, ``sees`` (samples + 2) and ``edges`` (4 + 2 n_rel) are
    scratch."""
    for m in range(u.shape[0]):
        offsets[m] = phi[k] + beta[k] * u[m]
    if ob[6] == 0:
        if n_rel == 1:
            decided = sense_isolated(k, phi, beta, dist, rx, ry, radius, max_range, offsets,
                                     fracs, out)
        else:
            decided = sense_certified(k, phi, beta, dist, rx, ry, rel, n_rel, radius,
                                      max_range, offsets, fracs, edges, out)
        if decided:
            return out[0] == out[0]  # nan edges: not visible
    return sense_rays(k, rx, ry, rel, n_rel, fracs, radius, max_range, offsets, own_root,
                      sees, out, ob)


@jit
def sense_rays(k: int, rx: np.ndarray, ry: np.ndarray, rel: np.ndarray, n_rel: int,
               fracs: np.ndarray, radius: float, max_range: float, offsets: np.ndarray,
               own_root: np.ndarray, sees: np.ndarray, out: np.ndarray,
               ob: tuple) -> bool:  # type: ignore[type-arg]
    """:func:`sense_candidate` with real rays throughout (raycast.py's algorithm), at the
    sample angles ``offsets`` it wrote."""
    samples = offsets.shape[0] - 2
    r2 = radius * radius
    own_root[0] = math.nan
    own_root[samples + 1] = math.nan
    sees[0] = False
    sees[samples + 1] = False
    first = -1
    last = -1
    for m in range(1, samples + 1):
        hit, root = _first_is_own(math.cos(offsets[m]), math.sin(offsets[m]), rx, ry, rel,
                                  n_rel, k, r2, max_range, ob)
        sees[m] = hit
        own_root[m] = root
        if hit:
            if first < 0:
                first = m
            last = m
    if first < 0:
        return False
    occluded = False
    clipped = False
    for m in range(first + 1, last):
        if not sees[m]:
            if own_root[m] <= max_range:
                occluded = True
            if own_root[m] > max_range:
                clipped = True
    left, out_left = _bisect_real(offsets[first], offsets[first - 1] - offsets[first],
                                  own_root[first - 1], fracs, rx, ry, rel, n_rel, k, r2,
                                  max_range, ob)
    right, out_right = _bisect_real(offsets[last], offsets[last + 1] - offsets[last],
                                    own_root[last + 1], fracs, rx, ry, rel, n_rel, k, r2,
                                    max_range, ob)
    for root in (out_left, out_right):
        if root <= max_range:
            occluded = True
        if root > max_range:
            clipped = True
    out[0] = left
    out[1] = right
    out[2] = 1.0 if occluded else 0.0
    out[3] = 1.0 if clipped else 0.0
    out[4] = samples + 2 * fracs.shape[0]
    return True


@jit
def _meets_first(theta: float, rx: np.ndarray, ry: np.ndarray, rel: np.ndarray, n_rel: int,
                 own: int, r2: float, max_range: float) -> tuple[bool, float]:
    """Whether the ray at ``theta`` meets disk ``own`` first among ``rel[:n_rel]``
    within range, and its own root there."""
    cos_t = math.cos(theta)
    sin_t = math.sin(theta)
    root = _root(cos_t, sin_t, rx[own], ry[own], r2)
    nearest = max_range
    for m in range(n_rel):
        q = rel[m]
        other = root if q == own else _root(cos_t, sin_t, rx[q], ry[q], r2)
        if other < nearest:  # nan never is
            nearest = other
    return root <= nearest, root


@jit
def sense_certified(k: int, phi: np.ndarray, beta: np.ndarray, dist: np.ndarray,
                    rx: np.ndarray, ry: np.ndarray, rel: np.ndarray, n_rel: int,
                    radius: float, max_range: float, offsets: np.ndarray, fracs: np.ndarray,
                    edges: np.ndarray, out: np.ndarray) -> bool:
    """The certified path, for a disk no obstacle may hide; True if it decided
    (``out[0]`` nan: not visible), False to fall back to real rays. ``edges``: scratch
    of 4 + 2 n_rel.

    Every other disk of ``rel`` must be clear of disk ``k`` (by more than the roots'
    rounding) and not at its distance within rounding; then the rays that meet disk
    ``k`` first within range are those of one interval of angles [left, right]: its
    own visible interval [lo, hi] less the tangent cones of the nearer disks, each of
    which covers lo or hi (sensing.py's docstring says why).
    """
    half = _visible_half_width(dist[k], beta[k], radius, max_range)
    if half < 0.0:
        return False
    lo = phi[k] - half
    hi = phi[k] + half
    # The angles where a real ray's outcome changes: lo, hi, the own tangents if the
    # range circle cuts the disk (the flags read the own root), the nearer disks' tangents.
    edges[0] = lo
    edges[1] = hi
    n_edges = 2
    if half != beta[k]:
        edges[2] = phi[k] - beta[k]
        edges[3] = phi[k] + beta[k]
        n_edges = 4
    left = lo
    right = hi
    clear = 2.0 * radius + 1e-7 * (dist[k] + radius)
    for m in range(n_rel):
        q = rel[m]
        if q == k:
            continue
        gx = rx[q] - rx[k]
        gy = ry[q] - ry[k]
        if gx * gx + gy * gy <= clear * clear:
            return False  # overlapping disks: which is first may change along the cone
        if abs(dist[q] - dist[k]) <= 1e-12 * dist[k]:
            return False
        if dist[q] > dist[k]:
            continue  # farther: never met first where disk k is met
        centre = _unwrapped(phi[q], phi[k])
        a = centre - beta[q]
        b = centre + beta[q]
        edges[n_edges] = a
        edges[n_edges + 1] = b
        n_edges += 2
        if a < lo < b:
            left = max(left, b)  # hides the left of the interval (or all of it)
        if a < hi < b:
            right = min(right, a)
        if lo < a and b < hi:
            return False  # inside: cannot happen (a nearer disk's cone is the wider)
    samples = offsets.shape[0] - 2
    first = -1
    last = -1
    for m in range(1, samples + 1):
        for e in range(n_edges):
            if abs(offsets[m] - edges[e]) < MARGIN:
                return False
        if left < offsets[m] < right:
            if first < 0:
                first = m
            last = m
    if first < 0:
        out[0] = math.nan
        return True
    # Other angles where a real ray's outcome changes, in each edge's bracket: at most
    # two each (more: real rays).
    lb_lo = offsets[first - 1] - MARGIN
    lb_hi = offsets[first] + MARGIN
    rb_lo = offsets[last] - MARGIN
    rb_hi = offsets[last + 1] + MARGIN
    avoid_l = (math.nan, math.nan)
    avoid_r = (math.nan, math.nan)
    n_l = 0
    n_r = 0
    for e in range(n_edges):
        t = edges[e]
        if lb_lo < t < lb_hi and t != left:
            if n_l == 2:
                return False
            avoid_l = (avoid_l[0], t) if n_l else (t, math.nan)
            n_l += 1
        if rb_lo < t < rb_hi and t != right:
            if n_r == 2:
                return False
            avoid_r = (avoid_r[0], t) if n_r else (t, math.nan)
            n_r += 1
    left, see_l, blind_l, moved_l, ok_l = _bisect_emulated(
        offsets[first], offsets[first - 1], left, 1.0, fracs, avoid_l[0], avoid_l[1])
    right, see_r, blind_r, moved_r, ok_r = _bisect_emulated(
        offsets[last], offsets[last + 1], right, -1.0, fracs, avoid_r[0], avoid_r[1])
    if not (ok_l and ok_r):
        return False
    # Certify each edge with two real rays: the seeing end meets this disk first among
    # the disks of rel, the blind end does not; its own root there (as raycast.py's last
    # blind ray) flags the edge occluded (within range) or clipped (beyond it). (The
    # rays are traced here, not by _first_is_own, whose call costs more than they do.)
    r2 = radius * radius
    occluded = False
    clipped = False
    for see, blind, moved, outer in ((see_l, blind_l, moved_l, first - 1),
                                     (see_r, blind_r, moved_r, last + 1)):
        if not _meets_first(see, rx, ry, rel, n_rel, k, r2, max_range)[0]:
            return False
        hit, root = _meets_first(blind, rx, ry, rel, n_rel, k, r2, max_range)
        if hit:
            return False
        # raycast.py reads the flags off its last blind ray; if that is still the end of
        # the samples' bracket beyond the footprint (never cast), it has no root.
        if not moved and (outer == 0 or outer == samples + 1):
            continue
        if root <= max_range:
            occluded = True
        if root > max_range:
            clipped = True
    out[0] = left
    out[1] = right
    out[2] = 1.0 if occluded else 0.0
    out[3] = 1.0 if clipped else 0.0
    out[4] = 4.0
    return True


@jit
def sense_isolated(k: int, phi: np.ndarray, beta: np.ndarray, dist: np.ndarray,
                    rx: np.ndarray, ry: np.ndarray, radius: float, max_range: float,
                    offsets: np.ndarray, fracs: np.ndarray, out: np.ndarray) -> bool:
    """:func:`sense_certified` for a disk alone in its window (``rel`` is itself), the
    common case, in fewer operations (measured: a third less time per disk); True if it
    decided (``out[0]`` nan: not visible), False to fall back to real rays."""
    half = _visible_half_width(dist[k], beta[k], radius, max_range)
    if half < 0.0:
        return False
    lo = phi[k] - half
    hi = phi[k] + half
    samples = offsets.shape[0] - 2
    first = -1
    last = -1
    for m in range(1, samples + 1):
        if abs(offsets[m] - lo) < MARGIN or abs(offsets[m] - hi) < MARGIN:
            return False
        if lo < offsets[m] < hi:
            if first < 0:
                first = m
            last = m
    if first < 0:
        out[0] = math.nan
        return True
    left, see_l, blind_l, moved_l, ok_l = _bisect_emulated(
        offsets[first], offsets[first - 1], lo, 1.0, fracs, math.nan, math.nan)
    right, see_r, blind_r, moved_r, ok_r = _bisect_emulated(
        offsets[last], offsets[last + 1], hi, -1.0, fracs, math.nan, math.nan)
    if not (ok_l and ok_r):
        return False
    # Certify each edge with two real rays: the seeing end hits the disk within range,
    # the blind end does not (its own root, if any, is beyond range: the disk is clipped).
    r2 = radius * radius
    x = rx[k]
    y = ry[k]
    clipped = False
    for see, blind, moved, outer in ((see_l, blind_l, moved_l, first - 1),
                                     (see_r, blind_r, moved_r, last + 1)):
        root = _root(math.cos(see), math.sin(see), x, y, r2)
        if not root <= max_range:
            return False
        root = _root(math.cos(blind), math.sin(blind), x, y, r2)
        if root <= max_range:
            return False
        # raycast.py reads the flag off its last blind ray; if that is still the end of
        # the samples' bracket beyond the footprint (never cast), it has no root.
        uncast = not moved and (outer == 0 or outer == samples + 1)
        if root > max_range and not uncast:
            clipped = True
    out[0] = left
    out[1] = right
    out[2] = 0.0
    out[3] = 1.0 if clipped else 0.0
    out[4] = 4.0
    return True


@jit
def sampling(samples: int, depth: int) -> tuple[np.ndarray, np.ndarray]:
    """raycast.py's sample offsets (in units of beta, with the two uncast bracket ends)
    and the bisection's step fractions."""
    u = np.empty(samples + 2)
    fracs = np.empty(depth)
    sampling_into(u, fracs)
    return u, fracs


@jit
def sampling_into(u: np.ndarray, fracs: np.ndarray) -> None:
    """:func:`sampling` written into ``u`` (samples + 2) and ``fracs`` (depth)."""
    samples = u.shape[0] - 2
    gap = 2.0 / (samples + 1)
    for m in range(samples + 2):
        u[m] = m * gap - 1.0
    u[0] -= 0.5 * gap
    u[samples + 1] += 0.5 * gap
    for level in range(fracs.shape[0]):
        fracs[level] = 0.5 ** (level + 1)
