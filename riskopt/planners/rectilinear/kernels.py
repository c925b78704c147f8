"""The metric kernels of the rectilinear planners: the one place that knows the per-metric
formulas.

A zone's *term* is its exposure along a line at distance ``h`` from its centre, over the piece
``[s0, s1]`` of the line measured from the foot of the perpendicular.  Per metric code
(``_SEG``: Lemma 1's segment area, ``_LIN``: the paper's linear density, ``_CHO``: the chord
length, ``_QUA``: the quadratic density) this module gives

- :func:`_value_kernel`: the closed form of the term (from :mod:`riskopt.exposure`);
- :func:`_phi_kernel`: the integrand at ``s`` (the derivative of the term in ``s1``);
- :func:`_dh_kernel`: an enclosure of the derivative of the term in ``h`` over ranges of ``h``,
  ``s0`` and ``s1``;
- :func:`_is_step`: whether the metric's density is a step (1 inside the disk: chords), whose
  terms are concave on parallel lines;

and :class:`_Terms`, the zones' data with those kernels applied per zone and the interval
enclosures of a term's derivatives that the line families combine with their geometry.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ...exposure import (
    Metric,
    chord_length,
    linear_integral,
    quadratic_integral,
    segment_area,
)
from ...zones import ZoneSet

_SEG, _LIN, _CHO, _QUA = -1, 0, 1, 2
_CLOSED = {_SEG: segment_area, _LIN: linear_integral, _CHO: chord_length, _QUA: quadratic_integral}
_METRIC_CODES = {Metric.SEGMENT: _SEG, Metric.LINEAR: _LIN, Metric.CHORD: _CHO,
                 Metric.QUADRATIC: _QUA}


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


def _is_step(code: Any) -> Any:
    """True where the metric code's density is a step (``chord``: 1 inside the disk, 0 outside);
    ``code`` an int (bool out) or an int array (bool array out)."""
    return code == _CHO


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

