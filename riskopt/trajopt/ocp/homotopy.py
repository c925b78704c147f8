"""Homotopy classes: which way round the zones a ground track goes.

:func:`way_round` is a track's winding number about every zone centre (closed by the problem's
reference line); :func:`track` samples a trajectory densely enough for it; :func:`distinct`
keeps the best of the candidates that go round the zones the same way (the multi-start solves
one seed per class).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...dynamics import Trajectory
from ...problem import Problem

__all__ = ["way_round", "track", "distinct"]


def way_round(points: Any, problem: Problem) -> tuple:
    """The homotopy class of a ground track: its winding number about every zone centre.

    The track (``points``, shape (n, 2), m, dense enough that it never jumps over a centre) is
    closed by the problem's reference line: from its end along the exit side (a free exit) to
    the reference goal, straight back to the reference start (:meth:`Problem.endpoints`), and
    along the entry side to its start.  A centre lying on the reference line is treated as
    lying just to its left.  Tracks with equal results go round the zones the same way.

    Parameters
    ----------
    points : array_like, shape (n, 2)
    problem : Problem

    Returns
    -------
    tuple of (int, int)
        ``(zone index, winding number)`` for the zones with a non-zero winding number: +1 (-1)
        when the track and the reference line, closed into a loop, go counter-clockwise
        (clockwise) round the zone's centre.

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> from riskopt.zones import CircleZone
    >>> p = Problem("p", [CircleZone([5, 0], 1.0)], start=[0, 0], goal=[10, 0])
    >>> way_round([[0, 0], [5, 2], [10, 0]], p)      # over the top: clockwise round (5, 0)
    ((0, -1),)
    >>> way_round([[0, 0], [5, -2], [10, 0]], p)     # below: the reference line's class
    ()
    >>> way_round([[0, 0], [5, -2], [6, 3], [4, 3], [5, -3], [10, 0]], p)   # a loop round it
    ((0, 1),)
    """
    pts = np.asarray(points, dtype=float)[:, 0:2]
    S, G = problem.endpoints()
    loop = np.concatenate([pts, [G], [S], pts[:1]])
    zs = problem.zones
    centers = [tuple(c) for c in zs.centers]
    for i in zs.polygon_ids:
        zone = zs[int(i)]
        centers.append(tuple(np.asarray(zone.polygon.centroid.coords)[0]))
    ids = [int(i) for i in zs.circle_ids] + [int(i) for i in zs.polygon_ids]
    if not centers:
        return ()
    c = np.array(centers, dtype=float)
    L = float(np.hypot(*(G - S)))
    if L > 0:
        u = (G - S) / L
        n = np.array([-u[1], u[0]])
        rel = c - S
        along = rel @ u
        off = rel @ n
        on = (np.abs(off) <= 1e-9 * max(1.0, L)) & (along >= 0) & (along <= L)
        c = c + np.where(on, 1e-7 * max(1.0, L), 0.0)[:, None] * n[None, :]
    ang = np.arctan2(loop[None, :, 1] - c[:, None, 1], loop[None, :, 0] - c[:, None, 0])
    d = np.diff(ang, axis=1)
    d = (d + math.pi) % (2 * math.pi) - math.pi
    wind = np.rint(d.sum(axis=1) / (2 * math.pi)).astype(int)
    order = np.argsort(ids)
    return tuple((ids[k], int(wind[k])) for k in order if wind[k] != 0)


def track(traj: Trajectory, r_min: float) -> np.ndarray:
    """The ground track of a trajectory, sampled at most ``r_min / 8`` apart (200 to 20000
    points): dense enough that :func:`way_round` never jumps over a zone centre."""
    n = int(min(20000, max(200, math.ceil(traj.length / max(min(r_min, 1e9) / 8, 1e-3)))))
    return traj.sample(np.linspace(traj.t[0], traj.t[-1], n))[:, 0:2]


def distinct(ways: Sequence[tuple], objectives: Sequence[float]) -> list[int]:
    """Indices of the best (least objective) item of each way round, best first.

    Examples
    --------
    >>> distinct([(), ((0, 1),), ()], [3.0, 2.0, 1.0])
    [2, 1]
    """
    best: dict[tuple, int] = {}
    for i, key in enumerate(ways):
        if key not in best or objectives[i] < objectives[best[key]]:
            best[key] = i
    return sorted(best.values(), key=lambda i: objectives[i])
