"""The figures draw what an agent aims at, not the paper's rule (issue 21).

The claims: the trajectories, the distance-from-target panel and the animation's frames
draw each agent's desired radius from its objective (a scenario's ``desired_radius``, a
registered law's ``Objective``); an agent with no objective gets no desired circle, and
the key says so ("no desired radius drawn (no objective: judged on safety only)"). The
paper's rule for the constant-turn follower below would be v_i / |omega| = 10 / 3.5 =
2.86 m: no figure may draw it. The opposite case: the paper's own law draws the paper's
radii.
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib
import numpy as np
import pytest

from circnav_phys import simulate
from circnav_phys.figures import animation as render_animation
from circnav_phys.figures import run as render
from circnav_phys.laws.registry import Objective, register_law, unregister_law
from circnav_phys.scenario.model import scenario_from_mapping
from tests.analysis.test_objectives import _orbit, _orbit_law
from tests.figures.test_render import key_of

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402

PAPER_RULE = 10.0 / 3.5  # what the paper's rule would ask of the follower (m)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _run(follower_changes: dict[str, Any] | None = None) -> Any:
    data = _orbit(follower_changes, duration=0.5)
    data["recording"] = {"keep": "full"}
    return simulate(scenario_from_mapping(data))


def _dotted(ls: Any) -> bool:
    """Matplotlib keeps ':' as a dash pattern (offset, (on, off)) with a gap."""
    offset, dashes = ls
    return dashes is not None and len(dashes) == 2 and dashes[1] > dashes[0]


def _circles(fig: Any) -> list[float]:
    """The radii (m) of the dotted circles drawn on the figure's axes."""
    out: list[float] = []
    for ax in fig.axes:
        for coll in ax.collections:
            if isinstance(coll, EllipseCollection) and all(
                    _dotted(ls) for ls in coll.get_linestyle()):
                out += (np.asarray(coll.get_widths()) / 2).tolist()
    return sorted(out)


def _levels(fig: Any) -> list[float]:
    """The heights (m) of the dotted horizontal lines of the distance panel."""
    out: list[float] = []
    for ax in fig.axes:
        for coll in ax.collections:
            if isinstance(coll, LineCollection) and not isinstance(coll, EllipseCollection) \
                    and all(_dotted(ls) for ls in coll.get_linestyle()):
                out += [float(seg[0][1]) for seg in coll.get_segments()]
    return sorted(out)


def _no_radius_entries(fig: Any) -> list[str]:
    return [text for text in key_of(fig) if "no desired radius drawn" in text]


@pytest.mark.parametrize("desired", [20.0, 28.0])
def test_the_figures_draw_the_stated_desired_radius(desired):
    r = _run({"desired_radius": desired})
    for fig in (render.plot_trajectories(r), render_animation.frame_figure(r, 0)):
        assert _circles(fig) == pytest.approx([8.0, desired])  # the leader's own, and 20/28
        assert not _no_radius_entries(fig)
    assert _levels(render.plot_distance_from_target(r)) == pytest.approx([8.0, desired])


def test_an_agent_without_an_objective_has_no_circle_and_the_key_says_why():
    r = _run()
    figures = (render.plot_trajectories(r), render.plot_distance_from_target(r),
               render_animation.frame_figure(r, 0), render.plot_overview(r))
    for fig in figures:
        drawn = _circles(fig) + _levels(fig)
        assert drawn and all(v == pytest.approx(8.0) for v in drawn)  # the leader's only
        assert not any(math.isclose(v, PAPER_RULE, rel_tol=1e-3) for v in drawn)
        assert _no_radius_entries(fig) == [
            "agent 2: no desired radius drawn (no objective: judged on safety only)"]


def test_a_registered_laws_objective_is_drawn():
    register_law("orbit21_fig", _orbit_law,
                 objective=lambda a, p, s: Objective(a.speed / abs(p.turn_rate) + 8.0))
    try:
        r = _run({"law": "orbit21_fig"})
    finally:
        unregister_law("orbit21_fig")
    assert _circles(render.plot_trajectories(r)) == pytest.approx([8.0, 28.0])


def test_the_papers_law_draws_the_papers_radii():
    """The opposite case: under ``law: paper`` the follower's objective is the paper's
    formation, v_i / |omega| of its leader, and that is what is drawn."""
    r = _run({"law": "paper"})
    assert r.objectives[2].source == "paper"
    assert _circles(render.plot_trajectories(r)) == pytest.approx([PAPER_RULE, 8.0], rel=1e-6)


def test_the_long_horizon_figure_asks_a_turn_rate_of_the_followers_whose_objective_does():
    """|u_i - u_leader| is the paper's synchronisation; a constant-turn follower circling
    at its stated 20 m is not asked it (the row would show 3 rad/s), a paper follower is."""
    from circnav_phys.analysis.convergence import judge
    from circnav_phys.figures.convergence import HorizonColumn, plot_long_horizon

    def rate_lines(changes: dict[str, Any]) -> int:
        data = _orbit(changes, duration=1.0)
        s = scenario_from_mapping(data)
        r = simulate(s)
        fig = plot_long_horizon([HorizonColumn("orbits", r, judge(r, s))])
        return sum(len(line.get_xdata()) > 0 for line in fig.axes[1].get_lines())

    assert rate_lines({"desired_radius": 20.0}) == 0
    assert rate_lines({"law": "paper"}) == 1
