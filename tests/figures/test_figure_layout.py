"""Issue 26 item 14 and issue 22 (drawing): every key fits its figure, the desired radius
has one entry, an obstacle's name keeps off the contact marks, pairs have colours of
their own, the animation's view follows the agents, and the safety filter's activity is
drawn (and keyed) on the time panels only when the run had a filter."""

from __future__ import annotations

import dataclasses
from typing import Any

import matplotlib
import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgba

from circnav_phys.figures import animation as render_animation
from circnav_phys.figures import run as render
from circnav_phys.figures.marks import (
    AGENT_COLOURS,
    FILTER_ACTIVE,
    MARKED_KINDS,
    PAIR_COLOURS,
    filter_spans,
)
from circnav_phys.results.summary import MonitorEvent, RunResult
from circnav_phys.sim.contacts import Contact
from tests.figures.test_beyond_render import _obstacles, moving
from tests.figures.test_render import key_of, synthetic

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

mk = render.mk


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def crowded() -> RunResult:
    """The fullest key a 4-agent run can have: obstacles, a moving target, an agent
    entering and one leaving, contacts (pair and obstacle), every marked monitor kind
    with three-digit counts, the filter active, and a clipped u axis."""
    r = dataclasses.replace(moving(), obstacles=_obstacles())
    x, y, u = r.x.copy(), r.y.copy(), r.u.copy()
    x[r.t < 0.4, 3] = y[r.t < 0.4, 3] = np.nan
    x[r.t > 1.5, 2] = y[r.t > 1.5, 2] = np.nan
    u[50, 1] = 5.0e3
    events = tuple(MonitorEvent(0.01 * (k % 150), 1 + k % 4, kind, 0.0, "words")
                   for kind in MARKED_KINDS for k in range(160))
    active = np.zeros(len(r.t), dtype=np.int64)
    active[20:60] = 2
    return dataclasses.replace(
        r, x=x, y=y, u=u, monitors=events, filter_active=active,
        contacts=(Contact(1, 2, 0.5, 0.6, 0.8, 0.2, 8.5, 0.0, "pymunk+swept"),
                  Contact(1, 0, 0.7, 0.8, 0.2, 0.8, 14.0, 1.0, "pymunk+swept", "obstacle")))


def _legends(fig: Any) -> list[Any]:
    return list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]


def _outside(fig: Any) -> list[str]:
    """The legends that reach beyond the figure, by their first entry."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    bad = []
    for leg in _legends(fig):
        box = leg.get_window_extent(renderer)
        if box.x0 < page.x0 - 1 or box.x1 > page.x1 + 1 or box.y0 < page.y0 - 1 \
                or box.y1 > page.y1 + 1:
            bad.append(leg.get_texts()[0].get_text())
    return bad


FIGURES = {
    "overview": render.plot_overview,
    "a": render.plot_trajectories,
    "b": render.plot_distance_from_target,
    "c": render.plot_control_inputs,
    "d": render.plot_inter_agent_distances,
    "graph": render.plot_graph,
    "frame": lambda r: render_animation.frame_figure(r, 100),
}


@pytest.mark.parametrize("name", FIGURES)
def test_every_key_lies_inside_its_figure(name):
    """The overview's key, five columns wide, was cut off at both edges (issue 26)."""
    r = crowded()
    fig = FIGURES[name](r)
    assert _legends(fig)
    assert _outside(fig) == []


def test_the_overview_key_takes_fewer_columns_when_five_do_not_fit():
    wide = render.plot_overview(crowded()).legends[0]
    narrow = render.plot_overview(synthetic()).legends[0]
    assert narrow._ncols == 5 and wide._ncols < 5  # the test can fail: the fit acts


@pytest.mark.parametrize("run", [synthetic, moving])
def test_the_desired_radius_has_one_entry(run):
    texts = list(key_of(render.plot_overview(run())))
    assert [t for t in texts if "desired radius" in t] == ["desired radius (dotted)"]


def _name_and_crosses(r: RunResult) -> tuple[Any, list[Any]]:
    fig = render.plot_trajectories(r)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    (name,) = [t for t in ax.texts if t.get_text() == "pillar"]
    (cross,) = [ln for ln in ax.lines if ln.get_marker() == "x"]
    reach = (cross.get_markersize() / 2 + cross.get_markeredgewidth()) * fig.dpi / 72
    from matplotlib.transforms import Bbox

    boxes = [Bbox.from_extents(px - reach, py - reach, px + reach, py + reach)
             for px, py in ax.transData.transform(np.column_stack(cross.get_data()))]
    return name.get_window_extent(renderer), boxes


@pytest.mark.parametrize("side", [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)])
def test_an_obstacles_name_keeps_off_its_contact_marks(side):
    """The pillar (radius 1 m at (14, 0)) touched on one side, then on three: its name
    overlaps no contact cross (it covered them where it sat on the obstacle)."""
    dx, dy = side
    sides = [side] + [s for s in ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0)) if s != side][:2]
    for touched in (sides[:1], sides):
        contacts = tuple(Contact(1, 0, 0.5 + 0.1 * k, 0.6 + 0.1 * k, 0.2, 0.8, 14.0 + sx,
                                 sy, "pymunk+swept", "obstacle")
                         for k, (sx, sy) in enumerate(touched))
        r = dataclasses.replace(moving(), obstacles=_obstacles(), contacts=contacts)
        name, crosses = _name_and_crosses(r)
        assert not [b for b in crosses if name.overlaps(b)], (dx, dy, touched)


def test_pairs_have_colours_of_their_own():
    """45 pairs (10 agents): no pair line takes an agent's colour, and each pair its own
    (colour, style); the test can fail: agent lines do have agent colours."""
    r = synthetic(n=10)
    ax = render.plot_inter_agent_distances(r).axes[0]
    pairs = [ln for ln in ax.lines if len(ln.get_xdata()) == len(r.t)]
    assert len(pairs) == 45
    agents = {to_rgba(c) for c in AGENT_COLOURS}
    assert not {to_rgba(ln.get_color()) for ln in pairs} & agents
    dashes = [tuple(ln._unscaled_dash_pattern[1] or ()) for ln in pairs]  # (on, off ...)
    assert len({(to_rgba(ln.get_color()), d) for ln, d in zip(pairs, dashes, strict=True)}) \
        == 45
    assert {to_rgba(c) for c in PAIR_COLOURS}.isdisjoint(agents | {to_rgba(mk.CONTACT)})
    paths = render.plot_trajectories(r).axes[0]
    assert {to_rgba(c) for c in paths.collections[0].get_colors()} <= agents
    few = render.plot_inter_agent_distances(synthetic(n=4)).axes[0]  # 6 pairs: all solid
    styles = [ln.get_linestyle() for ln in few.lines if len(ln.get_xdata()) == 201]
    assert styles == ["-"] * 6


def spreading(n: int = 4) -> RunResult:
    """Agents on circles about the origin whose radius grows from 4 to 84 m over 2 s."""
    r = synthetic(n=n)
    grow = (2.0 + 40.0 * r.t)[:, None] / (8.0 + 1.5 * np.arange(n))
    return dataclasses.replace(r, x=r.x * grow, y=r.y * grow)


def test_the_animations_view_follows_the_agents():
    r = spreading()
    frames = render_animation.frame_rows(r, 40)
    trail = max(1, len(r.t) // 20)
    views = render_animation.view_limits(r, frames, trail)
    half = views[:, 2]
    assert half[0] < 0.25 * half[-1]  # zoomed in at the start, out at the end
    assert np.all(np.abs(np.diff(half)) <= 0.25 * half[1:])  # smoothly
    # nothing present is cut, not even an agent entering far away (agent 4 at 150 m
    # from row 120 on)
    x, y = r.x.copy(), r.y.copy()
    x[:120, 3] = y[:120, 3] = np.nan
    x[120:, 3], y[120:, 3] = 150.0, 0.0
    far = dataclasses.replace(r, x=x, y=y)
    for run in (r, far):
        for (cx, cy, h), i in zip(render_animation.view_limits(run, frames, trail), frames,
                                  strict=True):
            ok = np.isfinite(run.x[i])
            assert np.all(np.abs(run.x[i][ok] - cx) + run.safety_radius <= h)
            assert np.all(np.abs(run.y[i][ok] - cy) + run.safety_radius <= h)
    early, late = (render_animation.frame_figure(r, i, 40).axes[0] for i in (0, 200))
    assert early.get_xlim()[1] - early.get_xlim()[0] < 0.25 * (
        late.get_xlim()[1] - late.get_xlim()[0])
    entry_text = [t for t in key_of(early.figure) if "view follows" in t]
    assert entry_text == ["the view follows the agents"]


def test_an_animation_of_a_run_without_agents_shows_the_field():
    r = synthetic()
    r = dataclasses.replace(r, x=np.full_like(r.x, np.nan), y=np.full_like(r.y, np.nan))
    views = render_animation.view_limits(r, [0, 100, 200], 10)
    assert np.all(np.isfinite(views)) and np.all(views[:, 2] > 0)


# ------------------------------------------------------------------ issue 22: the filter


def _strips(ax: Any) -> list[Any]:
    return [c for c in ax.collections if isinstance(c, PolyCollection)
            and len(c.get_facecolor()) and np.allclose(c.get_facecolor()[0][:3],
                                                       to_rgba(FILTER_ACTIVE)[:3])]


def test_filter_spans_merge_contiguous_rows_and_end_with_the_run():
    r = synthetic(samples=11, duration=1.0)
    active = np.array([0, 1, 3, 0, 0, 2, 0, 0, 0, 1, 4])
    spans = filter_spans(dataclasses.replace(r, filter_active=active))
    assert np.allclose(spans, [(0.1, 0.3), (0.5, 0.6), (0.9, 1.0)])
    assert filter_spans(r) == []


@pytest.mark.parametrize("plot", [render.plot_distance_from_target, render.plot_control_inputs,
                                  render.plot_inter_agent_distances, render.plot_overview],
                         ids=["b", "c", "d", "overview"])
def test_the_filters_activity_is_drawn_with_a_key_only_when_it_acted(plot):
    r = synthetic()
    active = np.zeros(len(r.t), dtype=np.int64)
    active[30:80] = 1
    active[150] = 3
    fig = plot(dataclasses.replace(r, filter_active=active))
    (text,) = [t for t in key_of(fig) if t.startswith("filter active")]
    assert "53 agent-steps" in text
    time_axes = [ax for ax in fig.axes if ax.get_xlabel() == "t (s)"]
    assert time_axes and all(len(_strips(ax)) == 1 for ax in time_axes)
    (strip,) = _strips(time_axes[0])
    assert len(strip.get_paths()) == 2  # [0.3, 0.8) and [1.5, 1.51)
    for bare in (r, dataclasses.replace(r, filter_active=np.zeros(len(r.t), np.int64))):
        fig = plot(bare)
        assert not [t for t in key_of(fig) if t.startswith("filter active")]
        assert not [s for ax in fig.axes for s in _strips(ax)]


def test_the_filter_events_are_drawn_on_the_time_panels():
    """filter_infeasible and filter_uncertified as markers at the foot of each time
    panel, in the agent's colour, beside the filter's strip."""
    r = dataclasses.replace(synthetic(), monitors=(
        MonitorEvent(0.3, 2, "filter_infeasible", 0.5, "agent 2: no turn rate ..."),
        MonitorEvent(0.8, 3, "filter_uncertified", 6.05, "agent 3: neighbour 2 ...")))
    fig = render.plot_overview(r)
    for ax in fig.axes:
        if ax.get_xlabel() != "t (s)":
            continue
        marks = {(ln.get_marker(), to_rgba(ln.get_color())) for ln in ax.lines}
        assert ("s", to_rgba(AGENT_COLOURS[1])) in marks
        assert ("D", to_rgba(AGENT_COLOURS[2])) in marks
    bare = render.plot_overview(synthetic())
    assert not [ln for ax in bare.axes for ln in ax.lines if ln.get_marker() in ("s", "D")]


def test_a_filtered_run_draws_its_events_and_activity_and_an_unfiltered_one_does_not():
    """The head-on pair at 1.9 rad/s (tests/laws/test_safety.py): the escape is
    impossible, so the filter reports filter_infeasible and acts; each time panel of its
    overview shows the squares and the strip, and their key entries. Unfiltered: none."""
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate
    from tests.sim.test_filter_activity import _grazing

    data = _grazing(max_turn_rate={"leader": 1.9, "follower": 1.9})
    data["agents"][1]["position"] = [10.0, 0.0]
    r = simulate(scenario_from_mapping(data))
    assert [m for m in r.monitors if m.kind == "filter_infeasible"]
    fig = render.plot_overview(r)
    key = key_of(fig)
    assert [t for t in key if t.startswith("filter_infeasible")]
    assert [t for t in key if t.startswith("filter active")]
    for ax in (ax for ax in fig.axes if ax.get_xlabel() == "t (s)"):
        assert [ln for ln in ax.lines if ln.get_marker() == "s"] and _strips(ax)
    bare = render.plot_overview(simulate(scenario_from_mapping(_grazing("none"))))
    assert not [t for t in key_of(bare) if t.startswith(("filter", "filter active"))]
    assert not [s for ax in bare.axes for s in _strips(ax)]
