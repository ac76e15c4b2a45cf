"""What a run keeps of its states: preallocated arrays, one row per recorded step.

``recording.every`` keeps one step in k (the last state is always kept);
``recording.keep: summary`` keeps the first and last frames only, so memory does not
grow with the duration.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from ..scenario.model import Scenario
from ._kernels import safety as ksafety

__all__ = ["Recorder"]

FloatArray = npt.NDArray[np.float64]

#: Up to this many agents the recorded-frame minimum distance is a dense matrix.
_DENSE_PAIRS_MAX = 256


class Recorder:
    """Preallocated arrays, one row per recorded step (every ``recording.every``).

    The world writes the rows (a compiled call, in the step or after it): the recorder
    says which row a step's state goes in (:meth:`row`) and whether the previous row's
    command is still to be filled (``u[k]`` is the command over [t_k, t_k+1)).
    ``recording.keep: summary`` keeps two rows only: the frame at t = 0 and the latest
    one (the final state, after the world's last frame), so memory is bounded whatever
    the duration.

    ``filter_acc``: the safety filter's per-column counters when some agent is filtered
    (issue 22); each row then keeps the agent-steps the filter had changed a command in
    before it (``filter_before``; RunResult.filter_active is their differences).
    """

    def __init__(self, s: Scenario, n_agents: int,
                 filter_acc: npt.NDArray[np.float64] | None = None) -> None:
        self.every = s.recording.every
        self.summary = s.recording.keep == "summary"
        rows = 2 if self.summary else s.n_steps // self.every + 2
        self.t = np.full(rows, np.nan)
        self.x = np.full((rows, n_agents), np.nan)
        self.y = np.full((rows, n_agents), np.nan)
        self.gamma = np.full((rows, n_agents), np.nan)
        self.u = np.full((rows, n_agents), np.nan)
        self.out = np.full((rows, n_agents), -1, dtype=np.int64)
        self._filter_acc = filter_acc
        self.filter_before = None if filter_acc is None else np.zeros(rows)
        self.n = 0
        self._last_k = -1
        self._u_filled = False  # summary: the previous row's command is already set

    def row(self, k: int) -> tuple[int, bool] | None:
        """Where step ``k``'s state goes, and whether to fill the previous row's command
        then; None if step ``k`` is already recorded (one row per step)."""
        if k == self._last_k:
            return None
        self._last_k = k
        i = self.n
        if self.filter_before is not None and self._filter_acc is not None:
            self.filter_before[i] = self._filter_acc[:, ksafety.A_ACTIVE].sum()
        fill = i > 0 and not self._u_filled
        self._u_filled = False
        self.n += 1
        return i, fill

    def due(self, k: int, u: FloatArray) -> bool:
        """Whether step ``k`` (just completed) is one to record (every ``recording.every``);
        in ``summary`` mode, fills row 0's command after the first step instead."""
        if self.summary:
            if self.n == 1 and not self._u_filled:  # row 0's command, over [0, dt)
                self.u[0] = np.where(np.isfinite(self.x[0]), u, np.nan)
                self._u_filled = True
            return False
        return k % self.every == 0

    def sampled_min_distance(self) -> tuple[float, float]:
        best, when = math.inf, math.nan
        for i in range(self.n):
            p = np.column_stack([self.x[i], self.y[i]])
            p = p[np.isfinite(p[:, 0])]
            if len(p) < 2:
                continue
            if len(p) <= _DENSE_PAIRS_MAX:
                d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
                d[np.diag_indices(len(p))] = np.inf
                m = float(d.min())
            else:  # the nearest pair from a k-d tree: N^2 distances would be N^2 memory
                _, near = cKDTree(p).query(p, k=2)
                gaps = np.hypot(*(p[near[:, 1]] - p).T)
                m = float(gaps.min())
            if m < best:
                best, when = m, float(self.t[i])
        return best, when
