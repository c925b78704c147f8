"""The exact risk the planner reports when zones have bands, motion, windows or are hard.

Hard zones are constraints, not risk: :func:`exact_risk` integrates the *soft* zones only
(a plan that passes :mod:`.hard`'s check is outside every hard zone anyway).  Soft zones that
are static, planar and always active are integrated by
:meth:`~riskopt.dynamics.Trajectory.exposure` (exact, with an error bound).  For soft zones
with a floor or ceiling, motion or activity windows the exact risk needs the 3-D / timed
quadrature of :mod:`riskopt.dynamics.exact_risk`; until it honours them, :func:`exact_risk`
raises a :class:`~riskopt.errors.ValidationError` naming the zones rather than reporting a
number that ignores their attributes.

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
"""

from __future__ import annotations

from typing import Any

from ...errors import ValidationError
from ...zones import ZoneSet

__all__ = ["exact_risk", "unsupported_soft"]


def unsupported_soft(zones: ZoneSet) -> list[int]:
    """Soft zones whose attributes (band, motion, windows) the exact risk cannot honour yet."""
    return [int(i) for i in zones.soft_ids
            if zones[int(i)].has_band or not zones[int(i)].is_static]


def exact_risk(traj: Any, zones: ZoneSet, per: str) -> float:
    """The exact risk of ``traj`` from the soft zones of ``zones`` (metric ``profile``).

    Raises
    ------
    ValidationError
        For soft zones with a floor/ceiling, motion or windows (see the module).
    """
    if len(zones) == 0:
        return 0.0
    soft = zones.soft_ids
    if len(soft) == 0:
        return 0.0
    bad = unsupported_soft(zones)
    if bad:
        raise ValidationError(
            "zones", "soft zones with a floor/ceiling, motion or activity windows need the "
            "3-D / timed exact risk (riskopt.dynamics.exact_risk does not honour them yet): "
            "the planner will not report a risk that ignores them; make them hard, or planar "
            f"and static (zones {bad})", [zones[i].to_dict() for i in bad[:3]])
    sub = zones if len(soft) == len(zones) else zones.subset(soft)
    return float(traj.exposure(sub, "profile", per).total)
