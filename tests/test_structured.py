"""Structured NLP derivatives (riskopt.trajopt.ocp._structured) against CasADi's own.

Oracle: the same NLP built with ``riskopt.structured = False``, whose Lagrangian Hessian and
constraint Jacobian CasADi derives from the whole expanded program.  They are compared entry by
entry at points near real trajectories (a smoothed seed with perturbed states, random
multipliers and weights), for both models, both risk modes, free entry velocity, polygon zones
and a problem without terrain; the compiled kernels and the uncompiled fallback
(``RISKOPT_COMPILE=0``) are both checked.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from riskopt.dynamics import ModelKind
from riskopt.plan import Planner
from riskopt.problem import Problem
from riskopt.scenarios import builtin_problems
from riskopt.trajopt.ocp import _structured
from riskopt.trajopt.ocp.guesses import _resample
from riskopt.trajopt.ocp.options import solver_options
from riskopt.trajopt.ocp.seeds import make_seeds
from riskopt.trajopt.ocp.transcription import _NLP, _NP, _P_KAPPA
from riskopt.zones import CircleZone, PolygonZone

N = 6


def _problems():
    comp = builtin_problems()["companion-14-fixed"].replace(vehicle="rpg-quad")
    poly = Problem("poly", [CircleZone([40.0, 2.0], 12.0),
                            PolygonZone([(60, -10), (80, -10), (80, 12), (70, 20), (60, 12)])],
                   start=[0, 0], goal=[120, 0], vehicle="rpg-quad", altitude=10)
    return {"companion": comp, "polygon": poly}


def _point(nlp, planner, rng):
    """A point near a real trajectory: the straight seed's states, perturbed."""
    seed = make_seeds(planner, ["straight"], {"seed_time": 0.0}, planner.problem.objective,
                      False)[0]
    X, U = _resample(seed.trajectory, nlp.model, nlp.N)
    w = nlp.pack(X, U, seed.trajectory.duration)
    w = w * (1 + 0.02 * rng.normal(size=w.size)) + 0.01 * rng.normal(size=w.size)
    w[nlp.i_C:] = rng.normal(size=nlp.N + 1)
    p = np.abs(rng.normal(size=_NP)) + 0.1
    p[_P_KAPPA] = 0.05
    return w, p, rng.normal(), rng.normal(size=nlp.n_g)


def _compare(a, b, w, p, lf, lg):
    Ha = a.solver.get_function("nlp_hess_l")(w, p, lf, lg)
    Hb = b.solver.get_function("nlp_hess_l")(w, p, lf, lg)
    Ja = a.solver.get_function("nlp_jac_g")(w, p)[1]
    Jb = b.solver.get_function("nlp_jac_g")(w, p)[1]
    for A, B in ((Ha, Hb), (Ja, Jb)):
        A, B = np.array(ca.DM(A)), np.array(ca.DM(B))
        assert A.shape == B.shape
        # entrywise, relative to the size of the entries of the same row and column
        scale = np.maximum(np.abs(B).max(axis=1, keepdims=True), np.abs(B).max(axis=0))
        assert np.all(np.abs(A - B) <= 1e-9 * scale + 1e-12), np.abs(A - B).max()
        assert np.count_nonzero(B) > 0


@pytest.mark.parametrize("name", ["companion", "polygon"])
@pytest.mark.parametrize("kind", ["quadrotor", "point-mass"])
@pytest.mark.parametrize("per", ["distance", "time"])
def test_structured_derivatives_match_casadi(name, kind, per):
    prob = _problems()[name]
    planner = Planner(prob, model=kind, nodes=N)
    spec = planner._spec(ModelKind(kind), N, per, 20.0)
    a = _NLP(spec, solver_options(None))
    b = _NLP(spec, solver_options({"riskopt.structured": False}))
    assert a.structured and not b.structured
    rng = np.random.default_rng(len(name) + len(kind) + len(per))
    for _ in range(2):
        _compare(a, b, *_point(a, planner, rng))


def test_free_entry_velocity_and_no_terrain_and_fallback(monkeypatch, tmp_path):
    """Free start attitude (quaternion norm row), no terrain box, kernels not compiled."""
    prob = Problem("open", [CircleZone([50.0, 1.0], 10.0)], start=[0, 0], goal=[100, 0],
                   vehicle="rpg-quad", altitude=10)
    assert prob.terrain is None
    planner = Planner(prob, model="quadrotor", nodes=N, start_velocity=[3.0, 0.0])
    spec = planner._spec(ModelKind.QUADROTOR, N, "distance", 20.0)
    assert spec.free_q0
    monkeypatch.setenv("RISKOPT_COMPILE", "0")
    monkeypatch.setenv("RISKOPT_CACHE_DIR", str(tmp_path))
    a = _NLP(spec, solver_options(None))
    assert not any(tmp_path.rglob("*.so"))          # nothing was compiled
    b = _NLP(spec, solver_options({"riskopt.structured": False}))
    rng = np.random.default_rng(7)
    _compare(a, b, *_point(a, planner, rng))


def test_kernels_compile_once_into_the_cache(monkeypatch, tmp_path):
    if _structured._compiler() is None:
        pytest.skip("no C compiler on this machine (the uncompiled path is tested above)")
    monkeypatch.setenv("RISKOPT_CACHE_DIR", str(tmp_path))
    x = ca.SX.sym("x", 2)
    f = ca.Function("riskopt_test_kernel", [x], [ca.vertcat(x[0] * x[1], ca.sin(x[0]))])
    (g,) = _structured.compiled([f], "riskopt_test_kernel")
    files = list(tmp_path.rglob("*.so"))
    assert len(files) == 1
    assert np.allclose(np.array(g([0.3, 2.0])).ravel(), [0.6, np.sin(0.3)], rtol=1e-15)
    mtime = files[0].stat().st_mtime_ns
    _structured._LOADED.clear()
    (g2,) = _structured.compiled([f], "riskopt_test_kernel")      # loaded, not rebuilt
    assert files[0].stat().st_mtime_ns == mtime
    assert np.allclose(np.array(g2([0.3, 2.0])).ravel(), [0.6, np.sin(0.3)], rtol=1e-15)
