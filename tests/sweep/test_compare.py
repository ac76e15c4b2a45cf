"""``circnav compare``: the entrants run on the same seeded starts, one resumable sweep each;
the table's rates are the entrants' own sweep rows, with their Wilson intervals."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from circnav_phys.cli.main import main
from circnav_phys.sweep.compare import load_compare, run_compare
from circnav_phys.sweep.sample import sample_scenario
from circnav_phys.sweep.spec import SweepError
from circnav_phys.sweep.stats import wilson
from circnav_phys.sweep.store import ROWS_FILE
from tests.paths import ROOT

CASE1 = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"


def _files(tmp_path: Path, entrants: list[dict[str, Any]], samples: int = 4) -> Path:
    """A tiny sweep of Case 1 (0.3 s, ideal sensing) and a compare file over it."""
    sweep = {"base": str(CASE1), "samples": 6, "seed": 3,
             "set": {"duration": 0.3, "sensor.model": "ideal"},
             "vary": {"perturb_position": {"sd": [0.0, 0.05]},
                      "perturb_heading": {"offset": [-0.2, 0.2], "sd": 0.01}}}
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(sweep))
    path = tmp_path / "compare.yaml"
    path.write_text(yaml.safe_dump({"sweep": "sweep.yaml", "samples": samples,
                                    "entrants": entrants}))
    return path


TWO = [{"name": "paper"}, {"name": "gvf_circle", "set": {"agents[0].law": "gvf_circle"}}]


def test_every_entrant_gets_the_same_starts_and_only_its_overrides(tmp_path):
    spec, loaded = load_compare(_files(tmp_path, TWO), tmp_path / "inputs")
    assert list(loaded) == ["paper", "gvf_circle"]
    for i in range(4):
        a, b = (sample_scenario(loaded[n], i) for n in ("paper", "gvf_circle"))
        assert [x["position"] for x in a["agents"]] == [x["position"] for x in b["agents"]]
        assert b["agents"][0]["law"] == "gvf_circle" and "law" not in a["agents"][0]
        assert a["duration"] == b["duration"] == 0.3


def test_an_entrant_that_would_move_the_starts_is_refused_naming_it(tmp_path):
    moved = [*TWO, {"name": "moved", "set": {"agents[1].position": [6.0, -7.0]}}]
    with pytest.raises(SweepError, match=r"entrants\(moved\).*starts elsewhere"):
        load_compare(_files(tmp_path, moved), tmp_path / "inputs")


def test_repeated_names_and_unknown_keys_are_errors(tmp_path):
    with pytest.raises(SweepError, match="repeated"):
        load_compare(_files(tmp_path, [{"name": "a"}, {"name": "a"}]), tmp_path / "i")
    with pytest.raises(SweepError, match=r"entrants\[1\]\(bad\)\.set\.agents\[0\]\.lwa"):
        load_compare(_files(tmp_path, [{"name": "a"}, {"name": "bad",
                                                       "set": {"agents[0].lwa": "x"}}]),
                     tmp_path / "i")


def test_the_table_is_the_entrants_own_rows_with_wilson_intervals_and_it_resumes(tmp_path):
    out = tmp_path / "out"
    table, runs = run_compare(_files(tmp_path, TWO), out, workers=1, figures=True)
    assert [r["entrant"] for r in table] == ["paper", "gvf_circle"]
    for row in table:
        rows = [json.loads(line) for line in
                (out / row["entrant"] / ROWS_FILE).read_text().splitlines()]
        assert row["n"] + row["not_run"] == len(rows) == 4
        k = sum(r["outcome"] == "converging" for r in rows)
        assert row["converging"] == k
        assert (row["safe_ci95_low"], row["safe_ci95_high"]) == pytest.approx(wilson(k, 4))
        c = sum(bool(r["contacts"]) for r in rows)
        assert row["with_contact"] == c
        assert row["min_distance_min"] == pytest.approx(min(r["min_distance"] for r in rows))
    for name in ("compare.csv", "compare.json", "compare.png"):
        assert (out / name).stat().st_size > 0
    assert json.loads((out / "compare.json").read_text())["complete"] is True
    _, again = run_compare(_files(tmp_path, TWO), out, workers=1, figures=False)
    assert [r.ran for r in again.values()] == [0, 0]  # everything was there: resumed


def test_circnav_compare_exit_codes(tmp_path, capsys):
    assert main(["compare", str(_files(tmp_path, [{"name": "a"}, {"name": "a"}])),
                 "--out", str(tmp_path / "o")]) == 2
    assert "repeated" in capsys.readouterr().err
    assert main(["compare", str(_files(tmp_path, TWO, samples=2)), "--out",
                 str(tmp_path / "o2"), "--workers", "1", "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "paper: " in err and "gvf_circle: " in err
    assert not (tmp_path / "o2" / "compare.png").exists()


def test_the_paper_entrant_is_the_plain_sweep_sample_for_sample(tmp_path):
    """Control: an entrant without overrides gives exactly the rows ``circnav sweep`` gives
    for the same design (wall time aside): the comparison changes nothing it runs."""
    from circnav_phys.sweep import load_sweep, run_sweep

    compare = _files(tmp_path, TWO, samples=3)
    table, runs = run_compare(compare, tmp_path / "cmp", workers=1, figures=False)
    plain = run_sweep(load_sweep(tmp_path / "sweep.yaml"), tmp_path / "plain", workers=1,
                      figures=False, samples=3)

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]

    assert strip(runs["paper"].rows) == strip(plain.rows)
    assert strip(runs["gvf_circle"].rows) != strip(plain.rows)  # the override did act
