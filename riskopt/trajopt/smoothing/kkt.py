"""Linear algebra of the active-set finisher: KKT factorisations and working sets.

:class:`_KKT` factors the equality-constrained KKT matrix once; :class:`_WorkingSet` holds
inequality rows at a bound through the Schur complement on it, a row at a time;
:class:`_BorderedSet` factors the KKT matrix bordered by a warm start's rows as a whole and
takes later changes through a small dense Schur complement.  Used by
:func:`~riskopt.trajopt.smoothing.active_set._finish`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.linalg import solve_triangular
from scipy.sparse.linalg import splu


def _worst(v: np.ndarray, tol: float, k: int) -> np.ndarray:
    """Mask of the (at most ``k``) largest entries of ``v`` above ``tol``."""
    idx = np.flatnonzero(v > tol)
    if len(idx) > k:
        idx = idx[np.argsort(v[idx])[-k:]]
    out = np.zeros(len(v), dtype=bool)
    out[idx] = True
    return out


def _bordered_solve(lu, cmat, zc: np.ndarray, s: np.ndarray, rt: np.ndarray,
                    rb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``[[K, Cᵀ], [C, 0]] [z; nu] = [rt; rb]`` from the factorisation ``lu`` of ``K``,
    ``zc = K⁻¹ Cᵀ`` and the Schur complement ``s = C zc`` (small, dense; ``C`` sparse)."""
    z = lu.solve(rt)
    if not s.shape[0]:
        return z, np.zeros(0)
    nu = _small_solve(s, cmat @ z - rb)
    return z - zc @ nu, nu


def _small_solve(s: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``s⁻¹ r`` for a small dense ``s`` by Gaussian elimination with partial pivoting, in
    numpy row operations: no LAPACK (its multithreaded BLAS-3 can be slower than this by
    orders of magnitude on a busy machine).  Raises ``LinAlgError`` when singular."""
    # symmetric diagonal scaling first: the entries of a held row and of a released one
    # differ by many orders of magnitude
    dg = np.abs(np.diag(np.asarray(s, dtype=float)))
    sd = np.where(dg > 0, 1.0 / np.sqrt(np.where(dg > 0, dg, 1.0)), 1.0)
    a = np.asarray(s, dtype=float) * sd[:, None] * sd[None, :]
    b = np.asarray(r, dtype=float) * sd
    k = len(b)
    tiny = 1e-14 * max(float(np.max(np.abs(a))) if k else 0.0, 1e-300)
    for j in range(k):
        p = j + int(np.argmax(np.abs(a[j:, j])))
        if abs(a[p, j]) <= tiny:
            raise np.linalg.LinAlgError("singular Schur complement")
        if p != j:
            a[[j, p]] = a[[p, j]]
            b[[j, p]] = b[[p, j]]
        f = a[j + 1:, j] / a[j, j]
        a[j + 1:, j:] -= f[:, None] * a[j, j:][None, :]
        b[j + 1:] -= f * b[j]
    x = np.zeros(k)
    for j in range(k - 1, -1, -1):
        x[j] = (b[j] - float(a[j, j + 1:] @ x[j + 1:])) / a[j, j]
    return x * sd


class _KKT:
    """The equality-constrained KKT matrix ``[[P, A_Eᵀ], [A_E, 0]]``, factored once (sparse LU
    of the regularised quasi-definite matrix, one step of iterative refinement on the exact
    one).  Inequality rows of a working set enter through a dense Schur complement."""

    def __init__(self, Pf, a_eq, b_eq: np.ndarray, q: np.ndarray):
        n, ne = Pf.shape[0], a_eq.shape[0]
        delta = 1e-10
        reg = sparse.bmat([[Pf + delta * sparse.identity(n), a_eq.T],
                           [a_eq, -delta * sparse.identity(ne)]], format="csc")
        self.exact = sparse.bmat([[Pf, a_eq.T], [a_eq, None]], format="csc")
        self.lu = splu(reg)
        self.n = n
        self.z0 = self.solve(np.concatenate([-q, b_eq]), refine=2)

    def solve(self, rhs: np.ndarray, refine: int = 1) -> np.ndarray:
        z = self.lu.solve(rhs)
        for _ in range(refine):
            z = z + self.lu.solve(rhs - self.exact @ z)
        return z


class _WorkingSet:
    """Inequality rows held at a bound, with ``W = K_E⁻¹ [A_Wᵀ; 0]`` and the Cholesky factor
    ``L`` of the Schur complement ``S = A_W W[:n]`` (symmetric positive semi-definite) plus a
    dual regularisation ``dual_reg S_ii`` (``SmoothOptions.dual_reg``, 1e-8) on its
    diagonal, both updated a row at a time: adding a
    row costs one sparse solve and one triangular solve, removing one a rank-one update.  (No
    dense factorisation: multithreaded BLAS-3 calls on small matrices can be slower than these
    updates by orders of magnitude on a busy machine.)"""

    def __init__(self, kkt: _KKT, A, sdiag: dict | None = None, *, dual_reg: float):
        self.kkt, self.A, self.n = kkt, A, kkt.n
        self.dual_reg = dual_reg
        self.sdiag = {} if sdiag is None else sdiag     # S_ii per row, kept for the caller
        self.rows: list[int] = []
        self.cols = np.zeros((len(kkt.z0), 16))
        self.L = np.zeros((16, 16))
        self.az0: list[float] = []
        self._cache: dict[int, np.ndarray] = {}
        self._floor = 0.0

    def _row(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Column indices and values of row ``i`` of ``A`` (CSR)."""
        lo_, hi_ = self.A.indptr[i], self.A.indptr[i + 1]
        return self.A.indices[lo_:hi_], self.A.data[lo_:hi_]

    def _column(self, i: int) -> np.ndarray:
        w = self._cache.get(i)
        if w is None:
            rhs = np.zeros(len(self.kkt.z0))
            idx, val = self._row(i)
            rhs[idx] = val
            w = self._cache[i] = self.kkt.solve(rhs)
        return w

    def add(self, i: int) -> None:
        k = len(self.rows)
        if k == self.cols.shape[1]:
            self.cols = np.concatenate([self.cols, np.zeros_like(self.cols)], axis=1)
            grown = np.zeros((2 * k, 2 * k))
            grown[:k, :k] = self.L[:k, :k]
            self.L = grown
        w = self._column(i)
        idx, val = self._row(i)
        self.cols[:, k] = w
        s_new = val @ self.cols[idx, :k + 1]
        d = float(s_new[k])
        self.sdiag[i] = d
        self._floor = max(self._floor, 1e-14 * abs(d))
        reg = self.dual_reg * abs(d)
        if k:
            lk = solve_triangular(self.L[:k, :k], s_new[:k], lower=True, check_finite=False)
            self.L[k, :k] = lk
            with np.errstate(over="ignore", invalid="ignore"):   # non-finite: caught later
                piv = d + reg - float(lk @ lk)
        else:
            piv = d + reg
        # a (numerically) dependent row keeps at least the regularisation as its pivot
        self.L[k, k] = math.sqrt(max(piv, reg, self._floor, 1e-300))
        self.rows.append(i)
        self.az0.append(float(val @ self.kkt.z0[idx]))

    def remove(self, i: int) -> None:
        k = self.rows.index(i)
        last = len(self.rows) - 1
        L = self.L
        x = L[k + 1:last + 1, k].copy()
        # drop row and column k, then fold the column back in: L22 L22ᵀ + x xᵀ
        L[k:last, :k] = L[k + 1:last + 1, :k]
        L[k:last, k:last] = L[k + 1:last + 1, k + 1:last + 1]
        L[last, :] = 0.0
        L[:, last] = 0.0
        for j in range(len(x)):
            jj = k + j
            r = math.hypot(L[jj, jj], x[j])
            c, s = r / L[jj, jj], x[j] / L[jj, jj]
            L[jj, jj] = r
            if j + 1 < len(x):
                col = L[jj + 1:last, jj]
                col += s * x[j + 1:]
                col /= c
                x[j + 1:] = c * x[j + 1:] - s * col
        self.cols[:, k:last] = self.cols[:, k + 1:last + 1]
        del self.rows[k]
        del self.az0[k]

    def solve(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Optimum ``z`` (n + ne,) on the working set with bounds ``b`` and multipliers."""
        k = len(self.rows)
        if k == 0:
            return self.kkt.z0, np.zeros(0)
        L = self.L[:k, :k]
        rhs = np.asarray(self.az0) - b
        mu = solve_triangular(L, rhs, lower=True, check_finite=False)
        mu = solve_triangular(L.T, mu, lower=False, check_finite=False)
        return self.kkt.z0 - self.cols[:, :k] @ mu, mu


def _fill_sdiag(sdiag: dict, Pf, q: np.ndarray, A, eq_rows: np.ndarray, b_eq: np.ndarray,
                rows) -> None:
    """Add to ``sdiag`` the Schur diagonals ``S_ii = a_i K_E⁻¹ a_iᵀ`` (the scale of the dual
    regularisation, :class:`_WorkingSet`) of the ``rows`` it lacks: one factorisation of the
    equality KKT matrix and one solve per row."""
    missing = [int(i) for i in rows if int(i) not in sdiag]
    if not missing:
        return
    kkt = _KKT(Pf, A[eq_rows], b_eq, q)
    for i in missing:
        rhs = np.zeros(len(kkt.z0))
        lo_, hi_ = A.indptr[i], A.indptr[i + 1]
        rhs[A.indices[lo_:hi_]] = A.data[lo_:hi_]
        sdiag[i] = float(A.data[lo_:hi_] @ kkt.solve(rhs)[A.indices[lo_:hi_]])


class _BorderedSet:
    """The working set of :class:`_WorkingSet` on a factorised base: the equality KKT matrix
    bordered by the rows of a warm start (``base``, dual regularisation ``dual_reg S_ii``
    with ``S_ii`` as the finisher last computed them, :func:`_fill_sdiag` for the others),
    factored once (regularised LU, refinement on the exact matrix); later changes -- a row
    held beyond the base, or a base row released (its multiplier constrained to 0) -- enter
    through a small dense Schur complement.  A warm start of ``k`` rows then costs one
    factorisation instead of ``k`` sparse solves.  Same iterates as :class:`_WorkingSet` up
    to the regularisation's values."""

    def __init__(self, Pf, q: np.ndarray, A, eq_rows: np.ndarray, b_eq: np.ndarray,
                 base: np.ndarray, b_base: np.ndarray, sdiag: dict, *, dual_reg: float):
        self.A, self.n, self.ne = A, Pf.shape[0], len(eq_rows)
        self.base = [int(i) for i in base]
        self.pos = {i: k for k, i in enumerate(self.base)}
        self.sdiag = sdiag
        self.dual_reg = dual_reg
        _fill_sdiag(sdiag, Pf, q, A, eq_rows, b_eq, self.base)
        dreg = np.array([dual_reg * abs(sdiag[i]) for i in self.base])
        ae, ab = A[eq_rows], A[base]
        n, ne, nb = self.n, self.ne, len(base)
        delta = 1e-10
        reg = sparse.bmat([[Pf + delta * sparse.identity(n), ae.T, ab.T],
                           [ae, -delta * sparse.identity(ne), None],
                           [ab, None, -sparse.diags(np.maximum(dreg, delta))]], format="csc")
        self.exact = sparse.bmat([[Pf, ae.T, ab.T], [ae, None, None],
                                  [ab, None, -sparse.diags(dreg)]], format="csc")
        self.lu = splu(reg)
        self.size = n + ne + nb
        rhs = np.concatenate([-q, b_eq, b_base])
        self.y0 = self._solve(rhs, 2)
        self.released: list[int] = []
        self.added: list[int] = []
        self.dadd: list[float] = []
        self.cols: dict[tuple, np.ndarray] = {}

    def _solve(self, rhs: np.ndarray, refine: int = 1) -> np.ndarray:
        z = self.lu.solve(rhs)
        for _ in range(refine):
            z = z + self.lu.solve(rhs - self.exact @ z)
        return z

    def _crow(self, key: tuple) -> np.ndarray:
        v = np.zeros(self.size)
        kind, i = key
        if kind == "r":
            v[self.n + self.ne + self.pos[i]] = 1.0
        else:
            lo_, hi_ = self.A.indptr[i], self.A.indptr[i + 1]
            v[self.A.indices[lo_:hi_]] = self.A.data[lo_:hi_]
        return v

    @property
    def rows(self) -> list[int]:
        gone = set(self.released)
        return [i for i in self.base if i not in gone] + self.added

    def add(self, i: int) -> None:
        # (a released base row held again stays released and is held anew: maybe at its
        # other bound)
        col = self.cols.get(("a", i))
        if col is None:
            col = self.cols[("a", i)] = self._solve(self._crow(("a", i)))
        d = float(self._crow(("a", i)) @ col)
        self.sdiag.setdefault(i, d)
        self.added.append(i)
        self.dadd.append(self.dual_reg * abs(self.sdiag.get(i, d)))

    def remove(self, i: int) -> None:
        if i in self.added:
            k = self.added.index(i)
            del self.added[k]
            del self.dadd[k]
        else:
            self.released.append(i)
            if ("r", i) not in self.cols:
                self.cols[("r", i)] = self._solve(self._crow(("r", i)))

    def solve(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`_WorkingSet.solve`: ``z`` (n + ne,) and the multipliers of ``rows``."""
        keys = [("r", i) for i in self.released] + [("a", i) for i in self.added]
        rows = self.rows
        nbase = len(rows) - len(self.added)
        n_all = self.n + self.ne
        y = self.y0
        nu = np.zeros(0)
        if keys:
            cmat = sparse.csr_matrix(np.array([self._crow(k) for k in keys]))
            zc = np.array([self.cols[k] for k in keys]).T
            s = np.asarray(cmat @ zc)
            s[np.diag_indices(len(keys))] += np.r_[np.zeros(len(self.released)), self.dadd]
            cval = np.r_[np.zeros(len(self.released)), b[nbase:]]
            nu = _small_solve(s, cmat @ y - cval)
            y = y - zc @ nu
        mu_base = np.array([y[n_all + self.pos[i]] for i in rows[:nbase]])
        return y[:n_all], np.r_[mu_base, nu[len(self.released):]]


def _regularized_solve(Pf, aw, q: np.ndarray, b: np.ndarray, *, delta: float,
                       dreg: np.ndarray | None = None, refine: int) -> np.ndarray | None:
    """``z`` of the KKT system ``[[Pf, awᵀ], [aw, -diag(dreg)]] z = [-q, b]`` (``dreg`` None:
    no dual regularisation): one LU of the matrix regularised by ``delta`` (primal) and
    ``max(dreg, delta)`` (dual), then ``refine`` steps of iterative refinement on the exact
    matrix; None when the factorisation fails or ``z`` is not finite."""
    n, k = Pf.shape[0], aw.shape[0]
    dual = delta * sparse.identity(k) if dreg is None else sparse.diags(np.maximum(dreg, delta))
    kk = sparse.bmat([[Pf + delta * sparse.identity(n), aw.T], [aw, -dual]], format="csc")
    k0 = sparse.bmat([[Pf, aw.T], [aw, None if dreg is None else -sparse.diags(dreg)]],
                     format="csc")
    rhs = np.concatenate([-q, b])
    try:
        lu = splu(kk)
    except RuntimeError:
        return None
    z = lu.solve(rhs)
    for _ in range(refine):
        z = z + lu.solve(rhs - k0 @ z)
    if not np.all(np.isfinite(z)):
        return None
    return z
