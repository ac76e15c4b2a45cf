"""The theorems' conditions per agent, and each pair's local dynamics (``circnav check``).

Each condition is reported with its values and whether it holds; nothing here changes
a run. Leaders (Theorem 1, SPEC 3): |w| < v, the finite-time bounds, and leader-leader
radial-interval separation. Followers (Theorem 2, SPEC 5): e2_bar consistency with the
equilibrium geometry (Lemma 2), |e2_bar| < eta, eta against both of the paper's
alpha_bar definitions, z in the admissible set script-A_i, r*_ij > 2 R_s, a directed
path to a leader (Assumption 1); and, reported but not counted, V against
V(equilibrium) and the Jacobian of the pair's error dynamics at the formation
(:mod:`circnav_phys.analysis.equilibrium`).

Agents present at t = 0 are evaluated at t = 0; an agent that enters later is
evaluated at its entry time against the graph it joins (Corollary 1), by running the
world to that time. That costs a simulation: it is bounded by :data:`MAX_AGENT_STEPS`,
and agents beyond the bound, or after the run would stop, are listed as not evaluated,
which fails the verdict (it cannot say they hold). A run that stops (an entry onto
another disk, a divergence) is a failed condition, not an exception.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..laws import follower, leader
from ..laws.angles import wrap
from ..laws.safety import backup_reach
from ..scenario.actuation import actuation_of
from ..scenario.model import FollowerGains, LeaderGains, Scenario
from ..scenario.target import is_moving, target_start
from ..sim.world import World, _Stop
from . import equilibrium
from .delayed_equilibrium import delayed_equilibria
from .hints import HeadingShifts, eta_hint, oplus_hint
from .report import format_report  # re-exported: `circnav check` imports it from here

__all__ = ["check_scenario", "format_report", "paper_ref", "MAX_AGENT_STEPS"]

#: |given e2_bar - derived e2_bar| below this (rad) counts as consistent.
_E2_TOLERANCE = 1e-6

#: Most agent-steps (steps x agents present) the check simulates to reach entry times.
#: A choice: ~10-25 s on this project's loaded 2-core machine (0.2-0.5 ms per
#: agent-step, docs/performance.md); Case 3's entry at 1 s costs 4,000.
MAX_AGENT_STEPS = 50_000

# The paper's numbers as printed, by LaTeX label. Derived once from
# paper/bearing_circumnavigation.tex (outside the repository): the numbered
# equation/align environments in document order, \nonumber lines, starred environments
# and \[ \] displays excluded; a subequations block takes one number, its lines letters.
# Theorem-like environments count separately (\newtheorem in the preamble; thm from
# the autart class): Lemma 1 is the BLF lemma of Tee et al., so the unique-equilibrium
# lemma is Lemma 2.
_PAPER_NUMBERS = {
    "eq:unicycle_kinematics": "eq. (5)", "eq:alpha_ij": "eq. (6)",
    "eq:leader_polar_kinematics": "eq. (7)", "eq:leader_admissible_radial_speed": "eq. (8)",
    "eq:leader_desired_heading": "eq. (9)", "eq:leader_radial_tangential_identity": "eq. (10)",
    "eq:leader_guidance_law": "eq. (11)", "eq:leader_chistar_dot": "eq. (12)",
    "eq:rule_less": "eq. (13)", "eq:rule_part1_less": "eq. (13a)",
    "eq:rule_part2_ess": "eq. (13b)", "eq:kinematics_polar": "eq. (14)",
    "eq:r_ij_dot": "eq. (14a)", "eq:lambda_ij_dot": "eq. (14b)",
    "eq:error variables": "eq. (15)", "eq:e_1^j": "eq. (15a)", "eq:e_2^j": "eq. (15b)",
    "eq:integrated_P_j": "eq. (16)", "eq:lead_angle_condition": "eq. (17)",
    "eq:zero_condition": "eq. (18)", "eq:dash_by_normal": "eq. (19)",
    "eq:arg_img": "eq. (20)", "eq:alpha_bar_combined": "eq. (21)",
    "eq:design_interval_refined": "eq. (22)", "eq:symmetric_eta_condition": "eq. (23)",
    "eq:symmetric_domain": "eq. (24)", "eq:Di_symmetric": "eq. (25)",
    "eq:Ai_Ci_symmetric": "eq. (26)", "eq:Astar_symmetric": "eq. (27)",
    "eq:A_admissible_symmetric": "eq. (28)", "eq:A_lower_bound_symmetric": "eq. (29)",
    "eq:guidance_law_symmetric": "eq. (30)", "eq:Vi_candidate_symmetric": "eq. (31)",
    "eq:symmetric_BLF": "eq. (32)", "eq:symmetric_BLF_derivative": "eq. (33)",
    "eq:V_i_dot": "eq. (34)", "eq:Vdot_symmetric_before_control": "eq. (35)",
    "eq:Vdot_symmetric_negative": "eq. (36)",
    "Lemma:BLF": "Lemma 1", "lemm:unique_equilibrium": "Lemma 2",
    "thm:leader_guidance": "Theorem 1", "thm:main_guidance": "Theorem 2",
    "Theorem:consensus_dynamic_connected": "Theorem 3",
    "propo:leaders_less": "Proposition 1", "assump:infor_flow": "Assumption 1",
    "assump:switching": "Assumption 2", "cor:thm2": "Corollary 1",
}


def paper_ref(label: str) -> str:
    """The paper's printed name for a LaTeX label: ``eq:alpha_bar_combined`` -> ``eq. (21)``."""
    return _PAPER_NUMBERS[label]


def _cond(name: str, holds: bool | None, detail: str, *, counted: bool = True,
          hint: str | Callable[[], str] = "", **values: Any) -> dict[str, Any]:
    """One condition. ``holds`` None marks information that is not a pass/fail test;
    ``counted`` False marks a test that is reported but not part of ``all_hold``;
    ``hint`` says, for a failure, which quantity to change and which way (a callable is
    called only then: some hints search)."""
    cond = {"name": name, "holds": holds, "counted": counted and holds is not None,
            "detail": detail, "values": _json_clean(values)}
    if hint and holds is False:
        cond["hint"] = hint if isinstance(hint, str) else hint()
    return cond


def _json_clean(v: Any) -> Any:
    """NaN and inf become None (JSON has neither); containers are cleaned through."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _json_clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json_clean(x) for x in v]
    return v


def check_scenario(s: Scenario, *, max_agent_steps: int = MAX_AGENT_STEPS) -> dict[str, Any]:
    """Every condition for every agent, each at the time it joins, as a JSON-ready mapping.

    ``max_agent_steps`` bounds the simulation needed to reach later entries.
    """
    world = World(s)
    agents: list[dict[str, Any]] = []
    run_conditions: list[dict[str, Any]] = []
    not_evaluated: list[dict[str, Any]] = []
    entering: dict[float, list[int]] = {}
    for e in sorted(s.events, key=lambda e: e.time):
        if e.add is not None:
            # the world applies an event at the first step time >= its time - 1e-12
            entering.setdefault(0.0 if e.time <= 1e-12 else e.time, []).append(e.add.id)
    used = 0
    run_conditions += _paper_setting(s) + _backup_reach(s)
    try:
        world.start()  # the graph the run would start with
    except _Stop as stop:
        run_conditions.append(_stopped(stop, world.t, "its first graph"))
        not_evaluated += [{"id": a.id, "reason": f"the run stops at t = {world.t:.6g} s,"
                           " before it has a graph"} for a in s.all_agents]
        return _report(s, agents, run_conditions, not_evaluated, used, max_agent_steps, world.t)
    _evaluate(world, s, [a.id for a in s.agents], agents, not_evaluated, entered=False)
    _evaluate(world, s, entering.pop(0.0, []), agents, not_evaluated, entered=True)
    for t_entry, ids in entering.items():
        later = [i for t, group in entering.items() if t >= t_entry for i in group]
        n = max(0, math.ceil((t_entry - world.t - 1e-12) / s.dt))
        cost = n * int(np.count_nonzero(world.present))
        if used + cost > max_agent_steps:
            not_evaluated += [{"id": i, "reason": f"its entry at t = {t_entry:.6g} s would"
                               f" take the check past its bound of {max_agent_steps}"
                               f" simulated agent-steps ({used} used, {cost} more needed)"}
                              for i in later]
            break
        try:
            while world.t + 1e-12 < t_entry:
                world.step()
        except _Stop as stop:
            run_conditions.append(_stopped(stop, world.t, f"the entry at t = {t_entry:.6g} s"))
            not_evaluated += [{"id": i, "reason": f"the run stops at t = {world.t:.6g} s,"
                               " before this agent is evaluated"} for i in later]
            break
        finally:
            used += cost
        _evaluate(world, s, ids, agents, not_evaluated, entered=True)
    return _report(s, agents, run_conditions, not_evaluated, used, max_agent_steps, world.t)


def _paper_setting(s: Scenario) -> list[dict[str, Any]]:
    """The theorems' setting (issue 15's features and issue 14's filter are outside it):
    a stationary target, no obstacles, no delays, ideal actuation, the laws unfiltered.
    Each feature in use is a failed condition, so that `check` never says the theorems
    hold for a scenario they do not cover."""
    outside = []
    if is_moving(s.target):
        outside.append("the target moves (the theorems assume a stationary target)")
    if s.obstacles:
        outside.append(f"{len(s.obstacles)} obstacle(s) (the theorems assume free space)")
    if s.sensor.delay or s.sensor.communication_delay:
        outside.append("measurements are delayed (the theorems assume none)")
    lags = [actuation_of(s.actuation, a) for a in s.all_agents]
    if any(lag > 0 for lag, _ in lags):
        outside.append("turn rates lag (the theorems assume the commanded rate)")
    if any(noise > 0 for _, noise in lags):
        outside.append("speeds are noisy (the theorems assume constant speeds)")
    if any(s.safety_for(a).enabled for a in s.all_agents):
        outside.append("a safety filter changes the commands (the theorems are about the"
                       " laws as published)")
    if not outside:
        return []
    return [_cond("paper_setting", False, "the scenario is within the theorems' setting: "
                  + "; ".join(outside), hint="the conditions below are evaluated as if it"
                  " were; the theorems do not cover this scenario")]


def _backup_reach(s: Scenario) -> list[dict[str, Any]]:
    """Issue 22: the backup barrier certifies a pair only if the filter sees it while
    h >= 0. h >= d - r - 2 (v_i + v_j) / W, so a filter whose view (``safety.range``,
    else the agent's sensing range) reaches r + 2 (v_i + v_j) / W (its speed and the
    fastest other's) sees every pair before h can be negative; with a shorter view a
    pair may enter it uncertified, and the certificate does not hold for it."""
    agents = [a for a in s.all_agents if s.safety_for(a).filter == "backup"]
    if not agents:
        return []
    default = s.sensor.range if s.sensor.range is not None else math.inf
    worst: tuple[float, float, int] | None = None
    for a in agents:
        f = s.safety_for(a)
        w = f.turn_rate or a.max_turn_rate or getattr(s.max_turn_rate, a.role)
        fastest = max((b.speed for b in s.all_agents if b.id != a.id), default=0.0)
        need = backup_reach(a.speed, fastest, w, 2 * s.safety_radius * (1 + f.margin))
        have = s.safety_view(a) or a.sensor_range or default
        if worst is None or have - need < worst[0] - worst[1]:
            worst = (have, need, a.id)
    assert worst is not None
    have, need, aid = worst
    return [_cond("backup_reach", have >= need, "every pair the backup filter must certify"
                  " comes into its view while its h >= 0 (the filter's view >= r + 2 (v_i"
                  " + v_j) / W)", agent=aid, view=have, required=need,
                  hint="a pair entering the view with h < 0 is reported filter_uncertified"
                  " and the certificate does not hold for it; set safety.range: auto (or"
                  " raise W)")]


def _stopped(stop: _Stop, t: float, before: str) -> dict[str, Any]:
    return _cond("run_continues", False, f"the run reaches {before} without stopping (an"
                 " agent entering onto another disk aborts it)", status=stop.status,
                 reason=stop.reason, t=t,
                 hint="move the entering agent at least 2 R_s from every disk present at"
                 " its entry time, or change its entry time")


def _evaluate(world: World, s: Scenario, ids: list[int], agents: list[dict[str, Any]],
              not_evaluated: list[dict[str, Any]], *, entered: bool) -> None:
    for aid in ids:
        c = world.col[aid]
        a = world.agents[c]
        entry: dict[str, Any] = {"id": aid, "role": a.role, "law": a.law,
                                 "out_neighbour": world.graph.out.get(aid),
                                 "evaluated_at": world.t, "entered": entered}
        if a.role == "leader":
            entry["conditions"], entry["interval"] = _leader_conditions(world, s, c)
        else:
            entry["conditions"], entry["local_dynamics"] = _follower_conditions(world, s, c)
            delayed = _delayed(world, s, c, entry["local_dynamics"])
            if delayed is not None:
                entry["delayed_equilibria"] = delayed
                entry["conditions"].append(_delayed_condition(delayed, s))
        agents.append(entry)


def _report(s: Scenario, agents: list[dict[str, Any]], run_conditions: list[dict[str, Any]],
            not_evaluated: list[dict[str, Any]], used: int, bound: int,
            t_end: float) -> dict[str, Any]:
    intervals = {ag["id"]: ag.pop("interval") for ag in agents if "interval" in ag}
    pairs = []
    ids = sorted(i for i, iv in intervals.items() if iv is not None)
    for k, i in enumerate(ids):
        for j in ids[k + 1:]:
            gap = leader.interval_distance(intervals[i], intervals[j])
            pairs.append(_cond(
                f"leader_intervals_{i}_{j}", gap > 2 * s.safety_radius,
                "dist(script-R_i, script-R_j) > 2 R_s (end of Theorem 1)",
                distance=gap, required=2 * s.safety_radius))
    missed = [n for n in not_evaluated if n.setdefault("counted", True)]
    if missed:  # the verdict cannot say that conditions it did not test hold
        run_conditions.append(_cond(
            "every_agent_evaluated", False, "every agent evaluated, at t = 0 or at its entry"
            " (the reasons are listed under NOT EVALUATED)",
            not_evaluated=[n["id"] for n in missed],
            hint=f"the simulation bound is {bound} agent-steps (check_scenario's"
            " max_agent_steps from Python; `circnav check` has no option for it)"
            if any("bound" in n["reason"] for n in missed) else ""))
    tested = [c["holds"] for ag in agents for c in ag["conditions"] if c["counted"]]
    tested += [p["holds"] for p in pairs] + [c["holds"] for c in run_conditions]
    delayed = [ag["delayed_equilibria"] for ag in agents if "delayed_equilibria" in ag]
    extra = {}
    if s.sensor.delay > 0:  # the formation exists only if every pair can rest somewhere
        free = [d["collision_free"] for d in delayed]
        extra["delayed_formation"] = {
            "delay": s.sensor.delay, "pairs": len(delayed),
            "collision_free": (False if False in free else None if None in free or not free
                               else True)}
    return {"scenario": s.name, "all_hold": all(tested), "agents": agents, **extra,
            "leader_pairs": pairs, "run_conditions": run_conditions,
            "not_evaluated": not_evaluated, "simulated_to": t_end,
            "agent_steps_simulated": used, "agent_steps_bound": bound,
            "target": list(target_start(s.target))}


def _leader_conditions(
    world: World, s: Scenario, c: int
) -> tuple[list[dict[str, Any]], tuple[float, float] | None]:
    a = world.agents[c]
    if a.law != "paper":
        return [_cond("law", None, f"law {a.law!r}: no theorem applies")], None
    g = world.gains[c]
    assert isinstance(g, LeaderGains)
    radius = world.radius[a.id]
    x, y = float(world.pos[c][0]), float(world.pos[c][1])
    terms = leader.leader_turn_rate(
        x, y, float(world.gamma[c]), a.speed, target_x=target_start(s.target)[0],
        target_y=target_start(s.target)[1],
        radius=radius, sigma=world.sigma[c], k_r=g.k_r, alpha=g.alpha, k_phi=g.k_phi,
        beta=g.beta, w_limit_fraction=g.w_limit)
    w_raw = g.k_r * abs(terms.eps) ** g.alpha
    conds = [
        _cond("radius", None, f"desired radius R_l (explicit, or {paper_ref('propo:leaders_less')},"
              f" {paper_ref('eq:rule_less')})", radius=radius, r0=terms.r),
        _cond("admissible_radial_speed", w_raw < a.speed,
              f"|w(eps)| < v ({paper_ref('eq:leader_admissible_radial_speed')}); else w"
              " saturates", w=w_raw, v=a.speed,
              hint="start the leader closer to its circle (|eps| < (v/k_r)^(1/alpha) ="
              f" {(a.speed / g.k_r) ** (1 / g.alpha):.4g} m) or lower k_r"),
    ]
    t_phi, _ = leader.finite_time_bounds(terms.phi_tilde, 0.0, k_phi=g.k_phi, beta=g.beta,
                                         k_r=g.k_r, alpha=g.alpha)
    # |eps(T_phi)| <= |eps(0)| + v T_phi, since |r'| <= v before T_phi
    eps_bound = abs(terms.eps) + a.speed * t_phi
    _, t_r = leader.finite_time_bounds(terms.phi_tilde, eps_bound, k_phi=g.k_phi,
                                       beta=g.beta, k_r=g.k_r, alpha=g.alpha)
    interval = leader.radial_interval(terms.r, radius, a.speed, t_phi)
    conds.append(_cond(
        "finite_time_bound", None,
        "T_phi = |phi~|^(1-beta)/(k_phi(1-beta)); eps = 0 by T_phi + T_r (proof of"
        " Theorem 1)", T_phi=t_phi, T_r_bound=t_r, T_total_bound=t_phi + t_r,
        phi_tilde0=terms.phi_tilde))
    conds.append(_cond(
        "radial_interval", None,
        "script-R_l = [min(R, r0 - v T_phi), max(R, r0 + v T_phi)] (Theorem 1); a lower"
        " end <= 0 means the theorem does not keep the leader off the target",
        low=interval[0], high=interval[1]))
    return conds, interval


def _follower_conditions(world: World, s: Scenario,
                         c: int) -> tuple[list[dict[str, Any]], dict[str, Any] | None]:
    a = world.agents[c]
    graph = world.graph
    path = graph.root.get(a.id)
    conds = [_cond("path_to_leader", path is not None,
                   f"a directed path to a leader ({paper_ref('assump:infor_flow')})",
                   leader=path, reason=graph.no_path.get(a.id, ""))]
    if a.law != "paper":
        return conds + [_cond("law", None, f"law {a.law!r}: no theorem applies")], None
    j_id = graph.out.get(a.id)
    if j_id is None:
        return conds + [_cond("out_neighbour", False, "no out-neighbour sensed",
                              hint="start it within sensing range of another agent")], None
    j = world.col[j_id]
    g = world.gains[c]
    assert isinstance(g, FollowerGains)
    sigma = world.follower_sigma(a.id)
    v_i, v_j = float(world.speed[c]), float(world.speed[j])
    rho = v_i / v_j
    derived = follower.derived_e2_bar(rho, g.e1_bar, sigma)
    e2_bar = derived if g.e2_bar is None else g.e2_bar
    consistent = abs(wrap(e2_bar - derived)) < _E2_TOLERANCE
    gamma_i, gamma_j = float(world.gamma[c]), float(world.gamma[j])
    dx, dy = (float(world.pos[j][k] - world.pos[c][k]) for k in (0, 1))
    r_ij = math.hypot(dx, dy)
    lam = math.atan2(dy, dx)
    alpha_ij = 2.0 * math.asin(min(1.0, s.safety_radius / r_ij)) if r_ij > 0 else math.pi
    terms = follower.follower_turn_rate(
        gamma_i, v_i, gamma_j=gamma_j, speed_j=v_j, gamma_j_dot=0.0, r_ij=r_ij,
        lambda_ij=lam, e1_bar=g.e1_bar, e2_bar=e2_bar, mu=g.mu, kappa=g.kappa, eta=g.eta)
    a_star = follower.A_star(e2_bar, g.mu, g.eta)
    inside = follower.in_admissible_set(terms.z1, terms.z2, e2_bar=e2_bar, mu=g.mu,
                                        eta=g.eta, oplus=g.oplus)
    kin = follower.alpha_bar_kinematic(v_i, v_j)
    geo = follower.alpha_bar_geometric(alpha_ij)
    radius_j = world.desired_radii()[0].get(j_id, math.nan)
    r_star = follower.equilibrium_distance(rho, g.e1_bar, radius_j) if math.isfinite(
        radius_j) else math.nan
    v_eq = follower.lyapunov(0.0, e2_bar, e2_bar=e2_bar, mu=g.mu, eta=g.eta)
    shifts = HeadingShifts(terms.z1, terms.z2, e2_bar, g)
    eq21, eq23 = paper_ref("eq:alpha_bar_combined"), paper_ref("eq:symmetric_eta_condition")
    conds += [
        _cond("e2_bar_consistent", consistent,
              "e2_bar agrees with the equilibrium geometry of"
              f" {paper_ref('lemm:unique_equilibrium')} (SPEC 5)"
              + (" (derived)" if g.e2_bar is None else " (set by the scenario)"),
              e2_bar=e2_bar, derived=derived, e1_bar=g.e1_bar, rho=rho, sigma=sigma,
              hint=f"remove e2_bar from the gains (it is derived) or set it to {derived:.6g}"),
        _cond("e2_bar_below_eta", abs(e2_bar) < g.eta, f"|e2_bar| < eta ({eq23})",
              e2_bar=e2_bar, eta=g.eta, hint=lambda: eta_hint(e2_bar, geo)),
        _cond("eta_below_alpha_bar_kinematic", g.eta < kin,
              "eta < arccos(v_j/v_i) when v_i > v_j (no limit otherwise), the definition in"
              f" the text before {eq21}. Not counted: {eq21} supersedes it, its derivation"
              " has the worst case backwards, and with v_i > v_j it is infeasible together"
              " with |e2_bar| < eta for the paper's speeds (docs/conditions.md)",
              counted=False, eta=g.eta, alpha_bar=kin),
        _cond("eta_below_alpha_bar_geometric", g.eta < geo,
              f"eta < min(alpha_ij, pi/3) ({eq21}, {eq23})", eta=g.eta, alpha_bar=geo,
              alpha_ij=alpha_ij, hint=lambda: eta_hint(e2_bar, geo, s.safety_radius, r_ij)),
        _cond("z2_inside_barrier", abs(terms.z2) < g.eta,
              f"|z2| = |e2| < eta (the domain of {paper_ref('eq:symmetric_domain')})",
              z2=terms.z2, eta=g.eta, hint=lambda: shifts.hint(gamma_i)
              + (f"; or raise eta above {abs(terms.z2):.4g} (below alpha_bar = {geo:.4g})"
                 if abs(terms.z2) < geo else "")),
        _cond("in_admissible_set", inside,
              f"z in script-A_i ({paper_ref('eq:A_admissible_symmetric')}): |z2| < eta and"
              " |A - A*| <= |A*|/oplus", A=terms.A, A_star=a_star, oplus=g.oplus, z1=terms.z1,
              hint=lambda: shifts.hint(gamma_i) + oplus_hint(terms.A, a_star)),
        _cond("equilibrium_distance", r_star > 2 * s.safety_radius,
              "r*_ij = |1 - rho e^{-i e1_bar}| R_j > 2 R_s (required before"
              f" {paper_ref('eq:design_interval_refined')})", r_star=r_star,
              required=2 * s.safety_radius, radius_j=radius_j,
              hint="change e1_bar: r* grows with |1 - rho e^{-i e1_bar}|"),
        _cond("lyapunov_above_equilibrium",
              None if not math.isfinite(terms.V + v_eq) else terms.V >= v_eq,
              ("" if math.isfinite(terms.V + v_eq) else "not tested: V is not defined outside"
               " the barrier |z2| < eta. ")
              + f"V >= V(equilibrium) ({paper_ref('eq:Vi_candidate_symmetric')}). Not counted:"
              " not a hypothesis of Theorem 2 but a necessary condition for its conclusion:"
              f" V' = -kappa (z1^2 + zeta2^2) <= 0 ({paper_ref('eq:Vdot_symmetric_negative')})"
              " never lets V rise back, so a start below V(equilibrium) cannot converge"
              " (docs/reproduction.md, finding 1)", counted=False, V=terms.V, V_eq=v_eq,
              margin=terms.V - v_eq, hint=lambda: shifts.hint(gamma_i, above=v_eq)),
    ]
    if not math.isfinite(radius_j):
        return conds + [_cond("local_dynamics", None, "not analysed: the out-neighbour has no"
                              " desired radius (no path to a leader with one), so its steady"
                              " turn rate is unknown")], None
    local = _local(v_i, v_j, radius_j, sigma, e2_bar, a_star, g, consistent)
    return conds + [_local_condition(local)], local


def _delayed(world: World, s: Scenario, c: int,
             local: dict[str, Any] | None) -> dict[str, Any] | None:
    """With ``sensor.delay``: the pair's delayed step fixed points (issue 21), as JSON;
    None without a delay or without a formation to start from (no local analysis)."""
    if s.sensor.delay <= 0 or local is None:
        return None
    a = world.agents[c]
    g = world.gains[c]
    assert isinstance(g, FollowerGains)
    j_id = world.graph.out.get(a.id)
    if j_id is None:
        return None
    j = world.col[j_id]
    sigma = world.follower_sigma(a.id)
    v_i, v_j = float(world.speed[c]), float(world.speed[j])
    e2_bar = follower.derived_e2_bar(v_i / v_j, g.e1_bar, sigma) if g.e2_bar is None \
        else g.e2_bar
    radius_j = world.desired_radii()[0][j_id]
    eq = equilibrium.pair_equilibrium(v_i, v_j, radius_j, sigma, g.e1_bar, e2_bar)
    found = delayed_equilibria(eq, mu=g.mu, kappa=g.kappa, eta=g.eta, dt=s.dt,
                               delay=s.sensor.delay, safety_radius=s.safety_radius)
    return _json_clean(found.as_dict())


def _delayed_condition(d: dict[str, Any], s: Scenario) -> dict[str, Any]:
    words = {True: "stable", False: "unstable", None: "stability not computed"}
    points = ", ".join(f"{p['distance']:.3g} m ({words[p['stable']]})"
                       for p in d["points"]) or "none"
    return _cond("delayed_formation", d["collision_free"],
                 f"with sensor.delay = {s.sensor.delay:g} s the delayed step has a stable fixed"
                 f" point with the pair more than 2 R_s = {2 * s.safety_radius:g} m apart"
                 f" (docs/convergence.md); fixed points within the barrier: {points}. Not"
                 " counted: the delay is outside the paper's setting", counted=False,
                 delay=d["delay"], points=len(d["points"]))


def _local(v_i: float, v_j: float, radius_j: float, sigma: int, e2_bar: float,
           a_star: float, g: FollowerGains, consistent: bool) -> dict[str, Any]:
    """The pair's Jacobian at its formation, as JSON (see
    :mod:`circnav_phys.analysis.equilibrium`)."""
    eq = equilibrium.pair_equilibrium(v_i, v_j, radius_j, sigma, g.e1_bar, e2_bar)
    law = equilibrium.paper_law(eq, mu=g.mu, kappa=g.kappa, eta=g.eta)
    ld = equilibrium.local_dynamics(eq, law, eta=g.eta, a_star=a_star)
    analytic = None
    difference = math.nan
    centre = math.nan
    if ld.jacobian is not None and consistent and a_star != 0.0:
        ja = equilibrium.jacobian_analytic(eq)
        analytic = ja.tolist()
        difference = float(np.max(np.abs(ld.jacobian - ja)))
        centre = equilibrium.centre_coefficient_analytic(eq, mu=g.mu, kappa=g.kappa, eta=g.eta)
    side = ""
    if math.isfinite(ld.centre_coefficient) and ld.centre_coefficient != 0.0:
        side = "zeta2 > 0" if ld.centre_coefficient < 0 else "zeta2 < 0"
    return _json_clean({
        "state": "(x, y, e1): follower relative to its out-neighbour in the frame moving and"
                 " turning with it (x along its velocity), and e1 = gamma_j - gamma_i",
        "omega": eq.omega, "r_star": eq.r_star, "equilibrium": list(eq.state),
        "verdict": ld.verdict, "note": ld.note,
        "eigenvalues": None if ld.eigenvalues is None else [
            [float(e.real), float(e.imag)] for e in ld.eigenvalues],
        "zero_tolerance": ld.zero_tolerance,
        "jacobian": None if ld.jacobian is None else ld.jacobian.tolist(),
        "jacobian_analytic": analytic, "fd_minus_analytic": difference,
        "fd_error_estimate": ld.fd_error, "fd_steps": list(ld.steps),
        "residual": ld.residual, "centre_coefficient": ld.centre_coefficient,
        "centre_coefficient_analytic": centre, "converges_from": side,
    })


def _local_condition(local: dict[str, Any]) -> dict[str, Any]:
    detail = ("Jacobian of the pair's error dynamics at the formation, in the frame turning"
              " with the out-neighbour (central differences of the law, eq. (30); |Re| <="
              " zero_tolerance counts as 0)")
    if local["verdict"] == "non-hyperbolic" and local["converges_from"]:
        detail += (f"; one eigenvalue is 0: to second order zeta2' = a zeta2^2 on the centre"
                   f" manifold, so it converges only from {local['converges_from']} (V above"
                   " V(equilibrium)), algebraically, and leaves from the other side")
    elif local["note"]:
        detail += f"; {local['note']}"
    return _cond("local_dynamics", None, detail, verdict=local["verdict"],
                 eigenvalues=local["eigenvalues"], zero_tolerance=local["zero_tolerance"],
                 a=local["centre_coefficient"])
