"""Tests of riskopt.trajopt.smoothing: geometric paths to smooth, dynamically feasible trajectories.

Independent oracles:
- exact exposure (``path_exposure``) of a polyline provably within ``delta`` of the smoothed
  curve (sample spacing from the acceleration bound given by the convex hull of the
  acceleration control points: chord sag <= h² max|p''| / 8);
- exact distances from dense curve samples to the input path's pieces (written here);
- de Casteljau evaluation of the control points (written here) against the polynomial pieces;
- re-simulation of the flat inputs (``Trajectory.verify``);
- the same QP in cvxpy, solved by CLARABEL (``examples/benchmarks/bench_smoothing.py``, written
  from the documented math, not from the module's matrices);
- the time-optimal trapezoid (speed and horizontal acceleration bounds) as a lower bound on the
  duration of any flight from hover to hover.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import sys
from pathlib import Path as FsPath

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from riskopt import exports
from riskopt.errors import GeometryError, RiskoptTypeError, UnknownNameError, ValidationError
from riskopt.exposure import path_exposure
from riskopt.geometry import Arc, Path, Straight
from riskopt.problem import load_problem
from riskopt.scenarios import random_disks
from riskopt.trajopt.bezier import PiecewisePolynomial
from riskopt.trajopt.models import PointMass, Quadrotor
from riskopt.trajopt.smoothing import SmoothObjective, SmoothStatus, smooth
from riskopt.trajopt.vehicles import vehicle

ROOT = FsPath(__file__).resolve().parents[1]
CLEARANCE = 3.0


def _bench():
    path = ROOT / "examples" / "benchmarks" / "bench_smoothing.py"
    spec = importlib.util.spec_from_file_location("bench_smoothing", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_smoothing", mod)
    spec.loader.exec_module(mod)
    return mod


BENCH = _bench()


# ----------------------------------------------------------------------------- oracles


def _de_casteljau(cps: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Points (len(tau), 2) of the Bézier curve with control points cps (k, 2)."""
    out = []
    for t in tau:
        p = cps.copy()
        while len(p) > 1:
            p = (1 - t) * p[:-1] + t * p[1:]
        out.append(p[0])
    return np.array(out)


def _distance_to_path(path: Path, pts: np.ndarray) -> np.ndarray:
    """Exact distance (n,) from points (n, 2) to a path of straights and arcs."""
    best = np.full(len(pts), np.inf)
    for pc in path.pieces:
        if isinstance(pc, Straight):
            d = pc.b - pc.a
            ll = float(d @ d)
            s = np.clip(((pts - pc.a) @ d) / ll, 0, 1) if ll > 0 else np.zeros(len(pts))
            dist = np.linalg.norm(pts - (pc.a + s[:, None] * d), axis=1)
        else:
            rel = pts - pc.center
            ang = np.arctan2(rel[:, 1], rel[:, 0])
            on = pc.contains_angle(ang)
            ends = np.minimum(np.linalg.norm(pts - pc.start, axis=1),
                              np.linalg.norm(pts - pc.end, axis=1))
            dist = np.where(on, np.abs(np.linalg.norm(rel, axis=1) - pc.radius), ends)
        best = np.minimum(best, dist)
    return best


def _safe_polyline(res, delta: float) -> np.ndarray:
    """A polyline (n, 2) of curve samples within ``delta`` m of the continuous curve."""
    cps = res.control_points
    dur = res.polynomial.durations
    acc = 42.0 * np.diff(cps, n=2, axis=1) / dur[:, None, None] ** 2
    amax = np.linalg.norm(acc, axis=2).max(axis=1)            # hull bound on |p''| per piece
    b = res.polynomial.breakpoints
    ts = []
    for j in range(len(dur)):
        h = math.sqrt(8 * delta / max(amax[j], 1e-12))
        k = max(2, math.ceil(dur[j] / h))
        ts.append(b[j] + dur[j] * np.arange(k) / k)
    ts.append(b[-1:])
    return res.polynomial.evaluate(np.concatenate(ts))[:, :2]


def _dense(res, per_piece: int = 40) -> tuple[np.ndarray, np.ndarray]:
    b = res.polynomial.breakpoints
    t = np.concatenate([np.linspace(b[j], b[j + 1], per_piece) for j in range(len(b) - 1)])
    return t, res.polynomial


# ----------------------------------------------------------------------------- fixtures


def _zero_risk_path(zones, start, goal, planner: str) -> Path:
    from riskopt.planners import bug_path, safest_path

    if planner == "bug":
        r = bug_path(zones, start, goal, mode="boundary", clearance=CLEARANCE)
    else:
        r = safest_path(zones, start, goal, clearance=CLEARANCE)
    return r.path


PAPER = [("paper-fig8-detour", "bug"), ("paper-fig10-sparse", "bug"),
         ("paper-fig10-overlap", "bug"), ("paper-fig10-overlap", "safest")]


@pytest.fixture(scope="module")
def paper_runs():
    out = {}
    for name, planner in PAPER:
        pb = load_problem(ROOT / "problems" / f"{name}.yaml")
        path = _zero_risk_path(pb.zones, pb.start, pb.goal, planner)
        for veh in ("rpg-quad", "crazyflie"):
            res = smooth(path, veh, corridor=CLEARANCE, altitude=pb.altitude)
            out[(name, planner, veh)] = (pb, path, res)
    return out


# ----------------------------------------------------------------------------- zero risk


@pytest.mark.parametrize("veh", ["rpg-quad", "crazyflie"])
@pytest.mark.parametrize("name,planner", PAPER)
def test_zero_risk_paper_problems(paper_runs, name, planner, veh):
    pb, path, res = paper_runs[(name, planner, veh)]
    assert path_exposure(path, pb.zones).total == 0.0       # the input keeps the clearance
    assert res.status is SmoothStatus.OPTIMAL, res.message
    assert res.certified
    poly = _safe_polyline(res, res.corridor.margin / 4)
    assert path_exposure(poly, pb.zones).total == 0.0
    gaps = np.linalg.norm(poly[:, None] - pb.zones.centers[None], axis=2) - pb.zones.radii
    assert gaps.min() > 0.0
    # hover at both ends, at the problem's altitude
    tr = res.trajectory
    model = tr.model
    np.testing.assert_allclose(tr.x[0], model.hover_state([*pb.start, pb.altitude]),
                               atol=1e-7)
    np.testing.assert_allclose(tr.x[-1], model.hover_state([*pb.goal, pb.altitude]),
                               atol=1e-7)


@pytest.mark.parametrize("name,planner,veh", [
    *[(n, p, v) for n, p in PAPER[:3] for v in ("rpg-quad", "crazyflie")],
    ("paper-fig10-overlap", "safest", "crazyflie"),
])
def test_paper_trajectories_pass_verify(paper_runs, name, planner, veh):
    _, _, res = paper_runs[(name, planner, veh)]
    # per-interval re-simulation: the open-loop quadrotor is unstable, so over a minute any
    # integration difference grows like g t² times the attitude error (Trajectory.verify docs)
    report = res.trajectory.verify(reset=True)
    assert report.ok, str(report)
    assert report.state_errors["body_rate"] < 1e-4
    assert res.limit_ratio <= 1.0


@functools.cache
def _random_family(seed: int):
    from riskopt.planners import safest_path

    zones = random_disks(8, box=(20, -40, 180, 40), radius_range=(6.0, 12.0), overlap=False,
                         seed=seed)
    r = safest_path(zones, np.array([0.0, 0.0]), np.array([200.0, 0.0]), clearance=CLEARANCE)
    return zones, r


@pytest.mark.parametrize("veh", ["rpg-quad", "crazyflie"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_zero_risk_random_family(seed, veh):
    zones, r = _random_family(seed)
    assert r.status.value == "zero-risk"
    # verify inside the loop: the result is the re-simulated, limit-checked one
    res = smooth(r.path, veh, corridor=CLEARANCE, altitude=20.0, verify=True)
    assert res.status is SmoothStatus.OPTIMAL, res.message
    assert res.report is not None and res.report.ok, str(res.report)
    assert res.iterations <= 25 and not res.budget_exhausted
    poly = _safe_polyline(res, res.corridor.margin / 4)
    assert path_exposure(poly, zones).total == 0.0
    assert _distance_to_path(r.path, poly).max() <= CLEARANCE


def test_algorithm2_path_smoothed():
    path, zones = BENCH.algorithm2_path(6, clearance=2.0, seed=3)
    assert path_exposure(path, zones).total == 0.0
    res = smooth(path, "rpg-quad", corridor=2.0)
    assert res.status is SmoothStatus.OPTIMAL, res.message
    assert path_exposure(_safe_polyline(res, res.corridor.margin / 4), zones).total == 0.0


# ----------------------------------------------------------------------------- guarantees


@pytest.fixture(scope="module")
def bounded():
    pb = load_problem(ROOT / "problems" / "paper-fig8-detour.yaml")
    path = _zero_risk_path(pb.zones, pb.start, pb.goal, "bug")
    res = smooth(path, "rpg-quad", corridor=1.5, v_max=6.0, a_max=2.5, altitude=pb.altitude)
    return path, res


def test_continuous_curve_within_corridor_and_bounds(bounded):
    path, res = bounded
    assert res.status is SmoothStatus.OPTIMAL, res.message
    assert (res.v_max, res.a_max) == (6.0, 2.5)
    pp = res.polynomial
    b = pp.breakpoints
    t = np.concatenate([np.linspace(b[j], b[j + 1], 200) for j in range(pp.n_pieces)])
    pos = pp.evaluate(t)[:, :2]
    assert _distance_to_path(path, pos).max() <= 1.5
    assert np.linalg.norm(pp.evaluate(t, 1)[:, :2], axis=1).max() <= 6.0
    assert np.linalg.norm(pp.evaluate(t, 2)[:, :2], axis=1).max() <= 2.5
    # the hull argument itself: every control point is in its polygon, every derivative
    # control point within the bound
    # (faces pulled in by the margin: within it of them is inside the true tube)
    assert res.corridor.violation(res.control_points, tube_only=True).max() <= 1e-12
    assert _distance_to_path(path, res.control_points.reshape(-1, 2)).max() <= 1.5
    dur = pp.durations[:, None, None]
    assert np.linalg.norm(7 * np.diff(res.control_points, axis=1) / dur, axis=2).max() <= 6.0
    assert np.linalg.norm(42 * np.diff(res.control_points, n=2, axis=1) / dur ** 2,
                          axis=2).max() <= 2.5
    assert res.max_deviation <= 1.5
    assert res.max_deviation == pytest.approx(_distance_to_path(path, pos).max(), abs=0.05)


def test_default_speed_bound_is_the_vehicles(paper_runs):
    _, _, res = paper_runs[("paper-fig8-detour", "bug", "crazyflie")]
    vmax = vehicle("crazyflie").max_speed
    assert res.v_max < vmax
    pp = res.polynomial
    t = np.linspace(0, pp.duration, 20001)
    assert np.linalg.norm(pp.evaluate(t, 1), axis=1).max() <= res.v_max


@settings(max_examples=6, deadline=None)
@given(st.lists(st.tuples(st.floats(-30, 30), st.floats(-30, 30)), min_size=2, max_size=5),
       st.floats(0.3, 3.0))
def test_random_polylines_stay_in_corridor(points, corridor):
    pts = np.array([[0.0, 0.0]] + [list(p) for p in points])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    pts = pts[np.r_[True, seg > 0.5]]
    assume(len(pts) >= 2)         # (every point within 0.5 m of the origin: no path)
    res = smooth(pts, "crazyflie", corridor=corridor, altitude=2.0, max_iterations=12)
    assert res.status in (SmoothStatus.OPTIMAL, SmoothStatus.LIMITS_VIOLATED), res.message
    t = np.linspace(0, res.duration, 4000)
    dist = _distance_to_path(Path.from_polyline(pts), res.polynomial.evaluate(t)[:, :2])
    assert dist.max() <= corridor
    np.testing.assert_allclose(res.polynomial.evaluate(0.0)[:2], pts[0], atol=1e-7)
    np.testing.assert_allclose(res.polynomial.evaluate(res.duration)[:2], pts[-1], atol=1e-7)


# ----------------------------------------------------------------------------- the QP


CASES = {
    "straight": dict(path=[[0, 0], [12, 0]], vehicle="crazyflie", corridor=0.5),
    "corner": dict(path=[[0, 0], [8, 0], [8, 6]], vehicle="crazyflie", corridor=0.4),
    "arc": dict(path=Path([Straight([0, 0], [4, 0]), Arc([4, 3], 3.0, -math.pi / 2, math.pi),
                           Straight([4, 6], [0, 6])]), vehicle="rpg-quad", corridor=0.6),
    "arc-a_max": dict(path=Path([Straight([0, 0], [4, 0]),
                                 Arc([4, 3], 3.0, -math.pi / 2, math.pi / 2)]),
                      vehicle="rpg-quad", corridor=0.6, a_max=1.0, v_max=3.0),
    "jerk": dict(path=[[0, 0], [6, 0], [6, 6], [12, 6]], vehicle="crazyflie", corridor=0.3,
                 objective="jerk"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_qp_optimum_matches_cvxpy(case):
    kw = dict(CASES[case])
    path = kw.pop("path")
    res = smooth(path, altitude=1.0, **kw)
    assert res.status is SmoothStatus.OPTIMAL, res.message
    assert res.certified
    geo = path if isinstance(path, Path) else Path.from_polyline(path)
    cv = BENCH.solve_cvxpy(res, geo.start, geo.end)
    assert cv.status in ("optimal", "optimal_inaccurate")
    assert cv.ours == pytest.approx(cv.value, rel=1e-6)
    # and our solution is feasible for the cvxpy model (continuity, boundary conditions,
    # corridor polygons, speed and acceleration polygons), not merely as good
    assert cv.residual <= 1e-9 * max(1.0, float(np.abs(res.control_points).max()))
    # the snap (or jerk) integral alone, by quadrature of the polynomial pieces
    k = SmoothObjective(kw.get("objective", "snap")).order
    xg, wg = np.polynomial.legendre.leggauss(8)
    b = res.polynomial.breakpoints
    total = 0.0
    for j in range(res.polynomial.n_pieces):
        t = b[j] + 0.5 * (xg + 1) * (b[j + 1] - b[j])
        d = res.polynomial.evaluate(t, k)[:, :2]
        total += 0.5 * (b[j + 1] - b[j]) * float(wg @ np.sum(d * d, axis=1))
    assert res.objective == pytest.approx(total, rel=1e-9)


def test_polynomial_pieces_match_control_points_and_are_c5():
    res = smooth([[0, 0], [10, 0], [10, 10]], "crazyflie", corridor=0.5, altitude=1.5,
                 yaw=0.3)
    pp = res.polynomial
    assert isinstance(pp, PiecewisePolynomial)
    assert pp.coefficients.shape == (pp.n_pieces, 8, 4) and pp.degree <= 7
    assert pp.names == ("x", "y", "z", "yaw")
    b = pp.breakpoints
    tau = np.linspace(0, 1, 7)
    for j in range(pp.n_pieces):
        want = _de_casteljau(res.control_points[j], tau)
        got = pp.evaluate(b[j] + tau * pp.durations[j] * (1 - 1e-12))[:, :2]
        np.testing.assert_allclose(got, want, atol=1e-9)
    assert np.all(pp.coefficients[:, 0, 2] == 1.5) and np.all(pp.coefficients[:, 1:, 2] == 0)
    assert np.all(pp.coefficients[:, 0, 3] == 0.3)
    # continuity to the crackle at every joint (from the raw coefficients)
    for r in range(6):
        for j in range(pp.n_pieces - 1):
            c = pp.coefficients[j, :, :2]
            end = sum(math.perm(p, r) * c[p] * pp.durations[j] ** (p - r) for p in range(r, 8))
            start = math.factorial(r) * pp.coefficients[j + 1, r, :2]
            scale = max(1.0, float(np.abs(end).max()))
            assert np.abs(end - start).max() <= 1e-7 * scale, (r, j)
    np.testing.assert_allclose(pp.to_ppoly()(b[1] + 0.1), pp.evaluate(b[1] + 0.1), atol=1e-12)
    # the trajectory is the flat map of these pieces
    tr = res.trajectory
    assert tr.duration == pytest.approx(pp.duration)
    np.testing.assert_allclose(tr.positions, pp.evaluate(tr.t)[:, :3], atol=1e-9)
    np.testing.assert_allclose(tr.velocities, pp.evaluate(tr.t, 1)[:, :3], atol=1e-9)


def test_crazyflie_export_copies_the_pieces(tmp_path):
    res = smooth([[0, 0], [4, 0], [4, 3]], "crazyflie", corridor=0.3, altitude=1.0)
    assert res.polynomial.n_pieces <= exports.CRAZYFLIE_MAX_PIECES
    report = exports.export(res, tmp_path / "t.crazyflie.csv", format="crazyflie")
    dur, coef = exports.read_crazyflie(tmp_path / "t.crazyflie.csv")
    np.testing.assert_allclose(dur, res.polynomial.durations, rtol=1e-12)
    np.testing.assert_allclose(coef[:, :, :3], res.polynomial.coefficients[:, :, :3],
                               rtol=1e-12, atol=1e-12)
    assert report.items == res.polynomial.n_pieces


# ----------------------------------------------------------------------------- time optimality


V_CRUISE = 8.0          # the paper study's cruise speed, m/s


def _horizontal_capability(veh) -> float:
    """The largest horizontal acceleration of a level flight, m/s²: the thrust axis tilted by
    at most ``max_tilt``, the thrust at most ``f_max`` (``min(g tan(max_tilt),
    sqrt(f_max² - g²))``)."""
    g = veh.gravity
    return min(g * math.tan(veh.max_tilt), math.sqrt(veh.thrust_accel_max ** 2 - g ** 2))


def _trapezoid_time(length: float, v: float, a: float) -> float:
    """The time-optimal rest-to-rest flight of ``length`` m with speed <= ``v`` and
    |acceleration| <= ``a``: accelerate for ``v / a`` s, cruise, brake for ``v / a`` s, i.e.
    ``length / v + v / a`` (for ``length >= v² / a``; else the triangle ``2 sqrt(length /
    a)``).  No smooth flight from hover to hover can be faster."""
    if length >= v * v / a:
        return length / v + v / a
    return 2.0 * math.sqrt(length / a)


def _dense_speeds(res, n: int = 100001) -> np.ndarray:
    t = np.linspace(0.0, res.duration, n)
    return np.linalg.norm(res.polynomial.evaluate(t, 1)[:, :2], axis=1)


@pytest.fixture(scope="module")
def cruise_runs():
    """The straight and the Fig. 10 safest path flown at v_max = 8 m/s (the paper study)."""
    pb = load_problem(ROOT / "problems" / "paper-fig10-overlap.yaml")
    path = _zero_risk_path(pb.zones, pb.start, pb.goal, "safest")
    straight = Path([Straight([0, 0], [424, 0])])
    out = {"straight": (None, straight, smooth(straight, "rpg-quad", v_max=V_CRUISE,
                                               altitude=pb.altitude))}
    for name, veh in (("rpg-quad", "rpg-quad"),
                      ("swarmlab", {"preset": "swarmlab-quad", "max_speed": 8.5})):
        out[name] = (pb, path, smooth(path, veh, corridor=CLEARANCE, v_max=V_CRUISE,
                                      altitude=pb.altitude))
    return out


def test_straight_flies_close_to_the_trapezoid_bound(cruise_runs):
    _, path, res = cruise_runs["straight"]
    assert res.status is SmoothStatus.OPTIMAL and res.certified, res.message
    veh = vehicle("rpg-quad")
    ideal = _trapezoid_time(path.length, V_CRUISE, _horizontal_capability(veh))
    assert ideal == pytest.approx(424 / 8 + 8 / 17.0, abs=0.05)      # 53.5 s
    assert res.duration <= 1.25 * ideal
    speed = _dense_speeds(res)
    assert speed.max() <= V_CRUISE and speed.max() >= 0.85 * V_CRUISE
    # it cruises: most of the flight within 10 % of the speed bound
    assert np.mean(speed >= 0.9 * V_CRUISE) >= 0.8
    assert res.limit_ratio <= 1.0
    assert np.abs(res.control_points[:, :, 1]).max() <= 1e-7       # on its line
    assert res.trajectory.verify(reset=True).ok


def test_straight_optimum_matches_cvxpy(cruise_runs):
    _, path, res = cruise_runs["straight"]
    cv = BENCH.solve_cvxpy(res, path.start, path.end)
    assert cv.status in ("optimal", "optimal_inaccurate")
    assert cv.ours == pytest.approx(cv.value, rel=1e-6)
    assert cv.residual <= 1e-9 * max(1.0, float(np.abs(res.control_points).max()))


@pytest.mark.parametrize("name", ["rpg-quad", "swarmlab"])
def test_paper_path_cruises_at_the_study_speed(cruise_runs, name):
    pb, path, res = cruise_runs[name]
    assert res.status is SmoothStatus.OPTIMAL and res.certified, res.message
    assert res.duration <= 80.0                 # 444 m: 140.6 s and 95.4 s before
    speed = _dense_speeds(res)
    assert speed.max() <= V_CRUISE and speed.max() >= 0.85 * V_CRUISE
    assert res.limit_ratio <= 1.0
    # the guarantees: the continuous curve within the corridor, zero exact exposure
    assert res.corridor.violation(res.control_points, tube_only=True).max() <= 1e-12
    assert _distance_to_path(path, res.control_points.reshape(-1, 2)).max() <= CLEARANCE
    poly = _safe_polyline(res, res.corridor.margin / 4)
    assert path_exposure(poly, pb.zones).total == 0.0
    assert _distance_to_path(path, poly).max() <= CLEARANCE
    report = res.trajectory.verify(reset=True)
    assert report.ok, str(report)


def test_iteration_budget_counts_every_qp_solve():
    # stretching and compression trials alike; the message tells the compression
    path = Path([Straight([0, 0], [60, 0]), Arc([60, 20], 20.0, -math.pi / 2, math.pi / 2)])
    for budget in (1, 2, 4, 25):
        res = smooth(path, "rpg-quad", v_max=V_CRUISE, corridor=1.0, altitude=10.0,
                     max_iterations=budget)
        assert res.iterations <= budget
        assert res.status in (SmoothStatus.OPTIMAL, SmoothStatus.LIMITS_VIOLATED), res.message
        if res.status is SmoothStatus.OPTIMAL:
            assert res.limit_ratio <= 1.0 and res.certified
        if "compressed from" in res.message:
            before = float(res.message.split("compressed from ")[1].split(" s")[0])
            assert before > res.duration


# ----------------------------------------------------------------------------- time weight


def test_time_weight_trades_smoothness_for_time():
    path = [[0, 0], [15, 0], [15, 10]]
    kw = dict(corridor=0.5, altitude=5.0)
    # the nominal allocation and its smoothness cost (first QP solve only)
    nominal = smooth(path, "rpg-quad", max_iterations=1, **kw)
    j0, t0 = nominal.objective, nominal.duration
    # rho for which the best global scale is 2 (slow enough that no limit binds):
    # d/dlam (J0 lam^-7 + rho T0 lam) = 0 at lam = 2
    rho = 7 * j0 / (t0 * 2.0 ** 8)
    global_cost = j0 * 2.0 ** -7 + rho * t0 * 2.0
    res = smooth(path, "rpg-quad", time_weight=rho, **kw)
    assert res.status is SmoothStatus.OPTIMAL and res.certified, res.message
    assert not res.budget_exhausted and "descent step(s)" in res.message
    # the per-piece descent beats the best global scale of the nominal allocation by far
    # (36 % here)
    cost = res.objective + rho * res.duration
    assert cost <= 0.8 * global_cost
    # stationarity along the uniform scaling of the result (no limit binds): 7 J = rho T
    assert 7 * res.objective == pytest.approx(rho * res.duration, rel=0.06)
    faster = smooth(path, "rpg-quad", time_weight=rho * 30, **kw)
    assert faster.status is SmoothStatus.OPTIMAL, faster.message
    assert faster.duration < res.duration
    assert faster.objective > res.objective
    assert faster.limit_ratio <= 1.0


def test_duration_gradient_matches_central_differences():
    """The envelope-theorem sensitivity of the QP's optimal value to each piece's duration
    (used by the time-weight descent) against central differences of re-solved QPs."""
    from riskopt.trajopt import smoothing as sm

    path = sm._as_path([[0, 0], [15, 0], [15, 10]])
    model = Quadrotor("rpg-quad")
    vmax = model.vehicle.max_speed * 0.97
    prims, segs, dur = sm._pieces(path, model, 0.5, vmax, None, np.zeros(2), np.zeros(2),
                                  5.0, 0.0)
    qp = sm._QP(segs, 4, prims[0].point(0.0), prims[-1].point(prims[-1].length),
                np.zeros(2), np.zeros(2), vmax, None, width=0.5,
                regularization=sm._REGULARIZATION)

    def value(d):
        sol = qp.solve(d)
        assert sol.certified
        return sm._objective_value(sol.control_points, d, 4)

    j = value(dur)
    active = qp._last[1][qp._ineq] != 0
    assert active.any()                          # corridor rows hold: not only the snap term
    grad = qp.duration_gradient(dur)
    h = 1e-4
    fd = np.array([(value(dur * np.exp(h * e)) - value(dur * np.exp(-h * e))) / (2 * h)
                   for e in np.eye(len(dur))])
    np.testing.assert_allclose(grad / j, fd / j, atol=1e-5)


# ----------------------------------------------------------------------------- degenerate


def test_single_straight_stays_on_its_line():
    res = smooth(Straight([0, 0], [30, 0]), "rpg-quad", corridor=1.0, altitude=10.0)
    assert res.status is SmoothStatus.OPTIMAL
    assert res.polynomial.n_pieces >= 4
    assert np.abs(res.control_points[:, :, 1]).max() <= 1e-7
    t = np.linspace(0, res.duration, 2001)
    v = res.polynomial.evaluate(t, 1)[:, 0]
    assert v.min() >= -1e-9                                    # never backs up
    assert res.trajectory.verify().ok                          # open loop, a few seconds


def test_u_turn_polyline():
    pts = [[0, 0], [10, 0], [0, 0.0]]
    res = smooth(pts, "crazyflie", corridor=0.5, altitude=1.0)
    assert res.status is SmoothStatus.OPTIMAL, res.message
    t = np.linspace(0, res.duration, 5000)
    pos = res.polynomial.evaluate(t)[:, :2]
    assert _distance_to_path(Path.from_polyline(pts), pos).max() <= 0.5
    # it turns round inside the corridor (the corner's two polygons coincide, so it may turn
    # before the far end: every point of the way out is on the path)
    speed = np.linalg.norm(res.polynomial.evaluate(t, 1)[:, :2], axis=1)
    assert speed[len(t) // 4: 3 * len(t) // 4].min() < 0.2
    assert res.trajectory.verify(reset=True).ok


def test_very_short_path():
    res = smooth([[1.0, 1.0], [1.03, 1.0]], "crazyflie", corridor=0.01, altitude=1.0)
    assert res.status is SmoothStatus.OPTIMAL
    assert 0.0 < res.duration < 5.0
    assert res.max_deviation <= 0.01
    assert res.trajectory.verify().ok


def test_corridor_zero_is_an_error():
    with pytest.raises(ValidationError, match="corridor must be > 0 m .* got 0.0"):
        smooth([[0, 0], [1, 0]], corridor=0.0)
    with pytest.raises(ValidationError, match="corridor.*got -1.0"):
        smooth([[0, 0], [1, 0]], corridor=-1.0)


def test_zero_length_path_is_an_error():
    with pytest.raises(GeometryError, match="path must have a positive length"):
        smooth([[1, 1], [1, 1]])


def test_unreachable_boundary_speed_gives_a_status():
    res = smooth([[0, 0], [50, 0]], "rpg-quad", corridor=1.0, start_velocity=[40.0, 0.0])
    assert res.status is SmoothStatus.INFEASIBLE
    assert "boundary velocity exceeds the speed bound" in res.message
    assert res.trajectory is not None and res.polynomial.n_pieces >= 4
    np.testing.assert_allclose(res.polynomial.evaluate(0.0, 1)[:2], [40.0, 0.0], atol=1e-6)


def test_limits_no_allocation_meets_give_a_status():
    # steady flight at 2 m/s against linear drag needs atan(c_d v / g) = 3.5° of tilt: a
    # vehicle allowed 0.5° cannot start like that however slowly it then flies
    stiff = vehicle({"preset": "rpg-quad", "max_tilt": math.radians(0.5)})
    res = smooth([[0, 0], [40, 0]], stiff, corridor=1.0, start_velocity=[2.0, 0.0],
                 max_iterations=5)
    assert res.status is SmoothStatus.LIMITS_VIOLATED
    assert res.iterations == 5
    assert res.limit_ratio > 1.0 and res.limit_ratios["tilt"] > 1.0
    assert "max_iterations=5" in res.message and "tilt" in res.message
    assert res.trajectory is not None


def test_iteration_budget_exhausted_returns_best(paper_runs):
    # (a path whose nominal allocation exceeds the limits: one QP solve cannot meet them)
    pb, path, _ = paper_runs[("paper-fig10-sparse", "bug", "rpg-quad")]
    res = smooth(path, "rpg-quad", corridor=CLEARANCE, max_iterations=1)
    assert res.status is SmoothStatus.LIMITS_VIOLATED
    assert res.iterations == 1 and res.limit_ratio > 1.0
    # the QP guarantees still hold
    poly = _safe_polyline(res, res.corridor.margin / 4)
    assert path_exposure(poly, pb.zones).total == 0.0


# ----------------------------------------------------------------------------- options


def test_point_mass_model_and_vehicle_objects():
    m = PointMass(vehicle("swarmlab-quad"))
    res = smooth([[0, 0], [10, 0], [10, 10]], m, corridor=0.5, altitude=3.0)
    assert res.status is SmoothStatus.OPTIMAL
    assert res.trajectory.model == m
    assert res.trajectory.verify().ok
    res2 = smooth([[0, 0], [10, 0]], vehicle("swarmlab-quad"), corridor=0.5)
    assert res2.trajectory.model == Quadrotor("swarmlab-quad")


def test_verify_option_attaches_the_report():
    res = smooth([[0, 0], [6, 0], [6, 4]], "crazyflie", corridor=0.3, altitude=1.0,
                 verify=True)
    assert res.report is not None and res.report.ok
    assert res.status is SmoothStatus.OPTIMAL


def test_verify_failure_stretches_and_retries(monkeypatch):
    """``verify=True`` is part of the time-allocation loop: with the limit samples cut to the
    knots (so the sampled check misses every peak inside a piece) the compressed allocation
    fails verify, and the loop stretches where it failed and solves again until it passes."""
    from riskopt.trajopt import smoothing as sm

    knots = sm.SmoothOptions(samples_per_piece=2, sample_dt=1e9)   # samples at the knots only
    path, kw = [[0, 0], [6, 0], [6, 4]], dict(corridor=0.3, altitude=1.0, options=knots)
    blind = smooth(path, "crazyflie", **kw)
    assert blind.status is SmoothStatus.OPTIMAL and blind.report is None
    assert not blind.trajectory.verify(reset=True).ok
    res = smooth(path, "crazyflie", verify=True, **kw)
    assert res.status is SmoothStatus.OPTIMAL, res.message
    assert res.report.ok and res.trajectory.verify(reset=True).ok
    assert "verify failed for" in res.message and "stretched there" in res.message
    assert res.duration > blind.duration
    assert res.iterations <= 25 and res.certified and not res.budget_exhausted
    # the budget runs out after a failure (the compressed allocation fails verify, and so
    # does the stretched one): the first allocation to meet the sampled limits, which a
    # smaller budget returns, is flown as a last resort and passes
    short = smooth(path, "crazyflie", verify=True, max_iterations=5, **kw)
    assert short.status is SmoothStatus.OPTIMAL, short.message
    assert short.budget_exhausted and short.iterations <= 5
    assert short.report.ok and short.trajectory.verify(reset=True).ok
    assert "first allocation of search round 1" in short.message
    assert "max_iterations=5" in short.message
    tiny = smooth(path, "crazyflie", verify=True, max_iterations=2, **kw)
    assert tiny.status is SmoothStatus.OPTIMAL and tiny.report.ok, tiny.message
    assert short.duration == pytest.approx(tiny.duration, rel=1e-9)
    assert res.duration < tiny.duration


def test_verify_failure_without_a_passing_allocation_is_limits_violated(monkeypatch):
    """A candidate that meets the sampled limits but fails verify is not ``optimal``: with
    the nominal profile at the full limits (not half) and the limit samples cut to the knots,
    the first allocation fails verify and one QP solve leaves no retry."""
    from riskopt.trajopt import smoothing as sm

    knots = sm.SmoothOptions(samples_per_piece=2, sample_dt=1e9, s_start=1.0, ramp_target=1.0)
    path, kw = [[0, 0], [6, 0], [6, 4]], dict(corridor=0.3, altitude=1.0, options=knots)
    res = smooth(path, "crazyflie", verify=True, max_iterations=1, **kw)
    assert res.status is SmoothStatus.LIMITS_VIOLATED, res.message
    assert res.limit_ratio <= 1.0 and res.budget_exhausted and res.iterations == 1
    assert res.report is not None and not res.report.ok
    assert res.message.startswith("verify failed")
    assert "max_iterations=1" in res.message
    # the QP guarantees still hold
    assert res.max_deviation <= 0.3 + 1e-9


def test_verify_retries_never_do_worse_with_more_budget(monkeypatch):
    """Regression: with the budget gone after a verify failure, the result was the failing
    compressed allocation although a smaller budget returns an earlier one that passes:
    max_iterations 2-3 gave ``optimal`` (4.82 s), 4-6 ``limits-violated``, 7+ ``optimal``
    (4.40 s).  Now the first allocation to meet the sampled limits is flown as a last resort:
    the status never gets worse with more budget, nor the duration of an ``optimal`` one."""
    from riskopt.trajopt import smoothing as sm

    knots = sm.SmoothOptions(samples_per_piece=2, sample_dt=1e9)   # samples at the knots only
    path, kw = [[0, 0], [6, 0], [6, 4]], dict(corridor=0.3, altitude=1.0, options=knots)
    rank = {SmoothStatus.OPTIMAL: 3, SmoothStatus.LIMITS_VIOLATED: 2,
            SmoothStatus.INACCURATE: 1, SmoothStatus.INFEASIBLE: 0}
    prev = None
    for budget in range(2, 9):
        res = smooth(path, "crazyflie", verify=True, max_iterations=budget, **kw)
        assert res.iterations <= budget, res.message
        # honest: optimal means it met the sampled limits and passed verify
        assert (res.status is SmoothStatus.OPTIMAL) == (res.limit_ratio <= 1.0 and
                                                        res.report.ok), res.message
        if prev is not None:
            assert rank[res.status] >= rank[prev.status], (budget, res.message)
            if res.status is SmoothStatus.OPTIMAL and prev.status is SmoothStatus.OPTIMAL:
                assert res.duration <= prev.duration * (1 + 1e-9), (budget, res.message)
        prev = res
    assert prev.status is SmoothStatus.OPTIMAL and prev.duration < 4.6


def test_verify_retry_that_solves_no_qp_keeps_the_earlier_rounds(monkeypatch):
    """Regression: a search after a verify failure whose every QP failed went to the relaxed
    fallback (past the budget; ``infeasible``, outside the bounds, and the result whenever
    its curve passed verify) although an earlier round had found corridor-feasible curves --
    here 10 solves for a budget of 8 and ``limits-violated``.  Now such a round adds nothing,
    and the last resort flies the first round's first allocation to meet the limits."""
    from riskopt.trajectory import Trajectory
    from riskopt.trajopt import smoothing as sm

    knots = sm.SmoothOptions(samples_per_piece=2, sample_dt=1e9)
    failures = [0]
    real_verify, real_solve = Trajectory.verify, sm._QP.solve

    def verify(self, **options):
        report = real_verify(self, **options)
        failures[0] += not report.ok
        return report

    def solve(self, dur, **options):
        # every QP is infeasible once two allocations failed verify
        if failures[0] >= 2:
            return sm._QPSolution(False, "primal infeasible (test)", None, 0, 0.0)
        return real_solve(self, dur, **options)

    monkeypatch.setattr(Trajectory, "verify", verify)
    monkeypatch.setattr(sm._QP, "solve", solve)
    res = smooth([[0, 0], [6, 0], [6, 4]], "crazyflie", corridor=0.3, altitude=1.0,
                 verify=True, max_iterations=8, options=knots)
    assert res.status is SmoothStatus.OPTIMAL and res.report.ok, res.message
    assert res.iterations <= 8 and res.budget_exhausted
    assert failures[0] == 2
    assert "found no solvable QP" in res.message
    assert "first allocation of search round 1" in res.message
    assert res.max_deviation <= 0.3 + 1e-9


@pytest.mark.parametrize("kwargs,error,pattern", [
    (dict(objective="crackle"), UnknownNameError, "objective must be one of 'jerk', 'snap'"),
    (dict(time_weight=-1.0), ValidationError, "time_weight must be >= 0"),
    (dict(v_max=0.0), ValidationError, "v_max must be > 0"),
    (dict(a_max=-2.0), ValidationError, "a_max must be > 0"),
    (dict(start_velocity=[1.0, 0.0, 0.5]), ValidationError, r"start_velocity\[2\] must be 0"),
    (dict(end_velocity="fast"), RiskoptTypeError, "end_velocity"),
    (dict(max_iterations=0), ValidationError, "max_iterations must be an integer >= 1"),
    (dict(altitude=-5.0), ValidationError, "altitude must be > 0"),
])
def test_bad_options(kwargs, error, pattern):
    with pytest.raises(error, match=pattern):
        smooth([[0, 0], [5, 0]], "crazyflie", **kwargs)


def test_bad_path_and_vehicle():
    with pytest.raises(ValidationError, match=r"path must be a polyline of shape \(n, 2\)"):
        smooth(np.zeros((4, 3)))
    with pytest.raises(RiskoptTypeError, match="path must be a Path"):
        smooth("S to T")
    with pytest.raises(UnknownNameError, match="did you mean 'crazyflie'"):
        smooth([[0, 0], [5, 0]], "crazyfly")


def test_planner_result_gives_the_default_corridor():
    """A geometric planner's result (``.path`` and ``.clearance``) is smoothed within its
    clearance when no corridor is given (a zero-risk path stays zero-risk); an explicit
    corridor wins, and a zero clearance falls back to the 1 m default."""
    from dataclasses import dataclass

    from riskopt.trajopt.smoothing import SmoothOptions

    @dataclass(frozen=True)
    class Planned:
        path: Path
        clearance: float

    path = Path.from_polyline(np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 6.0]]))
    res = smooth(Planned(path, 0.3), "crazyflie", altitude=1.0)
    assert res.corridor.width == 0.3 and res.status is SmoothStatus.OPTIMAL, res.message
    assert res.max_deviation <= 0.3 + 1e-9
    plain = smooth(path, "crazyflie", corridor=0.3, altitude=1.0)
    assert res.duration == pytest.approx(plain.duration, rel=1e-12)
    assert smooth(Planned(path, 0.3), "crazyflie", corridor=0.5,
                  altitude=1.0).corridor.width == 0.5
    assert smooth(Planned(path, 0.0), "crazyflie", altitude=1.0).corridor.width == 1.0
    with pytest.raises(ValidationError):
        smooth(Planned(path, -1.0), "crazyflie", altitude=1.0)
    # the options are validated and passed through
    assert smooth(path, "crazyflie", corridor=0.3, altitude=1.0,
                  options=SmoothOptions()).duration == pytest.approx(plain.duration, rel=1e-12)
    with pytest.raises(ValidationError):
        SmoothOptions(samples_per_piece=0)
    with pytest.raises(RiskoptTypeError):
        smooth(path, "crazyflie", options={"samples_per_piece": 2})

