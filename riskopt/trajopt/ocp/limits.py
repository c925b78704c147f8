"""The problem's limits as the NLP sees them: time bound, boundary conditions, terrain box.

:func:`minimum_time_bound` is a proven lower bound on the flight time; :func:`check_geometry`,
:func:`start_velocity` and :func:`altitude_band` validate a planner's problem and keywords
before any solve; :func:`boundary_conditions` gives the bounds of one NLP (fixed or free start
and goal, terrain box and altitude band, time bounds, back-off, budget, rotation per interval).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._validation import as_float
from ...dynamics import Model, ModelKind, Vehicle
from ...dynamics import vehicle as _vehicle
from ...errors import InfeasibleProblemError, ValidationError
from ...problem import FreeSide, Problem
from .transcription import _Bounds

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .planner import Planner

__all__ = ["minimum_time_bound", "boundary_conditions"]


def minimum_time_bound(problem: Problem, vehicle: Any = None, *,
                       start_velocity: Any = None) -> float:
    """A proven lower bound on the flight time of a problem, s.

    The horizontal acceleration is at most ``A = f_max sin(max_tilt) + c_d v_max`` (thrust
    inside the tilt cone, plus drag at top speed) and the speed at most ``V = max_speed``; over
    the straight distance ``D`` a rest-to-rest flight needs ``T >= D / V + V / A`` when
    ``D >= V² / A`` and ``2 sqrt(D / A)`` otherwise; with a free exit (no stop) ``D / V + V /
    (2 A)`` or ``sqrt(2 D / A)``; with a moving start, ``D / V``.

    Parameters
    ----------
    problem : Problem
    vehicle : Vehicle, str or Mapping, optional
        Default: the problem's.
    start_velocity : array_like, optional, keyword-only
        A moving start weakens the bound to ``D / V``.

    Returns
    -------
    float

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> p = Problem("p", [], start=[0, 0], goal=[10, 0])
    >>> round(minimum_time_bound(p), 4)       # rpg-quad: 10/15 + 15/A, A = 32.37 sin(1.05) + 0.3 * 15
    1.1271
    """
    veh = _vehicle(problem.vehicle if vehicle is None else vehicle)
    S, G = problem.endpoints()
    if problem.has_free_start and problem.has_free_goal:
        dist = problem.terrain.width
    elif problem.has_free_goal:
        dist = problem.terrain.x_max - float(S[0])
    elif problem.has_free_start:
        dist = float(G[0]) - problem.terrain.x_min
    else:
        dist = float(np.hypot(*(G - S)))
    if dist <= 0:
        return 0.0
    V = veh.max_speed
    A = veh.thrust_accel_max * math.sin(min(veh.max_tilt, math.pi / 2)) + \
        veh.drag_coefficient * V
    moving = start_velocity is not None and float(np.linalg.norm(start_velocity)) > 0
    if moving:
        return dist / V
    if problem.has_free_goal:
        return dist / V + V / (2 * A) if dist >= V * V / (2 * A) else math.sqrt(2 * dist / A)
    return dist / V + V / A if dist >= V * V / A else 2 * math.sqrt(dist / A)


def check_geometry(p: Problem) -> None:
    """Start and goal in the terrain and apart (before any solve)."""
    t = p.terrain
    for name in ("start", "goal"):
        val = getattr(p, name)
        if isinstance(val, FreeSide):
            continue
        if t is not None and not bool(t.contains(val, tol=1e-9)):
            raise InfeasibleProblemError(name, f"must lie in the terrain {t.as_tuple()}",
                                         val.tolist())
    if not (p.has_free_start or p.has_free_goal) and \
            float(np.hypot(*(p.goal - p.start))) == 0.0:
        raise InfeasibleProblemError("goal", "must differ from the start",
                                     p.goal.tolist())


def start_velocity(value: Any, veh: Vehicle, backoff: float) -> np.ndarray | None:
    """The start velocity (3,) m/s, or None for hover."""
    if value is None:
        return None
    v = np.asarray(value, dtype=float)
    if v.shape == (2,):
        v = np.array([v[0], v[1], 0.0])
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValidationError("start_velocity", "must be 2 or 3 finite numbers, m/s", value)
    if np.linalg.norm(v) > veh.max_speed * (1 - 2 * backoff):
        raise InfeasibleProblemError("start_velocity", f"must have a speed below the "
                                     f"vehicle's max_speed {veh.max_speed:g} m/s",
                                     v.tolist())
    return None if not np.any(v) else v


def altitude_band(value: Any, alt: float, margin: float) -> tuple[float, float]:
    """The altitude band ``(z_min, z_max)``, m (default ``alt ± max(1, 0.1 alt)``)."""
    if value is None:
        d = max(1.0, 0.1 * alt)
        return (max(alt - d, 0.0), alt + d)
    try:
        lo, hi = (as_float(v, "altitude_band") for v in value)
    except TypeError as exc:
        raise ValidationError("altitude_band", "must be (z_min, z_max), m", value) from exc
    if not lo < hi:
        raise ValidationError("altitude_band", "must be (z_min, z_max) with z_min < z_max",
                              value)
    if not lo + margin <= alt <= hi - margin:
        raise InfeasibleProblemError("altitude_band", f"must contain the problem's altitude "
                                     f"{alt:g} m (with a {margin * 1e3:g} mm margin)",
                                     (lo, hi))
    return (lo, hi)


def boundary_conditions(planner: Planner, model: Model, *, backoff: float | None = None,
                        risk_budget: float | None = None,
                        rotation: float | None = None) -> _Bounds:
    """The bounds of one NLP of ``model`` for the planner's problem."""
    opts = planner.options
    p = planner.problem
    nx = model.nx
    quad = model.kind is ModelKind.QUADROTOR
    if backoff is None:
        backoff = opts.backoff_quadrotor if quad else opts.backoff
    S, G = p.endpoints()
    alt = p.altitude
    lo, hi = box(p, planner.altitude_band)
    # start
    x0l, x0u = _endpoint(nx, p.terrain.x_min if p.has_free_start else S)
    x0l[2] = x0u[2] = alt
    v0 = planner.start_velocity
    if v0 is None:
        x0l[3:6] = x0u[3:6] = 0.0
        if quad:
            x0l[6:13] = x0u[6:13] = model.hover_state()[6:13]
    else:
        x0l[3:6] = x0u[3:6] = v0
        if quad:
            x0l[10:13] = x0u[10:13] = 0.0
    # goal
    xNl, xNu = _endpoint(nx, p.terrain.x_max if p.has_free_goal else G)
    if not p.has_free_goal:
        xNl[2] = xNu[2] = alt
        xNl[3:6] = xNu[3:6] = 0.0
        if quad:
            xNl[7:9] = xNu[7:9] = 0.0
            xNl[10:13] = xNu[10:13] = 0.0
    t_hi = planner.max_time
    return _Bounds(x0l, x0u, xNl, xNu, (lo, hi), max(planner.t_lower * 0.999, 1e-3), t_hi,
                   backoff, risk_budget, None, opts.max_rotation if rotation is None else rotation)


def _endpoint(nx: int, where: Any) -> tuple[np.ndarray, np.ndarray]:
    """State bounds of an end fixed at a point ``(x, y)``, or on a side ``x = where`` (free)."""
    lo = np.full(nx, -np.inf)
    hi = np.full(nx, np.inf)
    if np.ndim(where) == 0:
        lo[0] = hi[0] = where
    else:
        lo[0:2] = hi[0:2] = where
    return lo, hi


def box(problem: Problem, band: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The box positions must stay in: the terrain (x, y; unbounded without one) and the
    altitude band (z), m."""
    lo = np.full(3, -np.inf)
    hi = np.full(3, np.inf)
    t = problem.terrain
    if t is not None:
        lo[:2] = [t.x_min, t.y_min]
        hi[:2] = [t.x_max, t.y_max]
    lo[2], hi[2] = band
    return lo, hi
