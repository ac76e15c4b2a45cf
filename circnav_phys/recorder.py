"""What a run keeps of its states: preallocated arrays, one row per recorded step.

``recording.every`` keeps one step in k (the last state is always kept);
``recording.keep: summary`` keeps the first and last frames only, so memory does not
grow with the duration.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from .scenario import Scenario

if TYPE_CHECKING:
    from .world import World

__all__ = ["Recorder"]

FloatArray = npt.NDArray[np.float64]

#: Up to this many agents the recorded-frame minimum distance is a dense matrix.
_DENSE_PAIRS_MAX = 256


class Recorder:
    """Preallocated arrays, one row per recorded step (every ``recording.every``).

    ``recording.keep: summary`` keeps two rows only: the frame at t = 0 and the latest
    one (the final state, after :meth:`finish`), so memory is bounded whatever the
    duration.
    """

    def __init__(self, s: Scenario, n_agents: int) -> None:
        self.every = s.recording.every
        self.summary = s.recording.keep == "summary"
        rows = 2 if self.summary else s.n_steps // self.every + 2
        self.t = np.full(rows, np.nan)
        self.x = np.full((rows, n_agents), np.nan)
        self.y = np.full((rows, n_agents), np.nan)
        self.gamma = np.full((rows, n_agents), np.nan)
        self.u = np.full((rows, n_agents), np.nan)
        self.out = np.full((rows, n_agents), -1, dtype=np.int64)
        self.n = 0
        self._last_k = -1
        self._u_filled = False  # summary: the previous row's command is already set

    def record(self, w: World) -> None:
        """Record the world's current state as the next row (once per step)."""
        if w.k == self._last_k:
            return
        self._last_k = w.k
        i = self.n
        self.t[i] = w.t
        self.x[i] = np.where(w.present, w.pos[:, 0], np.nan)
        self.y[i] = np.where(w.present, w.pos[:, 1], np.nan)
        self.gamma[i] = np.where(w.present, w.gamma, np.nan)
        self.u[i] = np.where(w.present, w.u, np.nan)
        for aid, j in w.graph.out.items():
            self.out[i, w.col[aid]] = -1 if j is None else j
        if i > 0 and not self._u_filled:
            # u[k] is the command over [t_k, t_k+1): fill the previous row
            self.u[i - 1] = np.where(np.isfinite(self.x[i - 1]), w.u, np.nan)
        self._u_filled = False
        self.n += 1

    def maybe_record(self, w: World) -> None:
        """Record if this step is one of every ``recording.every``."""
        if self.summary:
            if self.n == 1 and not self._u_filled:  # row 0's command, over [0, dt)
                self.u[0] = np.where(np.isfinite(self.x[0]), w.u, np.nan)
                self._u_filled = True
            return
        if w.k % self.every == 0:
            self.record(w)

    def finish(self, w: World) -> None:
        """Record the final state; its u repeats the last applied command."""
        self.record(w)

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
