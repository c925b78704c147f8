"""The NLP solver option (PlannerOptions.solver): IPOPT, FATROP on the stage-wise NLP, fallback.

Oracles: the stage-wise program is the multiple-shooting one reordered, so at the same point
(a perturbed smoothed seed) its objective equals the multiple-shooting objective and every
constraint it shares equals the multiple-shooting row it maps to, and its extra rows (the
gap-closing of ``T`` and of the cumulative risk) are what the definitions say they are,
computed here from the multiple-shooting risk rows; the fallback is checked on the status and
by re-verifying the returned trajectory with :func:`riskopt.dynamics.verify`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from riskopt.dynamics import verify
from riskopt.errors import UnknownNameError
from riskopt.plan import Planner
from riskopt.problem import Problem
from riskopt.trajopt.ocp import PlannerOptions
from riskopt.trajopt.ocp.guesses import _resample
from riskopt.trajopt.ocp.options import NLPSolver, solver_options
from riskopt.trajopt.ocp.seeds import make_seeds
from riskopt.trajopt.ocp.stagewise import StageWise
from riskopt.trajopt.ocp.transcription import _NP, _P_KAPPA, _P_REG, MultipleShooting
from riskopt.zones import CircleZone


def _problem():
    return Problem("one", [CircleZone([10, 0.8], 2.0)], start=[0, 0], goal=[20, 0],
                   altitude=5, vehicle="rpg-quad")


def test_solver_option_names():
    assert PlannerOptions().solver is NLPSolver.IPOPT
    assert PlannerOptions(solver="FATROP").solver is NLPSolver.FATROP
    with pytest.raises(UnknownNameError, match="PlannerOptions.solver"):
        PlannerOptions(solver="mumps")


def test_stagewise_is_the_same_nlp():
    problem = _problem()
    planner = Planner(problem, model="quadrotor", nodes=6)
    spec = planner._spec(planner.model.kind, 6, "distance", 4.0)
    opts = solver_options(None)
    ms = MultipleShooting(spec, opts)
    sw = StageWise(spec, opts, PlannerOptions(solver="fatrop"))
    seed = make_seeds(planner, ["straight"], {"seed_time": 0.0}, problem.objective, False)[0]
    X, U = _resample(seed.trajectory, ms.model, ms.N)
    rng = np.random.default_rng(3)
    T = seed.trajectory.duration * 1.05
    U = U * (1 + 0.01 * rng.normal(size=U.shape))
    # a dynamically feasible point: the RK4 roll-out of the perturbed inputs (numpy)
    for k in range(ms.N):
        x = np.asarray(ms.model.rk4(X[k], U[k], T / ms.N, steps=spec.steps), dtype=float)
        x[6:10] /= np.linalg.norm(x[6:10])
        X[k + 1] = x
    w = ms.pack(X, U, T)
    p = np.abs(rng.normal(size=_NP)) + 0.1
    p[_P_KAPPA] = 0.05
    p[_P_REG] = 0.0      # the input-rate term: point-mass exploration only
    rows = np.array(ms.rows(w, p), dtype=float).ravel()
    w[ms.i_C:] = np.concatenate([[0.0], np.cumsum(rows)]) + 0.01 * rng.normal(size=ms.N + 1)
    f_ms = ca.Function("f", [ms._nlp["x"], ms._nlp["p"]], [ms._nlp["f"], ms._nlp["g"]])
    f_sw = ca.Function("f", [sw._fatrop_nlp["x"], sw._fatrop_nlp["p"]],
                       [sw._fatrop_nlp["f"], sw._fatrop_nlp["g"]])
    J_ms, g_ms = (np.array(v, dtype=float).ravel() for v in f_ms(w, p))
    J_sw, g_sw = (np.array(v, dtype=float).ravel() for v in f_sw(w[sw.perm], p))
    assert J_sw[0] == pytest.approx(J_ms[0], rel=1e-12)
    shared = sw.gidx >= 0
    np.testing.assert_allclose(g_sw[shared], g_ms[sw.gidx[shared]], rtol=1e-10, atol=1e-12)
    # each rows' own bounds map likewise
    assert sorted(sw.gidx[shared].tolist()) == sorted(set(range(ms.n_g)) - set(
        range(ms.n_dyn)) - set(range(ms.n_g - ms.N - (1 if spec.free_q0 else 0),
                                     ms.n_g - (1 if spec.free_q0 else 0))))
    # gap rows at a feasible point: x_{k+1} - Phi(x_k) = 0, T_{k+1} - T_k, C_{k+1} - C_k - r_k
    # (the stage-wise risk reads x_{k+1} through Phi: the same rows as multiple shooting's)
    nz = ms.nx + 2
    C = w[ms.i_C:]
    gaps = g_sw[~shared].reshape(ms.N, nz)
    np.testing.assert_allclose(g_ms[:ms.n_dyn], 0.0, atol=1e-9)      # the roll-out
    np.testing.assert_allclose(gaps[:, :ms.nx], 0.0, atol=1e-9)
    np.testing.assert_allclose(gaps[:, ms.nx], 0.0, atol=1e-12)
    np.testing.assert_allclose(gaps[:, ms.nx + 1], C[1:] - C[:-1] - rows, rtol=1e-9,
                               atol=1e-12)


def test_default_solver_is_reported():
    res = Planner(_problem(), model="quadrotor", nodes=12).solve(seeds=["safest"])
    assert res.status.is_optimal
    assert res.stats.solver == "ipopt"


def test_fatrop_failure_falls_back_to_ipopt():
    opts = PlannerOptions(solver="fatrop", fatrop_max_iter=1)
    planner = Planner(_problem(), model="quadrotor", nodes=12, options=opts)
    res = planner.solve(seeds=["safest"])
    assert res.status.is_optimal
    assert res.stats.solver.startswith("ipopt (after fatrop")
    report = verify(res.trajectory, reset=True)
    assert report.ok
    # a warm re-solve goes through the same fallback and says so
    warm = planner.solve(weights={"risk": 2.0}, warm_start=res)
    assert warm.status.has_solution
    assert warm.stats.solver in ("seed",) or warm.stats.solver.startswith("ipopt")
