"""A path found on the tangent graph (:class:`GraphPath`), how it is read back from the search
(:func:`reconstruct`), and the error of a crossing graph too large to search
(:class:`GraphTooLargeError`); internal module of :mod:`riskopt.planners.graph`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import RiskoptError
from ..geometry import Arc, Straight

__all__ = ["GraphPath", "GraphTooLargeError", "reconstruct"]

_S = -1
_T = -2


class GraphTooLargeError(RiskoptError):
    """The weighted crossing graph would test more segments than its budget allows.

    Parameters
    ----------
    tested, budget : int
        Segments tested so far and the budget (:data:`riskopt.planners.graph.MAX_SEGMENTS`).
    kind : str
        ``"crossing"`` (the weighted graph) or ``"zero-risk"``.
    """

    def __init__(self, tested: int, budget: int, kind: str = "crossing"):
        self.tested, self.budget = int(tested), int(budget)
        super().__init__(f"the {kind} graph needs more than {self.budget} segment tests "
                         f"({self.tested} so far); too many zones for the exact {kind} graph")


@dataclass
class GraphPath:
    """A path found on the tangent graph: pieces, their disks and turns, the search cost."""

    pieces: list
    arcs: list          # (disk index, sweep, length) of each arc piece
    cost: float
    stats: dict


def reconstruct(graph, parent: dict, cost: float) -> GraphPath:
    """The path of the A* search ``graph`` (a TangentGraph) ending at T with cost ``cost``."""
    steps = []
    v = _T
    while v != _S:
        u, info = parent[v]
        steps.append((u, v, info))
        v = u
    steps.reverse()
    d = graph.d
    pieces: list = []
    arcs: list = []
    pend = None  # (disk, start angle, sweep)

    def flush():
        nonlocal pend
        if pend is not None:
            i, a0, sw = pend
            if abs(sw) * d.r[i] > 0:
                pieces.append(Arc(d.c[i], float(d.r[i]), a0, sw))
                arcs.append((i, sw, abs(sw) * float(d.r[i])))
            pend = None

    for u, v, info in steps:
        if info[0] == "arc":
            _, i, gidx, sgn = info
            circ = graph.circ[i]
            sw = sgn * float(circ.gap[gidx])
            if pend is not None and pend[0] == i and (pend[2] > 0) == (sw > 0):
                pend = (i, pend[1], pend[2] + sw)
            else:
                flush()
                a_u = float(circ.ang[circ.index[u]])
                pend = (i, a_u, sw)
        else:
            flush()
            if info[0] == "seg":
                a = np.array(graph.pos[u])
                b = np.array(graph.pos[v])
                if pieces:
                    a = np.array(pieces[-1].end)
                if math.hypot(*(b - a)) > 0:
                    pieces.append(Straight(a, b))
    flush()
    if not pieces:
        pieces.append(Straight(graph.S, graph.T))
    return GraphPath(pieces, arcs, cost, dict(graph.stats))
