"""The ray-cast sensor's certified path (``_kernels/rays.sense_certified``) returns what
its general path (``rays.sense_rays``: raycast.py's real rays throughout) returns, bit
for bit, for disks alone in their window and for disks that nearer disks partly hide
(issue 23, item 2); a perturbed edge shows the comparison can fail, and a grossly wrong
one that the certifying rays catch it."""

from __future__ import annotations

import math

import numpy as np

from circnav_phys.sim._kernels import rays

RADIUS = 0.5
SAMPLES, DEPTH = 7, 24
NO_OB = (0.0, 0.0, np.zeros(1, np.int64), np.zeros((0, 2)), np.zeros(0),
         np.zeros(0, np.int64), 0)


def _scene(rng: np.random.Generator, k: int):
    """A target disk and 1-3 nearer disks whose cones cut into its window (some hide it
    whole), 0-2 farther disks behind, and ranges that clip some of them. Disks are
    clear of each other except in one scene in ten (those take real rays)."""
    d = rng.uniform(1.2, 9.0)
    a = rng.uniform(-math.pi, math.pi)
    beta = math.asin(RADIUS / d)
    centres = [(d * math.cos(a), d * math.sin(a))]

    def add(dist: float, off: float) -> None:
        c = (dist * math.cos(a + off), dist * math.sin(a + off))
        if k % 10 == 0 or all(math.hypot(c[0] - x, c[1] - y) > 2 * RADIUS * 1.0001
                              for x, y in centres):
            centres.append(c)

    for _ in range(int(rng.integers(1, 4))):  # nearer, cutting into the target's window
        dh = rng.uniform(1.05, d)
        side = 1.0 if rng.random() < 0.5 else -1.0
        add(dh, side * (beta + math.asin(RADIUS / dh)) * rng.uniform(0.2, 1.2))
    for _ in range(int(rng.integers(0, 3))):  # farther, in the window or near it
        add(rng.uniform(d + 0.1, d + 4.0), rng.uniform(-2.0, 2.0) * beta)
    max_range = (math.inf, rng.uniform(0.6, d + 0.6), d + rng.uniform(-0.5, 0.5))[k % 3]
    return np.array(centres), float(max_range)


def _geometry(centres: np.ndarray, max_range: float):
    """sense_raycast's candidate arrays, the observer at the origin."""
    rx = centres[:, 0].copy()
    ry = centres[:, 1].copy()
    dist = np.hypot(rx, ry)
    ok = (dist > RADIUS) & (dist - RADIUS <= max_range)
    phi = np.arctan2(ry, rx)
    beta = np.where(ok, np.arcsin(np.minimum(RADIUS / dist, 1.0)), 0.0)
    return rx, ry, dist, phi, beta, ok


def _relevant(m: int, phi, beta, ok) -> np.ndarray:
    gap = 2.0 / (SAMPLES + 1)
    sep = np.abs(phi - phi[m])
    sep = np.minimum(sep, 2 * math.pi - sep)
    return np.flatnonzero(ok & (sep <= beta + beta[m] * (1.0 + gap))).astype(np.int64)


def _both(m, rx, ry, dist, phi, beta, rel, max_range, fast_beta=None):
    """(sense_candidate's return and out, the general path's): the candidate's own
    sensing (certified where it can) against real rays throughout, same inputs;
    ``fast_beta`` replaces the half-angles the certified path reads (a perturbed
    edge)."""
    u, fracs = rays.sampling(SAMPLES, DEPTH)
    scratch = [np.empty(SAMPLES + 2), np.empty(SAMPLES + 2), np.empty(SAMPLES + 2, np.bool_),
               np.empty(4 + 2 * len(rel))]
    fast = np.full(5, -1.0)
    seen = rays.sense_candidate(m, phi, beta if fast_beta is None else fast_beta, dist, rx,
                                ry, rel, len(rel), u, fracs, RADIUS, max_range, *scratch,
                                fast, NO_OB)
    offsets = phi[m] + beta[m] * u
    real = np.full(5, -1.0)
    seen_real = rays.sense_rays(m, rx, ry, rel, len(rel), fracs, RADIUS, max_range, offsets,
                                scratch[1], scratch[2], real, NO_OB)
    return (seen, fast), (seen_real, real)


def _same(a, b) -> bool:
    """Bit for bit: visibility, edges and flags (the ray counts differ by design)."""
    (seen_a, out_a), (seen_b, out_b) = a, b
    if seen_a != seen_b:
        return False
    return not seen_a or out_a[:4].tobytes() == out_b[:4].tobytes()


def _sightings(n_scenes: int, seed: int):
    rng = np.random.default_rng(seed)
    for k in range(n_scenes):
        centres, max_range = _scene(rng, k)
        rx, ry, dist, phi, beta, ok = _geometry(centres, max_range)
        for m in np.flatnonzero(ok):
            yield m, (rx, ry, dist, phi, beta, _relevant(m, phi, beta, ok), max_range)


def test_the_certified_path_is_the_general_path_bit_for_bit():
    """Partly hidden disks (and the nearer and farther disks around them, some alone in
    their window): the same visibility, edges and occluded / clipped flags as real rays
    throughout, bit for bit; and the certified path decides most of them."""
    counts = {"sightings": 0, "certified": 0, "hidden_certified": 0, "unseen": 0,
              "occluded": 0, "clipped": 0}
    for m, (rx, ry, dist, phi, beta, rel, max_range) in _sightings(700, 11):
        fast, real = _both(m, rx, ry, dist, phi, beta, rel, max_range)
        assert _same(fast, real), (m, fast, real)
        counts["sightings"] += 1
        if not real[0]:
            counts["unseen"] += 1
            continue
        out = fast[1]
        nearer = any(dist[q] < dist[m] for q in rel)
        counts["certified"] += out[4] == 4
        counts["hidden_certified"] += out[4] == 4 and nearer and bool(out[2])
        counts["occluded"] += bool(out[2])
        counts["clipped"] += bool(out[3])
    assert counts["sightings"] > 1500 and counts["unseen"] > 50, counts
    assert counts["occluded"] > 300 and counts["clipped"] > 100, counts
    # the certified path is the common one, for partly hidden disks too
    assert counts["hidden_certified"] > 0.9 * counts["occluded"], counts
    assert counts["certified"] > 0.9 * (counts["sightings"] - counts["unseen"]), counts


def test_the_comparison_sees_one_ulp_and_the_certifying_rays_catch_a_wrong_edge():
    """The bit-for-bit comparison can fail: a reading one ulp off, or with a flag
    flipped, is not the same. And the certifying rays catch a wrong edge in closed form:
    the certified path fed nearer disks' half-angles off by 1e-10 rad (about a tenth of
    the bisection's final bracket) or 1e-6 rad still returns the real rays' reading,
    because where the wrong edge changed a decision a certifying ray disagrees and the
    disk falls back to real rays (more than 4); at 1e-6 that is every disk a nearer one
    hides at an edge."""
    nudged = flipped = 0
    caught = {1e-10: 0, 1e-6: 0}
    hidden = 0
    for m, (rx, ry, dist, phi, beta, rel, max_range) in _sightings(300, 12):
        fast, real = _both(m, rx, ry, dist, phi, beta, rel, max_range)
        hiders = [q for q in rel if dist[q] < dist[m]]
        if not (real[0] and hiders):
            continue
        assert _same(fast, real)
        off = fast[1].copy()
        off[0] = np.nextafter(off[0], math.inf)
        nudged += not _same((True, off), real)
        off = fast[1].copy()
        off[2] = 1.0 - off[2]
        flipped += not _same((True, off), real)
        at_edge = real[1][2] == 1.0  # occluded: an edge is a nearer disk's tangent
        hidden += at_edge
        for shift in caught:
            fast_beta = beta.copy()
            fast_beta[hiders] += shift
            wrong, real = _both(m, rx, ry, dist, phi, beta, rel, max_range, fast_beta)
            assert _same(wrong, real), (m, shift, wrong, real)
            caught[shift] += at_edge and wrong[1][4] > 4
    assert hidden > 100 and nudged == flipped > hidden, (nudged, flipped, hidden)
    assert 0 < caught[1e-10] < hidden and caught[1e-6] == hidden, (caught, hidden)
