"""The one strategy dispatch: from a strategy name to a geometric path.

Strategies (:class:`Strategy`, accepting their string names):

============  ===================================================================================
straight      the straight line from start to goal (the companion code's "rectilinear" run)
rectilinear   the paper's best rectilinear crossing: Theorem 4 (:func:`best_ray`) from a fixed
              start to the side ``x = x_max`` (the flight ends where the best ray leaves the
              terrain, the goal being free on that side); Corollary 3 (:func:`best_crossing`)
              when the start is free too
paper         Algorithm 2 as written (:func:`bug_path`, ``mode="paper"``)
boundary      zero-risk boundary following (:func:`bug_path`, ``mode="boundary"``)
safest        the shortest zero-risk path (:func:`safest_path`)
nlp           the CasADi NLP trading risk against time and energy (:func:`riskopt.plan`); not a
              geometric strategy, so :func:`plan_path` refuses it
============  ===================================================================================

The curvilinear strategies are planned with a clearance ``c`` from the zones
(:func:`default_clearance` unless given); their results carry it
(:attr:`CurvilinearResult.clearance`), so whoever smooths the path can keep a zero-risk path
zero-risk with a corridor of ``c``.

Examples
--------
>>> from riskopt import load_problem
>>> prob = load_problem("problems/paper-fig8-detour.yaml")
>>> path, raw, status = plan_path(prob, "boundary")
>>> round(path.length, 3) > 200, status, raw.clearance == default_clearance(prob)
(True, 'zero-risk', True)
>>> plan_path(prob, Strategy.STRAIGHT)[2]
'ok'
>>> [s.value for s in GEOMETRIC]
['straight', 'rectilinear', 'paper', 'boundary', 'safest']
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validation import Choice, nonnegative
from ..errors import ValidationError
from ..geometry import Path, Straight
from ..problem import Problem
from ..results import status_name
from ..zones import as_zoneset
from .bug import bug_path
from .curvilinear_result import _polygon_message
from .hard import blocking_ids, check_path, hard_margin, infeasible_result, planning_zones
from .rectilinear import best_crossing, best_ray
from .safest import safest_path

__all__ = ["Strategy", "GEOMETRIC", "CURVILINEAR", "default_clearance", "plan_path",
           "unsupported_zones"]


class Strategy(Choice):
    """The strategies riskopt can run (accepts the string names)."""

    STRAIGHT = "straight"
    RECTILINEAR = "rectilinear"
    PAPER = "paper"
    BOUNDARY = "boundary"
    SAFEST = "safest"
    NLP = "nlp"


#: the strategies :func:`plan_path` answers (all but the NLP)
GEOMETRIC = (Strategy.STRAIGHT, Strategy.RECTILINEAR, Strategy.PAPER, Strategy.BOUNDARY,
             Strategy.SAFEST)


#: the strategies that follow circle boundaries (circle zones only)
CURVILINEAR = (Strategy.PAPER, Strategy.BOUNDARY, Strategy.SAFEST)

#: the largest default clearance, as a fraction of the zones' median radius
CLEARANCE_RADIUS_FRACTION = 0.25


def unsupported_zones(strategy: Strategy | str, zones: Any) -> str | None:
    """Why ``strategy`` cannot plan around ``zones``, or None when it can.

    The curvilinear strategies (paper, boundary, safest) follow circle boundaries: they refuse
    polygon zones.  The message names the polygon zones and the strategies and tools that do
    support them, so that ``riskopt validate`` and :func:`plan_path` say the same thing.

    Parameters
    ----------
    strategy : Strategy or str
    zones : ZoneSet or sequence of zones

    Returns
    -------
    str or None

    Examples
    --------
    >>> from riskopt.zones import ZoneSet, CircleZone, PolygonZone
    >>> zs = ZoneSet([CircleZone([0, 0], 1.0), PolygonZone([[2, 0], [3, 0], [3, 1]])])
    >>> print(unsupported_zones("safest", zs))   # doctest: +NORMALIZE_WHITESPACE
    zones must contain only circle zones for the safest strategy (curvilinear strategies follow
    circle boundaries): zones[1] is a polygon zone; polygon zones are supported by the exposure metrics, the straight
    and rectilinear strategies (straight-line evaluation), the nlp strategy and smoothing
    >>> unsupported_zones("nlp", zs) is None
    True
    """
    st = Strategy.coerce(strategy, "strategy")
    if st not in CURVILINEAR:
        return None
    why = _polygon_message(as_zoneset(zones), f"the {st.value} strategy")
    return None if why is None else f"zones {why}"


def default_clearance(problem: Problem) -> float:
    """Clearance used to plan zero-risk paths that are then smoothed.

    1 % of the problem's size (terrain diagonal, else |ST|), but no more than the larger of the
    vehicle's half span (arm length + rotor radius) and a quarter
    (:data:`CLEARANCE_RADIUS_FRACTION`) of the zones' median radius; at least 0.05 m.  The cap
    keeps the clearance sensible at any scale: on a 10 km terrain 1 % is 141 m, which would merge
    zones of tens of metres into one wall.

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    float
        Clearance, m.

    Examples
    --------
    >>> from riskopt import load_problem
    >>> round(default_clearance(load_problem("problems/paper-fig8-detour.yaml")), 4) > 0.05
    True
    """
    if problem.terrain is not None:
        size = math.hypot(problem.terrain.width, problem.terrain.height)
    else:
        s, g = problem.endpoints()
        size = float(np.hypot(*(g - s)))
    c = 0.01 * size
    radii = problem.zones.radii
    if len(radii):
        v = problem.resolved_vehicle
        span = float(v.arm_length) + float(v.rotor_radius)
        c = min(c, max(span, CLEARANCE_RADIUS_FRACTION * float(np.median(radii))))
    return max(0.05, c)


def plan_path(problem: Problem, strategy: Strategy | str, *, clearance: float | None = None,
              turn: str = "shorter", metric: str = "segment",
              tol: float | None = None, margin: float | None = None) -> tuple[Path, Any, str]:
    """The geometric path of a strategy: ``(path, raw result, status)``.

    Parameters
    ----------
    problem : Problem
    strategy : Strategy or str
        One of :data:`GEOMETRIC`.
    clearance : float, m, optional
        Clearance of the curvilinear strategies from the zones (default
        :func:`default_clearance`).
    turn : {"shorter", "cw", "ccw"}
        Turning rule of Algorithm 2 and boundary following.
    metric : str
        Risk metric the rectilinear planners minimise (``"segment"``: Lemma 1's area, the
        strategies' default; ``"linear"``: the paper's linear density, as the NLP's seeds use).
    tol : float, optional
        Optimality tolerance of the rectilinear branch and bound (default: the planner's own).
    margin : float, m, optional
        Margin kept from the hard zones (default :func:`~riskopt.planners.hard.hard_margin`,
        the vehicle's half span), on top of ``clearance``.

    Returns
    -------
    path : Path
    raw : RectilinearResult, CurvilinearResult, HardZoneResult or None
        The planner's result (None for the straight line, or the rectilinear strategy without a
        terrain or with polygon zones, which falls back to the straight line); a
        :class:`~riskopt.planners.hard.HardZoneResult` when the path touches a hard zone.
    status : str
        The planner's one-word status (:func:`riskopt.results.status_name`); ``"infeasible"``
        when the path touches a hard zone.

    Notes
    -----
    The rectilinear strategy runs :func:`best_crossing` when the start is a free side, else
    :func:`best_ray` from the start; it needs a terrain and circle zones only (otherwise the
    straight line is returned, with status ``"straight (no terrain or polygon zones)"``).

    **Hard zones** are obstacles (:mod:`riskopt.planners.hard`): those whose band meets the
    flight's band block, as full always-active obstacles in plan view grown by ``margin``; the
    planners see them at a prohibitive weight on top of their clearance, and a path that still
    touches one (no route found clear of them) comes back ``"infeasible"``, naming them.
    Risk counts only the soft zones.

    >>> from riskopt import Problem, CircleZone, Rectangle
    >>> wall = [CircleZone([10, y], 2.0, hard=True) for y in range(-12, 13, 3)]
    >>> p = Problem("wall", wall, start=[0, 0], goal=[20, 0],
    ...             terrain=Rectangle(-1, 21, -13, 13))
    >>> path, raw, status = plan_path(p, "safest")
    >>> status, len(raw.blocking), raw.message[:48]
    ('infeasible', 9, 'infeasible: the safest strategy found no route c')
    """
    st = Strategy.coerce(strategy, "strategy")
    if st in CURVILINEAR:
        why = _polygon_message(problem.zones, f"the {st.value} strategy")
        if why is not None:
            raise ValidationError("zones", why)
    if (st in CURVILINEAR or st is Strategy.STRAIGHT) and not (
            problem.has_free_start or problem.has_free_goal):
        s0, g0 = problem.endpoints()
        if s0.tolist() == g0.tolist():
            raise ValidationError("goal", f"must differ from start for the {st.value} strategy "
                                  "(a zero-length flight has nothing to plan)", g0.tolist())
    c = default_clearance(problem) if clearance is None else nonnegative(clearance, "clearance")
    m = hard_margin(problem) if margin is None else nonnegative(margin, "margin")
    block = blocking_ids(problem.zones, problem.band.min, problem.band.max, m)
    if not problem.zones.any_hard:
        return _plan(problem, st, c, turn, metric, tol)
    pz, _ = planning_zones(problem.zones, block, m)
    path, raw, status = _plan(problem.replace(zones=pz), st, c, turn, metric, tol)
    if block.size:
        chk = check_path(problem, path, block, m)
        if not chk.ok:
            res = infeasible_result(problem, st.value, path, raw, chk, block, 2.0 * (m + c),
                                    getattr(raw, "clearance", c) or c)
            return path, res, "infeasible"
    return path, raw, status


def _plan(problem: Problem, st: Strategy, c: float, turn: str, metric: str,
          tol: float | None) -> tuple[Path, Any, str]:
    zones = problem.zones
    s, g = problem.endpoints()
    if st is Strategy.STRAIGHT:
        return Path([Straight(s, g)]), None, "ok"
    if st is Strategy.RECTILINEAR:
        terrain = problem.terrain
        if terrain is None or not zones.all_circles:
            return Path([Straight(s, g)]), None, "straight (no terrain or polygon zones)"
        kw: dict[str, Any] = {"metric": metric}
        if tol is not None:
            kw["tol"] = tol
        if problem.has_free_start:
            res = best_crossing(zones, terrain, **kw)
        else:
            res = best_ray(zones, terrain, s, **kw)
        return res.path, res, status_name(res)
    if st in (Strategy.PAPER, Strategy.BOUNDARY):
        res = bug_path(zones, s, g, mode=st.value, turn=turn, clearance=c,
                       terrain=problem.terrain)
        return res.path, res, status_name(res)
    if st is Strategy.SAFEST:
        res = safest_path(zones, s, g, clearance=c, terrain=problem.terrain)
        degraded = (getattr(res, "stats", None) or {}).get("degraded")
        name = status_name(res)           # a bounded search says so in the status, not only a log
        return res.path, res, f"{name} (degraded: {degraded})" if degraded else name
    raise ValidationError("strategy", "must be a geometric strategy here (straight, "
                          "rectilinear, paper, boundary, safest)", st.value)
