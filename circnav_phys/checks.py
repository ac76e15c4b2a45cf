"""The theorems' conditions at t = 0, per agent (``circnav check``).

Each condition is reported with its values and whether it holds; nothing here changes
a run. Leaders (Theorem thm:leader_guidance, SPEC 3): |w| < v at t = 0, the finite-time
bounds, and leader-leader radial-interval separation. Followers (Theorem
thm:main_guidance, SPEC 5): e2_bar consistency with the equilibrium geometry,
|e2_bar| < eta, eta against both of the paper's alpha_bar definitions, z(0) in the
admissible set script-A_i, r*_ij > 2 R_s, and a directed path to a leader
(Assumption assump:infor_flow). The out-neighbours are those the run would pick at
t = 0 (the world's own graph rule).
"""

from __future__ import annotations

import math
from typing import Any

from . import follower, leader
from .angles import wrap
from .scenario import FollowerGains, LeaderGains, Scenario
from .world import World

__all__ = ["check_scenario", "format_report"]

#: |given e2_bar - derived e2_bar| below this (rad) counts as consistent.
_E2_TOLERANCE = 1e-6


def _cond(name: str, holds: bool | None, detail: str, *, counted: bool = True,
          **values: Any) -> dict[str, Any]:
    """One condition. ``holds`` None marks information that is not a pass/fail test;
    ``counted`` False marks a test that is reported but not part of ``all_hold``."""
    clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
             for k, v in values.items()}
    return {"name": name, "holds": holds, "counted": counted and holds is not None,
            "detail": detail, "values": clean}


def check_scenario(s: Scenario) -> dict[str, Any]:
    """Every condition for every initial agent, as a JSON-ready mapping."""
    world = World(s)
    world.start()  # the graph the run would start with
    graph = world.graph
    agents: list[dict[str, Any]] = []
    leader_intervals: dict[int, tuple[float, float]] = {}
    tx, ty = s.target
    for a in s.agents:
        c = world.col[a.id]
        if a.role == "leader":
            conds, interval = _leader_conditions(world, c)
            if interval is not None:
                leader_intervals[a.id] = interval
        else:
            conds = _follower_conditions(world, c)
        agents.append({"id": a.id, "role": a.role, "law": a.law,
                       "out_neighbour": graph.out.get(a.id), "conditions": conds})
    pairs = []
    ids = sorted(leader_intervals)
    for k, i in enumerate(ids):
        for j in ids[k + 1:]:
            gap = leader.interval_distance(leader_intervals[i], leader_intervals[j])
            pairs.append(_cond(
                f"leader_intervals_{i}_{j}", gap > 2 * s.safety_radius,
                "dist(script-R_i, script-R_j) > 2 R_s (end of Theorem 1)",
                distance=gap, required=2 * s.safety_radius))
    tested = [c["holds"] for ag in agents for c in ag["conditions"] if c["counted"]]
    tested += [p["holds"] for p in pairs]
    all_hold = all(tested)
    return {"scenario": s.name, "all_hold": all_hold, "agents": agents,
            "leader_pairs": pairs, "target": [tx, ty]}


def _leader_conditions(
    world: World, c: int
) -> tuple[list[dict[str, Any]], tuple[float, float] | None]:
    a = world.agents[c]
    s = world.scenario
    if a.law != "paper":
        return [_cond("law", None, f"law {a.law!r}: no theorem applies")], None
    g = world.gains[c]
    assert isinstance(g, LeaderGains)
    radius = world.radius[a.id]
    terms = leader.leader_turn_rate(
        a.position[0], a.position[1], a.heading, a.speed, target_x=s.target[0],
        target_y=s.target[1], radius=radius, sigma=world.sigma[c], k_r=g.k_r, alpha=g.alpha,
        k_phi=g.k_phi, beta=g.beta, w_limit_fraction=g.w_limit)
    w_raw = g.k_r * abs(terms.eps) ** g.alpha
    conds = [
        _cond("radius", None, "desired radius R_l (explicit, or Proposition 1)",
              radius=radius, r0=terms.r),
        _cond("admissible_radial_speed", w_raw < a.speed,
              "|w(eps(0))| < v (eq:leader_admissible_radial_speed); else w saturates",
              w=w_raw, v=a.speed),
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
        "T_phi = |phi~(0)|^(1-beta)/(k_phi(1-beta)); eps = 0 by T_phi + T_r",
        T_phi=t_phi, T_r_bound=t_r, T_total_bound=t_phi + t_r, phi_tilde0=terms.phi_tilde))
    conds.append(_cond(
        "radial_interval", None,
        "script-R_l = [min(R, r0 - v T_phi), max(R, r0 + v T_phi)]; a lower end <= 0"
        " means the theorem does not keep the leader off the target",
        low=interval[0], high=interval[1]))
    return conds, interval


def _follower_conditions(world: World, c: int) -> list[dict[str, Any]]:
    a = world.agents[c]
    s = world.scenario
    graph = world.graph
    path = graph.root.get(a.id)
    conds = [_cond("path_to_leader", path is not None,
                   "a directed path to a leader (Assumption 1)",
                   leader=path, reason=graph.no_path.get(a.id, ""))]
    if a.law != "paper":
        return conds + [_cond("law", None, f"law {a.law!r}: no theorem applies")]
    j_id = graph.out.get(a.id)
    if j_id is None:
        return conds + [_cond("out_neighbour", False, "no out-neighbour sensed at t = 0")]
    j = world.col[j_id]
    b = world.agents[j]
    g = world.gains[c]
    assert isinstance(g, FollowerGains)
    sigma = world.follower_sigma(a.id)
    rho = a.speed / b.speed
    derived = follower.derived_e2_bar(rho, g.e1_bar, sigma)
    e2_bar = derived if g.e2_bar is None else g.e2_bar
    consistent = abs(wrap(e2_bar - derived)) < _E2_TOLERANCE
    dx, dy = b.position[0] - a.position[0], b.position[1] - a.position[1]
    r_ij = math.hypot(dx, dy)
    lam = math.atan2(dy, dx)
    alpha_ij = 2.0 * math.asin(min(1.0, s.safety_radius / r_ij))
    terms = follower.follower_turn_rate(
        a.heading, a.speed, gamma_j=b.heading, speed_j=b.speed, gamma_j_dot=0.0, r_ij=r_ij,
        lambda_ij=lam, e1_bar=g.e1_bar, e2_bar=e2_bar, mu=g.mu, kappa=g.kappa, eta=g.eta)
    a_star = follower.A_star(e2_bar, g.mu, g.eta)
    inside = follower.in_admissible_set(terms.z1, terms.z2, e2_bar=e2_bar, mu=g.mu,
                                        eta=g.eta, oplus=g.oplus)
    kin = follower.alpha_bar_kinematic(a.speed, b.speed)
    geo = follower.alpha_bar_geometric(alpha_ij)
    radius_j = world.desired_radii()[0].get(j_id, math.nan)
    r_star = follower.equilibrium_distance(rho, g.e1_bar, radius_j) if math.isfinite(
        radius_j) else math.nan
    conds += [
        _cond("e2_bar_consistent", consistent,
              "e2_bar agrees with the equilibrium geometry of Lemma 1 (SPEC 5)"
              + (" (derived)" if g.e2_bar is None else " (set by the scenario)"),
              e2_bar=e2_bar, derived=derived, e1_bar=g.e1_bar, rho=rho, sigma=sigma),
        _cond("e2_bar_below_eta", abs(e2_bar) < g.eta, "|e2_bar| < eta"
              " (eq:symmetric_eta_condition)", e2_bar=e2_bar, eta=g.eta),
        _cond("eta_below_alpha_bar_kinematic", g.eta < kin,
              "eta < arccos(v_j/v_i) when v_i > v_j (no limit otherwise). Reported, not"
              " counted: eq:alpha_bar_combined supersedes it, its derivation has the"
              " worst case backwards, and with v_i > v_j it is infeasible together with"
              " |e2_bar| < eta for the paper's speeds (docs/conditions.md)",
              counted=False, eta=g.eta, alpha_bar=kin),
        _cond("eta_below_alpha_bar_geometric", g.eta < geo,
              "eta < min(alpha_ij(0), pi/3) (eq:alpha_bar_combined)",
              eta=g.eta, alpha_bar=geo, alpha_ij=alpha_ij),
        _cond("z2_inside_barrier", abs(terms.z2) < g.eta, "|z2(0)| = |e2(0)| < eta",
              z2=terms.z2, eta=g.eta),
        _cond("in_admissible_set", inside,
              "z(0) in script-A_i: |z2| < eta and |A - A*| <= |A*|/oplus",
              A=terms.A, A_star=a_star, oplus=g.oplus, z1=terms.z1),
        _cond("equilibrium_distance", r_star > 2 * s.safety_radius,
              "r*_ij = |1 - rho e^{-i e1_bar}| R_j > 2 R_s", r_star=r_star,
              required=2 * s.safety_radius, radius_j=radius_j),
    ]
    return conds


def format_report(report: dict[str, Any]) -> str:
    """Human-readable form of :func:`check_scenario`'s report."""
    mark = {True: "pass", False: "FAIL", None: "info"}
    uncounted = {True: "pass*", False: "fail*", None: "info"}
    lines = [f"scenario {report['scenario']}: "
             + ("all conditions hold" if report["all_hold"] else "SOME CONDITIONS FAIL")]
    for ag in report["agents"]:
        out = ag["out_neighbour"]
        follows = f", follows {out}" if out is not None else ""
        lines.append(f"agent {ag['id']} ({ag['role']}, law {ag['law']}{follows})")
        for cond in ag["conditions"]:
            values = ", ".join(f"{k}={_fmt(v)}" for k, v in cond["values"].items())
            tag = (mark if cond["counted"] or cond["holds"] is None else uncounted)[
                cond["holds"]]
            lines.append(f"  [{tag}] {cond['name']}: {values}")
            lines.append(f"         {cond['detail']}")
    for cond in report["leader_pairs"]:
        values = ", ".join(f"{k}={_fmt(v)}" for k, v in cond["values"].items())
        lines.append(f"  [{mark[cond['holds']]}] {cond['name']}: {values}")
    lines.append("(* reported, not counted in the verdict; see the condition's note)")
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "none" if v is None else str(v)
