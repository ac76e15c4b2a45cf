"""Stepping a run yourself: the same run as ``run()``, snapshots of the state, and
interventions that are validated and act exactly as the scenario saying it would."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import circnav_phys as cn
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"
CASE2 = ROOT / "scenarios" / "paper" / "case2_admissible.yaml"


def _case(path: Path = CASE1, duration: float = 0.4) -> cn.Scenario:
    return cn.load(path).with_({"sensor.model": "ideal"}, duration=duration)


def _same_run(a: cn.Result, b: cn.Result) -> None:
    for key in ("t", "x", "y", "gamma", "u", "out_neighbour"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    # repr: exact floats, and NaN (an open contact's end, a value) equal to itself
    assert repr(a.record.contacts) == repr(b.record.contacts)
    assert repr(a.record.switches) == repr(b.record.switches)
    assert repr(a.record.monitors) == repr(b.record.monitors)
    assert a.status == b.status


def test_stepping_to_the_end_is_the_run():
    s = _case()
    w = cn.World(s)
    while not w.done:
        w.step(37)
    assert w.status == "completed" and w.steps == s.n_steps
    _same_run(w.result(), cn.run(s))
    with pytest.raises(RuntimeError, match=r"the run has ended \(completed at t = 0.4 s\)"):
        w.step()


def test_the_state_is_a_snapshot_that_does_not_move_with_the_world():
    w = cn.World(_case())
    before = w.positions
    w.step(10)
    assert w.t == pytest.approx(0.01) and w.steps == 10
    assert not np.array_equal(before, w.positions)
    with pytest.raises(ValueError, match="read-only"):
        before[0, 0] = 0.0
    assert w.positions.shape == (4, 2) and w.headings.shape == w.turn_rates.shape == (4,)
    assert w.graph.out == {1: None, 2: 1, 3: 2, 4: 3}
    assert w.observation(2).id == 1 and w.observation(1) is None
    assert list(w.ids) == [1, 2, 3, 4] and w.present.all()


def test_reset_starts_the_same_run_again():
    w = cn.World(_case())
    w.step(100)
    w.set_gains(3, kappa=4.0)
    w.step(50)
    w.reset()
    assert (w.t, w.steps, w.interventions, w.status) == (0.0, 0, (), "running")
    w.step(400)
    _same_run(w.result(), cn.run(_case()))


def test_a_result_before_the_end_is_an_incomplete_snapshot_and_the_world_goes_on():
    s = _case().with_({"recording.every": 7})
    w = cn.World(s)
    w.step(45)
    snap = w.result()
    assert snap.status == "aborted" and "stepped to t = 0.045 s of 0.4 s" in snap.reason
    assert snap.t[-1] == pytest.approx(0.045) and snap.verdict.startswith("INCOMPLETE")
    np.testing.assert_array_equal(snap.x[-1], w.positions[:, 0])
    w.step(400)
    _same_run(w.result(), cn.run(s))  # the snapshot changed nothing


def test_a_snapshot_of_a_run_recording_every_step_holds_each_frame_once():
    """recording.every 1 (issue 26's test net: only every 7 was run): the state now is
    already the last recorded frame, so the snapshot adds none (no frame twice), and it
    is the frames of the run itself."""
    s = _case().with_({"recording.every": 1})
    w = cn.World(s)
    w.step(45)
    snap = w.result()
    assert len(snap.t) == 46 and np.all(np.diff(snap.t) > 0)
    assert snap.t[-1] == pytest.approx(0.045)
    np.testing.assert_array_equal(snap.x[-1], w.positions[:, 0])
    whole = cn.run(s)
    for key in ("t", "x", "y", "gamma", "out_neighbour"):
        np.testing.assert_array_equal(getattr(snap, key), getattr(whole, key)[:46], key)
    w.step(400)
    _same_run(w.result(), whole)


@pytest.mark.parametrize("gains", [{"kappa": 4.0}, {"e1_bar": 0.6}, {"eta": 0.7, "mu": 1.0}])
def test_a_gain_set_at_t0_is_the_scenario_giving_it(gains):
    """Changing e1_bar changes the pair's e2_bar as a graph change would."""
    w = cn.World(_case())
    new = w.set_gains(3, **gains)
    assert all(getattr(new, k) == v for k, v in gains.items())
    assert w.gains(3) == new
    w.step(400)
    given = _case().with_({"agents[2].gains": gains})
    _same_run(w.result(), cn.run(given))


def test_a_gain_set_later_changes_the_run_from_then_on():
    s = _case()
    w = cn.World(s)
    w.step(200)
    w.set_gains(1, k_r=6.0)
    w.step(200)
    changed, plain = w.result(), cn.run(s)
    k = int(np.flatnonzero(plain.t >= 0.2)[0])
    np.testing.assert_array_equal(changed.x[:k + 1], plain.x[:k + 1])
    assert not np.array_equal(changed.u[k:, 0], plain.u[k:, 0])
    assert changed.interventions == (cn.Intervention(pytest.approx(0.2), 1, "set_gains",
                                                     "k_r=6.0"),)


def test_a_gain_is_validated_as_in_a_file_and_a_refused_one_changes_nothing():
    w = cn.World(_case())
    with pytest.raises(cn.ScenarioError) as unknown:
        w.set_gains(2, kapa=3.0)
    assert [(i.path, i.message) for i in unknown.value.issues] == [(
        "agents[1].gains.kapa", "unknown follower gain; did you mean 'kappa'? (allowed:"
        " e1_bar, e2_bar, eta, kappa, mu, oplus)")]
    with pytest.raises(cn.ScenarioError, match=r"agents\[0\].gains.alpha: must be < 1"):
        w.set_gains(1, alpha=1.5)
    with pytest.raises(ValueError, match=r"no agent with id 9 \(ids: 1, 2, 3, 4\)"):
        w.set_gains(9, kappa=1.0)
    assert w.interventions == ()
    w.step(400)
    _same_run(w.result(), cn.run(_case()))


def test_removing_an_agent_is_a_removal_event_at_that_time():
    s = _case(CASE2)
    w = cn.World(s)
    w.step(150)
    w.remove_agent(3)
    assert not w.present[2] and np.isnan(w.positions[2]).all()
    w.step(400)
    by_event = cn.run(s.with_(events=[{"time": 0.15, "remove": 3}]))
    ours = w.result()
    # One difference, the event's: a removal event records NaN as the leaving agent's
    # command over its last step [0.149, 0.15), which it did fly (world.py, reported);
    # the intervention keeps the command applied.
    last = int(np.argmin(np.abs(ours.t - 0.149)))
    assert np.isnan(by_event.u[last, 2]) and np.isfinite(ours.u[last, 2])
    u = ours.record.u.copy()
    u[last, 2] = np.nan
    _same_run(cn.Result(dataclasses.replace(ours.record, u=u), ours.scenario), by_event)
    assert ours.summary["interventions"] == [
        {"t": 0.15, "agent": 3, "action": "remove_agent", "detail": ""}]  # its step's decimal
    with pytest.raises(RuntimeError, match="the run has ended"):
        w.remove_agent(2)
    w.reset()
    w.remove_agent(4)
    with pytest.raises(ValueError, match="agent 4 is not present at t = 0 s"):
        w.remove_agent(4)


def test_a_turn_rate_limit_set_between_steps_holds_from_then_on():
    w = cn.World(_case())
    w.step(100)
    w.set_max_turn_rate(2, 0.5)
    w.step(300)
    r = w.result()
    after = r.t[:-1] >= 0.1 - 1e-12
    assert np.abs(r.u[:-1][after, 1]).max() == pytest.approx(0.5)
    assert np.abs(r.u[:-1][~after, 1]).max() > 0.5
    for bad in (-1.0, float("nan"), "fast"):
        with pytest.raises(ValueError, match="must be a finite number > 0"):
            w.reset()
            w.set_max_turn_rate(2, bad)


def test_interventions_are_written_into_the_saved_summary(tmp_path):
    w = cn.World(_case())
    w.step(43)
    assert w.t == 43 * 0.001 != 0.043  # the simulator's float
    w.set_gains(2, kappa=2.5)
    w.step(400)
    w.result().save(tmp_path, figures=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["interventions"] == [{"t": 0.043, "agent": 2, "action": "set_gains",
                                         "detail": "kappa=2.5"}]  # its step's decimal
    plain = tmp_path / "plain"
    cn.run(_case()).save(plain, figures=False)
    assert "interventions" not in json.loads((plain / "summary.json").read_text())
