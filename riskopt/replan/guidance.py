r"""The guidance path of the replanner and the reference it gives the short-horizon NLP.

The guidance is the geometric safest path (:func:`~riskopt.planners.safest_path`) from the
drone's position to the goal among the zones known at that time, with the replanner's clearance:
the shortest zero-risk path when there is one, else the crossing graph's least
``length + w exposure`` compromise.  It is computed again only when the zone set changes (or the
drone strays from it); between, each replan projects the drone onto it.

Along it, the NLP's reference is a speed profile: from the drone's speed along the path,
accelerate at ``a`` to the cruise speed, and brake at ``a`` to stop at the goal
(``v(s) <= sqrt(2 a (L - s))``).  At the end of the horizon this reference is the terminal
cost-to-go: a point of the shortest safe path, at the distance a flight at that profile reaches.

Examples
--------
>>> import numpy as np
>>> from riskopt.zones import CircleZone
>>> g = Guidance.plan([CircleZone([10, 0.2], 3.0)], [0, 0], [20, 0], clearance=0.5)
>>> g.zero_risk, bool(g.length > 20.0)
(True, True)
>>> p, v = g.reference(0.0, 0.0, nodes=4, interval=0.5, cruise=5.0, accel=2.0, altitude=10.0)
>>> p.shape, np.linalg.norm(v, axis=1).round(2).tolist()[:3]     # 2 m/s² from rest
((5, 3), [0.0, 1.0, 2.0])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import Rectangle
from ..planners import safest_path
from ..zones import ZoneSet, as_zoneset

__all__ = ["Guidance"]


@dataclass(frozen=True, eq=False)
class Guidance:
    """A guidance polyline with its arc length.

    Attributes
    ----------
    points : ndarray, shape (m, 2)
        The polyline, m (its first point where the drone was, its last the goal).
    arc : ndarray, shape (m,)
        Cumulative arc length, m.
    zero_risk : bool
        The path enters no zone (with the clearance).
    crossed : ndarray of bool, shape (k,)
        Per circle zone of the set it was planned among: the path enters it (only for a
        path that is not zero-risk; the NLP does not push the drone out of those).
    """

    points: np.ndarray
    arc: np.ndarray
    zero_risk: bool
    crossed: np.ndarray

    @classmethod
    def plan(cls, zones, start, goal, *, clearance: float,
             terrain: Rectangle | None = None) -> Guidance:
        """The safest path from ``start`` to ``goal`` (2,) among ``zones``, as a polyline.

        The clearance is dropped when the start or the goal lies within it of a zone (no path
        can keep it), so the drone is guided out along the shortest way.
        """
        zs = as_zoneset(zones)
        start = np.asarray(start, dtype=float)[:2]
        goal = np.asarray(goal, dtype=float)[:2]
        if len(zs) == 0 or float(np.hypot(*(goal - start))) < 1e-9:
            pts = np.array([start, goal]) if float(np.hypot(*(goal - start))) >= 1e-9 else \
                np.array([start, start + 1e-9])
            return cls._of(pts, True, np.zeros(len(zs), dtype=bool))
        c = clearance
        ends = np.array([start, goal])
        dist = np.hypot(*(ends[:, None, :] - zs.centers[None]).transpose(2, 0, 1)) - zs.radii
        if np.any(dist < c):
            c = 0.0
        res = safest_path(zs, start, goal, clearance=c, terrain=terrain)
        zero = str(res.status.value) == "zero-risk"
        pts = res.sample(0.05)
        crossed = np.zeros(len(zs.radii), dtype=bool)
        if not zero:
            crossed = _enters(zs, pts)
        return cls._of(pts, zero, crossed)

    @classmethod
    def _of(cls, pts: np.ndarray, zero: bool, crossed: np.ndarray) -> Guidance:
        seg = np.hypot(*np.diff(pts, axis=0).T)
        keep = np.concatenate([[True], seg > 1e-12])
        pts = pts[keep]
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        for arr in (pts, arc, crossed):
            arr.setflags(write=False)
        return cls(pts, arc, zero, crossed)

    @property
    def length(self) -> float:
        """Length of the path, m."""
        return float(self.arc[-1])

    def at(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Points (m, 2) and unit tangents (m, 2) at arc lengths ``s`` (m,) (clipped to the
        path)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        x = np.interp(s, self.arc, self.points[:, 0])
        y = np.interp(s, self.arc, self.points[:, 1])
        i = np.clip(np.searchsorted(self.arc, s, side="right") - 1, 0, len(self.arc) - 2)
        d = self.points[i + 1] - self.points[i]
        n = np.hypot(d[:, 0], d[:, 1])[:, None]
        return np.stack([x, y], axis=1), d / np.where(n > 0, n, 1.0)

    def project(self, point, lo: float = 0.0, hi: float = math.inf) -> tuple[float, float]:
        """``(s, distance)``: the arc length of the nearest point of the path to ``point``
        among arc lengths in ``[lo, hi]``, and the distance to it, m."""
        p = np.asarray(point, dtype=float)[:2]
        a, b = self.points[:-1], self.points[1:]
        d = b - a
        l2 = np.maximum(np.sum(d * d, axis=1), 1e-18)
        tau = np.clip(np.sum((p - a) * d, axis=1) / l2, 0.0, 1.0)
        s = self.arc[:-1] + tau * np.sqrt(l2)
        dist = np.hypot(*(a + tau[:, None] * d - p).T)
        ok = (s >= lo - 1e-9) & (s <= hi + 1e-9)
        if not np.any(ok):
            ok[:] = True
        j = int(np.argmin(np.where(ok, dist, np.inf)))
        return float(s[j]), float(dist[j])

    def reference(self, s0: float, v0: float, *, nodes: int, interval: float, cruise: float,
                  accel: float, altitude: float) -> tuple[np.ndarray, np.ndarray]:
        """Reference positions and velocities (nodes + 1, 3) from arc length ``s0`` and speed
        ``v0`` along the path (module docstring), at the altitude, m and m/s."""
        n = nodes + 1
        s = np.empty(n)
        v = np.empty(n)
        L = self.length
        s[0], v[0] = s0, min(max(v0, 0.0), cruise, math.sqrt(2 * accel * max(L - s0, 0.0)))
        for k in range(1, n):
            vk = min(v[k - 1] + accel * interval, cruise)
            s[k] = min(s[k - 1] + 0.5 * (v[k - 1] + vk) * interval, L)
            v[k] = min(vk, math.sqrt(2 * accel * max(L - s[k], 0.0)))
        xy, tan = self.at(s)
        p = np.column_stack([xy, np.full(n, altitude)])
        vel = np.column_stack([tan * v[:, None], np.zeros(n)])
        return p, vel


def _enters(zs: ZoneSet, pts: np.ndarray) -> np.ndarray:
    """Per circle zone: does the polyline ``pts`` (m, 2) come inside it?"""
    a, b = pts[:-1], pts[1:]
    d = b - a
    l2 = np.maximum(np.sum(d * d, axis=1), 1e-18)
    out = np.zeros(len(zs.radii), dtype=bool)
    for i, (c, r) in enumerate(zip(zs.centers, zs.radii, strict=True)):
        tau = np.clip(np.sum((c - a) * d, axis=1) / l2, 0.0, 1.0)
        dist = np.hypot(*(a + tau[:, None] * d - c).T)
        out[i] = bool(np.any(dist < r * (1 - 1e-9)))
    return out
