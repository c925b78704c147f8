r"""The short-horizon NLP of each replan (built once per replanner, zones as parameters).

Point mass of the problem's vehicle (:class:`~riskopt.dynamics.PointMass`: ``p' = v``,
``v' = f - g ẑ - c_d v``), ``N`` intervals of a fixed length ``h = horizon / N`` starting at
the replan time.  Decision variables, stage by stage: the states ``x_k = [p_k, v_k]`` and the
thrust accelerations ``f_k`` at the nodes ``k = 0 .. N``; the input is *linear* between nodes
(a :class:`~riskopt.dynamics.Trajectory` with ``interpolation="linear"``), so the commanded
attitude of the tracking controller (the thrust direction, lifted by flatness) is continuous.

- **Dynamics**: one classical RK4 step per interval with the linear input
  (``f_k``, ``(f_k + f_{k+1}) / 2``, ``f_{k+1}``); the dynamics are linear, so the step errs
  by ``O((c_d h)^5)``.
- **Initial values**: ``x_0`` and ``f_0`` are fixed by bounds (the measured state, and the
  previous plan's thrust at that time, so the command does not jump).
- **Limits** at the nodes ``k >= 1``: speed, thrust magnitude and tilt cone of
  :meth:`~riskopt.dynamics.PointMass.path_constraints` backed off by ``backoff``; the terrain
  box and the altitude band as bounds on ``p``.
- **Cost**:
  ``sum_k q_k (|p_k - p^r_k|² + w_v |v_k - v^r_k|²) + w_j sum_k h |(f_{k+1} - f_k) / h|²
  + w_z sum_i sum_s max(0, r_i + c - |p_s - c_i|)²`` with ``q_k = w_p`` and ``q_N`` times
  the terminal weight (the cost-to-go: the reference at the horizon's end lies on the guidance
  path, the shortest zero-risk path to the goal, so being there is what remains of the plan),
  ``p^r, v^r`` the guidance path's reference (:mod:`.guidance`), and the last term the
  squared depth inside each zone inflated by the clearance ``c``, sampled at the nodes and
  the Hermite midpoints of the intervals.  Zones are parameters ``(c_x, c_y, r, w, v_x, v_y,
  g)`` of ``zone_slots`` slots (unused slots have ``w = 0``): a zone that appears, grows or
  moves changes numbers, not the NLP; a zone with a known drift ``v`` or growth ``g``
  (:class:`~riskopt.zones.CircleZone` ``velocity``, ``growth``) is where it will be at each
  node's time (``c + v tau``, ``max(r + g tau, 0)``).

**Solver** (``ReplanOptions.solver``): by default CasADi's SQP method (exact Hessian,
regularised when it is not positive definite, the ``qrqp`` active-set QP solver capped at 50
iterations per QP), warm started at the previous plan shifted in time: most replans take one
SQP iteration.  ``"ipopt"`` is IPOPT (MUMPS) with a primal-dual warm start (the previous
multipliers, ``warm_start_init_point``, barrier from ``1e-3``): two iterations, each dearer.
Either stops at the first iteration that ends after the step's deadline (an iteration
callback).  ``examples/benchmarks/bench_replan.py`` flies both and also times FATROP on the
same NLP written stage by stage (the input as a state, its rate as the control); without the
regularisation the SQP method's QPs were indefinite beside an active keep-out and took up to
a second each.

Examples
--------
>>> from riskopt.dynamics import vehicle
>>> from riskopt.replan.options import ReplanOptions
>>> nlp = HorizonNLP(vehicle("rpg-quad"), ReplanOptions(nodes=5, horizon=1.0), box=None)
>>> nlp.n_var, nlp.n_con
(54, 45)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..dynamics import Vehicle
from .options import ReplanOptions, ReplanSolver

__all__ = ["HorizonNLP", "HorizonSolution"]

NX, NU = 6, 3

#: parameters of a zone slot: centre (2), radius, weight, drift velocity (2), radius growth
ZONE_PARAMS = 7


@dataclass(frozen=True)
class HorizonSolution:
    """One solve of :class:`HorizonNLP`.

    Attributes
    ----------
    x : ndarray, shape (N + 1, 6)
    u : ndarray, shape (N + 1, 3)
    cost : float
    violation : float
        Largest constraint violation (dynamics and limits), in the constraints' units.
    converged : bool
        The solver reported success.
    iterations : int
    solve_time : float
        Wall time of the solver call, s.
    message : str
        The solver's return status.
    lam_g : ndarray
        Constraint multipliers (for the next warm start).
    """

    x: np.ndarray
    u: np.ndarray
    cost: float
    violation: float
    converged: bool
    iterations: int
    solve_time: float
    message: str
    lam_g: np.ndarray


class HorizonNLP:
    """The parametric short-horizon NLP (module docstring), built once.

    Parameters
    ----------
    vehicle : Vehicle
    options : ReplanOptions
    box : (ndarray (3,), ndarray (3,)) or None
        Position bounds (terrain x, y and altitude band z), m; None for unbounded.
    """

    def __init__(self, vehicle: Vehicle, options: ReplanOptions, box) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.vehicle = vehicle
        self.options = options
        N, K = options.nodes, options.zone_slots
        self.N, self.K = N, K
        h = options.interval
        self.h = h
        g, cd = vehicle.gravity, vehicle.drag_coefficient
        gvec = ca.DM([0.0, 0.0, g])

        def f(x, u):
            return ca.vertcat(x[3:6], u - gvec - cd * x[3:6])

        xs = ca.SX.sym("x", NX)
        ua = ca.SX.sym("ua", NU)
        ub = ca.SX.sym("ub", NU)
        um = 0.5 * (ua + ub)
        k1 = f(xs, ua)
        k2 = f(xs + 0.5 * h * k1, um)
        k3 = f(xs + 0.5 * h * k2, um)
        k4 = f(xs + h * k3, ub)
        step = ca.Function("step", [xs, ua, ub], [xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])

        w = ca.SX.sym("w", (N + 1) * (NX + NU))
        stage = ca.reshape(w, NX + NU, N + 1)
        X, U = stage[:NX, :], stage[NX:, :]
        pref = ca.SX.sym("pref", 3, N + 1)
        vref = ca.SX.sym("vref", 3, N + 1)
        zp = ca.SX.sym("zones", ZONE_PARAMS, K)
        par = ca.vertcat(ca.vec(pref), ca.vec(vref), ca.vec(zp))
        self.n_par = par.numel()

        opts = options
        back = 1.0 - opts.backoff
        vmax2 = (vehicle.max_speed * back) ** 2
        fmin2 = (vehicle.thrust_accel_min / back) ** 2
        fmax2 = (vehicle.thrust_accel_max * back) ** 2
        tilt = min(vehicle.max_tilt * back, math.pi / 2 - 1e-6)
        tan2 = math.tan(tilt) ** 2
        clear = opts.clearance

        def keepout(px, py, tau):
            cx = zp[0, :] + tau * zp[4, :]
            cy = zp[1, :] + tau * zp[5, :]
            r = ca.fmax(zp[2, :] + tau * zp[6, :], 0)
            d = ca.sqrt((px - cx) ** 2 + (py - cy) ** 2 + 1e-6)
            depth = ca.fmax(r + clear - d, 0)
            return ca.dot(zp[3, :], depth ** 2)

        cost = 0
        g_list, lbg, ubg = [], [], []
        for k in range(N + 1):
            q = opts.position_weight * (opts.terminal_weight if k == N else 1.0)
            dp = X[0:3, k] - pref[:, k]
            dv = X[3:6, k] - vref[:, k]
            cost += q * (ca.sumsqr(dp) + opts.velocity_weight * ca.sumsqr(dv))
            if k >= 1:
                cost += opts.keepout_weight * keepout(X[0, k], X[1, k], k * h)
            if k < N:
                du = (U[:, k + 1] - U[:, k]) / h
                cost += opts.jerk_weight * h * ca.sumsqr(du)
                # Hermite midpoint of the position curve
                pm = 0.5 * (X[0:3, k] + X[0:3, k + 1]) + h / 8 * (X[3:6, k] - X[3:6, k + 1])
                cost += opts.keepout_weight * keepout(pm[0], pm[1], (k + 0.5) * h)
                g_list.append(X[:, k + 1] - step(X[:, k], U[:, k], U[:, k + 1]))
                lbg += [0.0] * NX
                ubg += [0.0] * NX
            if k >= 1:
                v, u = X[3:6, k], U[:, k]
                g_list += [ca.sumsqr(v), ca.sumsqr(u), tan2 * u[2] ** 2 - u[0] ** 2 - u[1] ** 2]
                lbg += [-ca.inf, fmin2, 0.0]
                ubg += [vmax2, fmax2, ca.inf]
        gg = ca.vertcat(*g_list)
        self.n_var, self.n_con = w.numel(), gg.numel()
        self._lbg, self._ubg = np.array(lbg, dtype=float), np.array(ubg, dtype=float)
        nlp = {"x": w, "p": par, "f": cost, "g": gg}
        self._deadline = _Deadline(ca, self._solver_io_sizes(ca, w, par, gg))
        common = {"expand": True, "print_time": False, "error_on_fail": False,
                  "iteration_callback": self._deadline}
        if opts.solver is ReplanSolver.IPOPT:
            sopts = dict(common, ipopt={
                "print_level": 0, "sb": "yes", "max_iter": opts.max_iter, "tol": 1e-6,
                "acceptable_tol": 1e-4, "acceptable_iter": 3, "mu_strategy": "adaptive",
                "warm_start_init_point": "yes", "warm_start_bound_push": 1e-6,
                "warm_start_mult_bound_push": 1e-6, "mu_init": 1e-3,
                "max_wall_time": opts.budget})
            self._solver = ca.nlpsol("replan", "ipopt", nlp, sopts)
        else:
            sopts = dict(common, qpsol="qrqp", max_iter=opts.max_iter, print_header=False,
                         print_iteration=False, print_status=False, tol_pr=1e-6, tol_du=1e-4,
                         convexify_strategy="regularize",
                         qpsol_options={"print_iter": False, "print_header": False,
                                        "print_info": False, "error_on_fail": False,
                                        "max_iter": 50})
            self._solver = ca.nlpsol("replan", "sqpmethod", nlp, sopts)
        self._gfun = ca.Function("g", [w, par], [gg])
        lo = np.full((N + 1, NX + NU), -np.inf)
        hi = np.full((N + 1, NX + NU), np.inf)
        vm = vehicle.max_speed
        lo[:, 3:6], hi[:, 3:6] = -vm, vm
        flo, fhi = _input_box(vehicle)
        lo[:, 6:9], hi[:, 6:9] = flo, fhi
        if box is not None:
            lo[:, 0:3], hi[:, 0:3] = box[0], box[1]
        self._lbx, self._ubx = lo, hi
        self.build_time = time.perf_counter() - t0

    @staticmethod
    def _solver_io_sizes(ca, w, par, gg) -> list:
        """Sparsities of the nlpsol outputs the iteration callback receives."""
        n, m, k = w.numel(), gg.numel(), par.numel()
        return [ca.Sparsity.dense(n, 1), ca.Sparsity.dense(1, 1), ca.Sparsity.dense(m, 1),
                ca.Sparsity.dense(n, 1), ca.Sparsity.dense(m, 1), ca.Sparsity.dense(k, 1)]

    def parameters(self, pref: np.ndarray, vref: np.ndarray, zones: np.ndarray) -> np.ndarray:
        """The parameter vector from the references (N + 1, 3) each and the zone slots
        (K, 7): ``(c_x, c_y, r, w, v_x, v_y, growth)`` at the replan time."""
        return np.concatenate([pref.ravel(), vref.ravel(), zones.ravel()])

    def solve(self, x0: np.ndarray, u0: np.ndarray, guess_x: np.ndarray, guess_u: np.ndarray,
              params: np.ndarray, *, lam_g: np.ndarray | None = None,
              deadline: float = math.inf) -> HorizonSolution:
        """Solve from the fixed ``x0`` (6,), ``u0`` (3,), warm started at the guesses
        ((N + 1, 6), (N + 1, 3)) and the multipliers ``lam_g``; IPOPT stops at the first
        iteration that ends after ``deadline`` (a ``time.perf_counter()`` value), and in any
        case after ``budget`` s."""
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[0, :NX] = ubx[0, :NX] = x0
        lbx[0, NX:] = ubx[0, NX:] = u0
        w0 = np.clip(np.hstack([guess_x, guess_u]), self._lbx, self._ubx)
        w0[0] = lbx[0]
        args = {"x0": w0.ravel(), "p": params, "lbx": lbx.ravel(), "ubx": ubx.ravel(),
                "lbg": self._lbg, "ubg": self._ubg}
        if (lam_g is not None and lam_g.shape == self._lbg.shape
                and self.options.solver is ReplanSolver.IPOPT):
            args["lam_g0"] = lam_g
        self._deadline.at = deadline
        t0 = time.perf_counter()
        out = self._solver(**args)
        elapsed = time.perf_counter() - t0
        st = self._solver.stats()
        wv = np.array(out["x"]).ravel()
        g = np.array(self._gfun(wv, params)).ravel()
        viol = float(max(np.max(self._lbg - g, initial=0.0), np.max(g - self._ubg, initial=0.0)))
        stage = wv.reshape(self.N + 1, NX + NU)
        return HorizonSolution(stage[:, :NX].copy(), stage[:, NX:].copy(), float(out["f"]), viol,
                               bool(st.get("success", False)), int(st.get("iter_count", 0)),
                               elapsed, str(st.get("return_status", "")),
                               np.array(out["lam_g"]).ravel())


def _Deadline(ca, sparsities: list):
    """A CasADi iteration callback that asks IPOPT to stop once ``perf_counter()`` passes its
    ``at`` attribute (IPOPT's own ``max_wall_time`` is fixed when the solver is built; the
    time left for the NLP is not)."""

    class Deadline(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.at = math.inf
            self.construct("replan_deadline", {})

        def get_n_in(self) -> int:
            return len(sparsities)

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int):
            return sparsities[i]

        def get_sparsity_out(self, i: int):
            return ca.Sparsity.dense(1, 1)

        def eval(self, args):
            return [1 if time.perf_counter() > self.at else 0]

    return Deadline()


def _input_box(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    fmin, fmax, th = vehicle.thrust_accel_min, vehicle.thrust_accel_max, vehicle.max_tilt
    s = fmax * math.sin(min(th, math.pi / 2))
    return np.array([-s, -s, fmin * math.cos(min(th, math.pi / 2))]), np.array([s, s, fmax])
