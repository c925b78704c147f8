r"""The quadratic profile: density ``w (r² - d²) / r`` for ``d < r``.

Smooth at the centre, with the same peak ``w r`` as ``linear``.  Along a line the density is the
quadratic ``(a² - s²) / r`` in ``s``, so two-point Gauss-Legendre is exact (full crossing
``4 a³ / (3 r)``); on an arc ``d² = D² + R² - 2 D R cos psi`` integrates in closed form.

Examples
--------
>>> from riskopt.profiles import QUADRATIC
>>> round(float(QUADRATIC.line_integral(3.0, 0.0)), 12), float(QUADRATIC.line_integral(3.0, 4.0))
(12.0, 0.0)
>>> QUADRATIC.density([0.0, 1.0, 2.0], 2.0).tolist()
[2.0, 1.5, 0.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._numerics import arc_inside, chord_piece, finish, prepare_chord, weighted

__all__ = ["QuadraticProfile", "QUADRATIC"]


@dataclass(frozen=True)
class QuadraticProfile:
    """Density ``w (r² - d²) / r`` inside the zone; see the module."""

    name: str = "quadratic"
    is_step: bool = False
    concave_on_chords: bool = True
    params: tuple[str, ...] = ()

    def density(self, d: Any, r: Any, w: Any = 1.0) -> Any:
        d, r, w = (np.asarray(v, dtype=float) for v in (d, r, w))
        return finish(np.where(d < r, w * (r - d) * (r + d) / r, 0.0))

    def smoothed_density(self, ca: Any, d2: Any, r: Any, w: Any, kappa: Any) -> Any:
        """``w softplus_delta(r - d~) (r + d~) / r`` (see :class:`~riskopt.profiles.RiskProfile`)."""
        delta = kappa * r
        d = ca.sqrt(d2 + delta ** 2)
        z = r - d
        val = ca.fmax(z, 0) + delta * ca.log1p(ca.exp(-ca.fabs(z) / delta))
        return w * (val * (r + d) / r)

    def line_integral(self, r: Any, h: Any, s0: Any = None, s1: Any = None,
                      w: Any = 1.0) -> Any:
        r, h, a, lo, hi, active, full = prepare_chord(r, h, s0, s1)
        mid = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        off = half / math.sqrt(3.0)
        x1, x2 = mid - off, mid + off
        val = half * ((a - x1) * (a + x1) + (a - x2) * (a + x2)) / r
        return weighted(np.where(active, np.maximum(val, 0.0), 0.0), w)

    def arc_integral(self, r: float, D: float, R: float, psi0: float, psi1: float,
                     w: float = 1.0) -> float:
        """Closed form: ``R/r ((r² - D² - R²) dpsi + 2 D R (sin psi1 - sin psi0))`` per part."""
        total = 0.0
        for lo, hi in arc_inside(r, D, R, psi0, psi1):
            total += R / r * ((r * r - D * D - R * R) * (hi - lo)
                              + 2 * D * R * (math.sin(hi) - math.sin(lo)))
        return w * max(total, 0.0)

    def integrand(self, r: Any, h: Any, s: Any) -> Any:
        return np.maximum(((r - h) * (r + h) - s * s) / r, 0.0)

    def dh_enclosure(self, r, hl, hu, s0l, s0u, s1l, s1u):
        """``dI/dh = -(2h/r)`` times the clipped piece's length: ``-2 hu/r`` times the outermost
        piece below, ``-2 hl/r`` times the innermost above."""
        n_out, _, _, _ = chord_piece(r, hl, s0l, s1u)
        n_in, _, _, _ = chord_piece(r, hu, s0u, s1l)
        return -2.0 * hu * n_out / r, -2.0 * hl * n_in / r


QUADRATIC = QuadraticProfile()
