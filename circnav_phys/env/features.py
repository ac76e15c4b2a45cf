"""What a learning agent sees and earns: the fixed-size observation vector and the
default reward (no RL library needed here; :mod:`circnav_phys.env.parallel` uses them).

The observation of an agent is :meth:`circnav_phys.World.observe` packed into a float32
vector of ``observation_size(k)`` entries; angles are relative to the agent's own
heading, wrapped to (-pi, pi]; a slot with nothing in it is all zeros (its first entry,
``seen``, is 0), and a value not known yet (a neighbour's turn rate before the first
step) is 0 as well:

===========  ======================================================================
entries      meaning
===========  ======================================================================
0-5          own state: x, y (m, world frame), cos gamma, sin gamma, speed v (m/s),
             last commanded turn rate (rad/s)
6-8          the target, as a leader's law measures it: seen (1/0), range (m),
             bearing (rad, relative); followers: zeros (in the paper only leaders
             know where the target is)
9-14         the out-neighbour's reading the follower law uses: seen, range r_ij (m),
             bearing lambda_ij (rad, relative), its heading (rad, relative), its
             speed (m/s), its turn rate (rad/s); leaders: zeros
15 + 5 m     sighting m of the k nearest (by range) the sensor reported at the current
             sample: seen, range (m), bearing (rad, relative), subtended angle alpha
             (rad), occluded (1/0)
===========  ======================================================================
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..sim.views import Observation
from ..stepping import World

__all__ = ["CONTACT_PENALTY", "OWN", "SIGHTING", "StepReport", "default_reward", "encode",
           "objective_radius", "observation_size", "paper_desired_radius"]

#: Names of the fixed entries (0-14) and of each sighting's five, in order.
OWN = ("x", "y", "cos_gamma", "sin_gamma", "speed", "last_u",
       "target_seen", "target_range", "target_bearing",
       "neighbour_seen", "neighbour_range", "neighbour_bearing", "neighbour_heading",
       "neighbour_speed", "neighbour_turn_rate")
SIGHTING = ("seen", "range", "bearing", "alpha", "occluded")

#: The default reward's penalty per contact episode that begins (in metres of radius
#: error: one contact costs as much as 10 m off the circle for one step). A choice: large
#: against the radius errors of a run near its circles (well under 1 m), small enough
#: that a policy still learns the radius term.
CONTACT_PENALTY = 10.0


def observation_size(k: int) -> int:
    """Length of the observation vector with ``k`` sighting slots."""
    return len(OWN) + len(SIGHTING) * k


def _rel(angle: float, heading: float) -> float:
    wrapped = math.fmod(angle - heading + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def encode(o: Observation, k: int) -> npt.NDArray[np.float32]:
    """``o`` as the vector laid out in the module docstring (``k`` sighting slots)."""
    me = o.me
    g = me.gamma
    out = np.zeros(observation_size(k), dtype=np.float64)
    out[:6] = (me.x, me.y, math.cos(g), math.sin(g), me.speed, me.last_u)
    if o.target is not None:
        out[6:9] = (1.0, o.target.range, _rel(o.target.bearing, g))
    n = o.neighbour
    if n is not None:
        out[9:15] = (1.0, n.range, _rel(n.bearing, g), _rel(n.heading, g), n.speed,
                     n.turn_rate)
    nearest = sorted(o.sightings, key=lambda s: (s.range, s.id))[:k]
    for m, s in enumerate(nearest):
        at = len(OWN) + len(SIGHTING) * m
        out[at:at + 5] = (1.0, s.range, _rel(s.bearing, g), s.alpha, float(s.occluded))
    out[~np.isfinite(out)] = 0.0  # not known yet (documented), never NaN to a learner
    return out.astype(np.float32)


def objective_radius(world: World) -> Mapping[int, float]:
    """The desired radius (m) per agent id the default reward measures the error about:
    each agent's objective's (``World.desired_radii``, as the convergence judgement and
    summary.json hold it: docs/convergence.md). NaN for an agent with no objective (its
    law states none and the scenario gives no ``desired_radius``): its reward is the
    contact penalty alone, as its run is judged on safety only."""
    return world.desired_radii()


def paper_desired_radius(world: World) -> Mapping[int, float]:
    """The paper's formation radius (m) per agent id, whatever the agents' objectives
    (``World.formation_radii``: leaders' R_l, followers' v_i / |omega| of their path's
    leader; NaN without one). The default reward used it before issue 21; it now uses
    :func:`objective_radius`."""
    return world.formation_radii()


class StepReport(NamedTuple):
    """What a reward function is given for one agent after one step."""

    agent: int
    """The agent's id in the World."""
    world: World
    """The World after the step (read it; do not step it)."""
    observation: Observation | None
    """What the agent senses now (None: it left the run with this step)."""
    radius_error: float
    """|P - T| - desired radius (m) now; NaN without a desired radius or when absent."""
    contacts: int
    """Contact episodes of this agent (with agents or obstacles) that began this step."""


def default_reward(step: StepReport, contact_penalty: float = CONTACT_PENALTY) -> float:
    """-|radius error| (m, about the agent's objective's radius: :func:`objective_radius`;
    0 where it has none) minus ``contact_penalty`` per contact episode that began this
    step."""
    err = step.radius_error
    return -(abs(err) if math.isfinite(err) else 0.0) - contact_penalty * step.contacts
