"""Has the run converged? A judgement over its final window, with the evidence.

A single end-time tolerance calls a run converged that is only passing through: the
published law's formation is non-hyperbolic (one eigenvalue 0, docs/conditions.md), so
a pair approaches it algebraically from one side and leaves it, slowly at first, from
the other. This module judges each agent over the last ``window`` seconds of the run
(the ring World.tail keeps, ``recording.tail``), from the RunResult and its Scenario
alone, and says why.

Each agent is held to its objective (``RunResult.objectives``, issue 21): the paper's
formation for the paper's laws, its scenario's ``desired_radius``, or its law's
``Objective``; an agent with none is judged on safety only (``not_judged``, and the run's
``safety_only``). Per agent, over the window (docs/convergence.md states the same rules):

- ``radius error`` ``|r - R|`` (m) for every agent with an objective, and for each
  paper follower the ``turn-rate error`` ``|u_i - u_leader|`` (rad/s) against the leader
  its path ends at (``|u_i - omega|`` where a law's objective gives a turn rate omega).
  *Within*: the largest value in the window is at most the tolerance.
  *Growing*: the least-squares line through (t, error) over the window rises, and at
  that slope the last value reaches the tolerance within ``horizon`` seconds (default:
  the run's simulated duration, i.e. the trend would leave the tolerance in a run as
  long again). A tiny error rising towards the step's own offset (the Euler step leaves
  a leader 0.9 mm off its circle) is therefore not "growing".
- ``|A|`` for a follower under the paper's law: its minimum over the window against
  ``a_fraction * |A*|`` (A* = A at the formation, eq. (27); with a_fraction = 0.5 and
  the paper's oplus = 2 that is the lower edge of the admissible set script-A_i).
- ``margin = V - V(eq)`` at the end of the window, V(eq) the BLF at the pair's formation
  with its out-neighbour at the end. V never rises under the law (eq. (36)), so a pair
  whose V is below V(eq) cannot converge (finding 1) -- in continuous time. The
  simulator's Euler step moves that boundary by O(dt) (:mod:`step_equilibrium`): the
  margin is compared with the step's boundary, ``V_u - V(eq)`` (about -0.013 at
  dt = 1 ms for Table 1's pairs), not with 0, because a converged simulation settles
  below V(eq) (at about -0.003). Where that step does not describe the simulated one
  (a communication delay alone, a safety filter, a moving target, another law, turn
  rates commanded from outside; a leader whose law states its turn rate is modelled,
  :mod:`.boundary`) the boundary is not used, and where it is only an
  approximation (a turn-rate lag, sensing noise or sampling, speed noise, obstacles)
  every sentence that uses it says so; with ``sensor.delay`` the delayed step's fixed points
  (:mod:`.delayed_equilibrium`) are used instead: a pair with no stable collision-free
  one cannot converge. ``boundary_model`` says which.
- singular passage: a ``singular_A`` monitor event of that follower anywhere in the run
  (``|A| < monitors.singular_A``): u = (...)/A was near-unbounded there, and the
  trajectory after it depends on rounding.

Agent verdicts: ``singular_passage`` (as above); ``not_converged`` (an error outside
its tolerance somewhere in the window, or the out-neighbour changed in it);
``slow_escape`` (within tolerance, but an error growing, ``|A|`` below its floor, V at
or beyond the barrier, or the margin below the step's boundary); ``converging``
(within, nothing growing, ``|A|`` bounded, margin above the boundary); ``not_judged``
(absent at the end, no desired radius, no out-neighbour, no tail, too few samples).
The run's verdict is the first of ``stopped`` (the run did not complete),
``singular_passage``, ``not_converged``, ``slow_escape``, ``not_judged`` held by any
agent, else ``converging``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt

from ..laws import follower
from ..laws.gains import FollowerGains
from ..sim.records import AgentObjective, step_time
from .boundary import boundary_model, boundary_not_used
from .delayed_equilibrium import DelayedEquilibria, delayed_equilibria
from .equilibrium import pair_equilibrium
from .step_equilibrium import step_fixed_points

if TYPE_CHECKING:
    from ..scenario.model import Agent, Scenario
    from ..sim.records import RunResult

__all__ = [
    "AgentJudgement",
    "Convergence",
    "ErrorTrend",
    "Tolerances",
    "VERDICTS",
    "judge",
    "trend",
]

FloatArray = npt.NDArray[np.float64]

#: Run verdicts, from the one that decides first to the last.
VERDICTS = ("stopped", "singular_passage", "not_converged", "slow_escape", "not_judged",
            "converging")
#: Fewest finite samples in the window an agent is judged on (a fitted slope from fewer
#: tail samples, 0.01 s apart by default, would be mostly noise).
MIN_SAMPLES = 10


class Tolerances(NamedTuple):
    """The thresholds of the judgement (*choices*, stated in every summary)."""

    radius: float = 0.05
    """m: every agent's |r - R| over the window (docs/reproduction.md's 0.05 m)."""
    turn_rate: float = 0.01
    """rad/s: every follower's |u_i - u_leader| over the window."""
    window: float = 5.0
    """s: judged over the last ``window`` seconds (at most what the tail holds)."""
    a_fraction: float = 0.5
    """min |A| over the window must be at least ``a_fraction * |A*|``."""
    horizon: float | None = None
    """s: an error is growing if its trend reaches the tolerance within this; None is
    the run's simulated duration."""


class ErrorTrend(NamedTuple):
    """One error over the window."""

    max: float
    """Largest value in the window (m or rad/s)."""
    last: float
    """Its last value."""
    slope: float
    """Least-squares slope over the window (m/s or rad/s^2)."""
    time_to_tolerance: float
    """s until the fitted trend carries ``last`` to the tolerance; inf if not rising."""
    within: bool
    growing: bool


class AgentJudgement(NamedTuple):
    """One agent's verdict and its evidence."""

    id: int
    role: str
    verdict: str
    reasons: tuple[str, ...]
    """Why, for a person (empty for ``converging``)."""
    radius_error: ErrorTrend | None
    turn_rate_error: ErrorTrend | None
    out_neighbour: int | None
    min_abs_A: float
    """Smallest |A| in the window (nan: not the paper's law)."""
    A_floor: float
    """``a_fraction * |A*|`` of the pair at the end."""
    A_star: float
    V: float
    """V at the end of the window (rad^2)."""
    V_eq: float
    """V(equilibrium) of the pair at the end."""
    margin: float
    """``V - V_eq``."""
    boundary: float
    """The Euler step's boundary ``V_u - V(eq)``: below it the pair leaves (nan: none)."""
    settles: float
    """``V_s - V(eq)`` where a converging pair settles under the step (nan: none)."""
    boundary_model: str
    """``exact`` (per-step exact sensing, as step_equilibrium models it), else why it is
    an approximation or missing."""
    first_singular: float | None
    """Time (s) of the first singular_A event of this follower, if any."""
    delayed: DelayedEquilibria | None = None
    """With ``sensor.delay``: the delayed step's fixed points of the pair at the end
    (:mod:`.delayed_equilibrium`); None without a delay."""
    objective: AgentObjective | None = None
    """What the agent was held to (issue 21): the paper's formation, its scenario's
    ``desired_radius``, its law's objective, or none (judged on safety only)."""


class Convergence(NamedTuple):
    """The run's convergence verdict and every agent's evidence."""

    verdict: str
    text: str
    window: tuple[float, float]
    """Judged over [t0, t1] (s); nan without a tail."""
    tolerances: Tolerances
    horizon: float
    """The ``growing`` horizon used (s)."""
    singular_threshold: float
    """``monitors.singular_A`` of the scenario: |A| below it is a singular passage."""
    agents: tuple[AgentJudgement, ...]
    safety_only: bool = False
    """The run is ``not_judged`` only because some agents state no objective (their law
    aims at none and the scenario gives no ``desired_radius``): judged on safety only."""

    def as_dict(self, dt: float = math.nan) -> dict[str, Any]:
        """JSON-ready (summary.json ``convergence``; units in docs/convergence.md). Times
        on the step grid of ``dt`` are written as results.step_time writes them."""
        return {
            "verdict": self.verdict, "text": self.text,
            "window": [_num(step_time(v, dt)) for v in self.window],
            "tolerances": {"radius": self.tolerances.radius,
                           "turn_rate": self.tolerances.turn_rate,
                           "window": self.tolerances.window,
                           "a_fraction": self.tolerances.a_fraction,
                           "horizon": _num(self.horizon)},
            "singular_threshold": self.singular_threshold,
            "safety_only": self.safety_only,
            "agents": {str(a.id): _agent_dict(a, dt) for a in self.agents},
        }


def _num(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def _trend_dict(e: ErrorTrend | None) -> dict[str, Any] | None:
    if e is None:
        return None
    return {"max": _num(e.max), "last": _num(e.last), "slope": _num(e.slope),
            "time_to_tolerance": _num(e.time_to_tolerance), "within": e.within,
            "growing": e.growing}


def _agent_dict(a: AgentJudgement, dt: float) -> dict[str, Any]:
    out: dict[str, Any] = {"role": a.role, "verdict": a.verdict, "reasons": list(a.reasons),
                           "radius_error": _trend_dict(a.radius_error)}
    if a.objective is not None:
        out["objective"] = {"source": a.objective.source,
                            "desired_radius": _num(a.objective.desired_radius),
                            "turn_rate": a.objective.turn_rate,
                            "sync_leader": a.objective.sync_leader}
    if a.role == "follower":
        out.update(turn_rate_error=_trend_dict(a.turn_rate_error), out_neighbour=a.out_neighbour,
                   min_abs_A=_num(a.min_abs_A), A_floor=_num(a.A_floor), A_star=_num(a.A_star),
                   V=_num(a.V), V_eq=_num(a.V_eq), margin=_num(a.margin),
                   boundary=_num(a.boundary), settles=_num(a.settles),
                   boundary_model=a.boundary_model,
                   first_singular=None if a.first_singular is None else step_time(
                       a.first_singular, dt))
        if a.delayed is not None:
            out["delayed_equilibria"] = a.delayed.as_dict()
    elif a.turn_rate_error is not None:  # a leader held to its law's turn rate
        out["turn_rate_error"] = _trend_dict(a.turn_rate_error)
    return out


def trend(t: FloatArray, e: FloatArray, tolerance: float, horizon: float) -> ErrorTrend:
    """``e`` over the window: largest, last, least-squares slope, and whether it is
    within ``tolerance`` and growing (its trend reaches the tolerance within
    ``horizon`` s). ``t`` and ``e`` hold finite samples only."""
    tc = t - t.mean()
    var = float(tc @ tc)
    slope = float(tc @ (e - e.mean())) / var if var > 0 else 0.0
    last = float(e[-1])
    to_tol = max(0.0, (tolerance - last) / slope) if slope > 0 else math.inf
    top = float(e.max())
    return ErrorTrend(top, last, slope, to_tol, top <= tolerance, to_tol <= horizon)


class _Context(NamedTuple):
    r: RunResult
    s: Scenario
    tol: Tolerances
    horizon: float
    t: FloatArray
    mask: npt.NDArray[np.bool_]
    t0: float
    col: Mapping[int, int]
    agents: Mapping[int, Agent]
    outside: Sequence[str]
    """What changed the run from outside its scenario, in words (:func:`judge`)."""


def _sigma(c: _Context, aid: int) -> int:
    """The direction of the follower's path's leader (world.follower_sigma's rule)."""
    lead = c.r.sync_leader.get(aid)
    if lead is not None and lead in c.agents:
        return 1 if c.agents[lead].direction == "ccw" else -1
    leaders = [a for a in c.s.all_agents if a.role == "leader"]
    return 1 if not leaders or leaders[0].direction == "ccw" else -1


def _series(c: _Context, key: str, k: int) -> FloatArray:
    return np.asarray(c.r.tail[key][c.mask, k], dtype=np.float64)


def _judge_agent(c: _Context, k: int) -> AgentJudgement:
    r, s, tol = c.r, c.s, c.tol
    aid = int(r.ids[k])
    role = r.roles[k]
    agent = c.agents[aid]
    nan = math.nan
    singular = [m.t for m in r.monitors if m.kind == "singular_A" and m.agent == aid]
    evidence: dict[str, Any] = dict(
        radius_error=None, turn_rate_error=None, out_neighbour=None, min_abs_A=nan,
        A_floor=nan, A_star=nan, V=nan, V_eq=nan, margin=nan, boundary=nan, settles=nan,
        boundary_model="", first_singular=min(singular) if singular else None, delayed=None)

    objective = c.r.objectives.get(aid) or AgentObjective(  # a result from before issue 21
        "paper", r.desired_radius.get(aid, nan), sync_leader=role == "follower")
    evidence["objective"] = objective

    def out(verdict: str, reasons: Sequence[str]) -> AgentJudgement:
        return AgentJudgement(aid, role, verdict, tuple(reasons), **evidence)

    passage = [f"|A| < {s.monitors.singular_A} at t = {min(singular):.4g} s (singular_A): u"
               " was near-unbounded there and the trajectory after it depends on rounding"
               ] if singular else []
    x, y = _series(c, "x", k), _series(c, "y", k)
    ok = np.isfinite(x) & np.isfinite(y)
    desired = objective.desired_radius
    unjudged = []
    if not np.isfinite(r.x[-1, k]):
        unjudged.append("not present at the end")
    elif objective.source == "none":
        unjudged.append(f"judged on safety only: {objective.reason}")
    elif not math.isfinite(desired):
        unjudged.append("no desired radius (no path to a leader with one)")
    elif int(ok.sum()) < MIN_SAMPLES:
        unjudged.append(f"{int(ok.sum())} samples in the window (fewer than {MIN_SAMPLES})")
    if unjudged:
        return out("singular_passage", passage + unjudged) if passage else out(
            "not_judged", unjudged)
    t = c.t[ok]
    if "tx" in r.tail:  # a moving target: the radius about where it was at each time
        tx = np.asarray(r.tail["tx"][c.mask], dtype=np.float64)[ok]
        ty = np.asarray(r.tail["ty"][c.mask], dtype=np.float64)[ok]
    else:
        tx = np.full(t.shape, float(r.target[0]))
        ty = np.full(t.shape, float(r.target[1]))
    radius = trend(t, np.abs(np.hypot(x[ok] - tx, y[ok] - ty) - desired), tol.radius,
                   c.horizon)
    evidence["radius_error"] = radius
    errors = [("radius error", "m", radius, tol.radius)]
    problems: list[str] = []
    escape: list[str] = []
    if objective.sync_leader or objective.turn_rate is not None:
        lead = r.sync_leader.get(aid)
        du = None
        if not objective.sync_leader and objective.turn_rate is not None:
            du = np.abs(_series(c, "u", k) - objective.turn_rate)
        elif lead is not None and lead in c.col:
            du = np.abs(_series(c, "u", k) - _series(c, "u", c.col[lead]))
        if du is not None:
            fine = ok & np.isfinite(du)
            if int(fine.sum()) >= MIN_SAMPLES:
                rate = trend(c.t[fine], du[fine], tol.turn_rate, c.horizon)
                evidence["turn_rate_error"] = rate
                errors.append(("turn-rate error", "rad/s", rate, tol.turn_rate))
        if evidence["turn_rate_error"] is None:
            unjudged.append("no turn-rate error (its leader is absent in the window)"
                            if objective.sync_leader else "no turn-rate error (too few samples)")
    if role == "follower":
        j = int(r.out_neighbour[-1, k])
        evidence["out_neighbour"] = j if j >= 0 else None
        switched = [w.t for w in r.switches if w.agent == aid and w.t >= c.t0]
        if switched:
            problems.append(f"its out-neighbour changed at t = {switched[-1]:.4g} s, in the"
                            " window")
        if agent.law == "paper" and j >= 0:
            pair, escape = _pair_evidence(c, k, agent, j)
            evidence.update(pair)
        else:
            evidence["boundary_model"] = (f"law {agent.law!r}: A and V do not apply"
                                          if agent.law != "paper" else "no out-neighbour")
    if passage:
        return out("singular_passage", passage)
    if unjudged:
        return out("not_judged", unjudged + problems)
    outside = [f"{name} up to {e.max:.3g} {unit} > {tol_:g}"
               + (" and growing" if e.growing else " (falling)" if e.slope < 0 else "")
               for name, unit, e, tol_ in errors if not e.within]
    growing = [f"{name} growing ({e.slope:.3g} {unit}/s: reaches {tol_:g} in"
               f" {e.time_to_tolerance:.3g} s)"
               for name, unit, e, tol_ in errors if e.within and e.growing]
    if outside or problems:
        return out("not_converged", [*outside, *problems, *growing, *escape])
    if growing or escape:
        return out("slow_escape", [*growing, *escape])
    return out("converging", [])


def _pair_evidence(c: _Context, k: int, agent: Agent, j: int) -> tuple[dict[str, Any],
                                                                      list[str]]:
    """|A|, V and the margin of a paper follower and its out-neighbour ``j`` at the end,
    and the reasons they give for calling it escaping."""
    r, s, tol = c.r, c.s, c.tol
    g = r.gains.get(agent.id) or s.gains_for(agent)  # in force at the end (set_gains)
    assert isinstance(g, FollowerGains)
    aid = agent.id
    v_i, v_j = agent.speed, c.agents[j].speed
    sigma = _sigma(c, aid)
    e2_bar = follower.derived_e2_bar(v_i / v_j, g.e1_bar, sigma) if g.e2_bar is None \
        else g.e2_bar
    a_star = follower.A_star(e2_bar, g.mu, g.eta)
    v_eq = follower.lyapunov(0.0, e2_bar, e2_bar=e2_bar, mu=g.mu, eta=g.eta)
    a_vals, v_vals = np.abs(_series(c, "A", k)), _series(c, "V", k)
    a_fin = a_vals[np.isfinite(a_vals)]
    min_a = float(a_fin.min()) if a_fin.size else math.nan
    v_fin = v_vals[np.isfinite(v_vals)]
    v_end = float(v_fin[-1]) if v_fin.size else math.nan
    floor = tol.a_fraction * abs(a_star)
    radius_j = (r.formation_radius or r.desired_radius).get(j, math.nan)
    model = boundary_model(s)
    boundary = settles = math.nan
    escape: list[str] = []
    delayed = None
    not_used = boundary_not_used(s, c.outside, r.objectives, r.safety)
    if not math.isfinite(radius_j):
        model = "not computed: the out-neighbour has no desired radius"
    elif s.sensor.delay > 0:
        eq = pair_equilibrium(v_i, v_j, radius_j, sigma, g.e1_bar, e2_bar)
        delayed = delayed_equilibria(eq, mu=g.mu, kappa=g.kappa, eta=g.eta, dt=s.dt,
                                     delay=s.sensor.delay, safety_radius=s.safety_radius)
        model = (f"delayed step (sensor.delay = {s.sensor.delay:g} s): its fixed points, not"
                 " the V margin (with a delay V can rise)"
                 + (f"; also not modelled: {', '.join(not_used)}" if not_used else ""))
        if delayed.collision_free is False:
            escape.append(f"with sensor.delay = {s.sensor.delay:g} s the delayed step has no"
                          " stable collision-free fixed point for this pair (of"
                          f" {len(delayed.points)}): no start converges to a formation")
        elif delayed.collision_free is None:
            model += f"; {delayed.note}"
    elif not_used:
        model = "not used: " + ", ".join(not_used)
    else:
        eq = pair_equilibrium(v_i, v_j, radius_j, sigma, g.e1_bar, e2_bar)
        fixed = step_fixed_points(eq, mu=g.mu, kappa=g.kappa, eta=g.eta, dt=s.dt)
        boundary, settles = fixed.boundary, fixed.settles
        if not fixed.found:
            model = f"not computed: {fixed.note}"
            if fixed.none_exist:
                escape.append(f"the Euler step (dt = {s.dt:g} s) has no fixed point near"
                              " the formation: no start converges")
    if np.any(np.isinf(v_vals)):
        escape.append("|z2| >= eta in the window (outside the barrier: V undefined)")
    if not min_a >= floor:
        escape.append(f"min |A| = {min_a:.3g} < {tol.a_fraction:g} |A*| = {floor:.3g}"
                      " (approaching the singularity A = 0)")
    margin = v_end - v_eq
    if math.isfinite(boundary) and margin < boundary:
        approx = f" ({model})" if model.startswith("approximate") else ""
        escape.append(f"V - V(eq) = {margin:.3g} is below the step's boundary"
                      f" {boundary:.3g}{approx}: V never rises, so it cannot converge"
                      " (finding 1)")
    return {"min_abs_A": min_a, "A_floor": floor, "A_star": a_star, "V": v_end,
            "V_eq": v_eq, "margin": margin, "boundary": boundary, "settles": settles,
            "boundary_model": model, "delayed": delayed}, escape


def _run_text(verdict: str, window: tuple[float, float], tol: Tolerances,
              agents: Sequence[AgentJudgement], r: RunResult) -> str:
    where = (f"over t = {window[0]:.4g}-{window[1]:.4g} s" if math.isfinite(window[0])
             else "without a tail")
    if verdict == "stopped":
        return f"STOPPED: run {r.status} at {r.duration_simulated:.4g} s; not judged"
    if verdict == "converging":
        paper = [a for a in agents if math.isfinite(a.A_star)]
        if not paper:  # no paper follower: nothing but the errors is evidence
            return (f"CONVERGING {where}: every agent within {tol.radius:g} m of its"
                    f" objective's radius (and {tol.turn_rate:g} rad/s of its turn rate where"
                    " it has one), no error growing")
        text = (f"CONVERGING {where}: every agent within {tol.radius:g} m and"
                f" {tol.turn_rate:g} rad/s, no error growing, |A| bounded, V above the"
                " step's boundary")
        other = sorted({a.boundary_model for a in paper
                        if not a.boundary_model.startswith(("exact", "approximate"))})
        approx = sorted({a.boundary_model for a in paper
                         if a.boundary_model.startswith("approximate")})
        if other:  # say which evidence was used instead of the Euler step's boundary
            text = text.replace(", V above the step's boundary",
                                f"; the step's boundary: {'; '.join(other)}")
        elif approx:  # used, and said to be an approximation here
            text += f" ({'; '.join(approx)})"
        return text
    first = next(a for a in agents if a.verdict == verdict)
    others = sum(a.verdict == verdict for a in agents) - 1
    more = f" (and {others} more)" if others else ""
    head = verdict.replace("_", " ").upper()
    if verdict != "singular_passage":  # a passage is anywhere in the run
        head += f" {where}"
    return f"{head}: {first.role} {first.id}{more}: {'; '.join(first.reasons)}"


def judge(r: RunResult, scenario: Scenario, tolerances: Tolerances | None = None,
          outside: Sequence[str] = ()) -> Convergence:
    """The run's convergence verdict over its final window, with each agent's evidence
    (``tolerances``: :class:`Tolerances`' defaults when None). ``outside``: what changed
    the run from outside its scenario, in words (a stepped World's commands): the Euler
    step's boundary is then not used, and the evidence says why."""
    tolerances = Tolerances() if tolerances is None else tolerances
    tail_t = np.asarray(r.tail.get("t", np.zeros(0)), dtype=np.float64)
    horizon = tolerances.horizon if tolerances.horizon is not None else r.duration_simulated
    agents_by_id = {a.id: a for a in scenario.all_agents}
    col = {int(aid): k for k, aid in enumerate(r.ids.tolist())}
    if tail_t.size == 0:
        t0 = t1 = math.nan
        mask = np.zeros(0, dtype=bool)
    else:
        t1 = float(tail_t[-1])
        mask = tail_t >= t1 - tolerances.window - 1e-9
        t0 = float(tail_t[mask][0])
    c = _Context(r, scenario, tolerances, horizon, tail_t[mask], mask, t0, col, agents_by_id,
                 tuple(outside))
    if tail_t.size == 0:
        judged = tuple(AgentJudgement(
            int(aid), r.roles[k], "not_judged", ("no tail recorded (recording.tail = 0)",),
            None, None, None, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
            math.nan, math.nan, "", None) for k, aid in enumerate(r.ids.tolist()))
    else:
        judged = tuple(_judge_agent(c, k) for k in range(len(r.ids)))
    verdicts = {a.verdict for a in judged}
    if r.status != "completed":
        verdict = "stopped"
    else:
        verdict = next((v for v in VERDICTS[1:] if v in verdicts), "not_judged")
    text = _run_text(verdict, (t0, t1), tolerances, judged, r)
    unjudged = [a for a in judged if a.verdict == "not_judged"]
    safety_only = verdict == "not_judged" and all(
        a.objective is not None and a.objective.source == "none" for a in unjudged)
    return Convergence(verdict, text, (t0, t1), tolerances, horizon,
                       scenario.monitors.singular_A, judged, safety_only)
