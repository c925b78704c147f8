"""Shadows of the zones on the rectilinear line families, and the candidate zones of bundles
of crossings.

A zone's *shadow* is the open interval of line parameters whose line meets the zone inside the
terrain (tangent lines, or lines through the points where the circle meets a side); outside the
union of the shadows the exposure is exactly 0 (the zero-risk gaps, :func:`_zero_point`).
:class:`_XBins` buckets the zones by the x of their centre to find, for a bundle of general
crossings, every zone that may meet one of its lines without a per-line tree query.
"""

from __future__ import annotations

import math

import numpy as np

from ...geometry import Rectangle
from .kernels import _Terms

# ----------------------------------------------------------------------------- shadows


def _zero_point(a: np.ndarray, b: np.ndarray, lo: float, hi: float, mid: float) -> float | None:
    """The point of ``[lo, hi]`` outside every open interval ``(a_i, b_i)`` closest to ``mid``
    (the lower one on a tie), or None."""
    keep = (b > a) & (b > lo) & (a < hi)
    a, b = a[keep], b[keep]
    if a.size == 0:
        return min(max(mid, lo), hi)
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    reach = np.maximum.accumulate(b)
    starts = np.concatenate([[lo], reach])
    ends = np.concatenate([a, [hi]])
    starts = np.maximum(starts, lo)
    ends = np.minimum(ends, hi)
    ok = ends >= starts
    if not np.any(ok):
        return None
    s, e = starts[ok], ends[ok]
    pts = np.clip(mid, s, e)
    dist = np.abs(pts - mid)
    best = np.flatnonzero(dist == dist.min())
    return float(pts[best].min())


def _pad(lo: np.ndarray, hi: np.ndarray, t: _Terms, terrain: Rectangle):
    """Widen computed shadows by a rounding margin, so that a point outside them is outside the
    zone for the floating-point closed forms too (a tangent line gives exactly 0)."""
    scale = (np.abs(t.px) + np.abs(t.py) + t.r + abs(terrain.x_min) + abs(terrain.x_max)
             + abs(terrain.y_min) + abs(terrain.y_max))
    pad = 1e-13 * scale
    keep = hi > lo
    return np.where(keep, lo - pad, lo), np.where(keep, hi + pad, hi)


def _parallel_shadows(t: _Terms, x0: float, x1: float, ux: float, uy: float):
    """Exact shadows in ``c`` of lines ``(x0, c) + s (ux, uy)`` over the slab ``x0 < x < x1``."""
    m = uy / ux
    px, py, r = t.px, t.py, t.r
    nx, ny = -uy, ux  # left normal

    def level(x, y):
        return y - m * (x - x0)

    hi = np.full(len(r), -np.inf)
    lo = np.full(len(r), np.inf)
    for sgn in (1.0, -1.0):
        tx = px + sgn * r * nx
        ty = py + sgn * r * ny
        inside = (tx >= x0) & (tx <= x1)
        val = level(tx, ty)
        if sgn > 0:
            hi = np.where(inside, np.maximum(hi, val), hi)
        else:
            lo = np.where(inside, np.minimum(lo, val), lo)
    for xs in (x0, x1):
        dx = xs - px
        exists = np.abs(dx) < r
        b = np.sqrt(np.clip((r - dx) * (r + dx), 0.0, None))
        hi = np.where(exists, np.maximum(hi, level(xs, py + b)), hi)
        lo = np.where(exists, np.minimum(lo, level(xs, py - b)), lo)
    return lo, hi


def _ray_shadows(t: _Terms, sx: float, sy: float, x1: float):
    """Exact shadows in the exit height ``y`` of segments from ``S`` to ``(x1, y)``."""
    wp = x1 - sx
    px, py, r = t.px, t.py, t.r
    relx, rely = px - sx, py - sy
    dist = np.hypot(relx, rely)
    phi = np.arctan2(rely, relx)
    th_hi = np.full(len(r), -np.inf)
    th_lo = np.full(len(r), np.inf)
    outside = dist > r
    beta = np.arccos(np.clip(r / np.where(outside, dist, 1.0), -1.0, 1.0))
    for sgn in (1.0, -1.0):
        ang = phi + math.pi - sgn * beta
        tx = px + r * np.cos(ang)
        ty = py + r * np.sin(ang)
        inside = outside & (tx >= sx) & (tx <= x1)
        th = np.arctan2(ty - sy, tx - sx)
        if sgn > 0:
            th_hi = np.where(inside, np.maximum(th_hi, th), th_hi)
        else:
            th_lo = np.where(inside, np.minimum(th_lo, th), th_lo)
    for xs in (sx, x1):
        dx = xs - px
        exists = np.abs(dx) < r
        b = np.sqrt(np.clip((r - dx) * (r + dx), 0.0, None))
        for sgn in (1.0, -1.0):
            cy = py + sgn * b
            not_s = ~((xs == sx) & (cy == sy))
            th = np.arctan2(cy - sy, xs - sx)
            ok = exists & not_s
            if sgn > 0:
                th_hi = np.where(ok, np.maximum(th_hi, th), th_hi)
            else:
                th_lo = np.where(ok, np.minimum(th_lo, th), th_lo)
    half = 0.5 * math.pi

    def to_y(th, default):
        with np.errstate(invalid="ignore"):
            y = sy + wp * np.tan(th)
        y = np.where(th >= half, np.inf, np.where(th <= -half, -np.inf, y))
        return np.where(np.isfinite(th), y, default)

    lo = to_y(th_lo, np.inf)
    hi = to_y(th_hi, -np.inf)
    contains = dist <= r
    lo = np.where(contains, -np.inf, lo)
    hi = np.where(contains, np.inf, hi)
    return lo, hi



class _XBins:
    """Zones bucketed by the x of their centre, sorted by y in each bucket: candidate zones of
    a bundle of lines spanning x0 .. x1 without a per-line tree query."""

    def __init__(self, t: _Terms, x0: float, x1: float):
        k = len(t)
        self.x0, self.x1 = x0, x1
        nb = int(np.clip(k // 16, 1, 256))
        self.edges = np.linspace(x0, x1, nb + 1)
        b = np.clip(np.searchsorted(self.edges, t.px, side="right") - 1, 0, nb - 1)
        order = np.lexsort((t.py, b))
        self.order = order
        self.py = t.py[order]
        self.start = np.searchsorted(b[order], np.arange(nb + 1))
        self.rmax = np.zeros(nb)
        np.maximum.at(self.rmax, b, t.r)
        self.lo_x = self.edges[:-1].copy()   # centres outside [x0, x1] join the end buckets
        self.hi_x = self.edges[1:].copy()
        np.minimum.at(self.lo_x, b, t.px)
        np.maximum.at(self.hi_x, b, t.px)

    def query(self, a_lo, a_hi, b_lo, b_hi):
        """Pairs (bundle, zone) for the bundles of lines from (x0, [a_lo, a_hi]) to
        (x1, [b_lo, b_hi]): every zone whose disk may meet a line of the bundle."""
        w = self.x1 - self.x0
        out_q, out_z = [], []
        for j in range(len(self.rmax)):
            s, e = self.start[j], self.start[j + 1]
            if e <= s:
                continue
            rm = self.rmax[j]
            xa = np.clip(self.lo_x[j] - rm, self.x0, self.x1)
            xb = np.clip(self.hi_x[j] + rm, self.x0, self.x1)
            ta, tb = (xa - self.x0) / w, (xb - self.x0) / w
            lo = np.minimum(a_lo + ta * (b_lo - a_lo), a_lo + tb * (b_lo - a_lo))
            hi = np.maximum(a_hi + ta * (b_hi - a_hi), a_hi + tb * (b_hi - a_hi))
            # a point P of a line within r of the centre p has |P_y - p_y| < r and P_x within
            # r of p_x, so p_y lies within r of the bundle's y-range over [xa, xb]
            reach = rm * (1 + 1e-12)
            i0 = s + np.searchsorted(self.py[s:e], lo - reach, side="left")
            i1 = s + np.searchsorted(self.py[s:e], hi + reach, side="right")
            cnt = i1 - i0
            qi = np.repeat(np.arange(len(a_lo)), cnt)
            off = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
            out_q.append(qi)
            out_z.append(self.order[np.repeat(i0, cnt) + off])
        if not out_q:
            z = np.zeros(0, dtype=int)
            return z, z
        return np.concatenate(out_q), np.concatenate(out_z)
