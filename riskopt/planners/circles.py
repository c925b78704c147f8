"""Circle primitives of the curvilinear planners (internal module): the common tangents of pairs of
circles (:func:`pair_tangents`), whether an arc stays in the terrain (:func:`arc_inside`), the
linear-metric exposure of arcs to weighted circles (:func:`arc_exposures`, Gauss-Legendre on the
exact in/out angles), and which angular gaps of a circle an interval cover blocks
(:func:`_blocked_gaps`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import profiles
from ..geometry import Rectangle

__all__ = ["TWO_PI", "arc_inside", "arc_exposures", "pair_tangents"]

TWO_PI = 2.0 * math.pi


def arc_inside(center: np.ndarray, radius: float, start: float, sweep: float,
               terrain: Rectangle | None, tol: float) -> bool:
    """Whether the arc lies in the terrain (grown by ``tol``); True without a terrain."""
    if terrain is None:
        return True
    a0, a1 = (start, start + sweep) if sweep >= 0 else (start + sweep, start)
    xs = [math.cos(a0), math.cos(a1)]
    ys = [math.sin(a0), math.sin(a1)]
    k0 = math.ceil(a0 / (math.pi / 2))
    k1 = math.floor(a1 / (math.pi / 2))
    for kk in range(k0, min(k1, k0 + 4) + 1):
        ang = kk * math.pi / 2
        xs.append(math.cos(ang))
        ys.append(math.sin(ang))
    cx, cy = float(center[0]), float(center[1])
    return (cx + radius * min(xs) >= terrain.x_min - tol and cx + radius * max(xs) <= terrain.x_max
            + tol and cy + radius * min(ys) >= terrain.y_min - tol
            and cy + radius * max(ys) <= terrain.y_max + tol)


def pair_tangents(c1: np.ndarray, r1: np.ndarray, c2: np.ndarray, r2: np.ndarray, tol: float = 0.0):
    """Common tangents of circle pairs, vectorized.

    Parameters
    ----------
    c1, c2 : ndarray, shape (m, 2)
    r1, r2 : ndarray, shape (m,)
    tol : float
        A tangent type exists when the centre distance exceeds its threshold by ``tol``.

    Returns
    -------
    p1, p2 : ndarray, shape (m, 4, 2)
        Tangent points on circle 1 and circle 2; types 0, 1 are outer (same formulas and order as
        :func:`riskopt.geometry.common_tangents`), 2, 3 inner.
    ok : ndarray of bool, shape (m, 4)
    """
    dv = c2 - c1
    d = np.hypot(dv[:, 0], dv[:, 1])
    base = np.arctan2(dv[:, 1], dv[:, 0])
    safe = np.where(d > 0, d, 1.0)
    p1 = np.empty((len(d), 4, 2))
    p2 = np.empty((len(d), 4, 2))
    ok = np.zeros((len(d), 4), dtype=bool)
    ao = np.arccos(np.clip((r1 - r2) / safe, -1.0, 1.0))
    ai = np.arccos(np.clip((r1 + r2) / safe, -1.0, 1.0))
    for t, (alpha, sgn2, cond) in enumerate(((ao, 1.0, d > np.abs(r1 - r2) + tol),
                                             (ai, -1.0, d > r1 + r2 + tol))):
        for s, sgn in enumerate((-1.0, 1.0)):
            ang = base + sgn * alpha
            n = np.stack([np.cos(ang), np.sin(ang)], axis=1)
            j = 2 * t + s
            p1[:, j] = c1 + r1[:, None] * n
            p2[:, j] = c2 + sgn2 * r2[:, None] * n
            ok[:, j] = cond
    return p1, p2, ok


_GLX, _GLW = np.polynomial.legendre.leggauss(16)


def arc_exposures(center: np.ndarray, radius: float, start: np.ndarray, sweep: np.ndarray,
                  zc: np.ndarray, zr: np.ndarray, zw: np.ndarray, groups: Any = None
                  ) -> np.ndarray:
    """Exposure of arcs of one circle to a few zones, each zone with its own profile.

    Parameters
    ----------
    center, radius, start, sweep, zc, zr, zw
        As :func:`_linear_arc_exposures`.
    groups : iterable of (RiskProfile, ndarray, dict), optional
        The zones' profiles as :meth:`ZoneSet.profile_groups <riskopt.zones.ZoneSet.profile_groups>`
        gives them for these zones (None: linear for all).  Linear zones go through the
        vectorized :func:`_linear_arc_exposures`; the others through their profile's
        :meth:`~riskopt.profiles.RiskProfile.arc_integral` per (arc, zone) pair (exact parts
        inside the disk, relative error below 1e-12).

    Returns
    -------
    ndarray, shape (g,)
    """
    if groups is None:
        return _linear_arc_exposures(center, radius, start, sweep, zc, zr, zw)
    start = np.asarray(start, dtype=float).reshape(-1)
    sweep = np.asarray(sweep, dtype=float).reshape(-1)
    out = np.zeros(len(start))
    for prof, where, params in groups:
        if prof is profiles.LINEAR:
            out += _linear_arc_exposures(center, radius, start, sweep, zc[where], zr[where],
                                         zw[where])
            continue
        for k, j in enumerate(where.tolist()):
            dv = zc[j] - center
            big_d, beta = math.hypot(*dv), math.atan2(dv[1], dv[0])
            if big_d >= radius + zr[j] or big_d + zr[j] <= radius:
                continue                             # the circle misses the open disk
            kw = {name: float(v[k]) for name, v in params.items()}
            for g, (a0, sw) in enumerate(zip(start.tolist(), sweep.tolist())):
                out[g] += prof.arc_integral(float(zr[j]), big_d, radius, a0 - beta,
                                            a0 - beta + sw, float(zw[j]), **kw)
    return out


def _linear_arc_exposures(center: np.ndarray, radius: float, start: np.ndarray,
                          sweep: np.ndarray, zc: np.ndarray, zr: np.ndarray, zw: np.ndarray
                          ) -> np.ndarray:
    """Linear-profile exposure of arcs of one circle to a few zones, vectorized.

    Parameters
    ----------
    center : ndarray, shape (2,); radius : float
        The arcs' circle.
    start, sweep : ndarray, shape (g,)
        Start angles and (positive) sweeps, radians.
    zc, zr, zw : ndarray, shapes (z, 2), (z,), (z,)
        Zone centres, radii and weights.

    Returns
    -------
    ndarray, shape (g,), m²
        ``sum_zones w ∫ (r - d)_+ ds`` along each arc, by composite 16-point Gauss-Legendre on
        the exact in/out angles (split where the arc passes nearest the zone's centre; the
        integrand is analytic on each piece), relative error about 1e-12.  Used for graph edge
        costs; results are reported with :func:`riskopt.exposure.path_exposure`.
    """
    start = np.asarray(start, dtype=float).reshape(-1)
    sweep = np.asarray(sweep, dtype=float).reshape(-1)
    g, z = len(start), len(zr)
    out = np.zeros(g)
    if g == 0 or z == 0:
        return out
    dv = zc - center
    big_d = np.hypot(dv[:, 0], dv[:, 1])
    beta = np.arctan2(dv[:, 1], dv[:, 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        kap = (big_d ** 2 + radius ** 2 - zr ** 2) / (2 * big_d * radius)
    kap = np.where(big_d > 0, kap, np.where(zr > radius, -2.0, 2.0))
    half = np.arccos(np.clip(kap, -1.0, 1.0))
    gi, zi = np.nonzero(np.broadcast_to(kap < 1.0, (g, z)))
    if gi.size == 0:
        return out
    rel = np.mod(beta[zi] - start[gi], TWO_PI)
    lo_l, hi_l, pair_l, mid_l = [], [], [], []
    for shift in (-TWO_PI, 0.0, TWO_PI):
        c = rel + shift
        lo = np.maximum(0.0, c - half[zi])
        hi = np.minimum(sweep[gi], c + half[zi])
        ok = hi > lo
        for a_, b_ in ((lo, np.minimum(hi, np.maximum(c, lo))), (np.maximum(lo, np.minimum(c, hi)), hi)):
            m = ok & (b_ > a_)
            lo_l.append(a_[m])
            hi_l.append(b_[m])
            pair_l.append(np.flatnonzero(m))
            mid_l.append(c[m])
    lo = np.concatenate(lo_l)
    hi = np.concatenate(hi_l)
    pair = np.concatenate(pair_l)
    cen = np.concatenate(mid_l)
    if lo.size == 0:
        return out
    # pieces touching the nearest point (a near-kink of d when the arc passes close to the zone's
    # centre) are graded geometrically towards it; the others are split uniformly
    nsub = 8
    toward_lo = np.abs(lo - cen) <= np.abs(hi - cen)
    span = hi - lo
    graded = np.concatenate([[0.0], np.geomspace(1e-7, 1.0, nsub)])
    uniform = np.linspace(0.0, 1.0, nsub + 1)
    near = (np.abs(lo - cen) < 1e-14 * (1 + np.abs(cen))) | (np.abs(hi - cen) < 1e-14 * (1 + np.abs(cen)))
    frac = np.where(near[:, None], graded[None, :], uniform[None, :])
    edges = np.where(toward_lo[:, None], lo[:, None] + span[:, None] * frac,
                     hi[:, None] - span[:, None] * frac)
    edges = np.sort(edges, axis=1)
    a_, b_ = edges[:, :-1], edges[:, 1:]
    x = 0.5 * (a_ + b_)[..., None] + 0.5 * (b_ - a_)[..., None] * _GLX
    zz = zi[pair]
    dd, rr = big_d[zz][:, None, None], zr[zz][:, None, None]
    psi = x - cen[:, None, None]
    d2 = (dd - radius) ** 2 + 4 * dd * radius * np.sin(0.5 * psi) ** 2
    f = np.where(d2 < rr * rr, (rr * rr - d2) / (rr + np.sqrt(d2)), 0.0)
    val = (0.5 * (b_ - a_)[..., None] * f * _GLW).sum(axis=(1, 2)) * radius * zw[zz]
    np.add.at(out, gi[pair], val)
    return out




def _blocked_gaps(ang: np.ndarray, beta: np.ndarray, half: np.ndarray, tol: float) -> np.ndarray:
    """Which gaps between sorted angles ``ang`` (gap g from ang[g] to ang[g+1], the last one
    wrapping) overlap one of the intervals ``beta ± half`` by more than ``tol``."""
    n = len(ang)
    out = np.zeros(n, dtype=bool)
    if n == 0 or len(beta) == 0:
        return out
    full = half >= math.pi - tol
    if np.any(full):
        out[:] = True
        return out
    lo = np.mod(beta - half + tol - ang[0], TWO_PI) + ang[0]
    width = 2 * half - 2 * tol
    ok = width > 0
    lo, width = lo[ok], width[ok]
    hi = lo + width
    # gap containing a point x (ang[0] <= x < ang[0] + 2 pi): searchsorted - 1
    g0 = np.searchsorted(ang, lo, side="right") - 1
    hi_w = np.where(hi >= ang[0] + TWO_PI, hi - TWO_PI, hi)
    g1 = np.searchsorted(ang, hi_w, side="right") - 1
    wraps = hi >= ang[0] + TWO_PI
    diff = np.zeros(n + 1, dtype=int)
    for a, b, w in zip(g0.tolist(), g1.tolist(), wraps.tolist()):
        if not w and b >= a:
            diff[a] += 1
            diff[b + 1] -= 1
        elif w and b < a:
            diff[a] += 1
            diff[n] -= 1
            diff[0] += 1
            diff[b + 1] -= 1
        else:  # covers (almost) the whole circle
            diff[0] += 1
            diff[n] -= 1
    out = np.cumsum(diff[:-1]) > 0
    return out
