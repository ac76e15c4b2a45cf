"""Delayed measurements: ``sensor.delay``, ``sensor.communication_delay`` (issue 15) and
``sensor.delay_start``.

With ``sensor.delay`` = d (s), every measurement a law uses is the one taken d ago: a
follower's reading of its out-neighbour (which agent it is, range, bearing, subtended
angle, heading and speed) and a leader's range and bearing to the target. The agent's
own state (position, heading, speed) is current: only what it measures is late. The
out-neighbour's turn rate gamma_j', which the follower law needs and which the paper has
it receive from j, is delayed by ``sensor.communication_delay`` (default: the same d);
it applies to ``neighbour_rate: body`` (an ``estimate`` is computed from the delayed
headings, so it is as late as they are).

Precisely, for a law's inputs X(t) as the undelayed simulator computes them
(sample-and-hold included), the delayed inputs are X(t - d) for t >= d. Before the first
delayed reading arrives (t < d) the paper says nothing; ``sensor.delay_start`` chooses:
``hold`` (the default, the behaviour before the setting existed): the agent has none and
holds its turn rate, as an agent that senses nothing does (0 at the start: it flies
straight); ``first_reading``: the inputs are X(max(t - d, 0)), the readings taken at t = 0
(the rate's, with a communication delay c, those of max(t - c, 0)), so the first command is
the undelayed law's. An agent entering later has no reading from before it entered, so it
holds until its first is d old in either mode. Both delays must be whole numbers of steps,
so t - d is a step and the identity is exact.

The world keeps each follower's readings in a ring buffer with one slot per sensing
sample (:func:`ring_slots`), so memory is bounded by delay / period, not by the run's
length; a leader measures the target every step, so its ring has delay / dt + 1 slots.
:data:`MAX_DELAY_SLOTS` bounds the total.
"""

from __future__ import annotations

import math
from typing import Any

from ..validation import Issue

__all__ = ["MAX_DELAY_SLOTS", "delay_issues", "delay_steps", "period_steps", "ring_slots"]

#: Largest number of ring slots over all agents (ring_slots x agents). A choice: each
#: slot holds a reading (about eight floats), so this is at most ~640 MB.
MAX_DELAY_SLOTS = 10_000_000


def delay_steps(delay: float, dt: float) -> int:
    """A delay (s, a whole number of steps: validated) in steps."""
    return round(delay / dt)


def period_steps(period: float, dt: float) -> int:
    """The fewest steps between two regular sensing samples (``sensor.period``; 1 when
    sensing every step): a sample is due at the first step at or after ``period`` since
    the last."""
    return max(1, math.ceil(period / dt - 1e-9))


def ring_slots(delay: int, period: int, sample_events: int) -> int:
    """Slots a per-observer ring needs to hold the reading taken at or before ``delay``
    steps ago and every later one: one per step at most, else the regular samples within
    the delay (every ``period`` steps), the one before them, and one per event instant
    (each event triggers a sample of its own)."""
    return min(delay + 1, delay // period + 2 + sample_events)


def delay_issues(sensor: Any, dt: float | None, duration: float | None, n_leaders: int,
                 n_followers: int, n_event_times: int, tolerance: float) -> list[Issue]:
    """What the delays must mean: whole numbers of steps (within ``tolerance`` of one,
    as ``duration``), shorter than the run (else no reading ever arrives), a
    communication delay only where the rate is communicated, and rings that fit in
    :data:`MAX_DELAY_SLOTS` (a follower's holds one reading per sensing sample; a
    leader measures the target every step, so its ring holds one per step)."""
    issues: list[Issue] = []
    delays = {"delay": sensor.delay, "communication_delay": sensor.communication_delay}
    if sensor.communication_delay is not None and sensor.neighbour_rate == "estimate":
        issues.append(Issue("sensor.communication_delay", "applies to neighbour_rate: body"
                            " only: an estimated turn rate is computed from the sensed"
                            " headings, so it has sensor.delay"))
    if dt is None:
        return issues
    slots = steps_held = 0
    for key, value in delays.items():
        if value is None or value == 0.0:
            continue
        steps = value / dt
        n = round(steps)
        if n == 0 and abs(steps) <= tolerance:  # it would silently be no delay at all
            issues.append(Issue(f"sensor.{key}", f"{value:g} s is a vanishing fraction of a"
                                f" step of dt = {dt:g} s: it would be no delay at all; use"
                                f" 0, or a multiple of dt such as {dt:g}"))
            continue
        if abs(steps - n) > tolerance * max(n, 1):
            lo, hi = math.floor(steps) * dt, math.ceil(steps) * dt
            issues.append(Issue(f"sensor.{key}", f"{value:g} s is not a whole number of"
                                f" steps of dt = {dt:g} s: the delayed reading would fall"
                                f" between steps; use a multiple of dt such as {lo:g} or"
                                f" {hi:g}"))
            continue
        if duration is not None and value >= duration:
            issues.append(Issue(f"sensor.{key}", f"{value:g} s is not shorter than the run"
                                f" ({duration:g} s): no delayed reading would arrive"))
            continue
        slots = max(slots, ring_slots(n, period_steps(sensor.period, dt), n_event_times))
        if key == "delay":
            steps_held = n + 1
    total = slots * n_followers + steps_held * n_leaders
    if total > MAX_DELAY_SLOTS:
        issues.append(Issue("sensor.delay", f"the delays need {total:,} buffered readings"
                            f" ({slots:,} per follower, {steps_held:,} per leader), more"
                            f" than the {MAX_DELAY_SLOTS:,} accepted; use a shorter delay"
                            " (or, for followers, a longer sensor.period)"))
    return issues
