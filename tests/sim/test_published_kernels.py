"""The other published laws' compiled twins (``_kernels.published``) do their readable
functions' maths (STYLE 11): on random states, singular points included, to rounding; and
the world runs the twin in the law's place, giving the trajectory the readable function
gives (issue 25)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from circnav_phys.laws import builtin, cyclic_pursuit, gvf_circle, lgvf
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim import commands
from circnav_phys.sim._kernels import published as kpublished
from circnav_phys.sim.world import World, simulate
from tests.paths import ROOT

ROUNDING = 1e-12


def _same(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= ROUNDING * max(1.0, abs(a), abs(b))


def _states(rng: np.random.Generator, n: int):
    for k in range(n):
        r0 = rng.choice([rng.uniform(0.0, 50.0), rng.uniform(200.0, 5000.0), 10.0,
                         rng.uniform(1e-9, 1e-3)])
        theta, gamma = rng.uniform(-math.pi, math.pi, 2)
        tx, ty = rng.uniform(-20.0, 20.0, 2)
        x, y = tx + r0 * math.cos(theta), ty + r0 * math.sin(theta)
        if k == 0:
            x, y = tx, ty  # the centre: u undefined (nan) in both
        yield x, y, float(gamma), float(rng.uniform(0.1, 40.0)), float(tx), float(ty), \
            float(rng.uniform(0.5, 30.0)), int(rng.choice([-1, 1]))


def test_the_gvf_twin_is_gvf_circle_py_to_rounding():
    rng = np.random.default_rng(25)
    exact = 0
    for x, y, gamma, v, tx, ty, radius, sigma in _states(rng, 3000):
        k_e, k_n = rng.uniform(0.05, 5.0, 2)
        want = gvf_circle.gvf_turn_rate(x, y, gamma, v, target_x=tx, target_y=ty,
                                        radius=radius, sigma=sigma, k_e=k_e, k_n=k_n).u
        got = kpublished.gvf_u(x, y, gamma, v, tx, ty, radius, float(sigma), k_e, k_n)
        assert _same(got, want), (x, y, gamma, got, want)
        exact += got == want or (math.isnan(got) and math.isnan(want))
    assert exact >= 2990  # the same operations in the same order: almost always the bits


def test_the_lgvf_twin_is_lgvf_py_to_rounding():
    rng = np.random.default_rng(26)
    exact = 0
    for x, y, gamma, v, tx, ty, radius, sigma in _states(rng, 3000):
        k_theta = float(rng.uniform(0.05, 5.0))
        want = lgvf.lgvf_turn_rate(x, y, gamma, v, target_x=tx, target_y=ty, radius=radius,
                                   sigma=sigma, k_theta=k_theta).u
        got = kpublished.lgvf_u(x, y, gamma, v, tx, ty, radius, float(sigma), k_theta)
        assert _same(got, want), (x, y, gamma, got, want)
        exact += got == want or (math.isnan(got) and math.isnan(want))
    assert exact >= 2990


def test_the_pursuit_twin_is_cyclic_pursuit_py_to_rounding():
    rng = np.random.default_rng(27)
    for _ in range(3000):
        gamma, bearing = rng.uniform(-4 * math.pi, 4 * math.pi, 2)
        k = float(rng.uniform(0.01, 10.0))
        assert _same(kpublished.pursuit_u(gamma, bearing, k),
                     cyclic_pursuit.pursuit_turn_rate(gamma, bearing, k=k))


def test_the_world_evaluates_the_twins_in_the_laws_place():
    s = {"name": "t", "duration": 1.0, "dt": 0.01, "sensor": {"model": "ideal"},
         "agents": [{"id": 1, "role": "leader", "law": "gvf_circle", "radius": 10.0,
                     "position": [20.0, 0.0], "speed": 2.0, "heading": 0.0},
                    {"id": 2, "role": "leader", "law": "lgvf", "radius": 10.0,
                     "position": [-20.0, 0.0], "speed": 2.0, "heading": 0.0},
                    {"id": 3, "role": "follower", "law": "cyclic_pursuit",
                     "position": [0.0, 30.0], "speed": 1.0, "heading": 0.0},
                    {"id": 4, "role": "follower", "law": "paper",
                     "position": [0.0, -30.0], "speed": 1.0, "heading": 0.0}]}
    w = World(scenario_from_mapping(s))
    assert w._twins == {0: "gvf_circle", 1: "lgvf", 2: "cyclic_pursuit"}


@pytest.mark.parametrize("law", ["gvf_circle", "lgvf"])
def test_a_run_with_the_twin_is_the_run_with_the_readable_law(law, monkeypatch):
    """Control: the same lone-leader run with the world's twin call replaced by the
    readable function (what the world ran before the twins) gives the same trajectory,
    to the bit (so the twins change no result measured before them)."""
    s = yaml.safe_load((ROOT / "scenarios" / "examples" / "lone_leader.yaml").read_text())
    s.update(duration=20.0, recording={"every": 1})
    s["agents"][0].update(law=law, position=[13.0, -4.0], heading=2.5)
    twin = simulate(scenario_from_mapping(copy.deepcopy(s)))

    def readable(name, me, seen, p):
        return builtin.BUILT_IN[name].fn(me, seen, p).u

    monkeypatch.setattr(commands, "_twin_command", readable)
    plain = simulate(scenario_from_mapping(copy.deepcopy(s)))
    assert twin.status == plain.status == "completed"
    np.testing.assert_array_equal(twin.x, plain.x)  # bit for bit: same operations, same
    np.testing.assert_array_equal(twin.u, plain.u)  # order, CPython's hypot
