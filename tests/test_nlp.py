"""The CasADi NLP planner (riskopt.trajopt.ocp / riskopt.plan) against independent oracles.

Oracles: the analytic bang-bang minimum time, the exact safest path (tangent graph,
riskopt.planners.curvilinear), brute-force quadrature of the risk density along the flown
track, and re-simulation of every returned trajectory (riskopt.trajectory.verify).  Grids are
small (N <= 40) so the module runs in well under two minutes.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from riskopt.dynamics import verify
from riskopt.errors import InfeasibleProblemError, RiskoptTypeError, UnknownNameError
from riskopt.exposure import Per
from riskopt.geometry import Rectangle
from riskopt.plan import (
    Planner,
    PlannerOptions,
    PlanStatus,
    WarmStartPool,
    minimum_time_bound,
    plan,
    start_objective,
    way_round,
)
from riskopt.planners.curvilinear import safest_path
from riskopt.problem import Problem
from riskopt.scenarios import builtin_problems
from riskopt.zones import CircleZone

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

NO_DRAG = {"preset": "rpg-quad", "drag_coefficient": 0.0}


def check_feasible(res, planner):
    """Independent re-simulation of a returned trajectory with the problem's limits."""
    tr = res.trajectory
    report = verify(tr, terrain=planner.problem.terrain, altitude=planner.altitude_band,
                    reset=tr.model.kind.value == "quadrotor")
    assert report.ok, str(report)
    assert res.report.ok
    # the reported risk is the exact risk of the returned trajectory
    exact = tr.exposure(planner.problem.zones, "profile", res.weights.per).total
    assert res.risk == pytest.approx(exact, rel=1e-12, abs=1e-12)
    assert res.time == pytest.approx(tr.duration, rel=1e-12)


def quadrature_risk(tr, zones, n=200_000):
    """Brute-force oracle: midpoint sum of the density along a fine sampling of the track."""
    t = np.linspace(tr.t[0], tr.t[-1], n)
    p = tr.sample(t)[:, :2]
    mid = 0.5 * (p[1:] + p[:-1])
    ds = np.linalg.norm(np.diff(p, axis=0), axis=1)
    return float(np.sum(zones.density(mid) * ds))


# ---------------------------------------------------------------- zero zones: bang-bang


@pytest.fixture(scope="module")
def bang_bang():
    """Rest-to-rest 10 m hop without drag, altitude held in a 2 mm band.

    Configuration (point mass, rpg-quad thrust, drag 0): with the altitude held, ``f_z = g``;
    the tilt cone gives ``|f_h| <= g tan(max_tilt)`` and the magnitude ``g / cos(max_tilt)``
    is below ``f_max``, so the tilt binds and the horizontal acceleration is at most
    ``a = g tan(max_tilt)`` (17.07 m/s²).  The peak speed ``sqrt(a L) = 13.1 m/s`` stays below
    ``v_max = 15 m/s``, so the minimum time is the bang-bang ``T = 2 sqrt(L / a)`` (1.532 s).
    """
    p = Problem("bang", [], start=[0, 0], goal=[10, 0], vehicle=NO_DRAG, altitude=10.0)
    band = (10.0 - 1e-3, 10.0 + 1e-3)
    w = {"risk": 0.0, "time": 1.0, "energy": 0.0}
    pm = Planner(p, model="point-mass", nodes=20, altitude_band=band)
    quad = Planner(p, model="quadrotor", nodes=30, altitude_band=band)
    return p, pm, pm.solve(w, seeds="straight"), quad, quad.solve(w, seeds="straight")


def test_point_mass_minimum_time_is_bang_bang(bang_bang):
    p, planner, res, _, _ = bang_bang
    v = planner.vehicle
    assert v.thrust_accel_max * math.cos(v.max_tilt) >= v.gravity       # the tilt binds
    a = v.gravity * math.tan(v.max_tilt)
    L = 10.0
    assert math.sqrt(a * L) < v.max_speed                               # the speed does not
    t_exact = 2.0 * math.sqrt(L / a)
    assert res.time == pytest.approx(t_exact, rel=0.01)
    assert res.time >= minimum_time_bound(p, v)
    check_feasible(res, planner)


def test_quadrotor_no_faster_than_point_mass(bang_bang):
    _, pm, res_pm, quad, res_q = bang_bang
    assert res_q.status in (PlanStatus.OPTIMAL, PlanStatus.LOCALLY_OPTIMAL)
    assert res_q.time >= res_pm.time * (1 - 1e-3)
    check_feasible(res_q, quad)


# ---------------------------------------------------------------- one symmetric zone


@pytest.fixture(scope="module")
def symmetric():
    p = Problem("sym", [CircleZone([50, 0], 10.0)], start=[0, 0], goal=[100, 0],
                terrain=Rectangle(0, 100, -40, 40), altitude=10.0)
    return p, Planner(p, model="point-mass", nodes=30)


def test_both_ways_round_give_the_same_objective(symmetric):
    _, planner = symmetric
    cw = planner.solve({"risk": 10.0}, seeds=["bug-paper-cw"])
    ccw = planner.solve({"risk": 10.0}, seeds=["bug-paper-ccw"])
    assert cw.way_round != ccw.way_round                  # two homotopy classes
    assert cw.objective == pytest.approx(ccw.objective, rel=2e-3)
    assert cw.risk == pytest.approx(0.0, abs=1e-3 * 100.0)
    for r in (cw, ccw):
        check_feasible(r, planner)


def test_large_risk_weight_matches_the_safest_path(symmetric):
    p, planner = symmetric
    safe = planner.solve({"risk": 1e3, "time": 1.0})
    fast = planner.solve({"risk": 0.0, "time": 1.0})
    oracle = safest_path(p.zones, p.start, p.goal, terrain=p.terrain)
    assert oracle.exposure == 0.0                         # zero risk is possible here ...
    # ... so "within 1 %" is an absolute tolerance: 1e-3 of a central crossing (w r² = 100)
    assert safe.risk <= oracle.exposure + 1e-3 * 100.0
    assert safe.time > fast.time                          # the detour costs time
    assert fast.risk > 1.0                                # the fast plan crosses the zone
    for r in (safe, fast):
        check_feasible(r, planner)


def test_zero_risk_weight_no_slower_than_the_straight_line(symmetric):
    p, planner = symmetric
    res = planner.solve({"risk": 0.0, "time": 1.0})
    straight = [c for c in res.candidates if c.seed == "straight" and c.stage == "seed"]
    assert straight, "the straight-line seed is always generated"
    assert res.time <= straight[0].time + 1e-9            # the smoothed straight line
    assert res.time >= minimum_time_bound(p, planner.vehicle)
    # the exact risk agrees with brute-force quadrature along the flown track
    assert res.risk == pytest.approx(quadrature_risk(res.trajectory, p.zones), rel=2e-3)


# ---------------------------------------------------------------- trade-off on a paper problem


def test_monotone_risk_time_tradeoff():
    prob = builtin_problems()["paper-fig1-single"]
    planner = Planner(prob, model="point-mass", nodes=30)
    weights = [0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1]
    results = []
    prev = None
    for wr in weights:
        res = planner.solve({"risk": wr, "time": 1.0}, warm_start=prev)
        check_feasible(res, planner)
        results.append(res)
        prev = res
    risks = np.array([r.risk for r in results])
    times = np.array([r.time for r in results])
    tol_r = 1e-3 * max(risks[0], 1.0)
    tol_t = 1e-4 * times[0]
    assert np.all(np.diff(risks) <= tol_r), risks
    assert np.all(np.diff(times) >= -tol_t), times
    assert risks[-1] < 0.1 * risks[0]                     # the sweep does trade something
    assert times[-1] > times[0]


def test_risk_budget_epsilon_constraint():
    prob = builtin_problems()["paper-fig1-single"]
    planner = Planner(prob, model="point-mass", nodes=30)
    fast = planner.solve({"risk": 0.0, "time": 1.0})
    budget = 0.5 * fast.risk
    res = planner.solve({"time": 1.0}, risk_budget=budget, warm_start=fast)
    check_feasible(res, planner)
    assert res.budget_met is True
    assert res.risk <= budget * (1 + 1e-6)
    assert res.status is not PlanStatus.BUDGET_EXCEEDED
    assert res.objective == pytest.approx(res.time)      # the risk weight is ignored
    assert res.time >= fast.time * (1 - 1e-4)


@pytest.fixture(scope="module")
def one_zone_planner():
    """The sweep tests' one-zone problem (a linear zone 0.4 m off the straight line)."""
    prob = Problem("one-zone", [CircleZone([10.0, 0.4], 3.0)], start=[0, 0], goal=[20, 0],
                   altitude=5, vehicle="crazyflie")
    return Planner(prob, model="point-mass", nodes=24)


@pytest.mark.parametrize("budget", [0.5, 2.0])
def test_cold_risk_budget_is_met_exactly_and_beats_going_round(one_zone_planner, budget):
    # the NLP's smoothed risk met the budget while the exact risk broke it by 0.3-1.6 %, a gap
    # inside the 2 % estimate tolerance: no refinement ran and every seed going round (6.11 s)
    # ranked first, so every budget returned FALLBACK at 6.11 s
    planner = one_zone_planner
    res = planner.solve({"risk": 0.0, "time": 1.0}, risk_budget=budget)
    check_feasible(res, planner)
    assert res.status is PlanStatus.OPTIMAL, res.message
    assert res.budget_met is True
    assert res.risk <= budget * (1 + 1e-6)
    assert res.risk >= 0.9 * budget                   # the budget is used, not left idle
    # faster than the quickest zero-risk flight (about 3.31 s), slower than the straight one
    assert 3.22 < res.time < 3.30
    assert res.seed == "straight"                    # the cheap side of the zone wins


def test_risk_budget_on_a_uniform_zone_samples_the_step_more_finely():
    # a uniform zone (chord-length risk): the 4 midpoint samples per interval missed the
    # exact risk by 6 %; halving kappa three times only sharpened the step between samples
    # (3.63 s, locally-optimal); doubling the samples instead meets the budget at 3.29 s
    prob = Problem("uniform", [CircleZone([10.0, 0.5], 3.0, profile="uniform")],
                   start=[0, 0], goal=[20, 0], altitude=5, vehicle="crazyflie")
    planner = Planner(prob, model="point-mass", nodes=24)
    res = planner.solve({"risk": 0.0, "time": 1.0}, risk_budget=3.0)
    check_feasible(res, planner)
    assert res.status is PlanStatus.OPTIMAL, res.message
    assert 2.85 <= res.risk <= 3.0 * (1 + 1e-6)
    assert res.time < 3.30                # the zero-risk flight below the zone takes 3.31 s
    assert res.risk_estimate == pytest.approx(res.risk, rel=0.02)


def test_mixed_zones_refine_the_linear_part_by_halving_kappa(monkeypatch):
    # a linear zone on the route and a uniform one far from it: a coarse smoothing
    # (kappa = 0.4) leaves the linear zone's estimate off, the uniform one's is exact (zero).
    # The refinement must blame the linear part and halve kappa at each of its three steps;
    # doubling the samples (the uniform zone's remedy, formerly applied to any problem with
    # a uniform zone) would leave kappa at 0.4 and the linear estimate as bad
    coarse_options = PlannerOptions(explore_kappas=(0.4,), final_kappa=0.4)
    prob = Problem("mixed", [CircleZone([5, 0.3], 1.5),
                             CircleZone([5, 12.0], 1.5, profile="uniform")],
                   start=[0, 0], goal=[10, 0], altitude=5, vehicle="crazyflie")
    planner = Planner(prob, model="point-mass", nodes=12, subsamples=8, options=coarse_options)
    res = planner.solve({"risk": 0.1, "time": 1.0}, seeds="straight")
    check_feasible(res, planner)
    assert res.stats.refinements == 3
    assert res._warm["kappa"] == pytest.approx(0.4 / 8)              # halved three times
    assert res._warm["spec"].subsamples == 8                         # M never doubled
    # the step zones' exact risk is zero and so is their estimate: the whole gap is the
    # linear zone's, and the refinement shrank it
    monkeypatch.setattr(planner, "options", replace(coarse_options, max_refinements=0))
    coarse = planner.solve({"risk": 0.1, "time": 1.0}, seeds="straight")
    assert coarse._warm["kappa"] == 0.4 and coarse.risk_estimate > 1.5 * coarse.risk
    assert abs(res.risk_estimate - res.risk) < 0.5 * abs(coarse.risk_estimate - coarse.risk)


def test_per_time_risk():
    prob = builtin_problems()["paper-fig1-single"]
    planner = Planner(prob, model="point-mass", nodes=30)
    res = planner.solve({"risk": 1e-3}, per="time", seeds=["straight", "safest"])
    assert res.weights.per is Per.TIME
    check_feasible(res, planner)


# ---------------------------------------------------------------- seeds, fallback, executor


def test_fallback_returns_the_best_seed_when_ipopt_fails():
    prob = builtin_problems()["paper-fig8-detour"]
    planner = Planner(prob, model="point-mass", nodes=20, solver_options={"max_iter": 1})
    res = planner.solve()
    assert res.status is PlanStatus.FALLBACK
    seeds = [c for c in res.candidates if c.stage == "seed"]
    assert res.objective <= min(c.objective for c in seeds) + 1e-9
    assert res.seed in {c.seed for c in seeds}
    check_feasible(res, planner)


def test_plan_never_worse_than_its_seeds_and_dedups_classes():
    prob = builtin_problems()["paper-fig8-detour"]
    res = plan(prob, model="point-mass", nodes=30)
    seeds = [c for c in res.candidates if c.stage == "seed"]
    assert len(seeds) >= 4
    assert res.objective <= min(c.objective for c in seeds)
    explored = [c for c in res.candidates if c.stage == "explore"]
    assert len(explored) == len({c.way_round for c in seeds})     # one solve per class
    assert res.way_round == way_round(res.trajectory.positions, prob)
    assert res.stats.iterations > 0 and res.stats.solve_time > 0


def test_executor_gives_the_serial_answer():
    prob = builtin_problems()["paper-fig8-detour"]
    calls: dict[str, list] = {"serial": [], "parallel": []}
    planner = Planner(prob, model="point-mass", nodes=20)
    serial = planner.solve(progress=lambda d, t: calls["serial"].append((d, t)))
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = Planner(prob, model="point-mass", nodes=20).solve(
            executor=pool, progress=lambda d, t: calls["parallel"].append((d, t)))
    assert parallel.objective == pytest.approx(serial.objective, rel=1e-6)
    assert parallel.seed == serial.seed
    # progress: starts at 0, never goes back, ends complete (done == total)
    for seq in calls.values():
        assert seq[0][0] == 0 and seq[-1][0] == seq[-1][1] >= 2
        assert all(b[0] >= a[0] for a, b in zip(seq, seq[1:]))
    warm: list = []
    planner.solve(weights={"risk": 2.0}, warm_start=serial, progress=lambda d, t: warm.append(
        (d, t)))
    assert warm == [(1, 1)]


def test_warm_start_from_a_trajectory(symmetric):
    _, planner = symmetric
    first = planner.solve({"risk": 10.0}, seeds=["safest"])
    again = planner.solve({"risk": 10.0}, warm_start=first.trajectory)
    assert again.objective <= first.objective + 1e-9       # never worse than the warm start
    assert again.stats.build_time == 0.0                   # the NLP was not rebuilt
    check_feasible(again, planner)


def test_warm_re_solve_at_the_same_weights_keeps_its_status_and_multipliers(symmetric):
    _, planner = symmetric
    first = planner.solve({"risk": 10.0}, seeds=["safest"])
    assert first.status.value == "optimal"
    again = planner.solve({"risk": 10.0}, warm_start=first)
    assert again.objective <= first.objective + 1e-12      # never worse than the warm start
    assert again.status.value in ("optimal", "locally-optimal")   # not a fallback
    assert "converged to the warm start" in again.message or again.objective < first.objective
    assert again._warm is not None                         # a sweep can warm start from it
    assert again.iterations <= 20
    check_feasible(again, planner)
    third = planner.solve({"risk": 5.0}, warm_start=again)
    assert third.status.value != "failed"
    check_feasible(third, planner)


def test_warm_start_better_within_the_smoothing_resolution_is_not_a_fallback():
    """Fig. 10 (point mass, 30 nodes): at w = 0.0104 IPOPT's converged point is 0.02 % worse
    than its warm start in the exact objective (the smoothed risk's tail costs time for no
    exact risk).  The warm start is returned, exactly measured, as locally-optimal, with
    IPOPT's multipliers kept for the next warm start."""
    prob = builtin_problems()["paper-fig10-overlap"]
    planner = Planner(prob, model="point-mass", nodes=30)
    prev = planner.solve(weights={"risk": 0.004768},
                         warm_start=planner.solve(weights={"risk": 0.003248}))
    res = planner.solve(weights={"risk": 0.0104}, warm_start=prev)
    assert res.status is PlanStatus.LOCALLY_OPTIMAL, res.message
    assert "worse than its warm start in the exact objective" in res.message
    assert res.trajectory is prev.trajectory                  # never worse than the warm start
    final = [c for c in res.candidates if c.stage == "final"]
    assert final and all(c.objective > res.objective for c in final)
    assert max(c.objective for c in final) <= res.objective * (1 + 1e-3)
    assert res.risk == prev.risk and res._warm is not None
    check_feasible(res, planner)


def test_quadrotor_goes_round_a_zone():
    p = Problem("quad-zone", [CircleZone([15, 0.5], 4.0)], start=[0, 0], goal=[30, 0],
                terrain=Rectangle(0, 30, -15, 15), altitude=5.0)
    planner = Planner(p, model="quadrotor", nodes=30)
    res = planner.solve({"risk": 10.0}, seeds=["straight", "safest"])
    assert res.status in (PlanStatus.OPTIMAL, PlanStatus.LOCALLY_OPTIMAL, PlanStatus.FALLBACK)
    assert res.risk <= 1e-3 * 16.0
    check_feasible(res, planner)


# ---------------------------------------------------------------- bad input


def test_infeasible_problems_raise_before_solving():
    p = Problem("hop", [], start=[0, 0], goal=[10, 0])
    with pytest.raises(InfeasibleProblemError, match="max_time"):
        Planner(p, max_time=0.5)
    with pytest.raises(InfeasibleProblemError, match="thrust_max"):   # the problem's vehicle
        Planner(p.replace(vehicle={"preset": "rpg-quad", "thrust_max": 1.0}))  # resolved first
    with pytest.raises(InfeasibleProblemError, match="altitude_band"):
        Planner(p, altitude_band=(40.0, 50.0))
    with pytest.raises(InfeasibleProblemError, match="start_velocity"):
        Planner(p, start_velocity=[30.0, 0.0])
    boxed = Problem("box", [], start=[0, 0], goal=[10, 0])
    object.__setattr__(boxed, "terrain", Rectangle(0, 5, -1, 1))   # bypass Problem's check
    with pytest.raises(InfeasibleProblemError, match="goal"):
        Planner(boxed)


def test_bad_options_name_the_field():
    p = Problem("hop", [], start=[0, 0], goal=[10, 0])
    planner = Planner(p, model="point-mass", nodes=10)
    with pytest.raises(UnknownNameError, match="risc"):
        planner.solve({"risc": 1.0})
    with pytest.raises(RiskoptTypeError, match="weights"):
        planner.solve(3.0)
    with pytest.raises(UnknownNameError, match="model"):
        Planner(p, model="helicopter")
    with pytest.raises(UnknownNameError, match="seeds"):
        planner.solve(seeds=["zigzag"])
    with pytest.raises(ValueError, match="nodes"):
        Planner(p, nodes=1)
    # a progress that cannot be called is an error, not silently ignored (DESIGN 6.5)
    with pytest.raises(RiskoptTypeError,
                       match=r"progress must be a callable \(done, total\).*got 5 \(int\)"):
        planner.solve(progress=5)
    with pytest.raises(RiskoptTypeError, match="progress .*got 'bar' \\(str\\)"):
        plan(p, model="point-mass", nodes=10, progress="bar")


# ---------------------------------------------------------------- boundary conditions


def test_free_exit_and_free_entry():
    from riskopt.problem import FreeSide

    terrain = Rectangle(0, 40, 0, 10)
    zones = [CircleZone([20, 5], 3.0)]
    exit_ = Problem("exit", zones, start=[0, 5], goal=FreeSide("x_max"), terrain=terrain,
                    altitude=5.0)
    planner = Planner(exit_, model="point-mass", nodes=30)
    res = planner.solve({"risk": 10.0})
    check_feasible(res, planner)
    end = res.trajectory.x[-1]
    assert end[0] == pytest.approx(terrain.x_max, abs=1e-6)      # on the exit side
    assert np.linalg.norm(end[3:6]) > 1.0                         # flies through it
    both = Problem("through", zones, start=FreeSide("x_min"), goal=FreeSide("x_max"),
                   terrain=terrain, altitude=5.0)
    planner2 = Planner(both, model="point-mass", nodes=30)
    res2 = planner2.solve({"risk": 10.0})
    check_feasible(res2, planner2)
    assert res2.trajectory.x[0, 0] == pytest.approx(terrain.x_min, abs=1e-6)
    assert res2.risk <= 1e-3 * 9.0


def test_given_start_velocity():
    p = Problem("moving", [], start=[0, 0], goal=[30, 0], altitude=5.0)
    planner = Planner(p, model="point-mass", nodes=20, start_velocity=[0.0, 5.0])
    res = planner.solve({"risk": 0.0, "time": 1.0}, seeds="straight")
    assert res.trajectory.x[0, 3:6] == pytest.approx([0.0, 5.0, 0.0], abs=1e-9)
    assert res.status is not PlanStatus.FALLBACK                 # seeds start at rest
    check_feasible(res, planner)


def test_point_mass_rk4_refinement_adds_sub_steps_not_rotation_limits():
    """The study's 3-zone companion configuration: the first point-mass solution fails the
    re-simulation (RK4 error on a coarse grid); the refinement must take more RK4 sub-steps
    (the quadrotor's attitude-rate cap means nothing to a point mass) and end optimal, not
    fall back to the smoothed seed."""
    from riskopt.study import StudyConfig, run_configuration

    cfg = {"blocks": 2, "radii": "fixed", "route": "companion", "seed": 2021}
    (row,) = run_configuration(cfg, StudyConfig(strategies=(), nlp_weights=(1.0,)))
    assert row["status"] == "optimal", row["status"]
    assert row["verified"]


def test_warm_start_pool_ranks_by_the_full_objective_energy_included():
    # two ways round: a fast start that spends more energy and a slower, frugal one. Ranked by
    # risk and time only (the sweep's old pool) the fast one always came first; the full
    # objective puts the frugal one first once energy is weighted
    from riskopt.problem import Objective

    fast = SimpleNamespace(way_round=(), trajectory="fast", risk=0.1, time=2.0, energy=60.0,
                           candidates=())
    frugal = SimpleNamespace(way_round=((0, 1),), trajectory="frugal", risk=0.1, time=2.5,
                             energy=40.0, candidates=())
    pool = WarmStartPool(1)
    pool.add(fast)
    pool.add(frugal)
    no_energy = Objective(risk=1.0, time=1.0, energy=0.0)
    with_energy = Objective(risk=1.0, time=1.0, energy=0.1)
    assert [s.trajectory for s in pool.starts(no_energy)] == ["fast"]
    assert [s.trajectory for s in pool.starts(with_energy)] == ["frugal"]
    # the ranking function is the objective w_risk risk + w_time time + w_energy energy
    assert start_objective(fast, with_energy) == pytest.approx(0.1 + 2.0 + 6.0)
    assert start_objective(frugal, {"risk": 1.0, "time": 1.0, "energy": 0.1}) == \
        pytest.approx(0.1 + 2.5 + 4.0)


def test_objective_weights_pass_through_solve_and_the_pool_unchanged():
    # an Objective given to solve is the result's weights (no dict round trip), and the
    # pool of real results ranks their candidates by it
    from riskopt.problem import Objective

    prob = Problem("hop", [], start=[0, 0], goal=[8, 0], altitude=5)
    planner = Planner(prob, model="point-mass", nodes=10)
    w = Objective(risk=0.0, time=1.0, energy=0.01)
    res = planner.solve(weights=w, seeds="straight")
    assert res.weights == w
    pool = WarmStartPool(2)
    pool.add(res)
    starts = pool.starts(w)
    assert starts and starts[0] is res
    again = planner.solve(weights=w, warm_start=starts[0])
    assert again.weights == w and again.status.has_solution
