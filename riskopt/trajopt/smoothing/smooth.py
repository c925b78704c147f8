"""The public entry :func:`smooth`: validate the inputs, run the search, build the result."""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np

from ..._validation import as_float, nonnegative, positive
from ...dynamics.models import Model, Quadrotor
from ...dynamics.vehicles import vehicle as _vehicle
from ...errors import RiskoptTypeError, ValidationError
from ...geometry import Arc, Path, Straight
from ...zones import as_zoneset
from .corridor import _as_path
from .curve import _max_deviation, _objective_value
from .options import DEFAULT_OPTIONS, SmoothOptions
from .result import SmoothObjective, SmoothResult
from .search import _Inputs, _Search

__all__ = ["smooth"]

logger = logging.getLogger("riskopt.trajopt.smoothing")


def _planned(path: Any) -> tuple[Any, float | None]:
    """``(path, clearance)``: a geometric planner's result (an object with ``.path`` and
    ``.clearance``, m) gives its path and clearance; anything else is a path, clearance None."""
    if isinstance(path, (Path, Straight, Arc, list, tuple, np.ndarray)):
        return path, None
    if hasattr(path, "path") and hasattr(path, "clearance"):
        clearance = as_float(path.clearance, "clearance")
        if clearance < 0:
            raise ValidationError("clearance", "of the planner's result must be >= 0 m",
                                  clearance)
        return path.path, clearance
    return path, None


def _hard_zones(value: Any) -> tuple:
    """The hard zones of ``value`` (None: none)."""
    if value is None:
        return ()
    zs = as_zoneset(value)
    return tuple(zs[int(i)] for i in zs.hard_ids)


def _as_model(value: Any) -> Model:
    """A model, or a quadrotor of the vehicle ``value`` (a preset name, mapping or Vehicle)."""
    if isinstance(value, Model):
        return value
    return Quadrotor(_vehicle(value))


def _boundary_velocity(value: Any, name: str) -> np.ndarray:
    """A boundary velocity (2,), m/s (None: hover)."""
    if value is None:
        return np.zeros(2)
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{name} must be 2 (or 3) numbers, m/s") from exc
    if v.shape not in ((2,), (3,)) or not np.all(np.isfinite(v)):
        raise ValidationError(name, "must be finite (vx, vy) or (vx, vy, 0), m/s", value)
    if v.shape == (3,):
        if v[2] != 0.0:
            raise ValidationError(f"{name}[2]", "must be 0: the altitude is held constant",
                                  float(v[2]))
        v = v[:2]
    return v


def _positive_int(value: Any, name: str) -> int:
    """``value`` as an integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValidationError(name, "must be an integer >= 1", value)
    return int(value)


def smooth(path: Any, vehicle: Any = "rpg-quad", *, corridor: float | None = None,
           objective: SmoothObjective | str = "snap", time_weight: float | None = None,
           v_max: float | None = None, a_max: float | None = None, start_velocity: Any = None,
           end_velocity: Any = None, max_iterations: int = 25, altitude: float = 30.0,
           yaw: float = 0.0, node_spacing: float = 0.03, verify: bool = False,
           options: SmoothOptions | None = None, keep_out: Any = None,
           keep_out_margin: float = 0.0) -> SmoothResult:
    r"""Smooth a geometric path into a dynamically feasible trajectory (OSQP).

    Parameters
    ----------
    path : Path, Straight, Arc, array_like of shape (n, 2), or a geometric planner's result
        The geometric path (m); a polyline is a sequence of straights with corners.  A planner's
        result is any object with ``.path`` (a :class:`~riskopt.geometry.Path`) and
        ``.clearance`` (float, m: the clearance from the zones it was planned with, e.g.
        :func:`~riskopt.planners.safest_path`'s): its path is smoothed, and its clearance is
        the default ``corridor``.
    vehicle : str, Mapping, Vehicle or Model, default ``"rpg-quad"``
        A preset name, vehicle parameters, or a model (``Quadrotor`` or ``PointMass``; a
        vehicle gives a ``Quadrotor``).  Its limits drive the time allocation.
    corridor : float, keyword-only
        Largest distance (m, > 0) of the smoothed curve from the path, guaranteed for the
        continuous curve.  Default: the clearance of a planner's result when it is > 0 (so a
        zero-risk path stays zero-risk: the curve keeps within the clearance the path was
        planned with), else 1 m.  Use the path's clearance from the zones to keep zero risk.
        0 is rejected (see the module docstring).
    objective : {"snap", "jerk"}, keyword-only
        Minimise ``∫|p''''|² dt`` or ``∫|p'''|² dt``.
    time_weight : float, optional, keyword-only
        ``rho >= 0``: minimise ``J + rho T`` (``J`` the snap or jerk integral, ``T`` the
        duration; cost units per second) over the piece durations: the best global time scale
        of the nominal allocation (closed form), stretched where the limits need, then
        descent steps on every piece's duration with the QP's sensitivity ``dJ*/dT_j``
        (module docstring: a local optimum among the allocations whose sampled inputs meet the
        limits; ``rho = 0`` only scales by 10).  Default None: as fast as the limits allow --
        the nominal allocation (cruise at ``0.94 v_max``, accelerations, turns and ramps at
        about half the vehicle's capability) stretched where the limits need, then compressed
        where they have slack (module docstring).
    v_max : float, optional, keyword-only
        Speed bound imposed on the continuous curve by the QP, m/s.  Default: the vehicle's
        ``max_speed``; ``math.inf`` for none.
    a_max : float, optional, keyword-only
        Bound on the kinematic acceleration ``|p''|`` of the continuous curve, m/s².  Default:
        none (the vehicle's thrust and tilt limits are met by the time allocation).
    start_velocity, end_velocity : array_like (2,) or (3,), optional, keyword-only
        Horizontal velocity at the ends, m/s (default 0: hover, with acceleration, jerk and
        snap 0 as well, so the flight starts and ends in the hover state).
    max_iterations : int, keyword-only
        Budget of QP solves: every allocation tried (stretching, compression or descent
        trials, retries after a failed verify) and every re-solve that certifies one (module
        docstring); ``result.iterations`` is what was used, ``result.budget_exhausted`` says
        whether the budget stopped the loop early.
    altitude : float, keyword-only
        Constant flight altitude ``z``, m (default 30; pass ``problem.altitude``).  Smoothing
        is planar: the QP is in ``x, y``, ``z`` stays at this altitude (no climbs).
    yaw : float, keyword-only
        Constant heading, rad (the rpg-quad's 0.3 rad/s yaw-rate limit makes following the
        path's heading impractical).
    node_spacing : float, keyword-only
        Mean time between the trajectory's nodes, s (each piece gets at least 16, clustered
        towards its ends); 0.03 s re-simulates within :func:`~riskopt.trajectory.verify`'s
        default tolerances.
    verify : bool, keyword-only
        Make :func:`~riskopt.trajectory.verify` (``reset=True``: re-simulation by
        ``solve_ivp`` and every limit) part of the loop: a candidate that fails it is
        stretched where it failed and solved again, within ``max_iterations``; the result is
        the verified one (``result.report``), or, when the budget runs out first, an earlier
        allocation that passes verify (module docstring), else the least violating one with
        status ``limits-violated``.  Costs at least one re-simulation (seconds for a
        minute-long flight, several times the smoothing itself).

    options : SmoothOptions, optional, keyword-only
        Tuning constants of the search (:class:`SmoothOptions`; default: its defaults).
    keep_out : ZoneSet or sequence of zones, optional, keyword-only
        Hard (no-fly) zones the corridor must keep out of, in plan view (the hard ones among
        them; pass them band- and window-resolved, e.g. the blocking zones of
        :mod:`riskopt.planners.hard`): each piece's polygon gets a face separating it from
        every zone grown by ``keep_out_margin`` (m) that its tube reaches
        (:mod:`~riskopt.trajopt.smoothing.freespace`), so the curve cannot cut a corner of one.

    Returns
    -------
    SmoothResult
        Never None: a failure is a status with the best result found.

    Raises
    ------
    ValidationError
        Bad input: a path of zero length, ``corridor <= 0``, negative weights or bounds, ...
    RiskoptTypeError
        A path or vehicle of the wrong type.

    Examples
    --------
    An arc joined to straights, flown by the crazyflie at 1 m altitude:

    >>> import math
    >>> from riskopt.geometry import Arc, Path, Straight
    >>> p = Path([Straight([0, 0], [5, 0]), Arc([5, 2], 2.0, -math.pi / 2, math.pi / 2),
    ...           Straight([7, 2], [7, 6])])
    >>> res = smooth(p, "crazyflie", corridor=0.2, altitude=1.0)
    >>> res.status.value, bool(res.max_deviation <= 0.2), bool(res.limit_ratio <= 1.0)
    ('optimal', True, True)
    >>> res.trajectory.positions[0].round(6).tolist(), res.trajectory.positions[-1].round(6).tolist()
    ([0.0, 0.0, 1.0], [7.0, 6.0, 1.0])

    A planner's result carries the clearance it was planned with, and that is the corridor:

    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Planned:
    ...     path: Path
    ...     clearance: float
    >>> smooth(Planned(p, 0.25), "crazyflie", altitude=1.0).corridor.width
    0.25
    >>> smooth(p, "crazyflie", corridor=0.0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: corridor must be > 0 m (piecewise polynomials cannot follow arcs and corners exactly), got 0.0
    """
    t_start = time.perf_counter()
    opts = DEFAULT_OPTIONS if options is None else options
    if not isinstance(opts, SmoothOptions):
        raise RiskoptTypeError(f"options must be a SmoothOptions, got {type(opts).__name__}")
    path, clearance = _planned(path)
    geo = _as_path(path)
    model = _as_model(vehicle)
    veh = model.vehicle
    if corridor is not None:
        c = as_float(corridor, "corridor")
    else:
        c = clearance if clearance is not None and clearance > 0 else 1.0
    if not c > 0:
        raise ValidationError("corridor", "must be > 0 m (piecewise polynomials cannot follow "
                              "arcs and corners exactly)", c)
    obj = SmoothObjective.coerce(objective, "objective")
    rho = None if time_weight is None else as_float(time_weight, "time_weight")
    if rho is not None and rho < 0:
        raise ValidationError("time_weight", "must be >= 0 (cost per second)", rho)
    if v_max is None:
        vmax = veh.max_speed * (1.0 - opts.limit_margin)
    else:
        vmax = as_float(v_max, "v_max", finite=False)
        if not vmax > 0:
            raise ValidationError("v_max", "must be > 0 m/s (or math.inf)", vmax)
    amax = None
    if a_max is not None:
        amax = as_float(a_max, "a_max", finite=False)
        if not amax > 0:
            raise ValidationError("a_max", "must be > 0 m/s² (or math.inf)", amax)
        if math.isinf(amax):
            amax = None
    inp = _Inputs(geo=geo, model=model, corridor=c, obj=obj, rho=rho, vmax=vmax, amax=amax,
                  vs=_boundary_velocity(start_velocity, "start_velocity"),
                  ve=_boundary_velocity(end_velocity, "end_velocity"),
                  iters=_positive_int(max_iterations, "max_iterations"),
                  alt=positive(altitude, "altitude"), psi=as_float(yaw, "yaw"),
                  spacing=positive(node_spacing, "node_spacing"), verify=bool(verify),
                  opts=opts, keep_out=_hard_zones(keep_out),
                  keep_out_margin=nonnegative(keep_out_margin, "keep_out_margin"))
    search = _Search(inp)
    entry, status, message, poly, traj, report = search.run()
    cps, dur = entry.cps, entry.dur
    result = SmoothResult(
        trajectory=traj, status=status, max_deviation=_max_deviation(search.prims, cps, opts),
        iterations=search.it, solve_time=time.perf_counter() - t_start, polynomial=poly,
        control_points=cps, corridor=search.corridor_obj,
        objective=_objective_value(cps, dur, obj.order), qp_iterations=search.qp_iters,
        limit_ratio=entry.w, limit_ratios=entry.summary, message=message, report=report,
        certified=bool(entry.certified), v_max=search.v_bar, a_max=amax,
        regularization=search.qp.regularization_weight(dur), objective_kind=obj,
        budget_exhausted=search.budget_hit)
    logger.info("smooth: %s (%s)", status.value, message)
    return result
