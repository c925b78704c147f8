r"""Zones in altitude and in time inside the NLP: banded, moving, windowed densities and hard zones.

The planar NLP (:mod:`.transcription`, :mod:`.risk_model`) sees static zones on the ground
track.  When a problem's zones have a floor or a ceiling, move or grow, have activity windows,
or are hard (issues 16 and 17), the transcription takes its risk rows and extra constraint rows
from here instead (:func:`nlp_terms`), built from a hashable :class:`Zones3D` (part of the NLP's
spec, :func:`zones3d_of`).  Every term is evaluated at the time of the point it is evaluated
at: node ``k`` is at ``t_k = k T / N`` (the free final time ``T``) and the Hermite point at
fraction ``tau`` of interval ``k`` at ``(k + tau) T / N``.

**Soft zones** (the smoothed risk, continuation in ``kappa`` as the planar one): the profile's
smoothed density of the distance to the centre ``c(t) = c_0 + v t`` with radius
``r(t) = max(r_0 + \dot r t, 0)`` (each profile's own
:meth:`~riskopt.profiles.RiskProfile.smoothed_density`), times the smoothed indicator of the
band, ``sigma((z - floor) / delta_z) sigma((ceiling - z) / delta_z)`` with ``delta_z = kappa
r_0``, times the smoothed indicator of the windows, ``sum_j sigma((t - t_j0) / delta_t)
sigma((t_j1 - t) / delta_t)`` with ``delta_t = kappa r_0 / v_max`` (``sigma`` the logistic
function).  Polygon zones (static) take the band and window factors the same way.  Hard
zones are not in the risk: they are constraints, never a penalty.

**Hard zones** (constraint rows ``g >= 0`` at ``checks`` points per interval, ``tau = j /
checks``, ``j = 1 .. checks``; node 0 is the fixed start): a point must be outside the zone
plus ``margin`` in plan view, OR (a banded zone, when the seed's class allows it) above its
ceiling plus ``margin`` (``over``) or below its floor minus ``margin`` (``under``), OR at a
time the zone is not active (``time_margin`` seconds away from every window, converted to
metres at the vehicle's top speed), OR after a shrinking zone vanished.  The disjunction is the
smoothed maximum ``tau_s log sum_i exp(a_i / tau_s) - tau_s log n``, a lower bound of
``max_i a_i`` (so ``g >= 0`` implies the exact disjunction: the smoothing is conservative);
``tau_s = margin / 4``.  A convex polygon piece's plan-view term is the largest signed edge
distance minus ``margin`` (a lower bound of the distance to the piece).  Which alternatives a
banded zone gets is its *mode* (:data:`MODES`): ``"plan"`` (round only), ``"over"``,
``"under"``; the multi-start builds one NLP per seed class (:mod:`.classes`).

The number of check points is chosen so that between two of them the trajectory cannot dip
more than half the margin into a zone (:func:`hard_checks`); the returned trajectory is then
checked on the continuous curve (:func:`riskopt.dynamics.hardzones.hard_zone_check`).

Examples
--------
>>> from riskopt.problem import Problem
>>> from riskopt.zones import CircleZone
>>> drifting = CircleZone([10, 0], 2.0, velocity=[0, 1])     # soft, moving north at 1 m/s
>>> ex = zones3d_of(Problem("p", [drifting], start=[0, 0], goal=[20, 0]), margin=0.5,
...                 speed=10.0, checks=3)
>>> len(ex.soft), ex.hard
(1, ())
>>> zones3d_of(Problem("q", [CircleZone([10, 0], 2.0)], start=[0, 0], goal=[20, 0]),
...            margin=0.5, speed=10.0, checks=3) is None
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ... import profiles
from ...problem import Problem
from ...zones import CircleZone, ZoneSet
from .risk_model import polygon_data

__all__ = ["Zones3D", "MODES", "zones3d_of", "needs_zones3d", "with_modes", "nlp_terms",
           "hard_checks", "planner_extras", "more_checks"]

MODES = ("plan", "over", "under")
"""How a banded hard zone may be passed: round it only, or also over its ceiling / under its
floor."""


@dataclass(frozen=True)
class Zones3D:
    """The zones as the 3-D, timed NLP sees them (hashable: part of the NLP's spec).

    Attributes
    ----------
    soft : tuple
        Soft circles ``(cx, cy, r, w, profile, params, floor, ceiling, vx, vy, growth,
        windows)`` and polygons ``("polygon", w, size, edges, floor, ceiling, windows)``.
    hard : tuple
        Hard circles ``("circle", cx, cy, r, floor, ceiling, vx, vy, growth, windows, mode)``
        and convex polygon pieces ``("piece", edges, floor, ceiling, windows, mode)``.
    hard_zone : tuple of int
        The zone index of each ``hard`` row.
    margin : float
        Clearance kept from hard zones, m (plan view and vertically).
    time_margin : float
        Seconds kept from the ends of a hard zone's windows.
    speed : float
        Metres per second of the time alternatives (the vehicle's top speed).
    checks : int
        Hard-zone check points per interval.
    """

    soft: tuple
    hard: tuple
    hard_zone: tuple
    margin: float
    time_margin: float
    speed: float
    checks: int

    @property
    def n_hard(self) -> int:
        """Hard-zone rows per check point."""
        return len(self.hard)


def needs_zones3d(problem: Problem) -> bool:
    """Whether a problem's zones need this module (bands, motion, windows or hard zones)."""
    zs = problem.zones
    return len(zs) > 0 and (not zs.is_static or zs.has_bands or zs.any_hard)


def _windows(zone: Any) -> tuple:
    return () if zone.active is None else tuple((float(a), float(b)) for a, b in zone.active)


def _pieces(zone: Any) -> list[tuple]:
    """``(edges, size)`` of a polygon zone's convex pieces: :func:`.risk_model.polygon_data`
    of a set holding only ``zone`` (outward edge normals ``(nx, ny, b)``, the size ``2 area /
    perimeter``, m)."""
    return [(edges, size) for _w, size, edges in polygon_data(_Only(ZoneSet([zone])))]


@dataclass(frozen=True)
class _Only:
    """What :func:`.risk_model.polygon_data` reads of a problem: its zones."""

    zones: ZoneSet


def zones3d_of(problem: Problem, *, margin: float, speed: float, checks: int,
               band: tuple[float, float] | None = None,
               time_margin: float = 0.25) -> Zones3D | None:
    """The :class:`Zones3D` of a problem, or None when its zones are planar, static and soft.

    Zones entirely outside the flight's altitude ``band`` (default the problem's) are left
    out (they can never be met).  Banded hard zones start in mode ``"plan"``
    (:func:`with_modes` sets others).
    """
    if not needs_zones3d(problem):
        return None
    lo, hi = band if band is not None else (problem.band.min, problem.band.max)
    soft: list = []
    hard: list = []
    ids: list = []
    for i, zone in enumerate(problem.zones):
        if zone.ceiling <= lo or zone.floor >= hi:
            continue
        win = _windows(zone)
        if isinstance(zone, CircleZone):
            if zone.hard:
                hard.append(("circle", float(zone.center[0]), float(zone.center[1]),
                             float(zone.radius), zone.floor, zone.ceiling,
                             float(zone.velocity[0]), float(zone.velocity[1]),
                             float(zone.growth), win, "plan"))
                ids.append(i)
            else:
                params = tuple((k, float(v)) for k, v in zone.profile_params.items()
                               if v is not None)        # unset: the default, r(t) / 3
                soft.append((float(zone.center[0]), float(zone.center[1]), float(zone.radius),
                             float(zone.weight), zone.profile.value, params, zone.floor,
                             zone.ceiling, float(zone.velocity[0]), float(zone.velocity[1]),
                             float(zone.growth), win))
        else:
            for edges, size in _pieces(zone):
                if zone.hard:
                    hard.append(("piece", edges, zone.floor, zone.ceiling, win, "plan"))
                    ids.append(i)
                else:
                    soft.append(("polygon", float(zone.weight), size, edges, zone.floor,
                                 zone.ceiling, win))
    return Zones3D(tuple(soft), tuple(hard), tuple(ids), float(margin), float(time_margin),
                   float(speed), int(checks))


def with_modes(ex: Zones3D, modes: dict[int, str]) -> Zones3D:
    """``ex`` with the banded hard zones of ``modes`` (zone index -> mode) set to that mode.

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> from riskopt.zones import CircleZone
    >>> p = Problem("p", [CircleZone([10, 0], 2.0, ceiling=8, hard=True)], start=[0, 0],
    ...             goal=[20, 0], altitude={"min": 5, "max": 12})
    >>> with_modes(zones3d_of(p, margin=0.5, speed=10.0, checks=3), {0: "over"}).hard[0][-1]
    'over'
    """
    rows = []
    for zid, row in zip(ex.hard_zone, ex.hard):
        mode = modes.get(zid, row[-1])
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        rows.append(row[:-1] + (mode,))
    return replace(ex, hard=tuple(rows))


def hard_checks(ex_margin: float, speed: float, accel: float, h: float, sizes: Any,
                *, cap: int = 12) -> int:
    """Check points per interval so that between two of them (``s`` apart in time) the
    trajectory dips at most ``margin / 2`` into a zone of radius ``R``: the chord's sagitta
    ``(v s)² / (8 R)`` plus the curve's deviation from the chord ``a s² / 8`` (relative speed
    ``v``, acceleration ``a``).

    Examples
    --------
    >>> hard_checks(1.0, 15.0, 30.0, 1.0, [20.0])
    4
    """
    R = max(float(np.min(sizes)) if len(sizes) else 1.0, 1e-3)
    for n in range(1, cap + 1):
        s = h / n
        if (speed * s) ** 2 / (8 * R) + accel * s * s / 8 <= ex_margin / 2:
            return n
    return cap


def planner_extras(planner: Any, N: int, h_est: float) -> Zones3D | None:
    """The :class:`Zones3D` of a planner's NLP with ``N`` intervals of about ``h_est`` s
    (margins from its options, check points by :func:`hard_checks` at the vehicle's top
    speed plus the zones' drift and its top acceleration)."""
    problem = planner.problem
    veh = planner.vehicle
    opts = planner.options
    zs = problem.zones
    hard = [zs[int(i)] for i in zs.hard_ids]
    drift = max((float(np.hypot(*z.velocity)) + abs(z.growth) for z in hard
                 if isinstance(z, CircleZone)), default=0.0)
    sizes = [z.radius if isinstance(z, CircleZone) else
             min(size for _e, size in _pieces(z)) for z in hard]
    accel = veh.thrust_accel_max + 9.81
    checks = hard_checks(opts.hard_margin, veh.max_speed + drift, accel, h_est, sizes) \
        if hard else 1
    return zones3d_of(problem, margin=opts.hard_margin, speed=veh.max_speed, checks=checks,
                      band=planner.altitude_band, time_margin=opts.hard_time_margin)


def more_checks(spec: Any, cap: int = 24) -> Any:
    """``spec`` with twice the hard-zone check points per interval (at most ``cap``): the
    refinement after a continuous check found a dip between two of them."""
    ex = spec.extras
    if ex is None or ex.checks >= cap:
        return spec
    return replace(spec, extras=replace(ex, checks=min(2 * ex.checks, cap)))


# ----------------------------------------------------------------------- symbolic terms
def _sig(ca, x):
    return 0.5 * (1 + ca.tanh(0.5 * x))


def _band(ca, z, floor, ceiling, delta):
    out = 1
    if math.isfinite(floor):
        out = out * _sig(ca, (z - floor) / delta)
    if math.isfinite(ceiling):
        out = out * _sig(ca, (ceiling - z) / delta)
    return out


def _window(ca, t, windows, delta):
    if not windows:
        return 1
    return sum(_sig(ca, (t - a) / delta) * _sig(ca, (b - t) / delta) for a, b in windows)


def density(ca, ex: Zones3D, px, py, pz, t, kappa, v_max: float) -> tuple:
    """The smoothed density of the soft zones at ``(px, py, pz)`` and time ``t`` (SX),
    split ``(step, smooth)`` as :func:`~riskopt.trajopt.ocp.risk_model.smoothed_density`."""
    step, smooth = 0, 0
    for z in ex.soft:
        if z[0] == "polygon":
            _, w, size, edges, floor, ceiling, win = z
            e = np.array(edges, dtype=float)
            s = (ca.DM(e[:, 2]) - (ca.DM(e[:, 0]) * px + ca.DM(e[:, 1]) * py)) / (kappa * size)
            soft = ca.fmax(-s, 0) + ca.log1p(ca.exp(-ca.fabs(s)))
            val = w * ca.exp(-ca.sum1(soft))
            scale = size
            is_step = True
        else:
            cx, cy, r, w, name, params, floor, ceiling, vx, vy, g, win = z
            prof = profiles.get(name)
            rt = ca.fmax(r + g * t, 1e-6 * r) if g else r
            d2 = (px - cx - vx * t) ** 2 + (py - cy - vy * t) ** 2
            val = w * prof.smoothed_density(ca, d2, rt, 1.0, kappa, **dict(params))
            scale = r
            is_step = prof.is_step
        val = val * _band(ca, pz, floor, ceiling, kappa * scale)
        val = val * _window(ca, t, win, kappa * scale / max(v_max, 1e-9))
        if is_step:
            step = step + val
        else:
            smooth = smooth + val
    return step, smooth


def _smax(ca, alts: list, tau: float):
    """A smooth lower bound of ``max(alts)`` (log-sum-exp minus ``tau log n``)."""
    if len(alts) == 1:
        return alts[0]
    a = ca.vertcat(*alts)
    m = ca.mmax(a)
    return m + tau * ca.log(ca.sum1(ca.exp((a - m) / tau))) - tau * math.log(len(alts))


def _smin(ca, a, b, tau: float):
    """A smooth lower bound of ``min(a, b)``."""
    return -_smax(ca, [-a, -b], tau) - tau * math.log(2)


def _time_alts(ca, t, windows, growth, r0, tm: float, V: float, tau: float) -> list:
    alts = []
    if windows:
        alts.append((windows[0][0] - tm - t) * V)
        alts.append((t - windows[-1][1] - tm) * V)
        for (_a, b), (c, _d) in zip(windows[:-1], windows[1:]):
            alts.append(_smin(ca, (t - b - tm) * V, (c - tm - t) * V, tau))
    if growth < 0:
        alts.append((t - r0 / -growth - tm) * V)
    return alts


def hard_rows(ca, ex: Zones3D, px, py, pz, t):
    """The hard-zone constraint values (``>= 0`` when satisfied) at one point (SX)."""
    m, tm, V = ex.margin, ex.time_margin, ex.speed
    tau = m / 4
    out = []
    for row in ex.hard:
        if row[0] == "circle":
            _, cx, cy, r, floor, ceiling, vx, vy, g, win, mode = row
            rt = ca.fmax(r + g * t, 0) if g else r
            d = ca.sqrt((px - cx - vx * t) ** 2 + (py - cy - vy * t) ** 2 + (1e-3 * r) ** 2)
            alts = [d - rt - m]
        else:
            _, edges, floor, ceiling, win, mode = row
            e = np.array(edges, dtype=float)
            sd = ca.DM(e[:, 0]) * px + ca.DM(e[:, 1]) * py - ca.DM(e[:, 2])
            alts = [_smax(ca, [sd[i] for i in range(sd.shape[0])], tau) - m]
            g, r = 0.0, 1.0
        if mode == "over" and math.isfinite(ceiling):
            alts.append(pz - ceiling - m)
        if mode == "under" and math.isfinite(floor):
            alts.append(floor - m - pz)
        alts.extend(_time_alts(ca, t, win, g, r, tm, V, tau))
        out.append(_smax(ca, alts, tau))
    return ca.vertcat(*out) if out else ca.SX(0, 1)


def _hermite(tau: float):
    t2, t3 = tau * tau, tau ** 3
    return 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2


def nlp_terms(ca, spec: Any, Xa, Xb, hh, P, *, i_kappa: int, i_epsv: int, n_p: int):
    """The risk rows ``(1, N)``, their split ``(2, N)`` and the hard-zone rows of the NLP of
    ``spec`` (MX, in the variables ``Xa = X[:, :N]``, ``Xb = X[:, 1:]``, ``hh = T / N``).

    The risk is the midpoint rule on ``spec.subsamples`` Hermite points per interval (as the
    planar transcription) of :func:`density`; the hard rows are :func:`hard_rows` at
    ``ex.checks`` Hermite points per interval (interval-major, point, zone).
    """
    ex: Zones3D = spec.extras
    nx = Xa.shape[0]
    N = spec.nodes
    x = ca.SX.sym("x", nx)
    x1 = ca.SX.sym("x1", nx)
    h = ca.SX.sym("h")
    k = ca.SX.sym("k")
    p = ca.SX.sym("p", n_p)
    p0, v0, pe, ve = x[0:3], x[3:6], x1[0:3], x1[3:6]
    M = spec.subsamples
    v_max = spec.vehicle.max_speed
    r_step, r_smooth = 0, 0
    for j in range(M):
        tau = (j + 0.5) / M
        a00, a10, a01, a11 = _hermite(tau)
        pos = a00 * p0 + a10 * h * v0 + a01 * pe + a11 * h * ve
        st, sm = density(ca, ex, pos[0], pos[1], pos[2], (k + tau) * h, p[i_kappa], v_max)
        if spec.per == "distance":
            d00 = 6 * tau * tau - 6 * tau
            d10 = 3 * tau * tau - 4 * tau + 1
            d11 = 3 * tau * tau - 2 * tau
            hv = d00 * (p0[0:2] - pe[0:2]) + h * (d10 * v0[0:2] + d11 * ve[0:2])
            weight = ca.sqrt(ca.sumsqr(hv) + (h * p[i_epsv]) ** 2)
        else:
            weight = h
        r_step = r_step + st * weight
        r_smooth = r_smooth + sm * weight
    f_split = ca.Function("risk3d", [x, x1, h, k, p], [ca.vertcat(r_step, r_smooth) / M])
    rows_h = []
    for j in range(1, ex.checks + 1):
        tau = j / ex.checks
        a00, a10, a01, a11 = _hermite(tau)
        pos = a00 * p0 + a10 * h * v0 + a01 * pe + a11 * h * ve
        rows_h.append(hard_rows(ca, ex, pos[0], pos[1], pos[2], (k + tau) * h))
    f_hard = ca.Function("hard3d", [x, x1, h, k], [ca.vertcat(*rows_h)])
    K = ca.DM(np.arange(N, dtype=float)).T
    split = f_split.map(N)(Xa, Xb, hh, K, P)
    rows = split[0, :] + split[1, :]
    hard = ca.vec(f_hard.map(N)(Xa, Xb, hh, K)) if ex.n_hard else ca.MX(0, 1)
    return rows, split, hard
