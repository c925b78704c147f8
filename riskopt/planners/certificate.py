"""The a-posteriori optimality certificate of the crossing graph (:func:`_certify`): a proven lower
bound (:func:`_lower_bound`) on ``min over all paths of length + w * exposure`` (linear metric,
paths in the terrain), from per-zone floors (:func:`_zone_floors`) and, with a terrain, the
cross-section bound along each axis (:func:`_slab_floor`).  See the *Notes* of
:func:`~riskopt.planners.safest.safest_path`.
"""

from __future__ import annotations

import math

import numpy as np

from .curvilinear_result import CurvilinearResult, _Problem

_SLAB_COLUMNS = 512
"""Strips of the terrain's cross-section bound (see :func:`_slab_floor`)."""


def _zone_floors(pb: _Problem) -> tuple[np.ndarray, np.ndarray]:
    r"""Per zone, a lower bound on the linear exposure of *every* path from S to T, and whether
    the zone contains S or T.

    With ``d(s)`` the distance of the path's point to the zone's centre, ``|d'| <= 1``, so for
    ``Psi(d) = (r - d)_+^2 / 2`` (``-Psi' = (r - d)_+`` the density) the exposure of a piece
    running from ``d0`` to ``d1`` is ``>= |Psi(d0) - Psi(d1)|``.  A path reaching at most
    ``t = max d`` has exposure ``>= A(t) = Psi(d_S) + Psi(d_T) - 2 Psi(t)`` (out to ``t`` and
    back) and ``>= B(t) = (r - t) |ST|`` (density ``>= r - t`` all along); ``A`` increases and
    ``B`` decreases in ``t``, so ``min_t max(A, B)`` over ``t in [max(d_S, d_T), r]`` is a bound:
    ``|ST| s*`` at the crossing ``s* = r - t``, root of ``s² + |ST| s = Psi(d_S) + Psi(d_T)``,
    or ``|Psi(d_S) - Psi(d_T)|`` when the crossing lies beyond ``t = max(d_S, d_T)``.
    """
    zs = pb.zones
    c, r = zs.centers, zs.radii
    if not len(r):
        return np.zeros(0), np.zeros(0, dtype=bool)
    dS = np.hypot(*(c - pb.S).T)
    dT = np.hypot(*(c - pb.T).T)
    psS = 0.5 * np.clip(r - dS, 0.0, None) ** 2
    psT = 0.5 * np.clip(r - dT, 0.0, None) ** 2
    L = float(math.hypot(*(pb.T - pb.S)))
    s_max = np.clip(r - np.maximum(dS, dT), 0.0, None)
    tot = psS + psT
    s_star = 2 * tot / (L + np.sqrt(L * L + 4 * tot)) if L > 0 else np.sqrt(tot)
    floor = np.where(s_star < s_max, L * s_star, np.abs(psS - psT))
    return zs.weights * floor, (dS < r) | (dT < r)


def _slab_floor(pb: _Problem, axis: int, keep: np.ndarray) -> float:
    r"""``∫ m(x) dx`` over the strip between S and T along ``axis`` (0: x), a lower bound with
    ``m(x)`` the smallest linear density (zones ``keep``) on the terrain's cross-section at ``x``.

    Per column ``[x0, x1]`` (``_SLAB_COLUMNS`` of them), a zone's density at ``(x, y)`` is at least
    ``w (r - hypot(a, y - c_y))_+`` with ``a = max(|x0 - c_x|, |x1 - c_x|)``; the sum of these over
    the zones is concave between the points where a term vanishes, so its minimum over
    ``y in [y_min, y_max]`` is at one of those points or an end: exact, no sampling in ``y``.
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
    r, w = zs.radii[zi], zs.weights[zi]
    live = a < r
    col, cy, a, r, w = col[live], cy[live], a[live], r[live], w[live]
    if not col.size:
        return 0.0
    half = np.sqrt((r - a) * (r + a))
    order = np.argsort(col, kind="stable")
    col, cy, a, r, w, half = col[order], cy[order], a[order], r[order], w[order], half[order]
    starts = np.searchsorted(col, np.arange(_SLAB_COLUMNS), side="left")
    ends = np.searchsorted(col, np.arange(_SLAB_COLUMNS), side="right")
    m = np.zeros(_SLAB_COLUMNS)
    full = np.flatnonzero(ends > starts)
    for i in full.tolist():
        sl = slice(starts[i], ends[i])
        yb = np.concatenate([[ylo, yhi], np.clip(cy[sl] - half[sl], ylo, yhi),
                             np.clip(cy[sl] + half[sl], ylo, yhi)])
        dens = w[sl][None, :] * np.clip(r[sl][None, :] - np.hypot(a[sl][None, :],
                                                                    yb[:, None] - cy[sl][None, :]),
                                        0.0, None)
        m[i] = float(dens.sum(axis=1).min())
    return float(np.dot(m, np.diff(xs)))


def _lower_bound(pb: _Problem, w: float) -> float:
    r"""A proven lower bound on ``min over all paths of length + w * exposure`` (linear metric,
    paths in the terrain): the largest of

    * ``|ST| + w sum_j F_j`` with ``F_j`` from :func:`_zone_floors`;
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
        pb.cache["floors"] = (math.fsum(F.tolist()), slabs)
    f_all, slabs = pb.cache["floors"]
    L = float(math.hypot(*(pb.T - pb.S)))
    return max([L + w * f_all] + [d + w * (m + f) for d, m, f in slabs])


def _certify(res: CurvilinearResult, pb: _Problem, w: float) -> CurvilinearResult:
    lb = _lower_bound(pb, w)
    cost = res.cost(w)
    res.stats.update({"cost": cost, "lower_bound": lb, "gap": max(cost - lb, 0.0),
                      "relative_gap": max(cost - lb, 0.0) / cost if cost > 0 else 0.0})
    return res
