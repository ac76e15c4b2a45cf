"""tools/beyond_report.py builds docs/beyond.md from sweep rows honestly: rates and Wilson
intervals per level, every outcome counted, a reading computed from the table; it
refuses a world that ignores a feature; and its sweep files validate now (issue 15)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from circnav_phys.sweep import load_sweep, sample_job, wilson
from circnav_phys.sweep.spec import SweepError
from tests.paths import ROOT, tool


def _tool() -> Any:
    return tool("beyond_report")


br = _tool()
DELAY = br.FEATURES[0]


def _rows(counts: dict[float, dict[str, int]], param: str = "sensor.delay") -> list[dict]:
    rows = []
    for level, outcomes in counts.items():
        for outcome, n in outcomes.items():
            rows += [{"index": len(rows), "outcome": outcome, f"param:{param}": level}
                     for _ in range(n)]
    return rows


SYNTHETIC = {0.0: {"converging": 38, "contact": 2},
             0.05: {"converging": 20, "contact": 15, "diverged": 3, "invalid": 2,
                    "singular_passage": 4, "slow_escape": 5},
             0.1: {"converging": 1, "not_converged": 30, "contact": 8, "error": 1}}


def test_the_table_gives_each_levels_rate_with_its_wilson_interval():
    table = br.axis_table(_rows(SYNTHETIC), "sensor.delay")
    assert [row["level"] for row in table] == [0.0, 0.05, 0.1]
    for row, (k, n, not_run) in zip(table, [(38, 40, 0), (20, 47, 2), (1, 39, 1)],
                                    strict=True):
        assert (row["converging"], row["n"], row["not_run"]) == (k, n, not_run)
        assert row["rate"] == pytest.approx(k / n)
        assert row["ci95"] == pytest.approx(list(wilson(k, n)))
    assert table[1]["counts"]["diverged"] == 3 and table[2]["counts"]["not_converged"] == 30


def test_levels_are_sorted_as_numbers_whatever_the_row_order():
    rows = _rows(SYNTHETIC)[::-1]
    rows += _rows({0.005: {"contact": 3}})
    assert [r["level"] for r in br.axis_table(rows, "sensor.delay")] == [0.0, 0.005, 0.05, 0.1]


def test_the_markdown_table_shows_the_numbers_in_the_features_units():
    lines = br.table_lines(br.axis_table(_rows(SYNTHETIC), "sensor.delay"), DELAY)
    assert lines[0].startswith("| delay (ms) | runs | converging | rate |")
    assert lines[0].endswith("| contact | singular passage | slow escape | not converged |"
                             " diverged | not run |")
    lo, hi = wilson(20, 47)
    assert lines[3] == (f"| 50 | 47 | 20 | 43 % | [{100 * lo:.0f} %, {100 * hi:.0f} %] | 15 |"
                        " 4 | 5 | 0 | 3 | 2 |")
    assert lines[4].startswith("| 100 | 39 | 1 | 3 % |")


def test_the_reading_is_computed_from_the_table():
    table = br.axis_table(_rows(SYNTHETIC), "sensor.delay")
    text = br.reading(table, DELAY)
    assert text.startswith("At delay 0 the rate is 95 %")
    assert "The first level whose interval lies wholly below the first level's is 50." in text
    flat = br.axis_table(_rows({0.0: {"converging": 20, "contact": 20},
                                0.1: {"converging": 18, "contact": 22}}), "sensor.delay")
    assert "No level's interval lies wholly below" in br.reading(flat, DELAY)


def _results() -> dict[str, Any]:
    example = {"status": "completed", "contacts": 1,
               "first_contact": {"start": 0.4512, "who": "agent 1 and obstacles[0]"},
               "radius_error": "0.12 m", "sync_error": "0.003 rad/s",
               "verdict": "UNSAFE: 1 contact, at 0.4512 s (1-obstacles[0])"}
    design = {"position_sd": 0.1, "heading_sd": 0.01, "duration": 10.0,
              "radius_tolerance": 0.5, "turn_rate_tolerance": 0.05, "window": 5.0}
    out = {}
    for f in br.FEATURES:
        out[f.key] = {"table": br.axis_table(_rows(SYNTHETIC, f.param), f.param),
                      "samples": 119, "sweep": f"scenarios/sweeps/beyond_{f.key}.yaml",
                      "design": design, "example": example}
    return out


def test_the_report_has_a_section_table_and_example_per_feature():
    text = br.build_report(_results())
    for f in br.FEATURES:
        assert f"## {f.title}" in text
        assert f"| {f.label} | runs |" in text
        assert f"![{f.title}](beyond/{f.key}/overview.png)" in text
        assert f"`scenarios/sweeps/beyond_{f.key}.yaml` | 119 | 95 % | 3 % |" in text
    assert "Gaussian, 0.1 m in position and 0.01 rad in heading" in text
    assert "at t = 0.4512 s (agent 1 and obstacles[0])" in text


def _lag_controls(base: int = 10, rest_ok: int = 19, shift_ok: int = 18,
                  names: tuple[str, str] = ("rest.yaml", "shift.yaml")) -> dict[str, Any]:
    """The lag section's two controls: from rest (0 and 5 ms) and the heading shift (0
    and -17.5 mrad), ``base`` converging and ``base`` contacts at 0 in each."""
    zero = {"converging": base, "contact": base}
    rest = br.axis_table(_rows({0.0: zero, 0.005: {"converging": rest_ok,
                                                   "contact": 2 * base - rest_ok}},
                               "actuation.turn_lag"), "actuation.turn_lag")
    shift = br.axis_table(_rows({0.0: zero, -0.0175: {"converging": shift_ok,
                                                      "slow_escape": 2 * base - shift_ok}},
                                "perturb_heading.offset"), "perturb_heading.offset")
    return {"turn_lag_rest": {"table": rest, "sweep": names[0]},
            "turn_lag_shift": {"table": shift, "sweep": names[1]}}


def test_the_lag_section_sets_both_starts_side_by_side_with_the_heading_shift_control():
    results = _results()
    results["turn_lag"]["table"] = br.axis_table(_rows(
        {0.0: {"converging": 10, "contact": 10}, 0.005: {"converging": 9,
                                                            "contact": 11}},
        "actuation.turn_lag"), "actuation.turn_lag")
    results["turn_lag"]["controls"] = _lag_controls()
    text = br.build_report(results)
    assert "| turn-rate lag tau (ms) | first command: rate |" in text
    assert "| 5 | 45 % | [26 %, 66 %] | 95 % | [76 %, 99 %] |" in text
    assert "| heading shift, no lag (mrad) | runs |" in text and "| -17.5 | 20 | 18 |" in text
    assert "converge safely at 90 %" in text and "started at the first command 45 %" in text
    # the conclusion only where the intervals resolve it: 90 % [70 %, 97 %] shifted is not
    # wholly above 50 % [30 %, 70 %] unshifted with 20 samples a level
    assert "The control does not resolve it" in text and "helped" not in text
    # both starts ran the same samples here: no word of a prefix
    assert "balanced prefix of them" not in text
    # the other axes have no such subsection
    assert text.count("### Where the lag starts") == 1


def test_only_rewrites_one_axis_section_and_its_summary_row():
    old = br.build_report(_results())
    fresh = _results()["turn_lag"]
    fresh.update(samples=7, note="This section alone was measured by ...",
                 controls=_lag_controls())
    lag = next(f for f in br.FEATURES if f.key == "turn_lag")
    text = br.splice(old, lag, fresh)
    assert "`scenarios/sweeps/beyond_turn_lag.yaml` | 7 |" in text
    assert "This section alone was measured by" in text
    assert "### Where the lag starts" in text
    after = text.split("## A lagging turn rate")[0]
    for f in br.FEATURES:  # every other section is kept as it was
        if f.key != "turn_lag":
            section = old.split(f"## {f.title}")[1].split("\n## ")[0]
            assert section in text
    assert after.count("| 119 |") == len(br.FEATURES) - 1
    # a section before the last one: the file still ends as a full build ends it
    delay = br.splice(old, br.FEATURES[0], {**_results()["delay"], "samples": 7})
    assert old.endswith(".\n") and delay.endswith(".\n")
    assert delay.replace("| 7 |", "| 119 |") == old


def test_check_passes_on_the_same_text_and_names_the_stale_lines(tmp_path):
    text = br.build_report(_results())
    committed = tmp_path / "beyond.md"
    committed.write_text(text)
    assert br.check(text, committed) == []
    changed = text.replace("| 95 % |", "| 96 % |", 1)
    diff = br.check(changed, committed)
    assert any(line.startswith("+") and "96 %" in line for line in diff)
    assert br.check(text, tmp_path / "missing.md")  # no report yet: stale


def test_check_leaves_aside_when_and_how_a_section_was_measured(tmp_path):
    """A section rerun alone (--only) says so and carries its own load: the same rows,
    so --check passes; a --samples prefix or a changed row does not."""
    results = _results()
    text = br.build_report(results)
    committed = tmp_path / "beyond.md"
    alone = {**results["delay"], "load": "7.5 at its start",
             "note": "This section alone was measured by `python tools/beyond_report.py"
                     " --only delay`; the other sections are from the last full run."}
    committed.write_text(br.splice(text, br.FEATURES[0], alone))
    assert "Measured on: 7.5" in committed.read_text()
    assert br.check(text, committed) == []
    prefix = {**alone, "note": alone["note"].replace("--only delay`", "--only delay"
                                                     " --samples 7`")}
    committed.write_text(br.splice(text, br.FEATURES[0], prefix))
    assert any("--samples 7" in line for line in br.check(text, committed))
    committed.write_text(br.splice(text, br.FEATURES[0], alone).replace("| 95 % |",
                                                                        "| 96 % |", 1))
    assert any("96 %" in line for line in br.check(text, committed))


def _fake_world(changes: bool, obstacle_contact: bool) -> tuple[Any, Any]:
    """simulate / scenario_from_mapping stand-ins: a world that does or does not react."""
    def parse(data: dict) -> dict:
        return data

    def simulate(data: dict) -> Any:
        moved = changes and (isinstance(data.get("target"), dict) or "actuation" in data
                             or bool(data["sensor"].get("delay")))
        x = np.array([1.0, 2.0]) + (0.5 if moved else 0.0)
        kind = "obstacle" if obstacle_contact and "obstacles" in data else "agent"
        contacts = [SimpleNamespace(a=1, b=0, start=0.4, kind=kind)] if "obstacles" in data \
            else []
        return SimpleNamespace(x=x[None, :], y=x[None, :], contacts=contacts)

    return simulate, parse


def test_a_world_that_cannot_run_a_feature_is_refused_with_the_reason():
    def broken(data: dict) -> Any:
        raise ValueError("too many values to unpack (expected 2)")

    why = br.probe(br.FEATURES[2], broken, lambda d: d)
    assert why == ("a run with the target moving along +x at 2 m/s fails: ValueError: too"
                   " many values to unpack (expected 2)")


def test_a_world_that_ignores_a_feature_is_refused_not_measured():
    simulate, parse = _fake_world(changes=False, obstacle_contact=False)
    for f in br.FEATURES:
        assert br.probe(f, simulate, parse) is not None, f.key
    simulate, parse = _fake_world(changes=True, obstacle_contact=True)
    for f in br.FEATURES:
        assert br.probe(f, simulate, parse) is None, f.key


@pytest.mark.parametrize("key", [f.key for f in br.FEATURES])
def test_each_sweep_file_validates_with_200_or_more_samples(key):
    sweep = load_sweep(ROOT / "scenarios" / "sweeps" / f"beyond_{key}.yaml")
    feature = next(f for f in br.FEATURES if f.key == key)
    (axis,) = sweep.axes
    assert axis.name == feature.param
    assert sweep.spec.samples >= 200 and sweep.spec.samples % len(axis.values) == 0
    assert min(axis.values) == 0.0
    assert br.sweep_design(sweep)["duration"] == 10.0
    # the last sample, with the largest level and its draws, is a valid scenario too
    from circnav_phys.scenario.model import scenario_from_mapping
    scenario_from_mapping(sample_job(sweep, sweep.spec.samples - 1)["scenario"])


def test_the_axes_span_what_the_issue_asks():
    spans = {f.key: load_sweep(ROOT / "scenarios" / "sweeps" / f"beyond_{f.key}.yaml").axes[0]
             for f in br.FEATURES}
    assert max(spans["delay"].values) == 0.1  # 100 ms
    assert max(spans["target_speed"].values) == 5.0  # m/s
    assert max(spans["turn_lag"].values) == 0.05  # 50 ms
    # the pillar crosses the agents' circles (desired radii 8 to 11.43 m) at some levels
    assert any(7.0 <= v <= 12.0 for v in spans["obstacle"].values)


def test_vary_may_reach_into_what_set_gives(tmp_path):
    """sweep_load checks vary paths against the base with `set` applied (the obstacle
    sweep varies obstacles[0].centre[1], which only `set` creates); a path beyond it is
    still an error."""
    base = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {base}\nsamples: 2\nset:\n  obstacles: [{{shape: circle, centre:"
                     " [0.0, 20.0], radius: 1.0}]\nvary:\n  obstacles[0].radius: {grid: [1.0,"
                     " 2.0]}\n")
    assert load_sweep(sweep).axes[0].name == "obstacles[0].radius"
    sweep.write_text(sweep.read_text().replace("obstacles[0].radius", "obstacles[1].radius"))
    with pytest.raises(SweepError, match=r"obstacles has 1 item\(s\), no \[1\]"):
        load_sweep(sweep)


def test_the_lag_from_rests_help_is_concluded_only_where_the_control_resolves_it():
    results = _results()
    results["turn_lag"]["table"] = br.axis_table(_rows(
        {0.0: {"converging": 20, "contact": 20}, 0.005: {"converging": 18, "contact": 22}},
        "actuation.turn_lag"), "actuation.turn_lag")
    results["turn_lag"]["controls"] = _lag_controls(20, 37, 38, ("r.yaml", "s.yaml"))
    text = br.build_report(results)
    assert 'The lag from rest "helped" by moving the start, not by lagging' in text


def test_the_heading_behind_and_oscillation_readings_are_computed_from_their_runs():
    results = _results()
    results["turn_lag"].update(
        controls=_lag_controls(),
        behind={"tau": 0.005, "t": 0.05, "ids": [1, 2], "shift": [0.0003, -0.0167],
                "predicted": [0.0175, 0.018]},
        rate_errors={0.03: (18, 18)},
        oscillation=[
            {"tau": 0.025, "dt": 0.001, "leader": "paper", "duration": 20.0,
             "window": [15.0, 20.0], "p2p": [0.0, 4e-5], "hz": 2.0, "contacts": 0},
            {"tau": 0.03, "dt": 0.001, "leader": "paper", "duration": 20.0,
             "window": [15.0, 20.0], "p2p": [0.077, 0.0022], "hz": 10.2, "contacts": 0},
            {"tau": 0.03, "dt": 0.001, "leader": "constant_turn", "duration": 20.0,
             "window": [15.0, 20.0], "p2p": [0.0, 7e-5], "hz": 1.2, "contacts": 0},
            {"tau": 0.02, "dt": 0.0005, "leader": "paper", "duration": 20.0,
             "window": [15.0, 20.0], "p2p": [0.16, 0.004], "hz": 13.0, "contacts": 0}])
    text = br.build_report(results)
    assert "is +0.3, -16.7 mrad (agents 1, 2), against -tau u(0) = -17.5, -18 mrad" in text
    assert "The followers' headings stay about tau u(0) behind; the leader's own law" in text
    assert "names a turn-rate error above the tolerance: 30 ms: 18 of 18." in text
    assert "| 30 | 1 | `paper` | 15-20 | 0.077 | 10.2 | 0.0022 | 0 |" in text
    assert "settle (every peak-to-peak below 0.001 rad/s) at 25 ms" in text
    assert "oscillate from 30 ms: the leader's at 10.2 Hz, 0.077 rad/s" in text
    assert "With the leader on `constant_turn` instead of the paper's leader law, 30 ms" \
        " does not" in text
    assert "At dt = 0.5 ms the leader oscillates at every level tried (20 ms)" in text


def test_the_oscillation_control_measures_the_leaders_turn_rate():
    """The measurement itself, on 6 s runs: a 40 ms lag from the first command makes the
    paper leader's turn rate oscillate, none does not; and from rest the followers'
    headings fall about tau u(0) behind, the leader's come back."""
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate

    lagged, plain = br.lag_oscillation(simulate, scenario_from_mapping,
                                       [(0.04, 0.001, "paper", 6.0), (0.0, 0.001, "paper", 6.0)])
    assert lagged["p2p"][0] > 10 * br.OSCILLATING and lagged["hz"] > 3.0
    assert plain["p2p"][0] < br.OSCILLATING
    behind = br.heading_behind(simulate, scenario_from_mapping)
    for shift, predicted in zip(behind["shift"][1:], behind["predicted"][1:], strict=True):
        assert shift == pytest.approx(-predicted, rel=0.15)
    assert abs(behind["shift"][0]) < 0.1 * behind["predicted"][0]


# ------------------------------------------------------------------ the delay's start


def _timed(counts: dict[float, dict[str, int]], t0: float = 1.0) -> list[dict]:
    """Delay rows with first-contact times: the k-th contact of a level at t0 + k s."""
    rows = _rows(counts)
    seen: dict[float, int] = {}
    for r in rows:
        if r["outcome"] == "contact":
            k = seen[r["param:sensor.delay"]] = seen.get(r["param:sensor.delay"], -1) + 1
            r["first_contact_time"] = t0 + k
        else:
            r["first_contact_time"] = None
    return rows


def _delay_results(hold: dict, first: dict) -> dict[str, Any]:
    results = _results()
    h, f = _timed(hold), _timed(first, t0=2.0)
    results["delay"].update(
        table=br.axis_table(h, "sensor.delay"), first_contacts=br.first_contacts(h, "sensor.delay"),
        start_up={"delay": 0.1, "speed": 40.0, "omega": 3.5},
        controls={"delay_first": {"table": br.axis_table(f, "sensor.delay"),
                                  "first_contacts": br.first_contacts(f, "sensor.delay"),
                                  "sweep": "scenarios/sweeps/beyond_delay_first.yaml"}})
    return results


def test_the_delay_section_sets_hold_and_first_reading_side_by_side():
    zero = {"converging": 17, "contact": 5, "slow_escape": 18}
    text = br.build_report(_delay_results(
        {0.0: zero, 0.05: {"contact": 33, "singular_passage": 7},
         0.1: {"contact": 24, "singular_passage": 16}},
        {0.0: zero, 0.05: {"contact": 33, "singular_passage": 7},
         0.1: {"contact": 35, "singular_passage": 5}}))
    assert text.count("### Before a delay has passed (`sensor.delay_start`)") == 1
    assert "(at 100 ms the fastest agent, at 40 m/s, flies 4 m straight while the" \
           " formation would turn 0.35 rad at 3.5 rad/s)" in text
    assert "At delay 0 the two give the same outcomes" in text
    # medians of the contacts' times: hold's k-th at 1 + k s, first_reading's at 2 + k s
    assert "| 100 | 0 % | [0 %, 9 %] | 24 | 16 | 12.50 | 0 % | [0 %, 9 %] | 35 | 5 | 19.00 |" \
        in text
    assert "| 0 | 42 % | [29 %, 58 %] | 5 | 0 | 3.00 | 42 % |" in text
    assert "At every delay from 50 to 100 ms neither start converges safely" in text
    assert "so it is not only the judgement's" in text
    # only the level whose failures differ is named
    assert ("What the start changes is how the runs fail: 100 ms, 24 contacts and 16"
            " singular passages with hold, 35 and 5 with first_reading.") in text
    assert "50 ms, 33 contacts" not in text
    assert "the start-up changes the rate there" not in text


def test_the_delay_section_names_only_the_levels_whose_intervals_part():
    text = br.build_report(_delay_results(
        {0.0: {"converging": 20, "contact": 20}, 0.05: {"contact": 40},
         0.1: {"converging": 10, "contact": 30}},
        {0.0: {"converging": 20, "contact": 20}, 0.05: {"converging": 30, "contact": 10},
         0.1: {"converging": 14, "contact": 26}}))
    assert "At 50 ms the intervals do not overlap: the start-up changes the rate there." in text
    assert "At delay 0 the two give the same outcomes" in text
    assert "neither start converges safely" not in text
    overlapping = br.build_report(_delay_results(
        {0.0: {"converging": 20, "contact": 20}, 0.1: {"converging": 10, "contact": 30}},
        {0.0: {"converging": 20, "contact": 20}, 0.1: {"converging": 14, "contact": 26}}))
    assert "the samples do not resolve an effect of the start-up on the rate" in overlapping
    # without the control the section has no such subsection
    assert "### Before a delay has passed" not in br.build_report(_results())


def test_first_contacts_are_the_medians_of_the_contact_runs_alone():
    rows = _timed({0.0: {"contact": 3, "converging": 5}, 0.1: {"singular_passage": 2}})
    rows[-1]["first_contact_time"] = 0.5  # a time on a run that is not a contact: ignored
    assert br.first_contacts(rows, "sensor.delay") == {0.0: 2.0, 0.1: None}


def test_the_delay_control_sweep_is_the_delay_sweep_with_first_reading():
    """Sample for sample the same scenario but for sensor.delay_start."""
    sweeps = ROOT / "scenarios" / "sweeps"
    hold, first = load_sweep(sweeps / "beyond_delay.yaml"), load_sweep(
        sweeps / "beyond_delay_first.yaml")
    assert first.spec.samples == hold.spec.samples
    for i in range(hold.spec.samples):
        a, b = sample_job(hold, i)["scenario"], sample_job(first, i)["scenario"]
        assert b["sensor"].pop("delay_start") == "first_reading"
        assert "delay_start" not in a["sensor"]
        assert a == b, i
