r"""The quadrotor NLP written stage by stage, for FATROP's Riccati recursion.

:class:`StageWise` is the same optimal-control problem as
:class:`~riskopt.trajopt.ocp.transcription.MultipleShooting` (same variables, constraints,
bounds and objective; its interface speaks the multiple-shooting layout), laid out as FATROP
needs it: stage ``k`` holds ``(x_k, T_k, C_k, u_k)`` with the free final time ``T_k`` and the
cumulative risk ``C_k`` carried as states (``T_{k+1} = T_k``, ``C_{k+1} = C_k + r_k``), the
gap-closing constraint ``z_{k+1} - F(z_k, u_k) = 0`` first and then the stage's own
constraints (path limits at ``x_k``, the RK4 sub-step limits of interval ``k``, the Hermite
control points next to node ``k``, the rotation per interval ``|omega_k| h``).  Every constraint
that the multiple-shooting NLP writes on ``x_{k+1}`` is written on node ``k + 1``'s own
variables, except the interval's risk, which reads ``x_{k+1}`` through the RK4 step (``r_k =
r(x_k, Phi(x_k, u_k, h), h)``: equal at every dynamically feasible point).

FATROP (``nlpsol("fatrop")``, shipped with casadi) factors the KKT system by a stage-wise
Riccati recursion instead of MUMPS.  Any FATROP failure re-solves the same bounds with IPOPT
(the multiple-shooting NLP, built on first need): the status says which solver produced the
answer (``_Raw.solver``).  The input-rate regulariser (point-mass exploration only) couples
neighbouring stages and is not written here: a solve with it goes to IPOPT.

Measured (``examples/benchmarks/bench_nlp.py``): with CasADi's own derivatives of this program
(evaluated on its virtual machine, about 0.25 s per Hessian at ``N = 100``) FATROP is far
slower per iteration than IPOPT with the compiled structured kernels, and it did not converge
on the quadrotor NLP where IPOPT does (it stalled inside one iteration, beyond its
``max_iter``, on two shipped problems; see :mod:`riskopt.trajopt.ocp`); it stays an option,
IPOPT the default.  Compiled per-stage derivative kernels (as :mod:`._structured` does for
IPOPT) passed as ``hess_lag``/``jac_g`` are the next step if FATROP is pursued.
"""

from __future__ import annotations

import logging
import time as _time
from collections.abc import Mapping
from typing import Any

import numpy as np

from .options import DEFAULT_OPTIONS, PlannerOptions
from .transcription import (
    _CASADI_LOCK,
    _NP,
    _P_JS,
    _P_REG,
    _P_WE,
    _P_WR,
    _P_WT,
    _P_YAW,
    SOLVER_CLASSES,
    MultipleShooting,
    _call,
    _casadi,
    _Raw,
    _Spec,
    ipopt_options,
)

__all__ = ["StageWise"]

logger = logging.getLogger(__name__)


class StageWise(MultipleShooting):
    """The quadrotor NLP of ``spec`` solved by FATROP, IPOPT as the fallback.

    Parameters
    ----------
    spec : _Spec
        What fixes the NLP's structure (a quadrotor).
    options : mapping
        CasADi ``nlpsol`` options of the IPOPT fallback
        (:func:`~riskopt.trajopt.ocp.options.solver_options`); FATROP's own come from
        ``tuning`` and the ``fatrop.*`` keys.
    tuning : PlannerOptions, optional
    """

    def __init__(self, spec: _Spec, options: Mapping[str, Any],
                 tuning: PlannerOptions = DEFAULT_OPTIONS):
        self._ipopt: MultipleShooting | None = None
        super().__init__(spec, options, tuning)

    # -- the stage-wise program -----------------------------------------------------------
    def _make_solvers(self) -> None:
        ca = _casadi()
        nx, nu, N = self.nx, self.nu, self.N
        fns = self._fns
        spec = self.spec
        nz = nx + 2
        xs = ca.SX.sym("x", nz)
        us = ca.SX.sym("u", nu)
        ps = ca.SX.sym("p", _NP)
        x, T, C = xs[0:nx], xs[nx], xs[nx + 1]
        h = T / N
        xn, mid = fns["step"](x, us, h)
        r = fns["risk"](x, xn, h, ps)
        f_dyn = ca.Function("stage_dyn", [xs, us, ps], [ca.vertcat(xn, T, C + r)])
        f_mid = ca.Function("stage_mid", [xs, us], [mid])
        coords = list(self.herm_coords)
        ctrl_a = (x[0:3] + h * x[3:6] / 3)[coords]
        ctrl_b = (x[0:3] - h * x[3:6] / 3)[coords]
        f_node = ca.Function("stage_node", [xs], [fns["path"](x, ca.SX.zeros(nu)), ctrl_a,
                                                   ctrl_b, x[10:13] * h])
        f_pow = ca.Function("stage_power", [xs, us], [fns["power"](us) * h])

        Z = [ca.MX.sym(f"z{k}", nz) for k in range(N + 1)]
        U = [ca.MX.sym(f"u{k}", nu) for k in range(N)]
        P = ca.MX.sym("p", _NP)
        w, g, gidx, eq = [], [], [], []
        n_path = len(self.path_names)
        n_h = len(coords)
        off_path = self.n_dyn
        off_mid = off_path + self.n_path
        off_herm = off_mid + self.n_mid
        off_rot = off_herm + self.n_herm
        energy = 0
        yaw = 0
        for k in range(N + 1):
            w.append(Z[k])
            if k < N:
                w.append(U[k])
                g.append(Z[k + 1] - f_dyn(Z[k], U[k], P))
                gidx.extend([-1] * nz)
                eq.extend([True] * nz)
            path, ca_, cb, rot = f_node(Z[k])
            if k >= 1:
                g.append(path)
                gidx.extend(range(off_path + (k - 1) * n_path, off_path + k * n_path))
            if k < N and self.n_mid_per:
                g.append(f_mid(Z[k], U[k]))
                gidx.extend(range(off_mid + k * self.n_mid_per,
                                  off_mid + (k + 1) * self.n_mid_per))
            if k < N:
                g.append(ca_)
                gidx.extend(range(off_herm + k * 2 * n_h, off_herm + k * 2 * n_h + n_h))
            if k >= 1:
                g.append(cb)
                gidx.extend(range(off_herm + (k - 1) * 2 * n_h + n_h,
                                  off_herm + k * 2 * n_h))
                g.append(rot)
                gidx.extend(range(off_rot + 3 * (k - 1), off_rot + 3 * k))
            if k == 0 and spec.free_q0:
                g.append(ca.sumsqr(Z[0][6:10]))
                gidx.append(self.n_g - 1)
            eq.extend([False] * (len(gidx) - len(eq)))
            if k < N:
                energy = energy + f_pow(Z[k], U[k])
            yaw = yaw + Z[k][12] ** 2
        J = P[_P_JS] * (P[_P_WR] * Z[N][nx + 1] + P[_P_WT] * Z[0][nx] + P[_P_WE] * energy) \
            + P[_P_YAW] * yaw / (N * self.model.vehicle.max_body_rate_z ** 2)
        W = ca.vertcat(*w)
        G = ca.vertcat(*g)
        self.gidx = np.asarray(gidx, dtype=np.int64)
        if spec.free_q0:                # q0's norm is an equality too
            eq = [e or int(i) == self.n_g - 1 for e, i in zip(eq, self.gidx)]
        self.n_ws = W.shape[0]
        self.n_gs = G.shape[0]
        # stage layout <- multiple-shooting layout
        perm = []
        for k in range(N + 1):
            perm.extend(range(k * nx, (k + 1) * nx))
            perm.extend([self.i_T, self.i_C + k])
            if k < N:
                base = nx * (N + 1) + k * nu
                perm.extend(range(base, base + nu))
        self.perm = np.asarray(perm, dtype=np.int64)
        back = np.empty(self.n_w, dtype=np.int64)
        back[self.perm] = np.arange(self.n_ws)     # T: the last stage's copy
        self.back = back
        nlp = {"x": W, "p": P, "f": J, "g": G}
        fopts = {"print_level": 0, "tol": 1e-6, "max_iter": self.tuning.fatrop_max_iter,
                 "mu_init": 1e-1}
        for key, val in self.options.items():
            if key.startswith("fatrop."):
                fopts[key[len("fatrop."):]] = val
        opts = {"expand": False, "print_time": False, "error_on_fail": False,
                "structure_detection": "auto", "equality": eq, "fatrop": fopts,
                "debug": False}
        self.solver = ca.nlpsol("riskopt_fatrop", "fatrop", nlp, opts)
        self._fatrop_opts = opts
        self._fatrop_nlp = nlp

    def _fatrop(self, name: str, extra: Mapping[str, Any]):
        ca = _casadi()
        opts = dict(self._fatrop_opts)
        opts["fatrop"] = {**opts["fatrop"], **dict(extra)}
        t0 = _time.perf_counter()
        solver = ca.nlpsol(name, "fatrop", self._fatrop_nlp, opts)
        self.build_time += _time.perf_counter() - t0
        return solver

    def warm_solver(self):
        with _CASADI_LOCK:
            if self._warm_solver is None:
                self._warm_solver = self._fatrop("riskopt_fatrop_warm",
                                                 {"mu_init": self.tuning.warm_mu,
                                                  "warm_start_init_point": True})
            return self._warm_solver

    def polish_solver(self):
        with _CASADI_LOCK:
            if self._polish_solver is None:
                self._polish_solver = self._fatrop("riskopt_fatrop_polish",
                                                   {"mu_init": self.tuning.polish_mu})
            return self._polish_solver

    def ipopt(self) -> MultipleShooting:
        """The same NLP for IPOPT (the fallback), built on first need."""
        with _CASADI_LOCK:
            if self._ipopt is None:
                self._ipopt = MultipleShooting(self.spec, ipopt_options(self.options),
                                               self.tuning)
                self.build_time += self._ipopt.build_time
            return self._ipopt

    def budget_index(self, lam_x: np.ndarray) -> int:
        if len(lam_x) == self.n_ws:                 # FATROP's layout: C_N is in stage N
            return int(self.perm.size - 1)
        return super().budget_index(lam_x)

    # -- layouts ------------------------------------------------------------------------
    def _gbounds(self, lbg: np.ndarray) -> np.ndarray:
        out = np.zeros(self.n_gs)
        m = self.gidx >= 0
        out[m] = lbg[self.gidx[m]]
        return out

    def solve(self, w0: np.ndarray, p: np.ndarray, bounds: Mapping[str, np.ndarray], *,
              lam_x: np.ndarray | None = None, lam_g: np.ndarray | None = None,
              polish: bool = False) -> _Raw:
        """FATROP on the stage-wise program (:meth:`solve_fatrop`); IPOPT when it fails."""
        if p[_P_REG] != 0:      # the input-rate term couples stages: not in this program
            return self.ipopt().solve(w0, p, bounds, polish=polish)
        raw = self.solve_fatrop(w0, p, bounds, lam_x=lam_x, lam_g=lam_g, polish=polish)
        if raw.success:
            return raw
        logger.info("FATROP ended %s after %d iterations; re-solving with IPOPT", raw.status,
                    raw.iterations)
        fb = self.ipopt().solve(w0, p, bounds, polish=polish)
        return _Raw(fb.w, fb.lam_x, fb.lam_g, fb.status, fb.success,
                    fb.iterations + raw.iterations, fb.time + raw.time,
                    fb.build_time + raw.build_time,
                    solver="ipopt (after fatrop: " + raw.status + ")")

    def solve_fatrop(self, w0: np.ndarray, p: np.ndarray, bounds: Mapping[str, np.ndarray], *,
                     lam_x: np.ndarray | None = None, lam_g: np.ndarray | None = None,
                     polish: bool = False) -> _Raw:
        """One FATROP solve (no fallback); ``w0`` and ``bounds`` in the multiple-shooting
        layout, the multipliers in the stage-wise one."""
        warm = lam_x is not None and lam_g is not None and len(lam_x) == self.n_ws \
            and len(lam_g) == self.n_gs
        solver, built = self._pick_solver(warm, polish)
        w0 = self._start_point(w0, p, bounds)
        args = {"x0": w0[self.perm], "p": p, "lbx": bounds["lbx"][self.perm],
                "ubx": bounds["ubx"][self.perm], "lbg": self._gbounds(bounds["lbg"]),
                "ubg": self._gbounds(bounds["ubg"])}
        if warm:
            args["lam_x0"] = lam_x
            args["lam_g0"] = lam_g
        t0 = _time.perf_counter()
        x, lx, lg, status, success, iters = _call(solver, args, self.n_ws, self.n_gs, "FATROP")
        w = w0 if x is None else x[self.back]
        if not np.all(np.isfinite(w)):
            w, success, status = w0, False, status + " (non-finite)"
        return _Raw(w, lx, lg, status, success, iters, _time.perf_counter() - t0, built,
                    solver="fatrop")


SOLVER_CLASSES["fatrop"] = StageWise
