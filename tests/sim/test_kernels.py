"""The compiled kernels do the readable code's maths (STYLE 11): each kernel against its
readable twin on random states, to rounding.

- the laws (``_kernels.laws``) against leader.py and follower.py, singular points included;
- the ray-cast sensor (``_kernels.sensing``) against raycast.py on cluttered scenes:
  the same disks seen, the same occluded / clipped flags, the same edges;
- the graph (``_kernels.graph``) against topology.py on random edge sets;
- the swept contact test (``_kernels.contacts``) against segment_min_distance, on both
  of its candidate paths.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from circnav_phys.laws import follower, leader
from circnav_phys.laws.angles import wrap
from circnav_phys.sim._kernels import contacts as kcontacts
from circnav_phys.sim._kernels import graph as kgraph
from circnav_phys.sim._kernels import laws as klaws
from circnav_phys.sim._kernels import sensing as ksensing
from circnav_phys.sim._kernels import work as kwork
from circnav_phys.sim.contacts import segment_min_distance
from circnav_phys.sim.raycast import sense_disks
from circnav_phys.sim.topology import build_graph

ROUNDING = 1e-12


def _same(a: float, b: float, tol: float = ROUNDING) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def test_the_leader_law_kernel_is_leader_py_to_rounding():
    rng = np.random.default_rng(0)
    n_sat = 0
    for k in range(3000):
        r0 = rng.choice([rng.uniform(0.0, 50.0), rng.uniform(150.0, 600.0), 8.0])
        theta, gamma = rng.uniform(-math.pi, math.pi, 2)
        x, y = r0 * math.cos(theta), r0 * math.sin(theta)
        if k == 0:
            x = y = 0.0  # the target itself: undefined
        gains = {"k_r": rng.uniform(0.5, 3), "alpha": rng.uniform(0.1, 0.9),
                 "k_phi": rng.uniform(0.5, 4), "beta": rng.uniform(0.1, 0.9)}
        w_limit = rng.uniform(0.5, 0.999)
        sigma = int(rng.choice([-1, 1]))
        want = leader.leader_turn_rate(x, y, gamma, 28.0, target_x=0.0, target_y=0.0,
                                       radius=8.0, sigma=sigma, w_limit_fraction=w_limit,
                                       **gains)
        u, w, saturated = klaws.leader_u(x, y, gamma, 28.0, 0.0, 0.0, 8.0, float(sigma),
                                         gains["k_r"], gains["alpha"], gains["k_phi"],
                                         gains["beta"], w_limit)
        assert saturated == want.saturated
        assert _same(u, want.u) and _same(w, want.w), (k, u, want.u)
        n_sat += saturated
    assert 300 < n_sat < 2700  # both sides of the saturation threshold were tested


def test_the_follower_law_kernel_is_follower_py_to_rounding_singular_points_included():
    rng = np.random.default_rng(1)
    kinds = {"finite": 0, "inf": 0, "nan": 0}
    for k in range(5000):
        args = dict(gamma_i=rng.uniform(-4, 4), speed_i=rng.uniform(20, 45),
                    gamma_j=rng.uniform(-4, 4), speed_j=rng.uniform(20, 45),
                    gamma_j_dot=rng.uniform(-5, 5), r_ij=rng.uniform(0.0, 20.0),
                    lambda_ij=rng.uniform(-4, 4), e1_bar=rng.uniform(-1, 1),
                    e2_bar=rng.uniform(-0.6, 0.6), mu=rng.uniform(0.01, 1),
                    kappa=rng.uniform(0.5, 3), eta=rng.uniform(0.3, 1.2))
        if k % 7 == 0:  # on the barrier: D infinite
            args["lambda_ij"] = args["gamma_i"] + args["eta"]
        if k % 11 == 0:  # r_ij = 0: the LOS rate is undefined
            args["r_ij"] = 0.0
        want = follower.follower_turn_rate(**args)
        u, a, z2, v = klaws.follower_u(*args.values())
        assert _same(u, want.u) and _same(a, want.A) and _same(z2, want.z2), (k, args)
        assert _same(v, want.V), (k, args)
        kinds["nan" if math.isnan(u) else "inf" if math.isinf(u) else "finite"] += 1
    assert min(kinds.values()) > 0, kinds


@pytest.mark.parametrize("sigma", [1, -1])
def test_the_derived_e2_bar_kernel_is_follower_py(sigma):
    rng = np.random.default_rng(2)
    for rho, e1 in rng.uniform([0.5, -2.0], [1.6, 2.0], (500, 2)):
        assert _same(klaws.derived_e2_bar(rho, e1, float(sigma)),
                     follower.derived_e2_bar(rho, e1, sigma))
    assert math.isnan(klaws.derived_e2_bar(1.0, 0.0, 1.0))  # i on top of j: undefined


NO_OBSTACLES = (np.zeros(1, np.int64), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 3)))


def _kernel_sense(origin, centres, radius, max_range, samples=7, depth=24, lazy=False,
                  wanted=-1, geo=NO_OBSTACLES, work=None):
    work = kwork.no_scratch() if work is None else work
    pos = np.vstack([origin, centres]).astype(np.float64)
    m = len(centres)
    s_col = np.zeros(m, np.int64)
    s_vals = np.zeros((m, 3))
    s_flags = np.zeros((m, 3), np.int64)
    s_start = np.zeros(2, np.int64)
    n = ksensing.sense_raycast(pos, np.array([0], np.int64), np.array([max_range]),
                               np.array([0, m], np.int64), np.arange(1, m + 1, dtype=np.int64),
                               radius, samples, depth, s_start, s_col, s_vals, s_flags,
                               np.array([wanted], np.int64), lazy, geo, work)
    return {int(s_col[q]) - 1: (s_vals[q].copy(), s_flags[q].copy()) for q in range(n)}


def _scene(rng: np.random.Generator, k: int, radius: float):
    origin = rng.uniform(-5, 5, 2)
    max_range = float(rng.uniform(2, 9)) if k % 3 else math.inf
    centres = []
    for _ in range(int(rng.integers(1, 9))):
        d = rng.uniform(0.3 * radius, 10)  # some contain the observer, some overlap
        a = rng.uniform(0, 1.5 if k % 2 else 2 * math.pi)
        centres.append(origin + [d * math.cos(a), d * math.sin(a)])
    return origin, np.array(centres), max_range


def test_the_ray_cast_kernel_sees_what_raycast_py_sees():
    """Cluttered scenes (occlusion, range clipping, overlapping disks, disks containing
    the observer): the same visible disks, flags and edges, to rounding."""
    rng = np.random.default_rng(3)
    radius = 0.5
    counts = {"seen": 0, "occluded": 0, "clipped": 0, "four_rays": 0}
    for k in range(1500):
        origin, centres, max_range = _scene(rng, k, radius)
        want = {s.disk: s for s in sense_disks(origin, centres, radius, max_range=max_range)}
        got = _kernel_sense(origin, centres, radius, max_range)
        assert got.keys() == want.keys(), k
        for d, s in want.items():
            vals, flags = got[d]
            assert bool(flags[0]) == s.occluded and bool(flags[1]) == s.clipped, k
            assert abs(vals[2] - s.alpha) < 1e-12 and abs(wrap(vals[1] - s.bearing)) < 1e-12
            assert 0 < flags[2] <= 7 + 2 * 24
            counts["seen"] += 1
            counts["occluded"] += s.occluded
            counts["clipped"] += s.clipped
            counts["four_rays"] += flags[2] == 4
    assert counts["seen"] > 2000 and counts["occluded"] > 100 and counts["clipped"] > 100
    assert counts["four_rays"] > 0.3 * counts["seen"]  # the certified path is the common one


def _lazy_scenes(count, radius):
    """The scenes of the lazy-sensing tests, with a wanted (fixed) neighbour in every
    fourth: (origin, centres, range, wanted index or -1)."""
    rng = np.random.default_rng(6)
    for k in range(count):
        origin, centres, max_range = _scene(rng, k, radius)
        wanted = int(rng.integers(1, len(centres) + 1)) if k % 4 == 0 else -1
        yield origin, centres, max_range, wanted


def _assert_same_readings(got, want):
    """Every sighting of ``got`` has ``want``'s readings and flags, bit for bit."""
    for d in got:
        np.testing.assert_array_equal(got[d][0], want[d][0])
        np.testing.assert_array_equal(got[d][1], want[d][1])


def test_lazy_sensing_chooses_the_out_neighbour_full_sensing_chooses():
    """The world senses only the disks that can be its out-neighbour (the largest visible
    angles, and a static graph's fixed neighbour): those it lists are sightings of the
    full list with the same readings, the chosen one (largest angle, ties to the lowest
    index) is among them, and so is the fixed neighbour when the full list has it."""
    radius = 0.5
    left_out = 0
    for origin, centres, max_range, wanted in _lazy_scenes(1500, radius):
        full = _kernel_sense(origin, centres, radius, max_range)
        lazy = _kernel_sense(origin, centres, radius, max_range, lazy=True, wanted=wanted)
        assert lazy.keys() <= full.keys()
        _assert_same_readings(lazy, full)
        if not full:
            assert not lazy
            continue
        pick = min(full, key=lambda d: (-full[d][0][2], d))
        assert pick == min(lazy, key=lambda d: (-lazy[d][0][2], d))
        assert (wanted - 1 in lazy) == (wanted - 1 in full)
        left_out += len(full) - len(lazy)
    assert left_out > 1000  # most sightings were not sensed


def test_lazy_sensing_reads_nothing_from_its_scratch_it_did_not_write():
    """The world's scratch (work.py) holds whatever the last phase left there: the lazy
    sensor given scratch full of garbage (NaN, huge integers, True), from an offset, gives
    exactly what fresh arrays give, on the scenes above."""
    radius = 0.5
    taken = 0
    for origin, centres, max_range, wanted in _lazy_scenes(600, radius):
        n = len(centres) + 1
        dirty = (np.full(kwork.float_words(n, 7, 24, n) + 3, np.nan),
                 np.full(kwork.int_words(n, 0) + 2, 2**40, np.int64),
                 np.ones(kwork.bool_words(n, 7), np.bool_), 3, 2)
        fresh = _kernel_sense(origin, centres, radius, max_range, lazy=True, wanted=wanted)
        got = _kernel_sense(origin, centres, radius, max_range, lazy=True, wanted=wanted,
                            work=dirty)
        assert got.keys() == fresh.keys()
        _assert_same_readings(got, fresh)
        taken += np.isfinite(dirty[0]).sum() > 0
    assert taken == 600  # the scratch was used (written) every time


def test_the_graph_kernel_is_topology_py():
    rng = np.random.default_rng(4)
    for _ in range(500):
        n = int(rng.integers(1, 12))
        ids = rng.permutation(100)[:n].astype(np.int64)
        role = (rng.random(n) < 0.75).astype(np.int64)  # 1 follower, 0 leader
        present = rng.random(n) < 0.9
        out = np.full(n, kgraph.ABSENT, np.int64)
        for c in np.flatnonzero(present):
            choices = [j for j in np.flatnonzero(present) if j != c]
            out[c] = -1 if role[c] == 0 or not choices or rng.random() < 0.1 else rng.choice(
                choices)
        order = np.zeros(n, np.int64)
        root = np.zeros(n, np.int64)
        reason = np.zeros(n, np.int64)
        culprit = np.zeros(n, np.int64)
        id_order = np.argsort(ids).astype(np.int64)
        id_rank = np.empty(n, np.int64)
        id_rank[id_order] = np.arange(n)
        m = kgraph.build_graph(out, role, id_order, id_rank, order, root, reason, culprit)
        edges = {int(ids[c]): (None if out[c] < 0 else int(ids[out[c]]))
                 for c in range(n) if out[c] != kgraph.ABSENT}
        want = build_graph(edges, {int(ids[c]) for c in range(n) if role[c] == 0
                                   and out[c] != kgraph.ABSENT})
        assert tuple(int(ids[c]) for c in order[:m]) == want.order
        for c in range(n):
            if out[c] == kgraph.ABSENT:
                continue
            aid = int(ids[c])
            assert want.root[aid] == (None if root[c] < 0 else int(ids[root[c]]))
            words = {kgraph.NP_CYCLE: "cycle", kgraph.NP_NO_NEIGHBOUR: "no neighbour"}
            got = (None if reason[c] == kgraph.NP_NONE
                   else words.get(int(reason[c]), f"follows {ids[culprit[c]]}"))
            assert want.no_path.get(aid) == got


@pytest.mark.parametrize("n", [10, 120])
def test_the_swept_kernel_finds_every_close_pair_and_the_exact_minimum(n):
    """Both candidate paths (every pair; the grid above 48 agents) against an all-pairs
    computation with contacts.segment_min_distance."""
    rng = np.random.default_rng(5 + n)
    limit = 1.0
    for _ in range(40):
        p0 = rng.uniform(0, 6 * math.sqrt(n), (n, 2))
        p1 = p0 + rng.normal(0, 1.5, (n, 2))  # long steps: contacts can begin far apart
        best = np.zeros(2)
        close = np.zeros((n * n, 6))
        count = kcontacts.swept(p0, p1, limit, 48, best, close)
        k, m = np.triu_indices(n, 1)
        dist, s = segment_min_distance(p0[m] - p0[k], p1[m] - p1[k])
        want = {(int(a), int(b)) for a, b in zip(k[dist < limit], m[dist < limit],
                                                 strict=True)}
        got = {(int(r[0]), int(r[1])) for r in close[:count]}
        assert got == want
        reach = limit + 2 * np.hypot(*(p1 - p0).T).max()
        in_reach = np.hypot(*(p0[m] - p0[k]).T) <= reach
        assert best[0] == pytest.approx(dist[in_reach].min(), abs=1e-12)


def test_a_change_to_any_kernel_module_invalidates_every_cached_kernel(tmp_path, monkeypatch):
    """numba stamps a cached function with its own file; a kernel calling one in another
    module would keep that callee's old code. Here every kernel's stamp covers all
    kernel modules: editing one changes the stamp of a kernel in another."""
    import shutil

    import circnav_phys.sim._kernels as kernels
    from circnav_phys.sim._kernels import step

    copy = tmp_path / "_kernels"
    shutil.copytree(kernels._HERE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(kernels, "_HERE", copy)
    before = kernels._package_stamp()
    contacts_py = copy / "contacts.py"
    contacts_py.write_text(contacts_py.read_text() + "\n# edited\n")
    assert kernels._package_stamp() != before
    monkeypatch.setattr(kernels, "_HERE", kernels.Path(step.__file__).resolve().parent)
    locator = kernels._InTree.from_function(step.after_physics.py_func, step.__file__)
    assert locator is not None and locator.get_source_stamp() == kernels._STAMP


def test_an_isolated_disk_the_range_circle_cuts_is_certified_with_four_rays():
    """A lone disk that reaches beyond the sensor's range is seen up to the range circle
    (raycast.py's reading, flagged clipped) and decided on the certified path: four real
    rays, not the samples and two bisections of the general path."""
    radius, max_range = 0.5, 5.0
    for d in (5.1, 5.3, 5.45):
        origin, centres = np.zeros(2), np.array([[d, 0.0]])
        (want,) = sense_disks(origin, centres, radius, max_range=max_range)
        vals, flags = _kernel_sense(origin, centres, radius, max_range)[0]
        assert want.clipped and bool(flags[1])
        assert abs(vals[2] - want.alpha) < 1e-12 < 2 * math.asin(radius / d) - want.alpha
        assert flags[2] == 4, d
