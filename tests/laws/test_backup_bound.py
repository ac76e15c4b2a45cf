"""Issue 22: why a filter must see every pair from the backup's reach on. With rho = v / W
the turning radius, |C| >= d - rho_i - rho_j and |M| <= rho_i + rho_j, so the backup
barrier h = |C| - |M| - r >= d - r - 2 (rho_i + rho_j): beyond backup_reach a pair's
h cannot be negative, and within it it can."""

from __future__ import annotations

import math
import random

import pytest

from circnav_phys.laws import safety


@pytest.mark.parametrize("turn", [-10.0, 10.0, -3.0])
def test_the_barrier_is_at_least_the_distance_less_the_reach(turn):
    rnd = random.Random(22)
    r = 6.12
    for _ in range(5000):
        d = rnd.uniform(0.0, 60.0)
        bearing = rnd.uniform(-math.pi, math.pi)
        vi, vj = rnd.uniform(1.0, 40.0), rnd.uniform(1.0, 40.0)
        gi, gj = rnd.uniform(-math.pi, math.pi), rnd.uniform(-math.pi, math.pi)
        c = safety.backup_constraint(d * math.cos(bearing), d * math.sin(bearing), gj, vj,
                                     gi, vi, turn, r, 1.0)
        reach = safety.backup_reach(vi, vj, abs(turn), r)
        assert c.h >= d - reach - 1e-9
        if d >= reach:
            assert c.h >= 0.0 and not c.inside


def test_the_bound_is_attained_so_the_reach_cannot_be_shorter():
    # opposite headings, the neighbour on the agent's right, the side both turn to:
    # the arms point apart, |M| = 2 rho, and the centres are 2 rho nearer than the
    # agents, |C| = d - 2 rho: h is the bound exactly, negative for every d below the
    # reach
    v, w, r = 40.0, 10.0, 6.12
    rho = v / w
    reach = safety.backup_reach(v, v, w, r)
    assert reach == pytest.approx(r + 4 * rho)
    for d in (9.0, 15.0, reach - 0.01):
        # turning right (s = -1): the arm m = (v / W) n points to the agent's left, so
        # the neighbour below a +x heading agent, heading -x, has its arm pointing down
        c = safety.backup_constraint(0.0, -d, math.pi, v, 0.0, v, -w, r, 1.0)
        assert c.h == pytest.approx(d - r - 4 * rho, abs=1e-12)
        assert c.h < 0.0 and c.inside
