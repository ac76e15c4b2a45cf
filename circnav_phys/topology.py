"""The interaction graph: nearest-neighbour out-edges (SPEC section 6).

Every follower's out-neighbour is the sensed agent with the largest subtended angle,
i.e. the nearest; ties go to the lowest id. Leaders do not follow. From the edges this
module derives the order in which laws are evaluated (leaders first, then down the
graph, so each follower sees its out-neighbour's *current* turn rate) and each
follower's path to a leader (Assumption assump:infor_flow).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

__all__ = ["Graph", "build_graph", "nearest"]


class Graph(NamedTuple):
    """The graph at one instant, by agent id."""

    out: Mapping[int, int | None]
    """Out-neighbour of every present agent (None for leaders and lone followers)."""
    order: tuple[int, ...]
    """Evaluation order: leaders, then followers down the graph, then the rest."""
    root: Mapping[int, int | None]
    """The leader each follower's path ends at; None if it has no path."""
    no_path: Mapping[int, str]
    """Followers without a path to a leader, with the reason ('cycle', 'no neighbour',
    or 'follows <id>' for a follower whose chain ends at such an agent)."""


def nearest(candidates: Sequence[tuple[int, float]]) -> int | None:
    """The nearest of ``(id, distance)`` candidates; ties to the lowest id."""
    if not candidates:
        return None
    return min(candidates, key=lambda c: (c[1], c[0]))[0]


def build_graph(out: Mapping[int, int | None], leaders: set[int]) -> Graph:
    """Order and roots for out-edges ``out`` (leaders' entries are ignored)."""
    edges = {i: (None if i in leaders else j) for i, j in out.items()}
    root: dict[int, int | None] = {i: i for i in edges if i in leaders}
    depth: dict[int, int] = dict.fromkeys(root, 0)
    no_path: dict[int, str] = {}
    for i in sorted(edges):
        chain: list[int] = []
        k: int | None = i
        while k is not None and k not in root and k not in no_path and k not in chain:
            chain.append(k)
            k = edges.get(k)
        if not chain:
            continue
        if k is not None and k in root:
            for n, c in enumerate(reversed(chain), start=1):
                root[c], depth[c] = root[k], depth[k] + n
            continue
        if k is None:  # the chain ends at a follower that senses nobody
            culprit = chain.pop()
            no_path[culprit] = "no neighbour"
        elif k in chain:  # the chain closes on itself
            culprit = k
            for c in chain[chain.index(k):]:
                no_path[c] = "cycle"
            chain = chain[: chain.index(k)]
        else:  # the chain joins one already known to have no path
            culprit = k
        inherited = no_path[culprit]
        for c in chain:
            no_path[c] = inherited if inherited.startswith("follows") else f"follows {culprit}"
    for i in no_path:
        root[i] = None
    ordered = sorted((i for i in edges if root.get(i) is not None), key=lambda i: (depth[i], i))
    rest = sorted(no_path)
    return Graph(dict(edges), tuple(ordered + rest), root, no_path)
