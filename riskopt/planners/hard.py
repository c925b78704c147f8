"""Hard (no-fly) zones in the geometric planners: obstacles, never penalties.

A hard zone **blocks** a flight when its band ``(floor, ceiling)``, grown by the margin, meets
the flight's band (:attr:`Problem.band <riskopt.problem.Problem.band>`,
:func:`blocking_ids`); a blocking zone is then a **full obstacle in plan view** (the planar
planners fly one altitude: they do not climb over or under it), and its activity windows are
ignored: it is treated as **always active** (conservative; the flown trajectory is checked
with its real times afterwards, :func:`riskopt.strategies.run_strategy`, and a flight whose
times clear a windowed zone is accepted).  Moving hard zones are taken where they are at
departure by the planners (the flown trajectory is checked with their motion).  A hard zone
that does not block is ignored by the planners (it carries no risk: risk counts only soft
zones).

The planners see the blocking zones grown by the margin (:func:`hard_margin`: the vehicle's
half span) as uniform zones of a prohibitive weight (:func:`planning_zones`), on top of their
own clearance, so any route that avoids them is preferred to any that crosses them; the path
found is then checked exactly (:func:`~riskopt.dynamics.hardzones.path_hard_zone_check`), and a
path that touches one is returned as :class:`HardZoneResult` with status
:attr:`HardStatus.INFEASIBLE`, naming the blocking zones: the hard zones it crosses and the
walls (groups of hard zones that touch, with the margin and clearance) they belong to.

Examples
--------
>>> from riskopt.zones import CircleZone, ZoneSet
>>> zs = ZoneSet([CircleZone([0, 0], 5.0, hard=True, ceiling=50), CircleZone([9, 0], 1.0)])
>>> blocking_ids(zs, 60.0, 120.0, 0.5).tolist(), blocking_ids(zs, 20.0, 120.0, 0.5).tolist()
([], [0])
>>> HardStatus.INFEASIBLE.has_solution, HardStatus.INFEASIBLE.name
(False, 'infeasible')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..dynamics.hardzones import HardZoneCheck, path_hard_zone_check, zone_labels
from ..geometry import Path
from ..results import Status
from ..zones import CircleZone, ZoneSet, as_zoneset

__all__ = ["HardStatus", "HardZoneResult", "hard_margin", "blocking_ids", "planning_zones",
           "plan_view_zones", "walls", "HARD_WEIGHT"]

#: weight of a blocking hard zone for the planners, times the largest soft weight (at least 1)
HARD_WEIGHT = 1e6


class HardStatus(Status):
    """Status of a plan that touches a hard zone (``has_solution`` False)."""

    INFEASIBLE = "infeasible"


@dataclass(frozen=True)
class HardZoneResult:
    """A geometric plan that touches a hard zone: ``status`` is ``infeasible``.

    Attributes
    ----------
    path : Path
        The planner's best path (it crosses the zones named); kept to show, never to fly.
    status : HardStatus
    blocking : tuple of int
        The blocking zones (indices in the problem's zone set): those the path crosses and
        the walls of hard zones they belong to.
    message : str
        Says which zones block, by :func:`~riskopt.dynamics.hardzones.zone_label`.
    check : HardZoneCheck
        The exact check of the path.
    planner : object
        The planner's own result (planned against :func:`planning_zones`).
    clearance : float
        The planner's clearance, m.
    """

    path: Path
    status: HardStatus
    blocking: tuple[int, ...]
    message: str
    check: HardZoneCheck
    planner: Any = field(default=None, repr=False, compare=False)
    clearance: float = 0.0

    def __str__(self) -> str:
        return self.message


def hard_margin(problem: Any) -> float:
    """The default margin kept from hard zones, m: the vehicle's half span (arm length plus
    rotor radius), at least 5 cm.

    Examples
    --------
    >>> from riskopt import Problem
    >>> round(hard_margin(Problem("p", [], start=[0, 0], goal=[9, 0], vehicle="crazyflie")), 4)
    0.0628
    """
    v = problem.resolved_vehicle
    return max(0.05, float(v.arm_length) + float(v.rotor_radius))


def blocking_ids(zones: Any, low: float, high: float, margin: float = 0.0) -> np.ndarray:
    """Indices of the hard zones whose band, grown by ``margin``, meets ``[low, high]`` (m)."""
    zs = as_zoneset(zones)
    if not zs.any_hard:
        return np.zeros(0, dtype=int)
    near = (zs.floors - margin < high) & (zs.ceilings + margin > low)
    return np.flatnonzero(zs.hard & near)


def plan_view_zones(zones: Any, blocking: Any) -> ZoneSet:
    """The zones in plan view, in the same order: blocking hard zones without band or windows
    (full, always-active obstacles); other hard zones soft (they block nothing)."""
    zs = as_zoneset(zones)
    block = set(int(i) for i in blocking)
    out = []
    for i, z in enumerate(zs.zones):
        if not z.hard:
            out.append(z)
        elif i in block:
            out.append(replace(z, floor=None, ceiling=None, active=None))
        else:
            out.append(replace(z, hard=False))
    return ZoneSet(out)


def planning_zones(zones: Any, blocking: Any, margin: float) -> tuple[ZoneSet, np.ndarray]:
    """What the planners plan against: the soft zones as they are, each blocking hard zone
    grown by ``margin`` as a uniform zone of weight :data:`HARD_WEIGHT` times the largest soft
    weight, the other hard zones dropped.  Returns the set and, for each of its zones, its
    index in ``zones``."""
    zs = as_zoneset(zones)
    block = set(int(i) for i in blocking)
    soft = zs.soft_ids
    w_soft = [float(zs[int(i)].weight) for i in soft]
    big = HARD_WEIGHT * max([1.0] + w_soft)
    out, ids = [], []
    for i, z in enumerate(zs.zones):
        if not z.hard:
            out.append(z)
        elif i in block:
            z2 = replace(z, floor=None, ceiling=None, active=None, hard=False)
            if isinstance(z2, CircleZone):
                z2 = replace(z2, profile="uniform", sigma=None, weight=big,
                             velocity=(0.0, 0.0), growth=0.0)
            else:
                z2 = replace(z2, weight=big)
            out.append(z2.inflated(margin) if margin > 0 else z2)
        else:
            continue
        ids.append(i)
    return ZoneSet(out), np.array(ids, dtype=int)


def walls(zones: Any, seeds: Any, blocking: Any, reach: float) -> tuple[int, ...]:
    """The blocking hard zones connected to ``seeds`` by chains of zones closer than ``reach``
    (m) to each other (a wall the path could not pass), seeds first."""
    import shapely

    zs = as_zoneset(zones)
    block = [int(i) for i in blocking]
    if not block:
        return tuple(int(s) for s in seeds)
    geoms = [shapely.Point(*z.center).buffer(z.radius, 64) if isinstance(z, CircleZone)
             else z.polygon for z in (zs[i] for i in block)]
    tree = shapely.STRtree(geoms)
    pos = {b: k for k, b in enumerate(block)}
    seen = [int(s) for s in seeds]
    todo = [pos[s] for s in seen if s in pos]
    done = set(todo)
    while todo:
        k = todo.pop()
        for n in tree.query(geoms[k], predicate="dwithin", distance=reach):
            if int(n) not in done:
                done.add(int(n))
                todo.append(int(n))
                seen.append(block[int(n)])
    return tuple(dict.fromkeys(seen))


def infeasible_result(problem: Any, strategy: str, path: Path, raw: Any, check: HardZoneCheck,
                      blocking: Any, reach: float, clearance: float) -> HardZoneResult:
    """The :class:`HardZoneResult` of a path that crosses hard zones (``check`` its hits)."""
    zs = problem.zones
    crossed = [h.zone for h in check.hits]
    wall = walls(zs, crossed, blocking, reach)
    more = [i for i in wall if i not in crossed]
    msg = (f"infeasible: the {strategy} strategy found no route clear of the hard zones "
           f"(margin {check.margin:g} m): its best path crosses {zone_labels(zs, crossed)}")
    if more:
        msg += (f", which touch{'es' if len(crossed) == 1 else ''} {zone_labels(zs, more)} "
                f"(a wall of {len(wall)} hard zones)")
    first = check.first
    if first is not None and math.isfinite(first.s):
        msg += f"; first entry {first.s:.4g} m along the path, {first.depth:.3g} m deep"
    return HardZoneResult(path, HardStatus.INFEASIBLE, tuple(wall), msg, check, raw, clearance)


def check_path(problem: Any, path: Path, blocking: Any, margin: float) -> HardZoneCheck:
    """The exact plan-view check of ``path`` against the blocking hard zones (indices into the
    problem's zones; always active, no band)."""
    return path_hard_zone_check(path, plan_view_zones(problem.zones, blocking), margin=margin,
                                tol=1e-9 * max(1.0, path.length))
