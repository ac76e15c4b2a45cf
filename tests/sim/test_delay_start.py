"""``sensor.delay_start``: what the laws read before any measurement is a delay old.

``hold`` (the default, the behaviour before it existed): nothing, every agent holds its
command (0 at the start: it flies straight); ``first_reading``: the readings taken at
t = 0, so the inputs are X(max(t - d, 0)) (circnav_phys.scenario.delays). docs/beyond.md
measures the difference on Case 1's delay sweep.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from circnav_phys.laws import registry
from circnav_phys.scenario.model import ScenarioError, scenario_from_mapping
from circnav_phys.sim.batch import simulate_batch
from circnav_phys.sim.world import simulate
from tests.sim.batch_cases import differences
from tests.sim.test_beyond_world import _case1, _recorded_pair, _recording, _same_run

D = 0.05  # s: 50 steps of 1 ms


@pytest.mark.parametrize("sensor", [{"model": "ideal"}, {"model": "raycast"},
                                    {"model": "raycast", "period": 0.01}],
                         ids=["ideal", "raycast", "sampled"])
def test_first_reading_reads_t_0s_inputs_until_one_is_a_delay_old(monkeypatch, sensor):
    """Two Python laws recording their inputs (and ignoring them): with first_reading the
    leader is called from t = 0 with the target as measured at 0 and the follower sees
    its neighbour as at 0, until t = d; from d on, both read X(t - d) as with hold."""
    leader_now, follower_now = _recording(monkeypatch)
    simulate(scenario_from_mapping(_recorded_pair(sensor)))
    leader_late, follower_late = _recording(monkeypatch)
    simulate(scenario_from_mapping(_recorded_pair(
        {**sensor, "delay": D, "delay_start": "first_reading"})))
    then = {t: v for t, *v in leader_now}
    seen_then = dict(follower_now)
    assert leader_late[0][0] == 0.0 and len(leader_late) == 600  # called at every step
    assert len(follower_late) == 600
    assert seen_then[0.0] is not None
    early = 0
    for (t, dx, dy), (t_f, seen) in zip(leader_late, follower_late, strict=True):
        assert t == t_f
        at = round(max(t - D, 0.0), 9)
        assert (dx, dy) == pytest.approx(then[at], abs=1e-9), t
        assert seen == pytest.approx(seen_then[at], abs=1e-9), t
        early += t < D - 1e-9
    assert early == 50
    # the target moves and the pair turns: t = 0's inputs are not those of later instants
    assert then[0.0] != pytest.approx(then[0.049], abs=1e-3)
    assert seen_then[0.0][2] != pytest.approx(seen_then[0.049][2], abs=1e-3)  # bearing


def test_first_reading_with_a_longer_communication_delay():
    """delay 20 ms, communication_delay 50 ms, first_reading: the geometry is X(max(t -
    20 ms, 0)) and the neighbour's turn rate that of max(t - 50 ms, 0) (with hold the
    follower has no reading at all before 50 ms: test_beyond_world)."""
    log: dict[str, list[Any]] = {}
    for name, sensor in (("now", {"model": "ideal"}),
                         ("late", {"model": "ideal", "delay": 0.02,
                                   "communication_delay": 0.05,
                                   "delay_start": "first_reading"})):
        mp = pytest.MonkeyPatch()
        try:
            _, log[name] = _recording(mp)
            simulate(scenario_from_mapping(_recorded_pair(sensor)))
        finally:
            mp.undo()
    then = dict(log["now"])
    assert len(log["late"]) == 600
    apart = 0  # instants where the two ages give different rates (the leader turns)
    for t, seen in log["late"]:
        geometry, rate = then[round(max(t - 0.02, 0.0), 9)], then[round(max(t - 0.05, 0.0), 9)]
        assert seen[:5] == pytest.approx(geometry[:5], abs=1e-9), t
        assert seen[5] == pytest.approx(rate[5], abs=1e-9), t
        apart += geometry[5] != pytest.approx(rate[5], abs=1e-6)
    assert apart > 500


def test_an_agent_entering_later_holds_until_its_first_reading_is_a_delay_old(monkeypatch):
    """first_reading supplies t = 0's readings only: a follower entering at 0.2 s (behind
    the recorded pair's follower, in range of it) has no reading from before it entered,
    so its law sees nothing until 0.25 s, then its reading of 0.2 s, in either mode."""
    seen_by: dict[str, list[Any]] = {}
    for start in ("hold", "first_reading"):
        _recording(monkeypatch)
        log: list[Any] = []

        def enter(me: Any, seen: Any, p: Any, log: list[Any] = log) -> float:
            log.append((round(me.t, 9), seen))
            return 0.0

        registry.register_law("rec_enter", enter, roles=("follower",), doc="t")
        data = _recorded_pair({"model": "ideal", "delay": D, "delay_start": start})
        data["events"] = [{"time": 0.2, "add": {
            "id": 3, "role": "follower", "position": [0.0, -9.0], "speed": 22.0,
            "heading": 0.3, "law": "rec_enter"}}]
        simulate(scenario_from_mapping(data))
        seen_by[start] = log
    assert seen_by["hold"] == seen_by["first_reading"]
    log = seen_by["hold"]
    assert log[0][0] == pytest.approx(0.2)
    assert all(seen is None for t, seen in log if t < 0.25 - 1e-9)
    assert all(seen is not None and seen[0] == 2 for t, seen in log if t >= 0.25 - 1e-9)


def _case1_delayed(start: str | None, delay: float = 0.1, duration: float = 0.3
                   ) -> dict[str, Any]:
    data = _case1(duration)
    data["sensor"]["delay"] = delay
    if start is not None:
        data["sensor"]["delay_start"] = start
    return data


def test_on_case1_hold_flies_straight_and_first_reading_turns_from_step_0():
    """Case 1's formation with a 100 ms delay: with hold (the default) every agent's
    command is 0 for the first 100 steps, then the law's; with first_reading the first
    command is, bit for bit, the undelayed law's at t = 0 (about 3.5 rad/s: the
    formation's turn), and no command before step 100 is 0."""
    plain = simulate(scenario_from_mapping(_case1(0.3)))
    hold = simulate(scenario_from_mapping(_case1_delayed(None)))
    _same_run(hold, simulate(scenario_from_mapping(_case1_delayed("hold"))))
    first = simulate(scenario_from_mapping(_case1_delayed("first_reading")))
    assert np.all(hold.u[:100] == 0.0)
    assert np.all(np.abs(hold.u[100]) > 3.0)
    assert np.array_equal(first.u[0], plain.u[0])
    assert np.all(np.abs(first.u[0] - 3.5) < 0.15)
    assert np.all(first.u[:100] != 0.0)
    assert not np.array_equal(first.x, hold.x)


def test_at_delay_0_delay_start_changes_nothing():
    for start in ("hold", "first_reading"):
        data = _case1(1.0)
        data["sensor"].update(delay=0.0, delay_start=start)
        _same_run(simulate(scenario_from_mapping(_case1(1.0))),
                  simulate(scenario_from_mapping(data)))


def test_first_reading_batched_is_the_run_alone():
    """The batch's compiled step reads the same start (with a communication delay of
    its own, and both sensors)."""
    mappings = []
    for model, comm in (("raycast", None), ("ideal", 0.03), ("raycast", 0.0)):
        m = _case1_delayed("first_reading", delay=0.02, duration=0.4)
        m["sensor"].update(model=model, communication_delay=comm)
        m["recording"] = {"keep": "summary"}
        mappings.append(m)
    scenarios = [scenario_from_mapping(m) for m in mappings]
    for s, r in zip(scenarios, simulate_batch(scenarios), strict=True):
        assert differences(simulate(s), r) == []


@pytest.mark.parametrize("value", ["first", True, "Hold"])
def test_a_bad_delay_start_is_an_error_naming_it(value):
    data = _case1_delayed(value)
    with pytest.raises(ScenarioError) as err:
        scenario_from_mapping(data)
    (issue,) = err.value.issues
    assert issue.path == "sensor.delay_start"
    assert "'hold' or 'first_reading'" in issue.message


def test_the_default_is_hold_and_leaves_the_digest():
    """An ``added`` field: a scenario that does not set it keeps its sha256."""
    base = scenario_from_mapping(_case1_delayed(None))
    assert base.sensor.delay_start == "hold"
    assert scenario_from_mapping(_case1_delayed("hold")).digest() == base.digest()
    assert scenario_from_mapping(_case1_delayed("first_reading")).digest() != base.digest()
