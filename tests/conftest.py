"""Shared builders: scenarios as Python mappings, so each test states what it varies;
and the kernels' first compile, paid once at the start of a large run."""

from __future__ import annotations

import copy
import sys
from typing import Any

import pytest

from circnav_phys.scenario.model import Scenario, scenario_from_mapping

HEAD_ON: dict[str, Any] = {
    "name": "head-on",
    "seed": 0,
    "duration": 2.0,
    "dt": 0.001,
    "target": [0.0, 0.0],
    "safety_radius": 3.0,
    "topology": "static",
    "physics": {"contact": "record"},
    "sensor": {"model": "ideal"},
    "agents": [
        {"id": 1, "role": "leader", "position": [-10.0, 0.0], "speed": 30.0, "heading": 0.0,
         "law": "constant_turn", "turn_rate": 0.0},
        {"id": 2, "role": "follower", "position": [10.0, 0.0], "speed": 30.0,
         "heading": 3.141592653589793, "law": "constant_turn", "turn_rate": 0.0},
    ],
    "events": [],
}


def build(base: dict[str, Any] | None = None, **changes: Any) -> Scenario:
    """A validated scenario: ``base`` (default HEAD_ON) with top-level ``changes``."""
    data = copy.deepcopy(base or HEAD_ON)
    data.update(copy.deepcopy(changes))
    return scenario_from_mapping(data)


@pytest.fixture
def head_on() -> dict[str, Any]:
    return copy.deepcopy(HEAD_ON)


#: A session that collects this many tests or more (a large part of the suite, which
#: calls nearly every kernel) first compiles the kernels the cache lacks, once, in two
#: processes where there are two cores (sim.warmup.warm_up); a smaller selection (one
#: file, a mutant's tests) compiles only what its tests call, when they call it.
WARM_UP_FROM = 300


def pytest_collection_finish(session: pytest.Session) -> None:
    if len(session.items) < WARM_UP_FROM or session.config.option.collectonly:
        return
    from circnav_phys.sim.warmup import compile_estimate, uncached, warm_up

    missing = uncached(None)
    if not missing:
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")

    def say(text: str) -> None:
        if reporter is not None:
            reporter.write_line(text)
        else:
            print(text, file=sys.stderr)

    say(f"compiling the simulation kernels first, once ({', '.join(missing)};"
        f" {compile_estimate(missing)})")
    report = warm_up(None)
    say(f"compiled the simulation kernels in {report['seconds']:.0f} s ({report['cpu']:.0f} s"
        f" of CPU in {report['processes']} processes)")
