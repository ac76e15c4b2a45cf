"""Imperfect actuation: a lagging turn rate and a noisy speed (issue 15). Both are off
by default, and off they change nothing.

``actuation: {turn_lag, speed_noise}`` sets them for every agent; an agent's own
``turn_lag`` / ``speed_noise`` overrides (null takes the top-level value).

*Turn-rate lag* (``turn_lag`` = tau, s): the body's turn rate w follows the law's
command u as a first-order system, ``tau w' = u - w``. It starts where the agent is
(issue 21): ``turn_lag_start: first_command`` (the default) has w equal to the agent's
first command when it appears, an agent already in flight; ``rest`` starts it from w = 0
(the behaviour before issue 21), which puts every heading about tau u(0) behind the
command over the first steps (docs/beyond.md).
Over a step the command is held, so the lag is integrated exactly (:func:`lag_step`):
``w(t_k + h) = u + (w_k - u) exp(-h / tau)``, and the heading advances by the exact
integral, ``u dt + (w_k - u) tau (1 - exp(-dt / tau))``. tau = 0 is the paper's ideal
actuator (w = u, computed as now, not as the limit).

*Speed noise* (``speed_noise`` = sd, a fraction of the agent's speed): over each step the
body moves at ``v (1 + sd z)``, z a fresh standard normal per agent per step, clipped at
0 (a disk never reverses) (:func:`noisy_speed`, which the world applies). The laws keep
using the nominal speed v (an agent does not know its own error). The draws come from a
generator spawned from the scenario's one generator (``numpy.random.Generator.spawn``),
which leaves the parent's stream (sensor noise) exactly as it was; nothing is drawn when
every sd is 0.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from ..validation import StrictModel

__all__ = ["MAX_SPEED_NOISE", "Actuation", "LAG_STARTS", "SpeedNoise", "TurnLag",
           "actuation_of", "lag_step", "noisy_speed", "start_rate"]

#: Where a lagging turn rate starts when its agent appears (issue 21).
LAG_STARTS = ("first_command", "rest")

#: Largest speed_noise sd (fraction of the speed). A choice: at 1 a draw below -1 (one
#: step in six) is clipped to standstill, so the noise is no longer Gaussian; beyond it
#: the setting says little.
MAX_SPEED_NOISE = 1.0

#: s, >= 0: the first-order time constant of the turn rate (0: ideal).
TurnLag = Annotated[float, Field(ge=0)]
#: Standard deviation of the speed, as a fraction of the speed, in [0, MAX_SPEED_NOISE].
SpeedNoise = Annotated[float, Field(ge=0, le=MAX_SPEED_NOISE)]


class Actuation(StrictModel):
    """Imperfect actuation of every agent (an agent's own keys override it)."""

    #: s: time constant tau of the first-order turn-rate lag; 0 is the ideal actuator.
    turn_lag: TurnLag = 0.0
    #: standard deviation of the applied speed, as a fraction of the speed; 0 is none.
    speed_noise: SpeedNoise = 0.0
    #: issue 21: where a lagging turn rate starts when its agent appears:
    #: ``first_command`` (the agent is already in flight, turning as first commanded) or
    #: ``rest`` (w = 0, the behaviour before issue 21). Not an ``added`` field on purpose:
    #: a scenario that sets ``actuation`` now means something else than before, so its
    #: digest changes with it (one without ``actuation`` keeps its digest).
    turn_lag_start: Literal["first_command", "rest"] = "first_command"


def actuation_of(top: Actuation, agent: Any) -> tuple[float, float]:
    """The agent's (turn_lag s, speed_noise): its own values, else the scenario's."""
    lag = agent.turn_lag if agent.turn_lag is not None else top.turn_lag
    noise = agent.speed_noise if agent.speed_noise is not None else top.speed_noise
    return float(lag), float(noise)


def start_rate(top: Actuation) -> float:
    """The body's turn rate (rad/s) an agent appears with: NaN for ``first_command``
    (:func:`lag_step` starts it at the first command it is given), 0 for ``rest``."""
    return math.nan if top.turn_lag_start == "first_command" else 0.0


def lag_step(w: float, u: float, dt: float, tau: float) -> tuple[float, float]:
    """One step of the first-order turn-rate lag with the command ``u`` held over it.

    ``w`` is the body's turn rate (rad/s) at the step's start (NaN: not started yet, it
    starts at this command, :func:`start_rate`); returns the rate at its end and the mean
    rate over the step (the heading advances by ``mean * dt``). Exact for a held command;
    tau = 0 returns ``(u, u)``. Scalar maths, no calls but
    ``math``: numba compiles it as it is.
    """
    if tau <= 0.0 or math.isnan(w):
        return u, u
    x = dt / tau
    decay = math.exp(-x)
    gain = -math.expm1(-x)  # 1 - exp(-x), exact for small steps
    mean = gain / x if x > 0.0 else 1.0  # dt/tau below float range: the rate holds
    return u + (w - u) * decay, u + (w - u) * mean


def noisy_speed(v: Any, sd: Any, z: Any) -> Any:
    """The speed (m/s) applied over a step: ``v (1 + sd z)`` for the standard normal draw
    ``z``, clipped at 0; ``v`` itself where sd = 0. Elementwise on arrays: the world
    applies it to all its noisy agents at once (a float for floats)."""
    applied = np.where(np.asarray(sd) > 0.0, np.maximum(v * (1.0 + sd * z), 0.0), v)
    return applied if applied.ndim else float(applied)
