"""Runs stepped together (sim.batch.simulate_batch) are, bit for bit, the runs alone: with
noise, delays, obstacles, filters, lag, solid contacts, agents entering and leaving, a
pair that touches early (and leaves the batch while the others go on), and a Python law
(stepped alone)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim import batch as sbatch
from circnav_phys.sim.batch import simulate_batch, solo_reason
from circnav_phys.sim.world import World, simulate
from tests.sim.batch_cases import differences, mixed


def _spy(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The number of worlds whose space each batch step stepped in its compiled calls (a
    world stepped whole and left before its physics not counted), one step a call."""
    monkeypatch.setattr(sbatch, "STEPS_PER_CALL", 1)
    sizes: list[int] = []
    steps: list[Any] = []  # the step of each entry of sizes (its ``gone`` set itself)
    now: list[Any] = [None]
    early = (sbatch.kbatch.SENSED, sbatch.kbatch.COMMITTED, sbatch.kbatch.GUIDED)

    def count(n: int) -> None:
        if steps and steps[-1] is now[0]:
            sizes[-1] += n
        else:
            sizes.append(n)
            steps.append(now[0])

    def mark(real: Any) -> Any:
        def stage(*args: Any) -> None:
            now[0] = args[-2]  # the step's gone set, shared by both kinds
            real(*args)
        return stage

    real_whole, real_staged = sbatch.kbatch.step_all, sbatch.kbatch.physics_all

    def whole(states: Any, idx: np.ndarray, raycast: bool, handles: Any, touched: Any,
              steps: int, stage: np.ndarray, *rest: Any) -> None:
        real_whole(states, idx, raycast, handles, touched, steps, stage, *rest)
        count(int(np.isin(stage[:idx.size], early, invert=True).sum()))

    def staged(states: Any, idx: np.ndarray, *rest: Any) -> None:
        real_staged(states, idx, *rest)
        count(idx.size)

    monkeypatch.setattr(sbatch, "_step_whole", mark(sbatch._step_whole))
    monkeypatch.setattr(sbatch, "_step_staged", mark(sbatch._step_staged))
    monkeypatch.setattr(sbatch.kbatch, "step_all", whole)
    monkeypatch.setattr(sbatch.kbatch, "physics_all", staged)
    return sizes


def _same_as_alone(mappings: list[dict[str, Any]], stop_on_contact: bool = True) -> list[Any]:
    scenarios = [scenario_from_mapping(m) for m in mappings]
    together = simulate_batch(scenarios, stop_on_contact=stop_on_contact)
    for k, (s, r) in enumerate(zip(scenarios, together, strict=True)):
        alone = simulate(s, stop_on_contact=stop_on_contact)
        assert differences(alone, r) == [], f"run {k} ({s.name}) differs from alone"
    return together


def test_a_batch_of_every_feature_gives_each_run_as_alone(monkeypatch):
    sizes = _spy(monkeypatch)
    mappings = mixed(28)
    results = _same_as_alone(mappings)
    assert sizes and max(sizes) >= 20  # batched, not stepped one by one
    statuses = [r.status for r in results]
    assert statuses.count("completed") >= 18
    # the features did their part: contacts, monitor events, an agent entering
    assert sum(len(r.contacts) for r in results) >= 2
    assert sum(len(r.monitors) for r in results) >= 1
    assert any(r.ids.size == 5 for r in results)


def test_a_run_touching_early_leaves_while_the_others_go_on(monkeypatch):
    sizes = _spy(monkeypatch)
    mappings = mixed(42)  # the 13th is the head-on pair, touching at ~0.24 s
    keep = [mappings[12]] + [mappings[k] for k in (0, 14, 28)]  # Case 1's, unchanged
    assert keep[0]["name"] == "head-on"
    for m in keep:
        m["sensor"] = {**m["sensor"], "model": "ideal"}  # one batch: one sensing kernel
        m["duration"] = 0.5
    results = _same_as_alone(keep)
    head, rest = results[0], results[1:]
    assert head.status == "aborted" and head.contacts
    assert 0.2 < head.duration_simulated < 0.3
    assert all(r.status == "completed" and r.duration_simulated == pytest.approx(0.5)
               for r in rest)
    assert sizes[0] == 4 and sizes[-1] == 3  # it left; the three went on together


def test_without_stop_on_contact_a_touching_run_goes_on():
    head = [m for m in mixed(13) if m.get("name") == "head-on"][0]
    head["duration"] = 0.4
    results = _same_as_alone([head, {**head, "seed": 5}], stop_on_contact=False)
    assert all(r.status == "completed" and r.contacts for r in results)


def test_a_python_law_is_stepped_alone():
    m = [m for m in mixed(14) if m["agents"][0].get("law") == "gvf_circle"][0]
    assert solo_reason(World(scenario_from_mapping(m))) == "a law evaluated in Python"
    assert solo_reason(World(scenario_from_mapping(mixed(1)[0]))) is None
    _same_as_alone([m, mixed(1)[0]])


def test_an_empty_batch_and_a_batch_of_one():
    assert simulate_batch([]) == []
    _same_as_alone(mixed(1))


@pytest.mark.slow
def test_a_few_hundred_runs_in_batches_are_the_runs_alone():
    mappings = mixed(280, duration=1.0)
    for start in range(0, len(mappings), 16):
        _same_as_alone(mappings[start:start + 16])


def test_a_diverging_run_leaves_while_the_others_go_on(monkeypatch):
    """A follower whose gain is NaN (seed 99) gets a non-finite command at its first
    step: its run stops ``diverged`` there, alone and in the batch alike."""
    from circnav_phys.sim import world as sworld

    class Poisoned(World):
        def __init__(self, scenario: Any) -> None:
            super().__init__(scenario)
            if scenario.seed == 99:
                self._fol[2, 1] = np.nan  # kappa of the third agent (a follower)

    monkeypatch.setattr(sworld, "World", Poisoned)  # simulate's (alone)
    monkeypatch.setattr(sbatch, "World", Poisoned)  # simulate_batch's
    sizes = _spy(monkeypatch)
    mappings = [mixed(1, duration=0.3)[0] for _ in range(3)]
    mappings[1]["seed"] = 99
    results = _same_as_alone(mappings)
    assert results[1].status == "diverged" and "non-finite command" in results[1].reason
    assert [r.status for r in (results[0], results[2])] == ["completed", "completed"]
    assert sizes[0] == 2 and max(sizes) == 2  # it never reached the physics
