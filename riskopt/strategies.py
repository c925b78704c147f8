"""Run any strategy on a problem and fly it: one entry point for the CLI, the demo and the study.

The strategies (:class:`Strategy`: straight, rectilinear, paper, boundary, safest, nlp; the table
is in :mod:`riskopt.planners.dispatch`) and the dispatch from a strategy to its geometric path
(:data:`GEOMETRIC`, :func:`default_clearance`, :func:`plan_path`, re-exported here) live in
:mod:`riskopt.planners.dispatch`, the one the NLP's seeds use too; :func:`run_strategy` adds the
NLP (:func:`riskopt.plan`), the flight and the exact metrics.

Geometric strategies are flown by the same vehicle: planned with a clearance ``c`` from the
zones, then smoothed (:func:`riskopt.smooth`) at the same cruise speed with a corridor of ``c``
(the clearance the planner's result carries), so a zero-risk path stays zero-risk.  Every metric
is measured on the flown trajectory, exactly.  The flight is timed from departure (``t = 0``) at
the problem's start altitude, so its risk (:meth:`~riskopt.dynamics.Trajectory.exposure`) counts
each zone's band, motion, growth and activity windows at the times the path is flown.  The
geometric planners themselves have no time: they plan against the zones as they are at departure.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ._validation import nonnegative, positive
from .dynamics.hardzones import HardZoneCheck, hard_zone_check, path_hard_zone_check
from .dynamics.vehicles import vehicle as make_vehicle
from .errors import ValidationError
from .exposure import path_exposure
from .geometry import Path, Straight
from .plan import plan
from .planners.dispatch import GEOMETRIC, Strategy, default_clearance, plan_path
from .planners.hard import HardStatus, HardZoneResult, blocking_ids, hard_margin, plan_view_zones
from .problem import FreeSide, Problem, Side
from .results import Status, status_name
from .trajopt.smoothing import smooth
from .zones import ZoneSet, as_zoneset

__all__ = ["Strategy", "StrategyResult", "plan_path", "fly", "run_strategy", "companion_risk",
           "GEOMETRIC", "default_clearance", "goal_distance", "goal_reached",
           "GOAL_TOLERANCE"]

#: a flight reaches the goal when its end point is within this distance of it, m (plus 0.1 %
#: of the start-goal distance, for long flights)
GOAL_TOLERANCE = 0.5

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StrategyResult:
    """A strategy's path, its flown trajectory and the exact metrics of the flight.

    Attributes
    ----------
    strategy : Strategy
    path : Path or None
        The geometric path (None for the NLP, whose answer is a trajectory).
    trajectory : Trajectory or None
        The flown trajectory (None when smoothing was not asked for).
    status : str
        The planner's and the smoother's statuses.
    risk : float
        Exact exposure of the flown trajectory (each zone's own profile, as the NLP optimizes
        it: the paper's linear density for ``linear`` zones; per the problem's ``per``); of the
        path when nothing was flown.
    path_risk : float
        Exact exposure of the geometric path itself (each zone's profile, per distance), at
        the problem's start altitude (zones whose band holds it); NaN when zones move, grow or
        have activity windows (a path has no time: ``risk`` is the flown trajectory's, timed
        from departure, which accounts for them).
    segment : float
        Lemma 1's area (eq. 5) of the path, for straight paths; NaN otherwise.
    time, length, energy : float
        Flight time (s), flown length (m), energy (J, momentum theory).
    battery_used : float
        Battery percentage used by the flight (SwarmLab's battery model: state of charge at
        take-off minus at arrival), %.
    counter_risk : float
        The companion code's risk counter (REFERENCE §1) on the flown trajectory.
    min_boundary_distance : float
        Smallest signed distance to a zone boundary along the flight (negative inside), m.
    verified : bool
        ``verify(trajectory, reset=True).ok``: states re-integrated interval by interval with an
        independent integrator, and every limit checked (hard zones included); also False when
        the vehicle's battery is empty before the flight ends (``status`` says so).
    planning_time : float
        Wall time of planning and smoothing, s.
    detail : object
        The raw planner result.
    smoothing : SmoothResult or None
        The smoothing of a geometric path (its polynomial pieces feed the Crazyflie export).
    statuses : tuple of Status
        The planner's and the smoother's statuses as :class:`~riskopt.results.Status` members
        (``status`` is their names joined); empty for the straight line's plain ``"ok"``.
    reaches_goal : bool
        The flown end point (the path's, when nothing was flown) is within
        :data:`GOAL_TOLERANCE` of the problem's goal (on the goal's side, for a free side).  A
        flight that does not reach it says so in ``status`` and counts as
        :attr:`fallback_or_worse` (exit code 1 on the command line): its risk and time are not
        comparable with flights that do.
    goal_miss : float
        Distance from the end point to the goal, m (0 within the tolerance, NaN if unknown).
    cruise_speed : float
        Speed bound a geometric path was smoothed at, m/s (the ``cruise_speed`` asked for, else
        the vehicle's ``max_speed``); NaN for the NLP.  A bound above the vehicle's
        ``max_speed`` is not reachable: the flight stays within the vehicle's limits (a
        warning says so).
    hard_zones : HardZoneCheck or None
        The exact check of the flown trajectory (of the path, when nothing was flown) against
        the hard zones plus the margin, with bands, motion and windows
        (:mod:`riskopt.dynamics.hardzones`); None without hard zones.  A flight that touches
        one has the status ``infeasible`` among :attr:`statuses` (never a success: exit code 1
        on the command line) and says which zones in ``status``.
    """

    strategy: Strategy
    path: Path | None
    trajectory: Any
    status: str
    risk: float
    path_risk: float
    segment: float
    time: float
    length: float
    energy: float
    battery_used: float
    counter_risk: float
    min_boundary_distance: float
    verified: bool
    planning_time: float
    detail: Any = field(default=None, compare=False, repr=False)
    smoothing: Any = field(default=None, compare=False, repr=False)
    statuses: tuple[Status, ...] = field(default=(), compare=False, repr=False)
    reaches_goal: bool = True
    goal_miss: float = math.nan
    cruise_speed: float = math.nan
    hard_zones: HardZoneCheck | None = field(default=None, compare=False, repr=False)

    @property
    def hard_zones_clear(self) -> bool:
        """True unless the flight (or path) touches a hard zone."""
        return self.hard_zones is None or self.hard_zones.ok

    @property
    def fallback_or_worse(self) -> bool:
        """True when the planner or the smoother fell back to a seed or has no solution, or
        the flight does not reach the goal (:attr:`reaches_goal`)."""
        return not self.reaches_goal or self.solver_fallback_or_worse

    @property
    def solver_fallback_or_worse(self) -> bool:
        """True when the planner or the smoother fell back to a seed or has no solution."""
        return any(s.is_fallback or not s.has_solution for s in self.statuses)

    @property
    def model(self) -> str:
        """The model of the flown trajectory: ``"quadrotor"`` (the NLP's default, and every
        smoothed geometric path) or ``"point-mass"`` (the NLP with ``model="pointmass"``);
        ``""`` when nothing was flown."""
        kind = getattr(getattr(self.trajectory, "model", None), "kind", None)
        return "" if kind is None else str(kind.value)

    def summary(self) -> dict[str, Any]:
        """The scalar metrics as a JSON-safe mapping (with ``model``, see :attr:`model`)."""
        out = {"strategy": self.strategy.value, "model": self.model, "status": self.status}
        for k in ("risk", "path_risk", "segment", "time", "length", "energy", "battery_used",
                  "counter_risk", "min_boundary_distance", "planning_time", "cruise_speed"):
            v = float(getattr(self, k))
            out[k] = v if math.isfinite(v) else None
        out["verified"] = bool(self.verified)
        out["reaches_goal"] = bool(self.reaches_goal)
        out["goal_miss"] = float(self.goal_miss) if math.isfinite(self.goal_miss) else None
        out["hard_zones_clear"] = self.hard_zones_clear
        if not self.hard_zones_clear:
            out["hard_zones_hit"] = [h.label for h in self.hard_zones.hits]
        out["fallback_or_worse"] = self.fallback_or_worse
        out["solver_fallback_or_worse"] = self.solver_fallback_or_worse
        return out


def goal_distance(problem: Problem, end: Any) -> float:
    """Distance (m) from a flight's ground end point to the problem's goal: to the goal point,
    or, for a free goal side (:class:`~riskopt.problem.FreeSide`), to that side of the terrain
    (reaching any point of it counts).

    Examples
    --------
    >>> from riskopt import Problem
    >>> p = Problem("p", [], start=[0, 0], goal=[10, 0])
    >>> goal_distance(p, [10, 3])
    3.0
    """
    e = np.asarray(end, dtype=float)[:2]
    goal = problem.goal
    if isinstance(goal, FreeSide):
        t = problem.terrain
        x = t.x_min if goal.side is Side.X_MIN else t.x_max
        return float(abs(e[0] - x))
    return float(np.hypot(*(e - np.asarray(goal, dtype=float)[:2])))


def goal_reached(problem: Problem, end: Any) -> tuple[bool, float]:
    """``(reaches, miss)``: whether a ground end point is within :data:`GOAL_TOLERANCE` (plus
    0.1 % of the start-goal distance) of the goal, and its :func:`goal_distance` (m).  ``end``
    None (nothing to measure) gives ``(True, nan)``: not reported as a miss."""
    if end is None:
        return True, math.nan
    miss = goal_distance(problem, end)
    d = problem.straight_length
    tol = GOAL_TOLERANCE + 1e-3 * (d if math.isfinite(d) else 0.0)
    return bool(miss <= tol), miss


def _end_point(traj: Any, path: Path | None) -> Any:
    """The ground end point of the flight (of the path when nothing was flown), or None."""
    if traj is not None:
        return np.asarray(traj.sample(np.array([traj.t[-1]])))[0, :2]
    if path is not None:
        return np.asarray(path.end, dtype=float)[:2]
    return None


def fly(path: Any, problem: Problem, *, vehicle: Any = None, cruise_speed: float | None = None,
        corridor: float | None = None, margin: float | None = None) -> Any:
    """Smooth a path into a flown trajectory at ``cruise_speed`` (m/s) within ``corridor`` (m).

    Parameters
    ----------
    path : Path, or a planner result with ``path`` and ``clearance``
        A result (:class:`~riskopt.planners.CurvilinearResult`) flies its path, within its
        clearance by default (when positive), so a zero-risk path stays zero-risk.
    problem : Problem
    vehicle : preset name, mapping or Vehicle, optional, keyword-only
        Default: the problem's.
    cruise_speed : float, m/s, optional, keyword-only
    corridor : float, m, optional, keyword-only
        Default: the result's clearance, else :func:`riskopt.smooth`'s default.
    margin : float, m, optional, keyword-only
        Kept from the hard zones that block the flight's band (default
        :func:`~riskopt.planners.hard.hard_margin`): the corridor keeps out of every one the
        path keeps out of (``smooth(keep_out=...)``; one the path crosses, e.g. a windowed zone
        its times may clear, cannot be carved out).

    Returns
    -------
    SmoothResult
    """
    geo = getattr(path, "path", path)
    if corridor is None and getattr(path, "clearance", 0.0):
        corridor = path.clearance
    veh = problem.vehicle if vehicle is None else vehicle
    kw: dict[str, Any] = {"altitude": problem.altitude}
    if cruise_speed is not None:
        kw["v_max"] = positive(cruise_speed, "cruise_speed")
    if corridor is not None:
        kw["corridor"] = positive(corridor, "corridor")
    if problem.zones.any_hard:
        m = hard_margin(problem) if margin is None else nonnegative(margin, "margin")
        block = blocking_ids(problem.zones, problem.band.min, problem.band.max, m)
        view = plan_view_zones(problem.zones, block)
        crossed = set(path_hard_zone_check(geo, view, margin=m).zones) if block.size else set()
        kw["keep_out"] = [z for i, z in enumerate(view.zones) if z.hard and i not in crossed]
        kw["keep_out_margin"] = m
    return smooth(geo, veh, **kw)


def companion_risk(trajectory: Any, zones: Any, *, period: float = 0.5, threshold: float = 10.0,
                   gain: float = 0.1) -> tuple[float, float]:
    """The companion code's risk counter and the smallest signed boundary distance.

    Every ``period`` seconds, ``d = min over zones (|x - c| - R)`` (negative inside); if
    ``d < threshold`` the counter grows by ``gain (threshold - d)`` (REFERENCE §1).

    Returns
    -------
    counter, min_distance : float
    """
    zs = as_zoneset(zones)
    tt = np.arange(trajectory.t[0], trajectory.t[-1] + 1e-9, period)
    if len(zs.radii) == 0:
        return 0.0, math.inf
    p = trajectory.sample(tt)[:, 0:2]
    d = np.min(np.hypot(p[:, None, 0] - zs.centers[None, :, 0],
                        p[:, None, 1] - zs.centers[None, :, 1]) - zs.radii[None, :], axis=1)
    counter = float(np.sum(gain * (threshold - d[d < threshold])))
    return counter, float(d.min())


def _metrics(problem: Problem, traj: Any, path: Path | None) -> dict[str, float]:
    per = problem.objective.per.value
    zones = problem.zones
    if zones.any_hard:          # risk counts only the soft zones: hard ones are obstacles
        zones = zones.subset(zones.soft_ids)
    out: dict[str, float] = {}
    if path is not None and zones.is_static:     # a path has no time: NaN for moving zones
        alt = problem.altitude
        out["path_risk"] = path_exposure(path, zones, metric="profile", altitude=alt).total
        if all(isinstance(pc, Straight) for pc in path) and zones.all_circles:
            out["segment"] = path_exposure(path, zones, metric="segment", altitude=alt).total
    if traj is None:
        return out
    out["risk"] = traj.exposure(zones, "profile", per).total   # the metric the NLP uses
    out["time"] = traj.duration
    out["length"] = traj.length
    out["energy"] = traj.energy()
    try:
        bat = traj.battery()
        # charge used by this flight (the pack starts below 100 %: SwarmLab's Q0 > 0)
        out["battery_used"] = float(bat.percent[0] - bat.final_percent)
        out["battery_depleted"] = bat.depleted
    except ValidationError:  # a vehicle without a battery model
        out["battery_used"] = math.nan
    out["counter_risk"], out["min_boundary_distance"] = companion_risk(traj, zones)
    return out


def _at_departure(problem: Problem) -> Problem:
    """The problem a geometric planner (which has no time) plans on: the zones as they are at
    departure (hard zones always active, windows ignored); the flight's risk and its hard-zone
    check still use the moving, windowed zones."""
    if problem.zones.is_static:
        return problem
    log.info("%s: geometric planners plan against the zones at departure (t = 0); the flight's "
             "risk counts their motion, growth and windows", problem.name)
    # hard zones stay obstacles whatever their windows: always active in plan view
    # (conservative; the flight is checked with its times, riskopt.planners.hard)
    zones = [z2 for z in problem.zones.zones
             if (z2 := (replace(z, active=None) if z.hard else z).at(0.0)) is not None]
    return problem.replace(zones=ZoneSet(zones))


def run_strategy(problem: Problem, strategy: Strategy | str, *, vehicle: Any = None,
                 cruise_speed: float | None = None, clearance: float | None = None,
                 turn: str = "shorter", fly_path: bool = True, model: str = "quadrotor",
                 weights: Any = None, nodes: int | None = None, verify: bool = True,
                 plan_options: dict | None = None) -> StrategyResult:
    """Plan with a strategy, fly it (smoothing, or the NLP), and measure it exactly.

    Parameters
    ----------
    problem : Problem
    strategy : Strategy or str
    vehicle : preset name, mapping or Vehicle, optional
        Default: the problem's.
    cruise_speed : float, m/s, optional
        Speed bound of the smoothing (default: the vehicle's maximum speed).
    clearance : float, m, optional
        Clearance of zero-risk paths, also the smoothing corridor (default
        :func:`default_clearance`).
    turn : {"shorter", "cw", "ccw"}
        For Algorithm 2 and boundary following.
    fly_path : bool
        Smooth geometric paths into trajectories (otherwise only the path is measured).
    model, weights, nodes, plan_options
        For the NLP (:func:`riskopt.plan`); ``model`` defaults to ``"quadrotor"``
        (``"pointmass"``: the fast explorer, labelled ``point-mass`` in :meth:`summary`).
    verify : bool
        Run :func:`~riskopt.trajectory.verify` (``reset=True``) on the flown trajectory.

    Returns
    -------
    StrategyResult
    """
    st = Strategy.coerce(strategy, "strategy")
    if problem.straight_length == 0:
        raise ValidationError("goal", "equals start: there is no flight to plan (move the goal "
                              "or the start)", problem.goal.tolist())
    t0 = time.perf_counter()
    c = default_clearance(problem) if clearance is None else nonnegative(clearance, "clearance")
    path = None
    traj = None
    detail: Any = None
    sm: Any = None
    if st is Strategy.NLP:
        kw = dict(plan_options or {})
        if weights is not None:
            kw["weights"] = weights
        if nodes is not None:
            kw["nodes"] = nodes
        detail = plan(problem, model=model, **kw)
        traj = detail.trajectory
        status = status_name(detail)
    else:
        veh = make_vehicle(problem.vehicle if vehicle is None else vehicle)
        cruise = veh.max_speed if cruise_speed is None else positive(cruise_speed,
                                                                     "cruise_speed")
        if cruise > veh.max_speed:
            log.warning("cruise speed %.3g m/s is above the vehicle's max speed (%s: %.3g m/s):"
                        " the flight stays within the vehicle's limits", cruise, veh.name,
                        veh.max_speed)
        path, detail, status = plan_path(_at_departure(problem), st, clearance=c, turn=turn)
        if fly_path:
            sm = fly(path if detail is None else detail, problem, vehicle=vehicle,
                     cruise_speed=cruise_speed, corridor=_corridor(detail, c))
            traj = sm.trajectory
            status = f"{status}; smoothing {status_name(sm)}"
    statuses = tuple(r.status for r in (detail, sm) if isinstance(getattr(r, "status", None),
                                                                   Status))
    elapsed = time.perf_counter() - t0
    hz = None
    margin = hard_margin(problem)
    if problem.zones.any_hard:
        hz, status, statuses = _hard_verdict(problem, traj, path, detail, status, statuses,
                                             margin)
    reaches, miss = goal_reached(problem, _end_point(traj, path))
    if not reaches:
        status = f"{status}; does NOT reach the goal (ends {miss:.3g} m from it)"
        log.warning("%s on %s does not reach the goal: ends %.3g m from it", st.value,
                    problem.name, miss)
    m = _metrics(problem, traj, path)
    ok = False
    if traj is not None and verify:
        kw = {"zones": problem.zones, "margin": margin} if problem.zones.any_hard else {}
        ok = bool(traj.verify(reset=True, **kw).ok)
    if m.get("battery_depleted", False):          # a flight the pack cannot power is not flyable
        ok = False
        status = (f"{status}; battery DEPLETED (the flight needs {m['battery_used']:.1f} % of "
                  f"the charge)")
        log.warning("%s on %s: the battery is empty before the end of the flight (%.1f %% used)",
                    st.value, problem.name, m["battery_used"])
    nan = math.nan
    return StrategyResult(
        strategy=st, path=path, trajectory=traj, status=status,
        risk=m.get("risk", m.get("path_risk", nan)), path_risk=m.get("path_risk", nan),
        segment=m.get("segment", nan), time=m.get("time", nan),
        length=m.get("length", path.length if path is not None else nan),
        energy=m.get("energy", nan), battery_used=m.get("battery_used", nan),
        counter_risk=m.get("counter_risk", nan),
        min_boundary_distance=m.get("min_boundary_distance", nan), verified=ok,
        planning_time=elapsed, detail=detail, smoothing=sm, statuses=statuses,
        reaches_goal=reaches, goal_miss=0.0 if reaches and math.isfinite(miss) else miss,
        cruise_speed=math.nan if st is Strategy.NLP else cruise, hard_zones=hz)


def _hard_verdict(problem: Problem, traj: Any, path: Path | None, detail: Any, status: str,
                  statuses: tuple, margin: float) -> tuple[HardZoneCheck, str, tuple]:
    """The exact hard-zone check of the flight (of the path when nothing was flown) and the
    status it implies: ``infeasible`` when it touches one; a path planned as infeasible
    because windowed zones were taken as always active is accepted when the flight's times
    clear them."""
    if traj is not None:
        hz = hard_zone_check(traj, problem.zones, margin=margin)
    else:
        block = blocking_ids(problem.zones, problem.band.min, problem.band.max, margin)
        hz = path_hard_zone_check(path, plan_view_zones(problem.zones, block), margin=margin)
    if hz.ok:
        if isinstance(detail, HardZoneResult):
            raw = getattr(detail.planner, "status", None)
            statuses = tuple(s for s in statuses if s is not HardStatus.INFEASIBLE)
            if isinstance(raw, Status):
                statuses = (raw,) + statuses
            status = (f"{status.replace('infeasible', status_name(raw) or 'ok', 1)}; clear of "
                      "the hard zones by the flight's altitude and times (planned as if "
                      "always active, in plan view)")
        return hz, status, statuses
    if not isinstance(detail, HardZoneResult):
        status = f"infeasible: {status}; the flight touches hard zones: {hz}"
    else:
        status = f"{detail.message}; {status.split(';', 1)[-1].strip()}"
    if not any(s is HardStatus.INFEASIBLE for s in statuses):
        statuses = statuses + (HardStatus.INFEASIBLE,)
    log.warning("%s on %s touches hard zones: %s", status_name(statuses[0]) if statuses else "",
                problem.name, hz)
    return hz, status, statuses


def _corridor(raw: Any, clearance: float) -> float:
    """The smoothing corridor of a geometric path, m: the clearance its planner's result carries
    (a curvilinear result's planning clearance); a path planned without one (the straight line,
    the rectilinear crossings) is flown within the strategy's ``clearance``.  At least 1 mm."""
    return max(getattr(raw, "clearance", 0.0) or clearance, 1e-3)
