r"""Seeds in the classes only altitude and time open: over, under, wait, and the space-time path.

The planar seeds (:mod:`.seeds`) go round the zones at the start altitude.  When a problem's
zones have bands, move, have windows or are hard (:func:`~.zones3d.needs_zones3d`), the
automatic multi-start also gets, for every zone in the way (:func:`~.classes.in_the_way`):

- ``over-<i>``: the straight ground line, climbing to ``ceiling + 2 margin`` before the zone's
  footprint (swept over the flight) and descending after it, when that is below the band's
  top; ``under-<i>`` likewise below a raised floor;
- ``wait``: the straight line flown after hovering at the start for the least delay (a 0.25 s
  grid) that meets no windowed or moving zone on the way, when there is such a delay and it is
  not zero;
- ``spacetime``: for moving zones, the safest path (:func:`~riskopt.planners.safest`) against
  each zone frozen where it is when the drone, flying the current seed, is closest to it --
  iterated three times from the straight line.

Each is a rest-to-rest flat trajectory of the vehicle (:func:`flat3d`), slowed until it
respects the vehicle's limits; the multi-start compares them with the planar seeds on the full
objective.
"""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.interpolate import make_lsq_spline

from ...dynamics import Model, ModelKind, flat_trajectory
from ...planners.dispatch import plan_path
from ...zones import CircleZone, ZoneSet
from .classes import _covered, in_the_way

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .planner import Planner

__all__ = ["flat3d", "class_seeds", "within_limits"]

logger = logging.getLogger(__name__)


def _smoothstep(x: np.ndarray, nu: int) -> np.ndarray:
    c = np.array([126.0, -420.0, 540.0, -315.0, 70.0])
    out = np.zeros_like(x)
    for ci, p in zip(c, range(5, 10)):
        if p - nu >= 0:
            out += ci * math.perm(p, nu) * x ** (p - nu)
    return out


def within_limits(tr: Any, model: Model, fraction: float = 0.97) -> bool:
    """Whether a trajectory of ``model`` keeps speed, tilt, top thrust (and a quadrotor's body
    rates) within ``fraction`` of the vehicle's limits, and thrust above its minimum.

    Examples
    --------
    >>> from riskopt.dynamics import PointMass
    >>> pm = PointMass("rpg-quad")
    >>> within_limits(flat3d(pm, [[0, 0, 5], [20, 0, 5]]), pm)
    True
    """
    veh = model.vehicle
    lo, hi = tr.thrust_range
    ok = (tr.max_speed <= veh.max_speed * fraction and tr.max_tilt <= veh.max_tilt * fraction
          and hi <= veh.thrust_max * fraction and lo >= veh.thrust_min)
    if ok and model.kind is ModelKind.QUADROTOR:
        w = np.abs(tr.x[:, 10:13])
        ok = bool(np.all(w[:, :2] <= veh.max_body_rate_xy * fraction)
                  and np.all(w[:, 2] <= veh.max_body_rate_z * fraction))
    return bool(ok)


def flat3d(model: Model, points: Any, *, delay: float = 0.0, slack: float = 2.5):
    """A rest-to-rest trajectory of ``model`` along a 3-D polyline, after hovering ``delay`` s.

    A degree-5 least-squares spline through the polyline (arc length), flown with a degree-9
    smoothstep in time over ``T`` (first ``slack`` times the length at top speed, then 1.4
    times longer until speed, tilt, thrust and body rates are within 97 % of the limits).

    Parameters
    ----------
    model : Model
    points : array_like, shape (n, 3), m
    delay : float, s
    slack : float

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from riskopt.dynamics import PointMass
    >>> tr = flat3d(PointMass("rpg-quad"), [[0, 0, 5], [10, 0, 8], [20, 0, 5]], delay=1.0)
    >>> tr.sample([0.5])[0, :3].round(6).tolist(), bool(tr.sample([tr.duration])[0, 0] > 19.99)
    ([0.0, 0.0, 5.0], True)
    """
    pts = np.asarray(points, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    pts = pts[np.concatenate([[True], seg > 1e-9])]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    L = float(s[-1])
    dense = np.linspace(0, L, max(60, 10 * len(pts)))
    xyz = np.column_stack([np.interp(dense, s, pts[:, j]) for j in range(3)])
    n_int = max(1, min(2 * len(pts), 40))
    knots = np.r_[[0.0] * 6, np.linspace(0, L, n_int + 1)[1:-1], [L] * 6]
    curve = make_lsq_spline(dense, xyz, knots, k=5)
    veh = model.vehicle
    T = max(slack * L / veh.max_speed, 2.0)
    d = float(delay)
    tr = None
    for _ in range(12):
        def pos(t, nu, T=T):
            t = np.asarray(t, dtype=float)
            x = np.clip((t - d) / T, 0.0, 1.0)
            sd = [L * _smoothstep(x, j) / T ** j for j in range(nu + 1)]
            c = [curve(sd[0], j) for j in range(nu + 1)]
            if nu == 0:
                return c[0]
            s1, s2, s3, s4 = (sd[j][:, None] if j <= nu else 0.0 for j in range(1, 5))
            if nu == 1:
                return c[1] * s1
            if nu == 2:
                return c[2] * s1 ** 2 + c[1] * s2
            if nu == 3:
                return c[3] * s1 ** 3 + 3 * c[2] * s1 * s2 + c[1] * s3
            return (c[4] * s1 ** 4 + 6 * c[3] * s1 ** 2 * s2 + c[2] * (3 * s2 ** 2 + 4 * s1 * s3)
                    + c[1] * s4)

        n = max(20, int(T / 0.1))
        hover = np.linspace(0.0, d, max(2, int(math.ceil(d / 0.5)) + 1))[:-1] if d > 0 else \
            np.zeros(0)
        times = np.concatenate([hover, d + np.linspace(0, T, n + 1)])
        tr = flat_trajectory(model, pos, times, interpolation="cubic")
        if within_limits(tr, model):
            break
        T *= 1.4
    return tr


def _footprint(problem: Any, zone: Any, horizon: float, pad: float) -> tuple[float, float] | None:
    """The stretch ``(s_in, s_out)`` of the straight line (arc length, m) the zone covers at
    some time of ``[0, horizon]``, padded by ``pad``."""
    S, G = problem.endpoints()
    L = float(np.hypot(*(G - S)))
    s = np.linspace(0, L, 400)
    line = S[None, :] + (s / max(L, 1e-12))[:, None] * (G - S)[None, :]
    cov = _covered(zone, line, np.linspace(0, horizon, 160)).any(axis=1)
    if not np.any(cov):
        return None
    return max(float(s[cov].min()) - pad, 0.0), min(float(s[cov].max()) + pad, L)


def _vertical(problem: Any, s_io: tuple, z_pass: float) -> np.ndarray:
    S, G = problem.endpoints()
    L = float(np.hypot(*(G - S)))
    z0 = problem.altitude
    dz = abs(z_pass - z0)
    s_in, s_out = s_io
    a, b = max(s_in - dz, 0.0), min(s_out + dz, L)
    ss = [0.0, a, s_in, s_out, b, L]
    zz = [z0, z0, z_pass, z_pass, z0, z0]
    if a == 0.0:
        ss, zz = ss[1:], [z0] + zz[2:]
    u = (G - S) / max(L, 1e-12)
    return np.array([[*(S + si * u), zi] for si, zi in zip(ss, zz)])


def _flown(traj: Any) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(traj.t[0], traj.t[-1], 300)
    return t, traj.sample(t)[:, 0:3]


def _fast_line(problem: Any, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """The straight line flown at constant ``speed`` (the NLP's fastest way through)."""
    S, G = problem.endpoints()
    L = float(np.hypot(*(G - S)))
    t = np.linspace(0.0, L / speed, 300)
    f = (t * speed / max(L, 1e-12))[:, None]
    xy = S[None, :] + f * (G - S)[None, :]
    return t, np.column_stack([xy, np.full(len(t), problem.altitude)])


def _contact(zones: list, flown: tuple, delay: float, margin: float) -> bool:
    t, pts = flown
    for zone in zones:
        if isinstance(zone, CircleZone):
            c = zone.center_at(t + delay)
            r = zone.radius_at(t + delay) + margin
            inside = np.hypot(pts[:, 0] - c[:, 0], pts[:, 1] - c[:, 1]) < r
        else:
            inside = zone.inflated(margin).contains(pts[:, 0:2]) if margin > 0 else \
                zone.contains(pts[:, 0:2])
        if np.any(inside & zone.active_at(t + delay) & zone.in_band(pts[:, 2])):
            return True
    return False


def _spacetime(planner: Planner, horizon_traj: Any) -> Any:
    problem = planner.problem
    traj = horizon_traj
    path = None
    for _ in range(3):
        t = np.linspace(traj.t[0], traj.t[-1], 300)
        pts = traj.sample(t)[:, 0:2]
        frozen = []
        for zone in problem.zones:
            if not isinstance(zone, CircleZone):
                continue
            if zone.moves:
                c = zone.center_at(t)
                k = int(np.argmin(np.hypot(*(pts - c).T) - zone.radius_at(t)))
                r = float(zone.radius_at(t[k]))
                if r > 0:
                    frozen.append(CircleZone(c[k], r, zone.weight))
            else:
                frozen.append(CircleZone(zone.center, zone.radius, zone.weight))
        if not frozen:
            return None
        path, _, _ = plan_path(problem.replace(zones=ZoneSet(frozen)), "safest",
                               clearance=max(planner.clearance, planner.options.hard_margin))
        pl = path.sample(max(path.length / 200, 1e-3))
        traj = flat3d(planner.model, np.column_stack([pl, np.full(len(pl), problem.altitude)]))
    return traj


def class_seeds(planner: Planner) -> list[tuple[str, Any]]:
    """``(name, trajectory)`` of the over / under / wait / space-time seeds (cached on the
    planner)."""
    key = "_class_seeds"
    if key in planner._paths:
        return planner._paths[key]
    problem = planner.problem
    model = planner.model
    S, G = problem.endpoints()
    straight = flat3d(model, [[*S, problem.altitude], [*G, problem.altitude]], slack=1.2)
    horizon = 3.0 * straight.duration
    ways = in_the_way(problem, horizon)
    lo, hi = planner.altitude_band
    m = planner.options.hard_margin
    out: list[tuple[str, Any]] = []
    for i in ways:
        zone = problem.zones[i]
        io = _footprint(problem, zone, horizon, 2 * m)
        if io is None:
            continue
        try:
            if math.isfinite(zone.ceiling) and zone.ceiling + 3 * m <= hi:
                z = min(zone.ceiling + 2 * m, hi - m)
                out.append((f"over-{i}", flat3d(model, _vertical(problem, io, z))))
            if math.isfinite(zone.floor) and zone.floor - 3 * m >= lo:
                z = max(zone.floor - 2 * m, lo + m)
                out.append((f"under-{i}", flat3d(model, _vertical(problem, io, z))))
        except Exception as exc:  # a seed that cannot be built is skipped
            logger.warning("seed over/under-%d skipped: %s: %s", i, type(exc).__name__, exc)
    timed = [problem.zones[i] for i in ways if not problem.zones[i].is_static]
    if timed and _contact(timed, _fast_line(problem, 0.9 * planner.vehicle.max_speed), 0.0, m):
        flown = _flown(straight)
        for d in np.arange(0.0, horizon + 0.25, 0.25):
            if not _contact(timed, flown, float(d), m):
                out.append(("wait", flat3d(model, [[*S, problem.altitude],
                                                    [*G, problem.altitude]], delay=float(d),
                                           slack=1.2)))
                break
    if any(isinstance(z, CircleZone) and z.moves for z in timed):
        try:
            st = _spacetime(planner, straight)
            if st is not None:
                out.append(("spacetime", st))
        except Exception as exc:  # the safest path can fail on odd snapshots: skip
            logger.warning("seed spacetime skipped: %s: %s", type(exc).__name__, exc)
    planner._paths[key] = out
    return out
