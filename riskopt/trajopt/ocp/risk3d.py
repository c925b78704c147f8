"""The exact risk the planner reports when zones have bands, motion, windows or are hard.

Hard zones are constraints, not risk: :func:`exact_risk` integrates the *soft* zones only
(a plan that passes the hard-zone check, :func:`riskopt.dynamics.hardzones.hard_zone_check`,
is outside every hard zone anyway).  The soft zones' floors and ceilings, motion, growth and
activity windows are honoured exactly by :meth:`~riskopt.dynamics.Trajectory.exposure`
(:mod:`riskopt.dynamics.exact_risk`: the pieces are cut at the band, boundary and window
crossings), on the trajectory's own clock: its times are seconds from departure, the zones'
clock.

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import PointMass, Trajectory
>>> from riskopt.zones import CircleZone, ZoneSet
>>> m = PointMass("rpg-quad")
>>> x = np.zeros((2, 6)); x[:, 0] = [0, 10]; x[:, 2] = 5; x[:, 3] = 5
>>> tr = Trajectory(np.array([0.0, 2.0]), x, m.hover_input()[None, :], m)
>>> zs = ZoneSet([CircleZone([5, 0], 1.0), CircleZone([5, 0], 1.0, hard=True)])
>>> round(exact_risk(tr, zs, "distance"), 9)                 # the soft zone only
1.0
>>> round(exact_risk(tr, ZoneSet([CircleZone([5, 0], 1.0, ceiling=4)]), "distance"), 9)
0.0
>>> round(exact_risk(tr, ZoneSet([CircleZone([5, 0], 1.0, active=[[1.0, 9.0]])]), "time"), 9)
0.1
"""

from __future__ import annotations

from typing import Any

from ...zones import ZoneSet

__all__ = ["exact_risk"]


def exact_risk(traj: Any, zones: ZoneSet, per: str) -> float:
    """The exact risk of ``traj`` from the soft zones of ``zones`` (each zone's own profile;
    bands, motion, growth and windows included), ``per`` ``"distance"`` or ``"time"``."""
    soft = zones.soft_ids
    if len(soft) == 0:
        return 0.0
    sub = zones if len(soft) == len(zones) else zones.subset(soft)
    return float(traj.exposure(sub, "profile", per).total)
