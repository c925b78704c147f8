"""The branch and bound of the rectilinear planners: :func:`_bb1d` over one line parameter (the
paper's event scan, refined), :func:`_bb2d` over the two heights of a general crossing.

The numerical constants below are part of the certificate's arithmetic (rounding allowances,
the tie rule of the package docstring) or guards against runaway searches; they are not tuning
knobs a user needs (the user's knobs are ``tol`` and ``max_evaluations`` of the public
functions), so they stay module constants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .families import _Crossing, _eval_points_2d

_TIE = 1e-12
"""Relative tie tolerance between exposures: two values within ``_TIE * max(1, value)`` are
equal (rounding), and the tie rule decides."""
_ROUND = 1e-12
"""Relative allowance for rounding in the bounds: a cell's bound is lowered by this much of its
exposure (the closed forms are accurate to about 1e-13)."""
_MAX_ROUNDS = 400
"""Most refinement rounds of a search (each round splits every live cell)."""
_MAX_PAIRS = 40_000_000
"""Most (cell, zone) pairs per round: a memory guard (the search stops with ``GAP_LIMIT``)."""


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

