"""Which evidence a verdict rests on, for every configuration (issue 21, part 2).

The claims: the Euler step's fixed-point boundary is called ``exact`` only in the setting
it models (per-step exact sensing, a fixed target, the paper's laws or constant_turn, no
filter, nothing commanded from outside); where it is an approximation the evidence and
every sentence that uses it say so; where it does not describe the step (a communication
delay alone, a safety filter, a moving target, another law, turn rates commanded from
outside) it is not used, and a converging run's text says what was used instead; with a
sensing delay the delayed step's fixed points are. docs/convergence.md's table has one row
per configuration, and each row's ``boundary_model`` is what the code writes.

The pair: Table 1's follower 2 behind a leader turning at exactly 3.5 rad/s, started at
the Euler step's stable fixed point, where it stays (test_convergence): converging in the
paper's setting, so a configuration that keeps it there shows its converging text.
"""

from __future__ import annotations

import cmath
import copy
import math
import re
from typing import Any

import pytest

from circnav_phys import World, simulate
from circnav_phys.analysis.convergence import Tolerances, judge
from circnav_phys.analysis.step_equilibrium import step_p
from circnav_phys.laws import follower
from circnav_phys.laws.registry import Objective, register_law, unregister_law
from circnav_phys.scenario.model import scenario_from_mapping
from tests.analysis.test_convergence import DT, GAINS, OMEGA, RADIUS, V_I, V_J, _pair
from tests.paths import ROOT

DOC = ROOT / "docs" / "convergence.md"


def _pair_mapping(e1: float | None = None, duration: float = 6.0) -> dict[str, Any]:
    eq, fp = _pair()
    e1 = fp.states[0][2] if e1 is None else e1  # the stable fixed point
    gamma_j = math.pi / 2
    p_i = complex(RADIUS, 0.0) + cmath.exp(1j * gamma_j) * step_p(eq, e1, DT)
    return {
        "name": "pair", "duration": duration, "dt": DT, "topology": "static",
        "sensor": {"model": "ideal"}, "follower_gains": GAINS,
        "recording": {"keep": "summary", "tail": duration, "tail_every": 0.1},
        "agents": [
            {"id": 1, "role": "leader", "position": [RADIUS, 0.0], "speed": V_J,
             "heading": gamma_j, "radius": RADIUS, "direction": "ccw",
             "law": "constant_turn", "turn_rate": OMEGA},
            {"id": 2, "role": "follower", "position": [p_i.real, p_i.imag], "speed": V_I,
             "heading": gamma_j - e1}]}


def _with(changes: dict[str, Any], base: dict[str, Any] | None = None) -> dict[str, Any]:
    data = copy.deepcopy(base or _pair_mapping())
    for key, value in changes.items():
        if key == "leader":
            data["agents"][0].update(value)
        elif isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return data


#: docs/convergence.md's rows of pair evidence (the table's first cell, up to its first
#: " (") -> the change to the pair that has that configuration, and the start of
#: ``boundary_model`` the code must write there.
CONFIGS: dict[str, tuple[dict[str, Any], str]] = {
    "the paper's setting": ({}, "exact"),
    "`sensor.delay` > 0": ({"sensor": {"delay": 0.001}}, "delayed step (sensor.delay = "),
    "`sensor.communication_delay` alone": (
        {"sensor": {"communication_delay": 0.001}}, "not used: sensor.communication_delay"),
    "a safety filter on any agent": ({"safety": {"filter": "cbf"}},
                                     "not used: a safety filter"),
    "a safety filter that changed no command in the run": (
        {"safety": {"filter": "backup", "turn_rate": 10.0}}, "exact"),
    "a moving target": ({"target": {"motion": "linear", "start": [0.0, 0.0], "speed": 0.5,
                                    "heading": 0.3}}, "not used: a moving target"),
    "any agent under another law": ({"leader": {"law": "orbit_h21c"}},
                                    "not used: law 'orbit_h21c'"),
    "a leader under another law whose objective states its turn rate": (
        {"leader": {"law": "gvf_circle", "turn_rate": None}}, "exact"),
    "turn rates commanded from outside": ({}, "not used: turn rates commanded from outside"),
    "gains changed between steps": ({}, "not used: gains changed between steps"),
    "a turn-rate lag": ({"actuation": {"turn_lag": 0.005}}, "approximate: turn-rate lag"),
    "speed noise": ({"actuation": {"speed_noise": 1e-6}}, "approximate: speed noise"),
    "`sensor.period` > 0": ({"sensor": {"period": 0.002}}, "approximate: sensor.period"),
    "sensor noise": ({"sensor": {"model": "raycast", "bearing_noise": 1e-7}},
                     "approximate: sensor noise"),
    "`neighbour_rate: estimate`": ({"sensor": {"neighbour_rate": "estimate"}},
                                   "approximate: neighbour_rate estimate"),
    "obstacles": ({"obstacles": [{"shape": "circle", "centre": [200.0, 200.0],
                                  "radius": 1.0}]}, "approximate: obstacles"),
}


#: Rows whose model is the Euler step's boundary as it is (the paper's setting, and a
#: leader whose law states the turn rate the followers track).
EXACT = ("the paper's setting", "a leader under another law whose objective states its turn rate",
         "a safety filter that changed no command in the run")


def orbit(me: Any, seen: Any, params: Any) -> float:
    """A user's leader law: turn at the agent's ``turn_rate`` (a scripted orbit)."""
    return float(params.turn_rate)


def _stated(agent: Any, params: Any, scenario: Any) -> Objective:
    """The orbit's objective, stating the turn rate it holds."""
    return Objective(agent.speed / abs(params.turn_rate), params.turn_rate)


@pytest.fixture(autouse=True)
def user_laws():
    """orbit_h21c states no objective (a leader with ``radius`` is judged on it, its turn
    rate on nothing); orbit_h21c_stated states the rate it turns at."""
    register_law("orbit_h21c", orbit)
    register_law("orbit_h21c_stated", orbit, objective=_stated)
    yield
    unregister_law("orbit_h21c")
    unregister_law("orbit_h21c_stated")


def _judged(name: str, base: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
    """The pair with ``name``'s configuration: (the follower's judgement, summary.json's
    convergence)."""
    changes, _ = CONFIGS[name]
    data = _with(changes, base)
    if name == "turn rates commanded from outside":
        world = World(data)
        while not world.done:  # the leader commanded its own constant turn
            world.step(100, commands={1: OMEGA})
        convergence = world.result().summary["convergence"]
        return convergence["agents"]["2"], convergence
    if name == "gains changed between steps":
        world = World(data)
        world.step(100)
        world.set_gains(2, kappa=2.5)  # the follower's, from 0.1 s on
        while not world.done:
            world.step(100)
        convergence = world.result().summary["convergence"]
        return convergence["agents"]["2"], convergence
    s = scenario_from_mapping(data)
    c = judge(simulate(s), s)
    as_dict = c.as_dict(s.dt)
    return as_dict["agents"]["2"], as_dict


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_evidence_names_its_model_and_only_the_papers_setting_is_exact(name):
    follower, convergence = _judged(name)
    _, prefix = CONFIGS[name]
    model = follower["boundary_model"]
    assert model.startswith(prefix), model
    if name not in EXACT:
        assert "exact" not in model
    if model.startswith(("not used", "delayed")):
        assert follower["boundary"] is None  # the Euler step's boundary is not used
    else:
        assert follower["boundary"] < 0
    if convergence["verdict"] == "converging" and prefix != "exact":
        # the one line says what the judgement rested on
        assert prefix.split(" (")[0] in convergence["text"], convergence["text"]


def test_configurations_that_keep_the_pair_at_rest_say_so_in_the_converging_line():
    """The opposite cases of the text check above are exercised: the pair stays at its
    fixed point with a lag from its first command, a far obstacle and commands equal to
    the leader's own law, and each converging line names the model it used."""
    for name, words in [("the paper's setting", "V above the step's boundary"),
                        ("a turn-rate lag", "(approximate: turn-rate lag"),
                        ("obstacles", "(approximate: obstacles"),
                        ("turn rates commanded from outside",
                         "the step's boundary: not used: turn rates commanded from outside")]:
        _, convergence = _judged(name)
        assert convergence["verdict"] == "converging", (name, convergence["text"])
        assert words in convergence["text"], convergence["text"]
    _, plain = _judged("the paper's setting")
    assert "approximate" not in plain["text"] and "not used" not in plain["text"]


def test_a_margin_below_an_approximate_boundary_says_it_is_approximate():
    _, fp = _pair()
    e_s, e_u = fp.states[0][2], fp.states[1][2]
    below = _pair_mapping(e_u - 0.3 * (e_s - e_u), duration=10.0)
    follower, convergence = _judged("a turn-rate lag", below)
    assert follower["verdict"] == "slow_escape"
    reason = next(w for w in follower["reasons"] if "below the step's boundary" in w)
    assert "(approximate: turn-rate lag" in reason
    # the opposite: in the paper's setting the same start's reason does not say it
    exact, _ = _judged("the paper's setting", below)
    assert not any("approximate" in w for w in exact["reasons"])


def _doc_rows() -> list[list[str]]:
    text = DOC.read_text()
    section = text[text.index("## Which evidence each verdict rests on"):]
    section = section[:section.index("\n## ", 3)]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ")][2:]  # after the head
    return [[c.strip() for c in re.split(r"(?<!\\)\|", ln)[1:-1]] for ln in rows]


def test_the_docs_table_has_a_row_per_configuration_as_the_code_words_it():
    rows = {cells[0].split(" (")[0]: cells for cells in _doc_rows()}
    pair_rows = {k: v for k, v in rows.items() if k in CONFIGS}
    assert set(pair_rows) == set(CONFIGS), sorted(set(rows) ^ set(CONFIGS))
    for name, cells in pair_rows.items():
        quoted = re.findall(r"`([^`]*)`", cells[-1])
        assert quoted, cells
        _, prefix = CONFIGS[name]
        words = quoted[0].split("...")[0].rstrip()  # "..." stands for the details
        assert words and (prefix.startswith(words) or words.startswith(prefix)), (name, words)


def test_a_filter_that_changed_no_command_is_judged_as_the_law_it_left_alone():
    """A filter that never changed a command (``safety.active_steps`` 0) leaves the law's
    own run bit for bit, so the Euler step's boundary applies. Before, any filter set the
    boundary aside, and the same trajectory was converging with the filter and a slow
    escape without it: 37 of the 112 basin starts the backup filter "added" to the
    literal law's converging runs (docs/safety.md), sample 17 among them. The control: a
    filter that does change commands still sets the boundary aside."""
    idle = {"safety": {"filter": "backup", "turn_rate": 10.0}}
    follower, c = _follower(_with(idle, _below_boundary({})))
    paper, _ = _follower(_below_boundary({}))
    assert follower["boundary_model"] == "exact", follower["boundary_model"]
    assert follower["verdict"] == paper["verdict"] == "slow_escape", c["text"]
    assert follower["margin"] == paper["margin"] and follower["boundary"] == paper["boundary"]
    acting, _ = _follower(_with({"safety": {"filter": "cbf"}}, _below_boundary({})))
    assert acting["boundary_model"].startswith("not used: a safety filter")

    from circnav_phys.sweep import load_sweep
    from circnav_phys.sweep.sample import sample_scenario

    data = sample_scenario(load_sweep(ROOT / "scenarios" / "sweeps" / "case1_basin.yaml"), 17)
    data["max_turn_rate"] = {"leader": 10.0, "follower": 10.0}
    runs = {}
    for name, safety in [("literal", {"filter": "none"}),
                         ("backup", {"filter": "backup", "share": "half", "turn_rate": 10.0,
                                     "range": "auto"})]:
        s = scenario_from_mapping({**data, "safety": safety})
        r = simulate(s)
        runs[name] = (r.safety.get("active_steps", 0), judge(r, s, CASE1).verdict)
    assert runs == {"literal": (0, "slow_escape"), "backup": (0, "slow_escape")}


# ----------------------------------------------- leaders whose law states its turn rate


def _below_boundary(leader: dict[str, Any], duration: float = 10.0) -> dict[str, Any]:
    """The pair started below the Euler step's boundary (it leaves slowly: still within
    tolerance at 10 s), its leader changed by ``leader``."""
    _, fp = _pair()
    e_s, e_u = fp.states[0][2], fp.states[1][2]
    return _with({"leader": leader}, _pair_mapping(e_u - 0.3 * (e_s - e_u), duration))


#: Case 1's sweep tolerances (scenarios/sweeps/case1_basin.yaml): the vector-field
#: leaders at 28 m/s on 8 m settle 5.6 and 6.2 cm out, turning 0.024 and 0.027 rad/s
#: slower than v / R (their own Euler-step offset), outside the default 0.05 m, 0.01 rad/s.
CASE1 = Tolerances(radius=0.5, turn_rate=0.05)


def _follower(data: dict[str, Any], tolerances: Tolerances = CASE1
              ) -> tuple[dict[str, Any], dict[str, Any]]:
    s = scenario_from_mapping(data)
    c = judge(simulate(s), s, tolerances).as_dict(s.dt)
    return c["agents"]["2"], c


@pytest.mark.parametrize("law", ["gvf_circle", "lgvf"])
def test_a_pair_below_the_boundary_escapes_under_a_leader_that_states_its_turn_rate(law):
    """gvf_circle and lgvf state their objective, the circle at sigma v / R: the judgement
    holds the leader to that rate, so the follower tracks it as it tracks the paper's
    leader, and the Euler step's boundary applies (before: "not used", and this start
    was called converging). The opposite: the start at the stable fixed point stays
    converging under the same leader."""
    follower, c = _follower(_below_boundary({"law": law, "turn_rate": None}))
    assert follower["boundary_model"] == "exact"
    assert follower["verdict"] == "slow_escape", c["text"]
    assert any("below the step's boundary" in w for w in follower["reasons"])
    assert follower["margin"] < follower["boundary"] < 0
    assert c["agents"]["1"]["turn_rate_error"]["within"]  # the leader holds its rate
    # the same start under the constant-turn leader (the paper's setting) has the same
    # verdict and, to 5 %, the same margin
    paper, _ = _follower(_below_boundary({}))
    assert paper["verdict"] == "slow_escape"
    assert follower["boundary"] == pytest.approx(paper["boundary"], rel=1e-12)
    assert follower["margin"] == pytest.approx(paper["margin"], rel=0.05)
    at_rest, c = _follower(_with({"leader": {"law": law, "turn_rate": None}},
                                 _pair_mapping(duration=10.0)))
    assert at_rest["verdict"] == "converging", c["text"]
    assert c["verdict"] == "converging"
    assert "V above the step's boundary" in c["text"] and "not used" not in c["text"]


def test_a_leader_that_states_no_turn_rate_or_one_against_its_direction_is_not_modelled():
    """Where nothing states the rate the formation turns at (a user's leader law with no
    objective: judged on its radius only), or the stated rate turns against the leader's
    direction, the boundary is not used and the evidence says why; the same law stating
    its rate in its direction is modelled (the opposite case)."""
    silent, c = _follower(_below_boundary({"law": "orbit_h21c"}))
    assert silent["boundary_model"].startswith("not used: law 'orbit_h21c'")
    assert silent["boundary"] is None and silent["verdict"] == "converging"
    assert "not used: law 'orbit_h21c'" in c["text"]
    stated, _ = _follower(_below_boundary({"law": "orbit_h21c_stated"}))
    assert stated["boundary_model"] == "exact" and stated["verdict"] == "slow_escape"
    against = _below_boundary({"law": "orbit_h21c_stated"})
    against["agents"][0]["direction"] = "cw"  # turns anticlockwise all the same
    follower, _ = _follower(against)
    assert follower["boundary_model"].startswith("not used: law 'orbit_h21c_stated'")


def test_the_formation_turns_at_the_rate_the_leaders_objective_states():
    """A leader law whose objective states a turn rate other than v / R_l (it orbits at
    its turn_rate, whatever its radius): the followers track that rate, so their
    formation radius is v_i / |omega_stated| (before: v_i / (v_l / R_l)), and the pair's
    boundary is computed for it. Without a stated rate: v_l / R_l (the opposite)."""
    data = _pair_mapping(duration=6.0)
    data["agents"][0].update(law="orbit_h21c_stated", radius=RADIUS + 2.0)
    r = simulate(scenario_from_mapping(data))
    assert r.formation_radius[2] == pytest.approx(V_I / OMEGA, rel=1e-12)
    assert r.formation_radius[1] == pytest.approx(V_J / OMEGA, rel=1e-12)
    assert r.desired_radius[2] == pytest.approx(V_I / OMEGA, rel=1e-12)
    follower, c = _follower(data)
    assert follower["verdict"] == "converging", c["text"]
    data["agents"][0]["law"] = "orbit_h21c"
    r = simulate(scenario_from_mapping(data))
    assert r.formation_radius[2] == pytest.approx(V_I * (RADIUS + 2.0) / V_J, rel=1e-12)


# ------------------------------------------------------- gains changed between steps


def _regained(**gains: float) -> dict[str, Any]:
    """The pair at its stable fixed point, follower 2's gains changed at 0.1 s."""
    world = World(_pair_mapping(duration=6.0))
    world.step(100)
    if gains:
        world.set_gains(2, **gains)
    while not world.done:
        world.step(100)
    return world.result().summary["convergence"]


def test_after_set_gains_a_star_and_the_floor_are_of_the_gains_in_force():
    """mu quartered at 0.1 s quarters A* (= 2 mu e2_bar / (eta^2 - e2_bar^2)): the pair
    stays at its formation, where |A| = A* of the new gains, so against the scenario's
    A* (before: 4 times too large) min |A| was below the floor and the run a slow
    escape. The opposite: without the change, the scenario's A* is the one in force."""
    e2_bar = follower.derived_e2_bar(V_I / V_J, GAINS["e1_bar"], 1)
    kept = _regained()["agents"]["2"]
    assert kept["A_star"] == pytest.approx(follower.A_star(e2_bar, GAINS["mu"], GAINS["eta"]))
    convergence = _regained(mu=GAINS["mu"] / 4)
    changed = convergence["agents"]["2"]
    a_star = follower.A_star(e2_bar, GAINS["mu"] / 4, GAINS["eta"])
    assert changed["A_star"] == pytest.approx(a_star, rel=1e-12)
    assert changed["A_floor"] == pytest.approx(0.5 * abs(a_star), rel=1e-12)
    assert changed["V_eq"] == pytest.approx(follower.lyapunov(
        0.0, e2_bar, e2_bar=e2_bar, mu=GAINS["mu"] / 4, eta=GAINS["eta"]), rel=1e-12)
    assert changed["min_abs_A"] == pytest.approx(abs(a_star), rel=0.01)
    assert changed["verdict"] == "converging", convergence["text"]
    assert "in force at the end" in changed["boundary_model"]
