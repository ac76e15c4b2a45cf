"""Figures draw the moving target's path and the obstacles and explain them in their key;
the summary's radius errors are relative to the target where it was; without either,
nothing new is drawn or written (issue 15)."""

from __future__ import annotations

import dataclasses
import json
import math

import matplotlib
import numpy as np
import pytest
from matplotlib.collections import LineCollection, PatchCollection

from circnav_phys.figures import animation as render_animation
from circnav_phys.figures import run as render
from circnav_phys.figures.marks import contact_agents, obstacle_outline
from circnav_phys.results.summary import RunResult, summary_dict, write_results
from circnav_phys.scenario.obstacles import as_obstacle, geometry
from circnav_phys.sim.contacts import Contact
from tests.figures.test_render import entry, key_of, synthetic

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

NEW_WORDS = ("target's path", "target at start", "target at end", "target now",
             "target at t = 0", "obstacle", "wall of zero width", "obstacle names",
             "about the target")


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _obstacles() -> tuple:
    return tuple(geometry(as_obstacle(o)) for o in (
        {"shape": "circle", "centre": [14.0, 0.0], "radius": 1.0, "name": "pillar"},
        {"shape": "segment", "points": [[-14.0, -4.0], [-14.0, 4.0]], "thickness": 0.5},
        {"shape": "segment", "points": [[0.0, 15.0], [6.0, 15.0]]},
        {"shape": "polygon", "points": [[0.0, -16.0], [4.0, -16.0], [2.0, -14.0]]},
    ))


def moving(n: int = 4) -> RunResult:
    """The synthetic circles (tests/figures/test_render.py) about a target drifting along +x at
    1 m/s: the agents' positions move with it."""
    r = synthetic(n=n)
    path = np.column_stack([r.t, np.zeros_like(r.t)])
    return dataclasses.replace(r, x=r.x + path[:, :1], target_path=path)


def test_the_trajectory_panel_draws_and_keys_the_target_path_and_the_obstacles():
    r = dataclasses.replace(moving(), obstacles=_obstacles())
    fig = render.plot_trajectories(r)
    key = key_of(fig)
    assert entry(key, "target's path (dashed)").get_linestyle() == "--"
    assert key["target at start"].get_markerfacecolor() == "none"
    assert key["target at end (the desired circles' centre)"].get_marker() == "*"
    assert [text for text in key if "desired radius" in text] == ["desired radius (dotted)"]
    entry(key, "obstacle (grey)")
    assert entry(key, "wall of zero width (grey line)").get_linewidth() == 2.0
    entry(key, "italic text: obstacle names")
    ax = fig.axes[0]
    paths = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(paths) == 1
    assert np.array_equal(paths[0].get_xdata(), r.target_path[:, 0])
    patches = [c for c in ax.collections if isinstance(c, PatchCollection)]
    assert len(patches) == 1 and len(patches[0].get_paths()) == 3  # all but the thin wall
    thin = [c for c in ax.collections if isinstance(c, LineCollection)
            and np.array_equal(c.get_segments()[0], [[0.0, 15.0], [6.0, 15.0]])]
    assert len(thin) == 1
    assert [t.get_text() for t in ax.texts] == ["pillar"]
    # the view holds every obstacle
    x0, x1 = ax.get_xlim()
    assert x0 <= -14.25 and x1 >= 15.0


def test_the_distance_panel_measures_from_the_target_where_it_was():
    r = moving()
    fig = render.plot_distance_from_target(r)
    ax = fig.axes[0]
    assert ax.get_title() == "(b) Distance from the moving target"
    (lines,) = [c for c in ax.collections if isinstance(c, LineCollection)
                and len(c.get_segments()[0]) == len(r.t)]
    radii = 8.0 + 1.5 * np.arange(4)
    for seg, want in zip(lines.get_segments(), radii, strict=True):
        assert np.allclose(seg[:, 1], want)  # constant: the agents circle the moving point
    # measured from the fixed start instead, the same run drifts away: the test can fail
    fixed = dataclasses.replace(r, target_path=np.zeros((0, 2)))
    (far,) = [c for c in render.plot_distance_from_target(fixed).axes[0].collections
              if isinstance(c, LineCollection) and len(c.get_segments()[0]) == len(r.t)]
    assert not np.allclose(far.get_segments()[0][:, 1], radii[0])


def test_the_graph_shows_the_obstacles_and_the_target_at_t0():
    r = dataclasses.replace(moving(), obstacles=_obstacles())
    key = key_of(render.plot_graph(r, ranges=[20.0] * 4))
    entry(key, "target at t = 0")
    entry(key, "obstacle (grey)")
    entry(key, "wall of zero width")


def test_an_animation_frame_shows_the_target_now_and_its_path_so_far():
    r = dataclasses.replace(moving(), obstacles=_obstacles())
    i = 120
    fig = render_animation.frame_figure(r, i)
    key = key_of(fig)
    for words in ("target's path so far (dashed)", "target at start",
                  "desired radius (dotted)", "obstacle (grey)",
                  "wall of zero width", "obstacle names"):
        entry(key, words)
    assert key["target now (the desired\ncircles' centre)"].get_marker() == "*"
    ax = fig.axes[0]
    stars = [ln for ln in ax.lines if ln.get_marker() == "*" and ln.get_markerfacecolor()
             != "none"]
    assert len(stars) == 1 and stars[0].get_xdata()[0] == pytest.approx(r.target_path[i, 0])
    (trail,) = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(trail.get_xdata()) == i + 1


def test_without_a_moving_target_or_obstacles_no_new_mark_is_drawn():
    r = synthetic()
    figs = [render.plot_overview(r), render.plot_trajectories(r), render.plot_graph(r),
            render_animation.frame_figure(r, 10)]
    for fig in figs:
        texts = list(key_of(fig))
        assert not [t for t in texts if any(w in t for w in NEW_WORDS)], texts
        assert "target" in texts
        plane = fig.axes[0]  # the x-y plane: no target path
        assert not [ln for ln in plane.lines if ln.get_linestyle() == "--"]
    assert render.plot_distance_from_target(r).axes[0].get_title() == \
        "(b) Distance from the target"


def test_an_obstacle_outline_is_the_shape():
    circle, thick, thin, poly = _obstacles()
    ring = obstacle_outline(circle)
    assert np.allclose(np.hypot(ring[:, 0] - 14.0, ring[:, 1]), 1.0)
    capsule = obstacle_outline(thick)
    d = np.abs(capsule[:, 0] + 14.0)
    inside_band = np.abs(capsule[:, 1]) <= 4.0
    assert np.allclose(d[inside_band], 0.25) and len(capsule) >= 40
    assert obstacle_outline(thin).shape == (2, 2)
    assert obstacle_outline(poly).shape == (3, 2)


def test_an_obstacle_contact_involves_its_agent_only():
    """contacts.csv rows of kind obstacle have the obstacle's index in ``b``: it is no
    agent (the animation outlines agent a alone)."""
    pair = Contact(1, 2, 0.5, 0.6, 0.8, 0.2, 8.5, 0.0, "pymunk+swept")
    assert contact_agents(pair) == (1, 2)

    class WithKind(dataclasses.make_dataclass("C", ["a", "b", "kind"])):  # type: ignore[misc]
        pass

    assert contact_agents(WithKind(3, 0, "obstacle")) == (3,)
    assert contact_agents(WithKind(3, 4, "agent")) == (3, 4)


# ------------------------------------------------------------------ summary and files


def test_radius_errors_are_relative_to_the_target_where_it_was():
    r = moving()
    summary = summary_dict(r, "test")
    for k, a in enumerate(summary["agents"].values()):
        assert a["final_radius"] == pytest.approx(8.0 + 1.5 * k)
        assert a["final_radius_error"] == pytest.approx(0.0, abs=1e-9)
    assert summary["target_final_position"] == pytest.approx([2.0, 0.0])
    # about the start instead, the errors would be about the 2 m it moved: it can fail
    still = summary_dict(dataclasses.replace(r, target_path=np.zeros((0, 2))), "test")
    assert abs(still["agents"]["1"]["final_radius_error"]) > 0.5
    assert "target_final_position" not in still


def test_an_agent_that_left_is_measured_from_the_target_when_it_was_last_seen():
    r = moving()
    x, y = r.x.copy(), r.y.copy()
    gone = r.t > 1.0
    x[gone, 2] = y[gone, 2] = np.nan
    summary = summary_dict(dataclasses.replace(r, x=x, y=y), "test")
    assert summary["agents"]["3"]["final_radius"] == pytest.approx(11.0)
    assert summary["agents"]["3"]["present_at_end"] is False


def test_trajectory_npz_holds_the_target_path_only_when_it_moved(tmp_path):
    write_results(moving(), tmp_path / "moving", "test")
    with np.load(tmp_path / "moving" / "trajectory.npz") as z:
        assert np.array_equal(z["target"], moving().target_path)
    write_results(synthetic(), tmp_path / "fixed", "test")
    with np.load(tmp_path / "fixed" / "trajectory.npz") as z:
        assert sorted(z.files) == ["gamma", "ids", "out_neighbour", "t", "u", "x", "y"]
    summary = json.loads((tmp_path / "fixed" / "summary.json").read_text())
    assert "target_final_position" not in summary


def test_the_fixed_target_summary_is_unchanged():
    r = synthetic()
    summary = summary_dict(r, "test")
    for k, a in enumerate(summary["agents"].values()):
        fx, fy = r.x[-1, k], r.y[-1, k]
        assert a["final_radius"] == math.hypot(fx - 0.0, fy - 0.0)


def test_an_obstacles_name_lies_under_the_contact_marks():
    """Issue 26 item 14: a name drawn over a contact point hid it."""
    contact = Contact(1, 0, 0.5, 0.6, 0.2, 0.8, 14.0, 0.0, "pymunk+swept", "obstacle")
    r = dataclasses.replace(moving(), obstacles=_obstacles(), contacts=(contact,))
    ax = render.plot_trajectories(r).axes[0]
    (name,) = [t for t in ax.texts if t.get_text() == "pillar"]
    marks = [ln for ln in ax.lines if ln.get_marker() == "x"]
    assert marks and all(name.get_zorder() < m.get_zorder() for m in marks)
    assert all(name.get_zorder() > c.get_zorder() for c in ax.collections
               if isinstance(c, PatchCollection))  # still above the obstacle's fill
