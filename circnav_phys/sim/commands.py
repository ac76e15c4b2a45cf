"""Commands that do not come from the compiled laws: a law evaluated in Python (a
user's) and a turn rate given from outside (``World.step(commands=...)``, issue 24).

``WorldCommands`` (mixed into :class:`~circnav_phys.sim.world.World`) evaluates a Python
law in its place in the graph order, or takes an outside command there, and sends
either through what a compiled law's command goes through (laws.guide's order): the
turn-rate limit, the safety filter (issue 14), the turn-rate lag.
"""

from __future__ import annotations

import math
import signal
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from ..laws.registry import Command, LawParams, LawSpec, SelfState
from ..validation import exception_text, short
from ._kernels import laws as klaws
from ._kernels import published as kpublished
from ._kernels import state as kstate
from ._kernels import step as kstep
from .records import _Stop

if TYPE_CHECKING:
    from ..laws.registry import Neighbour
    from ..scenario.model import Agent

__all__ = ["TWIN_LAWS", "WorldCommands"]


class WorldCommands:
    """Commands of :class:`~circnav_phys.sim.world.World` not from the compiled laws
    (mixed into it)."""

    t: float
    dt: float
    agents: list[Agent]
    ids: np.ndarray
    pos: np.ndarray
    gamma: np.ndarray
    speed: np.ndarray
    u: np.ndarray
    turn_limit: np.ndarray
    gains: list[Any]
    sigma: list[int]
    radius: dict[int, float]
    _python: dict[int, LawSpec]
    _twins: dict[int, str]
    _flags: np.ndarray
    _scalars: np.ndarray
    _held_j: np.ndarray
    _held: np.ndarray
    _use_j: np.ndarray
    _use_held: np.ndarray
    _use_e2: np.ndarray
    _lin: np.ndarray
    _u_cmd: np.ndarray
    _w_rate: np.ndarray
    _tau: np.ndarray
    _binds: np.ndarray
    _saf_cfg: np.ndarray
    _law_a: np.ndarray
    _law_v: np.ndarray
    _st: Any

    def _log_events(self, count: int) -> None:
        raise NotImplementedError  # World's

    def _stop_nonfinite_command(self, c: int, value: float) -> None:
        raise NotImplementedError  # World's

    def observation(self, aid: int) -> Neighbour | None:
        raise NotImplementedError  # WorldViews'

    def follower_sigma(self, aid: int) -> int:
        raise NotImplementedError  # WorldViews'

    def _python_law(self, c: int) -> None:
        """One agent's law in Python: called with its state, its observation of its
        out-neighbour and its parameters; a law that raises or does not return a number
        ends the run with status ``error``, naming the agent, the time and why. What it
        returns goes through the turn-rate limit and lag as a compiled law's would."""
        spec = self._python[c]
        aid = int(self.ids[c])
        self._neighbour_rate_now(c)
        me = SelfState(self.t, float(self.pos[c, 0]), float(self.pos[c, 1]),
                       float(self.gamma[c]), float(self.speed[c]), float(self._u_cmd[c]))
        a = self.agents[c]
        target = (float(self._scalars[kstate.S_TX]), float(self._scalars[kstate.S_TY]))
        seen = None
        if a.role == "follower":
            seen = self.observation(aid)
        elif self._flags[kstate.F_DELAY] > 0:
            if math.isnan(self._lin[c, 0]):
                self._actuate_command(c, float(self._u_cmd[c]))
                return  # no measurement of the target has arrived yet: hold
            x_d, y_d, tx_d, ty_d = (float(v) for v in self._lin[c])
            # where the target was, relative to the leader, a delay ago
            target = (me.x + (tx_d - x_d), me.y + (ty_d - y_d))
        e2 = self._use_e2[c]
        params = LawParams(target,
                           self.sigma[c] if a.role == "leader" else self.follower_sigma(aid),
                           self.radius.get(a.id), self.gains[c], a.turn_rate,
                           None if math.isnan(e2) else float(e2))
        twin = self._twins.get(c)
        if twin is not None:  # a built-in law's compiled twin (_kernels/published.py)
            value = _twin_command(twin, me, seen, params)
            if not math.isfinite(value):
                self._stop_nonfinite_command(c, value)
            self._command(c, value)
            return
        # The time limit is judged when the call returns: Python cannot end a call
        # portably, so a law that never returns is not cut short (docs/api.md).
        began = time.perf_counter()
        try:
            cmd = spec.fn(me, seen, params)
        except KeyboardInterrupt as exc:
            if _signal_may_raise():  # it may be Ctrl-C itself: the run is interrupted
                raise
            raise _Stop("error", f"{self._law_at(c)} raised {exception_text(exc)}") from exc
        except BaseException as exc:  # noqa: BLE001 - a user's law: its failure, even
            # SystemExit or GeneratorExit, is the run's outcome, never the process's
            raise _Stop("error", f"{self._law_at(c)} raised {exception_text(exc)}") from exc
        took = time.perf_counter() - began
        if took > spec.time_limit:
            raise _Stop("error", f"{self._law_at(c)} took {took:.3g} s, more than its limit"
                        f" of {spec.time_limit:g} s per call (a law's time_limit)")
        value = cmd.u if isinstance(cmd, Command) else cmd
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating
                                                     | np.integer):
            raise _Stop("error", f"{self._law_at(c)} returned {short(value)}, not a turn"
                        " rate (a number or a Command)")
        try:
            value = float(value)
        except Exception as exc:  # noqa: BLE001 - 10**400, or a float whose __float__ fails
            raise _Stop("error", f"{self._law_at(c)} returned {short(value)}, which is not"
                        f" a float turn rate ({exception_text(exc)})") from exc
        if not math.isfinite(value):
            self._stop_nonfinite_command(c, value)
        self._command(c, value)

    def _neighbour_rate_now(self, c: int) -> None:
        """At a sample (body rates), the out-neighbour's turn rate of this step into
        column ``c``'s reading, as laws.guide does before a compiled law."""
        j = int(self._held_j[c])
        sampled = self._flags[kstate.F_SAMPLED] and self._flags[kstate.F_RATE_BODY]
        if j >= 0 and sampled:
            self._held[c, klaws.H_RATE] = self.u[j]  # j's rate of this step
        if sampled and self._flags[kstate.F_RATE_NOW] and self._use_j[c] >= 0:
            self._use_held[c, klaws.H_RATE] = self.u[int(self._use_j[c])]

    def _outside_command(self, c: int, value: float) -> None:
        """A turn rate given from outside (World.step's commands) in column ``c``'s law's
        place: its law is not evaluated (no A or V this step); the command goes on as a
        Python law's does."""
        self._neighbour_rate_now(c)
        self._law_a[c] = math.nan
        self._law_v[c] = math.nan
        self._command(c, value)

    def _command(self, c: int, value: float) -> None:
        """A finite command not from the compiled laws: the turn-rate limit, the safety
        filter, then the lag (laws.guide's order)."""
        limit = float(self.turn_limit[c])
        if abs(value) > limit:
            value = math.copysign(limit, value)
            self._binds[c] += 1
        if self._saf_cfg[c, 0] > 0.0:  # the same filter as a compiled law's (issue 14)
            value, n_ev = kstep.filter_phase(self._st, c, value)
            if n_ev:
                self._log_events(n_ev)
        self._actuate_command(c, value)

    def _actuate_command(self, c: int, value: float) -> None:
        """A Python law's (limited) command: the rate applied over the step is the
        command, or with a turn-rate lag its mean over the step (laws.guide's rule)."""
        self._u_cmd[c] = value
        tau = float(self._tau[c])
        if tau > 0.0:
            self._w_rate[c], self.u[c] = klaws.lag_step(float(self._w_rate[c]), value,
                                                        self.dt, tau)
        else:
            self.u[c] = value

    def _law_at(self, c: int) -> str:
        """Which law, agent and time, for a law's failure (_python_law)."""
        return f"law {self.agents[c].law!r} of agent {int(self.ids[c])} at t = {self.t:.6g} s"


#: The built-in laws evaluated by a compiled twin instead of their readable function.
TWIN_LAWS = ("gvf_circle", "lgvf", "cyclic_pursuit")


def _twin_command(law: str, me: SelfState, seen: Neighbour | None, p: LawParams) -> float:
    """What built-in ``law``'s function (laws/builtin.py) returns, from its compiled twin:
    the same arguments, the same rule where there is no prey (hold the last rate)."""
    g: Any = p.gains
    if law == "gvf_circle":
        assert p.radius is not None
        return float(kpublished.gvf_u(me.x, me.y, me.gamma, me.speed, p.target[0],
                                      p.target[1], p.radius, float(p.sigma), g.k_e, g.k_n))
    if law == "lgvf":
        assert p.radius is not None
        return float(kpublished.lgvf_u(me.x, me.y, me.gamma, me.speed, p.target[0],
                                       p.target[1], p.radius, float(p.sigma), g.k_theta))
    if seen is None:  # cyclic_pursuit without a prey: hold, as _cyclic_pursuit does
        return me.last_u
    return float(kpublished.pursuit_u(me.gamma, seen.bearing, g.k))


def _signal_may_raise() -> bool:
    """Whether a signal (Ctrl-C, or SIGTERM where it is made to act as Ctrl-C) raises
    KeyboardInterrupt in this process now: then a KeyboardInterrupt from a law may be
    that signal. ``circnav run`` and the sweep's workers catch the signals themselves,
    so there a KeyboardInterrupt is the law's own."""
    return any(signal.getsignal(s) is signal.default_int_handler
               for s in (signal.SIGINT, signal.SIGTERM))
