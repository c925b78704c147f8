r"""The paper's linear profile: density ``w (r - d)`` for ``d < r``.

Full crossing at distance ``h``: ``a r - h² ln((r + a)/h)`` with ``a = sqrt(r² - h²)`` (``r²``
through the centre).  A piece is a difference of the antiderivative
``r s - (s sqrt(h² + s²) + h² asinh(s/h)) / 2``; where that loses more than three digits
(near-tangent lines, short pieces, ends near the chord's ends) the same integral is composite
Gauss-Legendre quadrature of the algebraically stable ``(a² - s²)/(r + sqrt(h² + s²))``, accurate
to about 1e-13 relative.  On an arc the integral is elliptic: adaptive Gauss-Legendre (see
:func:`~riskopt.profiles._numerics.adaptive_gl`), relative error below 1e-12.

Examples
--------
>>> from riskopt.profiles import LINEAR
>>> float(LINEAR.line_integral(2.0, 0.0)), float(LINEAR.line_integral(1.0, 0.0, 0.0, 0.5))
(4.0, 0.375)
>>> LINEAR.density([0.0, 1.0, 2.0], 2.0, 3.0).tolist()
[6.0, 3.0, 0.0]
>>> round(LINEAR.arc_integral(1.0, 0.0, 0.5, 0.0, 3.0), 12)      # concentric: 0.5 * 0.5 * 3
0.75
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._numerics import (
    COND,
    arc_quadrature,
    chord_piece,
    composite_gl,
    finish,
    half_chord_sq_minus,
    prepare_chord,
    weighted,
)

__all__ = ["LinearProfile", "LINEAR"]


def _hj(h, lo, hi):
    """``h * ∫_lo^hi ds / sqrt(h² + s²)`` (0 where h == 0 or the piece is empty)."""
    pos = (h > 0) & (hi > lo)
    hs = np.where(pos, h, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        v = hs * (np.arcsinh(hi / hs) - np.arcsinh(lo / hs))
    return np.where(pos, v, 0.0)


def _stable(s, rad, hd, half):
    return half_chord_sq_minus(rad, hd, s) / (rad + np.sqrt(hd * hd + s * s))


@dataclass(frozen=True)
class LinearProfile:
    """Density ``w (r - d)`` inside the zone (the paper's ``V(r, x) = r - x``); see the module."""

    name: str = "linear"
    is_step: bool = False
    concave_on_chords: bool = True
    params: tuple[str, ...] = ()

    def density(self, d: Any, r: Any, w: Any = 1.0) -> Any:
        d, r, w = (np.asarray(v, dtype=float) for v in (d, r, w))
        return finish(np.where(d < r, w * (r - d), 0.0))

    def smoothed_density(self, ca: Any, d2: Any, r: Any, w: Any, kappa: Any) -> Any:
        """``w softplus_delta(r - d~)``, ``softplus_delta(z) = delta log(1 + e^{z/delta})``."""
        delta = kappa * r
        d = ca.sqrt(d2 + delta ** 2)
        z = r - d
        return w * (ca.fmax(z, 0) + delta * ca.log1p(ca.exp(-ca.fabs(z) / delta)))

    def line_integral(self, r: Any, h: Any, s0: Any = None, s1: Any = None,
                      w: Any = 1.0) -> Any:
        r, h, a, lo, hi, active, full = prepare_chord(r, h, s0, s1)
        out = np.zeros(r.shape)
        if not np.any(active):
            return weighted(out, w)
        rr, hh, aa, l, u = r[active], h[active], a[active], lo[active], hi[active]
        pos = hh > 0
        safe_h = np.where(pos, hh, 1.0)

        def anti(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            root = np.sqrt(hh * hh + s * s)
            with np.errstate(over="ignore", invalid="ignore"):
                ash = hh * hh * np.arcsinh(s / safe_h)
            ash = np.where(pos & np.isfinite(ash), ash, 0.0)
            return rr * s - 0.5 * (s * root + ash), rr * np.abs(s) + 0.5 * (np.abs(s) * root
                                                                             + np.abs(ash))

        vu, mu = anti(u)
        vl, ml = anti(l)
        val = vu - vl
        bad = ~(mu + ml <= COND * np.abs(val))
        if np.any(bad):
            val[bad] = composite_gl(_stable, l[bad], u[bad], rr[bad], hh[bad], aa[bad])
        out[active] = np.maximum(val, 0.0)
        return weighted(out, w)

    def arc_integral(self, r: float, D: float, R: float, psi0: float, psi1: float,
                     w: float = 1.0) -> float:
        """Adaptive Gauss-Legendre of ``(r² - d²)/(r + d)`` (relative error below 1e-12)."""
        return w * arc_quadrature(lambda d2: (r * r - d2) / (r + np.sqrt(d2)), r, D, R,
                                  psi0, psi1)

    def integrand(self, r: Any, h: Any, s: Any) -> Any:
        return np.maximum(r - np.hypot(h, s), 0.0)

    def dh_enclosure(self, r, hl, hu, s0l, s0u, s1l, s1u):
        """``dI/dh = -h ∫ ds / sqrt(h² + s²)`` over the clipped piece: the outermost piece
        (``hl``, ``s0l``, ``s1u``) with factor ``hu`` bounds it below, the innermost above."""
        n_out, lo_out, hi_out, _ = chord_piece(r, hl, s0l, s1u)
        n_in, lo_in, hi_in, _ = chord_piece(r, hu, s0u, s1l)
        return -_hj(hu, lo_out, hi_out), -_hj(hl, lo_in, hi_in)


LINEAR = LinearProfile()
