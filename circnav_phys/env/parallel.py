"""A scenario as a PettingZoo parallel environment (:func:`parallel_env`).

One ``step(actions)`` is one step of ``dt`` of a :class:`circnav_phys.World`: each
action is the agent's turn rate (rad/s), given through ``World.step(commands=...)`` in
place of its law, so the turn-rate limit, the safety filter, the lag, the monitors and
the contact log treat it as a law's command. Agents without an action this step (or
not controlled) run their own law.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..api import ScenarioLike, as_scenario
from ..stepping import World
from .features import (
    CONTACT_PENALTY,
    StepReport,
    default_reward,
    encode,
    objective_radius,
    observation_size,
)

__all__ = ["CircnavParallelEnv", "agent_name", "parallel_env"]

Reward = Callable[[StepReport], float]


def agent_name(agent_id: int) -> str:
    """The PettingZoo name of World agent ``agent_id``: ``agent_<id>``."""
    return f"agent_{agent_id}"


def parallel_env(scenario: ScenarioLike, reward: Reward | None = None, *,
                 agents: Iterable[int] | None = None, k: int = 4,
                 w_max: float | None = None, contact_penalty: float = CONTACT_PENALTY,
                 terminate_on_contact: bool = False,
                 render_mode: str | None = None) -> CircnavParallelEnv:
    """``scenario`` as a PettingZoo ``ParallelEnv``.

    ``agents``: the World ids a policy drives (default: every agent, entering ones
    included; the others run their laws). Action: a ``Box(-w_max, w_max, (1,))`` turn
    rate (rad/s); ``w_max`` defaults to each agent's ``max_turn_rate`` (an agent without
    one needs ``w_max``). Observation: ``Box`` of float32 laid out as
    :mod:`circnav_phys.env.features` says, ``k`` nearest sightings. ``reward(step)``
    gets a :class:`~circnav_phys.env.features.StepReport` per agent; default
    :func:`~circnav_phys.env.features.default_reward` with ``contact_penalty``.
    ``terminate_on_contact``: the episode ends (every agent terminated) at the step in
    which the first contact begins. Truncation: at the scenario's duration. A run that
    ends early (diverged, a law's error) terminates every agent, ``infos[a]["status"]``
    says why. ``render_mode="rgb_array"``: :meth:`render` draws the trajectories so far
    (the ``trajectories`` figure) as an (H, W, 3) uint8 array.
    """
    return CircnavParallelEnv(scenario, reward, agents=agents, k=k, w_max=w_max,
                              contact_penalty=contact_penalty,
                              terminate_on_contact=terminate_on_contact,
                              render_mode=render_mode)


class CircnavParallelEnv(ParallelEnv):  # type: ignore[misc]
    """See :func:`parallel_env`."""

    # render_fps: a playback rate for the frames render() returns (a choice; nothing is paced)
    metadata = {"render_modes": ["rgb_array"], "name": "circnav_v0", "is_parallelizable": True,
                "render_fps": 10}

    def __init__(self, scenario: ScenarioLike, reward: Reward | None = None, *,
                 agents: Iterable[int] | None = None, k: int = 4,
                 w_max: float | None = None, contact_penalty: float = CONTACT_PENALTY,
                 terminate_on_contact: bool = False,
                 render_mode: str | None = None) -> None:
        self._scenario = as_scenario(scenario, "parallel_env")
        everyone = [a.id for a in self._scenario.all_agents]
        ids = everyone if agents is None else [int(a) for a in agents]
        unknown = sorted(set(ids) - set(everyone))
        if unknown or not ids:
            raise ValueError(f"no agent with id {unknown[0]} in the scenario (ids: "
                             f"{', '.join(map(str, everyone))})" if unknown else
                             "agents: give at least one agent id")
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ValueError(f"k (sighting slots) must be a whole number >= 0, got {k!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._k = k
        self._reward = reward if reward is not None else functools.partial(
            default_reward, contact_penalty=contact_penalty)
        self._terminate_on_contact = terminate_on_contact
        self._ids = {agent_name(i): i for i in ids}
        self.possible_agents = list(self._ids)
        self._world = World(self._scenario, sense_all=True)
        limits = self._limits(ids, w_max)
        size = observation_size(k)
        self._obs_space = {n: spaces.Box(-np.inf, np.inf, (size,), np.float32)
                           for n in self.possible_agents}
        self._act_space = {n: spaces.Box(-limits[i], limits[i], (1,), np.float32)
                           for n, i in self._ids.items()}
        self.agents: list[str] = []
        self._rng = np.random.default_rng(self._scenario.seed)
        self._seeded = False

    # -------------------------------------------------------------- spaces

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space[agent]

    @property
    def world(self) -> World:
        """The World of the current episode (read it between steps)."""
        return self._world

    # -------------------------------------------------------------- the episode

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, npt.NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """A new episode: the scenario at t = 0. ``seed`` sets the scenario's noise seed
        (the same seed, the same episode, step for step); without one, the first
        episode uses the scenario's seed and later ones a seed drawn from the generator
        of the last ``seed`` given."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            run_seed = int(seed)
            self._seeded = True
        elif self._seeded:
            run_seed = int(self._rng.integers(2**31))
        else:
            run_seed = self._scenario.seed
            self._seeded = True
        scenario = (self._scenario if run_seed == self._scenario.seed
                    else self._scenario.with_(seed=run_seed))
        self._world = World(scenario, sense_all=True)
        w = self._world
        self._col = {int(i): c for c, i in enumerate(w.ids)}
        self._left: set[int] = set()
        self._contacts_seen = 0
        self._agent_contacts: dict[int, int] = {}
        self.agents = [n for n, i in self._ids.items() if self._present(i)]
        obs = {n: encode(w.observe(self._ids[n]), self._k) for n in self.agents}
        return obs, {n: {"t": w.t} for n in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[
            dict[str, npt.NDArray[np.float32]], dict[str, float], dict[str, bool],
            dict[str, bool], dict[str, dict[str, Any]]]:
        """Each live agent's action (its turn rate) for one step; an agent without one
        runs its law. An action for an agent not live now, or not a finite number, is a
        ValueError and nothing is stepped."""
        w = self._world
        if w.done or not self.agents:
            raise RuntimeError("the episode has ended; reset() starts another")
        commands = {}
        for name, action in actions.items():
            if name not in self.agents:
                raise ValueError(f"no live agent {name!r} (live: {', '.join(self.agents)})")
            value = np.asarray(action, dtype=np.float64).reshape(-1)
            if value.size != 1:
                raise ValueError(f"action of {name} must be one turn rate, got shape"
                                 f" {np.shape(action)}")
            commands[self._ids[name]] = float(value[0])
        before = list(self.agents)
        w.step(commands=commands)
        new = self._new_contacts()
        radii = objective_radius(w)
        tx, ty = w.target
        pos = w.positions
        col = self._col
        ended_early = w.done and w.status != "completed"
        contact_end = self._terminate_on_contact and w.contact_count > 0
        obs: dict[str, npt.NDArray[np.float32]] = {}
        rewards: dict[str, float] = {}
        terms: dict[str, bool] = {}
        truncs: dict[str, bool] = {}
        infos: dict[str, dict[str, Any]] = {}
        for name in before:
            aid = self._ids[name]
            here = self._present(aid)
            o = w.observe(aid) if here else None
            c = col[aid]
            err = (math.hypot(pos[c, 0] - tx, pos[c, 1] - ty) - radii.get(aid, math.nan)
                   if here else math.nan)
            report = StepReport(aid, w, o, err, new.get(aid, 0))
            obs[name] = (encode(o, self._k) if o is not None
                         else np.zeros(self._obs_space[name].shape, dtype=np.float32))
            rewards[name] = float(self._reward(report))
            terms[name] = (not here) or ended_early or contact_end
            truncs[name] = w.done and w.status == "completed" and not terms[name]
            infos[name] = {"t": w.t, "radius_error": err, "contacts": report.contacts,
                           "status": w.status}
        finished = {n for n in before if terms[n] or truncs[n]}
        self._left |= {self._ids[n] for n in finished}
        self.agents = [n for n in before if n not in finished]
        if not (w.done or contact_end):  # agents that entered with this step join now
            for name, aid in self._ids.items():
                if name not in before and aid not in self._left and self._present(aid):
                    self.agents.append(name)
                    obs[name] = encode(w.observe(aid), self._k)
                    rewards[name], terms[name], truncs[name] = 0.0, False, False
                    infos[name] = {"t": w.t, "radius_error": math.nan, "contacts": 0,
                                   "status": w.status}
        return obs, rewards, terms, truncs, infos

    def render(self) -> npt.NDArray[np.uint8] | None:
        """The trajectories so far (``render_mode="rgb_array"``), (H, W, 3) uint8."""
        if self.render_mode is None:
            return None
        import matplotlib.pyplot as plt

        fig = self._world.result().plot("trajectories")
        try:
            fig.canvas.draw()
            rgba = fig.canvas.buffer_rgba()  # type: ignore[attr-defined]  # Agg's canvas
            return np.asarray(rgba)[..., :3].copy()
        finally:
            plt.close(fig)

    def close(self) -> None:
        pass

    # -------------------------------------------------------------- private

    def _present(self, aid: int) -> bool:
        return bool(self._world.present[self._col[aid]])

    def _limits(self, ids: list[int], w_max: float | None) -> dict[int, float]:
        if w_max is not None:
            if isinstance(w_max, bool) or not (math.isfinite(w_max) and w_max > 0):
                raise ValueError(f"w_max must be a finite turn rate > 0 (rad/s), got {w_max!r}")
            return dict.fromkeys(ids, float(w_max))
        s = self._scenario
        limits = {a.id: a.max_turn_rate or getattr(s.max_turn_rate, a.role)
                  for a in s.all_agents if a.id in ids}
        without = [i for i in ids if not limits[i]]
        if without:
            raise ValueError(f"agent {without[0]} has no max_turn_rate: give w_max (rad/s),"
                             " the bound of the action space")
        return {i: float(v) for i, v in limits.items()}

    def _new_contacts(self) -> dict[int, int]:
        """Contact episodes per agent id that began with the last step."""
        w = self._world
        if w.contact_count == self._contacts_seen:
            return {}
        self._contacts_seen = w.contact_count
        frame = w.contacts
        counts: dict[int, int] = {}
        for a, b, kind in zip(frame["a"], frame["b"], frame["kind"], strict=True):
            for aid in ((a, b) if kind == "agent" else (a,)):
                counts[int(aid)] = counts.get(int(aid), 0) + 1
        new = {aid: n - self._agent_contacts.get(aid, 0) for aid, n in counts.items()}
        self._agent_contacts = counts
        return {aid: n for aid, n in new.items() if n > 0}
