"""The reinforcement-learning environments (issue 24): PettingZoo's and Gymnasium's own
API checks, a step of the environment is a step of the World with commands, the
observation is World.observe packed as documented, the default reward and its contact
penalty, agents entering and leaving, and two rollouts with one seed equal step for step.

The ``rl`` extra is part of the ``test`` extra: these tests run (never skip) in CI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import circnav_phys as cn
from circnav_phys.env import (
    CONTACT_PENALTY,
    OWN,
    SIGHTING,
    encode,
    gym_env,
    objective_radius,
    observation_size,
    paper_desired_radius,
    parallel_env,
)
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"
HEAD_ON = ROOT / "scenarios" / "examples" / "head_on.yaml"
NOISY = {"sensor": {"model": "raycast", "range": 15.0, "bearing_noise": 0.01,
                    "alpha_noise": 0.01}}


def _case1(duration: float = 0.1, **changes: object) -> cn.Scenario:
    return cn.load(CASE1).with_(changes, duration=duration)


def _comings_and_goings() -> cn.Scenario:
    return _case1(0.08, events=[
        {"time": 0.03, "remove": 4},
        {"time": 0.05, "add": {"id": 5, "role": "follower", "position": [-12.0, 9.0],
                               "speed": 30.0, "heading": 2.0}}])


def test_the_parallel_env_passes_pettingzoos_api_test():
    parallel_api_test(parallel_env(_case1(), w_max=3.0), num_cycles=200)


def test_agents_entering_and_leaving_pass_the_api_test_as_pettingzoo_expects():
    env = parallel_env(_comings_and_goings(), w_max=3.0)
    parallel_api_test(env, num_cycles=200)
    env.reset(seed=1)
    assert env.possible_agents == ["agent_1", "agent_2", "agent_3", "agent_4", "agent_5"]
    assert env.agents == ["agent_1", "agent_2", "agent_3", "agent_4"]
    seen = []
    while env.agents:
        live = list(env.agents)
        obs, rewards, terms, truncs, infos = env.step({a: [0.0] for a in live})
        assert set(obs) == set(rewards) == set(terms) == set(live) | set(env.agents)
        seen.append((round(infos[live[0]]["t"], 6), live, terms))
    by_t = {t: (live, terms) for t, live, terms in seen}
    assert by_t[0.03][1]["agent_4"] and not by_t[0.03][1]["agent_3"]  # it left: terminated
    assert "agent_4" not in by_t[0.031][0]
    assert "agent_5" not in by_t[0.05][0] and "agent_5" in by_t[0.051][0]  # it entered


def test_the_single_agent_env_passes_gymnasiums_check_env():
    env = gym_env(_case1(**NOISY), 3, w_max=3.0, render_mode="rgb_array")
    check_env(env)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_a_step_of_the_env_is_a_step_of_the_world_with_commands():
    s = _case1(0.3)
    env = parallel_env(s, agents=[2, 3, 4], w_max=3.0)
    env.reset()
    while env.agents:
        env.step({a: np.array([0.5], dtype=np.float32) for a in env.agents})
    built_in = cn.run(s.with_({f"agents[{k}].law": "constant_turn" for k in (1, 2, 3)}
                              | {f"agents[{k}].turn_rate": 0.5 for k in (1, 2, 3)}))
    stepped = env.world.result()
    for key in ("x", "y", "gamma", "u"):
        np.testing.assert_array_equal(getattr(stepped, key), getattr(built_in, key))
    assert stepped.commanded == {2: 300, 3: 300, 4: 300}


def test_two_rollouts_with_one_seed_are_equal_step_for_step_and_the_seed_matters():
    def rollout(seed: int) -> list:
        env = parallel_env(_case1(0.05, **NOISY), w_max=3.0)
        obs, _ = env.reset(seed=seed)
        for a in env.possible_agents:
            env.action_space(a).seed(seed)
        steps = [obs]
        while env.agents:
            steps.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
        return steps

    first, again, other = rollout(7), rollout(7), rollout(8)
    assert repr(first) == repr(again)
    assert repr(first[0]) != repr(other[0])  # the sensor noise follows the seed


def test_the_observation_is_world_observe_laid_out_as_documented():
    env = parallel_env(_case1(0.05, **NOISY), w_max=3.0, k=2)
    obs, _ = env.reset(seed=3)
    assert observation_size(2) == len(OWN) + 2 * len(SIGHTING) == 25
    env.step({})
    obs, *_ = env.step({})
    w = env.world
    o = w.observe(4)
    v = obs["agent_4"]
    assert v.dtype == np.float32 and v.shape == (25,)
    np.testing.assert_array_equal(v, encode(o, 2))
    g = o.me.gamma
    assert v[:6].tolist() == pytest.approx([o.me.x, o.me.y, math.cos(g), math.sin(g),
                                            o.me.speed, o.me.last_u], rel=1e-6)
    assert v[6:9].tolist() == [0.0, 0.0, 0.0]  # a follower does not know the target
    n = o.neighbour
    assert v[9] == 1.0 and v[10] == pytest.approx(n.range, rel=1e-6)
    assert v[11] == pytest.approx(math.remainder(n.bearing - g, 2 * math.pi), abs=1e-6)
    nearest = sorted(o.sightings, key=lambda x: x.range)
    assert len(nearest) >= 2 and v[15] == 1.0
    assert v[16] == pytest.approx(nearest[0].range, rel=1e-6)
    assert v[21] == pytest.approx(nearest[1].range, rel=1e-6)
    leader = obs["agent_1"]
    assert leader[6] == 1.0 and leader[7] == pytest.approx(w.observe(1).target.range,
                                                           rel=1e-6)
    assert leader[9:].tolist() == [0.0] * 16  # no neighbour, no sightings: padding


def test_the_default_reward_is_the_radius_error_and_a_penalty_per_contact():
    env = parallel_env(_case1(0.01), w_max=3.0)
    env.reset()
    _, rewards, _, _, infos = env.step({})
    w = env.world
    radii = w.desired_radii()
    for a, r in rewards.items():
        aid = int(a.split("_")[1])
        c = list(w.ids).index(aid)
        err = math.hypot(*w.positions[c]) - radii[aid]
        assert infos[a]["radius_error"] == pytest.approx(err)
        assert r == pytest.approx(-abs(err)) and infos[a]["contacts"] == 0
    # the penalty fires: head-on, both commanded straight into each other
    env = parallel_env(cn.load(HEAD_ON), w_max=1.0)
    env.reset()
    penalised = []
    while env.agents:
        _, rewards, _, _, infos = env.step({a: [0.0] for a in env.agents})
        penalised += [(a, r, infos[a]["radius_error"]) for a, r in rewards.items()
                      if infos[a]["contacts"]]
    assert [a for a, _, _ in penalised] == ["agent_1", "agent_2"]  # one episode, once each
    for _, r, err in penalised:  # the head-on agents have no desired radius: penalty only
        assert math.isnan(err) and r == -CONTACT_PENALTY


def test_the_default_reward_measures_each_agent_against_its_own_objective():
    """Issue 21: follower 2 told ``desired_radius: 20`` is rewarded about 20 m, follower 4
    under constant_turn (no objective: judged on safety only) earns no radius term; the
    others (the paper's laws) about the paper's formation, which paper_desired_radius
    still gives for every agent (the opposite case: it is not what the reward uses)."""
    env = parallel_env(_case1(0.01, **{"agents[1].desired_radius": 20.0,
                                       "agents[3].law": "constant_turn",
                                       "agents[3].turn_rate": 1.0}), w_max=3.0)
    env.reset()
    _, rewards, _, _, infos = env.step({})
    w = env.world
    paper = paper_desired_radius(w)
    assert w.desired_radii() == objective_radius(w)
    assert w.desired_radii()[2] == 20.0 and paper[2] != 20.0
    assert math.isnan(w.desired_radii()[4]) and math.isfinite(paper[4])
    assert w.desired_radii()[1] == paper[1] and w.desired_radii()[3] == paper[3]
    for aid in (1, 2, 3):
        c = list(w.ids).index(aid)
        err = math.hypot(*w.positions[c]) - w.desired_radii()[aid]
        assert infos[f"agent_{aid}"]["radius_error"] == pytest.approx(err)
        assert rewards[f"agent_{aid}"] == pytest.approx(-abs(err))
    assert math.isnan(infos["agent_4"]["radius_error"]) and rewards["agent_4"] == 0.0
    # the World's desired radii are summary.json's at the end
    summary = w.result().summary
    for aid, radius in w.desired_radii().items():
        got = summary["agents"][str(aid)]["desired_radius"]
        assert got is None if math.isnan(radius) else got == pytest.approx(radius)


def test_termination_on_contact_ends_the_episode_at_the_first_contact():
    env = parallel_env(cn.load(HEAD_ON), w_max=1.0, terminate_on_contact=True)
    env.reset()
    steps = 0
    while env.agents:
        _, _, terms, truncs, _ = env.step({a: [0.0] for a in env.agents})
        steps += 1
    assert terms == {"agent_1": True, "agent_2": True} and not any(truncs.values())
    assert env.world.contact_count == 1 and steps < env.world.n_steps
    quiet = parallel_env(_case1(0.02), w_max=3.0, terminate_on_contact=True)
    quiet.reset()
    while quiet.agents:
        _, _, terms, truncs, _ = quiet.step({})
    assert all(truncs.values()) and not any(terms.values())  # no contact: to the end


def test_bad_actions_and_settings_are_clear_errors_that_step_nothing():
    env = parallel_env(_case1(), w_max=3.0)
    env.reset()
    with pytest.raises(ValueError, match="not a finite turn rate"):
        env.step({"agent_2": [math.nan]})
    with pytest.raises(ValueError, match="no live agent 'agent_9'"):
        env.step({"agent_9": [0.0]})
    with pytest.raises(ValueError, match="must be one turn rate"):
        env.step({"agent_2": [0.0, 1.0]})
    assert env.world.steps == 0
    with pytest.raises(ValueError, match="agent 1 has no max_turn_rate: give w_max"):
        parallel_env(_case1())
    with pytest.raises(ValueError, match="no agent with id 9"):
        parallel_env(_case1(), agents=[9], w_max=1.0)
    with pytest.raises(ValueError, match="enters later"):
        gym_env(_comings_and_goings(), 5, w_max=1.0)
    space = parallel_env(_case1(max_turn_rate={"leader": 2.0, "follower": 4.0})
                         ).action_space("agent_2")
    assert (float(space.low[0]), float(space.high[0])) == (-4.0, 4.0)


def test_nothing_in_the_package_imports_the_env():
    import subprocess
    import sys

    code = (f"import sys, circnav_phys as cn; s = cn.load({str(CASE1)!r})"
            ".with_(duration=0.01); cn.run(s); cn.World(s).step();"
            " print('circnav_phys.env' in sys.modules, 'pettingzoo' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.split() == ["False", "False"]


def test_the_examples_random_policy_runs_an_episode_and_repeats_under_its_seed(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    from external_controller import random_policy

    s = _case1(0.05)
    total = random_policy(s, seed=3)
    assert math.isfinite(total) and total < 0  # radius errors cost; none is exactly 0
    assert random_policy(s, seed=3) == total
