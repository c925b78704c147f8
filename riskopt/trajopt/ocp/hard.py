r"""Hard zones on the continuous trajectory: the check every returned plan passes.

The NLP enforces hard zones at check points (:mod:`.zones3d`); :func:`check` looks at the
whole flown curve.  The trajectory's position curve (its cubic Hermite interpolation,
:meth:`~riskopt.dynamics.Trajectory.sample`) is sampled every ``dt`` seconds, with ``dt``
such that the largest speed of the drone relative to any zone point (its speed plus the zone's
drift and growth speed) moves at most ``margin / 4`` between samples; a sample's plan-view
clearance then bounds the clearance between it and the next from below by ``v_rel dt / 2``.
A sample counts as inside a zone when the zone is active at that time (windows ``[t0, t1)``,
and before a shrinking zone vanishes), the height is strictly between its floor and ceiling,
and the lower bound of its plan-view clearance is negative: so a trajectory that passes is
outside every hard zone at every instant (up to the sampling of the window edges, which are
sampled exactly).  :func:`violations` gives them as
:class:`~riskopt.dynamics.verify.Violation` (limit ``"hard_zone[i]"``, metres inside).

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import PointMass, Trajectory
>>> from riskopt.zones import CircleZone, ZoneSet
>>> m = PointMass("rpg-quad")
>>> t = np.linspace(0, 2, 3)
>>> x = np.zeros((3, 6)); x[:, 0] = [0, 5, 10]; x[:, 2] = 5; x[:, 3] = 5
>>> tr = Trajectory(t, x, np.tile(m.hover_input(), (2, 1)), m)
>>> zs = ZoneSet([CircleZone([5, 0], 1.0, hard=True)])
>>> [v.limit for v in violations(tr, zs)]
['hard_zone[0]']
>>> violations(tr, ZoneSet([CircleZone([5, 0], 1.0, hard=True, active=[[0, 0.5]])]))
[]
>>> violations(tr, ZoneSet([CircleZone([5, 0], 1.0, hard=True, ceiling=4)]))
[]
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ...dynamics import Trajectory
from ...dynamics.verify import Violation
from ...zones import CircleZone, ZoneSet

__all__ = ["clearance", "violations", "check"]


def _times(traj: Trajectory, zones: ZoneSet, margin: float) -> np.ndarray:
    T0, T1 = float(traj.t[0]), float(traj.t[-1])
    v = float(np.max(np.linalg.norm(traj.x[:, 3:5], axis=1))) if len(traj.x) else 0.0
    drift = max((float(np.hypot(*z.velocity)) + abs(z.growth) for z in zones
                 if isinstance(z, CircleZone)), default=0.0)
    # the Hermite curve between nodes can be faster than the nodes: allow 50 %
    vrel = 1.5 * v + drift + 1e-9
    dt = max(margin / 4, 1e-3) / vrel
    n = int(min(200000, max(200, math.ceil((T1 - T0) / dt))))
    t = np.linspace(T0, T1, n + 1)
    edges = [e for z in zones if z.active is not None for w in z.active for e in w
             if T0 <= e <= T1]
    return np.unique(np.concatenate([t, np.asarray(edges, dtype=float)])), vrel


def clearance(traj: Trajectory, zone: Any, t: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed plan-view clearance of the points ``pts`` (n, 3) at times ``t`` from ``zone``,
    m (negative inside; ``+inf`` where the zone is inactive, vanished or the height is outside
    its band)."""
    if isinstance(zone, CircleZone):
        c = zone.center_at(t)
        r = zone.radius + zone.growth * t
        d = np.hypot(pts[:, 0] - c[:, 0], pts[:, 1] - c[:, 1]) - r
        gone = r <= 0
    else:
        import shapely

        poly = zone.polygon
        d = shapely.distance(poly, shapely.points(pts[:, 0], pts[:, 1]))
        inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
        d = np.where(inside, -shapely.distance(poly.exterior, shapely.points(pts[:, 0],
                                                                              pts[:, 1])), d)
        gone = np.zeros(len(t), dtype=bool)
    relevant = zone.active_at(t) & zone.in_band(pts[:, 2]) & ~gone
    return np.where(relevant, d, np.inf)


def violations(traj: Trajectory, zones: ZoneSet, *, margin: float = 0.0,
               resolution: float = 0.2) -> list[Violation]:
    """Hard zones the continuous trajectory enters (closer than ``margin`` in plan view).

    Parameters
    ----------
    traj : Trajectory
    zones : ZoneSet
        Only its hard zones are checked.
    margin : float, m
        Clearance required (0: outside the zone itself).
    resolution : float, m
        Sampling: the drone moves at most ``resolution / 4`` relative to the zones between
        samples, and the bound between samples subtracts half of that.

    Returns
    -------
    list of Violation
        One per entered zone: its worst sample (``value`` the clearance, ``bound`` the margin,
        ``amount`` how far inside, m).
    """
    ids = [int(i) for i in zones.hard_ids]
    if not ids:
        return []
    hz = [zones[i] for i in ids]
    t, vrel = _times(traj, ZoneSet(hz), max(resolution, 1e-6))
    pts = traj.sample(t)[:, 0:3]
    slack = vrel * (t[1] - t[0]) / 2 if len(t) > 1 else 0.0
    out = []
    for i, zone in zip(ids, hz):
        c = clearance(traj, zone, t, pts) - slack
        bad = c < margin
        if np.any(bad):
            k = int(np.argmin(c))
            out.append(Violation(f"hard_zone[{i}]", float(t[k]), float(c[k]), float(margin),
                                 float(margin - c[k]), "m", int(np.count_nonzero(bad))))
    return out


def check(report: Any, traj: Trajectory, zones: ZoneSet, *, margin: float = 0.0,
          resolution: float = 0.2) -> Any:
    """``report`` (a :class:`~riskopt.dynamics.verify.FeasibilityReport`) with the hard-zone
    :func:`violations` of ``traj`` added (not ok when there are any)."""
    found = violations(traj, zones, margin=margin, resolution=resolution)
    if not found:
        return report
    return replace(report, ok=False, violations=tuple(report.violations) + tuple(found))
