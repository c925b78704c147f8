r"""The transcription of the optimal-control problem into an NLP: RK4 multiple shooting.

:class:`MultipleShooting` builds one NLP per :class:`_Spec` (model, nodes, RK4 sub-steps, risk
sub-samples, zones, terrain, risk mode): states ``x_0 .. x_N``, held inputs, the free final time
and the cumulative risk, with the dynamics, path, Hermite-curve and rotation constraints
described in :mod:`riskopt.trajopt.ocp`; it assembles the bounds of a boundary-value problem
(:class:`_Bounds`), runs IPOPT (cold, primal-dual warm, or from a small barrier) and returns
the raw solution (:class:`_Raw`).  :data:`TRANSCRIPTIONS` maps each
:class:`~riskopt.trajopt.ocp.result.Transcription` to its class; :func:`_get_nlp` caches the
built NLPs.  CasADi is imported on the first build.
"""

from __future__ import annotations

import hashlib
import logging
import math
import threading
import time as _time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...dynamics import ModelKind, Trajectory, Vehicle, make_model
from ...errors import MissingDependencyError
from ...exposure import Per
from . import _structured
from .options import DEFAULT_OPTIONS, PlannerOptions, options_key
from .result import Transcription
from .risk_model import smoothed_density
from .zones3d import nlp_terms

__all__ = ["MultipleShooting", "TRANSCRIPTIONS"]

logger = logging.getLogger(__name__)

# parameter vector layout
_P_WR, _P_WT, _P_WE, _P_JS, _P_KAPPA, _P_REG, _P_EPSV, _P_YAW = range(8)
_NP = 8


def _casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a dependency
        raise MissingDependencyError("casadi", "the trajectory NLP") from exc
    return casadi


@dataclass(frozen=True)
class _Spec:
    """Everything that fixes the NLP's structure (hashable; one compiled NLP per spec)."""

    kind: str
    vehicle: Vehicle
    nodes: int
    steps: int
    subsamples: int
    circles: tuple            # ((cx, cy, r, w, profile, ((param, value), ...)), ...)
    polygons: tuple           # ((w, size, ((nx, ny, b), ...)), ...) convex pieces
    terrain: tuple | None     # (x_min, x_max, y_min, y_max)
    per: str
    free_q0: bool
    extras: Any = None        # zones3d.Zones3D: bands, motion, windows, hard zones (or None)


@dataclass(frozen=True)
class _Raw:
    """One IPOPT solve."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    status: str
    success: bool
    iterations: int
    time: float
    build_time: float = 0.0      # of the warm-start solver, when this solve created it
    solver: str = "ipopt"        # the solver that produced ``w`` ("fatrop", "ipopt", ...)


def ipopt_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """The nlpsol options IPOPT takes: ``options`` without FATROP's (``fatrop.*``)."""
    return {k: v for k, v in options.items() if not str(k).startswith("fatrop.")}


def _hermite_w(tau: float) -> tuple[float, float, float, float]:
    t2, t3 = tau * tau, tau ** 3
    return 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2


class MultipleShooting:
    """A built RK4 multiple-shooting NLP: IPOPT solver(s), variable and constraint layout,
    bounds assembly.

    Parameters
    ----------
    spec : _Spec
        What fixes the NLP's structure.
    options : mapping
        CasADi ``nlpsol`` options (:func:`~riskopt.trajopt.ocp.options.solver_options`).
    tuning : PlannerOptions, optional
        The planner's tuning (barrier starts, rotation and margins of the bounds).
    """

    transcription = Transcription.MULTIPLE_SHOOTING

    def __init__(self, spec: _Spec, options: Mapping[str, Any],
                 tuning: PlannerOptions = DEFAULT_OPTIONS):
        ca = _casadi()
        t0 = _time.perf_counter()
        self.spec = spec
        self.options = dict(options)
        self.tuning = tuning
        model = make_model(spec.kind, spec.vehicle)
        self.model = model
        nx, nu, N = model.nx, model.nu, spec.nodes
        self.nx, self.nu, self.N = nx, nu, N
        quad = model.kind is ModelKind.QUADROTOR
        self.quad = quad

        x = ca.SX.sym("x", nx)
        x1 = ca.SX.sym("x1", nx)
        u = ca.SX.sym("u", nu)
        h = ca.SX.sym("h")
        p = ca.SX.sym("p", _NP)
        pcs = model.path_constraints(x1, u)
        self.path_names = tuple(c.name for c in pcs)
        self.path_lower = np.array([c.lower for c in pcs], dtype=float)
        self.path_upper = np.array([c.upper for c in pcs], dtype=float)
        f_path = ca.Function("path", [x1, u], [ca.vertcat(*[c.expr for c in pcs])])
        # state-only path constraints also hold at the RK4 sub-step states inside each interval
        state_only = [i for i, c in enumerate(pcs) if not ca.depends_on(c.expr, u)]
        self.mid_index = tuple(state_only)
        xi = x
        mids = []
        for j in range(spec.steps):
            xi = model.rk4(xi, u, h / spec.steps, steps=1)
            if j < spec.steps - 1 and state_only:
                cm = model.path_constraints(xi, u)
                mids.extend(cm[i].expr for i in state_only)
        xn = xi
        if quad:
            q = xn[6:10]
            xn = ca.vertcat(xn[0:6], q / ca.sqrt(ca.sumsqr(q)), xn[10:13])
        self.n_mid_per = len(mids)
        f_step = ca.Function("step", [x, u, h], [xn, ca.vertcat(*mids) if mids else ca.SX(0, 1)])

        # risk of one interval: midpoint rule on the Hermite curve
        M = spec.subsamples
        p0, v0, pe, ve = x[0:2], x[3:5], x1[0:2], x1[3:5]
        risk_step, risk_smooth = 0, 0
        for j in range(M):
            tau = (j + 0.5) / M
            a00, a10, a01, a11 = _hermite_w(tau)
            pos = a00 * p0 + a10 * h * v0 + a01 * pe + a11 * h * ve
            rho_step, rho_smooth = smoothed_density(ca, spec.circles, spec.polygons, pos[0],
                                                    pos[1], p[_P_KAPPA])
            if spec.per == Per.DISTANCE.value:
                d00 = 6 * tau * tau - 6 * tau
                d10 = 3 * tau * tau - 4 * tau + 1
                d11 = 3 * tau * tau - 2 * tau
                hv = d00 * (p0 - pe) + h * (d10 * v0 + d11 * ve)      # h * velocity
                weight = ca.sqrt(ca.sumsqr(hv) + (h * p[_P_EPSV]) ** 2)
            else:
                weight = h
            risk_step = risk_step + rho_step * weight
            risk_smooth = risk_smooth + rho_smooth * weight
        f_risk = ca.Function("risk", [x, x1, h, p], [(risk_step + risk_smooth) / M])
        # the same two parts apart, for the estimate only (the refinement treats them apart)
        f_risk_split = ca.Function("risk_split", [x, x1, h, p],
                                   [ca.vertcat(risk_step, risk_smooth) / M])

        # Hermite interior points for terrain / altitude
        coords = (0, 1, 2) if spec.terrain is not None else (2,)
        self.herm_coords = coords
        # inner Bezier control points of the cubic Hermite curve: inside the box they keep the
        # whole curve inside (convex hull), and unlike samples of the curve they stay linearly
        # independent of the node bounds when the flight runs along a side of the box
        ctrl = (x[0:3] + h * x[3:6] / 3, x1[0:3] - h * x1[3:6] / 3)
        pts = [pc[c] for pc in ctrl for c in coords]
        f_herm = ca.Function("herm", [x, x1, h], [ca.vertcat(*pts)])
        f_power = ca.Function("power", [u], [model.power(u)])

        X = ca.MX.sym("X", nx, N + 1)
        U = ca.MX.sym("U", nu, N)
        T = ca.MX.sym("T")
        P = ca.MX.sym("p", _NP)
        hh = T / N
        Xa, Xb = X[:, 0:N], X[:, 1:N + 1]
        xnext, mid = f_step.map(N)(Xa, U, hh)
        dyn = xnext - Xb
        path = f_path.map(N)(Xb, U)
        herm = f_herm.map(N)(Xa, Xb, hh)
        # the risk accumulates in variables C_k (C_0 = 0, C_{k+1} = C_k + r_k): a dense risk
        # row in the constraints would make every Jacobian column share a row (no colouring)
        C = ca.MX.sym("C", N + 1)
        rows = f_risk.map(N)(Xa, Xb, hh, P)
        hard = ca.MX(0, 1)
        if spec.extras is not None:    # zones in altitude and time, hard zones (zones3d)
            rows, split3d, hard = nlp_terms(ca, spec, Xa, Xb, hh, P, i_kappa=_P_KAPPA,
                                            i_epsv=_P_EPSV, n_p=_NP)
        R = C[N]
        E = ca.sum2(f_power.map(N)(U)) * hh
        u_scale = np.asarray(model.input_bounds()[1], dtype=float)
        u_scale = np.where(np.abs(u_scale) > 0, np.abs(u_scale), 1.0)
        dU = (U[:, 1:] - U[:, :-1]) / ca.DM(u_scale) if N > 1 else ca.MX.zeros(nu, 1)
        J = P[_P_JS] * (P[_P_WR] * R + P[_P_WT] * T + P[_P_WE] * E) + P[_P_REG] * ca.sumsqr(dU)
        if quad:   # yaw is a free direction of every objective: pick the profile of least rate
            J = J + P[_P_YAW] * ca.sumsqr(X[12, :]) / (N * model.vehicle.max_body_rate_z ** 2)
        g = [ca.vec(dyn), ca.vec(path), ca.vec(mid), ca.vec(herm)]
        if quad:   # rotation per interval |omega| h (resolution of the grid), nodes 1..N
            g.append(ca.vec(X[10:13, 1:N + 1] * T) / N)
        g.append(C[1:N + 1] - C[0:N] - rows.T)
        if spec.free_q0 and quad:
            g.append(ca.sumsqr(X[6:10, 0]))
        g.append(hard)
        self.n_hard = hard.shape[0]
        wvec = ca.vertcat(ca.vec(X), ca.vec(U), T, C)
        G = ca.vertcat(*g)
        self.n_w = wvec.shape[0]
        self.n_g = G.shape[0]
        self.n_dyn = nx * N
        self.n_path = len(pcs) * N
        self.n_mid = self.n_mid_per * N
        self.n_herm = 2 * len(coords) * N
        self.n_rot = 3 * N if quad else 0
        self.i_T = nx * (N + 1) + nu * N
        self.i_C = self.i_T + 1
        self._nlp = {"x": wvec, "p": P, "f": J, "g": G}
        self._fns = {"step": f_step, "path": f_path, "herm": f_herm, "power": f_power,
                     "risk": f_risk, "risk_split": f_risk_split}
        self.u_scale = u_scale
        self._warm_solver = None
        self._polish_solver = None
        self._make_solvers()
        split = ca.sum2(f_risk_split.map(N)(Xa, Xb, hh, P) if spec.extras is None
                        else split3d)
        self.parts = ca.Function("parts", [wvec, P], [split[0], split[1], E, T]).expand()
        self.rows = ca.Function("rows", [wvec, P], [rows]).expand()
        self.build_time = _time.perf_counter() - t0
        logger.debug("built NLP %s (N=%d, steps=%d, M=%d): %d variables, %d constraints, %.2f s",
                     spec.kind, N, spec.steps, M, self.n_w, self.n_g, self.build_time)

    def _make_solvers(self) -> None:
        """IPOPT on this NLP, with the structured derivatives (unless disabled)."""
        ca = _casadi()
        spec, quad, N, nx, nu = self.spec, self.quad, self.N, self.nx, self.nu
        fns = self._fns
        coords = self.herm_coords
        wvec, P, G = self._nlp["x"], self._nlp["p"], self._nlp["g"]
        opts = ipopt_options(self.options)
        self.structured = bool(opts.pop("riskopt.structured", True)) and spec.extras is None
        if self.structured:
            # per-interval kernels (compiled when a C compiler is available) instead of
            # CasADi's derivatives of the whole expanded program: same matrices, much cheaper
            tag = "ms_" + hashlib.sha256(repr((spec.kind, spec.vehicle, spec.steps,
                                               coords)).encode()).hexdigest()[:12]
            hess, jac = _structured.build_derivatives(
                quad=quad, N=N, nx=nx, nu=nu, steps_fn=fns["step"], path_fn=fns["path"],
                herm_fn=fns["herm"], power_fn=fns["power"], risk_fn=fns["risk"],
                n_path=len(self.path_names),
                n_mid=self.n_mid_per, n_herm=2 * len(coords), n_w=self.n_w, n_g=self.n_g,
                i_T=self.i_T, i_C=self.i_C, free_q0=bool(spec.free_q0 and quad),
                p_idx={"reg": _P_REG, "yaw": _P_YAW, "js": _P_JS, "we": _P_WE},
                yaw_scale=N * self.model.vehicle.max_body_rate_z ** 2 if quad else 1.0,
                u_scale=self.u_scale, n_p=_NP, compile_tag=tag)
            fG = ca.Function("g", [wvec, P], [G])
            Wj = ca.MX.sym("x", self.n_w)
            Pj = ca.MX.sym("p", _NP)
            opts["hess_lag"] = hess
            opts["jac_g"] = ca.Function("nlp_jac_g", [Wj, Pj], [fG(Wj, Pj), jac(Wj, Pj)],
                                        ["x", "p"], ["g", "jac_g_x"])
        self.solver = ca.nlpsol("riskopt_nlp", "ipopt", self._nlp, opts)

    # -- solvers -------------------------------------------------------------------------
    def warm_solver(self):
        """IPOPT with ``warm_start_init_point`` (primal-dual warm start), sharing derivatives."""
        push = self.tuning.warm_bound_push
        with _CASADI_LOCK:
            if self._warm_solver is None:
                self._warm_solver = self._derived(
                    "riskopt_nlp_warm", {"ipopt.warm_start_init_point": "yes",
                                         "ipopt.mu_init": self.tuning.warm_mu,
                                         "ipopt.warm_start_bound_push": push,
                                         "ipopt.warm_start_slack_bound_push": push,
                                         "ipopt.warm_start_mult_bound_push": push})
            return self._warm_solver

    def polish_solver(self):
        """IPOPT started at a small barrier parameter, for a guess already near the optimum
        (the lift of a converged exploration): fewer iterations than from ``mu = 0.1``."""
        with _CASADI_LOCK:
            if self._polish_solver is None:
                self._polish_solver = self._derived("riskopt_nlp_polish",
                                                    {"ipopt.mu_init": self.tuning.polish_mu})
            return self._polish_solver

    def _derived(self, name: str, defaults: Mapping[str, Any]):
        """Another IPOPT instance on the same NLP and derivative functions (no rebuild), with
        ``defaults`` for options the user did not set."""
        ca = _casadi()
        t0 = _time.perf_counter()
        opts = ipopt_options(self.options)
        opts.pop("expand", None)
        opts.pop("riskopt.structured", None)
        for key, val in defaults.items():
            opts.setdefault(key, val)
        for key, fname in (("hess_lag", "nlp_hess_l"), ("jac_g", "nlp_jac_g"),
                           ("grad_f", "nlp_grad_f")):
            try:
                opts[key] = self.solver.get_function(fname)
            except RuntimeError:  # pragma: no cover - older casadi
                pass
        solver = ca.nlpsol(name, "ipopt", self.solver.oracle(), opts)
        self.build_time += _time.perf_counter() - t0
        return solver

    def budget_index(self, lam_x: np.ndarray) -> int:
        """Index in ``lam_x`` (of a solve of this NLP) of the risk budget's bound, ``C_N``."""
        return self.i_C + self.N

    # -- layout ----------------------------------------------------------------------------
    def pack(self, X: np.ndarray, U: np.ndarray, T: float) -> np.ndarray:
        """The variable vector (the cumulative risk is filled in by :meth:`solve`)."""
        return np.concatenate([np.asarray(X, float).ravel(), np.asarray(U, float).ravel(),
                               [float(T)], np.zeros(self.N + 1)])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        nx, nu, N = self.nx, self.nu, self.N
        X = w[: nx * (N + 1)].reshape(N + 1, nx)
        U = w[nx * (N + 1): nx * (N + 1) + nu * N].reshape(N, nu)
        return X, U, float(w[self.i_T])

    def bounds(self, bc: _Bounds) -> dict[str, np.ndarray]:
        N = self.N
        model = self.model
        veh = model.vehicle
        b = bc.backoff
        xl, xu = (np.array(a, dtype=float) for a in model.state_bounds())
        xl[3:6] *= 1 - b
        xu[3:6] *= 1 - b
        if self.quad:
            # no box on the quaternion: |q| = 1 holds through the step's normalisation, and a
            # bound at qw = 1 (level flight) would push the interior point off the sphere
            xl[6:10] = -np.inf
            xu[6:10] = np.inf
            xl[10:13] *= 1 - b
            xu[10:13] *= 1 - b
            if bc.rate_cap is not None:
                xl[10:13] = np.maximum(xl[10:13], -bc.rate_cap)
                xu[10:13] = np.minimum(xu[10:13], bc.rate_cap)
        tl, tu = bc.terrain_box
        xl[0:3] = np.maximum(xl[0:3], tl)
        xu[0:3] = np.minimum(xu[0:3], tu)
        XL = np.tile(xl, (N + 1, 1))
        XU = np.tile(xu, (N + 1, 1))
        for k, lo_k, hi_k in ((0, bc.x0_lower, bc.x0_upper), (N, bc.xN_lower, bc.xN_upper)):
            fixed = np.isfinite(lo_k) & (lo_k == hi_k)
            XL[k] = np.where(fixed, lo_k, np.maximum(XL[k], lo_k))
            XU[k] = np.where(fixed, hi_k, np.minimum(XU[k], hi_k))
        ul, uu = (np.array(a, dtype=float) for a in model.input_bounds())
        if self.quad:
            span = uu - ul
            ul = ul + 1e-7 * span
            uu = uu - 1e-7 * span
        UL = np.tile(ul, (N, 1))
        UU = np.tile(uu, (N, 1))
        CL = np.full(N + 1, -np.inf)
        CU = np.full(N + 1, np.inf)
        CL[0] = CU[0] = 0.0
        if bc.risk_budget is not None:
            CU[N] = bc.risk_budget
        lbx = np.concatenate([XL.ravel(), UL.ravel(), [bc.t_lower], CL])
        ubx = np.concatenate([XU.ravel(), UU.ravel(), [bc.t_upper], CU])
        # constraints
        pl = self.path_lower.copy()
        pu = self.path_upper.copy()
        # one-sided where the other side is implied (speed² >= 0, cos tilt <= 1, |f|² >= 0):
        # such a bound is active with a zero gradient at hover, which breaks the constraint
        # qualification and stalls the interior point method
        for i, name in enumerate(self.path_names):
            if name == "speed_squared":
                pu[i] = (veh.max_speed * (1 - b)) ** 2
                pl[i] = -np.inf
            elif name == "cos_tilt":
                # the attitude turns up to max_rotation rad per interval: between the checked
                # states the tilt can exceed theirs by about (rotation / 2)² / 2
                margin = veh.max_tilt * b + self.tuning.max_rotation ** 2 / 8
                pl[i] = math.cos(max(veh.max_tilt - margin, 0.0))
                pu[i] = np.inf
            elif name == "thrust_squared":
                pu[i] = (veh.thrust_accel_max * (1 - b)) ** 2
                pl[i] = (veh.thrust_accel_min * (1 + b)) ** 2 if veh.thrust_accel_min > 0 \
                    else -np.inf
        lbg = [np.zeros(self.n_dyn), np.tile(pl, N)]
        ubg = [np.zeros(self.n_dyn), np.tile(pu, N)]
        if self.n_mid:
            idx = list(self.mid_index)
            reps = self.n_mid // len(idx)
            lbg.append(np.tile(pl[idx], reps))
            ubg.append(np.tile(pu[idx], reps))
        hl = np.array([tl[c] for c in self.herm_coords]) + self.tuning.margin
        hu = np.array([tu[c] for c in self.herm_coords]) - self.tuning.margin
        reps = 2 * N
        HL = np.tile(hl, (N, 2))
        HU = np.tile(hu, (N, 2))
        # no control-point rows on the first interval from rest and the last one to rest: from
        # hover the horizontal motion grows like t^3 or t^4, so p_1 - h v_1 / 3 <= p_0 and the
        # rows would pin a start on a side of the terrain (degenerate); those two intervals are
        # refined in the returned trajectory instead (see Planner._densify)
        if np.all(bc.x0_lower[3:6] == bc.x0_upper[3:6]) and np.all(bc.x0_lower[3:6] == 0):
            HL[0], HU[0] = -np.inf, np.inf
        if np.all(bc.xN_lower[3:6] == bc.xN_upper[3:6]) and np.all(bc.xN_lower[3:6] == 0):
            HL[N - 1], HU[N - 1] = -np.inf, np.inf
        lbg.append(HL.ravel())
        ubg.append(HU.ravel())
        if self.n_rot:
            rot = np.inf if bc.rotation is None else bc.rotation
            lbg.append(np.full(self.n_rot, -rot))
            ubg.append(np.full(self.n_rot, rot))
        lbg.append(np.zeros(N))
        ubg.append(np.zeros(N))
        if self.spec.free_q0 and self.quad:
            lbg.append([1.0])
            ubg.append([1.0])
        lbg.append(np.zeros(self.n_hard))          # hard zones: rows >= 0 (zones3d)
        ubg.append(np.full(self.n_hard, np.inf))
        return {"lbx": lbx, "ubx": ubx, "lbg": np.concatenate(lbg), "ubg": np.concatenate(ubg)}

    # -- solve -----------------------------------------------------------------------------
    def _pick_solver(self, warm: bool, polish: bool) -> tuple[Any, float]:
        """The solver for this call (warm-start, polish or cold) and its build time (s, 0 when
        it was built before)."""
        tb = _time.perf_counter()
        if warm:
            fresh = self._warm_solver is None
            solver = self.warm_solver()
        elif polish:
            fresh = self._polish_solver is None
            solver = self.polish_solver()
        else:
            fresh, solver = False, self.solver
        return solver, (_time.perf_counter() - tb if fresh else 0.0)

    def _start_point(self, w0: np.ndarray, p: np.ndarray,
                     bounds: Mapping[str, np.ndarray]) -> np.ndarray:
        """``w0`` with its cumulative-risk states recomputed from its own rows, clipped to the
        bounds (multiple-shooting layout)."""
        w0 = np.array(w0, dtype=float)
        with _CASADI_LOCK:
            r = np.array(self.rows(w0, p), dtype=float).ravel()
        w0[self.i_C:] = np.concatenate([[0.0], np.cumsum(r)])
        return np.clip(w0, bounds["lbx"], bounds["ubx"])

    def solve(self, w0: np.ndarray, p: np.ndarray, bounds: Mapping[str, np.ndarray], *,
              lam_x: np.ndarray | None = None, lam_g: np.ndarray | None = None,
              polish: bool = False) -> _Raw:
        warm = lam_x is not None and lam_g is not None and len(lam_x) == self.n_w \
            and len(lam_g) == self.n_g
        solver, built = self._pick_solver(warm, polish)
        w0 = self._start_point(w0, p, bounds)
        args = dict(x0=w0, p=p, **bounds)
        if warm:
            args["lam_x0"] = lam_x
            args["lam_g0"] = lam_g
        t0 = _time.perf_counter()
        x, lx, lg, status, success, iters = _call(solver, args, self.n_w, self.n_g, "IPOPT")
        w = w0 if x is None else x
        if not np.all(np.isfinite(w)):
            w, success, status = w0, False, status + " (non-finite)"
        return _Raw(w, lx, lg, status, success, iters, _time.perf_counter() - t0, built)

    def estimate(self, w: np.ndarray, p: np.ndarray) -> tuple[float, float]:
        """The smoothed risk ``R`` at a solution, split by zone kind: ``(step, smooth)``
        (step-profile circles and polygons; linear and quadratic circles)."""
        with _CASADI_LOCK:
            R_step, R_smooth, _E, _T = self.parts(w, p)
        return float(R_step), float(R_smooth)


def _call(solver: Any, args: Mapping[str, Any], n_x: int, n_g: int, name: str
          ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray, str, bool, int]:
    """One call of a CasADi NLP solver: ``(x, lam_x, lam_g, status, success, iterations)``,
    ``x`` None (zero multipliers, status ``"error"``) when an evaluation error is raised."""
    try:
        with _CASADI_LOCK:
            sol = solver(**args)
            st = solver.stats()
    except RuntimeError as exc:  # evaluation errors
        logger.warning("%s raised: %s", name, exc)
        return None, np.zeros(n_x), np.zeros(n_g), "error", False, 0
    return (np.array(sol["x"], dtype=float).ravel(), np.array(sol["lam_x"], dtype=float).ravel(),
            np.array(sol["lam_g"], dtype=float).ravel(), str(st.get("return_status", "unknown")),
            bool(st.get("success", False)), int(st.get("iter_count", 0)))


@dataclass(frozen=True)
class _Bounds:
    x0_lower: np.ndarray
    x0_upper: np.ndarray
    xN_lower: np.ndarray
    xN_upper: np.ndarray
    terrain_box: tuple        # (lower (3,), upper (3,)) on positions
    t_lower: float
    t_upper: float
    backoff: float = DEFAULT_OPTIONS.backoff
    risk_budget: float | None = None
    rate_cap: float | None = None
    rotation: float | None = DEFAULT_OPTIONS.max_rotation


_thread_cache = threading.local()
# CasADi's symbolic core (SX reference counts) and the sequential MUMPS in IPOPT are not
# thread-safe: builds and solves take this lock, so a thread pool is safe (it overlaps the
# Python work of the tasks); a process pool runs the solves in parallel.
_CASADI_LOCK = threading.RLock()


def _get_nlp(spec: _Spec, options: Mapping[str, Any], cache: dict | None = None,
             tuning: PlannerOptions = DEFAULT_OPTIONS,
             transcription: Transcription = Transcription.MULTIPLE_SHOOTING) -> MultipleShooting:
    """The built NLP of ``spec`` from ``cache`` (default: this thread's), building it once."""
    key = (spec, options_key(options), tuning, transcription)
    if cache is None:
        cache = getattr(_thread_cache, "nlps", None)
        if cache is None:
            cache = _thread_cache.nlps = {}
    nlp = cache.get(key)
    if nlp is None:
        cls = TRANSCRIPTIONS[transcription]
        if spec.kind == ModelKind.QUADROTOR.value and spec.extras is None:
            cls = SOLVER_CLASSES.get(tuning.solver.value, cls)
        with _CASADI_LOCK:
            nlp = cls(spec, options, tuning)
        cache[key] = nlp
        nlp._fresh = True  # type: ignore[attr-defined]
    return nlp


TRANSCRIPTIONS = {Transcription.MULTIPLE_SHOOTING: MultipleShooting}
"""The NLP class of each transcription."""


_NLP = MultipleShooting     # the historical name

SOLVER_CLASSES: dict[str, type] = {}
"""The NLP class of a quadrotor solve by :attr:`PlannerOptions.solver` (IPOPT's is
:class:`MultipleShooting`); :mod:`.stagewise` adds FATROP's."""


def _traj_from(spec: _Spec, wv: np.ndarray):
    """The Trajectory of an NLP solution vector."""
    model = make_model(spec.kind, spec.vehicle)
    nx, nu, N = model.nx, model.nu, spec.nodes
    X = np.array(wv[: nx * (N + 1)], dtype=float).reshape(N + 1, nx)
    U = np.array(wv[nx * (N + 1): nx * (N + 1) + nu * N], dtype=float).reshape(N, nu)
    T = float(wv[nx * (N + 1) + nu * N])
    if model.kind is ModelKind.QUADROTOR:
        X[:, 6:10] /= np.linalg.norm(X[:, 6:10], axis=1, keepdims=True)
    return Trajectory(np.linspace(0.0, T, N + 1), X, U, model)
