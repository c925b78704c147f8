r"""The exact risk of a flown curve: each zone's density integrated along polynomial pieces.

The risk of a trajectory is the integral, along its actual ground track (the cubic Hermite
curve through the node positions and velocities of a
:class:`~riskopt.dynamics.trajectory.Trajectory`, or any piecewise polynomial), of every zone's
own density: per distance ``∫ rho(p(t)) |p'(t)| dt``, per time ``∫ rho(p(t)) dt`` (``p`` the
horizontal position, :class:`riskopt.exposure.Per`).

**By construction.**  Each piece is a polynomial ``p(u)``, ``u in [0, 1]``, in ``x`` and ``y``.
Its bounding box (the hull of its Bernstein control points) is queried in the zone set's STRtree
(:meth:`~riskopt.zones.ZoneSet.query_boxes`), so only nearby zones are looked at.  For each
candidate (piece, zone) pair the piece is split at every boundary crossing:

- a circle: the real roots in ``[0, 1]`` of ``|p(u) - c|² - r²`` (degree ``2 deg p``), plus the
  critical points of that polynomial (the closest approaches, where a cone-shaped density such
  as ``linear`` has its kink when the curve passes through the centre);
- a polygon: for each edge, the roots of the edge's line equation ``n . (p(u) - a)`` whose point
  lies on the edge.

Roots are the eigenvalues of the companion matrices (batched over pairs, one batch per degree;
leading coefficients below ``1e-14`` of the largest are dropped), the nearly real ones kept
(a double root, a tangency, comes out as a pair with an imaginary part near ``sqrt(eps)``: it is
kept as a breakpoint, which is harmless), then polished by Newton's method on the full
polynomial.  On each sub-interval every density is then analytic (no boundary inside); whether
the zone is entered there is decided at the sub-interval's midpoint (circles: the sign of the
polynomial; polygons: :meth:`~riskopt.zones.PolygonZone.contains`), and only the entered ones
are integrated.  Per distance the ground speed ``|p'|`` has a kink where the horizontal
velocity vanishes inside a piece: the critical points of ``|p'|²`` are breakpoints too.

**Quadrature.**  Vectorised adaptive Gauss-Kronrod (G7-K15) over all sub-intervals at once:
each round, the intervals whose error estimate ``|K15 - G7|`` exceeds the mean share of the
tolerance are bisected, until the estimates sum to at most
``max(rtol |total|, atol)`` (:class:`RiskQuadratureOptions`).  The densities are the profiles'
own (:meth:`riskopt.profiles.RiskProfile.density`), evaluated at the true distance, so a missed
crossing would show as a large error estimate, not as a wrong value.

**Error bound** (:attr:`RiskReport.error_bound`): the sum of the accepted intervals' estimates;
plus rounding, ``50 eps`` times the integral of ``|integrand|`` and of the zone's peak density
times the speed (a density such as ``w (r - d)`` loses ``eps w r`` to cancellation near its
boundary); plus, at each crossing, the root's uncertainty
(:func:`~riskopt.dynamics.polypieces.real_roots01`: where the polynomial stays within its
rounding, to first order, or to second order at a tangency) times the density's jump there and
the speed.  The estimate ``|K15 - G7|`` bounds the error of the 7-point rule; the 15-point value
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
from ..zones import ZoneSet, as_zoneset
from .polypieces import (
    bernstein_boxes,
    derivative,
    hermite_pieces,
    horner_rows,
    multiply,
    real_roots01,
    split_pieces,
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


# ----------------------------------------------------------------------------- tasks

class _Tasks:
    """Sub-intervals to integrate, one zone each, gathered as arrays (internal): the piece,
    the zone (index in the set), the ends ``a < b`` in ``u``, the profile group (-1 for a
    polygon) and the circle row (-1 for a polygon)."""

    _NAMES = ("piece", "zone", "a", "b", "group", "row")

    def __init__(self) -> None:
        self._parts: dict[str, list] = {k: [] for k in self._NAMES}

    def add(self, piece, zone, a, b, group, row) -> None:
        n = len(a)
        for k, v in zip(self._NAMES, (piece, zone, a, b, group, row)):
            self._parts[k].append(np.broadcast_to(v, n))

    def arrays(self) -> dict[str, np.ndarray]:
        if not self._parts["a"]:
            return {k: np.zeros(0, dtype=float if k in ("a", "b") else int)
                    for k in self._NAMES}
        return {k: np.concatenate(v) for k, v in self._parts.items()}


def _intervals(pair: np.ndarray, u: np.ndarray, n_pairs: int, lo: Any = 0.0, hi: Any = 1.0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-intervals (pair, a, b) of each pair's ``[lo, hi]`` cut at the points (pair, u)."""
    p = np.concatenate([np.arange(n_pairs), np.arange(n_pairs), pair])
    x = np.concatenate([np.broadcast_to(lo, n_pairs), np.broadcast_to(hi, n_pairs), u])
    order = np.lexsort((x, p))
    p, x = p[order], x[order]
    keep = (p[1:] == p[:-1]) & (x[1:] > x[:-1])
    return p[:-1][keep], x[:-1][keep], x[1:][keep]


def _speed_cuts(coef: np.ndarray, pieces: np.ndarray, opts: RiskQuadratureOptions
                ) -> tuple[np.ndarray, np.ndarray]:
    """Critical points (piece, u) of the squared ground speed of ``pieces``."""
    if coef.shape[1] < 3 or len(pieces) == 0:
        z = np.zeros(0)
        return z.astype(int), z
    d = derivative(coef[pieces][:, :, 0:2].transpose(0, 2, 1))      # (P, 2, K)
    s2 = multiply(d[:, 0], d[:, 0]) + multiply(d[:, 1], d[:, 1])
    row, u, _ = real_roots01(derivative(s2), opts.imag_tol, opts.newton_steps)
    return pieces[row], u


def _cut_at_speed_minima(coef: np.ndarray, task: dict, opts: RiskQuadratureOptions
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tasks' intervals (owner task, a, b) split at the critical points of the ground
    speed in their pieces (where ``|p'|`` may have a kink)."""
    n = len(task["a"])
    sp, su = _speed_cuts(coef, np.unique(task["piece"]), opts)
    if len(sp) == 0:
        return np.arange(n), task["a"], task["b"]
    order = np.argsort(sp, kind="stable")
    sp, su = sp[order], su[order]
    first = np.searchsorted(sp, task["piece"], side="left")
    n_cut = np.searchsorted(sp, task["piece"], side="right") - first
    rep = np.repeat(np.arange(n), n_cut)
    offs = np.arange(len(rep)) - np.repeat(np.cumsum(n_cut) - n_cut, n_cut)
    cu = su[np.repeat(first, n_cut) + offs]
    ok = (cu > task["a"][rep]) & (cu < task["b"][rep])
    return _intervals(rep[ok], cu[ok], n, task["a"], task["b"])


def _circle_tasks(coef, zs, rows_of, inner, pi, ci, tasks, jumps, opts) -> None:
    """Sub-intervals inside the circles ``ci`` (rows) of the pieces ``pi``."""
    x = coef[pi, :, 0].copy()
    y = coef[pi, :, 1].copy()
    x[:, 0] -= zs.centers[ci, 0]
    y[:, 0] -= zs.centers[ci, 1]
    g = multiply(x, x) + multiply(y, y)
    g[:, 0] -= zs.radii[ci] ** 2
    row, u, err = real_roots01(g, opts.imag_tol, opts.newton_steps)
    crow, cu, _ = real_roots01(derivative(g), opts.imag_tol, opts.newton_steps)
    jumps.append((pi[row], u, err, inner[ci[row]], zs.circle_ids[ci[row]]))
    pair, a, b = _intervals(np.concatenate([row, crow]), np.concatenate([u, cu]), len(pi))
    inside = horner_rows(g[pair], 0.5 * (a + b)) < 0
    pair, a, b = pair[inside], a[inside], b[inside]
    tasks.add(pi[pair], zs.circle_ids[ci[pair]], a, b, rows_of[ci[pair]], ci[pair])


def _polygon_tasks(coef, zs, pi, qi, tasks, jumps, opts) -> None:
    """Sub-intervals inside the polygons ``qi`` (indices into ``zs.polygons``) of pieces ``pi``."""
    polys = zs.polygons
    edges = []
    for q in range(len(polys)):
        poly = polys[q].polygon
        segs = []
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords)
            segs.append(np.column_stack([c[:-1], c[1:]]))
        edges.append(np.concatenate(segs))
    count = np.array([len(edges[q]) for q in qi], dtype=int)
    pair = np.repeat(np.arange(len(pi)), count)
    e = np.concatenate([edges[q] for q in qi]) if len(qi) else np.zeros((0, 4))
    A, d = e[:, 0:2], e[:, 2:4] - e[:, 0:2]
    length2 = np.sum(d * d, axis=1)
    nrm = np.column_stack([-d[:, 1], d[:, 0]]) / np.sqrt(length2)[:, None]
    cx, cy = coef[pi[pair], :, 0], coef[pi[pair], :, 1]
    lin = nrm[:, 0:1] * cx + nrm[:, 1:2] * cy
    lin[:, 0] -= np.sum(nrm * A, axis=1)
    row, u, err = real_roots01(lin, opts.imag_tol, opts.newton_steps)
    pt = np.column_stack([horner_rows(cx[row], u), horner_rows(cy[row], u)])
    tau = np.sum((pt - A[row]) * d[row], axis=1) / length2[row]
    on = (tau >= -1e-9) & (tau <= 1 + 1e-9)
    row, u, err = row[on], u[on], err[on]
    weight = np.array([p.weight for p in polys])
    jumps.append((pi[pair[row]], u, err, weight[qi[pair[row]]], zs.polygon_ids[qi[pair[row]]]))
    ip, a, b = _intervals(pair[row], u, len(pi))
    mid = 0.5 * (a + b)
    pts = np.column_stack([horner_rows(coef[pi[ip], :, 0], mid), horner_rows(coef[pi[ip], :, 1], mid)])
    inside = np.zeros(len(ip), dtype=bool)
    for q in np.unique(qi):
        m = qi[ip] == q
        inside[m] = polys[q].contains(pts[m])
    ip, a, b = ip[inside], a[inside], b[inside]
    tasks.add(pi[ip], zs.polygon_ids[qi[ip]], a, b, -1, -1)


# ----------------------------------------------------------------------------- quadrature

class _Integrand:
    """``rho_zone(p(u)) |p'(u)|`` (per distance) or ``rho_zone(p(u)) h`` (per time) of tasks."""

    def __init__(self, coef, h, per, zs, task, profs, params):
        self.x, self.y = coef[:, :, 0], coef[:, :, 1]
        self.dx, self.dy = derivative(self.x), derivative(self.y)
        self.h, self.per, self.zs, self.task = h, per, zs, task
        self.profs, self.params = profs, params
        self.weight = np.zeros(len(zs))
        for j in zs.polygon_ids:
            self.weight[j] = zs[int(j)].weight
        # each task's peak density (at the centre: profiles are nonincreasing in d)
        self.peak = self.weight[task["zone"]].copy()
        circ = task["group"] >= 0
        rows = task["row"][circ]
        peak = np.zeros(len(rows))
        for g, prof in enumerate(profs):
            m = task["group"][circ] == g
            if np.any(m):
                rm = rows[m]
                peak[m] = prof.density(np.zeros(len(rm)), zs.radii[rm], zs.weights[rm],
                                       **{k: v[rm] for k, v in params[g].items()})
        self.peak[circ] = peak

    def __call__(self, owner: np.ndarray, u: np.ndarray) -> np.ndarray:
        piece = self.task["piece"][owner]
        group = self.task["group"][owner]
        row = self.task["row"][owner]
        if self.per is Per.DISTANCE:
            fac = np.hypot(horner_rows(self.dx[piece], u), horner_rows(self.dy[piece], u))
        else:
            fac = np.broadcast_to(self.h[piece][:, None], u.shape)
        dens = np.empty(u.shape)
        poly = group < 0
        if np.any(poly):
            dens[poly] = self.weight[self.task["zone"][owner[poly]]][:, None]
        zs = self.zs
        for g, prof in enumerate(self.profs):
            m = group == g
            if not np.any(m):
                continue
            pm, rm = piece[m], row[m]
            d = np.hypot(horner_rows(self.x[pm], u[m]) - zs.centers[rm, 0][:, None],
                         horner_rows(self.y[pm], u[m]) - zs.centers[rm, 1][:, None])
            kw = {k: v[rm][:, None] for k, v in self.params[g].items()}
            dens[m] = prof.density(d, zs.radii[rm][:, None], zs.weights[rm][:, None], **kw)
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


def _inner(zs: ZoneSet, profs: list, params: list, rows_of: np.ndarray) -> np.ndarray:
    """Each circle's density just inside its boundary (the jump of a step profile)."""
    out = np.zeros(len(zs.circle_ids))
    for g, prof in enumerate(profs):
        m = rows_of == g
        if np.any(m):
            r = zs.radii[m]
            out[m] = prof.density(r * (1 - 1e-12), r, zs.weights[m],
                                  **{k: v[m] for k, v in params[g].items()})
    return out


def pieces_exposure(coef: Any, h: Any, zones: Any, metric: Metric | str = "linear",
                    per: Per | str = "distance", *,
                    options: RiskQuadratureOptions | None = None) -> RiskReport:
    """Exact risk of a piecewise polynomial ground track (see the module docstring).

    Parameters
    ----------
    coef : array_like, shape (m, K+1, d >= 2)
        Each piece's ascending powers of ``u in [0, 1]`` (columns ``x, y``, ...), m.
    h : array_like, shape (m,)
        Piece durations, s (> 0; the time integral is ``h du``).
    zones : ZoneSet or sequence of zones
    metric : {"linear", "chord", "quadratic", "profile"}
        The density applied to the circles (``profile``: each zone's own); polygons are
        uniform.  ``segment`` (an area) has no density and is refused.
    per : {"distance", "time"}
    options : RiskQuadratureOptions, keyword-only

    Returns
    -------
    RiskReport
        ``per_piece`` (m,), ``per_zone`` (k,), ``error_bound``.

    Raises
    ------
    MetricError
        For ``metric="segment"``.
    """
    opts = _DEFAULT if options is None else options
    coef = np.asarray(coef, dtype=float)
    h = np.asarray(h, dtype=float).reshape(-1)
    if coef.ndim != 3 or coef.shape[2] < 2 or coef.shape[0] != len(h):
        raise ValidationError("coef", "must have shape (m, K+1, d >= 2) with h of shape (m,)",
                              f"shape {coef.shape}, h {h.shape}")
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
    profs, params, rows_of = _groups(met, zs)
    pi, ti = zs.query_boxes(bernstein_boxes(coef))
    kc = len(zs.circle_ids)
    tasks, jumps = _Tasks(), []
    circ = ti < kc
    if np.any(circ):
        inner = _inner(zs, profs, params, rows_of)
        _circle_tasks(coef, zs, rows_of, inner, pi[circ], ti[circ], tasks, jumps, opts)
    if np.any(~circ):
        _polygon_tasks(coef, zs, pi[~circ], ti[~circ] - kc, tasks, jumps, opts)
    task = tasks.arrays()
    owner, task_a, task_b = np.arange(len(task["a"])), task["a"], task["b"]
    if pr is Per.DISTANCE and len(task_a):
        owner, task_a, task_b = _cut_at_speed_minima(coef, task, opts)
    f = _Integrand(coef, h, pr, zs, task, profs, params)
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
            if pr is Per.DISTANCE:
                fac = np.hypot(horner_rows(f.dx[jp], ju), horner_rows(f.dy[jp], ju))
            else:
                fac = h[jp]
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
    rep = pieces_exposure(sub, sub_h, zones, metric, per, options=options)
    ends = np.concatenate([[nodes[0]], nodes[0] + np.cumsum(sub_h)])
    cum = np.concatenate([[0.0], np.cumsum(rep.per_piece)])
    return np.interp(tq, ends, cum), rep


def piecewise_exposure(durations: Any, coefficients: Any, zones: Any,
                       metric: Metric | str = "linear", per: Per | str = "distance", *,
                       options: RiskQuadratureOptions | None = None) -> RiskReport:
    """:func:`pieces_exposure` of pieces in ascending powers of local time ``s`` (s), the
    layout of :class:`~riskopt.trajopt.bezier.PiecewisePolynomial` (the smoothing's curve):
    ``coefficients`` (m, K+1, d >= 2), ``durations`` (m,).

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
    return pieces_exposure(c * scale[:, :, None], h, zones, metric, per, options=options)
