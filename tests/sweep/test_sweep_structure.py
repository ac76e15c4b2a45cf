"""The sweep code reads as one pipeline: modules of one concept, none far over 500 lines.
No import cycle runs through any of them, nor through any other module of the package
(tests/test_layout.py, counting imports inside functions and under TYPE_CHECKING)."""

from __future__ import annotations

from pathlib import Path

import pytest

import circnav_phys
import circnav_phys.sweep

SWEEP = Path(circnav_phys.sweep.__file__).parent
SWEEP_MODULES = sorted(p.stem for p in SWEEP.glob("*.py"))


def test_no_sweep_module_is_far_over_500_lines() -> None:
    assert {"__init__", "report", "figures", "exec"} <= set(SWEEP_MODULES)
    for module in SWEEP_MODULES:
        lines = len((SWEEP / f"{module}.py").read_text().splitlines())
        assert lines <= 500, f"{module}.py has {lines} lines"


def test_the_sweep_module_still_offers_every_name_it_did() -> None:
    promised = ["OUTCOMES", "Classify", "LoadedSweep", "Sweep", "SweepError", "classify",
                "load_sweep", "run_sample", "run_sweep", "sample_job", "wilson",
                "RUN_OUTCOMES", "ROWS_FILE", "prepare_out", "parse_path"]
    for name in promised:
        assert hasattr(circnav_phys.sweep, name), name
    assert set(circnav_phys.sweep.__all__) >= set(promised)


def test_the_rows_margin_and_A_columns_are_the_least_over_the_followers():
    """Issue 26's test net: the margin and |A| columns were never asserted. A clockwise
    follower (A* < 0) counts by |A*|; leaders and followers without evidence are left
    out; a margin is V - V(eq) minus the Euler step's boundary."""
    from circnav_phys.sweep.outcome import convergence_columns

    conv = {"verdict": "converging", "window": [5.0, 10.0], "agents": {
        "1": {"role": "leader", "margin": -9.0, "boundary": 0.0, "min_abs_A": 0.0,
              "A_star": 1.0, "first_singular": 1.0},
        "2": {"role": "follower", "margin": 0.3, "boundary": 0.1, "min_abs_A": 2.0,
              "A_star": -4.0, "first_singular": None},
        "3": {"role": "follower", "margin": 0.05, "boundary": 0.1, "min_abs_A": 3.0,
              "A_star": 3.0, "first_singular": 7.5},
        "4": {"role": "follower", "margin": None, "boundary": None, "min_abs_A": None,
              "A_star": None, "first_singular": None}}}
    cols = convergence_columns(conv)
    assert cols["convergence"] == "converging" and cols["window_start"] == 5.0
    assert cols["first_singular_time"] == 7.5  # the leader's is not a follower's
    assert cols["min_margin_over_boundary"] == pytest.approx(-0.05)  # below the boundary
    assert cols["min_A_over_A_star"] == pytest.approx(0.5)  # 2 / |-4|, the clockwise one
    empty = convergence_columns({"verdict": "not_judged", "agents": {}})
    assert empty["min_margin_over_boundary"] is None and empty["min_A_over_A_star"] is None


def test_a_removed_agent_is_left_out_of_the_rows_error_columns():
    """Issue 26's test net: a removed agent has no final error (None in summary.json);
    the row's max_radius_error and max_turn_rate_error are the largest over the agents
    present at the end, not None ('never within tolerance') because of the one gone."""
    import yaml

    from circnav_phys.results.summary import summary_dict
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate
    from circnav_phys.sweep import Classify, run_sample
    from tests.paths import ROOT

    data = yaml.safe_load((ROOT / "circnav_phys" / "data" / "default.yaml").read_text())
    data.update(duration=0.5, events=[{"time": 0.2, "remove": 4}])
    row = run_sample({"index": 0, "params": {}, "scenario": data,
                      "classify": Classify().model_dump(), "stop_on_contact": False})
    s = scenario_from_mapping(data)
    agents = summary_dict(simulate(s), "t", s)["agents"]
    assert agents["4"]["present_at_end"] is False and agents["4"]["final_radius_error"] is None
    present = [a for a in agents.values() if a["present_at_end"]]
    assert row["max_radius_error"] == pytest.approx(
        max(abs(a["final_radius_error"]) for a in present), rel=1e-12)
    assert row["max_turn_rate_error"] == pytest.approx(max(
        abs(a["turn_rate_sync_error"]) for a in present if a["role"] == "follower"), rel=1e-12)
