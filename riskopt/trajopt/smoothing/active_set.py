"""The exact active-set finisher of the smoothing QP, and its certificate.

ADMM (OSQP) stops far from the minimiser of the ill-conditioned min-snap QP, so every
allocation is decided on the exact optimum: a primal active-set method from the ADMM point
(:func:`_finish`, on the working sets of :mod:`~riskopt.trajopt.smoothing.kkt`), certified by a
duality-gap bound (:func:`_certify`); block exchanges on one factorisation re-solve a nearby
allocation from the last active set (:meth:`_ExactSolves.solve_active`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import splu

from .kkt import (
    _KKT,
    _bordered_solve,
    _BorderedSet,
    _fill_sdiag,
    _regularized_solve,
    _WorkingSet,
    _worst,
)
from .options import SmoothOptions

logger = logging.getLogger("riskopt.trajopt.smoothing")


@dataclass
class _QPSolution:
    """One solve of the smoothing QP (OSQP, then possibly the exact finisher)."""

    ok: bool                              # OSQP converged: usable for the limit checks
    status: str
    control_points: np.ndarray | None     # (m, 8, 2)
    iterations: int
    solve_time: float
    x: np.ndarray | None = None
    certified: bool = False               # exact optimum, KKT conditions checked
    feasible: bool = False                # meets every constraint to 1e-9
    exact: bool = False                   # the finisher's exact working-set solution


def _certify(Pf, q, A, lo, hi, eq, up, low, x_reg, lam, scale_u, scale_l):
    """Certify the active-set solution with a duality-gap bound.

    ``x_reg, lam`` solve the working-set problem with the dual regularisation: a KKT pair
    (stationary, multipliers correctly signed, the other rows feasible) of the QP whose held
    rows are moved to ``b' = A_W x_reg``.  The value function ``v(b)`` is convex with
    subgradient ``-lam``, so ``v(b) >= f(x_reg) - lam · (b - b')``: a lower bound on the true
    optimum, as exact as the pair's stationarity.  (Multipliers recomputed at ``x``, or the
    Lagrangian dual ``-½ wᵀP⁻¹w - lam · b``, are no better: at the exact solution the
    stationarity residual cannot be pushed below about 1e-3 relative in double precision
    when the tie-breaker is weaker than 1e-9.)
    ``x``: the held rows at their true bounds, by a direct sparse KKT solve
    (regularised LU plus iterative refinement on the exact matrix), checked feasible to 1e-9
    (relative), else the rows it crosses are returned (``("cross", upper rows, lower rows)``:
    the working set was incomplete).  Returns ``("ok", x, gap)`` with ``gap = |f(x) - bound|``
    relative to the objective's scale ``|½xᵀPx| + |qᵀx|`` (two-sided: the regularised pair is
    stationary only to the accuracy of the ill-conditioned solves, which puts some noise on
    the bound; :data:`SmoothOptions.certify_gap` decides), or None if the KKT matrix is singular.
    """
    n = Pf.shape[0]
    rows = np.flatnonzero(eq | up | low)
    aw = A[rows]
    b = np.where(eq[rows] | up[rows], hi[rows], lo[rows])
    z = _regularized_solve(Pf, aw, q, b, delta=1e-12, refine=3)
    if z is None:
        return None
    x = z[:n]
    ax = A @ x
    fin_u, fin_l = np.isfinite(hi), np.isfinite(lo)
    over = np.where(fin_u & ~up, (ax - hi) / scale_u, 0.0)
    under = np.where(fin_l & ~low, (lo - ax) / scale_l, 0.0)
    if max(float(over.max()), float(under.max())) > 1e-9:
        # the working set is incomplete: its exact solution crosses these rows
        return "cross", np.flatnonzero(over > 1e-9), np.flatnonzero(under > 1e-9)

    def f(v: np.ndarray) -> tuple[float, float]:
        quad = 0.5 * float(v @ (Pf @ v))
        lin = float(q @ v)
        return quad + lin, abs(quad) + abs(lin)

    f_x, size = f(x)
    f_reg, _ = f(x_reg)
    bound = f_reg - float(lam[rows] @ (b - aw @ x_reg))
    return "ok", x, abs(f_x - bound) / max(size, 1e-300)


def _finish(P, q, A, lo, hi, x, y, *, opts: SmoothOptions, max_steps: int = 400,
            guess: tuple | None = None, sdiag: dict | None = None):
    """Exact optimum of ``min ½xᵀPx + qᵀx`` s.t. ``lo <= Ax <= hi`` from an ADMM point.

    A primal active-set method (``P`` upper triangular; equality rows ``lo == hi`` always
    active) in range-space form: the equality KKT matrix is factored once (:class:`_KKT`) and
    the working set of inequality rows enters through its Schur complement, updated a row at a
    time (:class:`_WorkingSet`), so a step costs a sparse solve for an entering row plus a
    small dense Cholesky solve.  The start ``x`` is OSQP's solution of the QP with its
    inequality bounds tightened, so it is feasible; the working set starts as the rows with a
    non-negligible OSQP multiplier (and ``guess``, e.g. the previous solve's active set).  Each
    step moves towards the optimum on the working set as far as the other rows allow (ratio
    test; the blocking row joins the set); at a full step the row with the most wrongly
    signed multiplier leaves (except a row released twice already: degenerate, its multiplier
    zero to rounding -- without this, releasing it and adding it back when the exact solution
    crosses it can cycle), or, if none, the point is the certified optimum (KKT conditions:
    feasibility to 1e-9, multiplier signs).  The min-snap QP is very ill-conditioned in the
    long-wavelength directions (the condition number of its reduced Hessian grows like
    ``m⁸``), so ADMM stops with small residuals far from the minimiser; this step gives the
    exact optimum.

    Returns ``(x, y, certified, steps, (up, low))``, ``y`` in OSQP's sign convention (upper
    bound active: ``y > 0``) and the final working set.
    """
    Pf = (P + P.T - sparse.diags(P.diagonal())).tocsc()
    A = A.tocsr()
    n = Pf.shape[0]
    eq = lo == hi
    eq_rows = np.flatnonzero(eq)
    fin_u = np.isfinite(hi)
    fin_l = np.isfinite(lo)
    y = np.asarray(y, dtype=float)
    ymax = float(np.max(np.abs(y))) if len(y) else 0.0
    up = ~eq & fin_u & (y > 1e-9 * ymax)
    low = ~eq & fin_l & (y < -1e-9 * ymax) & ~up
    if guess is not None and len(guess[0]) == len(lo):
        up |= guess[0] & ~eq & fin_u & ~low
        low |= guess[1] & ~eq & fin_l & ~up
    x = np.asarray(x, dtype=float).copy()
    scale_u = 1.0 + np.abs(np.where(fin_u, hi, 0.0))
    scale_l = 1.0 + np.abs(np.where(fin_l, lo, 0.0))
    start = np.flatnonzero(up | low)
    ws = None
    if sdiag and len(start) >= opts.bordered_min:
        # a warm start: the held rows in one factorisation (_BorderedSet)
        try:
            ws = _BorderedSet(Pf, q, A, eq_rows, hi[eq_rows], start,
                              np.where(up[start], hi[start], lo[start]), sdiag,
                              dual_reg=opts.dual_reg)
        except RuntimeError:
            ws = None
    if ws is None:
        try:
            kkt = _KKT(Pf, A[eq_rows], hi[eq_rows], q)
        except RuntimeError:
            return x, y, False, 0, None
        ws = _WorkingSet(kkt, A, sdiag, dual_reg=opts.dual_reg)
        for i in start:
            ws.add(int(i))
    lam = np.zeros(len(lo))
    removed = np.zeros(len(lo), dtype=np.int64)
    for step in range(1, max_steps + 1):
        rows = np.asarray(ws.rows, dtype=np.int64)
        b = np.where(up[rows], hi[rows], lo[rows])
        try:
            with np.errstate(over="ignore", invalid="ignore"):     # checked just below
                z, mu = ws.solve(b)
        except np.linalg.LinAlgError:
            if not isinstance(ws, _BorderedSet):
                return x, lam, False, step, None
            # dependent rows on the bordered base: the row-at-a-time working set copes
            try:
                kkt = _KKT(Pf, A[eq_rows], hi[eq_rows], q)
            except RuntimeError:
                return x, lam, False, step, None
            held = ws.rows
            ws = _WorkingSet(kkt, A, sdiag, dual_reg=opts.dual_reg)
            for i in held:
                ws.add(int(i))
            rows = np.asarray(ws.rows, dtype=np.int64)
            with np.errstate(over="ignore", invalid="ignore"):
                z, mu = ws.solve(b)
        xs = z[:n]
        if not np.all(np.isfinite(xs)):
            return x, lam, False, step, None
        lam = np.zeros(len(lo))
        lam[eq_rows] = z[n:]
        lam[rows] = mu
        p = xs - x
        ax, ap = A @ x, A @ p
        ratio = np.full(len(lo), np.inf)
        mu_ = ~eq & ~up & fin_u & (ap > 0)
        ratio[mu_] = np.maximum(hi[mu_] - ax[mu_], 0.0) / ap[mu_]
        ratio_l = np.full(len(lo), np.inf)
        ml = ~eq & ~low & fin_l & (ap < 0)
        ratio_l[ml] = np.maximum(lo[ml] - ax[ml], 0.0) / ap[ml]
        iu, il = int(np.argmin(ratio)), int(np.argmin(ratio_l))
        alpha = min(1.0, ratio[iu], ratio_l[il])
        x = x + alpha * p
        if alpha < 1.0:
            if ratio[iu] <= ratio_l[il]:
                up[iu] = True
                ws.add(iu)
            else:
                low[il] = True
                ws.add(il)
            continue
        axx = A @ x
        over = np.where(fin_u & ~up & ~eq, (axx - hi) / scale_u, -np.inf)
        under = np.where(fin_l & ~low & ~eq, (lo - axx) / scale_l, -np.inf)
        k_o, k_u = int(np.argmax(over)), int(np.argmax(under))
        if max(over[k_o], under[k_u]) > 1e-9:      # a row violated from the start
            if over[k_o] >= under[k_u]:
                up[k_o] = True
                ws.add(k_o)
            else:
                low[k_u] = True
                ws.add(k_u)
            continue
        tol_d = 1e-9 * max(1.0, float(np.max(np.abs(mu))) if len(mu) else 1.0)
        wrong = np.where(up, -lam, 0.0) + np.where(low, lam, 0.0)
        # anti-cycling: a row released twice already whose multiplier is wrong by little
        # (relative to the largest) is degenerate -- its multiplier is zero to rounding, and
        # the optimum without it crosses it --: it stays, with multiplier 0
        stuck = (removed >= 2) & (wrong <= max(opts.degenerate * (float(np.max(np.abs(mu)))
                                                              if len(mu) else 0.0),
                                               10.0 * tol_d))
        wrong[stuck] = 0.0
        lam[stuck] = 0.0
        k = int(np.argmax(wrong))
        if wrong[k] <= tol_d:
            # certify on the exact solution of the final working set (direct KKT solve)
            out = _certify(Pf, q, A, lo, hi, eq, up, low, xs, lam, scale_u, scale_l)
            if out is None:
                return x, lam, False, step, None
            if out[0] == "cross":              # add the rows the exact solution crosses
                for i in out[1][:8]:
                    up[i] = True
                    ws.add(int(i))
                for i in out[2][:8]:
                    if not up[i]:
                        low[i] = True
                        ws.add(int(i))
                continue
            # the exact, feasible solution of the working set; certified by the gap bound
            return out[1], lam, bool(out[2] <= opts.certify_gap), step, (up.copy(), low.copy(),
                                                                     out[2])
        up[k] = False
        low[k] = False
        removed[k] += 1
        ws.remove(k)
    return x, lam, False, max_steps, None


class _ExactSolves:
    """The exact solves of :class:`~riskopt.trajopt.smoothing.qp._QP` (a base class of it): the
    active-set finisher from an ADMM point (:meth:`finish`) or an exact start
    (:meth:`finish_exact`), block exchanges on the last active set (:meth:`solve_active`) and
    its certification (:meth:`certify_active`).

    They use the QP's state: ``opts``, ``n_rows``, ``nv``, ``rvec``, ``_ineq``, ``_last``,
    ``_pending``, ``_active``, ``_sdiag``, ``finish_budget``, ``last_gap``, ``finish_steps``
    and its :meth:`_scaled_kkt`, :meth:`matrices` and :meth:`_unflat`.
    """

    def solve_active(self, dur: np.ndarray, *, start: tuple | None = None, rounds: int = 6,
                     rebases: int = 0) -> _QPSolution | None:
        """The exact optimum for ``dur`` found by block exchanges of held rows from the last
        active set (:meth:`state`) or ``start``, or None.

        One sparse KKT factorisation on the equality rows and the held rows (regularised LU,
        iterative refinement on the exact matrix, as in :func:`_certify`); the point is the
        optimum when it meets every other row (to 1e-9 relative) and the held rows'
        multipliers have the right signs (to ``SmoothOptions.degenerate`` of the largest).  An exchange
        holds the rows the point crosses and releases the wrongly signed ones, through a
        small dense Schur complement on the same factorisation (a released row's multiplier
        is constrained to 0); after ``SmoothOptions.active_changes`` changes the held rows are factored
        anew (at most ``rebases`` times), and after ``rounds`` exchanges on one factorisation
        it gives up.  Much cheaper than :meth:`finish` when the durations changed a little;
        the solution is exact but not certified (no duality-gap bound)."""
        active = self._active if start is None else start
        if active is None or len(active[0]) != self.n_rows:
            return None
        t0 = time.perf_counter()
        Pf, q, A, lo, hi, sc = self._scaled_kkt(dur)
        n = self.nv
        eq = ~self._ineq
        fin_u, fin_l = np.isfinite(hi), np.isfinite(lo)
        scale_u = 1.0 + np.abs(np.where(fin_u, hi, 0.0))
        scale_l = 1.0 + np.abs(np.where(fin_l, lo, 0.0))
        up = active[0] & fin_u & ~eq
        low = active[1] & fin_l & ~eq & ~up
        delta = 1e-12
        for _ in range(rebases + 1):
            up0, low0 = up.copy(), low.copy()
            base = np.flatnonzero(eq | up0 | low0)
            pos = np.full(self.n_rows, -1)
            pos[base] = np.arange(len(base))
            aw = A[base]
            nb = n + len(base)
            kk = sparse.bmat([[Pf + delta * sparse.identity(n), aw.T],
                              [aw, -delta * sparse.identity(len(base))]], format="csc")
            k0 = sparse.bmat([[Pf, aw.T], [aw, None]], format="csc")
            try:
                lu = splu(kk)
            except RuntimeError:
                return None
            r0 = np.concatenate([-q, np.where(up0[base] | eq[base], hi[base], lo[base])])
            added: list[int] = []          # rows held beyond the base
            released: list[int] = []       # base rows let go (their multiplier fixed at 0)
            cols: dict[int, np.ndarray] = {}   # K⁻¹ Cᵀ per change
            for _ in range(rounds + 1):
                chg = added + released
                cmat = np.zeros((len(chg), nb))
                for k, i in enumerate(chg):
                    if pos[i] >= 0:
                        cmat[k, n + pos[i]] = 1.0
                    else:
                        cmat[k, A.indices[A.indptr[i]:A.indptr[i + 1]]] = \
                            A.data[A.indptr[i]:A.indptr[i + 1]]
                    if i not in cols:
                        cols[i] = lu.solve(cmat[k])
                cval = np.array([(hi[i] if up[i] else lo[i]) if pos[i] < 0 else 0.0
                                 for i in chg])
                zc = np.array([cols[i] for i in chg]).reshape(len(chg), nb).T   # (nb, k)
                cmat = sparse.csr_matrix(cmat)
                s = np.asarray(cmat @ zc)
                # held rows can be dependent (the velocity control points on either side of a
                # joint): a relative 1e-10 dual regularisation keeps their Schur block regular
                held_new = np.array([pos[i] < 0 for i in chg], dtype=bool)
                s[np.diag_indices(len(chg))] += np.where(
                    held_new, 1e-10 * np.abs(np.diag(s)) + 1e-300, 0.0)
                try:
                    z, nu = _bordered_solve(lu, cmat, zc, s, r0, cval)
                    for _ in range(2):
                        rt = r0 - (k0 @ z + (cmat.T @ nu if chg else 0.0))
                        dz, dnu = _bordered_solve(lu, cmat, zc, s, rt, cval - cmat @ z)
                        z, nu = z + dz, nu + dnu
                except np.linalg.LinAlgError:
                    logger.debug("QP: active-set exchanges: dependent rows")
                    return None            # dependent changes: the finisher handles them
                if not (np.all(np.isfinite(z)) and np.all(np.isfinite(nu))):
                    return None
                x = z[:n]
                lam = np.zeros(self.n_rows)
                lam[base] = z[n:]
                for i, v in zip(chg, nu, strict=True):
                    if pos[i] < 0:
                        lam[i] = v
                ax = A @ x
                v_up = np.where(fin_u & ~up & ~eq, (ax - hi) / scale_u, 0.0)
                v_lo = np.where(fin_l & ~low & ~eq, (lo - ax) / scale_l, 0.0)
                held = up | low
                tol = self.opts.degenerate * max(float(np.max(np.abs(lam[held]))) if held.any()
                                        else 0.0, 1e-300)
                v_w = np.where(up, -lam, 0.0) + np.where(low, lam, 0.0)
                # the worst few of each kind per exchange: the crossed rows of one contact
                # come in clusters, and holding them all at once overshoots
                over, under, wrong = (_worst(v, 1e-9 if k < 2 else tol, self.opts.active_block)
                                      for k, v in enumerate((v_up, v_lo, v_w)))
                if not (over.any() or under.any() or wrong.any()):
                    self._active = (up, low)
                    self._last = (x.copy(), lam.copy(), sc)
                    self._pending = None
                    return _QPSolution(True, "solved (exact on the active set, not certified)",
                                       self._unflat(x + self.rvec), 0,
                                       time.perf_counter() - t0, x, feasible=True,
                                       exact=True)
                for i in np.flatnonzero(over | under):
                    up[i], low[i] = bool(over[i]), bool(under[i])
                    if pos[i] >= 0:
                        if up[i] != up0[i]:
                            logger.debug("QP: active-set exchanges: a row at its other bound")
                            return None    # held at its other bound: not this simple
                        released.remove(i)  # a released base row back at its bound
                        cols.pop(i, None)
                    else:
                        added.append(i)
                for i in np.flatnonzero(wrong):
                    up[i] = low[i] = False
                    if pos[i] >= 0:
                        released.append(i)
                    else:
                        added.remove(i)
                        cols.pop(i, None)
                if len(added) + len(released) > self.opts.active_changes:
                    break                  # factor the held rows anew
            else:
                logger.debug("QP: active-set exchanges: %d rounds (%d held, %d released)",
                             rounds, len(added), len(released))
                return None                # exchanges cycle, or too slowly
        logger.debug("QP: active-set exchanges: more than %d changes", self.opts.active_changes)
        return None

    def certify_active(self, dur: np.ndarray) -> _QPSolution | None:
        """Certify the last exact solution (:meth:`solve_active`) for ``dur`` as the finisher
        does (:func:`_certify`), without its steps: the working-set problem with the dual
        regularisation ``SmoothOptions.dual_reg S_ii`` on the held rows (``S_ii`` as the finisher last
        computed them, :func:`_fill_sdiag` for the others) solved by one sparse KKT
        factorisation; None when its multipliers are wrongly signed or it is not feasible."""
        if self._active is None or len(self._active[0]) != self.n_rows or not self._sdiag:
            return None
        t0 = time.perf_counter()
        Pf, q, A, lo, hi, sc = self._scaled_kkt(dur)
        n = self.nv
        eq = ~self._ineq
        up, low = self._active
        rows = np.flatnonzero(eq | up | low)
        held = ~eq[rows]
        eq_rows = np.flatnonzero(eq)
        try:
            _fill_sdiag(self._sdiag, Pf, q, A, eq_rows, hi[eq_rows], rows[held])
        except RuntimeError:
            return None
        dreg = np.array([self.opts.dual_reg * abs(self._sdiag[int(i)]) if h else 0.0
                         for i, h in zip(rows, held, strict=True)])
        aw = A[rows]
        b = np.where(up[rows] | eq[rows], hi[rows], lo[rows])
        z = _regularized_solve(Pf, aw, q, b, delta=1e-10, dreg=dreg, refine=2)
        if z is None:
            return None
        lam = np.zeros(self.n_rows)
        lam[rows] = z[n:]
        mu = lam[rows[held]]
        tol_d = 1e-9 * max(1.0, float(np.max(np.abs(mu))) if len(mu) else 1.0)
        wrong = np.where(up, -lam, 0.0) + np.where(low, lam, 0.0)
        # wrongly signed by little (relative): degenerate, multiplier 0 (as the finisher)
        if np.any(wrong > max(self.opts.degenerate * (float(np.max(np.abs(mu))) if len(mu) else 0.0),
                              10.0 * tol_d)):
            return None
        lam[wrong > tol_d] = 0.0
        fin_u, fin_l = np.isfinite(hi), np.isfinite(lo)
        out = _certify(Pf, q, A, lo, hi, eq, up, low, z[:n], lam,
                       1.0 + np.abs(np.where(fin_u, hi, 0.0)),
                       1.0 + np.abs(np.where(fin_l, lo, 0.0)))
        if out is None or out[0] != "ok":
            return None
        x, gap = out[1], out[2]
        certified = bool(gap <= self.opts.certify_gap)
        self._last = (x.copy(), lam.copy(), sc)
        self.last_gap = gap
        status = "solved (KKT certified)" if certified else \
            f"solved (active set; duality-gap bound {gap:.1e}, not certified)"
        logger.debug("QP: certified on the active set (%d rows), gap %.1e", int(held.sum()), gap)
        return _QPSolution(True, status, self._unflat(x + self.rvec), 0,
                           time.perf_counter() - t0, x, certified=certified, feasible=True,
                           exact=True)

    def finish_exact(self, dur: np.ndarray) -> _QPSolution:
        """The finisher (warm: the last active set) started from the last solution, which
        must be an exact, feasible one for these durations (:meth:`solve_active`): no ADMM
        solve first."""
        P, q, A, lo, hi, p_data, _, _ = self.matrices(dur)
        sc = 1.0 / float(np.max(np.abs(p_data)))
        x, y, _ = self._last
        self._pending = (P * sc, q * sc, A, lo, hi, x, y)
        return self.finish(_QPSolution(True, "exact start", self._unflat(x + self.rvec), 0,
                                       0.0, x, feasible=True, exact=True))

    def finish(self, sol: _QPSolution) -> _QPSolution:
        """Run the exact finisher from the last ADMM solution (warm: the last active set)."""
        if self._pending is None:
            return sol
        P, q, A, lo, hi, x, y = self._pending
        t0 = time.perf_counter()
        guess = self._active
        if guess is not None and len(guess[0]) == len(lo):
            # of the last active set, only the rows near their bound at the new point: a
            # stale row can lead the active-set steps far astray
            ax = A @ x
            su = 1.0 + np.abs(np.where(np.isfinite(hi), hi, 0.0))
            sl = 1.0 + np.abs(np.where(np.isfinite(lo), lo, 0.0))
            with np.errstate(invalid="ignore"):
                guess = (guess[0] & ((hi - ax) / su <= self.opts.guess_slack),
                         guess[1] & ((ax - lo) / sl <= self.opts.guess_slack))
        xf, yf, certified, steps, active = _finish(P, q, A, lo, hi, x, y, opts=self.opts,
                                                   guess=guess,
                                                   max_steps=self.finish_budget,
                                                   sdiag=self._sdiag)
        logger.debug("QP: OSQP %s after %d iterations; finisher %d step(s), %s", sol.status,
                     sol.iterations, steps, "certified" if certified else "NOT certified")
        self.finish_steps += steps
        elapsed = sol.solve_time + time.perf_counter() - t0
        if active is None:
            return _QPSolution(sol.ok, sol.status, sol.control_points, sol.iterations, elapsed,
                               sol.x, feasible=sol.feasible)
        self._active = active[:2]
        self._last = (xf.copy(), yf.copy(), self._last[2])
        self._pending = None
        self.last_gap = active[2]
        status = "solved (KKT certified)" if certified else \
            f"solved (active set; duality-gap bound {active[2]:.1e}, not certified)"
        return _QPSolution(True, status, self._unflat(xf + self.rvec), sol.iterations, elapsed,
                           xf, certified=certified, feasible=True, exact=True)
