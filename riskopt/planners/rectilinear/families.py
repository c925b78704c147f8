"""The three families of lines the rectilinear planners search, with their exact values and their
bounds on a cell of parameters.

- :class:`_Parallel`: lines ``y = c + m (x - x0)`` of a fixed slope (:func:`best_offset`, the
  directions of :func:`best_crossing`), parameter ``c``;
- :class:`_Ray`: segments from a fixed start to ``(x_max, y)`` (:func:`best_ray`), parameter
  ``y``;
- :class:`_Crossing`: segments from ``(x_min, y_in)`` to ``(x_max, y_out)``
  (:func:`best_crossing`), parameters ``(y_in, y_out)``.

Each gives ``values`` (exact exposure of given (line, zone) pairs) and ``enclose`` (per pair, a
lower bound and an enclosure of the derivative over a cell, see the package's *Algorithm*
notes); :func:`_eval_points_1d` and :func:`_eval_points_2d` sum a family's exposure over all
its zones at given parameters.
"""

from __future__ import annotations

import math

import numpy as np

from ...geometry import Rectangle
from .kernels import _abs_range, _imul, _Terms
from .shadows import _pad, _parallel_shadows, _ray_shadows, _XBins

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
        # kinks (line through the centre) and, for step densities, the shadow ends (tangent
        # lines, where a step's term has a square-root singularity)
        kink = terms.py - relx * (self.uy / self.ux)
        if terms.single and terms.steps():
            self.breaks = np.column_stack([kink, self.lo_sh, self.hi_sh])
        elif terms.single:
            self.breaks = kink[:, None]
        else:
            step = terms.steps()
            self.breaks = np.column_stack([kink, np.where(step, self.lo_sh, np.nan),
                                           np.where(step, self.hi_sh, np.nan)])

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
        concave = self.t.chords(z) & (tl > 0) & (tu > 0)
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
        if not terms.single or terms.steps():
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
        chord = self.t.chords(z)
        deficit = np.zeros(n)
        if self.t.single and not chord:
            concave = np.zeros(n, dtype=bool)
        else:
            lim = self.wp * math.sqrt(0.5)
            flat = (np.abs(cl - self.sy) <= lim) & (np.abs(cu - self.sy) <= lim)
            concave = chord & self.full[z] & flat[pc] & (tl > 0) & (tu > 0)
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

