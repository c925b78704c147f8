r"""The Gaussian plume profile: density ``w exp(-d² / (2 sigma²))`` for ``d < r``, 0 outside.

A release (a chemical plume, a smoke source) whose concentration falls off as a Gaussian of
width ``sigma`` (a zone field, default ``r / 3``), truncated at the sensitivity distance ``r``:
the density jumps from ``w exp(-r² / (2 sigma²))`` (``w e^{-4.5} ≈ 0.011 w`` by default) to 0 at
the boundary, so it is a step density (:attr:`GaussianProfile.is_step`).

**Line integral** (closed form).  Along a line at distance ``h`` the density factors as
``w exp(-h² / 2 sigma²) exp(-s² / 2 sigma²)``, so on the piece ``[lo, hi]`` (clipped to the
chord)

.. math::

    I = w\, e^{-h^2/2\sigma^2}\, \sigma \sqrt{\pi/2}\,
        \left[\operatorname{erf}\frac{hi}{\sigma\sqrt2} - \operatorname{erf}\frac{lo}{\sigma\sqrt2}\right].

The bracket is evaluated with ``erfc`` when both ends are on one side of the foot (no
cancellation in the tails); where it still loses more than three digits (a short piece) the
integral is composite Gauss-Legendre quadrature of the entire integrand instead, accurate to
about 1e-13 relative.

**Arc integral.**  ``∫ exp(-d(psi)² / 2 sigma²) R dpsi`` over part of a circle is an incomplete
Bessel-type integral with no elementary closed form: it is adaptive Gauss-Legendre quadrature
(:func:`~riskopt.profiles._numerics.adaptive_gl`, 15- against 30-point rules, split where the
arc passes nearest the centre) of the entire integrand over the exact parts inside the disk;
relative error below 1e-12.

Examples
--------
>>> import math
>>> from riskopt.profiles import GAUSSIAN
>>> GAUSSIAN.density([0.0, 1.0, 3.0], 3.0, 2.0, sigma=1.0).round(6).tolist()
[2.0, 1.213061, 0.0]
>>> full = float(GAUSSIAN.line_integral(30.0, 0.0, sigma=1.0))   # the whole Gaussian
>>> abs(full - math.sqrt(2 * math.pi)) < 1e-12
True
>>> float(GAUSSIAN.line_integral(3.0, 3.0))                       # tangent: no crossing
0.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.special import erf, erfc

from ..errors import ValidationError
from ._numerics import (
    COND,
    arc_quadrature,
    chord_piece,
    composite_gl,
    finish,
    prepare_chord,
    weighted,
)
from .uniform import chord_dh_enclosure, logistic_step

__all__ = ["GaussianProfile", "GAUSSIAN", "resolve_sigma"]

_SQRT_HALF_PI = math.sqrt(0.5 * math.pi)


def resolve_sigma(sigma: Any, r: Any) -> np.ndarray:
    """``sigma`` as an array broadcast with ``r`` (``None`` or NaN entries: ``r / 3``).

    Raises
    ------
    ValidationError
        When an entry is not > 0 and finite.
    """
    r = np.asarray(r, dtype=float)
    if sigma is None:
        return r / 3.0
    sig = np.asarray(sigma, dtype=float)
    sig = np.where(np.isnan(sig), r / 3.0, sig)
    bad = ~(np.isfinite(sig) & (sig > 0))
    if np.any(bad):
        raise ValidationError("sigma", "must be > 0 and finite", float(sig[bad].flat[0]))
    return np.broadcast_to(sig, np.broadcast(sig, r).shape)


def _gauss(x, sig):
    return np.exp(-0.5 * (x / sig) ** 2)


def _erf_diff(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``erf(hi) - erf(lo)`` (``lo <= hi``) with erfc in the tails, and the terms' magnitude."""
    right = lo >= 0
    left = hi <= 0
    a = np.where(right, erfc(lo), np.where(left, erfc(-hi), erf(hi)))
    b = np.where(right, erfc(hi), np.where(left, erfc(-lo), erf(lo)))
    return a - b, np.abs(a) + np.abs(b)


def _mass(lo: np.ndarray, hi: np.ndarray, sig: np.ndarray) -> np.ndarray:
    """``∫_lo^hi exp(-s² / 2 sigma²) ds`` (0 where ``hi <= lo``)."""
    t = 1.0 / (sig * math.sqrt(2.0))
    ok = hi > lo
    diff, mag = _erf_diff(np.where(ok, lo, 0.0) * t, np.where(ok, hi, 0.0) * t)
    val = sig * _SQRT_HALF_PI * diff
    bad = ok & ~(mag <= COND * np.abs(diff))
    if np.any(bad):
        val[bad] = composite_gl(lambda s, sg: _gauss(s, sg), lo[bad], hi[bad], sig[bad])
    return np.where(ok, np.maximum(val, 0.0), 0.0)


@dataclass(frozen=True)
class GaussianProfile:
    """Density ``w exp(-d² / (2 sigma²))`` inside the zone, truncated at ``r``; see the module.

    Every method takes ``sigma`` (m, > 0, broadcasting; ``None`` or NaN: ``r / 3``).
    """

    name: str = "gaussian"
    is_step: bool = True
    concave_on_chords: bool = False
    params: tuple[str, ...] = ("sigma",)

    def density(self, d: Any, r: Any, w: Any = 1.0, sigma: Any = None) -> Any:
        d, r, w = (np.asarray(v, dtype=float) for v in (d, r, w))
        sig = resolve_sigma(sigma, r)
        return finish(np.where(d < r, w * _gauss(d, sig), 0.0))

    def smoothed_density(self, ca: Any, d2: Any, r: Any, w: Any, kappa: Any,
                         sigma: Any = None) -> Any:
        """``w exp(-d~² / (2 sigma²))`` times the logistic step at ``r`` (``d~² = d2 + delta²``,
        ``delta = kappa r``)."""
        sig = r / 3.0 if sigma is None else sigma
        delta = kappa * r
        return w * (ca.exp(-(d2 + delta ** 2) / (2 * sig ** 2)) * logistic_step(ca, d2, r, kappa))

    def line_integral(self, r: Any, h: Any, s0: Any = None, s1: Any = None, w: Any = 1.0,
                      sigma: Any = None) -> Any:
        r, h, a, lo, hi, active, full = prepare_chord(r, h, s0, s1)
        sig = np.broadcast_to(resolve_sigma(sigma, r), r.shape)
        out = np.zeros(r.shape)
        if np.any(active):
            sg = sig[active]
            out[active] = _gauss(h[active], sg) * _mass(lo[active], hi[active], sg)
        return weighted(out, w)

    def arc_integral(self, r: float, D: float, R: float, psi0: float, psi1: float,
                     w: float = 1.0, sigma: Any = None) -> float:
        """Adaptive Gauss-Legendre on the parts inside the disk (relative error below 1e-12)."""
        sig = float(resolve_sigma(sigma, r))
        return w * arc_quadrature(lambda d2: np.exp(-0.5 * d2 / (sig * sig)), r, D, R,
                                  psi0, psi1)

    def integrand(self, r: Any, h: Any, s: Any, sigma: Any = None) -> Any:
        d2 = h * h + s * s
        sig = resolve_sigma(sigma, r)
        return np.where(d2 < r * r, np.exp(-0.5 * d2 / (sig * sig)), 0.0)

    def dh_enclosure(self, r, hl, hu, s0l, s0u, s1l, s1u, sigma=None):
        r"""Enclosure of ``d/dh`` of the piece integral over a cell.

        **Derivation.**  Write ``g(d) = exp(-d² / 2 sigma²)`` and ``c = g(r)``, and split the
        density (per unit weight) as ``rho = [g(d) - c]_+ + c 1[d < r]``: a continuous part that
        vanishes at ``d = r`` plus a uniform step of height ``c``.  The step part is ``c`` times
        the chord length inside the piece, enclosed by :func:`chord_dh_enclosure` times ``c > 0``.
        The continuous part's integral ``C(h) = ∫_{s0}^{s1} [g(sqrt(h² + s²)) - c]_+ ds`` has a
        Lipschitz integrand that vanishes at the chord's ends ``±a(h)``, so no boundary term
        appears and

        .. math::

            C'(h) = -\frac{f(h)}{\sigma^2} M(h),\quad f(h) = h e^{-h^2/2\sigma^2},\quad
            M(h) = \int_{lo(h)}^{hi(h)} e^{-s^2/2\sigma^2} ds,

        with ``[lo, hi] = [s0, s1] ∩ [-a(h), a(h)]``.  Both factors are >= 0.  ``M`` grows with
        the interval, and every line of the cell has
        ``[s0u, s1l] ∩ [-a(hu), a(hu)] ⊆ [lo, hi] ⊆ [s0l, s1u] ∩ [-a(hl), a(hl)]`` (``a``
        decreases in ``h``), so ``M_in <= M <= M_out`` for those two pieces.  ``f`` increases on
        ``[0, sigma]`` and decreases after, so over ``[hl, hu]``
        ``min(f(hl), f(hu)) <= f <= f(clip(sigma, hl, hu))``.  Hence

        .. math::

            -\frac{f_{max} M_{out}}{\sigma^2} \le C'(h) \le -\frac{f_{min} M_{in}}{\sigma^2}
            \le 0,

        and the enclosure is the sum of this one and ``c`` times the chord's.
        """
        sig = resolve_sigma(sigma, r)
        _, lo_out, hi_out, _ = chord_piece(r, hl, s0l, s1u)
        _, lo_in, hi_in, _ = chord_piece(r, hu, s0u, s1l)
        shape = np.broadcast(r, hl, hu, s0l, s0u, s1l, s1u, sig).shape
        sg = np.broadcast_to(sig, shape).reshape(-1)
        m_out = _mass(*(np.broadcast_to(v, shape).reshape(-1) for v in (lo_out, hi_out)), sg)
        m_in = _mass(*(np.broadcast_to(v, shape).reshape(-1) for v in (lo_in, hi_in)), sg)
        m_out, m_in = m_out.reshape(shape), m_in.reshape(shape)
        sig = sg.reshape(shape)
        f_max = np.clip(sig, hl, hu)
        f_max = f_max * _gauss(f_max, sig)
        f_min = np.minimum(hl * _gauss(hl, sig), hu * _gauss(hu, sig))
        c = _gauss(r, sig)
        step_lo, step_hi = chord_dh_enclosure(r, hl, hu, s0l, s0u, s1l, s1u)
        with np.errstate(invalid="ignore"):
            lo = -f_max * m_out / sig ** 2 + c * step_lo
            hi = -f_min * m_in / sig ** 2 + c * step_hi
        return lo, np.minimum(hi, 0.0)


GAUSSIAN = GaussianProfile()
