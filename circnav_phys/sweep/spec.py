"""What a sweep is: the sweep file's models, the outcome names, and :class:`LoadedSweep`
(a validated sweep with its base scenario and level axes).

Reading and validating a file is :mod:`circnav_phys.sweep.load`; this module holds only
the data, so every other sweep module can depend on it without depending on each other.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..validation import InputError

if TYPE_CHECKING:
    from ..analysis.convergence import Tolerances

__all__ = [
    "MAX_CELLS",
    "OUTCOMES",
    "PERTURBATIONS",
    "RUN_OUTCOMES",
    "Axis",
    "Classify",
    "LoadedSweep",
    "Perturbation",
    "Sweep",
    "SweepError",
    "Values",
    "as_list",
]

OUTCOMES = ("converging", "contact", "diverged", "singular_passage", "slow_escape",
            "not_converged", "not_judged", "error", "invalid")
#: Outcomes that are runs of the law (the denominators of success rates).
RUN_OUTCOMES = ("converging", "contact", "diverged", "singular_passage", "slow_escape",
                "not_converged", "not_judged")
PERTURBATIONS = ("perturb_position", "perturb_heading")
#: Largest number of cells (the product of the level axes' sizes). A choice: a 100 x 100
#: heatmap; the summary tables every cell and every level, so 1,000 x 1,000 levels ran
#: out of memory before any table, and 200 x 200 wrote 17 MB for 4 samples.
MAX_CELLS = 10_000


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


Scalar = float | int | str | bool
Level = float | list[float]


def as_list(v: Level) -> list[float]:
    """A perturbation's ``sd`` or ``offset`` as its list of levels (one if a number)."""
    return list(v) if isinstance(v, list) else [v]


class Values(_Model):
    """How one scenario value varies: exactly one of the four keys."""

    grid: Annotated[list[Scalar], Field(min_length=1)] | None = None
    """Levels, crossed with the other levels into cells."""
    choice: Annotated[list[Scalar], Field(min_length=1)] | None = None
    """Drawn uniformly per sample."""
    uniform: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None
    """[low, high], drawn per sample."""
    normal: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None
    """[mean, sd], drawn per sample."""

    @model_validator(mode="after")
    def _one(self) -> Values:
        given = [k for k in ("grid", "choice", "uniform", "normal") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("needs exactly one of grid, choice, uniform, normal")
        if self.uniform is not None and not self.uniform[0] <= self.uniform[1]:
            raise ValueError("uniform: [low, high] needs low <= high")
        if self.normal is not None and self.normal[1] < 0:
            raise ValueError("normal: [mean, sd] needs sd >= 0")
        return self


class Perturbation(_Model):
    """A perturbation of starting states: Gaussian ``sd`` (m or rad) per agent, plus a
    common ``offset`` (headings only, rad). A list is a set of levels."""

    sd: Level = 0.0
    offset: Level = 0.0
    agents: Literal["followers", "all"] | list[int] = "followers"

    @model_validator(mode="after")
    def _check(self) -> Perturbation:
        for v in as_list(self.sd):
            if v < 0:
                raise ValueError("sd must be >= 0")
        if isinstance(self.sd, list) and not self.sd or isinstance(self.offset, list) and not \
                self.offset:
            raise ValueError("a list of levels must not be empty")
        return self


class Classify(_Model):
    """Thresholds of the outcome classification (*choice*, stated in every summary).

    The convergence judgement (:mod:`circnav_phys.analysis.convergence`) applies them over the
    last ``window`` seconds of each run; the singular-passage threshold is each
    sample's ``monitors.singular_A`` (set it with ``set``), recorded in its row.
    """

    radius_tolerance: Annotated[float, Field(gt=0)] = 0.5
    """m: |radius - desired radius| of every agent over the window."""
    turn_rate_tolerance: Annotated[float, Field(gt=0)] = 0.05
    """rad/s: |u_i - u_leader| of every follower over the window."""
    window: Annotated[float, Field(gt=0)] = 5.0
    """s: judged over the last ``window`` seconds (samples keep a tail at least this
    long)."""
    a_fraction: Annotated[float, Field(gt=0, le=1)] = 0.5
    """min |A| over the window must be at least ``a_fraction * |A*|``."""

    def tolerances(self) -> Tolerances:
        """As the convergence judgement takes them."""
        from ..analysis.convergence import Tolerances

        return Tolerances(self.radius_tolerance, self.turn_rate_tolerance, self.window,
                          self.a_fraction)


class Sweep(_Model):
    """A validated sweep file."""

    base: Annotated[str, Field(min_length=1)]
    samples: Annotated[int, Field(ge=1, le=10_000_000)]
    seed: Annotated[int, Field(ge=0)] = 0
    description: str = ""
    set: dict[str, Any] = Field(default_factory=dict)
    """Fixed overrides of the base, by dotted path, applied before ``vary``."""
    vary: dict[str, dict[str, Any]] = Field(default_factory=dict)
    classify: Classify = Field(default_factory=Classify)
    stop_on_contact: bool = False
    """End a sample's run at its first contact (its outcome is known; saves time)."""


class SweepError(InputError):
    """A sweep file or output directory that cannot be used, with every problem."""


@dataclass(frozen=True)
class Axis:
    """One level axis: a column name and its values."""

    name: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class LoadedSweep:
    """A sweep with its base mapping, paths resolved, and its level axes."""

    spec: Sweep
    source: str
    """The sweep file as it was named (summaries and messages show this)."""
    base_path: Path
    base: Mapping[str, Any]
    values: Mapping[str, Values]
    perturbations: Mapping[str, Perturbation]
    paths: Mapping[str, tuple[int | str, ...]]
    axes: tuple[Axis, ...]
    digest: str
    """sha256 of the sweep (description aside) and its base: what an output holds."""

    @property
    def n_cells(self) -> int:
        return math.prod(len(a.values) for a in self.axes)
