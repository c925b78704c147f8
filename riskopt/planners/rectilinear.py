r"""Rectilinear strategies (Section IV of the paper): Algorithm 1, Corollary 3 and Theorem 4 as
exact, certified programs.

The terrain is a :class:`~riskopt.geometry.Rectangle` traversed from the side ``x = x_min`` to
the side ``x = x_max``.  A rectilinear crossing is the straight segment from an entry point
``A`` to an exit point ``B``; it lies inside the (convex) rectangle, and its exposure is the sum
over the zones of the closed forms of :mod:`riskopt.exposure` (zones cut by the sides, or
containing a start point, give *partial* crossings: only the part of the line inside the terrain
counts).

=====================  ==========================================  =============================
function               the family of lines                         parameter
=====================  ==========================================  =============================
:func:`best_offset`    ``y = c``, parallel to the long sides        ``c`` in ``[y_min, y_max]``
                       (Algorithm 1 / Theorem 2)
:func:`best_ray`       from a fixed start ``S`` to ``(x_max, y)``   exit height ``y``
                       (Theorem 4, the rotating line)
:func:`best_crossing`  from ``(x_min, y_in)`` to ``(x_max, y_out)``  ``(y_in, y_out)``
                       (Corollary 3, and the overall optimum)
=====================  ==========================================  =============================

Each returns a :class:`RectilinearResult` with the answer, its exact exposure, a *proven* lower
bound on the optimum of the problem solved, the gap between them, and a status.

Algorithm
---------
All three are branch and bound over the line parameters with rigorous bounds; the one-dimensional
ones are organised as the paper's event scan.

*Events.*  For each zone the set of parameters whose line meets it is an open interval, its
*shadow* (a line meets the zone when it crosses the open disk inside the terrain; a zone cut by a
side of the terrain has a smaller shadow than its disk).  The shadow ends are computed exactly
(tangent lines, or lines through the points where the circle meets a side).  Outside the union of
the shadows the exposure is exactly 0: when such a *zero-risk gap* exists the answer is the point
of the gaps closest to the middle, with lower bound 0, and no search is needed.

*Bounds on a cell* ``[l, u]`` of parameters (a box in 2-D), summed over the zones whose shadow
meets it:

- per zone, the exposure is non-increasing in the distance ``h`` from the centre to the line and
  non-decreasing in the traversed piece, so it is at least the closed form at the largest ``h``
  over the cell and on the part of the piece common to all lines of the cell (first order);
- an interval enclosure ``[g_lo, g_hi]`` of the derivative of each term over the cell (from the
  partial derivatives of the closed forms in ``h`` and in the piece's ends, which are monotone, and
  interval arithmetic on the line geometry) gives, for the sum of the terms that are Lipschitz on
  the cell, ``F(c) >= max(F(l) + G_lo (c - l), F(u) + G_hi (c - u))`` (the mean-value form about
  the centre in 2-D); cancellation between the terms makes this second order near a minimum;
- terms known to be concave on the cell contribute their secant (chords on parallel lines: the
  length of parallel sections of a convex set is concave, Brunn-Minkowski), and need no
  derivative enclosure; chords of the rotating line are concave up to a second-order deficit,
  subtracted (see ``_Ray.enclose``).

Cells whose bound is above the best exposure found (less the tolerance) are discarded; the others
are split (in 1-D at a kink or singularity of one of their terms when one lies near the middle,
else into 2 to 8 equal parts, more when few pairs are alive so that fewer rounds are needed; in
2-D into four).  The answer is certified when every cell is discarded: then
``lower_bound = min`` of the discarded cells' bounds and ``gap = exposure - lower_bound <= tol *
max(1, exposure)``.  Bounds are exact real-number bounds evaluated in floating point; they are
lowered by ``1e-12`` of the cell's exposure to cover rounding (the closed forms are accurate to
about 1e-13).

Shapes of the profile (DESIGN.md §4), and how they are used
-----------------------------------------------------------
- ``segment``: the derivative of a term in ``h`` is minus the traversed chord length, which is
  monotone, so every term is convex in the offset on each side of its centre, *partial crossings
  included*; the profile is convex between consecutive centres.  For horizontal lines the
  derivative enclosure is exactly the pair of one-sided derivatives at the cell's ends, so the
  bound is the pair of tangent lines of a convex function; centres (kinks) are split points.
- ``chord``: on parallel lines each term is concave on its shadow, so the profile is concave
  between consecutive shadow ends (tangent events) and its minima lie at events or at the terrain
  bounds; cells are split at events and a cell with no event inside is bounded exactly by the
  smaller of its end values.
- ``linear`` (and ``quadratic``): no global shape (``linear`` terms change from concave to convex
  at ``h = 0.55243 r``); the derivative enclosures give the rigorous branch and bound.
- For the rotating line (:func:`best_ray`), ``chord`` terms of zones lying in ``s_x <= x <=
  x_max`` are ``2 sqrt(Q(t)) / sqrt(1 + t²)`` in the slope ``t`` of the line, ``Q`` a concave
  quadratic: on a cell with chords at both ends (and ``|t| <= 1/sqrt(2)``) such a term is at
  least its secant less ``max(0, Δsqrt(Q) Δ(1 + t²)^(-1/2)) / 2`` (weight 1), a second-order
  deficit (``_Ray.enclose`` has the proof).  Otherwise, and for general crossings, no shape is
  assumed: the derivative enclosures do all the work.

Complexity
----------
The paper's ``O(k)`` counts events but neither sorting them nor the work between them.  Here:
shadows ``O(k)``, sorting them (zero-risk gaps, initial cells by ``np.searchsorted``)
``O(k log k)``, then ``O(p)`` for the ``p`` (cell, zone) pairs the search visits, each zone
being paired only with the cells its shadow meets.  ``p`` is at most the number of cells times
the number of zones covering a point (``k`` times the mean shadow width over the terrain height)
and, because of the second-order bounds, the number of cells grows only like
``log(1 / tol)`` plus the number of near-optimal local minima.  In 2-D (:func:`best_crossing`)
the bounds are second order too, but the number of boxes near a minimum grows with their
curvature; the search is budgeted (``max_evaluations``) and reports ``GAP_LIMIT`` with its best
answer if the budget runs out.

Ties
----
Two exposures within ``1e-12 * max(1, exposure)`` of each other (rounding) are equal.  Among
equal optima the answer is the one closest to the middle of the terrain: the offset or exit
height closest to ``y_mid = (y_min + y_max) / 2``; for :func:`best_crossing` the
``(y_in, y_out)`` closest (in the Euclidean sense) to ``(y_mid, y_mid)`` (for the
``n_directions`` scheme: in each direction, the line whose middle is closest to ``y_mid``);
remaining ties go to the lower value.  Zero-risk gaps of the one-dimensional problems are handled
exactly (up to a rounding margin of ``1e-13`` of the coordinates, so that the chosen line is
outside every zone in floating point too).  Otherwise the search keeps refining every cell that
could hold an equal exposure closer to the middle, down to a resolution of ``1e-9`` of the
terrain's height (``1e-7`` in 2-D), so mirror-image optima are resolved by the rule.

Polygon zones are not supported here (``segment`` is Lemma 1's circular-segment area); a zone set
with polygons raises :class:`~riskopt.errors.MetricError`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import as_float, as_point
from ..errors import MetricError, RiskoptTypeError, ValidationError
from ..exposure import Metric, chord_length, linear_integral, quadratic_integral, segment_area
from ..geometry import Path, Rectangle, Straight
from ..results import Status
from ..zones import ZoneSet, as_zoneset

__all__ = [
    "RectilinearStatus",
    "RectilinearResult",
    "best_offset",
    "best_ray",
    "best_crossing",
]

log = logging.getLogger(__name__)
log.addHandler(logging.NullHandler())

_SEG, _LIN, _CHO, _QUA = -1, 0, 1, 2
_CLOSED = {_SEG: segment_area, _LIN: linear_integral, _CHO: chord_length, _QUA: quadratic_integral}
_METRIC_CODES = {Metric.SEGMENT: _SEG, Metric.LINEAR: _LIN, Metric.CHORD: _CHO,
                 Metric.QUADRATIC: _QUA}
_TIE = 1e-12           # relative tie tolerance between exposures
_ROUND = 1e-12         # relative allowance for rounding in the bounds
_MAX_ROUNDS = 400
_MAX_PAIRS = 40_000_000  # (cell, zone) pairs per round: a memory guard (stops with GAP_LIMIT)


class RectilinearStatus(Status):
    """Outcome of a rectilinear search (accepts the string names).

    ``OPTIMAL``: ``gap <= tol * max(1, exposure)``.  ``GAP_LIMIT``: the evaluation budget ran out
    first; the result is the best line found and ``lower_bound`` is still proven.  Both carry a
    line (``has_solution``); only ``OPTIMAL`` is optimal.

    Examples
    --------
    >>> [(s.name, s.has_solution, s.is_optimal) for s in RectilinearStatus]
    [('optimal', True, True), ('gap-limit', True, False)]
    """

    OPTIMAL = "optimal"
    GAP_LIMIT = "gap-limit"


# ----------------------------------------------------------------------------- metric kernels


def _by_code(code: Any, fn: Callable[..., np.ndarray], n: int, *arrays: np.ndarray) -> np.ndarray:
    """Apply ``fn(code, *arrays)`` per distinct code (``code`` an int or an int array)."""
    if isinstance(code, (int, np.integer)):
        return fn(int(code), *arrays)
    out = np.zeros(n)
    for c in np.unique(code):
        m = code == c
        out[m] = fn(int(c), *(a[m] for a in arrays))
    return out


def _value_kernel(c: int, r, h, s0, s1) -> np.ndarray:
    return np.asarray(_CLOSED[c](r, h, s0, s1), dtype=float).reshape(np.shape(r))


def _phi_kernel(c: int, r, h, s) -> np.ndarray:
    """The integrand at ``s`` (the derivative of a term in the end ``s1`` of its piece)."""
    if c == _CHO:
        return ((h * h + s * s) < r * r).astype(float)
    if c == _SEG:
        v = np.sqrt(np.clip((r - s) * (r + s), 0.0, None)) - h
    elif c == _LIN:
        v = r - np.hypot(h, s)
    else:
        v = ((r - h) * (r + h) - s * s) / r
    return np.maximum(v, 0.0)


def _chord_piece(r, h, s0, s1):
    a = np.sqrt(np.clip((r - h) * (r + h), 0.0, None))
    lo = np.maximum(s0, -a)
    hi = np.minimum(s1, a)
    return np.maximum(hi - lo, 0.0), lo, hi, a


def _hj(h, lo, hi):
    """``h * ∫_lo^hi ds / sqrt(h² + s²)`` (0 where h == 0 or the piece is empty)."""
    pos = (h > 0) & (hi > lo)
    hs = np.where(pos, h, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        v = hs * (np.arcsinh(hi / hs) - np.arcsinh(lo / hs))
    return np.where(pos, v, 0.0)


def _dh_kernel(c: int, r, hl, hu, s0l, s0u, s1l, s1u):
    """Enclosure (lo, hi) of the derivative of a term in ``h`` over the given ranges (hi <= 0)."""
    n_out, lo_out, hi_out, a_l = _chord_piece(r, hl, s0l, s1u)
    n_in, lo_in, hi_in, a_u = _chord_piece(r, hu, s0u, s1l)
    if c == _SEG:
        return -n_out, -n_in
    if c == _QUA:
        return -2.0 * hu * n_out / r, -2.0 * hl * n_in / r
    if c == _LIN:
        return -_hj(hu, lo_out, hi_out), -_hj(hl, lo_in, hi_in)
    # chord: d|I|/dh = -(h/a) * (number of chord ends inside the piece)
    ends = (((a_l > s0l) & (a_u < s1u)).astype(float)
            + ((-a_u > s0l) & (-a_l < s1u)).astype(float))
    ends = np.where(n_out > 0, ends, 0.0)
    # ends inside the piece for every line of the cell (the chord must exist for all of them)
    sure = (((a_u > s0u) & (a_l < s1l)).astype(float)
            + ((-a_l > s0u) & (-a_u < s1l)).astype(float))
    sure = np.where(a_u > 0, sure, 0.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lo = np.where(ends > 0, -ends * hu / a_u, 0.0)
        hi = np.where(sure > 0, -sure * hl / np.where(a_l > 0, a_l, 1.0), 0.0)
    lo = np.where(np.isnan(lo) | (lo < -1e100), -np.inf, lo)   # not usefully Lipschitz
    return lo, np.minimum(hi, 0.0)


def _imul(al, ah, bl, bh):
    """Interval product.  A nan (0 * inf) propagates, and the callers widen it to infinity."""
    with np.errstate(invalid="ignore", over="ignore"):
        p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return lo, hi


def _abs_range(lo, hi):
    amin = np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))
    amax = np.maximum(np.abs(lo), np.abs(hi))
    return amin, amax


class _Terms:
    """Circle zones relevant to a terrain, as arrays, with the metric's code per zone."""

    def __init__(self, zs: ZoneSet, metric: Metric):
        ids = np.arange(len(zs.radii))
        self.ids = ids
        self.px = zs.centers[ids, 0].copy()
        self.py = zs.centers[ids, 1].copy()
        self.r = zs.radii[ids].copy()
        self.w = zs.weights[ids].copy()
        if metric is Metric.PROFILE:
            codes = zs.profile_codes[ids].astype(int)
            self.code: Any = int(codes[0]) if len(codes) and np.all(codes == codes[0]) else codes
        else:
            self.code = _METRIC_CODES[metric]

    def __len__(self) -> int:
        return len(self.r)

    def subset(self, keep: np.ndarray) -> _Terms:
        """The terms where ``keep`` is True."""
        out = _Terms.__new__(_Terms)
        out.ids = self.ids[keep]
        for name in ("px", "py", "r", "w"):
            setattr(out, name, getattr(self, name)[keep])
        out.code = self.code if isinstance(self.code, int) else self.code[keep]
        return out

    def codes(self, z):
        return self.code if isinstance(self.code, int) else self.code[z]

    def value(self, z, h, s0, s1):
        """Weighted exposure of pieces ``[s0, s1]`` at distance ``h`` from zones ``z``."""
        n = len(z)
        if n == 0:
            return np.zeros(0)
        return self.w[z] * _by_code(self.codes(z), _value_kernel, n, self.r[z], h, s0, s1)

    def enclose(self, z, dl, du, s0l, s0u, s1l, s1u, derivs):
        """Per-term lower bound and derivative enclosures over a cell of lines.

        ``derivs``: list over parameters of ``(dd, ds)``: ``dd`` the interval pair of the
        derivative of the signed distance, ``ds(mask)`` a function giving the interval pairs of the
        derivatives of the piece's ends for the pairs ``mask`` (None when the piece does not
        move).  Returns ``lbt, [(g_lo, g_hi), ...]``.
        """
        n = len(z)
        r = self.r[z]
        w = self.w[z]
        code = self.codes(z)
        hl, hu = _abs_range(dl, du)
        ok = s1l > s0u
        lbt = np.where(ok, _by_code(code, _value_kernel, n, r, hu, s0u, np.maximum(s1l, s0u)), 0.0)
        lbt = w * lbt
        if isinstance(code, int):
            ghl, ghh = _dh_kernel(code, r, hl, hu, s0l, s0u, s1l, s1u)
        else:
            ghl, ghh = np.zeros(n), np.zeros(n)
            for c in np.unique(code):
                m = code == c
                ghl[m], ghh[m] = _dh_kernel(int(c), r[m], hl[m], hu[m], s0l[m], s0u[m], s1l[m],
                                            s1u[m])
        # d -> h = |d|
        tdl = np.where(dl >= 0, ghl, np.where(du <= 0, -ghh, ghl))
        tdh = np.where(dl >= 0, ghh, np.where(du <= 0, -ghl, -ghl))
        # the ends of the piece matter only where the integrand there can be non-zero (|s| < r)
        mask = None
        if any(ds is not None for _, ds in derivs):
            s0min, s0max = _abs_range(s0l, s0u)
            s1min, s1max = _abs_range(s1l, s1u)
            mask = np.flatnonzero((s0min < r) | (s1min < r))
            if mask.size:
                cm = code if isinstance(code, int) else code[mask]
                rm, hlm, hum = r[mask], hl[mask], hu[mask]

                def phi(h, sv):
                    return _by_code(cm, _phi_kernel, mask.size, rm, h, sv)

                p0l, p0h = phi(hum, s0max[mask]), phi(hlm, s0min[mask])
                p1l, p1h = phi(hum, s1max[mask]), phi(hlm, s1min[mask])
        out = []
        with np.errstate(over="ignore", invalid="ignore"):  # infinite enclosures stay infinite
            for dd, ds in derivs:
                gl, gh = _imul(tdl, tdh, dd[0], dd[1])
                if ds is not None and mask is not None and mask.size:
                    (d0l, d0h), (d1l, d1h) = ds(mask)
                    a_l, a_h = _imul(-p0h, -p0l, d0l, d0h)
                    b_l, b_h = _imul(p1l, p1h, d1l, d1h)
                    gl[mask] += a_l + b_l
                    gh[mask] += a_h + b_h
                gl, gh = w * gl, w * gh
                out.append((np.nan_to_num(gl, nan=-np.inf), np.nan_to_num(gh, nan=np.inf)))
        return lbt, out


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


# ----------------------------------------------------------------------------- line families


class _Parallel:
    """Lines from ``(x0, c)`` to ``(x1, c + m (x1 - x0))``, parameter ``c``."""

    def __init__(self, terms: _Terms, terrain: Rectangle, slope: float):
        self.t = terms
        self.x0, self.x1 = terrain.x_min, terrain.x_max
        self.width = terrain.x_max - terrain.x_min
        self.dy = slope * self.width
        self.length = math.hypot(self.width, self.dy)
        self.ux = self.width / self.length
        self.uy = self.dy / self.length
        self.horizontal = self.dy == 0.0
        self.lo_sh, self.hi_sh = _pad(*_parallel_shadows(terms, self.x0, self.x1, self.ux,
                                                         self.uy), terms, terrain)
        relx = terms.px - self.x0
        # kinks (line through the centre) and, for chords, the shadow ends
        kink = terms.py - relx * (self.uy / self.ux)
        if isinstance(terms.code, int) and terms.code == _CHO:
            self.breaks = np.column_stack([kink, self.lo_sh, self.hi_sh])
        elif isinstance(terms.code, int):
            self.breaks = kink[:, None]
        else:
            cho = terms.code == _CHO
            self.breaks = np.column_stack([kink, np.where(cho, self.lo_sh, np.nan),
                                           np.where(cho, self.hi_sh, np.nan)])

    def _geom(self, c, z):
        t = self.t
        relx = t.px[z] - self.x0
        rely = t.py[z] - c
        foot = relx * self.ux + rely * self.uy
        h = np.abs(relx * self.uy - rely * self.ux)
        return h, -foot, self.length - foot

    def values(self, c, z):
        h, s0, s1 = self._geom(c, z)
        return self.t.value(z, h, s0, s1)

    def enclose(self, cl, cu, pc, z, tl, tu):
        """Per pair (cell ``pc``, zone ``z``): lower bound, derivative enclosure, concavity and
        its deficit (None: concave terms lie above their secant).

        Concave pairs (chords with a chord at both ends of the cell) need no derivative
        enclosure: their bound is the secant, and their minimum is at an end of the cell."""
        code = self.t.codes(z)
        concave = (code == _CHO) & (tl > 0) & (tu > 0)
        lbt, gl, gh = _split(concave, np.minimum(tl, tu), self._generic, cl, cu, pc, z, tl, tu)
        return lbt, gl, gh, concave, None

    def _generic(self, cl, cu, pc, z, tl, tu):
        t = self.t
        l, u = cl[pc], cu[pc]
        relx = t.px[z] - self.x0
        # d = relx uy - (py - c) ux increases with c; the foot decreases with slope uy
        dl = relx * self.uy - (t.py[z] - l) * self.ux
        du = relx * self.uy - (t.py[z] - u) * self.ux
        fl = relx * self.ux + (t.py[z] - u) * self.uy
        fu = relx * self.ux + (t.py[z] - l) * self.uy
        fl, fu = np.minimum(fl, fu), np.maximum(fl, fu)
        s0l, s0u = -fu, -fl
        s1l, s1u = self.length - fu, self.length - fl
        one = np.full(len(z), self.ux)
        if self.horizontal:
            derivs = [((one, one), None)]
        else:
            uy = self.uy

            def ends(m):
                ds = np.full(len(m), uy)
                return (ds, ds), (ds, ds)

            derivs = [((one, one), ends)]
        lbt, g = t.enclose(z, dl, du, s0l, s0u, s1l, s1u, derivs)
        if self.horizontal:
            lbt = np.minimum(tl, tu)  # exact: unimodal terms, fixed piece
        return lbt, g[0][0], g[0][1]


class _Ray:
    """Segments from ``S`` to ``(x1, y)``, parameter ``y``."""

    def __init__(self, terms: _Terms, terrain: Rectangle, start: np.ndarray):
        self.t = terms
        self.sx, self.sy = float(start[0]), float(start[1])
        self.x1 = terrain.x_max
        self.wp = self.x1 - self.sx
        self.lo_sh, self.hi_sh = _pad(*_ray_shadows(terms, self.sx, self.sy, self.x1), terms,
                                      terrain)
        relx = terms.px - self.sx
        rely = terms.py - self.sy
        self.dist = np.hypot(relx, rely)
        self.phi = np.arctan2(rely, relx)
        self.cos_phi, self.sin_phi = np.cos(self.phi), np.sin(self.phi)
        # zones whose chord is the full line chord for every exit: the disk lies in
        # sx <= x <= x1 (so Q below is concave, see _Ray.enclose)
        self.full = (relx >= terms.r) & (terms.px + terms.r <= self.x1)
        with np.errstate(divide="ignore", invalid="ignore"):
            kink = np.where(relx > 0, self.sy + self.wp * rely / relx, np.nan)
        if not isinstance(terms.code, int) or terms.code == _CHO:
            self.breaks = np.column_stack([kink, self.lo_sh, self.hi_sh])
        else:
            self.breaks = kink[:, None]

    def values(self, y, z):
        t = self.t
        dy = y - self.sy
        length = np.hypot(self.wp, dy)
        ux, uy = self.wp / length, dy / length
        relx = t.px[z] - self.sx
        rely = t.py[z] - self.sy
        foot = relx * ux + rely * uy
        h = np.abs(relx * uy - rely * ux)
        return t.value(z, h, -foot, length - foot)

    def enclose(self, cl, cu, pc, z, tl, tu):
        r"""Per pair (cell ``pc``, zone ``z``): lower bound, derivative enclosure, near-concavity
        (a flag and the deficit below the secant, see :func:`_bb1d`).

        *Chords of full zones are almost concave.*  Write the line from ``S`` by its slope
        ``t = (y - s_y) / w_p`` (affine in the exit height ``y``) and ``(X, Y)`` for the centre
        relative to ``S``.  Its distance to the centre is ``|X t - Y| / sqrt(1 + t²)``, so the
        chord of the whole line is ``f(t) = 2 sqrt(Q(t)) g(t)`` with
        ``Q(t) = r² (1 + t²) - (X t - Y)² = (r² - X²) t² + 2 X Y t + r² - Y²`` and
        ``g(t) = (1 + t²)^(-1/2)``; it is the chord of the segment when the disk lies in
        ``s_x <= x <= x_max`` (``self.full``; the segment stays in the convex terrain).  Then
        ``X >= r``, so ``Q`` is a concave quadratic and ``φ = sqrt(Q)`` is concave where
        ``Q >= 0`` (sqrt is concave and increasing); ``g`` is concave for ``t² <= 1/2``
        (``g'' = (2 t² - 1) (1 + t²)^(-5/2)``).  On a cell ``[t0, t1]`` with chords at both ends
        (``Q(t0), Q(t1) > 0``, hence ``Q > 0`` on the cell) and ``t0², t1² <= 1/2``, let ``L`` and
        ``G`` be the secants of ``φ`` and ``g``: ``φ >= L >= 0`` and ``g >= G > 0``, so
        ``f >= 2 L G``.  ``2 L G`` is a quadratic equal to ``f`` at both ends, hence
        ``2 L G = S_f - 2 L' G' (t - t0) (t1 - t)`` with ``S_f`` the secant of ``f``, and as
        ``(t - t0)(t1 - t) <= (t1 - t0)² / 4``::

            f(t) >= S_f(t) - max(0, Δφ Δg) / 2,   Δφ = φ(t1) - φ(t0),  Δg = g(t1) - g(t0).

        With ``f_i = 2 w φ_i g_i`` (weight ``w``) the deficit is
        ``max(0, (f_1 / g_1 - f_0 / g_0) (g_1 - g_0)) / 4``: second order in the cell's width
        (and tiny for near-horizontal lines, where ``Δg ≈ -t Δt``), against the first-order
        bound of the generic enclosure.  Such pairs need no derivative enclosure, and their
        minimum over the cell is at least ``min(f_0, f_1)`` less the deficit.
        """
        n = len(z)
        code = self.t.codes(z)
        deficit = np.zeros(n)
        if isinstance(code, int) and code != _CHO:
            concave = np.zeros(n, dtype=bool)
        else:
            lim = self.wp * math.sqrt(0.5)
            flat = (np.abs(cl - self.sy) <= lim) & (np.abs(cu - self.sy) <= lim)
            concave = (code == _CHO) & self.full[z] & flat[pc] & (tl > 0) & (tu > 0)
        m = np.flatnonzero(concave)
        if m.size:
            ga, gb = (self.wp / np.hypot(self.wp, c - self.sy) for c in (cl, cu))  # per cell
            ga, gb = ga[pc[m]], gb[pc[m]]
            fa, fb = tl[m], tu[m]
            deficit[m] = 0.25 * np.maximum((fb / gb - fa / ga) * (gb - ga), 0.0)
        low = np.maximum(np.minimum(tl, tu) - deficit, 0.0)
        lbt, gl, gh = _split(concave, low, self._generic, cl, cu, pc, z, tl, tu)
        return lbt, gl, gh, concave, deficit

    def _generic(self, cl, cu, pc, z, tl, tu):
        t = self.t
        wp = self.wp
        # per cell: the angles of the lines and what depends on them only
        thl = np.arctan2(cl - self.sy, wp)
        thu = np.arctan2(cu - self.sy, wp)
        ca, sa, cb, sb = np.cos(thl), np.sin(thl), np.cos(thu), np.sin(thu)
        tmin, tmax = _abs_range(thl, thu)
        cmin, cmax = np.cos(tmax), np.cos(tmin)        # cos over the cell
        lmin_c, lmax_c = wp / cmax, wp / cmin
        kl_c, kh_c = cmin ** 2 / wp, cmax ** 2 / wp
        # per pair: psi = theta - phi, by the angle-addition formulas (no trigonometry per pair)
        cp, sp = self.cos_phi[z], self.sin_phi[z]
        ca, sa, cb, sb = ca[pc], sa[pc], cb[pc], sb[pc]
        psl = thl[pc] - self.phi[z]
        psu = thu[pc] - self.phi[z]
        s_a, s_b = sa * cp - ca * sp, sb * cp - cb * sp    # sin(psi) at the ends
        c_a, c_b = ca * cp + sa * sp, cb * cp + sb * sp    # cos(psi) at the ends
        sl, sh = _trig_range(psl, psu, s_a, s_b, 0.5 * math.pi)
        cl_, ch_ = _trig_range(psl, psu, c_a, c_b, 0.0)
        dist = self.dist[z]
        dl, du = dist * sl, dist * sh
        fl, fu = dist * cl_, dist * ch_
        lmin, lmax = lmin_c[pc], lmax_c[pc]
        s0l, s0u = -fu, -fl
        s1l, s1u = lmin - fu, lmax - fl
        kl, kh = kl_c[pc], kh_c[pc]
        ddl, ddh = _imul(fl, fu, kl, kh)

        def ends(m):
            dsl, dsh = _imul(dl[m], du[m], kl[m], kh[m])
            return (dsl, dsh), (sa[m] + dsl, sb[m] + dsh)

        lbt, g = t.enclose(z, dl, du, s0l, s0u, s1l, s1u, [((ddl, ddh), ends)])
        return lbt, g[0][0], g[0][1]


def _split(special, low, generic, cl, cu, pc, z, tl, tu):
    """``(lbt, g_lo, g_hi)`` per pair: ``low`` and an infinite (unused) derivative enclosure
    where ``special``, else ``generic(cl, cu, pc, z, tl, tu)`` on the other pairs only."""
    if not np.any(special):
        return generic(cl, cu, pc, z, tl, tu)
    n = len(z)
    lbt = low.copy()
    gl, gh = np.full(n, -np.inf), np.full(n, np.inf)
    o = np.flatnonzero(~special)
    if o.size:
        lbt[o], gl[o], gh[o] = generic(cl, cu, pc[o], z[o], tl[o], tu[o])
    return lbt, gl, gh


def _trig_range(a, b, fa, fb, peak):
    """Range over [a, b] (b - a < 2 pi) of a function f(x) = cos(x - peak) with values fa, fb at
    the ends: the extremes ±1 are reached where x = peak (mod 2 pi), or peak + pi."""
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    two = 2 * math.pi
    kmax = np.ceil((a - peak) / two)
    hi = np.where(peak + two * kmax <= b, 1.0, hi)
    kmin = np.ceil((a - peak - math.pi) / two)
    lo = np.where(peak + math.pi + two * kmin <= b, -1.0, lo)
    return lo, hi


class _Crossing:
    """Segments from ``(x0, ya)`` to ``(x1, yb)``, parameters ``(ya, yb)``."""

    def __init__(self, terms: _Terms, terrain: Rectangle):
        self.t = terms
        self.x0, self.x1 = terrain.x_min, terrain.x_max
        self.width = self.x1 - self.x0
        self.bins = _XBins(terms, self.x0, self.x1)

    def values(self, ya, yb, z):
        t = self.t
        dy = yb - ya
        length = np.hypot(self.width, dy)
        ux, uy = self.width / length, dy / length
        relx = t.px[z] - self.x0
        rely = t.py[z] - ya
        foot = relx * ux + rely * uy
        h = np.abs(relx * uy - rely * ux)
        return t.value(z, h, -foot, length - foot)

    def enclose(self, al, au, bl, bu, z):
        """Relevance mask, per-term lower bound and two derivative enclosures per pair."""
        t = self.t
        w = self.width
        px, py, r = t.px[z], t.py[z], t.r[z]
        relx = px - self.x0
        dlo, dhi = bl - au, bu - al
        amin, amax = _abs_range(dlo, dhi)
        llo, lhi = np.hypot(w, amin), np.hypot(w, amax)
        # numerator of the signed distance: relx yb + (w - relx) ya - py w (linear)
        c1, c2 = relx, w - relx
        nlo = np.where(c1 >= 0, c1 * bl, c1 * bu) + np.where(c2 >= 0, c2 * al, c2 * au) - py * w
        nhi = np.where(c1 >= 0, c1 * bu, c1 * bl) + np.where(c2 >= 0, c2 * au, c2 * al) - py * w
        dl = np.where(nlo >= 0, nlo / lhi, nlo / llo)
        du = np.where(nhi >= 0, nhi / llo, nhi / lhi)
        hl, _ = _abs_range(dl, du)
        ryl, ryh = py - au, py - al
        pl, ph = _imul(ryl, ryh, dlo, dhi)
        nfl, nfh = relx * w + pl, relx * w + ph
        fl = np.where(nfl >= 0, nfl / lhi, nfl / llo)
        fu = np.where(nfh >= 0, nfh / llo, nfh / lhi)
        s0l, s0u = -fu, -fl
        s1l, s1u = llo - fu, lhi - fl
        a_l = np.sqrt(np.clip((r - hl) * (r + hl), 0.0, None))
        relevant = (hl < r) & (s1u > -a_l) & (s0l < a_l)
        if not np.all(relevant):
            z = z[relevant]
            sel = [v[relevant] for v in (px, relx, dlo, dhi, llo, lhi, dl, du, ryl, ryh, fl, fu,
                                         s0l, s0u, s1l, s1u)]
            px, relx, dlo, dhi, llo, lhi, dl, du, ryl, ryh, fl, fu, s0l, s0u, s1l, s1u = sel
        inv_l = (1.0 / lhi, 1.0 / llo)
        inv_l2 = (inv_l[0] ** 2, inv_l[1] ** 2)
        q = _imul(dlo, dhi, *inv_l2)                          # Δ / L²
        sin_l = (dlo / np.hypot(w, dlo), dhi / np.hypot(w, dhi))  # Δ / L, monotone
        dq = _imul(dl, du, *q)
        fq = _imul(fl, fu, *q)
        c_a = self.x1 - px
        dd_a = (c_a * np.where(c_a >= 0, inv_l[0], inv_l[1]) + dq[0],
                c_a * np.where(c_a >= 0, inv_l[1], inv_l[0]) + dq[1])
        dd_b = (relx * np.where(relx >= 0, inv_l[0], inv_l[1]) - dq[1],
                relx * np.where(relx >= 0, inv_l[1], inv_l[0]) - dq[0])
        # ∂f/∂ya = -(Δ + rely)/L + fΔ/L²;  ∂f/∂yb = rely/L - fΔ/L²
        e1 = _imul(dlo + ryl, dhi + ryh, *inv_l)
        df_a = (-e1[1] + fq[0], -e1[0] + fq[1])
        e2 = _imul(ryl, ryh, *inv_l)
        df_b = (e2[0] - fq[1], e2[1] - fq[0])
        ds0_a = (-df_a[1], -df_a[0])
        ds0_b = (-df_b[1], -df_b[0])
        ds1_a = (-sin_l[1] - df_a[1], -sin_l[0] - df_a[0])
        ds1_b = (sin_l[0] - df_b[1], sin_l[1] - df_b[0])

        def pick(*pairs):
            return lambda m: tuple((lo_[m], hi_[m]) for lo_, hi_ in pairs)

        lbt, g = t.enclose(z, dl, du, s0l, s0u, s1l, s1u,
                           [(dd_a, pick(ds0_a, ds1_a)), (dd_b, pick(ds0_b, ds1_b))])
        return relevant, lbt, g


# ----------------------------------------------------------------------------- the searches


@dataclass
class _Outcome:
    param: np.ndarray
    value: float
    lower: float
    evaluations: int
    complete: bool


class _Incumbent:
    """Best point so far, with the tie rule (closest to ``mid``, then lowest)."""

    def __init__(self, mid: np.ndarray, tol: float):
        self.mid = np.asarray(mid, dtype=float)
        self.tie_rel = min(_TIE, 0.25 * tol)
        self.param: np.ndarray | None = None
        self.value = math.inf
        self.best = math.inf   # smallest exposure seen (for pruning)
        self.dist = math.inf

    def tie(self) -> float:
        return self.tie_rel * max(1.0, self.best)

    def offer(self, params: np.ndarray, values: np.ndarray) -> None:
        """Consider the points ``params`` (shape (n, dim)) with exposures ``values`` (n,)."""
        if values.size == 0:
            return
        params = np.asarray(params, dtype=float).reshape(len(values), -1)
        self.best = min(self.best, float(values.min()))
        tie = self.tie()
        near = np.flatnonzero(values <= self.best + tie)
        if near.size == 0:
            return
        pts = params[near]
        dist = np.linalg.norm(pts - self.mid, axis=1)
        keys = [pts[:, j] for j in range(pts.shape[1] - 1, -1, -1)] + [dist]
        j = int(np.lexsort(keys)[0])
        cand = (float(dist[j]), tuple(pts[j]))
        if (self.param is None or self.value > self.best + tie
                or cand < (self.dist, tuple(self.param))):
            self.param = pts[j].copy()
            self.value = float(values[near[j]])
            self.dist = cand[0]


def _cell_bound(cl, cu, fs_l, fs_u, g_lo, g_hi, cv_l, cv_u, r_sum):
    """min over c in [cl, cu] of max(fs_l + g_lo (c - cl), fs_u + g_hi (c - cu)) + the secant
    of the concave terms + r_sum: convex and piecewise linear, so the minimum is at an end or
    where the two lines cross."""
    width = np.where(cu > cl, cu - cl, 1.0)

    def at(c):
        lin = np.maximum(fs_l + g_lo * (c - cl), fs_u + g_hi * (c - cu))
        return lin + cv_l + (cv_u - cv_l) * (c - cl) / width + r_sum

    lb = np.minimum(at(cl), at(cu))
    den = g_hi - g_lo
    cx = (fs_l - fs_u + g_hi * cu - g_lo * cl) / np.where(den > 0, den, 1.0)
    inner = (den > 0) & (cx > cl) & (cx < cu)
    return np.where(inner, np.minimum(lb, at(np.where(inner, cx, cl))), lb)


def _bb1d(fam, lo: float, hi: float, *, tol: float, mid: float, max_evals: int) -> _Outcome:
    """Certified minimum of the exposure over the parameter interval [lo, hi]."""
    sh_lo, sh_hi = fam.lo_sh, fam.hi_sh
    inc = _Incumbent(np.array([mid]), tol)
    nz = len(sh_lo)
    res = 1e-9 * max(hi - lo, 1e-300)
    # initial cells: about four per mean shadow width, between 16 and 4096
    widths = np.minimum(sh_hi, hi) - np.maximum(sh_lo, lo)
    widths = widths[widths > 0]
    if widths.size:
        g = int(np.clip(4 * (hi - lo) / max(np.median(widths), 1e-300), 16, 4096))
    else:
        g = 16
    g += g % 2
    q = np.linspace(lo, hi, g + 1)
    if lo < mid < hi:
        q[g // 2] = mid
    j0 = np.searchsorted(q[1:], sh_lo, side="right")
    j1 = np.searchsorted(q[:-1], sh_hi, side="left")
    cnt = np.maximum(j1 - j0, 0)
    zi = np.flatnonzero(cnt)
    cnt_z = cnt[zi]
    total = int(cnt_z.sum())
    # values at the points j0 .. j1 of each zone (cnt + 1 points)
    npts = cnt_z + 1
    poff = np.concatenate([[0], np.cumsum(npts)])
    pz_pts = np.repeat(zi, npts)
    pj = np.repeat(j0[zi], npts) + (np.arange(int(poff[-1])) - np.repeat(poff[:-1], npts))
    vals = fam.values(q[pj], pz_pts)
    evaluations = g + 1
    pz = np.repeat(zi, cnt_z)
    within = np.arange(total) - np.repeat(np.cumsum(cnt_z) - cnt_z, cnt_z)
    pc = np.repeat(j0[zi], cnt_z) + within
    base = np.repeat(poff[:-1], cnt_z) + within
    tl, tu = vals[base], vals[base + 1]
    cl, cu = q[:-1].copy(), q[1:].copy()
    fpts = np.bincount(pj, weights=vals, minlength=g + 1)
    inc.offer(q[:, None], fpts)
    lb_done = math.inf
    complete = False
    for _ in range(_MAX_ROUNDS):
        ncell = len(cl)
        if ncell == 0:
            complete = True
            break
        width = cu - cl
        lbt, gl, gh, conc, deficit = fam.enclose(cl, cu, pc, pz, tl, tu)
        fin = (np.abs(gl) < 1e100) & (np.abs(gh) < 1e100)
        gl, gh = np.where(fin, gl, 0.0), np.where(fin, gh, 0.0)
        loss_s = np.where(fin, 0.25 * width[pc] * (gh - gl), np.inf)
        loss_r = 0.5 * (tl + tu) - lbt
        smooth = ~conc & fin & (loss_s <= loss_r)
        rest = ~conc & ~smooth
        bc = np.bincount
        f_l = bc(pc, tl, ncell)
        f_u = bc(pc, tu, ncell)
        fs_l = bc(pc, np.where(smooth, tl, 0.0), ncell)
        fs_u = bc(pc, np.where(smooth, tu, 0.0), ncell)
        g_lo = bc(pc, np.where(smooth, gl, 0.0), ncell)
        g_hi = bc(pc, np.where(smooth, gh, 0.0), ncell)
        cv_l = bc(pc, np.where(conc, tl, 0.0), ncell)
        cv_u = bc(pc, np.where(conc, tu, 0.0), ncell)
        r_sum = bc(pc, np.where(rest, lbt, 0.0), ncell)
        if deficit is not None:   # near-concave terms: secant minus a constant deficit
            r_sum -= bc(pc, np.where(conc, deficit, 0.0), ncell)
        per_term = bc(pc, lbt, ncell)
        lb = _cell_bound(cl, cu, fs_l, fs_u, g_lo, g_hi, cv_l, cv_u, r_sum)
        lb = np.maximum(lb, per_term)
        lb = np.maximum(lb - _ROUND * np.maximum(f_l, f_u), 0.0)
        # incumbent: the cells' end points (already offered) — prune
        ub = inc.best
        tol_abs = 0.5 * tol * max(1.0, ub)
        keep = lb < ub - tol_abs
        cdist = np.maximum(np.maximum(cl - mid, mid - cu), 0.0)
        tie_keep = (lb <= ub + inc.tie()) & (cdist < inc.dist - res) & (width > res)
        alive = keep | tie_keep
        if np.any(~alive):
            lb_done = min(lb_done, float(lb[~alive].min()))
        if (not np.any(alive) or evaluations >= max_evals
                or 2 * np.count_nonzero(alive[pc]) > _MAX_PAIRS):
            if np.any(alive):
                lb_done = min(lb_done, float(lb[alive].min()))
            else:
                complete = True
            break
        # split: at a break (kink/event) of a non-smooth term in the middle half, else into
        # `parts` equal cells (more parts when few pairs are alive: fewer rounds)
        ids = np.flatnonzero(alive)
        na = len(ids)
        rank = np.full(ncell, -1)
        rank[ids] = np.arange(na)
        sel = alive[pc]
        n_sel = int(np.count_nonzero(sel))
        parts = 8 if n_sel <= 40_000 else 4 if n_sel <= 400_000 else 2
        mids = 0.5 * (cl + cu)
        bp_cell = np.full(na, np.nan)
        cand = sel & rest
        if np.any(cand):
            bp = fam.breaks[pz[cand]]
            owner = np.repeat(pc[cand], bp.shape[1])
            bp = bp.reshape(-1)
            off = np.abs(bp - mids[owner])
            okb = np.isfinite(bp) & (off < 0.25 * width[owner])
            if np.any(okb):
                best = np.full(ncell, np.inf)
                np.minimum.at(best, owner[okb], off[okb])
                hit = okb & (off == best[owner])
                bp_cell[rank[owner[hit]]] = bp[hit]
        has_bp = np.isfinite(bp_cell)
        nsp = np.where(has_bp, 1, parts - 1)           # interior points per alive cell
        pstart = np.cumsum(nsp) - nsp
        owner = np.repeat(np.arange(na), nsp)
        jj = np.arange(int(nsp.sum())) - pstart[owner]
        lo_a, w_a = cl[ids], width[ids]
        pts = np.where(has_bp[owner], bp_cell[owner], lo_a[owner] + w_a[owner] * (jj + 1) / parts)
        # child cells: [l, p_1, ..., p_n, u] for each alive cell
        nch = nsp + 1
        cstart = np.cumsum(nch) - nch
        edges_lo = np.empty(int(nch.sum()))
        edges_hi = np.empty(int(nch.sum()))
        first = cstart
        edges_lo[first] = lo_a
        edges_hi[first + nsp] = cu[ids]
        edges_hi[cstart[owner] + jj] = pts
        edges_lo[cstart[owner] + jj + 1] = pts
        # values of each alive pair at its cell's interior points
        prk = rank[pc[sel]]
        pz2, tl2, tu2 = pz[sel], tl[sel], tu[sel]
        rep = nsp[prk]
        q_pair = np.repeat(np.arange(n_sel), rep)
        q_j = np.arange(int(rep.sum())) - np.repeat(np.cumsum(rep) - rep, rep)
        q_pt = pstart[prk][q_pair] + q_j
        vals = fam.values(pts[q_pt], pz2[q_pair])
        evaluations += len(pts)
        inc.offer(pts[:, None], bc(q_pt, vals, len(pts)))
        # per pair the end values [Tl, v_1, ..., v_n, Tu] and its children
        ext_len = rep + 2
        eoff = np.cumsum(ext_len) - ext_len
        ext = np.empty(int(ext_len.sum()))
        ext[eoff] = tl2
        ext[eoff + rep + 1] = tu2
        ext[eoff[q_pair] + q_j + 1] = vals
        c_pair = np.repeat(np.arange(n_sel), rep + 1)
        c_j = np.arange(int((rep + 1).sum())) - np.repeat(np.cumsum(rep + 1) - (rep + 1), rep + 1)
        child = cstart[prk][c_pair] + c_j
        zc = pz2[c_pair]
        keep = (sh_lo[zc] < edges_hi[child]) & (sh_hi[zc] > edges_lo[child])
        pc, pz = child[keep], zc[keep]
        tl = ext[eoff[c_pair] + c_j][keep]
        tu = ext[eoff[c_pair] + c_j + 1][keep]
        cl, cu = edges_lo, edges_hi
    else:
        lb_done = min(lb_done, 0.0)
    lower = min(lb_done, inc.value) if nz else inc.value
    return _Outcome(inc.param, inc.value, max(lower, 0.0), evaluations, complete)


def _bb2d(fam: _Crossing, lo: float, hi: float, *, tol: float, mid: float, max_evals: int,
          seeds: list[tuple[float, float]], init: int = 16) -> _Outcome:
    """Certified minimum over the box [lo, hi]² of (y_in, y_out)."""
    t = fam.t
    inc = _Incumbent(np.array([mid, mid]), tol)
    res = 1e-7 * max(hi - lo, 1e-300)
    if seeds:
        sp = np.array(seeds, dtype=float)
        inc.offer(sp, _eval_points_2d(fam, sp))
    evaluations = len(seeds)
    edges = np.linspace(lo, hi, init + 1)
    ia, ib = np.meshgrid(np.arange(init), np.arange(init), indexing="ij")
    al, au = edges[ia.ravel()], edges[ia.ravel() + 1]
    bl, bu = edges[ib.ravel()], edges[ib.ravel() + 1]
    # candidate zones of each box of lines (those that may meet its trapezoid)
    pb, pz = fam.bins.query(al, au, bl, bu)
    lb_done = math.inf
    complete = False
    for _ in range(_MAX_ROUNDS):
        nbox = len(al)
        if nbox == 0:
            complete = True
            break
        relevant, lbt, g = fam.enclose(al[pb], au[pb], bl[pb], bu[pb], pz)
        pb, pz = pb[relevant], pz[relevant]
        ma, mb = 0.5 * (al + au), 0.5 * (bl + bu)
        tm = fam.values(ma[pb], mb[pb], pz)
        evaluations += nbox
        bc = np.bincount
        fm = bc(pb, tm, nbox)
        inc.offer(np.column_stack([ma, mb]), fm)
        ea, eb = 0.5 * (au - al), 0.5 * (bu - bl)
        (gal, gah), (gbl, gbh) = g
        fin = ((np.abs(gal) < 1e100) & (np.abs(gah) < 1e100) & (np.abs(gbl) < 1e100)
               & (np.abs(gbh) < 1e100))
        gal, gah = np.where(fin, gal, 0.0), np.where(fin, gah, 0.0)
        gbl, gbh = np.where(fin, gbl, 0.0), np.where(fin, gbh, 0.0)
        loss_s = np.where(fin, 0.5 * (ea[pb] * (gah - gal) + eb[pb] * (gbh - gbl)), np.inf)
        smooth = fin & (loss_s <= tm - lbt)
        s_val = bc(pb, np.where(smooth, tm, 0.0), nbox)
        s_gal = bc(pb, np.where(smooth, gal, 0.0), nbox)
        s_gah = bc(pb, np.where(smooth, gah, 0.0), nbox)
        s_gbl = bc(pb, np.where(smooth, gbl, 0.0), nbox)
        s_gbh = bc(pb, np.where(smooth, gbh, 0.0), nbox)
        r_sum = bc(pb, np.where(smooth, 0.0, lbt), nbox)
        per_term = bc(pb, lbt, nbox)
        lb = (s_val + ea * np.minimum(s_gal, -s_gah) + eb * np.minimum(s_gbl, -s_gbh) + r_sum)
        lb = np.maximum(lb, per_term)
        lb = np.maximum(lb - _ROUND * np.maximum(fm, per_term), 0.0)
        ub = inc.best
        tol_abs = 0.5 * tol * max(1.0, ub)
        keep = lb < ub - tol_abs
        da = np.maximum(np.maximum(al - mid, mid - au), 0.0)
        db = np.maximum(np.maximum(bl - mid, mid - bu), 0.0)
        cdist = np.hypot(da, db)
        tie_keep = ((lb <= ub + inc.tie()) & (cdist < inc.dist - res)
                    & (np.maximum(ea, eb) > res))
        alive = keep | tie_keep
        if np.any(~alive):
            lb_done = min(lb_done, float(lb[~alive].min()))
        if (not np.any(alive) or evaluations >= max_evals
                or 4 * np.count_nonzero(alive[pb]) > _MAX_PAIRS):
            if np.any(alive):
                lb_done = min(lb_done, float(lb[alive].min()))
            else:
                complete = True
            break
        ids = np.flatnonzero(alive)
        rank = np.full(nbox, -1)
        rank[ids] = np.arange(len(ids))
        sel = alive[pb]
        pb2, pz2 = rank[pb[sel]], pz[sel]
        n = len(ids)
        a0, a1, am = al[ids], au[ids], ma[ids]
        b0, b1, bm = bl[ids], bu[ids], mb[ids]
        al = np.concatenate([a0, a0, am, am])
        au = np.concatenate([am, am, a1, a1])
        bl = np.concatenate([b0, bm, b0, bm])
        bu = np.concatenate([bm, b1, bm, b1])
        pb = np.concatenate([pb2, pb2 + n, pb2 + 2 * n, pb2 + 3 * n])
        pz = np.tile(pz2, 4)
    else:
        lb_done = min(lb_done, 0.0)
    # minima often sit on the terrain's sides: try the incumbent snapped to the near bounds
    snap = 1e-5 * (hi - lo)
    opts = [[v] + ([lo] if 0 < v - lo <= snap else []) + ([hi] if 0 < hi - v <= snap else [])
            for v in inc.param]
    cands = np.array([(a, b) for a in opts[0] for b in opts[1]][1:], dtype=float).reshape(-1, 2)
    if len(cands):
        inc.offer(cands, _eval_points_2d(fam, cands))
        evaluations += len(cands)
    lower = min(lb_done, inc.value) if len(t) else inc.value
    return _Outcome(inc.param, inc.value, max(lower, 0.0), evaluations, complete)


# ----------------------------------------------------------------------------- point evaluation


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


def _eval_points_2d(fam: _Crossing, p: np.ndarray) -> np.ndarray:
    """Exposure of the crossings ``p`` (shape (n, 2)) over all the family's zones."""
    t = fam.t
    p = np.asarray(p, dtype=float).reshape(-1, 2)
    if len(t) == 0 or len(p) == 0:
        return np.zeros(len(p))
    out = np.zeros(len(p))
    for i in range(0, len(p), 4096):
        q = p[i:i + 4096]
        li, zi = fam.bins.query(q[:, 0], q[:, 0], q[:, 1], q[:, 1])
        vals = fam.values(q[li, 0], q[li, 1], zi)
        out[i:i + 4096] = np.bincount(li, weights=vals, minlength=len(q))
    return out


def _eval_points_1d(fam, x: np.ndarray) -> np.ndarray:
    """Exposure at parameters ``x`` (shape (n,)) over the family's zones, using the shadows."""
    x = np.asarray(x, dtype=float).reshape(-1)
    lo, hi = fam.lo_sh, fam.hi_sh
    if len(lo) == 0 or len(x) == 0:
        return np.zeros(len(x))
    order = np.argsort(x, kind="stable")
    xs = x[order]
    i0 = np.searchsorted(xs, lo, side="right")
    i1 = np.searchsorted(xs, hi, side="left")
    cnt = np.maximum(i1 - i0, 0)
    zi = np.flatnonzero(cnt)
    cz = cnt[zi]
    tot = int(cz.sum())
    pz = np.repeat(zi, cz)
    off = np.arange(tot) - np.repeat(np.cumsum(cz) - cz, cz)
    pi = np.repeat(i0[zi], cz) + off
    vals = fam.values(xs[pi], pz)
    out = np.zeros(len(x))
    out[order] = np.bincount(pi, weights=vals, minlength=len(x))
    return out


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class RectilinearResult:
    """Answer of a rectilinear search.

    Attributes
    ----------
    entry, exit : ndarray, shape (2,), metres
        End points of the crossing (``entry`` is the start ``S`` for :func:`best_ray`).
    path : Path
        One :class:`~riskopt.geometry.Straight` from ``entry`` to ``exit``.
    exposure : float
        Exact exposure of ``path`` in ``metric`` (m² for ``segment``/``linear``/``quadratic``,
        m for ``chord``), weights included.
    per_zone : ndarray, shape (k,)
        Contribution of each zone of the zone set, in its order.
    lower_bound : float
        A proven lower bound on the optimum of the problem solved (for ``best_crossing`` with
        ``n_directions``, of the best line in those directions).
    gap : float
        ``exposure - lower_bound`` (>= 0).
    evaluations : int
        Number of candidate lines whose exposure was evaluated.
    status : RectilinearStatus
        ``OPTIMAL`` when ``gap <= tol * max(1, exposure)``, else ``GAP_LIMIT``.
    metric : Metric
    problem : str
        ``"offset"``, ``"ray"`` or ``"crossing"``.
    parameter : ndarray
        The optimal parameter: ``[c]``, ``[y_exit]`` or ``[y_in, y_out]``.
    clearance : float, metres
        The clearance the line was planned with: always 0.0 (a rectilinear crossing minimises
        the exposure; it keeps no distance from the zones).
    """

    entry: np.ndarray
    exit: np.ndarray
    path: Path
    exposure: float
    per_zone: np.ndarray
    lower_bound: float
    gap: float
    evaluations: int
    status: RectilinearStatus
    metric: Metric
    problem: str
    parameter: np.ndarray
    _profile: Callable[[np.ndarray], np.ndarray] = field(repr=False, compare=False)
    clearance: float = 0.0

    def profile(self, values: Any) -> Any:
        """Exposure as a function of the problem's parameter (vectorized, for plotting).

        Parameters
        ----------
        values : array_like
            Offsets ``c`` (``"offset"``), exit heights (``"ray"``), shape (n,); or
            ``(y_in, y_out)`` pairs, shape (n, 2) (``"crossing"``).  Heights outside the
            terrain are allowed (the line is still clipped to ``x_min <= x <= x_max``).

        Returns
        -------
        ndarray, shape (n,), or float for a single value.

        Examples
        --------
        >>> from riskopt.geometry import Rectangle
        >>> from riskopt.zones import ZoneSet
        >>> zs = ZoneSet.from_circles([[5.0, 0.5]], [0.25])
        >>> res = best_offset(zs, Rectangle(0, 10, 0, 1))
        >>> res.profile([0.5, 0.75, 1.0]).round(6).tolist()
        [0.098175, 0.0, 0.0]
        """
        arr = np.asarray(values, dtype=float)
        if self.problem == "crossing":
            if arr.shape[-1:] != (2,):
                raise ValidationError("values", "must have shape (n, 2) of (y_in, y_out) pairs",
                                      f"shape {arr.shape}")
            out = self._profile(arr.reshape(-1, 2))
            return float(out[0]) if arr.ndim == 1 else out.reshape(arr.shape[:-1])
        out = self._profile(arr.reshape(-1))
        return float(out[0]) if arr.ndim == 0 else out.reshape(arr.shape)


# ----------------------------------------------------------------------------- validation


def _terrain(terrain: Any) -> Rectangle:
    if isinstance(terrain, Rectangle):
        return terrain
    if isinstance(terrain, (tuple, list)) and len(terrain) == 4:
        return Rectangle(*terrain)
    raise RiskoptTypeError("terrain must be a Rectangle (or (x_min, x_max, y_min, y_max)), "
                           f"got {terrain!r}")


def _zones_and_metric(zones: Any, metric: Any) -> tuple[ZoneSet, Metric]:
    zs = as_zoneset(zones)
    m = Metric.coerce(metric, "metric")
    if len(zs.polygon_ids):
        raise MetricError("zones", "must be circle zones for the rectilinear planners "
                          f"('{m.value}' with polygon zones is not supported here; Lemma 1's "
                          "segment area is defined for circles)",
                          f"{len(zs.polygon_ids)} polygon zone(s)")
    return zs, m


def _tol(tol: Any) -> float:
    t = as_float(tol, "tol")
    if not t > 0:
        raise ValidationError("tol", "must be > 0 (a relative tolerance on the gap)", t)
    return t


def _budget(max_evaluations: Any) -> int:
    if max_evaluations is None:
        return 2_000_000
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, (int, np.integer)):
        raise RiskoptTypeError(f"max_evaluations must be an int, got {max_evaluations!r}")
    if max_evaluations < 1:
        raise ValidationError("max_evaluations", "must be >= 1", int(max_evaluations))
    return int(max_evaluations)


def _result(zs, metric, problem, param, entry, exit_, lower, evaluations, tol, prof):
    entry = np.asarray(entry, dtype=float)
    exit_ = np.asarray(exit_, dtype=float)
    piece = Straight(entry, exit_)
    per_zone = _per_zone(zs, metric, entry, exit_)
    exposure = float(math.fsum(per_zone))
    lower = float(min(max(lower, 0.0), exposure))
    gap = exposure - lower
    status = (RectilinearStatus.OPTIMAL if gap <= tol * max(1.0, exposure)
              else RectilinearStatus.GAP_LIMIT)
    if status is RectilinearStatus.GAP_LIMIT:
        log.info("%s search stopped with gap %.3g (exposure %.6g, %d evaluations)", problem, gap,
                 exposure, evaluations)
    for arr in (entry, exit_, per_zone, param):
        arr.setflags(write=False)
    return RectilinearResult(entry, exit_, Path([piece]), exposure, per_zone, lower, gap,
                             int(evaluations), status, metric, problem,
                             np.asarray(param, dtype=float), prof)


def _per_zone(zs: ZoneSet, metric: Metric, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exposure of the segment a -> b to each zone (the same formulas as path_exposure)."""
    out = np.zeros(len(zs))
    if len(zs.radii) == 0:
        return out
    d = b - a
    length = math.hypot(*d)
    if length == 0:
        return out
    u = d / length
    terms = _Terms(zs, metric)
    rel = zs.centers - a
    foot = rel[:, 0] * u[0] + rel[:, 1] * u[1]
    h = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
    near = h < terms.r
    z = np.flatnonzero(near)
    vals = terms.value(z, h[z], -foot[z], length - foot[z])
    out[zs.circle_ids[z]] = vals
    return out


# ----------------------------------------------------------------------------- public API


def best_offset(zones: Any, terrain: Any, *, metric: Metric | str = "segment",
                tol: float = 1e-9, max_evaluations: int | None = None) -> RectilinearResult:
    r"""Algorithm 1 / Theorem 2: the best line ``y = c`` parallel to the long sides.

    Minimises, over ``c`` in ``[y_min, y_max]``, the exposure of the part of the line inside the
    terrain (``x_min <= x <= x_max``), certified to ``tol``.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
        Weights are honoured; polygon zones raise :class:`~riskopt.errors.MetricError`.
    terrain : Rectangle
    metric : {"segment", "linear", "chord", "quadratic", "profile"}, keyword-only
        ``segment`` (default) is Lemma 1's area, the paper's metric.
    tol : float, keyword-only, > 0
        Relative tolerance: the result is ``OPTIMAL`` when
        ``exposure - lower_bound <= tol * max(1, exposure)``.
    max_evaluations : int, keyword-only, optional
        Budget of candidate lines; when exhausted the status is ``GAP_LIMIT``.

    Returns
    -------
    RectilinearResult
        ``parameter = [c]``; ``entry = (x_min, c)``, ``exit = (x_max, c)``.

    Notes
    -----
    ``O(k log k)`` for the shadows and their sorting, plus the branch and bound (see the module
    docstring); a zero-risk gap between the shadows is found exactly and the point of the gaps
    closest to the middle is returned.

    Examples
    --------
    >>> from riskopt.geometry import Rectangle
    >>> from riskopt.zones import ZoneSet
    >>> terrain = Rectangle(0, 10, 0, 1)
    >>> best_offset(ZoneSet([]), terrain).parameter.tolist()       # no zones: the middle
    [0.5]
    >>> gap = ZoneSet.from_circles([[3, -0.2], [7, 1.2]], [0.6, 0.6])
    >>> best_offset(gap, terrain).parameter.tolist()     # a zero-risk gap: its point nearest 0.5
    [0.5]
    >>> zs = ZoneSet.from_circles([[3, -0.2], [7, 1.2]], [0.75, 0.75], weights=[1, 2])
    >>> res = best_offset(zs, terrain)
    >>> res.status.value, round(float(res.parameter[0]), 6), round(res.exposure, 6)
    ('optimal', 0.469332, 0.045549)
    >>> res.gap <= 1e-9 * max(1.0, res.exposure)
    True
    >>> best_offset(zs, terrain, tol=0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: tol must be > 0 (a relative tolerance on the gap), got 0.0
    """
    zs, m = _zones_and_metric(zones, metric)
    box = _terrain(terrain)
    t = _tol(tol)
    budget = _budget(max_evaluations)
    terms = _Terms(zs, m)
    fam = _Parallel(terms, box, 0.0)
    keep = fam.hi_sh > fam.lo_sh
    if not np.all(keep):
        fam = _Parallel(terms.subset(keep), box, 0.0)
    out = _solve_parallel(fam, box.y_min, box.y_max, t, budget)
    c = float(out.param[0])

    def prof(v):
        return _eval_points_1d(fam, v)

    return _result(zs, m, "offset", np.array([c]), [box.x_min, c], [box.x_max, c], out.lower,
                   out.evaluations, t, prof)


def _solve_parallel(fam: _Parallel, lo: float, hi: float, tol: float, budget: int) -> _Outcome:
    mid = 0.5 * (lo + hi)
    if hi <= lo:
        v = float(_eval_points_1d(fam, np.array([lo]))[0])
        return _Outcome(np.array([lo]), v, v, 1, True)
    zero = _zero_point(fam.lo_sh, fam.hi_sh, lo, hi, mid)
    if zero is not None:
        v = float(_eval_points_1d(fam, np.array([zero]))[0])
        if v == 0.0 or v <= _TIE:
            return _Outcome(np.array([zero]), v, 0.0, 1, True)
    return _bb1d(fam, lo, hi, tol=tol, mid=mid, max_evals=budget)


def best_ray(zones: Any, terrain: Any, start: Any, *, metric: Metric | str = "segment",
             tol: float = 1e-9, max_evaluations: int | None = None) -> RectilinearResult:
    r"""Theorem 4: from a fixed start ``S``, the best exit height on the side ``x = x_max``.

    Minimises, over ``y`` in ``[y_min, y_max]``, the exposure of the segment from ``S`` to
    ``(x_max, y)`` (the rotating line), certified to ``tol``.  A start inside a zone gives a
    partial crossing of that zone.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
    terrain : Rectangle
    start : array_like, shape (2,), metres
        Must lie in the (closed) terrain.  A start on the side ``x = x_max`` is already out:
        the answer is ``S`` itself, with exposure 0.
    metric, tol, max_evaluations : keyword-only
        As in :func:`best_offset`.

    Returns
    -------
    RectilinearResult
        ``entry = S``, ``exit = (x_max, y)``, ``parameter = [y]``.

    Examples
    --------
    >>> from riskopt.geometry import Rectangle
    >>> from riskopt.zones import ZoneSet
    >>> terrain = Rectangle(0, 10, 0, 2)
    >>> zs = ZoneSet.from_circles([[5.0, 1.0]], [0.8])
    >>> res = best_ray(zs, terrain, [0.0, 0.2])
    >>> res.exit.round(6).tolist(), res.exposure      # the tangent exit: zero risk
    ([10.0, 0.2], 0.0)
    >>> res = best_ray(zs, terrain, [5.0, 1.0])       # from the centre every exit ties
    >>> res.exit.tolist(), round(res.exposure, 6)      # (a quarter disk): the middle wins
    ([10.0, 1.0], 0.502655)
    >>> best_ray(zs, terrain, [11.0, 1.0])
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: start must lie in the terrain ..., got [11.0, 1.0]
    """
    zs, m = _zones_and_metric(zones, metric)
    box = _terrain(terrain)
    t = _tol(tol)
    budget = _budget(max_evaluations)
    s = as_point(start, "start")
    if not bool(box.contains(s)):
        raise ValidationError("start", f"must lie in the terrain x in [{box.x_min}, {box.x_max}],"
                              f" y in [{box.y_min}, {box.y_max}]", s.tolist())
    lo, hi = box.y_min, box.y_max
    mid = 0.5 * (lo + hi)
    if s[0] >= box.x_max:
        def prof0(v):
            return np.zeros(np.size(v))

        return _result(zs, m, "ray", np.array([s[1]]), s, s, 0.0, 0, t, prof0)
    terms = _Terms(zs, m)
    fam = _Ray(terms, box, s)
    keep = (fam.hi_sh > fam.lo_sh) & (terms.px + terms.r > s[0]) & (terms.px - terms.r < box.x_max)
    if not np.all(keep):
        fam = _Ray(terms.subset(keep), box, s)

    def prof(v):
        return _eval_points_1d(fam, v)

    out = None
    if hi <= lo:
        v = float(prof(np.array([lo]))[0])
        out = _Outcome(np.array([lo]), v, v, 1, True)
    else:
        zero = _zero_point(fam.lo_sh, fam.hi_sh, lo, hi, mid)
        if zero is not None:
            v = float(prof(np.array([zero]))[0])
            if v <= _TIE:
                out = _Outcome(np.array([zero]), v, 0.0, 1, True)
        if out is None:
            out = _bb1d(fam, lo, hi, tol=t, mid=mid, max_evals=budget)
    y = float(out.param[0])
    return _result(zs, m, "ray", np.array([y]), s, [box.x_max, y], out.lower, out.evaluations,
                   t, prof)


def best_crossing(zones: Any, terrain: Any, *, metric: Metric | str = "segment",
                  n_directions: int | None = None, tol: float = 1e-6,
                  max_evaluations: int | None = None) -> RectilinearResult:
    r"""Corollary 3: the best straight crossing from the side ``x = x_min`` to ``x = x_max``.

    The crossings are the segments from ``(x_min, y_in)`` to ``(x_max, y_out)`` with
    ``(y_in, y_out)`` in ``[y_min, y_max]²``.

    - ``n_directions=None`` (default): the certified global optimum, by branch and bound over
      ``(y_in, y_out)`` with rigorous bounds (the paper says it does not know how to compute it).
    - ``n_directions=n``: the paper's scheme: the exact best offset (Algorithm 1 on parallel
      lines) in each of ``n`` evenly spaced directions of the feasible range, the best of them.
      The feasible directions are the angles ``θ`` with ``|tan θ| <= (y_max - y_min) /
      (x_max - x_min)``; direction ``j`` is the middle of the ``j``-th of ``n`` equal parts of
      that range (``n = 1`` is :func:`best_offset`).  ``lower_bound`` then bounds the best line
      in those directions only; the paper's claim ``|V_opt - V| <= A / n`` is *not* a proven
      bound (it fails, e.g., for weighted or stacked zones) — compare with the certified optimum.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
    terrain : Rectangle
    metric : keyword-only
        As in :func:`best_offset`.
    n_directions : int >= 1 or None, keyword-only
    tol : float, keyword-only, > 0, default 1e-6
        Relative tolerance on the gap (``gap <= tol * max(1, exposure)`` is ``OPTIMAL``).
    max_evaluations : int, keyword-only, optional
        Budget of candidate lines (default two million).

    Returns
    -------
    RectilinearResult
        ``parameter = [y_in, y_out]``.

    Examples
    --------
    >>> from riskopt.geometry import Rectangle
    >>> from riskopt.zones import ZoneSet
    >>> terrain = Rectangle(0, 10, 0, 2)
    >>> zs = ZoneSet.from_circles([[2.5, 0.6], [7.5, 1.4]], [0.9, 0.9])
    >>> res = best_crossing(zs, terrain)
    >>> res.status.value, res.parameter.round(6).tolist(), round(res.exposure, 6)
    ('optimal', [2.0, 0.0], 0.008242)
    >>> round(best_offset(zs, terrain).exposure, 6)              # horizontal lines only
    0.278773
    >>> [round(best_crossing(zs, terrain, n_directions=n).exposure, 6) for n in (4, 16)]
    [0.174571, 0.035961]
    """
    zs, m = _zones_and_metric(zones, metric)
    box = _terrain(terrain)
    t = _tol(tol)
    budget = _budget(max_evaluations)
    if n_directions is not None:
        if (isinstance(n_directions, bool)
                or not isinstance(n_directions, (int, np.integer)) or n_directions < 1):
            raise ValidationError("n_directions", "must be None or an int >= 1", n_directions)
    lo, hi = box.y_min, box.y_max
    mid = 0.5 * (lo + hi)
    terms = _Terms(zs, m)
    keep = (terms.px + terms.r > box.x_min) & (terms.px - terms.r < box.x_max)
    if not np.all(keep):
        terms = terms.subset(keep)
    fam = _Crossing(terms, box)

    def prof(v):
        return _eval_points_2d(fam, v)

    if hi <= lo:
        v = float(prof(np.array([[lo, lo]]))[0])
        out = _Outcome(np.array([lo, lo]), v, v, 1, True)
    elif n_directions is not None:
        out = _directions(terms, box, int(n_directions), t, budget)
    else:
        horiz = best_offset(zs, box, metric=m, tol=min(t, 1e-9), max_evaluations=budget)
        c = float(horiz.parameter[0])
        seeds = [(mid, mid), (c, c)]
        out = _bb2d(fam, lo, hi, tol=t, mid=mid, max_evals=budget, seeds=seeds)
        out.evaluations += horiz.evaluations
    ya, yb = float(out.param[0]), float(out.param[1])
    return _result(zs, m, "crossing", np.array([ya, yb]), [box.x_min, ya], [box.x_max, yb],
                   out.lower, out.evaluations, t, prof)


def _directions(terms: _Terms, box: Rectangle, n: int, tol: float, budget: int) -> _Outcome:
    """The paper's scheme: exact best offset in n directions; the best of them (ties: middle)."""
    width, height = box.width, box.height
    theta_max = math.atan2(height, width)
    mid = 0.5 * (box.y_min + box.y_max)
    inc = _Incumbent(np.array([mid, mid]), tol)
    lower = math.inf
    evaluations = 0
    complete = True
    for j in range(n):
        theta = -theta_max + (2 * j + 1) * theta_max / n
        slope = math.tan(theta)
        dy = slope * width
        c_lo = max(box.y_min, box.y_min - dy)
        c_hi = min(box.y_max, box.y_max - dy)
        if c_hi < c_lo:  # rounding at the extreme directions
            c_lo = c_hi = min(max(c_lo, box.y_min), box.y_max)
        fam = _Parallel(terms, box, slope)
        keep = fam.hi_sh > fam.lo_sh
        if not np.all(keep):
            fam = _Parallel(terms.subset(keep), box, slope)
        out = _solve_parallel_mid(fam, c_lo, c_hi, tol, budget, mid - 0.5 * dy)
        c = float(out.param[0])
        inc.offer(np.array([[c, c + dy]]), np.array([out.value]))
        lower = min(lower, out.lower)
        evaluations += out.evaluations
        complete = complete and out.complete
    return _Outcome(inc.param, inc.value, lower, evaluations, complete)


def _solve_parallel_mid(fam: _Parallel, lo: float, hi: float, tol: float, budget: int,
                        mid: float) -> _Outcome:
    mid = min(max(mid, lo), hi)
    if hi <= lo:
        v = float(_eval_points_1d(fam, np.array([lo]))[0])
        return _Outcome(np.array([lo]), v, v, 1, True)
    zero = _zero_point(fam.lo_sh, fam.hi_sh, lo, hi, mid)
    if zero is not None:
        v = float(_eval_points_1d(fam, np.array([zero]))[0])
        if v <= _TIE:
            return _Outcome(np.array([zero]), v, 0.0, 1, True)
    return _bb1d(fam, lo, hi, tol=tol, mid=mid, max_evals=budget)
