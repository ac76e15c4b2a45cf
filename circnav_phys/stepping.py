"""Stepping a run yourself: :class:`World`, for interactive use and interventions.

``World(scenario)`` is the state at t = 0; :meth:`World.step` advances it by whole
steps of ``dt`` through exactly the loop :func:`circnav_phys.run` uses, so stepping to
the end gives the same result as running. Between steps the state can be read
(snapshots: read-only arrays that do not change as the world goes on) and changed
through methods that validate what they are given: a gain, an agent's turn-rate limit,
the removal of an agent. Every change is logged with its time and reported with the
result (``Result.interventions``, ``summary.json``'s ``interventions``).

A controller outside the simulator (MPC, a learned policy, hardware in the loop) reads
what an agent senses with :meth:`World.observe` and drives agents with
``step(commands={id: turn rate})``: the commands replace those agents' laws for the
step and go through the turn-rate limit, the safety filter and the lag as a law's
command does; the result counts the commanded steps (``Result.commanded``,
``summary.json``'s ``external_commands``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .api import ScenarioLike, _checks, as_scenario
from .laws.registry import Neighbour
from .results.result import Intervention, Result
from .scenario.model import Scenario
from .sim.records import RunResult
from .sim.topology import Graph
from .sim.views import Observation
from .sim.world import World as _World
from .sim.world import _Stop

if TYPE_CHECKING:
    import pandas as pd
    from pydantic import BaseModel

__all__ = ["World"]


def _snapshot(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    out = a.copy()
    out.flags.writeable = False
    return out


class World:
    """A run of ``scenario`` that you advance with :meth:`step`.

    Columns of the arrays are the agents in :attr:`ids` order (the scenario's agents,
    then the entering ones), NaN where an agent is absent, as in :class:`Result`.
    """

    def __init__(self, scenario: ScenarioLike, *, sense_all: bool = False) -> None:
        """``sense_all``: the ray-cast sensor reports every disk in view (what
        :meth:`observe` lists) even where the laws need only the out-neighbour's reading
        (a scenario without noise and safety filter senses only the disks that can be
        the out-neighbour): the same readings and trajectories, more work per sample."""
        self._scenario = as_scenario(scenario, "World")
        self._sense_all = bool(sense_all)
        self.reset()

    def reset(self) -> None:
        """Back to t = 0 (the scenario's state; interventions are forgotten)."""
        self._world = _World(self._scenario)
        if self._sense_all:
            self._world.sense_everything()
        self._log: list[Intervention] = []
        self._commanded_n = [0] * len(self._world.ids)  # steps commanded, per column
        self._commanded_steps = 0
        self._wall = 0.0
        self._status = "running"
        self._reason = ""
        self._closed = False  # the final frame is recorded
        self._report: dict[str, Any] | None = None
        try:
            self._world.start()
        except _Stop as stop:
            self._end(stop.status, stop.reason)

    # -------------------------------------------------------------- stepping

    def step(self, steps: int = 1, commands: Mapping[int, float] | None = None) -> None:
        """Advance ``steps`` steps of ``dt`` (fewer if the run ends first: see
        :attr:`done`). Ctrl-C (a notebook's interrupt) ends the run ``aborted``.

        ``commands`` maps agent ids to turn rates (rad/s) that replace those agents'
        laws on each of these steps; every command goes through the agent's turn-rate
        limit, its safety filter and its turn-rate lag as its law's would, and the
        monitors and the contact log see the run as always. An unknown or absent agent
        or a command that is not a finite number raises ValueError (TypeError: not a
        number) before anything is stepped; an agent that leaves during the steps
        stops them there (ValueError; the steps taken are kept)."""
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
            raise ValueError(f"steps must be a whole number >= 1, got {steps!r}")
        self._alive("step")
        w = self._world
        cols = self._columns(commands)
        began = time.perf_counter()
        try:
            for _ in range(min(int(steps), self.n_steps - w.k)):
                if cols:
                    self._still_present(cols)
                    w.step(cols)
                    self._count(cols)
                else:
                    w.step()
        except _Stop as stop:
            self._end(stop.status, stop.reason)
        except KeyboardInterrupt:
            self._end("aborted", f"interrupted at t = {w.t:.6g} s")
        finally:
            self._wall += time.perf_counter() - began
        if self._status == "running" and w.k >= self.n_steps:
            self._end("completed", "")

    def result(self) -> Result:
        """The run so far as a :class:`Result`. Before the end it is a snapshot with
        status ``aborted`` (the reason says how far it got) and the world can go on."""
        w = self._world
        if self._report is None:
            self._report = _checks(self._scenario)
        if self.done:
            if not self._closed:
                w._record()  # the final frame, as simulate records it
                self._closed = True
            record = w.result(self._wall)
        else:
            record = _with_frame_now(w.result(self._wall), w)
            record = replace(record, status="aborted", reason=(
                f"stepped to t = {w.t:.6g} s of {self._scenario.duration:g} s"
                " (a snapshot: the World can go on)"))
        if self.done:
            record = replace(record, status=self._status, reason=self._reason)
        return Result(replace(record, checks=self._report, dt=self._scenario.dt),
                      self._scenario, tuple(self._log), self.commanded,
                      self._commanded_steps)

    def observe(self, agent: int) -> Observation:
        """What agent ``agent``'s law receives at the next step: its own state, a
        follower's reading of its out-neighbour (delayed as the law's is), every disk its
        sensor reports at the current sample, a leader's measurement of the target.

        A sample due now is sensed first, as the next step would first do (so observing
        changes nothing the run computes; but remove_agent senses again, so with sensor
        noise an observe then a remove_agent at one instant draws the noise twice). See
        :class:`Observation` for the one value a law reads that no observation before the
        step can hold (a neighbour's turn rate of the same step)."""
        w = self._world
        c = w._known_col(agent)
        if not w.present[c]:
            raise ValueError(f"agent {agent} is not present at t = {self.t:.6g} s")
        if not self.done:
            w.sense_if_due()
            w.prepare_guide()
        return w.observe(int(agent))

    def desired_radii(self) -> dict[int, float]:
        """Each agent's desired radius now (m), as ``summary.json`` reports it at the
        end: its objective's (docs/convergence.md: its ``desired_radius``; the paper's
        formation under ``law: paper``, a follower's v_i / |omega| of the leader its path
        ends at now; its law's objective; a leader's ``radius``). NaN: none (an agent
        judged on safety only, or a paper follower with no path to a leader)."""
        return {aid: o.desired_radius for aid, o in self._world.objectives().items()}

    def formation_radii(self) -> dict[int, float]:
        """The paper's formation radii now (m), whatever the agents' objectives: leaders'
        R_l (v_l / |omega| for a leader whose law states its turn rate omega), followers'
        v_i / |omega| of the leader their path ends at (NaN: no path to a leader).
        ``RunResult.formation_radius`` at the end; :meth:`desired_radii` is what each
        agent is held to."""
        return self._world.desired_radii()[0]

    @property
    def target(self) -> tuple[float, float]:
        """The target's position now (m; a moving target where its motion has it)."""
        return self._world.target_now()

    @property
    def contact_count(self) -> int:
        """Contact episodes so far (a cheap count; :attr:`contacts` has them)."""
        return self._world.contacts.count

    @property
    def commanded(self) -> dict[int, int]:
        """Steps each agent was commanded from outside (``step(commands=...)``), by id."""
        return {int(i): n for i, n in zip(self._world.ids, self._commanded_n, strict=True)
                if n}

    # -------------------------------------------------------------- the state now

    @property
    def scenario(self) -> Scenario:
        """The validated scenario."""
        return self._scenario

    @property
    def t(self) -> float:
        """Time now (s): ``steps * dt``."""
        return self._world.t

    @property
    def steps(self) -> int:
        """Steps taken."""
        return self._world.k

    @property
    def n_steps(self) -> int:
        """Steps in the run (``duration / dt``)."""
        return self._scenario.n_steps

    @property
    def done(self) -> bool:
        """The run has ended: it reached its duration, diverged, a law failed, or it was
        aborted (see :attr:`status`)."""
        return self._status != "running"

    @property
    def status(self) -> str:
        """``running``, then ``completed``, ``diverged``, ``aborted`` or ``error``."""
        return self._status

    @property
    def reason(self) -> str:
        """Why the run ended early; empty otherwise."""
        return self._reason

    @property
    def ids(self) -> npt.NDArray[np.int64]:
        """Agent id of each column."""
        return _snapshot(self._world.ids)

    @property
    def roles(self) -> tuple[str, ...]:
        """Role of each column."""
        return self._world.roles

    @property
    def present(self) -> npt.NDArray[np.bool_]:
        """Whether each agent is in the run now."""
        return _snapshot(self._world.present)

    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Positions now (m), shape (N, 2)."""
        return _snapshot(self._world.pos)

    @property
    def headings(self) -> npt.NDArray[np.float64]:
        """Headings now (rad, anticlockwise from +x), shape (N,)."""
        return _snapshot(self._world.gamma)

    @property
    def turn_rates(self) -> npt.NDArray[np.float64]:
        """Turn rates (rad/s) applied over the last step (0 before the first)."""
        return _snapshot(self._world.u)

    @property
    def speeds(self) -> npt.NDArray[np.float64]:
        """Speeds (m/s), constant."""
        return _snapshot(self._world.speed)

    @property
    def graph(self) -> Graph:
        """The interaction graph now, by agent id: out-neighbours, evaluation order, the
        leader each follower's path ends at, and the followers without one."""
        return self._world.graph

    @property
    def contacts(self) -> pd.DataFrame:
        """Contact episodes so far (``end`` NaN while one is still open)."""
        from .results.result import _frame
        from .results.summary import Contact

        return _frame(Contact._fields, tuple(self._world.contacts.contacts()))

    @property
    def monitors(self) -> pd.DataFrame:
        """Monitor events so far."""
        from .results.result import _frame
        from .sim.records import MonitorEvent

        return _frame(MonitorEvent._fields, tuple(self._world.monitors.events))

    @property
    def interventions(self) -> tuple[Intervention, ...]:
        """The changes made so far."""
        return tuple(self._log)

    def gains(self, agent: int) -> BaseModel:
        """Agent ``agent``'s gains now (its law's model, or its role's paper gains)."""
        w = self._world
        return w.gains[w._known_col(agent)]

    def observation(self, agent: int) -> Neighbour | None:
        """What follower ``agent`` holds of its out-neighbour now (None: nothing)."""
        w = self._world
        w._known_col(agent)
        return w.observation(int(agent)) if w.roles[w.col[int(agent)]] == "follower" else None

    # -------------------------------------------------------------- interventions

    def set_gains(self, agent: int, **gains: float | None) -> BaseModel:
        """Change agent ``agent``'s gains from the next step on, validated as its
        ``agents[k].gains`` in a file (an unknown name gets a did-you-mean); raises
        :class:`~circnav_phys.scenario.model.ScenarioError` and changes nothing if invalid.
        Returns the new gains."""
        self._alive("set_gains")
        new = self._world.set_gains(agent, dict(gains))
        self._note(agent, "set_gains", ", ".join(f"{k}={v!r}" for k, v in gains.items()))
        return new  # type: ignore[return-value]

    def set_max_turn_rate(self, agent: int, limit: float | None) -> None:
        """Limit agent ``agent``'s |u| to ``limit`` rad/s from the next step on; None
        goes back to the scenario's limit."""
        self._alive("set_max_turn_rate")
        self._world.set_max_turn_rate(agent, limit)
        self._note(agent, "set_max_turn_rate", f"limit={limit!r}")

    def remove_agent(self, agent: int) -> None:
        """Take agent ``agent`` out of the run now, as a removal event would."""
        self._alive("remove_agent")
        try:
            self._world.remove_agent(agent)
        except _Stop as stop:  # pragma: no cover - sensing does not stop a run today
            self._end(stop.status, stop.reason)
        self._note(agent, "remove_agent", "")

    # -------------------------------------------------------------- private

    def _columns(self, commands: Mapping[int, float] | None) -> dict[int, float]:
        """``commands`` checked (known, present agents; finite numbers), by column."""
        if commands is None:
            return {}
        if not isinstance(commands, Mapping):
            raise TypeError("commands must map agent ids to turn rates (rad/s), got"
                            f" {type(commands).__name__}")
        w = self._world
        known, present = w.col, w.present.tolist()
        cols: dict[int, float] = {}
        for agent, value in commands.items():
            c = known.get(agent) if type(agent) is int else None
            if c is None:
                c = w._known_col(agent)  # a numpy integer id; else raises, naming the ids
            if not present[c]:
                raise ValueError(f"cannot command agent {agent}: it is not present at"
                                 f" t = {self.t:.6g} s; nothing was stepped")
            if isinstance(value, bool) or not isinstance(value, int | float | np.integer
                                                         | np.floating):
                raise TypeError(f"command for agent {agent} must be a turn rate (rad/s),"
                                f" got {value!r}; nothing was stepped")
            if not math.isfinite(value):
                raise ValueError(f"command for agent {agent} is {value}, not a finite turn"
                                 f" rate (rad/s); nothing was stepped")
            cols[c] = float(value)
        return cols

    def _still_present(self, cols: dict[int, float]) -> None:
        w = self._world
        gone = [int(w.ids[c]) for c in cols if not w.present[c]]
        if gone:
            raise ValueError(f"cannot command agent {gone[0]}: it left the run; stepped to"
                             f" t = {self.t:.6g} s")

    def _count(self, cols: dict[int, float]) -> None:
        """One completed step with outside commands."""
        self._commanded_steps += 1
        counts = self._commanded_n
        for c in cols:
            counts[c] += 1

    def _alive(self, what: str) -> None:
        if self.done:
            ended = f"{self._status} at t = {self.t:.6g} s" + (
                f": {self._reason}" if self._reason else "")
            raise RuntimeError(f"cannot {what}: the run has ended ({ended}); reset() starts"
                               " it again")

    def _end(self, status: str, reason: str) -> None:
        self._status, self._reason = status, reason
        self._world.status, self._world.reason = status, reason

    def _note(self, agent: int, action: str, detail: str) -> None:
        self._log.append(Intervention(self.t, int(agent), action, detail))

    def __repr__(self) -> str:
        return (f"<World {self._scenario.name!r}: t = {self.t:.6g} s, step {self.steps} of"
                f" {self.n_steps}, {self._status}>")


def _with_frame_now(record: RunResult, w: _World) -> RunResult:
    """``record`` with the state now as its last frame, if it is not recorded already
    (recording.every > 1, or keep: summary); the live recorder is not touched."""
    if len(record.t) and record.t[-1] == w.t:
        return record
    here = w.present
    out = w.graph.out

    def row(values: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        return np.where(here, values, math.nan)[None, :]

    neighbour = np.array([-1 if out.get(int(i)) is None else out[int(i)] for i in w.ids],
                         dtype=np.int64)
    return replace(
        record, t=np.append(record.t, w.t), x=np.vstack([record.x, row(w.pos[:, 0])]),
        y=np.vstack([record.y, row(w.pos[:, 1])]),
        gamma=np.vstack([record.gamma, row(w.gamma)]), u=np.vstack([record.u, row(w.u)]),
        out_neighbour=np.vstack([record.out_neighbour, np.where(here, neighbour, -1)[None]]))
