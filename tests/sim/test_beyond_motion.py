"""The moving target and the imperfect actuator as the compiled step will evaluate them:
the array form agrees with the readable models, velocities are the derivatives of the
positions, the lag integrates its ODE exactly, and numba compiles the functions as they
are written (issue 15)."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from circnav_phys.scenario.actuation import lag_step, noisy_speed
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.scenario.target import (
    KIND_FIXED,
    as_target,
    pack_target,
    target_at,
    target_extent,
    target_state,
)
from circnav_phys.sim._kernels import laws as klaws
from tests.conftest import HEAD_ON

MOTIONS = {
    "linear": {"motion": "linear", "start": [1.0, -2.0], "speed": 3.0, "heading": 2.2},
    "waypoints": {"motion": "waypoints", "points": [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0],
                                                    [-1.0, 5.0]], "times": [0.5, 1.5, 2.0, 4.0]},
    "circle": {"motion": "circle", "centre": [2.0, 1.0], "radius": 5.0,
               "angular_speed": -0.7, "phase": 0.3},
    "fixed": [1.25, -3.5],
}

_compiled_state = numba.njit(cache=True)(target_state)  # numba compiles it as written


def _motion(name: str):
    return as_target(MOTIONS[name])


@pytest.mark.parametrize("name", sorted(MOTIONS))
def test_the_array_form_agrees_with_the_models(name):
    spec = _motion(name)
    packed = pack_target(spec)
    for t in np.r_[np.linspace(-0.5, 5.0, 201), [0.5, 1.5, 2.0, 4.0]]:
        got = target_state(float(t), *packed)
        assert got == pytest.approx(target_at(spec, float(t)), abs=1e-12)
        assert _compiled_state(float(t), *packed) == pytest.approx(got, abs=1e-13)


@pytest.mark.parametrize("name", ["linear", "waypoints", "circle"])
def test_the_velocity_is_the_derivative_of_the_position(name):
    packed = pack_target(_motion(name))
    h = 1e-6
    kinks = {0.5, 1.5, 2.0, 4.0}
    for t in np.linspace(0.01, 4.99, 97):
        if any(abs(t - k) < 2 * h for k in kinks):
            continue
        x0, y0, _, _ = target_state(t - h, *packed)
        x1, y1, _, _ = target_state(t + h, *packed)
        _, _, vx, vy = target_state(t, *packed)
        assert (x1 - x0) / (2 * h) == pytest.approx(vx, abs=1e-6)
        assert (y1 - y0) / (2 * h) == pytest.approx(vy, abs=1e-6)


def test_a_waypoint_path_passes_its_points_on_time_and_rests_outside_them():
    spec = _motion("waypoints")
    packed = pack_target(spec)
    for p, t in zip(spec.points, spec.times, strict=True):
        assert target_state(t, *packed)[:2] == pytest.approx(tuple(p), abs=1e-12)
    assert target_state(0.0, *packed) == (0.0, 0.0, 0.0, 0.0)  # before the first time
    assert target_state(9.0, *packed) == (-1.0, 5.0, 0.0, 0.0)  # after the last
    # right-continuous velocity: at times[1] the second segment's, (0, 3 / 0.5)
    assert target_state(1.5, *packed)[2:] == pytest.approx((0.0, 6.0))
    assert target_state(0.5, *packed)[2:] == pytest.approx((4.0, 0.0))


def test_a_circle_keeps_its_radius_and_speed():
    spec = _motion("circle")
    packed = pack_target(spec)
    for t in np.linspace(0.0, 10.0, 50):
        x, y, vx, vy = target_state(t, *packed)
        assert math.hypot(x - 2.0, y - 1.0) == pytest.approx(5.0)
        assert math.hypot(vx, vy) == pytest.approx(5.0 * 0.7)
        assert (x - 2.0) * vy - (y - 1.0) * vx < 0  # negative angular speed: clockwise


def test_a_fixed_target_is_returned_bit_for_bit():
    """A stationary run keeps computing with exactly the scenario's numbers."""
    s = scenario_from_mapping({**HEAD_ON, "target": [0.1, -0.7]})
    kind, params, times, points = pack_target(s.target)
    assert kind == KIND_FIXED
    for t in (0.0, 1.0, 1e9):
        x, y, vx, vy = target_state(t, kind, params, times, points)
        assert (x, y, vx, vy) == (0.1, -0.7, 0.0, 0.0)


@pytest.mark.parametrize("name", ["linear", "waypoints", "circle"])
def test_the_extent_holds_every_position_of_the_run(name):
    spec = _motion(name)
    ext = np.array(target_extent(spec, 5.0))
    for t in np.linspace(0.0, 5.0, 101):
        x, y, _, _ = target_at(spec, t)
        assert ext[:, 0].min() - 1e-12 <= x <= ext[:, 0].max() + 1e-12
        assert ext[:, 1].min() - 1e-12 <= y <= ext[:, 1].max() + 1e-12


# ------------------------------------------------------------------ actuation

# The world's compiled twin (laws.guide applies the lag after the turn-rate limit).
_compiled_lag = klaws.lag_step


def test_the_turn_rate_lag_integrates_its_ode_exactly():
    """tau w' = u - w under a command held over each step, against scipy's integrator:
    the rate at every step's end and the heading (the integral of w)."""
    tau, dt = 0.03, 0.004
    rng = np.random.default_rng(1)
    commands = rng.uniform(-2.0, 2.0, 40)
    w, heading = 0.4, 0.0
    for k, u in enumerate(commands):
        sol = solve_ivp(lambda t, y, u=u: [(u - y[0]) / tau, y[0]], (0.0, dt), [w, heading],
                        rtol=1e-12, atol=1e-14)
        w_next, mean = lag_step(w, u, dt, tau)
        assert w_next == pytest.approx(sol.y[0, -1], abs=1e-10), k
        assert heading + mean * dt == pytest.approx(sol.y[1, -1], abs=1e-10), k
        assert _compiled_lag(w, u, dt, tau) == (w_next, mean)  # the same bits
        w, heading = w_next, heading + mean * dt


def test_a_step_command_reaches_63_percent_after_one_time_constant():
    tau, dt = 0.05, 0.001
    w = 0.0
    for _ in range(50):
        w, _ = lag_step(w, 1.0, dt, tau)
    assert w == pytest.approx(1.0 - math.exp(-1.0), abs=1e-12)


def test_no_lag_is_the_ideal_actuator_exactly():
    for u in (0.3, -1e-300, 123.456):
        assert lag_step(7.0, u, 0.001, 0.0) == (u, u)


def test_speed_noise_is_off_at_zero_clipped_at_standstill_and_scaled_by_the_speed():
    assert noisy_speed(28.0, 0.0, 5.0) == 28.0
    assert noisy_speed(28.0, 0.5, -3.0) == 0.0  # 1 + 0.5 * -3 < 0: no reversing
    z = np.random.default_rng(2).standard_normal(200_000)
    v = np.array([noisy_speed(30.0, 0.1, float(x)) for x in z[:20_000]])
    assert v.mean() == pytest.approx(30.0, abs=0.1) and v.std() == pytest.approx(3.0, rel=0.03)
    # elementwise, as the world applies it to its noisy agents at once
    both = noisy_speed(np.array([28.0, 30.0, 12.0]), np.array([0.5, 0.1, 0.0]),
                       np.array([-3.0, 1.5, 9.0]))
    assert both.tolist() == [0.0, 30.0 * (1.0 + 0.1 * 1.5), 12.0]


def test_a_spawned_generator_leaves_the_scenarios_stream_unchanged():
    """Why speed noise draws from ``rng.spawn(1)[0]``: the sensor noise drawn from the
    scenario's generator is the same whether or not the actuator draws too."""
    plain = np.random.default_rng(11)
    expected = plain.normal(size=8)
    shared = np.random.default_rng(11)
    child = shared.spawn(1)[0]
    child.standard_normal(1000)
    assert np.array_equal(shared.normal(size=8), expected)
