"""The smoothing QP: its sparse matrices for given piece durations, and the OSQP solve.

Variables are the control points' offsets from reference points on the path (every row well
scaled); the boundary conditions, the C⁵ continuity, the corridor faces and the speed and
acceleration polygons (:mod:`~riskopt.trajopt.smoothing.rows`) are rows whose entries and
bounds are powers of the durations, so a new allocation updates OSQP in place and warm starts
it.  The exact finisher and its certificate are :mod:`~riskopt.trajopt.smoothing.active_set`.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import splu

from ..bezier import cost_matrix, derivative_matrix, gram_matrix
from .active_set import _ExactSolves, _QPSolution
from .corridor import _Seg
from .curve import _piece_objectives
from .options import _BC_ORDER, _NC, CONTINUITY, DEFAULT_OPTIONS, DEGREE, SmoothOptions
from .rows import _accel_faces, _corridor_rows, _polygon_rows, _RowBuilder, _speed_faces

logger = logging.getLogger("riskopt.trajopt.smoothing")


class _QP(_ExactSolves):
    """The smoothing QP for fixed pieces; durations enter through ``Px``, ``Ax``, ``l``, ``u``.

    Its exact solves (the active-set finisher, block exchanges, certification) are those of
    :class:`~riskopt.trajopt.smoothing.active_set._ExactSolves`; ``options`` carries their
    tolerances and the polygons' shapes.
    """

    def __init__(self, segs: list[_Seg], order: int, start: np.ndarray, end: np.ndarray,
                 v_start: np.ndarray, v_end: np.ndarray, v_bar: float | None,
                 a_bar: float | None, use_corridor: bool = True, width: float = 1.0,
                 regularization: float = 0.0, options: SmoothOptions = DEFAULT_OPTIONS):
        self.m = m = len(segs)
        self.order = order
        self.regularization = regularization
        self.opts = options
        self.nv = 2 * _NC * m
        self.ref = np.stack([s.ref for s in segs])          # (m, 8, 2)
        self.rvec = self._flat(self.ref)
        self._solver = None
        rb = _RowBuilder()
        idx = self.index
        n = DEGREE
        # boundary conditions: derivatives 0.._BC_ORDER at both ends
        for r in range(_BC_ORDER + 1):
            fwd = derivative_matrix(n, r)[0] / math.perm(n, r)
            bwd = derivative_matrix(n, r)[-1] / math.perm(n, r)
            for d in range(2):
                for j, coef, val in ((0, fwd, start[d] if r == 0 else
                                      (v_start[d] if r == 1 else 0.0)),
                                     (m - 1, bwd, end[d] if r == 0 else
                                      (v_end[d] if r == 1 else 0.0))):
                    nz = np.flatnonzero(coef)
                    # value * T^r / perm(n, r): constant for r = 0
                    c0, c1, pw = (val, 0.0, 0.0) if r == 0 else (0.0, val / math.perm(n, r),
                                                                  float(r))
                    rb.add(np.zeros(len(nz), dtype=np.int64), idx(j, d, 0) + nz, coef[nz],
                           bounds=((c0, c1, j, pw), (c0, c1, j, pw)))
        # continuity: (Tbar/T_j)^r bwd^r P_j - (Tbar/T_{j+1})^r fwd^r P_{j+1} = 0
        jj = np.arange(m - 1)
        for r in range(CONTINUITY + 1):
            fwd = derivative_matrix(n, r)[0] / math.perm(n, r)
            bwd = derivative_matrix(n, r)[-1] / math.perm(n, r)
            nb, nf = np.flatnonzero(bwd), np.flatnonzero(fwd)
            for d in range(2):
                loc = np.concatenate([np.repeat(jj, len(nb)), np.repeat(jj, len(nf))])
                col = np.concatenate([(((2 * jj + d) * _NC)[:, None] + nb[None, :]).ravel(),
                                      (((2 * (jj + 1) + d) * _NC)[:, None] + nf[None, :])
                                      .ravel()])
                val = np.concatenate([np.tile(bwd[nb], m - 1), np.tile(-fwd[nf], m - 1)])
                pc = np.concatenate([np.repeat(jj, len(nb)), np.repeat(jj + 1, len(nf))])
                rb.add(loc, col, val, piece=pc, power=np.full(len(loc), r), n_rows=m - 1,
                       bounds=((0.0, 0.0, 0, 0.0), (0.0, 0.0, 0, 0.0)), tbar=jj)
        self.n_eq = rb.n
        # corridor faces
        if use_corridor:
            _corridor_rows(rb, segs, width)
        # speed: n_f . (P_{i+1} - P_i) <= v_bar cos(half_f) T_j / 7
        if v_bar is not None:
            _polygon_rows(rb, segs, _speed_faces(options), 1, v_bar)
        # acceleration: n_f . (P_{i+2} - 2 P_{i+1} + P_i) <= a_bar cos(pi/8) T_j^2 / 42
        if a_bar is not None:
            _polygon_rows(rb, segs, _accel_faces(options), 2, a_bar)
        self.n_rows = r_count = rb.n
        rows_a, cols_a, base, piece, power = rb.entries()
        marker = sparse.csc_matrix((np.arange(1, len(rows_a) + 1, dtype=float),
                                    (rows_a, cols_a)), shape=(r_count, self.nv))
        marker.sort_indices()
        self._a_perm = marker.data.astype(np.int64) - 1
        self._a_indices = marker.indices.copy()
        self._a_indptr = marker.indptr.copy()
        self._a_base = base[self._a_perm]
        self._a_piece = piece[self._a_perm]
        self._a_power = power[self._a_perm]
        self._a_row = rows_a[self._a_perm]
        self._tbar_pair = rb.tbar_pairs()
        (self._lo0, self._lo1, self._lo_j, self._lo_p,
         self._hi0, self._hi1, self._hi_j, self._hi_p) = rb.bounds()
        self._tight_abs, self._tight_rel = rb.tightening()
        self._last: tuple | None = None
        self._pending: tuple | None = None
        self._active: tuple | None = None
        self._sdiag: dict[int, float] = {}   # Schur diagonals S_ii of the finisher's rows
        self.finish_budget = 400
        self.last_gap = math.nan
        self._ineq = (self._lo0 != self._hi0) | (self._lo1 != self._hi1)
        self.finish_steps = 0

        # objective pattern: block diagonal, upper triangle of each 8x8 block
        q = cost_matrix(n, order)
        iu, ju = np.triu_indices(_NC)
        pr_rows, pr_cols, pr_blk, pr_val, pr_gram = [], [], [], [], []
        gram = gram_matrix(n)
        for j in range(m):
            for d in range(2):
                o = idx(j, d, 0)
                pr_rows.append(o + iu)
                pr_cols.append(o + ju)
                pr_blk.append(np.full(len(iu), j))
                pr_val.append(q[iu, ju])
                pr_gram.append(gram[iu, ju])
        pr_rows_a = np.concatenate(pr_rows)
        pr_cols_a = np.concatenate(pr_cols)
        pmark = sparse.csc_matrix((np.arange(1, len(pr_rows_a) + 1, dtype=float),
                                   (pr_rows_a, pr_cols_a)), shape=(self.nv, self.nv))
        pmark.sort_indices()
        perm = pmark.data.astype(np.int64) - 1
        self._p_indices = pmark.indices.copy()
        self._p_indptr = pmark.indptr.copy()
        self._p_base = np.concatenate(pr_val)[perm]
        self._p_blk = np.concatenate(pr_blk)[perm]
        self._p_gram = np.concatenate(pr_gram)[perm]

    def state(self) -> tuple:
        """The warm-start state (last solution and active set)."""
        return (self._last, self._active)

    def restore(self, state: tuple | None) -> None:
        """Back to a warm-start state of :meth:`state` (None: unchanged)."""
        if state is not None:
            self._last, self._active = state

    def project_equalities(self, dur: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Control points (m, 8, 2) of the nearest point to ``x`` meeting the equality rows
        (continuity and boundary conditions) exactly."""
        _, _, A, _, hi, _, _, _ = self.matrices(dur)
        rows = np.flatnonzero(~self._ineq)
        ae = A.tocsr()[rows]
        kk = sparse.bmat([[sparse.identity(self.nv), ae.T], [ae, None]], format="csc")
        z = splu(kk).solve(np.concatenate([x, hi[rows]]))
        return self._unflat(z[:self.nv] + self.rvec)

    def regularization_weight(self, dur: np.ndarray) -> float:
        """The tie-breaker's weight ``eps`` in ``∫|p⁽ᵏ⁾|² dt + eps ∫|p - r|² dt`` (s^-2k)."""
        t_ref = float(np.median(dur))
        w = (dur / t_ref) ** (1 - 2 * self.order)
        big = float(np.max(np.abs(2.0 * self._p_base * w[self._p_blk])))
        return self.regularization * big * t_ref ** (-2 * self.order)

    def duration_gradient(self, dur: np.ndarray) -> np.ndarray:
        """Sensitivity ``dV/dlog T_j`` (m,) of the optimal value ``V(T)`` (``∫|p⁽ᵏ⁾|² dt`` in
        true units, m²/s^(2k-1)) to each piece's duration, at the last exact solution for
        ``dur`` (:meth:`solve` with the finisher, :meth:`solve_active`).

        By the envelope theorem ``dV/dT = ∂L/∂T`` at the optimum ``(x, lam)``, ``L = f(x, T) +
        lam · (A(T) x - b(T))`` over the active rows: the snap term of piece ``j`` scales like
        ``T_j^(1-2k)`` (``∂/∂log T_j = (1 - 2k) J_j``), every entry of ``A`` like ``(Tbar /
        T_piece)^power`` and every bound like ``T_j^p`` (:class:`_RowBuilder`).  The
        tie-breaker's share (1e-9 relative) and the 1e-9 tightening of the speed polygons are
        left out.  Exact where the active set does not change (checked against central
        differences of the re-solved QP in the tests)."""
        x, y, sc = self._last
        k = self.order
        t_ref = float(np.median(dur))
        lam = y / (sc * t_ref ** (2 * k - 1))          # multipliers of the true-unit objective
        xa = x + self.rvec
        g = (1 - 2 * k) * _piece_objectives(self._unflat(xa), dur, k)
        _, _, _, _, _, _, a_data, _ = self.matrices(dur)
        cols = np.repeat(np.arange(self.nv), np.diff(self._a_indptr))
        rows = self._a_row
        piece = self._a_piece
        term = lam[rows] * xa[cols] * a_data * self._a_power
        sel = piece >= 0
        np.add.at(g, piece[sel], -term[sel])
        pairs = self._tbar_pair[rows]
        has = sel & (pairs[:, 0] >= 0)
        tbar = 0.5 * (dur[pairs[has, 0]] + dur[pairs[has, 1]])
        for c in (0, 1):
            np.add.at(g, pairs[has, c], term[has] * 0.5 * dur[pairs[has, c]] / tbar)
        upper = lam > 0
        for c1, j, p, use in ((self._hi1, self._hi_j, self._hi_p, upper),
                              (self._lo1, self._lo_j, self._lo_p, ~upper)):
            db = np.where(use & (p != 0), p * c1 * dur[j] ** p, 0.0)
            np.add.at(g, j, -lam * db)
        return g

    def _tighten(self, dur: np.ndarray) -> np.ndarray:
        hi_p = self._hi0 + self._hi1 * dur[self._hi_j] ** self._hi_p
        return self._tight_abs + self._tight_rel * np.abs(np.where(np.isfinite(hi_p), hi_p,
                                                                   0.0))


    @staticmethod
    def index(j: int, d: int, i: int) -> int:
        """Variable index of control point ``i``, coordinate ``d`` of piece ``j``."""
        return (2 * j + d) * _NC + i

    def _flat(self, pts: np.ndarray) -> np.ndarray:
        """(m, 8, 2) -> vector in variable order."""
        return np.ascontiguousarray(pts.transpose(0, 2, 1)).ravel()

    def _unflat(self, vec: np.ndarray) -> np.ndarray:
        """Vector in variable order -> (m, 8, 2)."""
        return vec.reshape(self.m, 2, _NC).transpose(0, 2, 1)

    # matrices --------------------------------------------------------------------------
    def _scaled_kkt(self, dur: np.ndarray):
        """``(P, q, A, lo, hi, sc)`` for the direct KKT solves: ``P`` the full symmetric
        Hessian (CSC) and ``q`` scaled by ``sc``, the inverse of the largest Hessian entry;
        ``A`` in CSR."""
        P, q, A, lo, hi, p_data, _, _ = self.matrices(dur)
        sc = 1.0 / float(np.max(np.abs(p_data)))
        Pf = ((P + P.T - sparse.diags(P.diagonal())) * sc).tocsc()
        return Pf, q * sc, A.tocsr(), lo, hi, sc

    def matrices(self, dur: np.ndarray):
        """``(P, q, A, lo, hi, p_data, a_data, t_ref)`` of the QP in the offsets from the
        reference points for the durations ``dur`` (``P`` upper triangular, CSC)."""
        t_ref = float(np.median(dur))
        w = (dur / t_ref) ** (1 - 2 * self.order)
        snap = 2.0 * self._p_base * w[self._p_blk]
        p_snap = sparse.csc_matrix((snap, self._p_indices, self._p_indptr),
                                   shape=(self.nv, self.nv))
        reg = 2.0 * self.regularization * float(np.max(np.abs(snap))) * \
            (dur / t_ref)[self._p_blk] * self._p_gram
        p_data = snap + reg
        P = sparse.csc_matrix((p_data, self._p_indices, self._p_indptr),
                              shape=(self.nv, self.nv))
        tbar = np.ones(self.n_rows)
        pairs = self._tbar_pair
        has = pairs[:, 0] >= 0
        tbar[has] = 0.5 * (dur[pairs[has, 0]] + dur[pairs[has, 1]])
        scale = np.ones(len(self._a_base))
        sel = self._a_piece >= 0
        scale[sel] = (tbar[self._a_row[sel]] / dur[self._a_piece[sel]]) ** self._a_power[sel]
        a_data = self._a_base * scale
        A = sparse.csc_matrix((a_data, self._a_indices, self._a_indptr),
                              shape=(self.n_rows, self.nv))
        lo = self._lo0 + self._lo1 * dur[self._lo_j] ** self._lo_p
        hi = self._hi0 + self._hi1 * dur[self._hi_j] ** self._hi_p
        # the speed / acceleration polygons a hair inside (1e-9 relative), so that rounding
        # (of the solve, or of the pieces in powers of time) never puts an exact solution's
        # derivative on the outside
        hi = np.where(self._tight_rel > 0, hi - 1e-9 * np.abs(hi), hi)
        ar = A @ self.rvec
        q = p_snap @ self.rvec + p_snap.T @ self.rvec - p_snap.diagonal() * self.rvec
        return P, q, A, lo - ar, hi - ar, p_data, a_data, t_ref

    def solve(self, dur: np.ndarray, *, eps: float = 1e-3, max_iter: int = 4000,
              finish: bool = True, polish: bool = False) -> _QPSolution:
        """OSQP (loose, warm started) on the QP with slightly tightened inequality bounds, then,
        with ``finish``, the exact active-set finisher (:func:`_finish`, also :meth:`finish`).

        The ADMM solution of the tightened QP meets the true bounds (OSQP's residual is far
        below the 1e-4 relative tightening), so it is usable as it is, only not optimal to
        better than about 1e-3 in the objective."""
        import osqp

        P, q, A, lo, hi, p_data, a_data, _ = self.matrices(dur)
        sc = 1.0 / float(np.max(np.abs(p_data)))
        P = P * sc
        q = q * sc
        p_data = p_data * sc
        tight = self._tighten(dur)
        lo_t = np.where(self._ineq, lo + tight, lo)
        hi_t = np.where(self._ineq, hi - tight, hi)
        lo_t = np.minimum(lo_t, hi_t)
        t0 = time.perf_counter()
        if self._solver is None:
            solver = osqp.OSQP()
            solver.setup(P, q, A, lo_t, hi_t, verbose=False, eps_abs=eps, eps_rel=eps,
                         max_iter=max_iter, polishing=polish, polish_refine_iter=5,
                         warm_starting=True, adaptive_rho=True, scaling=10)
            self._solver = solver
        else:
            solver = self._solver
            solver.update_settings(eps_abs=eps, eps_rel=eps, max_iter=max_iter,
                                   polishing=polish)
            solver.update(q=q, l=lo_t, u=hi_t, Px=p_data, Ax=a_data)
            if self._last is not None:
                x_last, y_last, sc_last = self._last
                solver.warm_start(x=x_last, y=y_last * (sc / sc_last))
        res = solver.solve(raise_error=False)
        status_val = int(res.info.status_val)
        iters = int(res.info.iter)
        status = str(res.info.status)
        elapsed = time.perf_counter() - t0
        x = None if res.x is None else np.asarray(res.x, dtype=float)
        if x is None or not np.all(np.isfinite(x)) or status_val not in (1, 2, 7, 8):
            self._pending = None
            return _QPSolution(False, status, None, iters, elapsed)
        y = np.asarray(res.y, dtype=float)
        self._last = (x.copy(), y.copy(), sc)
        self._pending = (P, q, A, lo, hi, x, y)
        # usable as it is when it meets the true constraints (to 1e-8): with polishing (an
        # exact solve on OSQP's guess of the active set) the equalities are exact and, thanks
        # to the tightening, the inequalities strict
        ax = A @ x
        eq_res = float(np.max(np.abs(ax[~self._ineq] - hi[~self._ineq]), initial=0.0))
        viol = float(max(np.max(ax - hi, initial=0.0), np.max(lo - ax, initial=0.0)))
        feasible = status_val in (1, 2) and eq_res <= 1e-8 and viol <= 1e-8
        if not feasible:
            status = f"{status} (polishing {'failed' if res.info.status_polish < 0 else 'off'})"
        sol = _QPSolution(status_val in (1, 2), status, self._unflat(x + self.rvec), iters,
                          elapsed, x, feasible=feasible)
        if finish:
            sol = self.finish(sol)
        return sol


def _relaxed(segs, order, start, end, vs, ve, dur, width, opts: SmoothOptions):
    """Solve without the speed/acceleration bounds, then without the corridor: ``(control
    points, durations, what was returned, OSQP iterations, QP solves)``."""
    n_it = 0
    for k, (use_corridor, note) in enumerate((
            (True, "the curve without the speed and acceleration bounds"),
            (False, "the curve without the corridor and bounds"))):
        qp = _QP(segs, order, start, end, vs, ve, None, None, use_corridor=use_corridor,
                 width=width, regularization=opts.regularization, options=opts)
        sol = qp.solve(dur)
        n_it += sol.iterations
        if sol.ok:
            return sol.control_points, dur, note, n_it, k + 1
    # equality-constrained QP without a corridor is always solvable; fall back to the
    # reference points only if OSQP itself failed
    return np.stack([s.ref for s in segs]), dur, "the reference control points", n_it, 2
