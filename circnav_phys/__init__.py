"""circnav_phys: a physics-backed simulator for bearing-based circumnavigation laws.

Pipeline: :func:`load_scenario` -> :func:`simulate` -> :class:`RunResult` ->
:func:`write_results` / :func:`circnav_phys.render.save_figures`.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from .results import RunResult, write_results
from .scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from .world import simulate

try:
    __version__ = version("circnav-phys")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+source"

__all__ = [
    "RunResult",
    "Scenario",
    "ScenarioError",
    "__version__",
    "load_scenario",
    "parse_scenario",
    "simulate",
    "write_results",
]
