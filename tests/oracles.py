"""Independent oracles shared by the tests: scipy quadrature of the densities, brute-force sums.

Written from the definitions (the density integrated along the piece), not from riskopt's closed
forms.  Integrands are written in algebraically stable form ((a² - s²)/(...)) so that the oracle
itself does not lose digits near tangency.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import numpy as np
from scipy.integrate import IntegrationWarning, quad


def line_integral_oracle(kind: str, r: float, h: float, s0: float, s1: float) -> float:
    """∫ density ds over [s0, s1] ∩ chord for a line at distance h from a zone of radius r.

    ``segment`` integrates the segment's height sqrt(r² - s²) - h (its area)."""
    h = abs(h)
    fr, fh = Fraction(r) ** 2, Fraction(h) ** 2
    a2 = float(fr - fh)  # correctly rounded r² - h²
    if a2 <= 0:
        return 0.0
    a = math.sqrt(a2)
    lo, hi = max(s0, -a), min(s1, a)
    if hi <= lo:
        return 0.0

    # integrate over t in [0, 1], s = lo + t (hi - lo), in exact rationals: quad's own nodes
    # lo + x (hi - lo) would be rounded, which matters on very short pieces
    flo, fw = Fraction(lo), Fraction(hi) - Fraction(lo)

    def a2_minus(s):  # r² - h² - s², correctly rounded
        return float(fr - fh - s * s)

    if kind == "segment":
        def g(s):
            return a2_minus(s) / (math.sqrt(float(fr - s * s)) + h)
    elif kind == "linear":
        def g(s):
            return a2_minus(s) / (r + math.sqrt(float(fh + s * s)))
    elif kind == "quadratic":
        def g(s):
            return a2_minus(s) / r
    elif kind == "chord":
        def g(s):
            return 1.0
    else:
        raise ValueError(kind)

    def f(t):
        return g(flo + Fraction(t) * fw)

    width = float(fw)
    # break points where the integrand has a kink; one within 1e-9 of an end only makes quad
    # subdivide a sliver (it mis-integrates a subnormal-width first interval)
    pts = sorted(t for t in {float((Fraction(p) - flo) / fw) for p in (-h, 0.0, h)
                             if lo < p < hi} if 1e-9 < t < 1 - 1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        return width * quad(f, 0.0, 1.0, epsabs=0.0, epsrel=2e-14, limit=1000,
                            points=pts or None)[0]


def density_line_integral(density, pts: np.ndarray, *, n_sub: int = 2000) -> float:
    """Brute-force ∫ density ds along a polyline, by scipy quad on each segment."""
    total = 0.0
    for a, b in zip(pts[:-1], pts[1:]):
        length = float(np.hypot(*(b - a)))
        if length == 0:
            continue
        d = (b - a) / length

        def f(s, a=a, d=d):
            return float(density(a + s * d))

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IntegrationWarning)
            total += quad(f, 0.0, length, epsabs=1e-13, epsrel=1e-11, limit=n_sub)[0]
    return total


def arc_line_integral(density, center, radius, start, sweep, *, boundaries=None) -> float:
    """∫ density ds along an arc, by scipy quad in the angle.

    ``boundaries(points) -> (n, k)`` gives signed distances to the zone boundaries; their sign
    changes on a fine grid, refined by brentq, split the integral where the density jumps or
    kinks, so quad only sees smooth pieces."""
    from scipy.optimize import brentq

    center = np.asarray(center, dtype=float)

    def pt(t):
        ang = start + t
        return center + radius * np.array([math.cos(ang), math.sin(ang)])

    def f(t):
        return float(density(pt(t)))

    lo, hi = sorted((0.0, sweep))
    cuts = [lo, hi]
    if boundaries is not None:
        grid = np.linspace(lo, hi, 20001)
        ang = start + grid
        vals = boundaries(center + radius * np.stack([np.cos(ang), np.sin(ang)], axis=1))
        for j in range(vals.shape[1]):
            sgn = np.sign(vals[:, j])
            for i in np.flatnonzero(sgn[:-1] * sgn[1:] < 0):
                cuts.append(brentq(lambda t, j=j: boundaries(pt(t)[None, :])[0, j], grid[i],
                                   grid[i + 1], xtol=1e-15))
    cuts = sorted(cuts)
    val = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b > a:
                val += quad(f, a, b, epsabs=1e-14, epsrel=1e-12, limit=500)[0]
    return radius * val


def circle_boundaries(centers, radii):
    """Signed distance of points to each circle's boundary: (n, 2) -> (n, k)."""
    centers = np.asarray(centers, dtype=float)
    radii = np.asarray(radii, dtype=float)

    def fn(p):
        p = np.atleast_2d(p)
        return np.hypot(p[:, None, 0] - centers[None, :, 0],
                        p[:, None, 1] - centers[None, :, 1]) - radii[None, :]

    return fn


def dist_to_path(pts, path):
    """Distance from each point (n, 2) to the exact path (arcs and straights), shape (n,)."""
    from riskopt.geometry import Arc

    best = np.full(len(pts), np.inf)
    for pc in path:
        if isinstance(pc, Arc):
            rel = pts - pc.center
            on = pc.contains_angle(np.arctan2(rel[:, 1], rel[:, 0]))
            d = np.where(on, np.abs(np.hypot(*rel.T) - pc.radius),
                         np.minimum(np.hypot(*(pts - pc.start).T), np.hypot(*(pts - pc.end).T)))
        else:
            seg = pc.b - pc.a
            t = np.clip((pts - pc.a) @ seg / max(seg @ seg, 1e-300), 0, 1)
            d = np.hypot(*(pts - pc.a - t[:, None] * seg).T)
        best = np.minimum(best, d)
    return best


def in_ring(ring, x, y) -> np.ndarray:
    """Even-odd ray casting: whether each point ``(x, y)`` is inside the ring (n, 2) (points on
    an edge are a measure-zero matter for the quadratures)."""
    inside = np.zeros(np.shape(x), dtype=bool)
    ring = np.asarray(ring, float)
    for (x1, y1), (x2, y2) in zip(ring, np.roll(ring, -1, axis=0)):
        cross = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= cross & (x < xi)
    return inside
