"""Exposure in altitude and time against an independent quadrature.

The oracle shares no code with riskopt's exposure: zones are plain dicts here, their density is
written from the definition (centre ``c0 + v t``, radius ``r0 + g t``, counted only for
``floor < z < ceiling`` and inside an active window ``[t0, t1)``), the curve is evaluated by its
own formulas (straight legs, cubic Hermite), the discontinuities are found by brute force (sign
changes of "inside" on a fine grid, then bisection) and scipy's ``quad`` integrates between them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from riskopt.dynamics import PointMass, Trajectory
from riskopt.dynamics.exact_risk import RiskReport
from riskopt.dynamics.groundtrack import track_exposure
from riskopt.errors import ValidationError
from riskopt.exposure import path_exposure
from riskopt.exposure3d import check_radii, leg_times, legs_exposure
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

from .oracles import in_ring

PM = PointMass("rpg-quad")
INF = math.inf


# ----------------------------------------------------------------------------- the oracle

def zone(c, r, *, w=1.0, kind="linear", sigma=None, v=(0.0, 0.0), g=0.0, floor=-INF,
         ceiling=INF, active=None, ring=None):
    return dict(c=np.asarray(c, float), r=r, w=w, kind=kind, sigma=sigma, v=np.asarray(v, float),
                g=g, floor=floor, ceiling=ceiling, active=active, ring=ring)


def to_riskopt(z):
    kw = dict(floor=z["floor"], ceiling=z["ceiling"], active=z["active"])
    if z["kind"] == "polygon":
        return PolygonZone(z["ring"], z["w"], **kw)
    return CircleZone(z["c"], z["r"], z["w"], "uniform" if z["kind"] == "uniform" else z["kind"],
                      z["sigma"], velocity=z["v"], growth=z["g"], **kw)


def active(z, t):
    if z["active"] is None:
        return np.ones(np.shape(t), dtype=bool)
    return np.any([(t >= a) & (t < b) for a, b in z["active"]], axis=0)


def dist(z, pos, t):
    c = z["c"][None, :] + np.asarray(t)[:, None] * z["v"][None, :]
    return np.hypot(pos[:, 0] - c[:, 0], pos[:, 1] - c[:, 1])


def inside(z, pos, t):
    t = np.atleast_1d(np.asarray(t, float))
    ok = active(z, t) & (pos[:, 2] > z["floor"]) & (pos[:, 2] < z["ceiling"])
    if z["kind"] == "polygon":
        return ok & in_ring(z["ring"], pos[:, 0], pos[:, 1])
    return ok & (dist(z, pos, t) < z["r"] + z["g"] * t)


def density(z, pos, t):
    t = np.atleast_1d(np.asarray(t, float))
    ins = inside(z, pos, t)
    if z["kind"] in ("polygon", "uniform"):
        return z["w"] * ins
    d, r = dist(z, pos, t), z["r"] + z["g"] * t
    if z["kind"] == "linear":
        return z["w"] * np.where(ins, r - d, 0.0)
    sigma = r / 3.0 if z["sigma"] is None else z["sigma"]
    return z["w"] * np.where(ins, np.exp(-d**2 / (2 * sigma**2)), 0.0)


def polyline(points, times):
    """``curve(t) -> (pos (q, 3), vel (q, 3))`` of straight legs at constant velocity."""
    P, T = np.asarray(points, float), np.asarray(times, float)

    def curve(t):
        t = np.atleast_1d(np.asarray(t, float))
        i = np.clip(np.searchsorted(T, t, side="right") - 1, 0, len(T) - 2)
        vel = (P[i + 1] - P[i]) / (T[i + 1] - T[i])[:, None]
        return P[i] + (t - T[i])[:, None] * vel, vel
    return curve


def hermite(tn, P, V):
    """``curve(t)`` of the cubic Hermite curve through positions and velocities (3-D)."""
    tn, P, V = (np.asarray(a, float) for a in (tn, P, V))

    def curve(tq):
        tq = np.atleast_1d(np.asarray(tq, float))
        i = np.clip(np.searchsorted(tn, tq, side="right") - 1, 0, len(tn) - 2)
        h = (tn[i + 1] - tn[i])[:, None]
        s = (tq - tn[i])[:, None] / h
        p0, p1, v0, v1 = P[i], P[i + 1], V[i], V[i + 1]
        pos = ((2 * s**3 - 3 * s**2 + 1) * p0 + (s**3 - 2 * s**2 + s) * h * v0
               + (-2 * s**3 + 3 * s**2) * p1 + (s**3 - s**2) * h * v1)
        vel = ((6 * s**2 - 6 * s) * (p0 - p1) / h + (3 * s**2 - 4 * s + 1) * v0
               + (3 * s**2 - 2 * s) * v1)
        return pos, vel
    return curve


def oracle(curve, z, ta, tb, per="distance", nodes=(), grid=100_001):
    t = np.linspace(ta, tb, grid)
    pos, _ = curve(t)
    ins = inside(z, pos, t)
    bp = [ta, tb, *nodes]
    for k in np.flatnonzero(ins[1:] != ins[:-1]):
        lo, hi = t[k], t[k + 1]
        for _ in range(70):
            mid = 0.5 * (lo + hi)
            if inside(z, curve(mid)[0], mid)[0] == ins[k]:
                lo = mid
            else:
                hi = mid
        bp.append(0.5 * (lo + hi))
    if z["kind"] != "polygon":
        bp.append(t[int(np.argmin(dist(z, pos, t)))])      # the cone's tip

    def f(s):
        p, v = curve(s)
        rho = float(density(z, p, s)[0])
        return rho * (float(np.linalg.norm(v[0])) if per == "distance" else 1.0)

    bp = np.unique(bp)
    return sum(quad(f, a, b, epsabs=1e-12, epsrel=1e-12, limit=200)[0]
               for a, b in zip(bp[:-1], bp[1:]))


def straight_traj(a, b, ta, tb):
    a, b = np.asarray(a, float), np.asarray(b, float)
    v = (b - a) / (tb - ta)
    return Trajectory([ta, tb], [[*a, *v], [*b, *v]], np.zeros((1, 3)), PM)


def check(rep, refs, rel=1e-8):
    assert rep.per_zone.tolist() == pytest.approx(refs, rel=rel, abs=1e-11)
    assert rep.total == pytest.approx(sum(refs), rel=rel, abs=1e-11)
    if isinstance(rep, RiskReport):
        assert abs(rep.total - sum(refs)) <= rep.error_bound + 1e-9 * max(1.0, abs(sum(refs)))
        assert rep.error_bound <= 1e-6 * abs(rep.total) + 1e-9


# ----------------------------------------------------------------------------- bands

BAND_ZONES = [zone([50, 3], 10.0, ceiling=60.0),                       # crossed at its top
              zone([60, -2], 8.0, kind="uniform", floor=45.0),         # entered from below
              zone([40, 0], 12.0, kind="gaussian", floor=30.0, ceiling=52.0),
              zone([80, 0], 6.0, ceiling=20.0),                        # entirely below the leg
              zone(None, None, kind="polygon", floor=48.0,                  # its floor crossed inside
                   ring=[[20, -10], [35, -10], [35, 10], [20, 10]])]


@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_climbing_leg_through_floors_and_ceilings(per):
    a, b, ta, tb = [0.0, 1.0, 40.0], [100.0, -1.0, 70.0], 0.0, 20.0
    refs = [oracle(polyline([a, b], [ta, tb]), z, ta, tb, per) for z in BAND_ZONES]
    assert refs[0] > 0 and refs[1] > 0 and refs[2] > 0 and refs[3] == 0 and refs[4] > 0
    zs = ZoneSet([to_riskopt(z) for z in BAND_ZONES])
    check(legs_exposure([a, b], zs, times=[ta, tb], metric="profile", per=per), refs)
    check(straight_traj(a, b, ta, tb).exposure(zs, "profile", per), refs)
    check(track_exposure(np.array([ta, tb]), np.array([a, b]), zs, "profile", per), refs)


def test_a_leg_entirely_above_the_ceilings_counts_nothing():
    zs = ZoneSet([to_riskopt(z) for z in BAND_ZONES[:1] + BAND_ZONES[3:4]])
    assert legs_exposure([[0, 0, 61], [100, 0, 90]], zs).total == 0.0
    assert straight_traj([0, 0, 61], [100, 0, 90], 0, 10).exposure(zs).total == 0.0
    # the plan view (no heights) counts them
    assert legs_exposure([[0, 0], [100, 0]], zs).total > 0


def test_a_vertical_climb_inside_a_zone_counts_its_length_in_the_band():
    z = zone([0, 0], 5.0, floor=10.0, ceiling=30.0)
    zs = ZoneSet([to_riskopt(z)])
    a, b = [1.0, 0.0, 0.0], [1.0, 0.0, 50.0]
    for per in ("distance", "time"):
        ref = oracle(polyline([a, b], [0, 25]), z, 0, 25, per)
        assert ref == pytest.approx(4.0 * (20.0 if per == "distance" else 10.0))
        check(legs_exposure([a, b], zs, times=[0, 25], per=per), [ref])
        check(straight_traj(a, b, 0, 25).exposure(zs, per=per), [ref])


def test_path_exposure_at_an_altitude_counts_the_zones_whose_band_holds_it():
    zs = ZoneSet([CircleZone([5, 0], 1.0, ceiling=60.0), CircleZone([15, 0], 1.0, floor=50.0)])
    path = [[0, 0], [20, 0]]
    assert path_exposure(path, zs, altitude=40.0).per_zone.tolist() == [1.0, 0.0]
    assert path_exposure(path, zs, altitude=55.0).per_zone.tolist() == [1.0, 1.0]
    assert path_exposure(path, zs, altitude=80.0).per_zone.tolist() == [0.0, 1.0]
    assert path_exposure(path, zs).total == 2.0                       # plan view


# ----------------------------------------------------------------------------- time

@pytest.mark.parametrize("per", ["distance", "time"])
@pytest.mark.parametrize("kind", ["linear", "uniform", "gaussian"])
def test_a_moving_zone_crossing_a_straight_leg_closed_form(kind, per):
    z = zone([50, -30], 8.0, kind=kind, v=(0.5, 3.0))
    a, b, ta, tb = [0.0, 0.0, 30.0], [100.0, 0.0, 30.0], 0.0, 20.0
    ref = oracle(polyline([a, b], [ta, tb]), z, ta, tb, per)
    assert ref > 0.5
    zs = ZoneSet([to_riskopt(z)])
    rep = legs_exposure([a, b], zs, times=[ta, tb], metric="profile", per=per)
    check(rep, [ref], rel=1e-10)
    check(straight_traj(a, b, ta, tb).exposure(zs, "profile", per), [ref])
    # the same leg flown later misses the zone (it has moved on)
    late = legs_exposure([a, b], zs, times=[40, 60], metric="profile", per=per).total
    assert late == pytest.approx(oracle(polyline([a, b], [40, 60]), z, 40, 60, per), abs=1e-11)


def test_a_zone_moving_with_the_vehicle_is_a_constant_density():
    z = zone([0, 0], 5.0, v=(4.0, 0.0))
    a, b = [1.0, 0.0, 10.0], [41.0, 0.0, 10.0]                  # 4 m/s: 1 m behind the centre
    rep = legs_exposure([a, b], ZoneSet([to_riskopt(z)]), times=[0, 10], per="time")
    assert rep.total == pytest.approx(oracle(polyline([a, b], [0, 10]), z, 0, 10, "time"))
    assert rep.total == pytest.approx(4.0 * 10.0)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_growing_zone_adaptive_with_its_bound(per):
    zs_ = [zone([50, 4], 6.0, g=0.8), zone([70, -3], 12.0, kind="gaussian", g=-0.3,
                                           v=(-1.0, 0.5), ceiling=35.0),
           zone([30, 0], 3.0, kind="uniform", g=0.5, floor=25.0)]
    pts = [[0.0, 0.0, 20.0], [40.0, 2.0, 30.0], [100.0, 0.0, 40.0]]
    times = [0.0, 10.0, 22.0]
    refs = [oracle(polyline(pts, times), z, 0, 22, per, nodes=times) for z in zs_]
    assert min(refs) > 0
    zs = ZoneSet([to_riskopt(z) for z in zs_])
    rep = track_exposure(np.array(times), np.array(pts), zs, "profile", per)
    assert isinstance(rep, RiskReport)
    check(rep, refs)
    with pytest.raises(ValidationError, match=r"zones\[0\]\.growth"):
        legs_exposure(pts, zs, times=times)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_windows_cut_mid_leg(per):
    zs_ = [zone([50, 0], 10.0, active=[[4.0, 6.5]]),
           zone([20, 1], 6.0, kind="uniform", active=[[0.0, 1.5], [2.5, 100.0]]),
           zone(None, None, kind="polygon", w=2.0, active=[[7.0, 8.0]], ceiling=50.0,
                ring=[[60, -5], [90, -5], [75, 8]])]
    a, b, ta, tb = [0.0, 0.0, 30.0], [100.0, 0.0, 40.0], 0.0, 10.0
    refs = [oracle(polyline([a, b], [ta, tb]), z, ta, tb, per) for z in zs_]
    assert min(refs) > 0
    zs = ZoneSet([to_riskopt(z) for z in zs_])
    check(legs_exposure([a, b], zs, times=[ta, tb], metric="profile", per=per), refs)
    check(straight_traj(a, b, ta, tb).exposure(zs, "profile", per), refs)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_climbing_s_curve_against_bands_motion_growth_and_windows(per):
    n = 9
    tn = np.linspace(0.0, 15.0, n)
    x = 6.0 * tn
    P = np.column_stack([x, 8.0 * np.sin(x / 15.0), 20.0 + 2.0 * tn])
    V = np.column_stack([np.full(n, 6.0), 8.0 / 15.0 * 6.0 * np.cos(x / 15.0), np.full(n, 2.0)])
    tr = Trajectory(tn, np.hstack([P, V]), np.zeros((n - 1, 3)), PM)
    zs_ = [zone([30, 0], 9.0, ceiling=35.0, v=(1.0, -0.5)),
           zone([45, 0], 7.0, kind="uniform", g=0.2, active=[[0, 8.0]]),
           zone([75, -20], 10.0, kind="gaussian", floor=40.0, v=(0.0, 1.0)),
           zone(None, None, kind="polygon", floor=38.0, ceiling=44.0,
                ring=[[45, -20], [80, -20], [80, 0], [45, 0]])]
    curve = hermite(tn, P, V)
    refs = [oracle(curve, z, 0, 15, per, nodes=tn) for z in zs_]
    assert min(refs) > 0
    check(tr.exposure(ZoneSet([to_riskopt(z) for z in zs_]), "profile", per), refs)


def test_cumulative_exposure_against_a_moving_zone():
    z = zone([50, -30], 8.0, v=(0.0, 3.0), ceiling=40.0)
    a, b = [0.0, 0.0, 30.0], [100.0, 0.0, 45.0]
    tr = straight_traj(a, b, 0.0, 20.0)
    qs = [5.0, 10.0, 12.0, 20.0]
    cum, rep = tr.cumulative_exposure(ZoneSet([to_riskopt(z)]), qs)
    curve = polyline([a, b], [0, 20])
    ref = [oracle(curve, z, 0.0, q) for q in qs]
    assert cum.tolist() == pytest.approx(ref, rel=1e-8, abs=1e-11)
    assert cum[-1] == pytest.approx(tr.exposure(ZoneSet([to_riskopt(z)])).total, rel=1e-12)


def test_a_trajectory_starting_later_sees_the_zones_later():
    z = zone([50, -30], 8.0, v=(0.0, 3.0))
    zs = ZoneSet([to_riskopt(z)])
    early = straight_traj([0, 0, 30], [100, 0, 30], 0.0, 20.0).exposure(zs).total
    late = straight_traj([0, 0, 30], [100, 0, 30], 30.0, 50.0).exposure(zs).total
    assert early > 0 and late == pytest.approx(
        oracle(polyline([[0, 0, 30], [100, 0, 30]], [30, 50]), z, 30, 50), abs=1e-11)


# ----------------------------------------------------------------------------- hypothesis

@settings(max_examples=25)
@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(2, 15), st.floats(-3, 3),
       st.floats(-3, 3), st.floats(0, 60), st.floats(5, 60), st.floats(0, 80),
       st.sampled_from(["linear", "uniform", "gaussian"]), st.sampled_from(["distance", "time"]))
def test_random_legs_closed_form_and_quadrature_agree(cy, cz, r, vx, vy, floor, thick, z1, kind,
                                                      per):
    z = zone([50.0, cy], r, kind=kind, v=(vx, vy), floor=floor, ceiling=floor + thick)
    a, b = [0.0, 0.0, 30.0 + cz], [100.0, 0.0, z1]
    ref = oracle(polyline([a, b], [0, 20]), z, 0, 20, per, grid=20_001)
    zs = ZoneSet([to_riskopt(z)])
    closed = legs_exposure([a, b], zs, times=[0, 20], metric="profile", per=per)
    exact = straight_traj(a, b, 0, 20).exposure(zs, "profile", per)
    assert closed.total == pytest.approx(ref, rel=1e-7, abs=1e-9)
    assert exact.total == pytest.approx(closed.total, rel=1e-9, abs=1e-10)
    assert abs(exact.total - closed.total) <= exact.error_bound + 1e-10 * max(1, closed.total)


# ----------------------------------------------------------------------------- bad input

def test_a_path_never_uses_the_t0_snapshot_of_moving_zones():
    zs = ZoneSet([CircleZone([0, 0], 1.0), CircleZone([5, 0], 1.0, velocity=(1, 0))])
    with pytest.raises(ValidationError, match=r"zones\[1\] moves.*legs_exposure"):
        path_exposure([[0, 0], [10, 0]], zs)
    with pytest.raises(ValidationError, match=r"zones\[0\] moves.*active windows"):
        path_exposure([[0, 0], [10, 0]], [CircleZone([5, 0], 1.0, active=[[0, 4]])])
    with pytest.raises(ValidationError, match="times are needed"):
        legs_exposure([[0, 0, 1], [10, 0, 1]], zs)
    with pytest.raises(ValidationError, match="per='time'"):
        legs_exposure([[0, 0, 1], [10, 0, 1]], ZoneSet([CircleZone([5, 0], 1.0)]), per="time")
    # with a speed the legs are timed from t0
    rep = legs_exposure([[0, 0, 1], [10, 0, 1]], zs, speed=2.0)
    t = leg_times([[0, 0, 1], [10, 0, 1]], 2.0)
    assert rep.total == legs_exposure([[0, 0, 1], [10, 0, 1]], zs, times=t).total


def test_a_zone_shrinking_to_nothing_within_the_flight_names_its_growth():
    cell = CircleZone([50, 0], 10.0, growth=-1.0)                     # radius 0 at 10 s
    tr = straight_traj([0, 0, 10], [100, 0, 10], 0.0, 20.0)
    with pytest.raises(ValidationError, match=r"zones\[1\]\.growth.*10 s"):
        tr.exposure([CircleZone([0, 0], 1.0), cell])
    # ended in time by its window, or a flight over before: fine
    ended = CircleZone([50, 0], 10.0, growth=-1.0, active=[[0, 10]])
    ref = oracle(polyline([[0, 0, 10], [100, 0, 10]], [0, 20]),
                 zone([50, 0], 10.0, g=-1.0, active=[[0, 10]]), 0, 20)
    assert tr.exposure([ended]).total == pytest.approx(ref, rel=1e-8, abs=1e-12)
    check_radii([cell], 9.0)
    with pytest.raises(ValidationError, match=r"zones\[0\]\.growth"):
        check_radii([cell], 30.0, 12.0)


# ----------------------------------------------------------------------------- strategies

def test_a_geometric_strategy_reports_the_risk_of_its_timed_flight():
    from riskopt import Problem
    from riskopt.strategies import run_strategy

    cell = CircleZone([40.0, -40.0], 10.0, velocity=(0.0, 5.0), ceiling=80.0)
    prob = Problem(name="storm", start=[0, 0], goal=[80, 0], zones=[cell], altitude=30.0)
    res = run_strategy(prob, "straight", cruise_speed=6.0, verify=False)
    tr = res.trajectory
    assert tr.t[0] == 0.0 and np.allclose(tr.positions[:, 2], 30.0)
    assert math.isnan(res.path_risk)                 # a path has no time
    pos, vel = tr.x[:, 0:3], tr.x[:, 3:6]
    ref = oracle(hermite(tr.t, pos, vel), zone([40, -40], 10.0, v=(0, 5), ceiling=80.0),
                 tr.t[0], tr.t[-1], nodes=tr.t)
    assert ref > 1.0
    assert res.risk == pytest.approx(ref, rel=1e-8)
