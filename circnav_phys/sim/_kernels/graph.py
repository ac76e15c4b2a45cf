"""The interaction graph at a sensing sample (compiled twin of topology.py).

:func:`commit_sample` takes what every follower sensed (one sample, all followers) and
does, with arrays, what :func:`circnav_phys.sim.topology.choose_out` and
:func:`circnav_phys.sim.topology.build_graph` do with dicts, then holds each follower's
reading of its out-neighbour until the next sample and updates the graph's monitors.
Agents are columns; ties and orders go by agent id (``id_rank``), as in topology.py.
"""

from __future__ import annotations

import math

import numpy as np

from . import jit
from .events import event as _event
from .laws import (
    H_ALPHA,
    H_BEARING,
    H_HEADING,
    H_RANGE,
    H_RATE,
    H_SPEED,
    ROLE_LEADER,
    derived_e2_bar,
    wrap,
)
from .work import take

ABSENT = -3  # an out-edge entry for a column that is not in the graph
UNSET = -2  # static topology: a follower that has not picked yet

# Monitor kinds set here (columns of the world's monitor on-state, after laws.py's).
MON_UNSEEN, MON_NO_PATH = 3, 4
# no_path reasons (topology.Graph.no_path): 'cycle', 'no neighbour', 'follows <id>'.
NP_NONE, NP_CYCLE, NP_NO_NEIGHBOUR, NP_FOLLOWS = 0, 1, 2, 3
@jit
def build_graph(out: np.ndarray, role: np.ndarray, id_order: np.ndarray,
                id_rank: np.ndarray, order: np.ndarray, root: np.ndarray,
                reason: np.ndarray, culprit: np.ndarray) -> int:
    """:func:`circnav_phys.sim.topology.build_graph` on columns; returns len(order).

    ``out``: each column's out-edge (-1 none, ABSENT not in the graph); leaders' edges
    are ignored. Fills ``root`` (the leader each path ends at, -1 none), ``reason`` and
    ``culprit`` (no_path: NP_* and the column named by 'follows'), and ``order``:
    leaders and followers with a path by (depth, id), then the others by id.
    """
    n = out.shape[0]
    depth = np.zeros(n, np.int64)
    known = np.zeros(n, np.bool_)  # root decided (a leader, or a path to one)
    stamp = np.full(n, -1, np.int64)  # chain membership, per starting agent
    where = np.zeros(n, np.int64)  # position in the chain
    chain = np.empty(n, np.int64)
    for c in range(n):
        reason[c] = NP_NONE
        culprit[c] = -1
        root[c] = -1
        if out[c] != ABSENT and role[c] == ROLE_LEADER:
            root[c] = c
            known[c] = True
    for i in id_order:
        if out[i] == ABSENT:
            continue
        length = 0
        k = int(i)
        while (k >= 0 and not known[k] and reason[k] == NP_NONE and stamp[k] != i):
            stamp[k] = i
            where[k] = length
            chain[length] = k
            length += 1
            k = -1 if role[k] == ROLE_LEADER else out[k]
            if k == ABSENT:
                k = -1
        if length == 0:
            continue
        if k >= 0 and known[k]:
            for m in range(length):
                c = chain[length - 1 - m]
                root[c] = root[k]
                depth[c] = depth[k] + m + 1
                known[c] = True
            continue
        if k < 0:  # the chain ends at a follower that senses nobody
            length -= 1
            who = chain[length]
            reason[who] = NP_NO_NEIGHBOUR
        elif stamp[k] == i and reason[k] == NP_NONE and not known[k]:  # a cycle
            who = k
            for m in range(where[k], length):
                reason[chain[m]] = NP_CYCLE
            length = where[k]
        else:  # joins a chain already known to have no path
            who = k
        if reason[who] == NP_FOLLOWS:
            inherited_reason, inherited_culprit = NP_FOLLOWS, culprit[who]
        else:
            inherited_reason, inherited_culprit = NP_FOLLOWS, who
        for m in range(length):
            reason[chain[m]] = inherited_reason
            culprit[chain[m]] = inherited_culprit
    n_order = 0
    keys = np.empty(n, np.int64)
    cols = np.empty(n, np.int64)
    for c in range(n):
        if out[c] != ABSENT and known[c]:
            keys[n_order] = depth[c] * n + id_rank[c]
            cols[n_order] = c
            n_order += 1
    ranked = np.argsort(keys[:n_order])
    for m in range(n_order):
        order[m] = cols[ranked[m]]
    for i in id_order:
        if out[i] != ABSENT and reason[i] != NP_NONE:
            order[n_order] = i
            n_order += 1
    return n_order


@jit
def commit_sample(t: float, obs: np.ndarray, start: np.ndarray, s_col: np.ndarray,
                  s_vals: np.ndarray, present: np.ndarray, role: np.ndarray,
                  id_order: np.ndarray, id_rank: np.ndarray, static: bool,
                  fixed: np.ndarray, out: np.ndarray, gamma: np.ndarray,
                  speed: np.ndarray, estimate: bool, prev: np.ndarray, held_j: np.ndarray,
                  held: np.ndarray, order: np.ndarray, root: np.ndarray,
                  reason: np.ndarray, culprit: np.ndarray, fol_e1: np.ndarray,
                  fol_e2: np.ndarray, sigma: np.ndarray, default_sigma: float,
                  e2_bar: np.ndarray, on: np.ndarray, events: np.ndarray,
                  switches: np.ndarray, work: np.ndarray) -> tuple[int, int, int]:
    """Choose out-edges from one sample, rebuild the graph if they changed, hold readings.

    ``s_vals`` (S, 3): range, bearing, alpha of each sighting, observer ``b``'s in
    ``start[b]:start[b+1]``. ``out`` holds the previous effective edges on entry and the
    new ones on return; ``order``/``root``/``reason``/``culprit``/``e2_bar`` are
    rewritten only when the edges changed. ``prev`` (n, 3): the rate estimator's last
    sample per follower (neighbour, t, heading). Returns (len(order) or -1 if the graph
    is unchanged, monitor events written, switches written). ``work``: integer scratch
    (work.py) for the new edges.
    """
    n = out.shape[0]
    new, at = take(work, 0, n)
    pick_at, _ = take(work, at, n)  # the sighting index of each follower's edge
    new[:] = ABSENT
    pick_at[:] = -1
    n_ev = 0
    for b in range(obs.shape[0]):
        c = obs[b]
        if role[c] == ROLE_LEADER:
            continue  # an observer for its safety filter only: leaders do not follow
        best = -1
        for q in range(start[b], start[b + 1]):
            if best < 0:
                best = q
                continue
            a_q = s_vals[q, 2]
            a_b = s_vals[best, 2]
            if a_q > a_b or (a_q == a_b and id_rank[s_col[q]] < id_rank[s_col[best]]):
                best = q
        pick = -1 if best < 0 else s_col[best]
        unseen = -1
        if static:
            j = pick if fixed[c] == UNSET else fixed[c]
            if fixed[c] != UNSET and j >= 0 and not present[j]:
                j = pick  # its neighbour has left the run: pick once more
            fixed[c] = j
            if j >= 0:
                found = -1
                for q in range(start[b], start[b + 1]):
                    if s_col[q] == j:
                        found = q
                if found < 0:
                    unseen = j
                    j = -1
                best = found if j >= 0 else -1
            pick = j
        new[c] = pick
        pick_at[c] = best if pick >= 0 else -1
        if unseen >= 0:
            if not on[c, MON_UNSEEN]:
                on[c, MON_UNSEEN] = True
                n_ev = _event(events, n_ev, t, c, MON_UNSEEN, math.nan, unseen, 0.0)
        else:
            on[c, MON_UNSEEN] = False
    for c in range(n):
        if present[c] and role[c] == ROLE_LEADER:
            new[c] = -1
    changed = False
    for c in range(n):
        if new[c] != out[c]:
            changed = True
    n_sw = 0
    n_order = -1
    if changed:
        had_graph = False
        for c in range(n):
            if out[c] != ABSENT:
                had_graph = True
        if had_graph:
            for c in range(n):
                if (new[c] != ABSENT and role[c] != ROLE_LEADER and out[c] != ABSENT
                        and out[c] != new[c] and n_sw < switches.shape[0]):
                    switches[n_sw, 0] = c
                    switches[n_sw, 1] = out[c]
                    switches[n_sw, 2] = new[c]
                    n_sw += 1
        n_order = build_graph(new, role, id_order, id_rank, order, root, reason, culprit)
        for i in id_order:
            if new[i] == ABSENT:
                continue
            if reason[i] != NP_NONE:
                if not on[i, MON_NO_PATH]:
                    on[i, MON_NO_PATH] = True
                    n_ev = _event(events, n_ev, t, i, MON_NO_PATH, math.nan, reason[i],
                                  culprit[i])
        for c in range(n):
            if new[c] != ABSENT and reason[c] == NP_NONE:
                on[c, MON_NO_PATH] = False
        for c in range(n):
            e2_bar[c] = math.nan
            j = new[c]
            if new[c] == ABSENT or role[c] == ROLE_LEADER or j < 0:
                continue
            if not math.isnan(fol_e2[c]):
                e2_bar[c] = fol_e2[c]
            else:
                s = default_sigma if root[c] < 0 else sigma[root[c]]
                e2_bar[c] = derived_e2_bar(speed[c] / speed[j], fol_e1[c], s)
        for c in range(n):
            out[c] = new[c]
    # Sample-and-hold: each follower's reading of its out-neighbour, until the next one.
    for c in range(n):
        held_j[c] = -1
    for b in range(obs.shape[0]):
        c = obs[b]
        j = new[c]
        q = pick_at[c]
        if j < 0:
            continue
        rate = math.nan
        if estimate:
            if prev[c, 0] == j and t > prev[c, 1]:
                rate = wrap(gamma[j] - prev[c, 2]) / (t - prev[c, 1])
            else:
                rate = 0.0
            prev[c, 0] = j
            prev[c, 1] = t
            prev[c, 2] = gamma[j]
        held_j[c] = j
        held[c, H_RANGE] = s_vals[q, 0]
        held[c, H_BEARING] = s_vals[q, 1]
        held[c, H_ALPHA] = s_vals[q, 2]
        held[c, H_HEADING] = gamma[j]
        held[c, H_RATE] = rate
        held[c, H_SPEED] = speed[j]
    return n_order, n_ev, n_sw
