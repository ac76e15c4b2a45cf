"""The ``safety:`` block of a scenario (issue 14): a safety filter around any law.

``filter: none`` (the default) runs the law as it is; ``filter: cbf`` passes every
command through the collision-cone barrier filter, ``filter: backup`` through the
turning-circle backup barrier (issue 22), both of :mod:`circnav_phys.laws.safety`. The
block sits at scenario level and an agent may override it whole (``agents[k].safety``).
Its fields are :func:`~circnav_phys.validation.added`: a file without them keeps its
sha256. docs/safety.md says what the filter assumes and promises.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..validation import StrictModel, added

__all__ = ["SafetyFilter", "describe"]


class SafetyFilter(StrictModel):
    """How an agent's commanded turn rate is filtered before it is applied."""

    #: ``none``: the law's command as it is; ``cbf``: the collision-cone barrier filter;
    #: ``backup``: the turning-circle backup barrier (every agent turning at W, one way).
    filter: Literal["none", "cbf", "backup"] = "none"
    #: the class-K gain k (1/s) of the barrier condition h' >= -k h: larger lets an agent
    #: come closer to the edge of a collision cone before the filter turns it. A choice:
    #: 1/s, the order of the paper's turn rates (omega_l = 3.5 rad/s in Case 1).
    rate: Annotated[float, Field(gt=0, le=1e6)] = 1.0
    #: the barrier's radius is 2 R_s (1 + margin). A choice: a barrier at exactly 2 R_s
    #: is reached, not crossed, by the minimal filter, and a step's rounding then counts
    #: as a touch; 2 % of the contact distance (0.12 m at R_s = 3 m) keeps the edge off.
    margin: Annotated[float, Field(ge=0, le=10)] = 0.02

    #: what the barrier assumes of each neighbour's motion: ``straight``, its sensed
    #: velocity held (the published construction's assumption), or ``turning``, its
    #: sensed turn rate held too (with neighbour_rate estimate: straight).
    neighbour_motion: Literal["straight", "turning"] = "straight"
    #: how much of each pair's constraint the agent takes on: ``whole`` (it alone avoids
    #: its neighbours: the published construction, for obstacles that do not react), or
    #: ``half`` (Wang, Ames and Egerstedt's decentralised barrier certificates: each of
    #: the two agents meets half of the barrier condition, so that together they meet
    #: it all when both filter).
    share: Literal["whole", "half"] = "whole"
    #: ``backup`` only: the backup manoeuvre's turn rate W (rad/s); null takes the agent's
    #: max_turn_rate. The certificate needs the same W for every filtered agent (each
    #: places its neighbours' turning circles with its own W) and W within each agent's
    #: bound (the backup command must be admissible): both are checked at load.
    turn_rate: Annotated[float, Field(gt=0, le=1e6)] | None = added(None)
    #: ``backup`` only: the way every agent turns in the backup, one for all. A choice:
    #: ``right`` (clockwise) keeps an anticlockwise formation such as Case 1's admissible
    #: (h is then the pair's distance less r: docs/safety.md); a clockwise formation
    #: needs ``left``.
    turn: Literal["right", "left"] = added("right")
    #: ``backup`` only (issue 22): the filter's view, the distance (m) within which it
    #: takes neighbours into account. null: the sightings of the agent's own sensor (its
    #: model, range and period), as before. A number, or ``auto``: the backup's reach for
    #: the scenario (Scenario.safety_view), every present agent within it, its position,
    #: heading and speed read exactly at every step, as a cooperative broadcast would give
    #: them; the law senses as the scenario says either way. A choice: the certificate
    #: needs every pair seen before its h can be negative (h >= d - r - 2 (v_i + v_j) /
    #: W), and a sensor of the law's range need not reach that far (docs/safety.md).
    range: Annotated[float, Field(gt=0, le=1e6)] | Literal["auto"] | None = added(None)

    @model_validator(mode="after")
    def _range_is_the_backups(self) -> SafetyFilter:
        if self.range is not None and self.filter != "backup":
            raise ValueError("safety.range is the backup filter's view; the cone filter"
                             " reads its neighbours from the sensor (filter: backup, or"
                             " leave range out)")
        return self

    @property
    def enabled(self) -> bool:
        return self.filter != "none"


def describe(law: str, safety: SafetyFilter) -> str:
    """The configuration in words, as every report names it: ``law paper`` or ``law
    paper + safety cbf (rate 1/s, margin 0.02)``."""
    if not safety.enabled:
        return f"law {law}"
    if safety.filter == "backup":
        w = "max_turn_rate" if safety.turn_rate is None else f"{safety.turn_rate:g} rad/s"
        view = ("" if safety.range is None else ", view auto" if safety.range == "auto"
                else f", view {safety.range:g} m")
        return (f"law {law} + safety backup (rate {safety.rate:g}/s, margin"
                f" {safety.margin:g}, turning {safety.turn} at {w}"
                + (", half shares" if safety.share == "half" else "") + view + ")")
    return (f"law {law} + safety {safety.filter} (rate {safety.rate:g}/s, margin"
            f" {safety.margin:g}, neighbours {safety.neighbour_motion}"
            + (", half shares" if safety.share == "half" else "") + ")")
