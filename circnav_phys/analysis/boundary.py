"""Which model of the simulated step a follower pair's judgement may use (issue 21).

The judgement's pair evidence compares V with the boundary of the Euler step's fixed
points (:mod:`.step_equilibrium`). That model assumes per-step exact sensing, a fixed
target, the published law's commands applied as computed and an out-neighbour turning
steadily. :func:`boundary_model` names where it is only an approximation,
:func:`boundary_not_used` where it does not describe the step at all (the boundary is
then not used); a sensing delay has its own model (:mod:`.delayed_equilibrium`).
docs/convergence.md has the table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ..scenario.actuation import actuation_of
from ..scenario.target import is_moving

if TYPE_CHECKING:
    from ..scenario.model import Agent, Scenario
    from ..sim.records import AgentObjective

__all__ = ["boundary_model", "boundary_not_used"]


#: Laws whose agents turn as the step's boundary model assumes of an out-neighbour: the
#: paper's (to its formation) and constant_turn (steadily). Any other law is a user's,
#: except a leader whose objective states its turn rate (:func:`_states_its_rate`).
_MODELLED_LAWS = ("paper", "constant_turn")


def boundary_not_used(s: Scenario, outside: Sequence[str] = (),
                      objectives: Mapping[int, AgentObjective] | None = None,
                      safety: Mapping[str, Any] | None = None) -> list[str]:
    """Why the Euler step's fixed points do not describe the simulated step, so that its
    boundary is not used (issue 21; a sensing delay has its own model instead).
    ``outside``: what changed the run from outside its scenario (turn rates commanded by
    ``World.step(commands=...)``), already in words. ``objectives``: each agent's
    (``RunResult.objectives``); a leader under another law whose objective states its
    turn rate is modelled as turning steadily at it (:func:`_states_its_rate`).
    ``safety``: the run's filter record (``RunResult.safety``); a filter that changed no
    command in the whole run (``active_steps`` 0) left the law's own run, bit for bit,
    and its boundary applies (without a record a filter is taken to have changed some)."""
    why = list(outside)
    if s.sensor.communication_delay and not s.sensor.delay:
        why.append("sensor.communication_delay (the out-neighbour's turn rate is late, so"
                   " V' = -kappa Q does not hold)")
    if (any(s.safety_for(a).filter != "none" for a in s.all_agents)
            and (safety or {}).get("active_steps", 1) != 0):
        why.append("a safety filter changes the law's commands")
    if is_moving(s.target):
        why.append("a moving target (the formation does not rotate rigidly)")
    stated = objectives or {}
    users = sorted({a.law for a in s.all_agents if a.law not in _MODELLED_LAWS
                    and not _states_its_rate(a, stated.get(a.id))})
    if users:
        why.append(f"law {', '.join(map(repr, users))} (an out-neighbour need not turn"
                   " steadily)")
    return why


def _states_its_rate(a: Agent, objective: AgentObjective | None) -> bool:
    """A leader whose law's objective states the turn rate it holds, in its direction (a
    circle of radius R at speed v: v / R): the judgement holds it to that rate, so its
    followers track it as they track a paper leader's, and the step's model applies. A
    follower under another law, or a leader whose objective states no turn rate
    (nothing says what rate the formation turns at), is not modelled."""
    if a.role != "leader" or objective is None or not objective.turn_rate:
        return False
    return (objective.turn_rate > 0) == (a.direction == "ccw")


def boundary_model(s: Scenario) -> str:
    """``exact`` where the Euler step's boundary describes the step, else
    ``approximate: <why>`` (still used, and said so)."""
    why = []
    if any(actuation_of(s.actuation, a)[0] > 0 for a in s.all_agents):
        why.append("turn-rate lag (the fixed points are the same, V' = -kappa Q is not)")
    if any(actuation_of(s.actuation, a)[1] > 0 for a in s.all_agents):
        why.append("speed noise (the step's speeds vary about the fixed points')")
    if s.sensor.period > 0:
        why.append("sensor.period > 0 (sample and hold)")
    if s.sensor.model == "raycast" and (s.sensor.bearing_noise or s.sensor.alpha_noise):
        why.append("sensor noise")
    if s.sensor.neighbour_rate != "body":
        why.append("neighbour_rate estimate")
    if s.obstacles:
        why.append("obstacles (one that hides part of a neighbour's disk from the sensor, or"
                   " touches an agent, changes the step; not modelled)")
    return "exact" if not why else "approximate: " + ", ".join(why)
