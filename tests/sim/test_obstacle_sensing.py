"""Sensing through obstacles (issue 15): the compiled sensor against references that do
not share its obstacle geometry.

- ray-cast: raycast.py's readable algorithm, its rays stopped where pymunk's own segment
  query (``Space.segment_query_first`` on the obstacles' pymunk shapes) says they meet
  an obstacle; the compiled sensor uses the exact geometry of _kernels/obstacles.py;
- ideal: a disk is seen iff pymunk finds no obstacle on the segment between the centres.

Observers stand outside every obstacle (pymunk misses a thick wall's round end from
inside its band: tests/sim/test_beyond_obstacle_kernels.py).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pytest

from circnav_phys.scenario.obstacles import (
    distance_to,
    geometry,
    obstacle_shapes,
    pack_obstacles,
)
from circnav_phys.sim import raycast
from circnav_phys.sim._kernels import sensing as ksensing
from circnav_phys.sim._kernels import work as kwork

RADIUS = 0.5


def _packed(geoms):
    start, pts, rad = pack_obstacles(geoms)
    box = np.zeros((len(geoms), 3))
    for k, g in enumerate(geoms):
        p = np.asarray(g.points, dtype=np.float64)
        c = p.mean(axis=0)
        box[k] = (c[0], c[1], float(np.max(np.hypot(*(p - c).T))) + g.radius)
    return start, pts, rad, box


def _space(geoms):
    space = pymunk.Space()
    space.add(*obstacle_shapes(geoms, space.static_body))
    return space


def _pymunk_occluder(space, origin, max_range):
    ox, oy = float(origin[0]), float(origin[1])

    def occ(rays):
        out = np.full(rays.shape, math.inf)
        for e, ray in enumerate(rays.ravel()):
            end = (ox + max_range * ray.real, oy + max_range * ray.imag)
            hit = space.segment_query_first((ox, oy), end, 0.0, pymunk.ShapeFilter())
            if hit is not None:
                out.flat[e] = hit.alpha * max_range
        return out
    return occ


def _scene(rng):
    obstacles = []
    for _ in range(int(rng.integers(1, 4))):
        kind = rng.integers(3)
        c = rng.uniform(-4, 4, 2)
        if kind == 0:
            obstacles.append({"shape": "circle", "centre": c.tolist(),
                              "radius": float(rng.uniform(0.2, 1.0))})
        elif kind == 1:
            d = rng.uniform(-2, 2, 2)
            obstacles.append({"shape": "segment", "points": [(c - d).tolist(), (c + d).tolist()],
                              "thickness": float(rng.choice([0.0, 0.2]))})
        else:
            a = np.sort(rng.uniform(0, 2 * np.pi, 4))
            r = rng.uniform(0.4, 1.2)
            obstacles.append({"shape": "polygon", "points": [
                (c + r * np.array([math.cos(t), math.sin(t)])).tolist() for t in a]})
    geoms = [geometry(o) for o in obstacles]
    # observer and disks outside every obstacle (by more than R_s)
    points = []
    while len(points) < 9:
        p = rng.uniform(-6, 6, 2)
        if all(distance_to(g, *p) > RADIUS + 0.05 for g in geoms) and all(
                np.hypot(*(p - q)) > 2 * RADIUS + 0.05 for q in points):
            points.append(p)
    return geoms, np.array(points)


def _kernel(origin, centres, max_range, geo, lazy=False, ideal=False):
    pos = np.vstack([origin, centres]).astype(np.float64)
    m = len(centres)
    s_col = np.zeros(m, np.int64)
    s_vals = np.zeros((m, 3))
    s_flags = np.zeros((m, 3), np.int64)
    s_start = np.zeros(2, np.int64)
    args = (pos, np.array([0], np.int64), np.array([max_range]), np.array([0, m], np.int64),
            np.arange(1, m + 1, dtype=np.int64), RADIUS)
    if ideal:
        n = ksensing.sense_ideal(*args, s_start, s_col, s_vals, s_flags, geo,
                                 kwork.no_scratch())
    else:
        n = ksensing.sense_raycast(*args, 7, 24, s_start, s_col, s_vals, s_flags,
                                   np.array([-1], np.int64), lazy, geo, kwork.no_scratch())
    return {int(s_col[q]) - 1: (s_vals[q].copy(), s_flags[q].copy()) for q in range(n)}


def test_the_raycast_sensor_sees_around_obstacles_as_pymunk_rays_do():
    rng = np.random.default_rng(7)
    hidden = partly = compared = 0
    for _ in range(60):
        geoms, pts = _scene(rng)
        origin, centres = pts[0], pts[1:]
        max_range = 9.0
        geo = _packed(geoms)
        want = {s.disk: s for s in raycast.sense_disks(
            origin, centres, RADIUS, max_range=max_range,
            occluder=_pymunk_occluder(_space(geoms), origin, max_range))}
        free = {s.disk for s in raycast.sense_disks(origin, centres, RADIUS,
                                                      max_range=max_range)}
        got = _kernel(origin, centres, max_range, geo)
        assert set(got) == set(want)
        for k, s in want.items():
            vals, flags = got[k]
            assert vals[2] == pytest.approx(s.alpha, abs=1e-8)
            assert math.remainder(vals[1] - s.bearing, 2 * math.pi) == pytest.approx(
                0.0, abs=1e-8)
            assert bool(flags[0]) == s.occluded
            compared += 1
            partly += s.occluded
        hidden += len(free - set(want))
        # the lazy sensor lists the largest angle (the out-neighbour) with the same reading
        lazy = _kernel(origin, centres, max_range, geo, lazy=True)
        if want:
            best = max(want.values(), key=lambda s: (s.alpha, -s.disk))
            assert lazy[best.disk][0] == pytest.approx(got[best.disk][0], abs=1e-12)
    assert compared > 100 and partly > 10 and hidden > 10  # obstacles did hide disks


def test_the_ideal_sensor_sees_a_centre_only_along_a_clear_line():
    rng = np.random.default_rng(8)
    blocked = 0
    for _ in range(60):
        geoms, pts = _scene(rng)
        origin, centres = pts[0], pts[1:]
        space = _space(geoms)
        got = _kernel(origin, centres, 9.0, _packed(geoms), ideal=True)
        for k, c in enumerate(centres):
            d = float(np.hypot(*(c - origin)))
            hit = space.segment_query_first(tuple(origin), tuple(c), 0.0, pymunk.ShapeFilter())
            visible = d <= 9.0 and hit is None
            assert (k in got) == visible, (k, d, hit)
            blocked += d <= 9.0 and hit is not None
    assert blocked > 10
