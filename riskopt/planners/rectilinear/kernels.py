"""The per-zone kernels of the rectilinear planners: which density each zone's term integrates,
and the interval enclosures of a term's derivatives that the line families combine with their
geometry.

A zone's *term* is its exposure along a line at distance ``h`` from its centre, over the piece
``[s0, s1]`` of the line measured from the foot of the perpendicular.  The formulas live in the
risk profiles (:mod:`riskopt.profiles`): the metrics ``linear``, ``chord`` and ``quadratic``
apply the profiles ``linear``, ``uniform`` and ``quadratic`` to every zone, and ``profile`` each
zone's own (with its parameters, e.g. a gaussian's ``sigma``).  Each kernel gives

- ``line_integral``: the closed form of the term per unit weight;
- ``integrand``: the density at ``s`` (the derivative of the term in ``s1``, minus that in
  ``s0``);
- ``dh_enclosure``: an enclosure of the derivative of the term in ``h`` over ranges of ``h``,
  ``s0`` and ``s1``;
- ``is_step``: whether the density jumps at the boundary (the term then has a square-root
  singularity at the tangent lines, whose parameters are split points).

Only ``segment`` (Lemma 1's area, not a density) has its own kernel here, :data:`_SEGMENT`.
The concavity shortcuts of the families hold for *chords* only (density 1 inside the disk: the
term is the length of a section of a convex set), told by :meth:`_Terms.chords`; a step density
that is not constant (``gaussian``) is a step but not a chord.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...exposure import METRIC_PROFILES, Metric, segment_area
from ...profiles._numerics import chord_piece
from ...zones import ZoneSet


class _SegmentKernel:
    """Lemma 1's circular-segment area as a kernel (per unit weight): ``d/dh`` of the area is
    minus the traversed chord length, and its derivative in ``s1`` is the half-height
    ``sqrt(r² - s²) - h`` of the segment at ``s``."""

    name = "segment"
    is_step = False
    params: tuple[str, ...] = ()

    def line_integral(self, r, h, s0=None, s1=None):
        return segment_area(r, h, s0, s1)

    def integrand(self, r, h, s):
        return np.maximum(np.sqrt(np.clip((r - s) * (r + s), 0.0, None)) - h, 0.0)

    def dh_enclosure(self, r, hl, hu, s0l, s0u, s1l, s1u):
        n_out = chord_piece(r, hl, s0l, s1u)[0]
        n_in = chord_piece(r, hu, s0u, s1l)[0]
        return -n_out, -n_in


_SEGMENT = _SegmentKernel()
_CHORD = METRIC_PROFILES[Metric.CHORD]
_METRIC_KERNEL = {Metric.SEGMENT: _SEGMENT, **METRIC_PROFILES}
"""The kernel a fixed metric applies to every zone (``profile``: each zone's own profile)."""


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
    """Circle zones relevant to a terrain, as arrays, with the kernel of each zone.

    ``kinds`` are the distinct kernels; ``kind`` is the index of every zone's kernel, an int
    when all zones share one (the fast path), else an int array; ``par`` holds the per-zone
    profile parameters (e.g. ``sigma``) by name.
    """

    def __init__(self, zs: ZoneSet, metric: Metric):
        ids = np.arange(len(zs.radii))
        self.ids = ids
        self.px = zs.centers[ids, 0].copy()
        self.py = zs.centers[ids, 1].copy()
        self.r = zs.radii[ids].copy()
        self.w = zs.weights[ids].copy()
        self.par: dict[str, np.ndarray] = {}
        if metric is Metric.PROFILE:
            groups = list(zs.profile_groups(ids))
            self.kinds = tuple(prof for prof, _, _ in groups)
            kind = np.zeros(len(ids), dtype=int)
            for i, (_, where, params) in enumerate(groups):
                kind[where] = i
                for name, vals in params.items():
                    self.par.setdefault(name, np.full(len(ids), np.nan))[where] = vals
            self.kind: Any = 0 if len(groups) == 1 else kind
        else:
            self.kinds = (_METRIC_KERNEL[metric],)
            self.kind = 0
        self._step = np.array([k.is_step for k in self.kinds], dtype=bool)
        self._chord = np.array([k is _CHORD for k in self.kinds], dtype=bool)

    def __len__(self) -> int:
        return len(self.r)

    @property
    def single(self) -> bool:
        """Whether every zone has the same kernel."""
        return isinstance(self.kind, int)

    def subset(self, keep: np.ndarray) -> _Terms:
        """The terms where ``keep`` is True."""
        out = _Terms.__new__(_Terms)
        out.ids = self.ids[keep]
        for name in ("px", "py", "r", "w"):
            setattr(out, name, getattr(self, name)[keep])
        out.kinds, out._step, out._chord = self.kinds, self._step, self._chord
        out.kind = self.kind if self.single else self.kind[keep]
        out.par = {name: v[keep] for name, v in self.par.items()}
        return out

    def _flag(self, flags: np.ndarray, z: Any) -> Any:
        if self.single:
            return bool(flags[self.kind])
        return flags[self.kind if z is None else self.kind[z]]

    def steps(self, z: Any = None) -> Any:
        """Whether the density of zones ``z`` (default all) is a step: a bool when all zones
        share one kernel, else a bool array."""
        return self._flag(self._step, z)

    def chords(self, z: Any = None) -> Any:
        """Whether the terms of zones ``z`` are chord lengths (density 1 inside the disk), the
        only terms the concavity shortcuts apply to; a bool or a bool array as :meth:`steps`."""
        return self._flag(self._chord, z)

    def _apply(self, method: str, z: np.ndarray, *arrays: np.ndarray) -> Any:
        """``kernel.method(*arrays, **params)`` per kernel over zones ``z`` (the arrays aligned
        with ``z``); a tuple result (an enclosure) comes back as a tuple of arrays."""
        if self.single:
            k = self.kinds[self.kind]
            return getattr(k, method)(*arrays, **{p: self.par[p][z] for p in k.params})
        n = len(z)
        kind = self.kind[z]
        out = None
        for i in np.unique(kind):
            m = kind == i
            k = self.kinds[i]
            res = getattr(k, method)(*(a[m] for a in arrays),
                                     **{p: self.par[p][z[m]] for p in k.params})
            parts = res if isinstance(res, tuple) else (res,)
            if out is None:
                out = tuple(np.zeros(n) for _ in parts)
            for o, v in zip(out, parts):
                o[m] = v
        if out is None:
            out = (np.zeros(n),)
        return out if len(out) > 1 else out[0]

    def _unit(self, z, h, s0, s1):
        r = self.r[z]
        return np.asarray(self._apply("line_integral", z, r, h, s0, s1),
                          dtype=float).reshape(np.shape(r))

    def value(self, z, h, s0, s1):
        """Weighted exposure of pieces ``[s0, s1]`` at distance ``h`` from zones ``z``."""
        if len(z) == 0:
            return np.zeros(0)
        return self.w[z] * self._unit(z, h, s0, s1)

    def enclose(self, z, dl, du, s0l, s0u, s1l, s1u, derivs):
        """Per-term lower bound and derivative enclosures over a cell of lines.

        ``derivs``: list over parameters of ``(dd, ds)``: ``dd`` the interval pair of the
        derivative of the signed distance, ``ds(mask)`` a function giving the interval pairs of the
        derivatives of the piece's ends for the pairs ``mask`` (None when the piece does not
        move).  Returns ``lbt, [(g_lo, g_hi), ...]``.

        The lower bound is the term at the largest ``h`` on the piece common to every line of
        the cell, and the integrand's range at an end is its values at the extreme ``(h, |s|)``:
        both use only that the density is nonincreasing in the distance (every profile's is).
        """
        n = len(z)
        r = self.r[z]
        w = self.w[z]
        hl, hu = _abs_range(dl, du)
        ok = s1l > s0u
        if n == 0:
            return np.zeros(0), [(np.zeros(0), np.zeros(0)) for _ in derivs]
        lbt = w * np.where(ok, self._unit(z, hu, s0u, np.maximum(s1l, s0u)), 0.0)
        ghl, ghh = self._apply("dh_enclosure", z, r, hl, hu, s0l, s0u, s1l, s1u)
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
                zm, rm, hlm, hum = z[mask], r[mask], hl[mask], hu[mask]

                def phi(h, sv):
                    return self._apply("integrand", zm, rm, h, sv)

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
