"""Numerics shared by the risk profiles and :mod:`riskopt.exposure` (private module).

The chord of a line at distance ``h`` from a zone's centre, the clipping of a piece
``[s0, s1]`` of that line to it, compensated arithmetic for ``r² - h² - s²``, fixed and adaptive
Gauss-Legendre rules, and the parts of a circular arc inside a disk.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import ValidationError

__all__ = ["COND", "prepare_chord", "composite_gl", "half_chord_sq_minus", "finish",
           "weighted", "adaptive_gl", "chord_piece", "arc_d2", "arc_inside", "arc_cuts", "arc_quadrature"]

COND = 1e3
"""Fall back to quadrature when a closed form's difference loses more than ~3 digits."""

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_N_SUB = 8
_GL15 = np.polynomial.legendre.leggauss(15)
_GL30 = np.polynomial.legendre.leggauss(30)


def prepare_chord(r: Any, h: Any, s0: Any, s1: Any):
    """Validate and broadcast ``r, h, s0, s1``; clip the piece to the chord ``[-a, a]``.

    Returns
    -------
    r, h, a, lo, hi, active, full : ndarray
        ``h = |h|``, the half-chord ``a = sqrt(r² - h²)`` (0 outside), the clipped ends, where
        the clipped piece is non-empty, and where it is the full chord.
    """
    r = np.asarray(r, dtype=float)
    h = np.abs(np.asarray(h, dtype=float))
    for name, arr in (("r", r), ("h", h)):
        if not np.all(np.isfinite(arr)):
            raise ValidationError(name, "must be finite", float(arr[~np.isfinite(arr)].flat[0]))
    if np.any(r <= 0):
        bad = r[r <= 0].reshape(-1)[0]
        raise ValidationError("r", "must be > 0", float(bad))
    lo = np.asarray(-np.inf if s0 is None else s0, dtype=float)
    hi = np.asarray(np.inf if s1 is None else s1, dtype=float)
    for name, arr in (("s0", lo), ("s1", hi)):          # +-inf means "unbounded"; NaN is an error
        if np.any(np.isnan(arr)):
            raise ValidationError(name, "must be a number (or None for an unbounded end)",
                                  float("nan"))
    r, h, lo, hi = np.broadcast_arrays(r, h, lo, hi)
    a = np.sqrt(np.clip((r - h) * (r + h), 0.0, None))
    inside = h < r
    lo_c = np.clip(lo, -a, a)
    hi_c = np.clip(hi, -a, a)
    active = inside & (hi_c > lo_c)
    full = active & (lo <= -a) & (hi >= a)
    return r, h, a, lo_c, hi_c, active, full


def composite_gl(f: Callable[..., np.ndarray], lo: np.ndarray, hi: np.ndarray,
                 *params: np.ndarray) -> np.ndarray:
    """∫_lo^hi f(x, *params) dx by 8 x 16-point Gauss-Legendre, vectorized over elements."""
    edges = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, _N_SUB + 1)[None, :]
    left, right = edges[:, :-1], edges[:, 1:]
    mid = 0.5 * (left + right)
    half = 0.5 * (right - left)
    x = mid[:, :, None] + half[:, :, None] * _GL_X[None, None, :]
    expanded = [p[:, None, None] for p in params]
    vals = f(x, *expanded)
    return np.einsum("ijk,k,ij->i", vals, _GL_W, half)


def _two_prod(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x*y = p + e exactly (Dekker/Veltkamp splitting)."""
    p = x * y
    c = 134217729.0 * x
    xh = c - (c - x)
    xl = x - xh
    c = 134217729.0 * y
    yh = c - (c - y)
    yl = y - yh
    e = ((xh * yh - p) + xh * yl + xl * yh) + xl * yl
    return p, e


def half_chord_sq_minus(r: np.ndarray, h: np.ndarray, s: np.ndarray) -> np.ndarray:
    """r² - h² - s² (= a² - s²) with error-free products and compensated summation, so that
    it stays accurate near the chord's ends where the three squares nearly cancel."""
    terms = [*_two_prod(r, r)]
    for p, e in (_two_prod(h, h), _two_prod(s, s)):
        terms += [-p, -e]
    total = np.zeros(np.broadcast(*terms).shape)
    comp = np.zeros_like(total)
    for t in terms:
        big = np.abs(total) >= np.abs(t)
        new = total + t
        comp += np.where(big, (total - new) + t, (t - new) + total)
        total = new
    return total + comp


def finish(out: np.ndarray) -> Any:
    """A 0-d result as a float, others unchanged."""
    return out[()] if out.ndim == 0 else out


def weighted(out: np.ndarray, w: Any) -> Any:
    """``w * out`` (exact for ``w = 1``), a 0-d result as a float."""
    return finish(np.multiply(out, w))


def adaptive_gl(f: Callable[[np.ndarray], np.ndarray], lo: float, hi: float,
                rtol: float = 1e-13) -> float:
    """Adaptive Gauss-Legendre (15 vs 30 points) of a scalar function on [lo, hi].

    A subinterval is accepted when its 15- and 30-point rules differ by at most ``rtol`` times
    the 30-point estimate on the whole interval; the 30-point value is kept.  For an integrand
    analytic near the interval the 30-point rule is far more accurate than the 15-point one, so
    the accepted difference bounds each subinterval's error, and the total's relative error is
    below ``1e-12`` in practice (bisection stops after 4000 subintervals).
    """
    x15, w15 = _GL15
    x30, w30 = _GL30

    def rule(a: float, b: float, x: np.ndarray, w: np.ndarray) -> float:
        m, hw = 0.5 * (a + b), 0.5 * (b - a)
        return float(hw * np.dot(w, f(m + hw * x)))

    coarse = rule(lo, hi, x30, w30)
    stack = [(lo, hi, coarse)]
    total = 0.0
    scale = abs(coarse)
    depth = 0
    while stack:
        a, b, est = stack.pop()
        fine = rule(a, b, x30, w30)
        low = rule(a, b, x15, w15)
        depth += 1
        if abs(fine - low) <= max(rtol * scale, 1e-300) or depth > 4000 or b - a < 1e-15 * (
                abs(lo) + abs(hi) + 1):
            total += fine
            continue
        m = 0.5 * (a + b)
        stack.append((a, m, 0.0))
        stack.append((m, b, 0.0))
    return total


def chord_piece(r, h, s0, s1):
    """Length of ``[s0, s1] ∩ [-a, a]`` (0 when empty), its ends, and the half-chord ``a``."""
    a = np.sqrt(np.clip((r - h) * (r + h), 0.0, None))
    lo = np.maximum(s0, -a)
    hi = np.minimum(s1, a)
    return np.maximum(hi - lo, 0.0), lo, hi, a


# ----------------------------------------------------------------------------- arcs
#
# An arc of radius R whose centre is at distance D from the zone's centre is parameterised by
# psi, the angle at the arc's centre between the point and the direction to the zone's centre:
# the point is at distance d(psi) with d² = (D - R)² + 4 D R sin²(psi / 2), and ds = R dpsi.


def arc_d2(D: float, R: float, psi: np.ndarray) -> np.ndarray:
    """Squared distance ``d(psi)²`` from the zone's centre (see the comment above)."""
    return (D - R) ** 2 + 4 * D * R * np.sin(0.5 * psi) ** 2


def arc_inside(r: float, D: float, R: float, psi0: float, psi1: float
               ) -> list[tuple[float, float]]:
    """The parts of ``[min(psi0, psi1), max(psi0, psi1)]`` where ``d(psi) < r``, ascending."""
    lo, hi = min(psi0, psi1), max(psi0, psi1)
    if D == 0:
        return [(lo, hi)] if R < r and hi > lo else []
    kappa = (D * D + R * R - r * r) / (2 * D * R)
    if kappa >= 1:
        return []
    if kappa < -1:
        return [(lo, hi)] if hi > lo else []
    half = math.acos(kappa)
    out = []
    two_pi = 2 * math.pi
    for k in range(math.ceil((lo - half) / two_pi), math.floor((hi + half) / two_pi) + 1):
        a, b = max(lo, two_pi * k - half), min(hi, two_pi * k + half)
        if b > a:
            out.append((a, b))
    return out


def arc_cuts(lo: float, hi: float) -> list[float]:
    """``[lo, hi]`` cut where the arc is nearest the zone's centre (``psi = 0 mod 2 pi``)."""
    two_pi = 2 * math.pi
    cuts = [lo] + [two_pi * k for k in range(math.ceil(lo / two_pi), math.floor(hi / two_pi) + 1)
                   if lo < two_pi * k < hi] + [hi]
    return cuts


def arc_quadrature(rho_of_d2: Callable[[np.ndarray], np.ndarray], r: float, D: float,
                   R: float, psi0: float, psi1: float) -> float:
    """∫ rho(d²) R dpsi over the parts of the arc inside the disk, by :func:`adaptive_gl`
    split at the points nearest the zone's centre (clipped at 0: the density is >= 0)."""
    total = 0.0
    for lo, hi in arc_inside(r, D, R, psi0, psi1):
        cuts = arc_cuts(lo, hi)
        for a, b in zip(cuts[:-1], cuts[1:]):
            total += adaptive_gl(lambda psi: rho_of_d2(arc_d2(D, R, psi)) * R, a, b)
    return max(total, 0.0)
