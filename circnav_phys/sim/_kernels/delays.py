"""Delayed measurements in the step (compiled; circnav_phys.scenario.delays says what they mean).

With ``sensor.delay`` = D steps, the law of step k uses the readings taken at step k - D:

- a follower's reading of its out-neighbour: every sample's fresh readings (graph.py's
  ``held_j``, ``held``, ``e2_bar``, the neighbour's turn rate included) go into a ring
  with one slot per sample (:func:`push`, after the laws of a sampling step), and before
  the laws of every step :func:`pull` copies the newest slot taken at or before k - D
  into the arrays the law reads (``use_*``); none yet (k < D): no reading (the law
  holds), or with ``sensor.delay_start: first_reading`` step 0's (at step 0 itself the
  fresh readings, the neighbour's rate read at the sample, as the undelayed law does).
  ``communication_delay`` = C steps, if not D, takes the neighbour's turn rate from the
  newest slot at or before k - C instead (each slot also holds every agent's rate of
  its step); C = 0 reads it at the sample itself (laws.guide's ``rate_now``);
- a leader's measurement of the target: a ring of D + 1 steps of (own position, target
  position) per column (:func:`leader_inputs`), since the leader law uses them only
  through their difference; the own heading stays current. Before step D: nan (the law
  holds), or with ``first_reading`` step 0's.

An agent's own state is never delayed. Without a delay none of this runs and the law
reads the fresh arrays themselves.
"""

from __future__ import annotations

import math

import numpy as np

from . import jit
from .laws import H_RATE, ROLE_LEADER


@jit
def leader_inputs(k: int, delay: int, first: bool, role: np.ndarray, present: np.ndarray,
                  pos: np.ndarray, tx: float, ty: float, ring: np.ndarray,
                  lin: np.ndarray) -> None:
    """Write step k's (x, y, target x, target y) of every leader into the ring, then put
    step k - delay's into ``lin`` (where the leader was not present then: nan); before
    step ``delay``, step 0's if ``first`` (``delay_start: first_reading``), else nan."""
    size = ring.shape[0]  # delay + 1
    now = k % size
    then = (k - delay) % size if k >= delay else 0  # step 0's slot: kept until k = size
    arrived = k >= delay or first
    for c in range(role.shape[0]):
        if role[c] != ROLE_LEADER:
            continue
        if present[c]:
            ring[now, c, 0] = pos[c, 0]
            ring[now, c, 1] = pos[c, 1]
            ring[now, c, 2] = tx
            ring[now, c, 3] = ty
        else:
            ring[now, c, :] = math.nan
        for q in range(4):
            lin[c, q] = ring[then, c, q] if arrived else math.nan


@jit
def _newest(stamps: np.ndarray, at_most: int) -> int:
    """The ring slot with the largest step <= ``at_most`` (-1: none)."""
    best = -1
    for s in range(stamps.shape[0]):
        if 0 <= stamps[s] <= at_most and (best < 0 or stamps[s] > stamps[best]):
            best = s
    return best


@jit
def pull(k: int, delay: int, comm: int, first: bool, rate_from_body: bool, sampled: bool,
         stamps: np.ndarray, ring_j: np.ndarray, ring_held: np.ndarray,
         ring_e2: np.ndarray, ring_u: np.ndarray, held_j: np.ndarray, held: np.ndarray,
         e2_bar: np.ndarray, use_j: np.ndarray, use_held: np.ndarray,
         use_e2: np.ndarray) -> bool:
    """The readings the laws of step k use: the newest slot taken at or before k - delay,
    and (``comm`` != ``delay``, body rates) the neighbour's turn rate from the newest at or
    before k - comm; with ``first`` (``delay_start: first_reading``) at or before
    max(k - delay, 0) and max(k - comm, 0), and at step 0, whose sample enters the ring
    only after the laws, the fresh readings ``held_j``/``held``/``e2_bar`` with the rate
    read at the sample. Returns whether the rate is to be read at this sample itself
    (comm = 0 at a sampling step, or that step 0: laws.guide's ``rate_now``)."""
    n = use_j.shape[0]
    slot = _newest(stamps, max(k - delay, 0) if first else k - delay)
    if first and slot < 0:  # step 0: the readings as taken (nothing is in the ring yet)
        for c in range(n):
            use_j[c] = held_j[c]
            use_e2[c] = e2_bar[c]
            for q in range(use_held.shape[1]):
                use_held[c, q] = held[c, q]
        return rate_from_body and sampled
    for c in range(n):
        if slot < 0:
            use_j[c] = -1
            use_e2[c] = math.nan
            continue
        use_j[c] = ring_j[slot, c]
        use_e2[c] = ring_e2[slot, c]
        for q in range(use_held.shape[1]):
            use_held[c, q] = ring_held[slot, c, q]
    if comm == delay or not rate_from_body:
        return False
    if comm == 0 and sampled:
        return True
    rate_slot = _newest(stamps, max(k - comm, 0) if first else k - comm)
    for c in range(n):
        j = use_j[c]
        if j < 0:
            continue
        if rate_slot < 0:
            use_j[c] = -1  # the neighbour's rate has not arrived yet: no reading
            use_e2[c] = math.nan
        else:
            use_held[c, H_RATE] = ring_u[rate_slot, j]
    return False


@jit
def push(k: int, count: int, stamps: np.ndarray, held_j: np.ndarray, held: np.ndarray,
         e2_bar: np.ndarray, u: np.ndarray, ring_j: np.ndarray, ring_held: np.ndarray,
         ring_e2: np.ndarray, ring_u: np.ndarray) -> int:
    """The fresh readings of step k's sample (and every agent's rate of the step) into
    the ring's next slot; returns the new count of samples pushed."""
    slot = count % stamps.shape[0]
    stamps[slot] = k
    for c in range(held_j.shape[0]):
        ring_j[slot, c] = held_j[c]
        ring_e2[slot, c] = e2_bar[c]
        ring_u[slot, c] = u[c]
        for q in range(held.shape[1]):
            ring_held[slot, c, q] = held[c, q]
    return count + 1
