"""Runs stepped whole (sim.batch: one compiled call a step for the batch, kbatch.step_all)
are, bit for bit, the runs alone; pymunk's step made from compiled code (chipmunk.py) is
the wrappers' step, its collision callbacks firing; and a step that needs Python (a
contact, a monitor event, a graph switch, pymunk's touch) is handed back to the world."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest

from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim import batch as sbatch
from circnav_phys.sim._kernels import chipmunk as kchipmunk
from circnav_phys.sim.batch import compiled_reason, simulate_batch
from circnav_phys.sim.physics import Physics
from circnav_phys.sim.world import World, simulate
from tests.conftest import HEAD_ON
from tests.sim.batch_cases import differences, mixed


def _crossing(contact: str = "record") -> Physics:
    """Four disks (R_s 0.5), two pairs driving into each other: pymunk's begins fire."""
    p = Physics(0.5, contact, 50.0)
    for c, (x, y) in enumerate([(-2.0, 0.0), (2.0, 0.1), (0.0, 3.0), (0.3, 6.0)]):
        p.add(c, (x, y), (0.0, 0.0))
    p.refresh()
    v = {0: (1.0, 0.0), 1: (-1.0, 0.0), 2: (0.0, 0.4), 3: (0.0, -0.6)}
    for r, c in enumerate(p.row_col.tolist()):
        if c >= 0:
            p.velocities[2 * r:2 * r + 2] = v[c]
    return p


def test_pymunk_stepped_from_compiled_code_is_the_wrappers_step():
    wrapped, compiled = _crossing(), _crossing()
    handles = compiled.c_handles()
    begins: list[list[tuple[int, int]]] = [[], []]
    touched = 0
    for _ in range(400):
        wrapped.drive(0.01)
        wrapped.step(0.01)
        kchipmunk.step_space(handles, 0.01)
        assert np.array_equal(wrapped.positions, compiled.positions)  # bit for bit
        begins[0] += wrapped.begins
        begins[1] += compiled.begins
        wrapped.begins.clear()
        compiled.begins.clear()
        touched += int(compiled.touched[0])
        compiled.touched[0] = 0
    # the callbacks fired from inside the compiled call, as under the wrappers
    assert begins[0] == begins[1] and len(begins[0]) >= 2
    assert touched == len(begins[1])
    assert wrapped.separates == compiled.separates >= 2
    assert not np.array_equal(compiled.positions, _crossing().positions)  # it moved


def test_a_solid_world_has_no_handles():
    with pytest.raises(ValueError, match="solid"):
        _crossing("solid").c_handles()


def _world(data: dict[str, Any]) -> World:
    return World(scenario_from_mapping(data))


def test_which_worlds_are_stepped_whole():
    cases = {m.get("name", "") + str(k): m for k, m in enumerate(mixed(14))}
    reasons = {k: compiled_reason(_world(m)) for k, m in cases.items()}
    plain = mixed(1)[0]
    assert compiled_reason(_world(plain)) is None
    values = list(reasons.values())
    for why in ("sensor noise", "speed noise", "events", "obstacles", "solid contacts"):
        assert any(v is not None and why in v for v in values), why
    assert values.count(None) >= 5  # the plain, ideal, delays, period, filters
    summary_off = copy.deepcopy(mixed(7)[6])  # the cbf filter, every frame recorded
    summary_off["recording"] = {"every": 1}
    assert "filter's counts" in str(compiled_reason(_world(summary_off)))


def _spy_whole(monkeypatch: pytest.MonkeyPatch) -> tuple[list[int], list[int]]:
    """The sizes of step_all's calls, and the stages _finish was called at."""
    sizes: list[int] = []
    stages: list[int] = []
    real_step, real_finish = sbatch.kbatch.step_all, sbatch._finish

    def step(states: Any, idx: np.ndarray, *rest: Any) -> None:
        sizes.append(idx.size)
        real_step(states, idx, *rest)

    def finish(w: World, stage: int, *rest: Any) -> None:
        stages.append(stage)
        real_finish(w, stage, *rest)

    monkeypatch.setattr(sbatch.kbatch, "step_all", step)
    monkeypatch.setattr(sbatch, "_finish", finish)
    return sizes, stages


def _whole_mappings() -> list[dict[str, Any]]:
    """Runs stepped whole: Case 1's plain, ideal, delayed, sampled and filtered variants
    (ideal sensing: one batch), and two head-on pairs that touch within 0.3 s."""
    out = [m for m in mixed(28) if compiled_reason(_world(m)) is None]
    for m in out:
        m["sensor"] = {**m.get("sensor", {}), "model": "ideal"}
        m["duration"] = 0.5
    for k in range(2):
        head = copy.deepcopy(HEAD_ON)
        head["agents"][0]["position"] = [-10.0 - 0.05 * k, 0.0]
        head["duration"], head["seed"] = 0.5, k
        head["recording"] = {"keep": "summary"}
        head["sensor"] = {**head.get("sensor", {}), "model": "ideal"}
        out.append(head)
    return out


@pytest.mark.parametrize("stop_on_contact", [True, False])
def test_runs_stepped_whole_are_the_runs_alone(monkeypatch, stop_on_contact):
    sizes, stages = _spy_whole(monkeypatch)
    mappings = _whole_mappings()
    scenarios = [scenario_from_mapping(m) for m in mappings]
    assert all(compiled_reason(World(s)) is None for s in scenarios)
    together = simulate_batch(scenarios, stop_on_contact=stop_on_contact)
    for k, (s, r) in enumerate(zip(scenarios, together, strict=True)):
        alone = simulate(s, stop_on_contact=stop_on_contact)
        assert differences(alone, r) == [], f"run {k} ({s.name}) differs from alone"
    assert sizes and max(sizes) == len(mappings) - 2  # Case 1's in one call (a batch)
    # contacts and the monitors' events were handed to the worlds' Python stages
    assert sbatch.kbatch.AFTER in stages
    assert {sbatch.kbatch.GUIDED, sbatch.kbatch.COMMITTED} & set(stages)
    heads = together[-2:]
    assert all(r.contacts for r in heads)
    assert all(r.status == ("aborted" if stop_on_contact else "completed") for r in heads)
    assert sum(len(r.monitors) for r in together) >= 1
    assert all(math.isfinite(r.min_distance) for r in together)


def test_a_touch_only_pymunk_saw_hands_the_step_to_python():
    """pymunk's begin with no pair within 2 R_s in the exact test (a tie at 2 R_s) must
    reach the contact log: step_all leaves such a world after after_physics."""
    worlds = [_world(m) for m in mixed(2)[:1] * 2]
    for w in worlds:
        w.start()
    batch = sbatch._Batch(worlds)
    out = sbatch._Out(2)
    batch.touched[0] = 1  # as the begin callback sets it
    sbatch.kbatch.step_all(batch.states, np.arange(2), True, batch.handles, batch.touched,
                           1, out.stage, out.trio, out.value)
    assert out.stage[0] == sbatch.kbatch.AFTER and out.trio[0, 1] == 0  # no close pair
    assert out.stage[1] == sbatch.kbatch.DONE


def test_graph_switches_stepped_whole_are_logged_as_alone(monkeypatch):
    """Case 2's switching graph (ray-cast) changes out-neighbours within 0.1 s: each
    sample's switches are handed to the world's switch log at the step they happen."""
    import yaml

    from tests.paths import ROOT

    sizes, stages = _spy_whole(monkeypatch)
    base = yaml.safe_load((ROOT / "scenarios" / "paper" / "case2_switching.yaml").read_text())
    mappings = []
    for k in range(3):
        m = copy.deepcopy(base)
        m["duration"], m["seed"], m["recording"] = 0.3, k, {"keep": "summary"}
        m["agents"][1]["heading"] = float(m["agents"][1]["heading"]) + 0.001 * k
        mappings.append(m)
    scenarios = [scenario_from_mapping(m) for m in mappings]
    assert all(compiled_reason(World(s)) is None for s in scenarios)
    together = simulate_batch(scenarios)
    for s, r in zip(scenarios, together, strict=True):
        assert differences(simulate(s), r) == []
        assert r.switches  # the graph did switch
    assert sbatch.kbatch.COMMITTED in stages and max(sizes) == 3
