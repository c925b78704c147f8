r"""The uniform profile: density ``w`` inside the zone, a step at ``d = r``.

Its line integral is the length of the piece inside the open disk (``2 sqrt(r² - h²)`` for a
full crossing) -- time or distance spent in the zone; on an arc, ``R`` times the angle inside
(exact).  The integral's derivative in ``h`` comes only from the chord's ends:
``-(h / a)`` per end inside the piece, unbounded at a tangent line.

Examples
--------
>>> from riskopt.profiles import UNIFORM
>>> float(UNIFORM.line_integral(5.0, 3.0)), float(UNIFORM.line_integral(5.0, 3.0, 0.0, 10.0))
(8.0, 4.0)
>>> UNIFORM.density([0.0, 2.0, 3.0], 2.0, 0.5).tolist()
[0.5, 0.0, 0.0]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._numerics import arc_inside, chord_piece, finish, prepare_chord, weighted

__all__ = ["UniformProfile", "UNIFORM", "chord_dh_enclosure"]


def chord_dh_enclosure(r, hl, hu, s0l, s0u, s1l, s1u):
    """Enclosure of ``d/dh`` of the chord length inside ``[s0, s1]`` over a cell.

    ``d|I|/dh = -(h/a)`` times the number of chord ends inside the piece: at least ``-hu/a(hu)``
    per end that can be inside for some line of the cell, at most ``-hl/a(hl)`` per end inside for
    every line of it (the chord must exist for all of them).
    """
    n_out, lo_out, hi_out, a_l = chord_piece(r, hl, s0l, s1u)
    n_in, lo_in, hi_in, a_u = chord_piece(r, hu, s0u, s1l)
    ends = (((a_l > s0l) & (a_u < s1u)).astype(float)
            + ((-a_u > s0l) & (-a_l < s1u)).astype(float))
    ends = np.where(n_out > 0, ends, 0.0)
    sure = (((a_u > s0u) & (a_l < s1l)).astype(float)
            + ((-a_l > s0u) & (-a_u < s1l)).astype(float))
    sure = np.where(a_u > 0, sure, 0.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lo = np.where(ends > 0, -ends * hu / a_u, 0.0)
        hi = np.where(sure > 0, -sure * hl / np.where(a_l > 0, a_l, 1.0), 0.0)
    lo = np.where(np.isnan(lo) | (lo < -1e100), -np.inf, lo)   # not usefully Lipschitz
    return lo, np.minimum(hi, 0.0)


def logistic_step(ca: Any, d2: Any, r: Any, kappa: Any) -> Any:
    """``(1 + tanh((r - d~) / (2 delta))) / 2``, the NLP's smooth step (``delta = kappa r``)."""
    delta = kappa * r
    d = ca.sqrt(d2 + delta ** 2)
    return 0.5 * (1 + ca.tanh((r - d) / (2 * delta)))


@dataclass(frozen=True)
class UniformProfile:
    """Density ``w`` inside the zone (a step at the boundary); see the module."""

    name: str = "uniform"
    is_step: bool = True
    concave_on_chords: bool = True
    params: tuple[str, ...] = ()

    def density(self, d: Any, r: Any, w: Any = 1.0) -> Any:
        d, r, w = (np.asarray(v, dtype=float) for v in (d, r, w))
        return finish(np.where(d < r, w, 0.0))

    def smoothed_density(self, ca: Any, d2: Any, r: Any, w: Any, kappa: Any) -> Any:
        """``w`` times the logistic step :func:`logistic_step`."""
        return w * logistic_step(ca, d2, r, kappa)

    def line_integral(self, r: Any, h: Any, s0: Any = None, s1: Any = None,
                      w: Any = 1.0) -> Any:
        r, h, a, lo, hi, active, full = prepare_chord(r, h, s0, s1)
        return weighted(np.where(active, hi - lo, 0.0), w)

    def arc_integral(self, r: float, D: float, R: float, psi0: float, psi1: float,
                     w: float = 1.0) -> float:
        """``w R`` times the angle inside the disk (closed form)."""
        return w * sum(R * (hi - lo) for lo, hi in arc_inside(r, D, R, psi0, psi1))

    def integrand(self, r: Any, h: Any, s: Any) -> Any:
        return np.asarray((h * h + s * s) < r * r).astype(float)

    def dh_enclosure(self, r, hl, hu, s0l, s0u, s1l, s1u):
        """See :func:`chord_dh_enclosure`."""
        return chord_dh_enclosure(r, hl, hu, s0l, s0u, s1l, s1u)


UNIFORM = UniformProfile()
