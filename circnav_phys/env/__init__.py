"""Reinforcement-learning environments over the public API (``pip install
'circnav-phys[rl]'``: PettingZoo and Gymnasium).

- :func:`parallel_env` (:mod:`.parallel`): a scenario as a PettingZoo parallel
  environment, every agent (or the ones named) driven by a policy;
- :func:`gym_env` (:mod:`.single`): one agent as a Gymnasium environment, the others on
  their laws;
- :mod:`.features`: the observation vector's layout and the default reward (no RL
  library needed).

This package sits above the API (it imports :class:`circnav_phys.World` and the API's
scenario loading); nothing in circnav_phys imports it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .features import (
    CONTACT_PENALTY,
    OWN,
    SIGHTING,
    StepReport,
    default_reward,
    encode,
    objective_radius,
    observation_size,
    paper_desired_radius,
)

if TYPE_CHECKING:
    from .parallel import CircnavParallelEnv, agent_name, parallel_env
    from .single import CircnavGymEnv, gym_env

__all__ = ["CONTACT_PENALTY", "OWN", "SIGHTING", "CircnavGymEnv", "CircnavParallelEnv",
           "StepReport", "agent_name", "default_reward", "encode", "gym_env",
           "objective_radius", "observation_size", "paper_desired_radius", "parallel_env"]

_RL = {"CircnavParallelEnv": "parallel", "agent_name": "parallel", "parallel_env": "parallel",
       "CircnavGymEnv": "single", "gym_env": "single"}


def __getattr__(name: str) -> Any:
    """The environments, imported on first use: they need the ``rl`` extra."""
    if name in _RL:
        import importlib

        try:
            module = importlib.import_module(f".{_RL[name]}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name in ("pettingzoo", "gymnasium"):
                raise ModuleNotFoundError(
                    f"circnav_phys.env.{name} needs {exc.name}: pip install"
                    " 'circnav-phys[rl]'", name=exc.name) from None
            raise
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
