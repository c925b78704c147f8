r"""Bernstein-basis (Bézier) building blocks of the smoother, and piecewise polynomials.

A Bézier piece of degree ``n`` over the local time ``t in [0, T]`` (``tau = t / T``) is

.. math:: p(t) = \sum_{i=0}^{n} P_i \binom{n}{i} \tau^i (1 - \tau)^{n-i}.

Facts used by :mod:`riskopt.trajopt.smoothing` (all exact, in rational-friendly float form):

- **Convex hull.** The Bernstein polynomials are non-negative and sum to one, so ``p(t)`` lies
  in the convex hull of ``P_0 .. P_n`` for every ``t`` in the piece (not only at samples).
- **Derivatives.** ``p^{(r)}`` is a Bézier piece of degree ``n - r`` whose control points are
  ``n! / (n - r)! / T^r`` times the ``r``-th forward differences of ``P``
  (:func:`derivative_matrix`), so bounds on derivatives hold for the continuous curve too.
- **Energy.** ``∫_0^T |p^{(r)}(t)|² dt = T^{1 - 2r} Pᵀ Q_r P`` with
  ``Q_r = D_rᵀ G_{n-r} D_r`` (:func:`cost_matrix`), where ``G_m`` is the Gram matrix of the
  degree-``m`` Bernstein basis on ``[0, 1]``, ``G_ij = C(m,i) C(m,j) / ((2m+1) C(2m, i+j))``.
- **Power basis.** :func:`monomial_matrix` maps control points to the coefficients of
  ``1, tau, tau², ...``; dividing row ``k`` by ``T^k`` gives ascending powers of local time.

Examples
--------
>>> import numpy as np
>>> P = np.array([0.0, 0.0, 1.0, 1.0])            # a cubic easing from 0 to 1
>>> float((bernstein(3, [0.5]) @ P)[0])
0.5
>>> (derivative_matrix(3, 1) @ P).tolist()         # velocity control points (T = 1)
[0.0, 3.0, 0.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import RiskoptTypeError, ValidationError

__all__ = ["bernstein", "derivative_matrix", "gram_matrix", "cost_matrix", "monomial_matrix",
           "PiecewisePolynomial"]


def _degree(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValidationError("degree", "must be an integer >= 0", n)
    return int(n)


def bernstein(n: int, tau: Any) -> np.ndarray:
    """Bernstein basis of degree ``n`` at ``tau`` (in [0, 1]): shape (len(tau), n + 1).

    Examples
    --------
    >>> bernstein(2, [0.0, 0.5, 1.0]).tolist()
    [[1.0, 0.0, 0.0], [0.25, 0.5, 0.25], [0.0, 0.0, 1.0]]
    """
    n = _degree(n)
    t = np.atleast_1d(np.asarray(tau, dtype=float))[:, None]
    i = np.arange(n + 1)[None, :]
    binom = np.array([math.comb(n, k) for k in range(n + 1)], dtype=float)[None, :]
    return binom * t ** i * (1.0 - t) ** (n - i)


@lru_cache(maxsize=64)
def _derivative_matrix(n: int, r: int) -> np.ndarray:
    d = np.eye(n + 1)
    for k in range(r):
        d = (n - k) * (d[1:] - d[:-1])
    d.setflags(write=False)
    return d


def derivative_matrix(n: int, r: int) -> np.ndarray:
    """Matrix (n - r + 1, n + 1) from control points to those of the ``r``-th derivative
    (in ``tau``; divide by ``T^r`` for local time).

    Examples
    --------
    >>> derivative_matrix(2, 1).tolist()
    [[-2.0, 2.0, 0.0], [0.0, -2.0, 2.0]]
    >>> derivative_matrix(3, 3).tolist()
    [[-6.0, 18.0, -18.0, 6.0]]
    """
    n = _degree(n)
    r = _degree(r)
    if r > n:
        raise ValidationError("r", f"must be <= the degree {n}", r)
    return _derivative_matrix(n, r)


@lru_cache(maxsize=64)
def _gram(m: int) -> np.ndarray:
    g = np.empty((m + 1, m + 1))
    for i in range(m + 1):
        for j in range(m + 1):
            g[i, j] = math.comb(m, i) * math.comb(m, j) / ((2 * m + 1) * math.comb(2 * m, i + j))
    g.setflags(write=False)
    return g


def gram_matrix(m: int) -> np.ndarray:
    """Gram matrix (m + 1, m + 1) of the degree-``m`` Bernstein basis on [0, 1].

    Examples
    --------
    >>> gram_matrix(1).tolist()        # ∫(1-t)² = 1/3, ∫t(1-t) = 1/6
    [[0.3333333333333333, 0.16666666666666666], [0.16666666666666666, 0.3333333333333333]]
    """
    return _gram(_degree(m))


@lru_cache(maxsize=64)
def _cost(n: int, r: int) -> np.ndarray:
    d = _derivative_matrix(n, r)
    q = d.T @ _gram(n - r) @ d
    q = 0.5 * (q + q.T)
    q.setflags(write=False)
    return q


def cost_matrix(n: int, r: int) -> np.ndarray:
    """``Q_r`` (n + 1, n + 1): ``∫_0^1 |p^{(r)}(tau)|² dtau = Pᵀ Q_r P``.

    Examples
    --------
    >>> P = np.array([0.0, 1.0, 2.0])            # p(tau) = 2 tau: ∫ |p'|² = 4
    >>> round(float(P @ cost_matrix(2, 1) @ P), 12)
    4.0
    """
    n = _degree(n)
    r = _degree(r)
    if r > n:
        raise ValidationError("r", f"must be <= the degree {n}", r)
    return _cost(n, r)


@lru_cache(maxsize=64)
def _monomial(n: int) -> np.ndarray:
    m = np.zeros((n + 1, n + 1))
    for k in range(n + 1):
        for i in range(k + 1):
            m[k, i] = math.comb(n, k) * math.comb(k, i) * (-1) ** (k - i)
    m.setflags(write=False)
    return m


def monomial_matrix(n: int) -> np.ndarray:
    """Matrix (n + 1, n + 1) from control points to coefficients of ``tau^0 .. tau^n``.

    Examples
    --------
    >>> monomial_matrix(2).tolist()
    [[1.0, 0.0, 0.0], [-2.0, 2.0, 0.0], [1.0, -2.0, 1.0]]
    """
    return _monomial(_degree(n))


# ----------------------------------------------------------------------------- piecewise


@dataclass(frozen=True, eq=False)
class PiecewisePolynomial:
    """Polynomial pieces in ascending powers of each piece's local time.

    Piece ``j`` runs over ``[b_j, b_{j+1}]`` with ``b = t0 + [0, cumsum(durations)]`` and is
    ``p_j(t) = sum_k coefficients[j, k] (t - b_j)^k`` (the Crazyflie ``Poly4D`` layout: the
    exporter reads ``durations`` and ``coefficients`` as they are).

    Parameters
    ----------
    durations : array_like, shape (m,)
        Piece durations, s (each > 0).
    coefficients : array_like, shape (m, degree + 1, dims)
        Ascending powers of local time (s); units of each dimension over s^k.
    names : tuple of str, length dims
        Names of the dimensions (default ``("x", "y", "z", "yaw")`` for 4, else ``d0, d1, ...``).
    t0 : float
        Start time, s.

    Examples
    --------
    >>> pp = PiecewisePolynomial([1.0, 2.0], [[[0.0], [1.0]], [[1.0], [0.5]]])
    >>> pp.evaluate([0.5, 1.0, 3.0]).ravel().tolist()
    [0.5, 1.0, 2.0]
    >>> pp.evaluate(2.0, derivative=1).tolist()
    [0.5]
    >>> pp.degree, pp.dims, pp.duration, pp.names
    (1, 1, 3.0, ('d0',))
    """

    durations: np.ndarray
    coefficients: np.ndarray
    names: tuple = ()
    t0: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        try:
            dur = np.array(self.durations, dtype=float)
            coef = np.array(self.coefficients, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RiskoptTypeError("durations and coefficients must be numeric arrays") from exc
        if dur.ndim != 1 or len(dur) < 1:
            raise ValidationError("durations", "must have shape (m,) with m >= 1",
                                  f"shape {dur.shape}")
        if not np.all(np.isfinite(dur) & (dur > 0)):
            raise ValidationError("durations", "must be finite and > 0 (s)", dur.tolist()[:6])
        if coef.ndim != 3 or coef.shape[0] != len(dur) or coef.shape[1] < 1:
            raise ValidationError("coefficients", f"must have shape ({len(dur)}, degree + 1, "
                                  "dims)", f"shape {coef.shape}")
        if not np.all(np.isfinite(coef)):
            raise ValidationError("coefficients", "must be finite", "NaN or inf")
        dims = coef.shape[2]
        names = tuple(self.names) if self.names else (
            ("x", "y", "z", "yaw") if dims == 4 else tuple(f"d{i}" for i in range(dims)))
        if len(names) != dims:
            raise ValidationError("names", f"must name the {dims} dimensions", names)
        t0 = float(self.t0)
        if not math.isfinite(t0):
            raise ValidationError("t0", "must be finite (s)", self.t0)
        dur.setflags(write=False)
        coef.setflags(write=False)
        set_(self, "durations", dur)
        set_(self, "coefficients", coef)
        set_(self, "names", names)
        set_(self, "t0", t0)

    @property
    def degree(self) -> int:
        """Polynomial degree."""
        return self.coefficients.shape[1] - 1

    @property
    def dims(self) -> int:
        """Number of dimensions."""
        return self.coefficients.shape[2]

    @property
    def n_pieces(self) -> int:
        """Number of pieces ``m``."""
        return len(self.durations)

    @property
    def breakpoints(self) -> np.ndarray:
        """Piece boundaries (m + 1,), s."""
        return self.t0 + np.concatenate([[0.0], np.cumsum(self.durations)])

    @property
    def duration(self) -> float:
        """Total duration, s."""
        return float(np.sum(self.durations))

    def evaluate(self, t: Any, derivative: int = 0) -> np.ndarray:
        """Values (or a derivative) at times ``t``: shape (n, dims), or (dims,) for a scalar.

        Times outside the span are clamped to it.

        Examples
        --------
        >>> pp = PiecewisePolynomial([2.0], [[[1.0, 0.0], [0.0, 1.0], [0.5, 0.0]]])
        >>> pp.evaluate(2.0).tolist(), pp.evaluate(2.0, 2).tolist()
        ([3.0, 2.0], [1.0, 0.0])
        """
        r = _degree(derivative)
        tq = np.asarray(t, dtype=float)
        scalar = tq.ndim == 0
        tq = np.atleast_1d(tq).ravel()
        b = self.breakpoints
        tq = np.clip(tq, b[0], b[-1])
        j = np.clip(np.searchsorted(b, tq, side="right") - 1, 0, self.n_pieces - 1)
        s = tq - b[j]
        c = self.coefficients[j]  # (n, k+1, dims)
        k = self.degree
        out = np.zeros((len(tq), self.dims))
        for p in range(k, r - 1, -1):
            factor = math.perm(p, r)
            out = out * s[:, None] + factor * c[:, p, :]
        return out[0] if scalar else out

    def __call__(self, t: Any, nu: int = 0) -> np.ndarray:
        """``evaluate(t, nu)`` (scipy's ``PPoly(t, nu)`` calling convention)."""
        return self.evaluate(t, nu)

    def to_ppoly(self):
        """The same pieces as a :class:`scipy.interpolate.PPoly` (highest power first).

        Examples
        --------
        >>> pp = PiecewisePolynomial([1.0], [[[0.0], [2.0]]])
        >>> float(pp.to_ppoly()(0.25)[0])
        0.5
        """
        from scipy.interpolate import PPoly

        return PPoly(np.ascontiguousarray(self.coefficients[:, ::-1, :].transpose(1, 0, 2)),
                     self.breakpoints)
