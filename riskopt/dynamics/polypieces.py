r"""Polynomial pieces of a curve: evaluation, products, real roots on ``[0, 1]``, splitting.

The pieces are rows of ascending coefficients in a local parameter ``u in [0, 1]`` (a
trajectory interval's ``(t - t_i) / h_i``).  :func:`hermite_pieces` builds the cubic Hermite
pieces of a :class:`~riskopt.dynamics.trajectory.Trajectory`; :func:`real_roots01` finds the
real roots of many polynomials at once (companion-matrix eigenvalues, batched per degree,
then Newton polish), which :mod:`~riskopt.dynamics.exact_risk` uses to split pieces at zone
boundaries.

Examples
--------
>>> import numpy as np
>>> c = np.array([[0.25, -1.0, 1.0]])              # (u - 1/2)²: a double root (a tangency)
>>> row, u, step = real_roots01(c)
>>> row.tolist(), np.round(u, 6).tolist()
([0, 0], [0.5, 0.5])
>>> coef, h = hermite_pieces([0.0, 2.0], [[0.0], [2.0]], [[1.0], [1.0]])   # p(t) = t
>>> coef[0, :, 0].tolist(), h.tolist()
([0.0, 2.0, 0.0, 0.0], [2.0])
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["horner_rows", "derivative", "multiply", "real_roots01", "taylor_shift",
           "hermite_pieces", "split_pieces", "bernstein_range", "bernstein_boxes"]


def horner_rows(c: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Rows of ascending coefficients c (P, K+1) at u (P, Q) (or (P,)) -> same shape as u."""
    col = u.ndim == 2
    out = c[:, -1][:, None] if col else c[:, -1].copy()
    for k in range(c.shape[1] - 2, -1, -1):
        out = out * u + (c[:, k][:, None] if col else c[:, k])
    return out if col else np.asarray(out)


def derivative(c: np.ndarray) -> np.ndarray:
    """Derivative of ascending coefficient rows (..., K+1) -> (..., K) (K >= 1)."""
    k = np.arange(1, c.shape[-1], dtype=float)
    return c[..., 1:] * k


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products of coefficient rows: (P, n+1) x (P, m+1) -> (P, n+m+1)."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i:i + b.shape[1]] += a[:, i:i + 1] * b
    return out


def real_roots01(c: np.ndarray, imag_tol: float = 1e-6, newton_steps: int = 4
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real roots in ``[0, 1]`` of the polynomials with ascending coefficient rows c (P, K+1).

    Leading coefficients at most ``1e-14`` of a row's largest are dropped; the companion
    matrices' eigenvalues (one batch per degree) with an imaginary part at most ``imag_tol``
    (relative, at least absolute) are kept and polished by ``newton_steps`` Newton steps on the
    full polynomial (a step is kept only when it does not increase ``|c(u)|``).

    Returns
    -------
    row : ndarray of int
        The polynomial of each root (a double root appears twice, or once, as its
        eigenvalues come out real or complex).
    u : ndarray
        The roots, clipped to ``[0, 1]``.
    step : ndarray
        The root's uncertainty: the distance over which ``|c|`` stays within its residual plus
        its rounding (``4 eps sum |c_k|``), to first order ``|c / c'|`` or, at a double root,
        second order ``sqrt(2 |c| / |c''|)``, whichever is smaller (at most 1).
    """
    if c.shape[0] == 0 or c.shape[1] < 2:
        z = np.zeros(0)
        return z.astype(int), z, z
    scale = np.max(np.abs(c), axis=1)
    big = np.abs(c) > 1e-14 * scale[:, None]
    deg = c.shape[1] - 1 - np.argmax(big[:, ::-1], axis=1)
    deg[scale == 0] = 0
    rows, us = [], []
    for n in np.unique(deg):
        if n < 1:
            continue
        rr = np.flatnonzero(deg == n)
        cc = c[rr, :n + 1]
        if n == 1:
            ev = (-cc[:, 0] / cc[:, 1])[:, None].astype(complex)
        else:
            comp = np.zeros((len(rr), n, n))
            comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
            comp[:, :, -1] = -cc[:, :n] / cc[:, n:n + 1]
            ev = np.linalg.eigvals(comp)
        re, im = ev.real, ev.imag
        ok = ((np.abs(im) <= imag_tol * np.maximum(1.0, np.abs(re)))
              & (re >= -1e-6) & (re <= 1.0 + 1e-6))
        i, _ = np.nonzero(ok)
        rows.append(rr[i])
        us.append(re[ok])
    if not rows:
        z = np.zeros(0)
        return z.astype(int), z, z
    row = np.concatenate(rows)
    u = np.clip(np.concatenate(us), 0.0, 1.0)
    cr, dr = c[row], derivative(c[row])
    g = horner_rows(cr, u)
    step = np.zeros(len(u))
    for _ in range(newton_steps):
        dg = horner_rows(dr, u)
        step = np.where(dg != 0, g / np.where(dg != 0, dg, 1.0), 0.0)
        un = np.clip(u - step, 0.0, 1.0)
        gn = horner_rows(cr, un)
        better = np.abs(gn) <= np.abs(g)
        u = np.where(better, un, u)
        g = np.where(better, gn, g)
    # the root's uncertainty: where |c| stays within its rounding (and the residual), to first
    # order (|c / c'|) or, at a double root (a tangency), to second order (sqrt(2 |c| / |c''|))
    gam = np.abs(g) + 4.0 * np.finfo(float).eps * np.sum(np.abs(cr), axis=1)
    dg = np.abs(horner_rows(dr, u))
    d2 = np.abs(horner_rows(derivative(dr), u)) if dr.shape[1] > 1 else np.zeros(len(u))
    first = np.where(dg > 0, gam / np.where(dg > 0, dg, 1.0), np.inf)
    second = np.where(d2 > 0, np.sqrt(2.0 * gam / np.where(d2 > 0, d2, 1.0)), np.inf)
    last = np.minimum(np.minimum(first, second), 1.0)
    return row, u, last


def taylor_shift(c: np.ndarray, a: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Coefficients of ``c(a + length v)`` in ``v``: rows c (P, K+1), a and length (P,)."""
    K = c.shape[1] - 1
    out = np.zeros_like(c)
    for j in range(K + 1):
        acc = np.zeros(c.shape[0])
        for k in range(j, K + 1):
            acc = acc + math.comb(k, j) * c[:, k] * a ** (k - j)
        out[:, j] = acc * length ** j
    return out


def hermite_pieces(t: Any, p: Any, v: Any) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Hermite pieces through node positions and velocities, in ``u = (t - t_i)/h_i``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Increasing node times, s.
    p, v : array_like, shape (n, d)
        Node positions (m) and velocities (m/s).

    Returns
    -------
    coef : ndarray, shape (n - 1, 4, d)
        Ascending powers of ``u in [0, 1]`` (m).
    h : ndarray, shape (n - 1,)
        Piece durations, s.
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    v = np.asarray(v, dtype=float)
    h = np.diff(t)
    hh = h[:, None]
    p0, p1, m0, m1 = p[:-1], p[1:], hh * v[:-1], hh * v[1:]
    coef = np.stack([p0, m0, 3.0 * (p1 - p0) - 2.0 * m0 - m1, 2.0 * (p0 - p1) + m0 + m1],
                    axis=1)
    return coef, h


def split_pieces(coef: np.ndarray, h: np.ndarray, cuts: Any
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split pieces at interior points.

    Parameters
    ----------
    coef : ndarray, shape (m, K+1, d)
        Ascending powers of each piece's ``u in [0, 1]``.
    h : ndarray, shape (m,)
        Durations.
    cuts : sequence of (piece, u)
        Cut points, ``0 < u < 1`` (others are ignored).

    Returns
    -------
    coef, h : the sub-pieces, in order
    owner : ndarray of int
        The original piece of each sub-piece.
    """
    m = len(h)
    cuts = np.asarray(cuts, dtype=float).reshape(-1, 2)
    inner = (cuts[:, 1] > 0) & (cuts[:, 1] < 1)
    piece = np.concatenate([np.arange(m), np.arange(m), cuts[inner, 0].astype(int)])
    u = np.concatenate([np.zeros(m), np.ones(m), cuts[inner, 1]])
    order = np.lexsort((u, piece))
    piece, u = piece[order], u[order]
    same = (piece[1:] == piece[:-1]) & (u[1:] > u[:-1])
    owner, a, b = piece[:-1][same], u[:-1][same], u[1:][same]
    K1, d = coef.shape[1], coef.shape[2]
    flat = np.transpose(coef[owner], (0, 2, 1)).reshape(-1, K1)
    shifted = taylor_shift(flat, np.repeat(a, d), np.repeat(b - a, d))
    out = np.transpose(shifted.reshape(len(owner), d, K1), (0, 2, 1))
    return out, h[owner] * (b - a), owner


def bernstein_range(coef: np.ndarray, cols: Any = slice(0, 2)) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (m, c) of the columns ``cols`` of each piece over ``u in [0, 1]``:
    the hull of its Bernstein control points (the curve lies in their convex hull)."""
    K = coef.shape[1] - 1
    conv = np.zeros((K + 1, K + 1))
    for i in range(K + 1):
        for k in range(i + 1):
            conv[i, k] = math.comb(i, k) / math.comb(K, k)
    ctrl = np.einsum("ik,mkd->mid", conv, coef[:, :, cols])
    return ctrl.min(axis=1), ctrl.max(axis=1)


def bernstein_boxes(coef: np.ndarray) -> np.ndarray:
    """(x_min, y_min, x_max, y_max) of each piece: the hull of its Bernstein control points."""
    lo, hi = bernstein_range(coef)
    pad = 1e-9 * (1.0 + np.abs(lo) + np.abs(hi))
    return np.column_stack([lo - pad, hi + pad])
