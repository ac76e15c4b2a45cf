"""What every follower senses at one sample (compiled twin of raycast.py and sensor.py).

:func:`sense_raycast` is :func:`circnav_phys.sim.raycast.sense_disks` for every observer in
one call, and :func:`sense_ideal` the exact sensor, both over the agents that
candidates.py lists within reach; rays.py senses one disk.

How the ray-cast sensor is computed here (same results as raycast.py, to rounding):

- A candidate whose widened footprint no other disk reaches (an *isolated* disk, the
  common case) can only ever be hit by its own rays, so the first-hit predicate
  along a ray at angle theta is exact geometry: theta within the tangent angles
  phi +- asin(R_s / d), and, if the disk reaches beyond the sensing range, within the
  angles phi +- psi where the range circle meets it (law of cosines). The sensor's
  sampling and edge bisection (raycast.py's method, unchanged: the same samples, the
  same brackets, the same levels, so the same documented error) are run against that
  predicate, and each edge is then *certified by two real rays*: one at the seeing end
  of its final bracket that must hit the disk first, and one at the other end that
  must not. Four rays per isolated disk.
- A candidate that other disks reach in its window but that none overlaps (a *partly
  hidden* disk, issue 23; every sensed disk has the radius R_s) is certified the same
  way. Along a ray that meets two disjoint disks of equal radius, the one with the
  nearer centre is met first: the two roots t1 < t2 of a disk multiply to its power
  d^2 - R_s^2, so if A's chord ends before B's begins, d_A < d_B. So a nearer disk hides
  the candidate exactly within its own tangent cone, a farther one nowhere, and the
  rays that meet the candidate first within range are its visible interval [lo, hi]
  less the nearer disks' cones. Each of those cones is wider than the candidate's (a
  nearer disk subtends more), so each that reaches [lo, hi] covers lo or hi: what is
  left is one interval (or none),
  whose edges are lo, hi or a nearer disk's tangent angle phi_q +- asin(R_s / d_q), in
  closed form. Samples and bisection run against it, every decision kept MARGIN away
  from each angle where a real ray's outcome changes (lo, hi, the own tangents when
  the range cuts the disk, the nearer disks' tangents), and each edge is certified by
  two real rays against every disk of the window; the edge's flags (occluded: the own
  root at the blind end within range; clipped: beyond it) are read off the certifying
  ray at the blind end, as raycast.py reads them off its last blind ray. A disk the
  nearer ones hide whole, or that no sample sees, is reported unseen without a ray,
  as for an isolated disk. ``tests/sim/test_certified_sensing.py`` compares the path
  with real rays throughout, bit for bit.
- Where a decision falls within rounding of a transition, where a certifying ray
  disagrees, or where another disk overlaps the candidate or lies at its distance
  within rounding (which is met first may then change across the window), or an
  obstacle may hide it, the candidate is sensed with real rays throughout:
  raycast.py's algorithm, ray for ray (samples + 2 * refine_depth rays).

``rays`` counts the rays actually traced for each sighting.
"""

from __future__ import annotations

import math

import numpy as np

from . import jit, rays
from .laws import wrap
from .obstacles import ray_hit
from .work import take

#: Noisy or tiny visible angles are clipped to [ALPHA_MIN, pi] (sensor.py's _ALPHA_MIN).
ALPHA_MIN = 1e-9
#: Sighting values (columns): range, bearing, alpha; flags: occluded, clipped, rays.
V_RANGE, V_BEARING, V_ALPHA = 0, 1, 2
F_OCCLUDED, F_CLIPPED, F_RAYS = 0, 1, 2


# ------------------------------------------------------------------ ideal sensor


@jit
def near_obstacles(ox: float, oy: float, cx: float, cy: float, reach: float,
                   ob_box: np.ndarray, ob_rel: np.ndarray) -> int:
    """The obstacles (indices into ``ob_rel``; returns how many) whose bounding circle
    (``ob_box`` rows: centre x, y, radius) comes within ``reach`` of the segment from the
    observer (ox, oy) to (cx, cy). Every ray from the observer to a disk of radius
    ``reach`` centred at (cx, cy) stays within that distance of the segment (the hull
    of a point and a disk), so no other obstacle can hide any part of the disk."""
    dx = cx - ox
    dy = cy - oy
    d2 = dx * dx + dy * dy
    n = 0
    for q in range(ob_box.shape[0]):
        px = ob_box[q, 0] - ox
        py = ob_box[q, 1] - oy
        s = (px * dx + py * dy) / d2 if d2 > 0.0 else 0.0
        s = min(max(s, 0.0), 1.0)
        ex = px - s * dx
        ey = py - s * dy
        limit = (reach + ob_box[q, 2]) * (1.0 + 1e-9) + 1e-9
        if ex * ex + ey * ey <= limit * limit:
            ob_rel[n] = q
            n += 1
    return n


@jit
def sense_ideal(pos: np.ndarray, obs: np.ndarray, ranges: np.ndarray, start: np.ndarray,
                cols: np.ndarray, radius: float, s_start: np.ndarray, s_col: np.ndarray,
                s_vals: np.ndarray, s_flags: np.ndarray, geo: tuple,  # type: ignore[type-arg]
                work: tuple) -> int:  # type: ignore[type-arg]
    """Exact range, bearing and ``2 asin(R_s / r)`` of every candidate within range whose
    centre the observer can see: no obstacle (``geo``: the packed obstacles' start,
    points, radius and bounding circles) crosses the segment between the centres.
    ``work``: scratch, as :func:`sense_raycast`'s."""
    ob_start, ob_pts, ob_rad, ob_box = geo
    ob_rel, _ = take(work[1], work[4], ob_box.shape[0])
    n_s = 0
    for b in range(obs.shape[0]):
        s_start[b] = n_s
        i = obs[b]
        for q in range(start[b], start[b + 1]):
            j = cols[q]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            r = math.hypot(dx, dy)
            if not (r <= ranges[b] and r > 0.0):
                continue
            if ob_box.shape[0] > 0 and _line_blocked(pos[i, 0], pos[i, 1], pos[j, 0],
                                                     pos[j, 1], r, geo, ob_rel):
                continue
            s_col[n_s] = j
            s_vals[n_s, V_RANGE] = r
            s_vals[n_s, V_BEARING] = math.atan2(dy, dx)
            s_vals[n_s, V_ALPHA] = 2.0 * math.asin(min(1.0, radius / r))
            s_flags[n_s, F_OCCLUDED] = 0
            s_flags[n_s, F_CLIPPED] = 0
            s_flags[n_s, F_RAYS] = 0
            n_s += 1
    s_start[obs.shape[0]] = n_s
    return n_s


@jit
def _line_blocked(ox: float, oy: float, cx: float, cy: float, r: float, geo: tuple,  # type: ignore[type-arg]
                  ob_rel: np.ndarray) -> bool:
    """Whether an obstacle crosses the segment from (ox, oy) to (cx, cy), ``r`` long."""
    ob_start, ob_pts, ob_rad, ob_box = geo
    n_ob = near_obstacles(ox, oy, cx, cy, 0.0, ob_box, ob_rel)
    ux = (cx - ox) / r
    uy = (cy - oy) / r
    for m in range(n_ob):
        q = ob_rel[m]
        if ray_hit(ox, oy, ux, uy, r, ob_pts[ob_start[q]:ob_start[q + 1]],
                   ob_rad[q]) < math.inf:
            return True
    return False


# ------------------------------------------------------------------ ray-cast sensor


@jit
def _emit(m: int, col: int, out: np.ndarray, radius: float, n_s: int, s_col: np.ndarray,
          s_vals: np.ndarray, s_flags: np.ndarray) -> int:
    alpha = min(max(out[1] - out[0], ALPHA_MIN), math.pi)
    s_col[n_s] = col
    s_vals[n_s, V_BEARING] = wrap(0.5 * (out[0] + out[1]))
    s_vals[n_s, V_ALPHA] = alpha
    s_vals[n_s, V_RANGE] = radius / math.sin(0.5 * alpha)
    s_flags[n_s, F_OCCLUDED] = out[2]
    s_flags[n_s, F_CLIPPED] = out[3]
    s_flags[n_s, F_RAYS] = out[4]
    return n_s + 1


@jit
def sense_raycast(pos: np.ndarray, obs: np.ndarray, ranges: np.ndarray,
                  start: np.ndarray, cols: np.ndarray, radius: float, samples: int,
                  depth: int, s_start: np.ndarray, s_col: np.ndarray, s_vals: np.ndarray,
                  s_flags: np.ndarray, wanted: np.ndarray, lazy: bool,
                  geo: tuple, work: tuple) -> int:  # type: ignore[type-arg]
    """raycast.sense_disks_batch for every observer: sightings in candidate order.

    Writes ``s_col``, ``s_vals`` (range, bearing, alpha; alpha clipped to
    [ALPHA_MIN, pi] and the range inferred from it, as sensor.py does) and ``s_flags``
    (occluded, clipped, rays) for observer ``b`` in ``s_start[b]:s_start[b+1]``;
    returns the number of sightings.

    ``lazy`` (the world without noise: only its out-neighbour's reading is ever used):
    only the disks that can be the observer's out-neighbour are sensed and listed — the
    largest visible angles, tried in order of an upper bound on each (the unoccluded,
    range-clipped angle, from distances alone) until no other can beat the best seen,
    and ``wanted[b]`` (a static graph's fixed neighbour). The out-neighbour chosen from
    these sightings (largest angle, ties to the lowest id) is the one the full list
    gives, with the same reading (obstacles only ever make an angle smaller, so the
    bound holds with them).

    ``geo`` (the packed obstacles' start, points, radius and bounding circles): a ray
    is stopped by the first obstacle it meets; a disk that an obstacle may hide
    (:func:`near_obstacles`) is sensed with real rays throughout.

    ``work`` (the sensor's scratch, work.py): the float, integer and boolean buffers and
    the next free float and integer offsets in them (work.no_scratch(): none, fresh
    arrays).
    """
    if lazy:
        return _sense_contenders(pos, obs, ranges, start, cols, radius, samples, depth,
                                 s_start, s_col, s_vals, s_flags, wanted, geo, work)
    ob_start, ob_pts, ob_rad, ob_box = geo
    wf, wi, wb, f_at, i_at = work
    ob_rel, i_at = take(wi, i_at, ob_box.shape[0])
    u, f_at = take(wf, f_at, samples + 2)
    fracs, f_at = take(wf, f_at, depth)
    rays.sampling_into(u, fracs)
    gap = 2.0 / (samples + 1)
    m_max = 0
    for b in range(obs.shape[0]):
        m_max = max(m_max, start[b + 1] - start[b])
    rx, f_at = take(wf, f_at, m_max)
    ry, f_at = take(wf, f_at, m_max)
    dist, f_at = take(wf, f_at, m_max)
    phi, f_at = take(wf, f_at, m_max)
    beta, f_at = take(wf, f_at, m_max)
    offsets, f_at = take(wf, f_at, samples + 2)
    own_root, f_at = take(wf, f_at, samples + 2)
    edges, f_at = take(wf, f_at, 4 + 2 * m_max)
    out, f_at = take(wf, f_at, 5)
    rel, i_at = take(wi, i_at, m_max)
    ok, b_at = take(wb, 0, m_max)
    sees, b_at = take(wb, b_at, samples + 2)
    n_s = 0
    for b in range(obs.shape[0]):
        s_start[b] = n_s
        i = obs[b]
        max_range = ranges[b]
        first_q = start[b]
        n_c = start[b + 1] - first_q
        for m in range(n_c):
            j = cols[first_q + m]
            rx[m] = pos[j, 0] - pos[i, 0]
            ry[m] = pos[j, 1] - pos[i, 1]
            dist[m] = math.hypot(rx[m], ry[m])
            ok[m] = dist[m] > radius and dist[m] - radius <= max_range
            phi[m] = math.atan2(ry[m], rx[m])
            beta[m] = math.asin(min(radius / dist[m], 1.0)) if ok[m] else 0.0
        for m in range(n_c):
            if not ok[m]:
                continue
            n_rel = 0
            for q in range(n_c):
                if not ok[q]:
                    continue
                sep = abs(phi[q] - phi[m])
                sep = min(sep, 2.0 * math.pi - sep)
                if sep <= beta[q] + beta[m] * (1.0 + gap):
                    rel[n_rel] = q
                    n_rel += 1
            n_ob = near_obstacles(pos[i, 0], pos[i, 1], pos[i, 0] + rx[m], pos[i, 1] + ry[m],
                                  radius, ob_box, ob_rel)
            ob = (pos[i, 0], pos[i, 1], ob_start, ob_pts, ob_rad, ob_rel, n_ob)
            if rays.sense_candidate(m, phi, beta, dist, rx, ry, rel, n_rel, u, fracs, radius,
                                    max_range, offsets, own_root, sees, edges, out, ob):
                n_s = _emit(m, cols[first_q + m], out, radius, n_s, s_col, s_vals, s_flags)
    s_start[obs.shape[0]] = n_s
    return n_s


@jit
def _sense_contenders(pos: np.ndarray, obs: np.ndarray, ranges: np.ndarray,
                      start: np.ndarray, cols: np.ndarray, radius: float, samples: int,
                      depth: int, s_start: np.ndarray, s_col: np.ndarray,
                      s_vals: np.ndarray, s_flags: np.ndarray, wanted: np.ndarray,
                      geo: tuple, work: tuple) -> int:  # type: ignore[type-arg]
    """sense_raycast(lazy=True): see there. The geometry (bearing, half-angle) of a
    candidate is computed only when one of the tried disks could compete with it. Its
    arrays are taken from ``work``'s scratch (work.py)."""
    wf, wi, wb, f_at, i_at = work
    u, f_at = take(wf, f_at, samples + 2)
    fracs, f_at = take(wf, f_at, depth)
    rays.sampling_into(u, fracs)
    gap = 2.0 / (samples + 1)
    r2 = radius * radius
    # The bisection's error on an angle is below h 2**-depth, h = 3 beta / (samples + 1)
    # <= 3 (pi / 2) / (samples + 1): the best angle's rivals are those within twice that.
    window = 2.0 * 3.0 * (0.5 * math.pi) / (samples + 1) * 2.0 ** -depth + 1e-12
    m_max = 0
    for b in range(obs.shape[0]):
        m_max = max(m_max, start[b + 1] - start[b])
    rx, f_at = take(wf, f_at, m_max)
    ry, f_at = take(wf, f_at, m_max)
    d2, f_at = take(wf, f_at, m_max)
    dist, f_at = take(wf, f_at, m_max)
    phi, f_at = take(wf, f_at, m_max)
    beta, f_at = take(wf, f_at, m_max)
    key, f_at = take(wf, f_at, m_max)  # sin^2 of the unoccluded visible half-angle: a bound
    offsets, f_at = take(wf, f_at, samples + 2)
    own_root, f_at = take(wf, f_at, samples + 2)
    edges, f_at = take(wf, f_at, 4 + 2 * m_max)
    out, f_at = take(wf, f_at, 5)
    flat_outs, f_at = take(wf, f_at, 5 * m_max)
    outs = flat_outs.reshape((m_max, 5))
    by_key, i_at = take(wi, i_at, m_max)
    rel, i_at = take(wi, i_at, m_max)
    ob_rel, i_at = take(wi, i_at, geo[3].shape[0])
    known, b_at = take(wb, 0, m_max)  # phi, beta, dist computed
    ok, b_at = take(wb, b_at, m_max)
    listed, b_at = take(wb, b_at, m_max)
    tried, b_at = take(wb, b_at, m_max)
    sees, b_at = take(wb, b_at, samples + 2)
    n_s = 0
    for b in range(obs.shape[0]):
        s_start[b] = n_s
        i = obs[b]
        max_range = ranges[b]
        first_q = start[b]
        n_c = start[b + 1] - first_q
        reach2 = (max_range + radius) ** 2
        for m in range(n_c):
            j = cols[first_q + m]
            rx[m] = pos[j, 0] - pos[i, 0]
            ry[m] = pos[j, 1] - pos[i, 1]
            d2[m] = rx[m] * rx[m] + ry[m] * ry[m]
            known[m] = False
            listed[m] = False
            tried[m] = False
            # ok as sense_raycast decides it (distance > R_s, nearest point in range); its
            # distance and angles are computed exactly (hypot) before any use
            ok[m] = d2[m] > r2 * (1.0 - 1e-12) and d2[m] <= reach2 * (1.0 + 1e-12)
            if ok[m]:
                tangent2 = d2[m] - r2
                if tangent2 <= max_range * max_range:
                    key[m] = r2 / d2[m]
                else:  # the range circle cuts the disk: sin^2 of psi, cos psi by cosines
                    d = math.sqrt(d2[m])
                    cos_psi = (max_range * max_range + d2[m] - r2) / (2.0 * max_range * d)
                    key[m] = max(0.0, 1.0 - min(cos_psi, 1.0) ** 2)
            else:
                key[m] = -1.0
            by_key[m] = m
        # by the upper bound, largest first (insertion sort: a few candidates)
        for m in range(1, n_c):
            v = by_key[m]
            k = m - 1
            while k >= 0 and key[by_key[k]] < key[v]:
                by_key[k + 1] = by_key[k]
                k -= 1
            by_key[k + 1] = v
        best = -1.0
        for rank in range(n_c):
            m = by_key[rank]
            if key[m] <= 0.0:
                break  # sorted: none of the rest is visible
            if best > 0.0 and 2.0 * math.asin(min(math.sqrt(key[m]), 1.0)) < best - window:
                break  # none of the rest can beat the best: its bound is smaller
            tried[m] = True
            alpha = _try(m, n_c, rx, ry, d2, dist, phi, beta, known, ok, key, radius,
                         max_range, gap, rel, u, fracs, offsets, own_root, sees, edges, out,
                         outs, listed, pos[i, 0], pos[i, 1], geo, ob_rel)
            best = max(best, alpha)
        m = _index_of(cols, first_q, n_c, wanted[b])  # the fixed neighbour, always
        if m >= 0 and not tried[m] and key[m] > 0.0:
            _try(m, n_c, rx, ry, d2, dist, phi, beta, known, ok, key, radius, max_range, gap,
                 rel, u, fracs, offsets, own_root, sees, edges, out, outs, listed,
                 pos[i, 0], pos[i, 1], geo, ob_rel)
        for m in range(n_c):  # in candidate order, as the full list
            if listed[m]:
                n_s = _emit(m, cols[first_q + m], outs[m], radius, n_s, s_col, s_vals,
                            s_flags)
    s_start[obs.shape[0]] = n_s
    return n_s


@jit
def _try(m: int, n_c: int, rx: np.ndarray, ry: np.ndarray, d2: np.ndarray, dist: np.ndarray,
         phi: np.ndarray, beta: np.ndarray, known: np.ndarray, ok: np.ndarray,
         key: np.ndarray, radius: float, max_range: float, gap: float, rel: np.ndarray,
         u: np.ndarray, fracs: np.ndarray, offsets: np.ndarray, own_root: np.ndarray,
         sees: np.ndarray, edges: np.ndarray, out: np.ndarray, outs: np.ndarray,
         listed: np.ndarray, ox: float, oy: float, geo: tuple,  # type: ignore[type-arg]
         ob_rel: np.ndarray) -> float:
    """Sense candidate m in full; its visible angle (-1 if it is not seen)."""
    _geometry(m, rx, ry, dist, phi, beta, known, ok, radius, max_range)
    if not ok[m]:
        return -1.0
    n_rel = _relevant(m, n_c, rx, ry, d2, dist, phi, beta, known, ok, key, radius,
                      max_range, gap, rel)
    ob_start, ob_pts, ob_rad, ob_box = geo
    n_ob = near_obstacles(ox, oy, ox + rx[m], oy + ry[m], radius, ob_box, ob_rel)
    ob = (ox, oy, ob_start, ob_pts, ob_rad, ob_rel, n_ob)
    if not rays.sense_candidate(m, phi, beta, dist, rx, ry, rel, n_rel, u, fracs, radius,
                                max_range, offsets, own_root, sees, edges, out, ob):
        return -1.0
    outs[m, :] = out
    listed[m] = True
    return out[1] - out[0]


@jit
def _index_of(cols: np.ndarray, first: int, n: int, col: int) -> int:
    if col < 0:
        return -1
    for m in range(n):
        if cols[first + m] == col:
            return m
    return -1


@jit
def _geometry(m: int, rx: np.ndarray, ry: np.ndarray, dist: np.ndarray, phi: np.ndarray,
              beta: np.ndarray, known: np.ndarray, ok: np.ndarray, radius: float,
              max_range: float) -> None:
    """A candidate's distance, bearing and half-angle, exactly as sense_raycast has them."""
    if known[m]:
        return
    known[m] = True
    dist[m] = math.hypot(rx[m], ry[m])
    ok[m] = dist[m] > radius and dist[m] - radius <= max_range
    phi[m] = math.atan2(ry[m], rx[m])
    beta[m] = math.asin(min(radius / dist[m], 1.0)) if ok[m] else 0.0


@jit
def _relevant(m: int, n_c: int, rx: np.ndarray, ry: np.ndarray, d2: np.ndarray,
              dist: np.ndarray, phi: np.ndarray, beta: np.ndarray, known: np.ndarray,
              ok: np.ndarray, key: np.ndarray, radius: float, max_range: float, gap: float,
              rel: np.ndarray) -> int:
    """Candidate m's relevant set (the disks that can compete in its widened footprint:
    sense_raycast's rule). A disk clearly out of reach is ruled out from the angle between
    the two directions alone: the rule's threshold beta_q + beta_m (1 + gap) is below
    (pi/2) R_s (1/d_q + (1 + gap)/d_m) =: T, so cos(sep) < 1 - T^2/2 <= cos T rules it out;
    the others get their exact angles and the exact rule."""
    n_rel = 0
    for q in range(n_c):
        if key[q] <= 0.0 and not known[q]:
            continue  # not ok (inside the observer's disk, or out of range)
        if q != m and not known[q]:
            d_q = math.sqrt(d2[q])
            bound = 0.5 * math.pi * radius * (1.0 / d_q + (1.0 + gap) / dist[m])
            if bound < 0.5 * math.pi:
                cos_sep = (rx[q] * rx[m] + ry[q] * ry[m]) / (d_q * dist[m])
                if cos_sep < (1.0 - 0.5 * bound * bound) * (1.0 - 1e-9):
                    continue
            _geometry(q, rx, ry, dist, phi, beta, known, ok, radius, max_range)
        if not ok[q]:
            continue
        sep = abs(phi[q] - phi[m])
        sep = min(sep, 2.0 * math.pi - sep)
        if sep <= beta[q] + beta[m] * (1.0 + gap):
            rel[n_rel] = q
            n_rel += 1
    return n_rel
