"""The a-posteriori optimality certificate of the crossing graph (:func:`_certify`): a proven lower
bound (:func:`_lower_bound`) on ``min over all paths of length + w * exposure`` (each zone with
its own risk profile, paths in the terrain), from per-zone floors (:func:`_zone_floors`) and, with a terrain, the
cross-section bound along each axis (:func:`_slab_floor`).  See the *Notes* of
:func:`~riskopt.planners.safest.safest_path`.
"""

from __future__ import annotations

import math

import numpy as np

from .. import profiles
from .curvilinear_result import CurvilinearResult, _Problem

_SLAB_COLUMNS = 512
"""Strips of the terrain's cross-section bound (see :func:`_slab_floor`)."""
_SLAB_ROWS = 64
"""Extra cuts of a strip's cross-section where a density that is not concave along it (see
:func:`_slab_floor`) is bounded cell by cell."""
_BISECTIONS = 60
"""Bisection steps of the crossing in :func:`_zone_floors` (profiles other than linear)."""
_POLAR_ZONES = 64
"""At most this many zones holding S or T get the :func:`_polar_floor` (the first ones)."""
_SHELLS = 128
"""Cells in the nearest and in the farthest distance to the centre of :func:`_polar_floor`."""


def _zone_floors(pb: _Problem) -> tuple[np.ndarray, np.ndarray]:
    r"""Per zone, a lower bound on the exposure of *every* path from S to T (the zone's own
    profile), and whether the zone contains S or T.

    With ``d(s)`` the distance of the path's point to the zone's centre, ``|d'| <= 1``, so for
    ``Psi(d) = ∫_d^r rho`` (the density's integral along a radius: ``line_integral`` at
    ``h = 0`` from ``d``; ``(r - d)_+^2 / 2`` for the linear profile) the exposure of a piece
    running from ``d0`` to ``d1`` is ``>= |Psi(d0) - Psi(d1)|``.  A path reaching at most
    ``t = max d`` has exposure ``>= A(t) = Psi(d_S) + Psi(d_T) - 2 Psi(t)`` (out to ``t`` and
    back) and ``>= B(t) = rho(t) |ST|`` (the density is nonincreasing, so ``>= rho(t)`` all
    along); ``A`` increases and ``B`` decreases in ``t``, so ``min_t max(A, B)`` over
    ``t >= max(d_S, d_T)`` is a bound.  It is ``|Psi(d_S) - Psi(d_T)| = A(max(d_S, d_T))`` when
    ``A >= B`` there; otherwise, for the linear profile, ``|ST| s*`` at the crossing ``s* = r - t``,
    root of ``s² + |ST| s = Psi(d_S) + Psi(d_T)``, and for the others ``max(A(lo), B(hi))`` on a
    bracket ``[lo, hi]`` of the crossing narrowed by bisection (valid for any bracket, as
    ``A <= A(lo)`` only left of it where ``B >= B(lo) >= B(hi)``, and ``B <= B(hi)`` only right
    of it where ``A >= A(hi) >= A(lo)``; no continuity is needed, so step densities are fine).
    """
    zs = pb.zones
    c, r = zs.centers, zs.radii
    if not len(r):
        return np.zeros(0), np.zeros(0, dtype=bool)
    dS = np.hypot(*(c - pb.S).T)
    dT = np.hypot(*(c - pb.T).T)
    L = float(math.hypot(*(pb.T - pb.S)))
    floor = np.zeros(len(r))
    for prof, where, params in zs.profile_groups():
        if prof is profiles.LINEAR:
            floor[where] = _linear_floor(r[where], dS[where], dT[where], L)
        else:
            floor[where] = _bisect_floor(prof, params, r[where], dS[where], dT[where], L)
    return zs.weights * floor, (dS < r) | (dT < r)


def _linear_floor(r: np.ndarray, dS: np.ndarray, dT: np.ndarray, L: float) -> np.ndarray:
    """:func:`_zone_floors` for the linear profile (closed-form crossing), per unit weight."""
    psS = 0.5 * np.clip(r - dS, 0.0, None) ** 2
    psT = 0.5 * np.clip(r - dT, 0.0, None) ** 2
    s_max = np.clip(r - np.maximum(dS, dT), 0.0, None)
    tot = psS + psT
    s_star = 2 * tot / (L + np.sqrt(L * L + 4 * tot)) if L > 0 else np.sqrt(tot)
    return np.where(s_star < s_max, L * s_star, np.abs(psS - psT))


def _bisect_floor(prof, params: dict, r: np.ndarray, dS: np.ndarray, dT: np.ndarray,
                  L: float) -> np.ndarray:
    """:func:`_zone_floors` for any profile (bisection on the crossing), per unit weight."""
    def psi(d):
        return np.asarray(prof.line_integral(r, 0.0, d, None, **params), dtype=float)

    def big_a(t):
        return pS + pT - 2 * psi(t)

    def big_b(t):
        return np.asarray(prof.density(t, r, 1.0, **params), dtype=float) * L

    pS, pT = psi(dS), psi(dT)
    lo = np.maximum(dS, dT)
    out = np.abs(pS - pT)
    todo = big_a(lo) < big_b(lo)
    if not np.any(todo):
        return out
    hi = np.maximum(r, lo)
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        left = big_a(mid) < big_b(mid)
        lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
    return np.where(todo, np.maximum(big_a(lo), big_b(hi)), out)


def _polar_floor(pb: _Problem, w: float, j: int) -> float:
    r"""A lower bound on ``length + w w_j exposure_j`` of every path from S to T for zone ``j``
    (its own profile): length and exposure bounded *together*, in polar coordinates about the
    zone's centre.  Used for the zones holding S or T, where the separate bounds are loose.

    Proof sketch.  With ``n(d) = 1 + w w_j rho(d)`` (``rho`` the zone's density at distance
    ``d``, nonincreasing, 0 beyond ``r``), the cost is ``J = ∫ n(d) sqrt(d'² + d² θ'²) ds``.
    For ``a² + b² = 1``, ``sqrt(x² + y²) >= a|x| + b|y|`` (Cauchy-Schwarz), so
    ``J >= a R + b Θ`` and, maximising over ``(a, b)``, ``J >= sqrt(R² + Θ²)`` with:

    * ``R = ∫ n(d) |d'| ds``, the total variation of ``N(d) = ∫_0^d n`` along the path.  A path
      whose distance to the centre ranges over ``[u, t]`` (``u <= min(d_S, d_T)``,
      ``t >= max(d_S, d_T)``) visits both ends of that range, so
      ``R >= R(u, t) = 2 (N(t) - N(u)) - |N(d_S) - N(d_T)|``;
    * ``Θ = ∫ n(d) d |θ'| ds >= m(u, t) Δθ``, with ``Δθ`` in ``[0, π]`` the angle S-centre-T
      (the path turns by at least that much about the centre, unless it passes through it,
      and then ``u = 0`` and ``m = 0``) and ``m(u, t)`` a lower bound of ``n(d) d`` on
      ``[u, t]``: on a cell ``[d_a, d_b]``, ``n(d) d >= n(d_b) d_a`` (``n`` nonincreasing).

    ``R`` decreases in ``u`` and increases in ``t``; ``m`` is nondecreasing in ``u`` and
    nonincreasing in ``t``.  So on a cell ``[u_a, u_b] x [t_a, t_b]`` of ``(u, t)``,
    ``J >= sqrt(R(u_b, t_a)² + (m(u_a, t_b) Δθ)²)``; beyond ``t = max(r, t0)`` the path
    gains nothing (``R`` grows, ``m`` stays: ``n(d) d = d >= r`` there).  The bound is the
    smallest over ``_SHELLS`` x ``_SHELLS`` cells: no continuity is needed (steps are fine).
    It charges a path that stays inside the zone for the density it crosses and one that goes
    round outside for the length it adds, which the separate floors do not.
    """
    zs = pb.zones
    c, r, wj = zs.centers[j], float(zs.radii[j]), float(zs.weights[j])
    prof, _, params = next(iter(zs.profile_groups(np.array([j]))))
    vS, vT = pb.S - c, pb.T - c
    dS, dT = float(math.hypot(*vS)), float(math.hypot(*vT))
    if dS == 0 or dT == 0:
        dtheta = 0.0
    else:
        cosang = float(np.dot(vS, vT)) / (dS * dT)
        dtheta = math.acos(min(1.0, max(-1.0, cosang)))
    lo, hi = min(dS, dT), max(max(dS, dT), r)
    W = w * wj
    kw = {k: float(np.asarray(v, dtype=float).reshape(-1)[0]) for k, v in params.items()}

    def n_of(d):
        d = np.asarray(d, dtype=float)
        return 1.0 + W * np.asarray(prof.density(d, np.full(d.shape, r), 1.0, **kw), dtype=float)

    def big_n(d):   # N(d) = d + W (Psi(0) - Psi(d)), Psi(d) = ∫_d^r rho
        d = np.asarray(d, dtype=float)
        rr = np.full(d.shape, r)
        psi0 = np.asarray(prof.line_integral(rr, 0.0, np.zeros(d.shape), None, **kw), dtype=float)
        psid = np.asarray(prof.line_integral(rr, 0.0, d, None, **kw), dtype=float)
        return d + W * (psi0 - psid)

    us = np.linspace(0.0, lo, _SHELLS + 1)
    ts = np.linspace(max(dS, dT), hi, _SHELLS + 1)
    # m on a fine grid of distances covering [0, hi]: cell k bounds n(d) d by n(e_{k+1}) e_k
    edges = np.union1d(us, ts)
    cell = n_of(edges[1:]) * edges[:-1]
    # m(u_a, t_b) = min over the cells covering [u_a, t_b] (a running minimum from u_a's cell)
    ia = np.searchsorted(edges, us[:-1])                   # first cell at u_a
    ib = np.searchsorted(edges, ts[1:]) - 1                # last cell below t_b
    best = math.inf
    jump = abs(float(big_n(np.array([dS]))[0] - big_n(np.array([dT]))[0]))
    n_t = big_n(ts[:-1])                                   # at t_a
    n_u = big_n(us[1:])                                    # at u_b
    for a_i in range(_SHELLS):
        lo_cell = int(ia[a_i])
        # min over cells lo_cell..ib[b]: running minimum from lo_cell
        run = np.minimum.accumulate(cell[lo_cell:])
        m = run[np.clip(ib - lo_cell, 0, len(run) - 1)]
        R = np.maximum(2.0 * (n_t - n_u[a_i]) - jump, 0.0)
        best = min(best, float(np.min(np.hypot(R, m * dtheta))))
    return best

def _slab_floor(pb: _Problem, axis: int, keep: np.ndarray) -> float:
    r"""``∫ m(x) dx`` over the strip between S and T along ``axis`` (0: x), a lower bound with
    ``m(x)`` the smallest density (zones ``keep``, each its own profile) on the terrain's
    cross-section at ``x``.

    Per column ``[x0, x1]`` (``_SLAB_COLUMNS`` of them), a zone's density at ``(x, y)`` is at least
    ``rho(hypot(a, y - c_y))`` with ``a = max(|x0 - c_x|, |x1 - c_x|)`` (``rho`` nonincreasing).
    Cut the cross-section at the ends of these terms' chords: on each cell every term is
    either 0 or inside its chord.  A term of a profile with ``concave_on_chords`` is concave there, so
    their sum's minimum over the cell is at one of its ends (for linear zones only this is the
    exact minimum over ``y`` at those points, no sampling in ``y``); any other term (a gaussian)
    is at least its value at the cell's end farthest from ``c_y``, and the cross-section is
    cut ``_SLAB_ROWS`` more times where such terms are, so that this is tight to first order.
    """
    tr = pb.terrain
    zs = pb.zones
    lo_hi = ((tr.x_min, tr.x_max), (tr.y_min, tr.y_max))
    lo, hi = sorted((float(pb.S[axis]), float(pb.T[axis])))
    ylo, yhi = lo_hi[1 - axis]
    if hi <= lo or not np.any(keep):
        return 0.0
    xs = np.linspace(lo, hi, _SLAB_COLUMNS + 1)
    boxes = np.zeros((_SLAB_COLUMNS, 4))
    boxes[:, axis], boxes[:, 2 + axis] = xs[:-1], xs[1:]
    boxes[:, 1 - axis], boxes[:, 3 - axis] = ylo, yhi
    col, zi = zs.query_boxes(boxes)          # circle zones only: tree index = zone index
    ok = keep[zi]
    col, zi = col[ok], zi[ok]
    cx, cy = zs.centers[zi, axis], zs.centers[zi, 1 - axis]
    a = np.maximum(np.abs(xs[col] - cx), np.abs(xs[col + 1] - cx))
    live = a < zs.radii[zi]
    col, zi, cy, a = col[live], zi[live], cy[live], a[live]
    if not col.size:
        return 0.0
    order = np.argsort(col, kind="stable")
    col, zi, cy, a = col[order], zi[order], cy[order], a[order]
    r, w = zs.radii[zi], zs.weights[zi]
    half = np.sqrt((r - a) * (r + a))
    starts = np.searchsorted(col, np.arange(_SLAB_COLUMNS), side="left")
    ends = np.searchsorted(col, np.arange(_SLAB_COLUMNS), side="right")
    groups = list(zs.profile_groups(zi))
    linear = len(groups) == 1 and groups[0][0] is profiles.LINEAR
    m = np.zeros(_SLAB_COLUMNS)
    for i in np.flatnonzero(ends > starts).tolist():
        sl = slice(starts[i], ends[i])
        yb = np.concatenate([[ylo, yhi], np.clip(cy[sl] - half[sl], ylo, yhi),
                             np.clip(cy[sl] + half[sl], ylo, yhi)])
        if linear:
            dens = w[sl][None, :] * np.clip(r[sl][None, :] - np.hypot(a[sl][None, :],
                                                                        yb[:, None] - cy[sl][None, :]),
                                            0.0, None)
            m[i] = float(dens.sum(axis=1).min())
        else:
            m[i] = _column_min(zs, zi[sl], a[sl], cy[sl], half[sl], yb, ylo, yhi)
    return float(np.dot(m, np.diff(xs)))


def _column_min(zs, zi: np.ndarray, a: np.ndarray, cy: np.ndarray, half: np.ndarray,
                yb: np.ndarray, ylo: float, yhi: float) -> float:
    """A lower bound on ``min_y sum_j rho_j(hypot(a_j, y - cy_j))`` over ``[ylo, yhi]`` for
    zones of any profiles, cell by cell (see :func:`_slab_floor`)."""
    r, w = zs.radii[zi], zs.weights[zi]
    concave = np.zeros(len(zi), dtype=bool)
    groups = list(zs.profile_groups(zi))
    for prof, where, _ in groups:
        concave[where] = prof.concave_on_chords
    if not np.all(concave):
        yb = np.concatenate([yb, np.linspace(ylo, yhi, _SLAB_ROWS + 1)])
    yb = np.unique(yb)
    y0, y1 = yb[:-1], yb[1:]
    if not y0.size:
        y0 = y1 = yb
    rel0, rel1 = y0[:, None] - cy[None, :], y1[:, None] - cy[None, :]
    inside = np.abs(0.5 * (rel0 + rel1)) < half[None, :]          # (cells, terms)
    far = np.maximum(np.abs(rel0), np.abs(rel1))
    v0, v1, vf = (np.zeros(inside.shape) for _ in range(3))
    for prof, where, params in groups:
        kw = {name: v[None, :] for name, v in params.items()}
        rr, ww, aa = r[where][None, :], w[where][None, :], a[where][None, :]
        for out, dy in ((v0, rel0), (v1, rel1), (vf, far)):
            out[:, where] = prof.density(np.hypot(aa, dy[:, where]), rr, ww, **kw)
    v0 = np.where(inside & concave[None, :], v0, 0.0)
    v1 = np.where(inside & concave[None, :], v1, 0.0)
    rest = np.where(inside & ~concave[None, :], vf, 0.0).sum(axis=1)
    return float(np.min(np.minimum(v0.sum(axis=1), v1.sum(axis=1)) + rest))


def _lower_bound(pb: _Problem, w: float) -> float:
    r"""A proven lower bound on ``min over all paths of length + w * exposure`` (each zone's
    own profile, paths in the terrain): the largest of

    * ``|ST| + w sum_j F_j`` with ``F_j`` from :func:`_zone_floors`;
    * for each zone ``j`` holding S or T, ``G_j + w sum_{i != j} F_i`` with ``G_j`` the
      joint length-and-exposure floor of :func:`_polar_floor` (valid: ``length + w sum_i
      exposure_i >= (length + w exposure_j) + w sum_{i != j} F_i``; the length is counted once,
      so only one zone can take it);
    * with a terrain, per axis: ``|S_x - T_x| + w ∫ m(x) dx + w sum_{j in A} F_j`` (``m`` from
      :func:`_slab_floor` without the zones ``A`` that contain S or T), and the same with every
      zone in ``m`` and no ``F_j``.  (``phi(x)``, ``phi' = 1 + w m(x)``, has gradient at most
      ``1 + w`` density in the terrain, so ``∫ (1 + w ρ) ds >= phi(T_x) - phi(S_x)``.)
    """
    if "floors" not in pb.cache:
        F, in_st = _zone_floors(pb)
        slabs = []
        if pb.terrain is not None and len(F):
            for axis in (0, 1):
                d = abs(float(pb.T[axis] - pb.S[axis]))
                slabs.append((d, _slab_floor(pb, axis, np.ones(len(F), dtype=bool)), 0.0))
                if np.any(in_st):
                    slabs.append((d, _slab_floor(pb, axis, ~in_st), math.fsum(F[in_st].tolist())))
        held = [(int(j), float(F[j])) for j in np.flatnonzero(in_st)[:_POLAR_ZONES]]
        pb.cache["floors"] = (math.fsum(F.tolist()), slabs, held)
    f_all, slabs, held = pb.cache["floors"]
    L = float(math.hypot(*(pb.T - pb.S)))
    # deflated by 1e-12: for a radial exit the polar floor equals the cost, and its rounding
    # (different arithmetic from the path's) must not put it above
    joint = [(_polar_floor(pb, w, j) + w * (f_all - fj)) * (1 - 1e-12) for j, fj in held]
    return max([L + w * f_all] + joint + [d + w * (m + f) for d, m, f in slabs])


def _certify(res: CurvilinearResult, pb: _Problem, w: float) -> CurvilinearResult:
    lb = _lower_bound(pb, w)
    cost = res.cost(w)
    res.stats.update({"cost": cost, "lower_bound": lb, "gap": max(cost - lb, 0.0),
                      "relative_gap": max(cost - lb, 0.0) / cost if cost > 0 else 0.0})
    return res
