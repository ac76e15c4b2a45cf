"""Scenarios for the batched runs' tests (sim.batch, sweep.outcome.run_batch): one of each
feature a batch must step exactly as a run alone, and the comparison of two results."""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

import numpy as np
import yaml

from circnav_phys.sim.records import RunResult
from tests.conftest import HEAD_ON
from tests.paths import ROOT

_PAPER = ROOT / "scenarios" / "paper"


def _load(name: str) -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load((_PAPER / name).read_text())
    return data


def _perturbed(data: dict[str, Any], k: int) -> dict[str, Any]:
    """``data`` with its followers' headings offset by a few mrad (k-th draw)."""
    out = copy.deepcopy(data)
    rng = np.random.default_rng(1000 + k)
    for agent in out["agents"]:
        if agent.get("role") == "follower":
            agent["heading"] = float(agent["heading"] + 0.02 * rng.standard_normal())
    return out


def mixed(count: int, duration: float = 0.6) -> list[dict[str, Any]]:
    """``count`` scenario mappings cycling through the features: ray-cast and ideal
    sensing, bearing and angle noise, sensing and communication delays, a sensing period,
    an obstacle, the cbf and backup safety filters, turn lag and speed noise, solid
    contacts, an agent entering (case 3) and one leaving, a head-on pair that touches
    within 0.2 s, and a Python-evaluated law (gvf_circle, stepped alone)."""
    case1 = _load("case1_admissible.yaml")
    entry = _load("case3_entry.yaml")
    entry["events"] = [{"time": 0.3, "add": entry["events"][0]["add"]}]
    variants: list[dict[str, Any]] = [
        {},
        {"sensor": {"model": "ideal"}},
        {"sensor": {"model": "raycast", "range": 15.0, "bearing_noise": 0.01,
                    "alpha_noise": 0.005}},
        {"sensor": {"model": "raycast", "range": 15.0, "delay": 0.003,
                    "communication_delay": 0.002}},
        {"sensor": {"model": "ideal", "period": 0.01}},
        {"obstacles": [{"shape": "circle", "centre": [0.0, 8.0], "radius": 1.0}]},
        {"safety": {"filter": "cbf"}},
        {"safety": {"filter": "backup", "turn_rate": 4.0}},
        {"actuation": {"turn_lag": 0.02, "speed_noise": 0.01}},
        {"physics": {"contact": "solid"}},
        {"events": [{"time": 0.25, "remove": 3}]},
        "entry",
        "head_on",
        {"agents[0].law": "gvf_circle"},
    ]
    out = []
    for k in range(count):
        v = variants[k % len(variants)]
        if v == "entry":
            data = _perturbed(entry, k)
        elif v == "head_on":
            data = copy.deepcopy(HEAD_ON)
            data["agents"][0]["position"] = [-10.0 - 0.05 * k, 0.0]
        else:
            data = _perturbed(case1, k)
            for key, value in v.items():  # type: ignore[union-attr]
                if key == "agents[0].law":
                    data["agents"][0]["law"] = value
                else:
                    data[key] = copy.deepcopy(value)
        data["duration"] = duration
        data["seed"] = k
        data["recording"] = {"keep": "summary"}
        out.append(data)
    return out


def differences(a: RunResult, b: RunResult) -> list[str]:
    """The fields in which two results differ (wall time aside), NaN equal to NaN."""
    bad = []
    for f in dataclasses.fields(RunResult):
        if f.name == "wall_time":
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "tail":
            same = x.keys() == y.keys() and all(
                np.array_equal(x[k], y[k], equal_nan=True) for k in x)
        elif isinstance(x, np.ndarray):
            same = x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
        elif isinstance(x, float):
            same = x == y or (math.isnan(x) and math.isnan(y))
        else:
            same = repr(x) == repr(y)  # NaN inside contacts, monitors: compared as written
        if not same:
            bad.append(f.name)
    return bad
