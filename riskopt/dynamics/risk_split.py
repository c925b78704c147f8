r"""Where the exact risk cuts a curve's pieces (internal to :mod:`~riskopt.dynamics.exact_risk`).

A piece ``i`` is a polynomial ``p(u)``, ``u in [0, 1]``, flown over ``t = T_i + h_i u``.  For a
(piece, zone) pair the sub-intervals on which the zone's density is analytic are cut at:

- a circle's boundary: the roots of ``G(u) = |p_xy(u) - c(t)|² - r(t)²`` with ``c(t) = c0 + v t``
  and ``r(t) = r0 + g t`` -- still a polynomial in ``u`` (degree ``2 max(deg p, 1)``), so a
  moving, growing circle is split exactly like a static one; and the critical points of
  ``|p_xy(u) - c(t)|²`` (the closest approaches, where a cone such as ``linear`` has its kink);
- a polygon's edges: the roots of each edge's line equation whose point lies on the edge;
- the zone's band: the roots of ``z(u) - floor`` and ``z(u) - ceiling`` (pieces with a ``z``
  column);
- the zone's activity windows: ``u = (t_edge - T_i) / h_i`` (exact, no root finding).

On each sub-interval the zone is entered or not, decided at its midpoint (inside the circle or
polygon, strictly between floor and ceiling, and active); only the entered ones are integrated.
Each root carries its uncertainty (:func:`~riskopt.dynamics.polypieces.real_roots01`), which the
error bound multiplies by the density's jump there.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..zones import ZoneSet
from .polypieces import bernstein_range, derivative, horner_rows, multiply, real_roots01

__all__ = ["Tasks", "Densities", "intervals", "candidate_pairs", "circle_tasks",
           "polygon_tasks", "cut_at_speed_minima"]

_EPS = float(np.finfo(float).eps)


class Tasks:
    """Sub-intervals to integrate, one zone each, gathered as arrays: the piece, the zone
    (index in the set), the ends ``a < b`` in ``u``, the profile group (-1 for a polygon) and
    the circle row (-1 for a polygon)."""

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


class Densities:
    """The circles' densities under a metric: ``profs`` (one per group), ``params`` (each
    group's parameter arrays per circle row), ``rows_of`` (each circle row's group).  A
    ``gaussian`` zone whose plume width is unset follows its radius (``sigma = r(t) / 3``), as
    :meth:`~riskopt.zones.CircleZone.density_at` does."""

    def __init__(self, zs: ZoneSet, profs: list, params: list, rows_of: np.ndarray):
        self.zs, self.profs, self.params, self.rows_of = zs, profs, params, rows_of
        self.follow = np.zeros(len(zs.circle_ids), dtype=bool)
        for row in np.flatnonzero(zs.growths != 0):
            self.follow[row] = getattr(zs.zones[int(zs.circle_ids[row])], "sigma", 0) is None

    def __call__(self, rows: np.ndarray, d: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Density of circle ``rows`` (P,) at distances ``d`` with radii ``r`` ((P,) or (P, Q))."""
        out = np.zeros(d.shape)
        col = d.ndim == 2
        for g, prof in enumerate(self.profs):
            m = self.rows_of[rows] == g
            if not np.any(m):
                continue
            rm = rows[m]
            kw = {}
            for k, v in self.params[g].items():
                val = v[rm][:, None] if col else v[rm]
                if k == "sigma":
                    f = self.follow[rm][:, None] if col else self.follow[rm]
                    val = np.where(f, r[m] / 3.0, val)
                kw[k] = val
            w = self.zs.weights[rm][:, None] if col else self.zs.weights[rm]
            out[m] = prof.density(d[m], r[m], w, **kw)
        return out

    def peak(self, rows: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Density at the centre (the profiles are nonincreasing in ``d``), radii ``r`` (P,)."""
        return self(rows, np.zeros(len(rows)), r)


def intervals(pair: np.ndarray, u: np.ndarray, n_pairs: int, lo: Any = 0.0, hi: Any = 1.0
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-intervals (pair, a, b) of each pair's ``[lo, hi]`` cut at the points (pair, u)."""
    p = np.concatenate([np.arange(n_pairs), np.arange(n_pairs), pair])
    x = np.concatenate([np.broadcast_to(lo, n_pairs), np.broadcast_to(hi, n_pairs), u])
    order = np.lexsort((x, p))
    p, x = p[order], x[order]
    keep = (p[1:] == p[:-1]) & (x[1:] > x[:-1])
    return p[:-1][keep], x[:-1][keep], x[1:][keep]


# ----------------------------------------------------------------------------- candidates

def candidate_pairs(coef: np.ndarray, T: np.ndarray, h: np.ndarray, zs: ZoneSet
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (piece, tree index) pairs: boxes that overlap (a moving circle's box swept
    over the piece's time span), bands that overlap the piece's heights, windows that
    overlap its time span.  Tree indices below ``len(zs.circle_ids)`` are circle rows."""
    lo, hi = bernstein_range(coef)
    pad = 1e-9 * (1.0 + np.abs(lo) + np.abs(hi))
    lo, hi = lo - pad, hi + pad
    pi, ti = zs.query_boxes(np.column_stack([lo, hi]))
    kc = len(zs.circle_ids)
    moving = np.flatnonzero(zs.velocities.any(axis=1) | (zs.growths != 0))
    if moving.size:
        still = np.ones(kc + len(zs.polygon_ids), dtype=bool)
        still[moving] = False
        keep = still[ti]
        pi, ti = pi[keep], ti[keep]
        extra_p, extra_t = [], []
        step = max(1, 4_000_000 // max(1, len(h)))
        for k in range(0, len(moving), step):
            rows = moving[k:k + step]
            t0, t1 = T[:, None], (T + h)[:, None]
            c0 = zs.centers[rows][None] + t0[..., None] * zs.velocities[rows][None]
            c1 = zs.centers[rows][None] + t1[..., None] * zs.velocities[rows][None]
            rad = np.maximum(zs.radii[rows][None] + zs.growths[rows][None] * t0,
                             zs.radii[rows][None] + zs.growths[rows][None] * t1)
            clo = np.minimum(c0, c1) - rad[..., None]
            chi = np.maximum(c0, c1) + rad[..., None]
            hit = np.all((clo < hi[:, None, :]) & (chi > lo[:, None, :]), axis=2)
            p_, r_ = np.nonzero(hit)
            extra_p.append(p_)
            extra_t.append(rows[r_])
        pi = np.concatenate([pi, *extra_p])
        ti = np.concatenate([ti, *extra_t])
    zid = zs.tree_ids[ti] if len(ti) else ti
    keep = np.ones(len(pi), dtype=bool)
    if coef.shape[2] >= 3 and zs.has_bands and len(pi):
        zlo, zhi = bernstein_range(coef, slice(2, 3))
        keep &= (zhi[pi, 0] > zs.floors[zid]) & (zlo[pi, 0] < zs.ceilings[zid])
    if not zs.is_static and len(pi):
        for j, z in enumerate(zs.zones):
            if z.active is not None:
                m = zid == j
                if np.any(m):
                    a, b = T[pi[m]], T[pi[m]] + h[pi[m]]
                    keep[m] &= np.any([(b >= t0) & (a < t1) for t0, t1 in z.active], axis=0)
    return pi[keep], ti[keep]


# ----------------------------------------------------------------------------- band, windows

def _band_window_cuts(coef, T, h, zs, pi, zid, opts):
    """Cuts (pair, u) of the pairs (piece ``pi``, zone ``zid``) at their bands and windows, and
    the band roots' (pair, u, uncertainty) for the error bound."""
    cut_p, cut_u, root_p, root_u, root_e = [], [], [], [], []
    if coef.shape[2] >= 3 and zs.has_bands:
        for level in (zs.floors[zid], zs.ceilings[zid]):
            j = np.flatnonzero(np.isfinite(level))
            if j.size:
                zc = coef[pi[j], :, 2].copy()
                zc[:, 0] -= level[j]
                row, u, err = real_roots01(zc, opts.imag_tol, opts.newton_steps)
                for lst, v in ((cut_p, j[row]), (cut_u, u), (root_p, j[row]), (root_u, u),
                               (root_e, err)):
                    lst.append(v)
    if not zs.is_static:
        for j, z in enumerate(zs.zones):
            if z.active is None:
                continue
            m = np.flatnonzero(zid == j)
            for edge in (e for w in z.active for e in w if math.isfinite(e)):
                u = (edge - T[pi[m]]) / h[pi[m]]
                ok = (u > 0) & (u < 1)
                cut_p.append(m[ok])
                cut_u.append(u[ok])
    def cat(v, dt):
        return np.concatenate(v) if v else np.zeros(0, dtype=dt)

    return (cat(cut_p, int), cat(cut_u, float),
            (cat(root_p, int), cat(root_u, float), cat(root_e, float)))


def _band_window_inside(coef, T, h, zs, pi, zid, mid) -> np.ndarray:
    """Whether the points at ``mid`` of the pairs lie in their zone's band and window."""
    ok = np.ones(len(pi), dtype=bool)
    if coef.shape[2] >= 3 and zs.has_bands:
        z = horner_rows(coef[pi, :, 2], mid)
        ok &= (z > zs.floors[zid]) & (z < zs.ceilings[zid])
    if not zs.is_static:
        t = T[pi] + h[pi] * mid
        for j, zone in enumerate(zs.zones):
            if zone.active is not None:
                m = zid == j
                ok[m] &= zone.active_at(t[m])
    return ok


# ----------------------------------------------------------------------------- circles

def _relative(coef, T, h, zs, pi, ci):
    """``x, y`` of the pieces relative to the circles' centres ``c(t)`` and the radius rows
    ``r(t)`` in ``u`` (ascending coefficients)."""
    tp, hp = T[pi], h[pi]
    x = coef[pi, :, 0].copy()
    y = coef[pi, :, 1].copy()
    v = zs.velocities[ci]
    x[:, 0] -= zs.centers[ci, 0] + v[:, 0] * tp
    x[:, 1] -= v[:, 0] * hp
    y[:, 0] -= zs.centers[ci, 1] + v[:, 1] * tp
    y[:, 1] -= v[:, 1] * hp
    rad = np.column_stack([zs.radii[ci] + zs.growths[ci] * tp, zs.growths[ci] * hp])
    return x, y, rad


def circle_tasks(coef, T, h, zs, dens, pi, ci, tasks, jumps, opts) -> None:
    """Sub-intervals inside the circles ``ci`` (rows) of the pieces ``pi``; the boundary and
    band roots with their uncertainty and the density's jump go to ``jumps``."""
    x, y, rad = _relative(coef, T, h, zs, pi, ci)
    dist2 = multiply(x, x) + multiply(y, y)
    g = dist2.copy()
    r2 = multiply(rad, rad)
    g[:, :r2.shape[1]] -= r2
    row, u, err = real_roots01(g, opts.imag_tol, opts.newton_steps)
    r_root = horner_rows(rad[row], u)
    inner = dens(ci[row], r_root * (1 - 1e-12), r_root)
    jumps.append((pi[row], u, err, inner, zs.circle_ids[ci[row]]))
    crow, cu, _ = real_roots01(derivative(dist2), opts.imag_tol, opts.newton_steps)
    zid = zs.circle_ids[ci]
    bp, bu, (rp, ru, re) = _band_window_cuts(coef, T, h, zs, pi, zid, opts)
    if len(rp):
        r_b = horner_rows(rad[rp], ru)
        jumps.append((pi[rp], ru, re, dens.peak(ci[rp], r_b), zid[rp]))
    pair, a, b = intervals(np.concatenate([row, crow, bp]), np.concatenate([u, cu, bu]),
                           len(pi))
    mid = 0.5 * (a + b)
    inside = horner_rows(g[pair], mid) < 0
    inside &= _band_window_inside(coef, T, h, zs, pi[pair], zid[pair], mid)
    pair, a, b = pair[inside], a[inside], b[inside]
    tasks.add(pi[pair], zid[pair], a, b, dens.rows_of[ci[pair]], ci[pair])


# ----------------------------------------------------------------------------- polygons

def polygon_tasks(coef, T, h, zs, pi, qi, tasks, jumps, opts) -> None:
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
    zid = zs.polygon_ids[qi]
    jumps.append((pi[pair[row]], u, err, weight[qi[pair[row]]], zid[pair[row]]))
    bp, bu, (rp, ru, re) = _band_window_cuts(coef, T, h, zs, pi, zid, opts)
    if len(rp):
        jumps.append((pi[rp], ru, re, weight[qi[rp]], zid[rp]))
    ip, a, b = intervals(np.concatenate([pair[row], bp]), np.concatenate([u, bu]), len(pi))
    mid = 0.5 * (a + b)
    pts = np.column_stack([horner_rows(coef[pi[ip], :, 0], mid),
                           horner_rows(coef[pi[ip], :, 1], mid)])
    inside = np.zeros(len(ip), dtype=bool)
    for q in np.unique(qi):
        m = qi[ip] == q
        inside[m] = polys[q].contains(pts[m])
    inside &= _band_window_inside(coef, T, h, zs, pi[ip], zid[ip], mid)
    ip, a, b = ip[inside], a[inside], b[inside]
    tasks.add(pi[ip], zid[ip], a, b, -1, -1)


# ----------------------------------------------------------------------------- speed

def speed_columns(coef: np.ndarray) -> slice:
    """The columns whose derivative is the speed: ``x, y`` and ``z`` when present."""
    return slice(0, min(3, coef.shape[2]))


def _speed_cuts(coef: np.ndarray, pieces: np.ndarray, opts) -> tuple[np.ndarray, np.ndarray]:
    """Critical points (piece, u) of the squared speed of ``pieces``."""
    if coef.shape[1] < 3 or len(pieces) == 0:
        z = np.zeros(0)
        return z.astype(int), z
    d = derivative(coef[pieces][:, :, speed_columns(coef)].transpose(0, 2, 1))   # (P, c, K)
    s2 = sum(multiply(d[:, i], d[:, i]) for i in range(d.shape[1]))
    row, u, _ = real_roots01(derivative(s2), opts.imag_tol, opts.newton_steps)
    return pieces[row], u


def cut_at_speed_minima(coef: np.ndarray, task: dict, opts
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tasks' intervals (owner task, a, b) split at the critical points of the speed in
    their pieces (where ``|p'|`` may have a kink)."""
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
    return intervals(rep[ok], cu[ok], n, task["a"], task["b"])
