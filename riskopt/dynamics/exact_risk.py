r"""The exact risk of a flown curve: each zone's density integrated along polynomial pieces.

The risk of a trajectory is the integral, along its actual curve (the cubic Hermite curve
through the node positions and velocities of a
:class:`~riskopt.dynamics.trajectory.Trajectory`, or any piecewise polynomial), of every zone's
own density at the time each point is flown: per distance ``∫ rho(p(t), t) |p'(t)| dt``, per
time ``∫ rho(p(t), t) dt`` (:class:`riskopt.exposure.Per`).  ``rho`` depends on the horizontal
distance to the zone's centre ``c(t) = c0 + v t`` and its radius ``r(t) = r0 + g t``; it counts
only strictly between the zone's floor and ceiling (when the pieces carry ``z``) and while the
zone is active.  ``|p'|`` is the 3-D speed when the pieces carry ``z`` (3-D arc length), the
ground speed otherwise.

**By construction.**  Each piece is a polynomial ``p(u)``, ``u in [0, 1]``, flown over
``t = T_i + h_i u``.  Its bounding box (the hull of its Bernstein control points) is queried in
the zone set's STRtree (:meth:`~riskopt.zones.ZoneSet.query_boxes`; a moving circle's box is
swept over the piece's time span), so only nearby zones are looked at.  Each candidate
(piece, zone) pair is split (:mod:`~riskopt.dynamics.risk_split`) at every boundary crossing:

- a circle: the real roots in ``[0, 1]`` of ``|p(u) - c(t)|² - r(t)²`` (a polynomial in ``u``
  for a moving, growing circle too), plus the critical points of ``|p(u) - c(t)|²`` (the
  closest approaches, where a cone-shaped density such as ``linear`` has its kink);
- a polygon: for each edge, the roots of the edge's line equation ``n . (p(u) - a)`` whose point
  lies on the edge;
- the band: the roots of ``z(u) - floor`` and ``z(u) - ceiling``;
- the activity windows: their edges, ``u = (t_edge - T_i) / h_i``.

Roots are the eigenvalues of the companion matrices (batched over pairs, one batch per degree;
leading coefficients below ``1e-14`` of the largest are dropped), the nearly real ones kept
(a double root, a tangency, comes out as a pair with an imaginary part near ``sqrt(eps)``: it is
kept as a breakpoint, which is harmless), then polished by Newton's method on the full
polynomial.  On each sub-interval every density is then analytic (no boundary inside); whether
the zone is entered there is decided at the sub-interval's midpoint (circles: the sign of the
polynomial; polygons: :meth:`~riskopt.zones.PolygonZone.contains`; in the band; active), and
only the entered ones are integrated.  Per distance the speed ``|p'|`` has a kink where the
velocity vanishes inside a piece: the critical points of ``|p'|²`` are breakpoints too.
A shrinking zone must keep a positive radius while it is active during the flight
(:func:`riskopt.exposure3d.check_radii` raises otherwise).

**Quadrature.**  Vectorised adaptive Gauss-Kronrod (G7-K15) over all sub-intervals at once:
each round, the intervals whose error estimate ``|K15 - G7|`` exceeds the mean share of the
tolerance are bisected, until the estimates sum to at most
``max(rtol |total|, atol)`` (:class:`RiskQuadratureOptions`).  The densities are the profiles'
own (:meth:`riskopt.profiles.RiskProfile.density`), evaluated at the true distance, so a missed
crossing would show as a large error estimate, not as a wrong value.

**Error bound** (:attr:`RiskReport.error_bound`): the sum of the accepted intervals' estimates;
plus rounding, ``50 eps`` times the integral of ``|integrand|`` and of the zone's peak density
times the speed (a density such as ``w (r - d)`` loses ``eps w r`` to cancellation near its
boundary); plus, at each crossing (boundary or band), the root's uncertainty
(:func:`~riskopt.dynamics.polypieces.real_roots01`: where the polynomial stays within its
rounding, to first order, or to second order at a tangency) times the density's jump there (the
peak density at a band crossing) and the speed.  The estimate ``|K15 - G7|`` bounds the error of the 7-point rule; the 15-point value
reported is far more accurate on analytic integrands, so the bound is conservative.  Near a
tangency a step density's risk is ill-conditioned (a depth ``e`` gives a chord
``2 sqrt(2 r e)``): there the bound grows to about ``w sqrt(r eps)`` metres, and says so.

Examples
--------
>>> import numpy as np
>>> from riskopt.zones import ZoneSet
>>> coef, h = hermite_pieces([0.0, 5.0], [[0.0, 0.0], [10.0, 0.0]], [[2.0, 0.0], [2.0, 0.0]])
>>> zs = ZoneSet.from_circles([[5.0, 0.0]], [1.0])
>>> rep = pieces_exposure(coef, h, zs)           # straight through the centre: r²
>>> round(rep.total, 12), rep.error_bound < 1e-12
(1.0, True)
>>> round(pieces_exposure(coef, h, zs, per="time").total, 12)     # at 2 m/s
0.5
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import MetricError, ValidationError
from ..exposure import METRIC_PROFILES, ExposureReport, Metric, Per
from ..exposure3d import check_radii
from ..zones import ZoneSet, as_zoneset
from .polypieces import derivative, hermite_pieces, horner_rows, split_pieces
from .risk_split import (
    Densities,
    Tasks,
    candidate_pairs,
    circle_tasks,
    cut_at_speed_minima,
    polygon_tasks,
    speed_columns,
)

__all__ = ["RiskQuadratureOptions", "RiskReport", "hermite_pieces", "split_pieces",
           "pieces_exposure", "cumulative_exposure", "piecewise_exposure"]

logger = logging.getLogger(__name__)

# Gauss-Kronrod 7-15 (QUADPACK qk15): nodes on [-1, 1], Kronrod and Gauss weights.
_XK = (0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
       0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
       0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
       0.207784955007898467600689403773245, 0.0)
_WK = (0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
       0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
       0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
       0.204432940075298892414161999234649, 0.209482141084727828012999174891714)
_WG = (0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
       0.381830050505118944950369775488975, 0.417959183673469387755102040816327)
_NODES = np.array([-x for x in _XK[:-1]] + [x for x in reversed(_XK)])
_W15 = np.array(list(_WK[:-1]) + list(reversed(_WK)))
_W7 = np.zeros(15)
for _i, _w in zip((1, 3, 5, 7), _WG, strict=True):
    _W7[_i] = _w
    _W7[14 - _i] = _w
_FRAC = 0.5 * (_NODES + 1.0)          # the nodes on [0, 1]
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True, kw_only=True)
class RiskQuadratureOptions:
    """Tolerances of the exact risk (see the module docstring).

    Attributes
    ----------
    rtol : float
        Target of the summed error estimates, relative to the total.  Default 1e-12.
    atol : float
        Absolute target (risk units), for totals near zero.  Default 1e-14.
    max_rounds : int
        Most bisection rounds of the adaptive quadrature.  Default 60.
    max_intervals : int
        Most sub-intervals held at once (memory guard).  Default 2_000_000.
    imag_tol : float
        A companion eigenvalue whose imaginary part is at most this (in units of a piece) is
        taken as a real root.  Default 1e-6.
    newton_steps : int
        Newton iterations polishing each root.  Default 4.
    warn_rtol, warn_atol : float
        The stated guarantee: a quadrature that stops short of ``rtol``/``atol`` logs a warning
        only when its error bound also exceeds ``max(warn_rtol * |total|, warn_atol)``
        (defaults 1e-6 and 1e-9, far below the printed digits); otherwise a debug message.
    """

    rtol: float = 1e-12
    atol: float = 1e-14
    max_rounds: int = 60
    max_intervals: int = 2_000_000
    imag_tol: float = 1e-6
    newton_steps: int = 4
    warn_rtol: float = 1e-6
    warn_atol: float = 1e-9


_DEFAULT = RiskQuadratureOptions()


@dataclass(frozen=True)
class RiskReport(ExposureReport):
    """An :class:`~riskopt.exposure.ExposureReport` of a curve, with its error bound.

    Attributes
    ----------
    error_bound : float
        Bound on ``|total - exact|`` (risk units), see the module docstring.
    per_zone_error : ndarray, shape (k,)
        The same bound split by zone.

    ``per_piece`` holds each polynomial piece's (trajectory interval's) part.
    """

    error_bound: float = 0.0
    per_zone_error: np.ndarray = field(default_factory=lambda: np.zeros(0))


# ----------------------------------------------------------------------------- quadrature

class _Integrand:
    """``rho_zone(p(u), t(u)) |p'(u)|`` (per distance) or ``rho_zone(p(u), t(u)) h`` (per
    time) of the tasks, ``t(u) = T + h u`` (the zones' motion and growth)."""

    def __init__(self, coef, T, h, per, zs, task, dens):
        self.x, self.y = coef[:, :, 0], coef[:, :, 1]
        self.vel = [derivative(coef[:, :, i]) for i in range(speed_columns(coef).stop)]
        self.T, self.h, self.per, self.zs, self.task, self.dens = T, h, per, zs, task, dens
        self.weight = np.zeros(len(zs))
        for j in zs.polygon_ids:
            self.weight[j] = zs[int(j)].weight
        # each task's peak density (at the centre, at the larger radius of its interval)
        self.peak = self.weight[task["zone"]].copy()
        circ = np.flatnonzero(task["group"] >= 0)
        rows, pc = task["row"][circ], task["piece"][circ]
        r_hi = zs.radii[rows] + zs.growths[rows] * (T[pc] + h[pc] * np.where(
            zs.growths[rows] > 0, task["b"][circ], task["a"][circ]))
        self.peak[circ] = dens.peak(rows, r_hi)

    def speed(self, piece: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``|p'(u)|`` of the pieces (the 3-D speed times ``h`` when ``z`` is present)."""
        return np.sqrt(sum(horner_rows(c[piece], u) ** 2 for c in self.vel))

    def __call__(self, owner: np.ndarray, u: np.ndarray) -> np.ndarray:
        piece = self.task["piece"][owner]
        group = self.task["group"][owner]
        row = self.task["row"][owner]
        if self.per is Per.DISTANCE:
            fac = self.speed(piece, u)
        else:
            fac = np.broadcast_to(self.h[piece][:, None], u.shape)
        dens = np.empty(u.shape)
        poly = group < 0
        if np.any(poly):
            dens[poly] = self.weight[self.task["zone"][owner[poly]]][:, None]
        m = ~poly
        if np.any(m):
            zs, pm, rm = self.zs, piece[m], row[m]
            t = self.T[pm][:, None] + self.h[pm][:, None] * u[m]
            cx = zs.centers[rm, 0][:, None] + zs.velocities[rm, 0][:, None] * t
            cy = zs.centers[rm, 1][:, None] + zs.velocities[rm, 1][:, None] * t
            d = np.hypot(horner_rows(self.x[pm], u[m]) - cx, horner_rows(self.y[pm], u[m]) - cy)
            r = zs.radii[rm][:, None] + zs.growths[rm][:, None] * t
            dens[m] = self.dens(rm, d, r)
        return dens * fac, self.peak[owner][:, None] * fac


def _gk15(f: _Integrand, owner: np.ndarray, a: np.ndarray, b: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kronrod value, |K15 - G7| and the rounding scale on each interval: the integral of
    ``|f|`` plus the zone's peak density times the speed factor (a density such as
    ``w (r - d)`` loses ``eps w r`` to cancellation near the boundary)."""
    if len(a) == 0:
        z = np.zeros(0)
        return z, z, z
    half = 0.5 * (b - a)
    vals, ref = f(owner, a[:, None] + (b - a)[:, None] * _FRAC[None, :])
    k15 = half * (vals @ _W15)
    g7 = half * (vals @ _W7)
    return k15, np.abs(k15 - g7), half * ((np.abs(vals) + ref) @ _W15)


def _adaptive(f: _Integrand, owner: np.ndarray, a: np.ndarray, b: np.ndarray,
              opts: RiskQuadratureOptions) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Globally adaptive G7-K15 over all intervals: (owner, value, error) per final interval,
    and whether the tolerance was met."""
    val, err, mag = _gk15(f, owner, a, b)
    met = True
    for _ in range(opts.max_rounds):
        tol = max(opts.rtol * abs(math.fsum(val)), opts.atol)
        floor = 50.0 * _EPS * mag
        total_err = float(np.sum(np.maximum(err, floor)))
        if total_err <= tol or len(err) == 0:
            break
        sel = (err > tol / len(err)) & (err > floor)
        if not np.any(sel):
            break
        if len(err) + int(sel.sum()) > opts.max_intervals:
            met = False
            break
        mid = 0.5 * (a[sel] + b[sel])
        o2 = np.concatenate([owner[sel], owner[sel]])
        a2 = np.concatenate([a[sel], mid])
        b2 = np.concatenate([mid, b[sel]])
        v2, e2, m2 = _gk15(f, o2, a2, b2)
        keep = ~sel
        owner, a, b = (np.concatenate([x[keep], y]) for x, y in ((owner, o2), (a, a2), (b, b2)))
        val, err, mag = (np.concatenate([x[keep], y]) for x, y in ((val, v2), (err, e2),
                                                                    (mag, m2)))
    else:
        met = False
    err = np.maximum(err, 50.0 * _EPS * mag)
    if met:
        met = float(np.sum(err)) <= max(opts.rtol * abs(math.fsum(val)), opts.atol)
    return owner, val, err, met


# ----------------------------------------------------------------------------- the risk

def _groups(metric: Metric, zs: ZoneSet) -> tuple[list, list, np.ndarray]:
    """Profiles, their parameter arrays (per circle row) and each circle row's group."""
    kc = len(zs.circle_ids)
    rows_of = np.zeros(kc, dtype=int)
    if metric is not Metric.PROFILE:
        return [METRIC_PROFILES[metric]], [{}], rows_of
    profs, params = [], []
    for g, (prof, where, kw) in enumerate(zs.profile_groups()):
        rows_of[where] = g
        full = {}
        for name, v in kw.items():
            arr = np.full(kc, np.nan)
            arr[where] = v
            full[name] = arr
        profs.append(prof)
        params.append(full)
    return profs, params, rows_of


def pieces_exposure(coef: Any, h: Any, zones: Any, metric: Metric | str = "linear",
                    per: Per | str = "distance", *, t0: float = 0.0,
                    options: RiskQuadratureOptions | None = None) -> RiskReport:
    """Exact risk of a piecewise polynomial curve (see the module docstring).

    Parameters
    ----------
    coef : array_like, shape (m, K+1, d >= 2)
        Each piece's ascending powers of ``u in [0, 1]``, m: columns ``x, y`` and, when
        ``d >= 3``, the height ``z`` (further columns are ignored).  Without ``z`` the zones'
        bands are ignored (the plan view: every zone counts at every height).
    h : array_like, shape (m,)
        Piece durations, s (> 0; the time integral is ``h du``).
    zones : ZoneSet or sequence of zones
        Moving and growing circles, bands and activity windows are accounted for.
    metric : {"linear", "chord", "quadratic", "profile"}
        The density applied to the circles (``profile``: each zone's own); polygons are
        uniform.  ``segment`` (an area) has no density and is refused.
    per : {"distance", "time"}
        ``∫ rho |p'| dt`` (``|p'|`` the 3-D speed when ``z`` is given) or ``∫ rho dt``.
    t0 : float, s, keyword-only, default 0
        Time of the first piece's start, in the zones' clock (seconds from departure).
    options : RiskQuadratureOptions, keyword-only

    Returns
    -------
    RiskReport
        ``per_piece`` (m,), ``per_zone`` (k,), ``error_bound``.

    Raises
    ------
    MetricError
        For ``metric="segment"``.
    ValidationError
        ``zones[i].growth`` when a shrinking zone would reach radius 0 while active within
        the curve's time span (:func:`riskopt.exposure3d.check_radii`).

    Examples
    --------
    >>> from riskopt.zones import CircleZone
    >>> coef = [[[0.0, 0.0, 10.0], [10.0, 0.0, 0.0]]]      # 10 m along x in 5 s at z = 10
    >>> storm = CircleZone([5.0, -5.0], 1.0, velocity=(0.0, 2.0))  # at y = 0 after 2.5 s
    >>> round(pieces_exposure(coef, [5.0], storm, "chord").total, 9)   # the chord's length
    1.414213562
    >>> pieces_exposure(coef, [5.0], CircleZone([5, 0], 1.0, ceiling=8.0)).total
    0.0
    """
    opts = _DEFAULT if options is None else options
    coef = np.asarray(coef, dtype=float)
    h = np.asarray(h, dtype=float).reshape(-1)
    if coef.ndim != 3 or coef.shape[2] < 2 or coef.shape[0] != len(h):
        raise ValidationError("coef", "must have shape (m, K+1, d >= 2) with h of shape (m,)",
                              f"shape {coef.shape}, h {h.shape}")
    if coef.shape[1] < 2:                        # constants: room for the zones' motion
        coef = np.concatenate([coef, np.zeros_like(coef)], axis=1)
    coef = coef[:, :, 0:3]
    zs = as_zoneset(zones)
    met = Metric.coerce(metric, "metric")
    pr = Per.coerce(per, "per")
    if met is Metric.SEGMENT:
        raise MetricError("metric", "'segment' (Lemma 1's area) is not the integral of a "
                          "density along a curve; use 'linear', 'chord', 'quadratic' or "
                          "'profile'", met.value)
    m, k = len(h), len(zs)
    if k == 0 or m == 0:
        return RiskReport(0.0, np.zeros(k), np.zeros(m), met, pr, 0.0, np.zeros(k))
    T = float(t0) + np.concatenate([[0.0], np.cumsum(h)[:-1]])
    check_radii(zs, float(T[-1] + h[-1]), float(T[0]))
    dens = Densities(zs, *_groups(met, zs))
    pi, ti = candidate_pairs(coef, T, h, zs)
    kc = len(zs.circle_ids)
    tasks, jumps = Tasks(), []
    circ = ti < kc
    if np.any(circ):
        circle_tasks(coef, T, h, zs, dens, pi[circ], ti[circ], tasks, jumps, opts)
    if np.any(~circ):
        polygon_tasks(coef, T, h, zs, pi[~circ], ti[~circ] - kc, tasks, jumps, opts)
    task = tasks.arrays()
    owner, task_a, task_b = np.arange(len(task["a"])), task["a"], task["b"]
    if pr is Per.DISTANCE and len(task_a):
        owner, task_a, task_b = cut_at_speed_minima(coef, task, opts)
    f = _Integrand(coef, T, h, pr, zs, task, dens)
    owner, val, err, ok = _adaptive(f, owner, task_a, task_b, opts)
    if not ok:
        bound = float(np.sum(err))
        level = (logging.WARNING if bound > max(opts.warn_rtol * abs(float(np.sum(val))),
                                                opts.warn_atol) else logging.DEBUG)
        logger.log(level, "exact risk: the quadrature stopped short of its target tolerance "
                   "(error bound %.3g)", bound)
    per_zone = np.bincount(task["zone"][owner], weights=val, minlength=k).astype(float)
    per_piece = np.bincount(task["piece"][owner], weights=val, minlength=m).astype(float)
    zone_err = np.bincount(task["zone"][owner], weights=err, minlength=k).astype(float)
    for jp, ju, jerr, jump, jz in jumps:
        if len(ju):
            fac = f.speed(jp, ju) if pr is Per.DISTANCE else h[jp]
            zone_err += np.bincount(jz, weights=np.minimum(jerr, 1.0) * np.abs(jump) * fac,
                                    minlength=k)
    return RiskReport(float(math.fsum(per_zone)), per_zone, per_piece, met, pr,
                      float(math.fsum(zone_err)), zone_err)


def cumulative_exposure(coef: Any, h: Any, t0: float, zones: Any, times: Any,
                        metric: Metric | str = "linear", per: Per | str = "distance", *,
                        options: RiskQuadratureOptions | None = None
                        ) -> tuple[np.ndarray, RiskReport]:
    """The exact risk accumulated from ``t0`` up to each of ``times``.

    The pieces are split at ``times`` (:func:`~riskopt.dynamics.polypieces.split_pieces`) and
    :func:`pieces_exposure` of the sub-pieces is summed in order, so the last value equals the
    whole curve's risk (up to rounding of the sum).

    Parameters
    ----------
    coef, h, zones, metric, per, options
        As :func:`pieces_exposure`; the pieces run one after the other from ``t0``.
    t0 : float
        Start time, s.
    times : array_like, shape (q,)
        Query times, s, within ``[t0, t0 + sum(h)]``.

    Returns
    -------
    cumulative : ndarray, shape (q,)
    report : RiskReport
        Of the sub-pieces (``per_piece`` per sub-piece, ``error_bound`` of every value).

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> coef, h = hermite_pieces([0.0, 5.0], [[0.0, 0.0], [10.0, 0.0]], [[2.0, 0.0]] * 2)
    >>> cum, _ = cumulative_exposure(coef, h, 0.0, ZoneSet.from_circles([[5, 0]], [1.0]),
    ...                              [0.0, 2.5, 5.0])
    >>> [round(float(c), 12) for c in cum]
    [0.0, 0.5, 1.0]
    """
    coef = np.asarray(coef, dtype=float)
    h = np.asarray(h, dtype=float).reshape(-1)
    tq = np.asarray(times, dtype=float).reshape(-1)
    nodes = t0 + np.concatenate([[0.0], np.cumsum(h)])
    i = np.clip(np.searchsorted(nodes, tq, side="right") - 1, 0, len(h) - 1)
    u = (tq - nodes[i]) / h[i]
    sub, sub_h, _ = split_pieces(coef, h, np.column_stack([i, u]))
    rep = pieces_exposure(sub, sub_h, zones, metric, per, t0=t0, options=options)
    ends = np.concatenate([[nodes[0]], nodes[0] + np.cumsum(sub_h)])
    cum = np.concatenate([[0.0], np.cumsum(rep.per_piece)])
    return np.interp(tq, ends, cum), rep


def piecewise_exposure(durations: Any, coefficients: Any, zones: Any,
                       metric: Metric | str = "linear", per: Per | str = "distance", *,
                       t0: float = 0.0,
                       options: RiskQuadratureOptions | None = None) -> RiskReport:
    """:func:`pieces_exposure` of pieces in ascending powers of local time ``s`` (s), the
    layout of :class:`~riskopt.trajopt.bezier.PiecewisePolynomial` (the smoothing's curve):
    ``coefficients`` (m, K+1, d >= 2; a third column is ``z``), ``durations`` (m,), the
    first starting at ``t0`` (s).

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> coef = [[[0.0, 0.0], [2.0, 0.0]]]                  # x = 2 s, y = 0 for 5 s
    >>> round(piecewise_exposure([5.0], coef, ZoneSet.from_circles([[5, 0]], [1.0])).total, 12)
    1.0
    """
    h = np.asarray(durations, dtype=float).reshape(-1)
    c = np.asarray(coefficients, dtype=float)
    scale = h[:, None] ** np.arange(c.shape[1])[None, :]
    return pieces_exposure(c * scale[:, :, None], h, zones, metric, per, t0=t0,
                           options=options)
