"""What :func:`circnav_phys.run` returns: a run's record, with the views a Python user
wants (tidy dataframes, figures, the CLI's files).

:class:`~circnav_phys.sim.records.RunResult` (``results.py``) is the run's immutable record
and how its files are written; :class:`Result` wraps it for notebooks and scripts
without adding a number of its own: every value comes from the record, the summary is
``summary.json``'s, the figures are :mod:`circnav_phys.figures.run`'s and :meth:`Result.save`
writes what ``circnav run`` writes. pandas and matplotlib are imported when first used.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt

from ..scenario.model import Scenario
from ..sim.contacts import Contact
from ..sim.records import MonitorEvent, RunResult, Switch, step_time, verdict
from ..validation import suggest
from ..version import version
from .outdir import atomic_write
from .summary import summary_dict

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["FIGURES", "Intervention", "Result"]

#: The figures :meth:`Result.plot` draws, by the name of the file ``circnav run`` writes.
FIGURES = ("overview", "trajectories", "distance_from_target", "control_inputs",
           "inter_agent_distances", "interaction_graph", "out_neighbours")


class Intervention(NamedTuple):
    """A change made to a run between two steps (:class:`circnav_phys.World`)."""

    t: float
    """When (s): it applies from the step that starts at t."""
    agent: int
    """The agent changed."""
    action: str
    """``set_gains`` | ``set_max_turn_rate`` | ``remove_agent``."""
    detail: str
    """What was set, in words (the gains given, the limit)."""


def _read_only(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    view = a.view()
    view.flags.writeable = False
    return view


@dataclass(frozen=True, eq=False)
class Result:
    """A finished run (or one stopped early): its record and the scenario it ran.

    The arrays have one column per agent (:attr:`ids`: the scenario's agents, then the
    entering ones) and one row per recorded time (:attr:`t`); NaN where an agent is
    absent. They are read-only views of the record.
    """

    record: RunResult
    """Everything the run produced (what the files are written from)."""
    scenario: Scenario
    """The validated scenario that ran."""
    interventions: tuple[Intervention, ...] = ()
    """Changes made between steps (a stepped :class:`~circnav_phys.World`); with any,
    the run is not the scenario's alone, and ``summary.json`` lists them."""
    commanded: Mapping[int, int] = field(default_factory=dict)
    """Steps on which each agent's turn rate was commanded from outside instead of by
    its law (``World.step(commands=...)``), by agent id; with any, the run is not the
    scenario's alone, and ``summary.json`` lists them under ``external_commands``."""
    commanded_steps: int = 0
    """Steps with at least one command from outside."""
    saved_summary: Mapping[str, Any] | None = None
    """A result read back (:meth:`load`): its ``summary.json`` as written, which
    :attr:`summary` returns and :meth:`save` writes again; None for a run's own."""

    @classmethod
    def load(cls, path: str | os.PathLike[str], scenario: Scenario | str | os.PathLike[str]
             ) -> Result:
        """The Result that :meth:`save` or ``circnav run --out`` wrote into ``path``,
        from its files, without simulating: summary, trajectory, contacts, monitors,
        switches, interventions and outside commands; the figures are drawn again on
        demand (:meth:`plot`, :meth:`save`). ``scenario`` (a Scenario or its file) must
        be the one that ran: its digest is checked against summary.json's.

        What the files do not hold is not made up: ``record.tail`` and :attr:`checks`
        are empty (summary.json keeps the checks' verdict: ``summary["checks"]``). Raises
        :class:`~circnav_phys.results.load.ResultFilesError` (a ValueError) naming the
        problem when ``path`` is not a complete result set of that scenario."""
        from ..scenario.model import load_scenario
        from .load import read_results

        if not isinstance(scenario, Scenario):
            scenario = load_scenario(Path(scenario))
        record, summary = read_results(Path(path), scenario)
        interventions = tuple(
            Intervention(float(i["t"]), int(i["agent"]), i["action"], i["detail"])
            for i in summary.get("interventions", ()))
        outside = summary.get("external_commands", {})
        return cls(record, scenario, interventions,
                   {int(a): int(n) for a, n in outside.get("agents", {}).items()},
                   int(outside.get("steps", 0)), summary)

    def __repr__(self) -> str:
        return f"<Result {self.scenario.name!r}: {self.verdict}>"

    # -------------------------------------------------------------- the verdict

    @property
    def status(self) -> str:
        """``completed``, ``diverged``, ``aborted`` or ``error`` (a user's law failed)."""
        return self.record.status

    @property
    def reason(self) -> str:
        """Why the run stopped early; empty when it completed."""
        return self.record.reason

    @property
    def verdict(self) -> str:
        """The line to read first: ``SAFE: ...``, ``UNSAFE: ...`` or ``INCOMPLETE: ...``."""
        return verdict(self.record).text

    @property
    def safe(self) -> bool:
        """Completed without contact (the verdict ``SAFE``)."""
        return verdict(self.record).safety == "safe"

    @cached_property
    def summary(self) -> dict[str, Any]:
        """``summary.json`` as a mapping (keys in docs/cli.md), plus ``interventions``
        and ``external_commands`` when there were any (a loaded result: the file's)."""
        if self.saved_summary is not None:
            return json.loads(json.dumps(self.saved_summary))  # a copy of its own
        outside = ([f"turn rates commanded from outside (World.step(commands=...): agent(s)"
                    f" {', '.join(map(str, sorted(self.commanded)))} on"
                    f" {self.commanded_steps} step(s))"] if self.commanded else [])
        regained = sorted({i.agent for i in self.interventions if i.action == "set_gains"})
        if regained:  # the step's fixed points are not computed for a change of gains
            outside.append(f"gains changed between steps (World.set_gains: agent(s)"
                           f" {', '.join(map(str, regained))}; A*, the |A| floor and V(eq)"
                           " are of the gains in force at the end)")
        out = summary_dict(self.record, version(), self.scenario, outside=outside)
        if self.interventions:  # step-grid times, written as the other ones are
            out["interventions"] = [{**i._asdict(), "t": step_time(i.t, self.record.dt)}
                                    for i in self.interventions]
        if self.commanded:
            out["external_commands"] = {
                "steps": self.commanded_steps,
                "agents": {str(a): n for a, n in sorted(self.commanded.items())}}
        return out

    @property
    def checks(self) -> Mapping[str, Any]:
        """The theorems' conditions at t = 0 (``circnav check --json``'s report)."""
        return self.record.checks

    # -------------------------------------------------------------- arrays

    @property
    def t(self) -> npt.NDArray[np.float64]:
        """Recorded times (s), shape (T,)."""
        return _read_only(self.record.t)

    @property
    def x(self) -> npt.NDArray[np.float64]:
        """x positions (m), shape (T, N)."""
        return _read_only(self.record.x)

    @property
    def y(self) -> npt.NDArray[np.float64]:
        """y positions (m), shape (T, N)."""
        return _read_only(self.record.y)

    @property
    def gamma(self) -> npt.NDArray[np.float64]:
        """Headings (rad), wrapped to (-pi, pi], shape (T, N)."""
        return _read_only(self.record.gamma)

    @property
    def u(self) -> npt.NDArray[np.float64]:
        """Turn rate (rad/s) applied over [t_k, t_k+1), shape (T, N)."""
        return _read_only(self.record.u)

    @property
    def out_neighbour(self) -> npt.NDArray[np.int64]:
        """Out-neighbour id at each recorded time, -1 for none, shape (T, N)."""
        return _read_only(self.record.out_neighbour)

    @property
    def ids(self) -> npt.NDArray[np.int64]:
        """Agent id of each column, shape (N,)."""
        return _read_only(self.record.ids)

    @property
    def roles(self) -> tuple[str, ...]:
        """Role of each column: ``leader`` or ``follower``."""
        return self.record.roles

    # -------------------------------------------------------------- dataframes

    def to_frame(self) -> pd.DataFrame:
        """The trajectory as a tidy DataFrame: one row per recorded time and present
        agent, columns ``t`` (s), ``agent``, ``role``, ``x``, ``y`` (m), ``gamma`` (rad),
        ``u`` (rad/s), ``out_neighbour`` (an id; missing for none)."""
        import pandas as pd

        r = self.record
        n_t, n = r.x.shape
        here = np.isfinite(r.x).ravel()
        out = r.out_neighbour.ravel()[here]
        frame = pd.DataFrame({
            "t": np.repeat(r.t, n)[here],
            "agent": np.tile(r.ids, n_t)[here],
            "role": pd.Categorical(np.tile(np.array(r.roles, dtype=object), n_t)[here],
                                   categories=["leader", "follower"]),
            "x": r.x.ravel()[here], "y": r.y.ravel()[here],
            "gamma": r.gamma.ravel()[here], "u": r.u.ravel()[here],
            "out_neighbour": pd.arrays.IntegerArray(out, out < 0),
        })
        return frame

    @property
    def contacts(self) -> pd.DataFrame:
        """Contact episodes, as ``contacts.csv``: pair ``a``, ``b``, ``start``, ``end``
        (s; NaN while still open), ``min_distance``, ``penetration`` (m), contact point
        ``x``, ``y`` (m), ``detectors``."""
        return _frame(Contact._fields, self.record.contacts)

    @property
    def monitors(self) -> pd.DataFrame:
        """Runtime monitor events, as ``monitors.csv``: ``t`` (s), ``agent``, ``kind``,
        ``value``, ``detail``."""
        return _frame(MonitorEvent._fields, self.record.monitors)

    @property
    def switches(self) -> pd.DataFrame:
        """Out-neighbour changes, as ``switches.csv``: ``t`` (s), ``agent``, ``old``,
        ``new`` (missing: none)."""
        frame = _frame(Switch._fields, self.record.switches)
        for col in ("old", "new"):
            frame[col] = frame[col].astype("Int64")
        return frame

    # -------------------------------------------------------------- figures and files

    def plot(self, which: str = "overview", *, ax: Axes | None = None) -> Figure:
        """One of the figures ``circnav run`` draws (:data:`FIGURES`), as a matplotlib
        figure (headless: show it, or ``fig.savefig``). ``ax``: draw a single panel
        into an axes of your own (not for the overview)."""
        from ..figures import run as render

        if not isinstance(which, str) or which not in FIGURES:
            near = suggest(which, FIGURES) if isinstance(which, str) else ""
            raise ValueError(f"no figure {which!r}{near} (figures: {', '.join(FIGURES)})")
        if which == "overview" and ax is not None:
            raise ValueError("the overview is four panels: it takes no ax")
        if ax is not None:
            from matplotlib.axes import Axes as _Axes

            if not isinstance(ax, _Axes):
                raise TypeError(f"ax must be a matplotlib Axes (fig.add_subplot()), got"
                                f" {type(ax).__name__}")
        r = self.record
        draw = {"overview": lambda r, ax: render.plot_overview(r),
                "interaction_graph": lambda r, ax: render.plot_graph(
                    r, ax, ranges=sensing_ranges(self.scenario)),
                "trajectories": render.plot_trajectories,
                "distance_from_target": render.plot_distance_from_target,
                "control_inputs": render.plot_control_inputs,
                "inter_agent_distances": render.plot_inter_agent_distances,
                "out_neighbours": render.plot_out_neighbours}[which]
        with _users_backend():
            return draw(r, ax)

    def save(self, out: str | os.PathLike[str], *, figures: bool = True,
             force: bool = False) -> list[Path]:
        """Write what ``circnav run --out OUT`` writes, the same way: the directory is
        claimed (locked), a previous result set of the same scenario is replaced whole,
        another scenario's is refused unless ``force``. Returns the files written.

        Raises OSError if ``out`` cannot be used (FileExistsError: it holds another
        scenario's results). A figure that cannot be drawn is a RuntimeWarning; every
        other file is written.
        """
        from ..figures.run import save_figures
        from .outdir import OutputError, claim, results_problem
        from .summary import write_results

        path = Path(out)
        try:
            claimed = claim(path)
        except OutputError as exc:
            raise OSError(f"cannot write results: {exc}") from None
        with claimed:
            problem = results_problem(path, self.scenario.digest())
            if problem and not force:
                raise FileExistsError(f"refusing to write: {problem} (force=True replaces"
                                      " it, or use another directory)")
            write_results(self.record, claimed.staging, version(), self.scenario)
            if self.interventions or self.commanded or self.saved_summary is not None:
                atomic_write(claimed.staging / "summary.json",
                             (json.dumps(self.summary, indent=2) + "\n").encode())
            names = claimed.commit()  # the data are safe before any figure is drawn
            claimed.ready()
            try:
                failures = (save_figures(self.record, claimed.staging,
                                         ranges=sensing_ranges(self.scenario))
                            if figures else [])
                names = claimed.commit()
            except OSError as exc:  # a full disk while drawing: the data stay written
                claimed.ready(keep=False)
                failures = []
                warnings.warn(f"figures not written ({exc}); the data files are",
                              RuntimeWarning, stacklevel=2)
        for f in failures:
            warnings.warn(f"figure {f.name} not drawn: {f.reason}", RuntimeWarning,
                          stacklevel=2)
        return [path / name for name in names]


@contextmanager
def _users_backend() -> Iterator[None]:
    """Draw headless (render.py selects Agg), then give back the backend the user had
    chosen, if any: a notebook's inline backend is what displays the figure returned
    (switching back closes pyplot's figures; the returned one stays drawable)."""
    import importlib

    import matplotlib

    chosen = _chosen_backend()
    if chosen is not None and chosen.startswith("module://"):
        # Import it while it is still the backend: an IPython backend (the inline one)
        # hooks itself in on import only if it is the backend then.
        with suppress(ImportError):
            importlib.import_module(chosen.removeprefix("module://"))
    try:
        yield
    finally:
        if chosen is not None and chosen.lower() != "agg":
            matplotlib.use(chosen, force=True)


def _chosen_backend() -> str | None:
    """The backend the user (or their kernel, MPLBACKEND) chose; None if none was."""
    import matplotlib

    try:
        return matplotlib.get_backend(auto_select=False)
    except TypeError:  # matplotlib < 3.10
        chosen: str | None = matplotlib.rcParams._get_backend_or_none()  # type: ignore[attr-defined]
        return chosen


def sensing_ranges(scenario: Scenario) -> list[float]:
    """Each agent's sensing range (m, inf: unlimited), in column order, as the figures
    shade them."""
    default = scenario.sensor.range if scenario.sensor.range is not None else math.inf
    return [a.sensor_range or default for a in scenario.all_agents]


def _frame(columns: tuple[str, ...], rows: Sequence[tuple[Any, ...]]) -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame([tuple(r) for r in rows], columns=list(columns))
