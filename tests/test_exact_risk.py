"""The exact risk of a trajectory against an independent quadrature.

The oracle here shares no code with riskopt's exposure: its own cubic Hermite formulas (position
and derivative), its own densities (linear, uniform, gaussian, a polygon by ray casting), the
zone crossings found by brute force (sign changes of "inside" on a fine grid, then bisection),
and scipy's ``quad`` between those breakpoints (and the nodes, and the closest approaches).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from riskopt.dynamics import PointMass, Trajectory
from riskopt.dynamics.exact_risk import RiskReport, pieces_exposure, piecewise_exposure
from riskopt.dynamics.polypieces import hermite_pieces, real_roots01
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

from .oracles import in_ring

PM = PointMass("rpg-quad")


# ----------------------------------------------------------------------------- the oracle

def traj(t, p, v):
    t = np.asarray(t, float)
    p = np.column_stack([np.asarray(p, float), np.full(len(t), 10.0)])
    v = np.column_stack([np.asarray(v, float), np.zeros(len(t))])
    return Trajectory(t, np.hstack([p, v]), np.zeros((len(t) - 1, 3)), PM)


def hermite(tr, tq):
    """Ground position (q, 2) and 3-D derivative (q, 3) of the cubic Hermite curve (written
    afresh): per distance is the 3-D arc length."""
    tn, P, V = tr.t, tr.x[:, 0:3], tr.x[:, 3:6]
    tq = np.atleast_1d(np.asarray(tq, float))
    i = np.clip(np.searchsorted(tn, tq, side="right") - 1, 0, len(tn) - 2)
    h = (tn[i + 1] - tn[i])[:, None]
    s = ((tq - tn[i])[:, None]) / h
    p0, p1, v0, v1 = P[i], P[i + 1], V[i], V[i + 1]
    pos = ((2 * s**3 - 3 * s**2 + 1) * p0 + (s**3 - 2 * s**2 + s) * h * v0
           + (-2 * s**3 + 3 * s**2) * p1 + (s**3 - s**2) * h * v1)
    vel = ((6 * s**2 - 6 * s) * (p0 - p1) / h + (3 * s**2 - 4 * s + 1) * v0
           + (3 * s**2 - 2 * s) * v1)
    return pos[:, 0:2], vel


def in_polygon(ring, pts):
    """Even-odd ray casting of the points (n, 2) (:func:`tests.oracles.in_ring`)."""
    return in_ring(ring, pts[:, 0], pts[:, 1])


class Oracle:
    """A zone as the test sees it: ``inside(pts)`` and ``density(pts)``."""

    def __init__(self, kind, w, centre=None, r=None, sigma=None, ring=None):
        self.kind, self.w, self.c, self.r, self.sigma = kind, w, centre, r, sigma
        self.ring = None if ring is None else np.asarray(ring, float)

    def dist(self, pts):
        return np.hypot(pts[:, 0] - self.c[0], pts[:, 1] - self.c[1])

    def inside(self, pts):
        if self.kind == "polygon":
            return in_polygon(self.ring, pts)
        return self.dist(pts) < self.r

    def density(self, pts):
        if self.kind == "polygon":
            return self.w * in_polygon(self.ring, pts)
        d = self.dist(pts)
        if self.kind == "linear":
            return self.w * np.maximum(self.r - d, 0.0)
        if self.kind == "uniform":
            return self.w * (d < self.r)
        return self.w * np.exp(-d**2 / (2 * self.sigma**2)) * (d < self.r)


def breakpoints(tr, zone, grid=200_001, curve=None):
    curve = curve or (lambda s: hermite(tr, s))
    t = np.linspace(tr.t[0], tr.t[-1], grid)
    pos, _ = curve(t)
    ins = zone.inside(pos)
    pts = list(tr.t)
    for k in np.flatnonzero(ins[1:] != ins[:-1]):
        lo, hi = t[k], t[k + 1]
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            if zone.inside(curve(mid)[0])[0] == ins[k]:
                lo = mid
            else:
                hi = mid
        pts.append(0.5 * (lo + hi))
    if zone.kind != "polygon":                  # the closest approach (a cone's tip)
        pts.append(t[int(np.argmin(zone.dist(pos)))])
    return np.unique(pts)


def oracle(tr, zone, per="distance", curve=None):
    """``tr`` needs ``t`` (the nodes); ``curve(t) -> (pos, vel)`` defaults to its Hermite."""
    curve = curve or (lambda s: hermite(tr, s))

    def f(s):
        pos, vel = curve(s)
        rho = float(zone.density(pos)[0])
        return rho * (math.hypot(*vel[0]) if per == "distance" else 1.0)

    bp = breakpoints(tr, zone, curve=curve)
    total = 0.0
    for a, b in zip(bp[:-1], bp[1:]):
        val, _ = quad(f, a, b, epsabs=1e-15, epsrel=1e-13, limit=200)
        total += val
    return total


def check(tr, zones, oracles, per="distance", rel=1e-9, metric="profile"):
    rep = tr.exposure(ZoneSet(zones), metric, per)
    assert isinstance(rep, RiskReport)
    ref = [oracle(tr, o, per) for o in oracles]
    assert rep.per_zone.tolist() == pytest.approx(ref, rel=rel, abs=1e-12)
    assert rep.total == pytest.approx(sum(ref), rel=rel, abs=1e-12)
    # the bound is honest and far below the printed digits
    assert abs(rep.total - sum(ref)) <= rep.error_bound + 1e-9 * max(1.0, abs(sum(ref)))
    assert rep.error_bound <= 1e-6 * abs(rep.total) + 1e-9
    return rep, ref


def s_curve(n=9, length=60.0, amp=6.0, periods=1.5, speed=4.0):
    """A wavy flight along x: y = amp sin(2 pi periods x / length), nodes at equal times."""
    t = np.linspace(0.0, length / speed, n)
    x = speed * t
    k = 2 * math.pi * periods / length
    p = np.column_stack([x, amp * np.sin(k * x)])
    v = np.column_stack([np.full(n, speed), amp * k * speed * np.cos(k * x)])
    return traj(t, p, v)


def closest(tr, c):
    t = np.linspace(tr.t[0], tr.t[-1], 400_001)
    d = np.hypot(*(hermite(tr, t)[0] - c).T)
    i = int(np.argmin(d))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, len(t) - 1)]
    for _ in range(100):                         # golden-free ternary search
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        d1, d2 = (np.hypot(*(hermite(tr, m)[0][0] - c)) for m in (m1, m2))
        lo, hi = (lo, m2) if d1 < d2 else (m1, hi)
    return float(np.hypot(*(hermite(tr, 0.5 * (lo + hi))[0][0] - c)))


# ----------------------------------------------------------------------------- grazing cases

@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_curve_that_just_enters_a_linear_zone(per):
    tr = s_curve()
    c = np.array([20.0, 12.0])
    r = closest(tr, c) + 1e-3                    # 1 mm deep
    rep, ref = check(tr, [CircleZone(c, r, weight=3.0)],
                     [Oracle("linear", 3.0, c, r)], per)
    assert 0 < rep.total < 1e-3


@pytest.mark.parametrize("profile", ["linear", "uniform"])
def test_a_tangent_curve_has_no_risk_to_speak_of(profile):
    """At a tangency a step density's risk is ill-conditioned: a depth ``e`` gives a chord
    ``2 sqrt(2 r e)``, so rounding (``e ~ 1e-14 m``) moves it by ``~1e-6 m``; the bound says so,
    and stays tiny for the continuous (linear) density."""
    tr = s_curve()
    c = np.array([20.0, 12.0])
    r = closest(tr, c)                           # touching (to rounding)
    rep = tr.exposure(ZoneSet([CircleZone(c, r, profile=profile)]), "profile")
    assert abs(rep.total) <= rep.error_bound + 1e-12
    assert rep.error_bound <= (1e-5 if profile == "uniform" else 1e-12)
    deeper = CircleZone(c, r + 1e-6, profile=profile)   # 1 um deep: a chord of ~8 mm
    ora = Oracle(profile, 1.0, c, r + 1e-6)
    check(tr, [deeper], [ora], rel=1e-4 if profile == "uniform" else 1e-6)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_curve_that_enters_and_leaves_a_uniform_zone_several_times(per):
    tr = s_curve(n=13, periods=3.0)
    c, r = np.array([30.0, -97.0]), 100.0        # its boundary near y = 3 is almost flat
    zones = [CircleZone(c, r, weight=0.7, profile="uniform")]
    ora = Oracle("uniform", 0.7, c, r)
    assert len(breakpoints(tr, ora)) - len(tr.t) >= 6   # at least 5 crossings (+ approach)
    check(tr, zones, [ora], per)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_gaussian_plume_and_a_linear_zone(per):
    tr = s_curve(periods=1.0, amp=8.0)
    zones = [CircleZone([25.0, 7.0], 9.0, weight=2.0, profile="gaussian", sigma=2.5),
             CircleZone([42.0, -6.0], 5.0, weight=0.5)]
    ora = [Oracle("gaussian", 2.0, np.array([25.0, 7.0]), 9.0, sigma=2.5),
           Oracle("linear", 0.5, np.array([42.0, -6.0]), 5.0)]
    rep, _ = check(tr, zones, ora, per)
    assert np.all(rep.per_zone > 0)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_a_non_convex_polygon_zone(per):
    tr = s_curve(periods=2.0)
    ring = [[10.0, -10.0], [50.0, -10.0], [50.0, 10.0], [35.0, 10.0], [35.0, 1.0],
            [20.0, 1.0], [20.0, 10.0], [10.0, 10.0]]
    check(tr, [PolygonZone(ring, weight=1.5)], [Oracle("polygon", 1.5, ring=ring)], per)


def test_hovering_and_reversing():
    """A stop inside a zone (ground speed 0 inside a piece) and a hover."""
    t = [0.0, 4.0, 8.0, 12.0]
    p = [[0.0, 0.0], [10.0, 0.0], [10.0, 0.0], [2.0, 1.0]]
    v = [[3.0, 0.0], [0.0, 0.0], [0.0, 0.0], [-2.0, 0.0]]
    tr = traj(t, p, v)
    zones = [CircleZone([8.0, 0.5], 4.0, weight=1.0), CircleZone([9.0, 0.0], 3.0,
                                                                   profile="uniform")]
    ora = [Oracle("linear", 1.0, np.array([8.0, 0.5]), 4.0),
           Oracle("uniform", 1.0, np.array([9.0, 0.0]), 3.0)]
    for per in ("distance", "time"):
        check(tr, zones, ora, per)


def test_metrics_apply_one_density_to_every_circle():
    tr = s_curve()
    zones = [CircleZone([20.0, 5.0], 6.0, profile="gaussian")]
    c = np.array([20.0, 5.0])
    check(tr, zones, [Oracle("uniform", 1.0, c, 6.0)], metric="chord")
    check(tr, zones, [Oracle("linear", 1.0, c, 6.0)], metric="linear")


def test_cumulative_risk_ends_at_the_total():
    tr = s_curve()
    zs = ZoneSet([CircleZone([20.0, 5.0], 6.0), CircleZone([40.0, -5.0], 4.0,
                                                           profile="uniform")])
    times = np.linspace(tr.t[0], tr.t[-1], 37)
    cum, rep = tr.cumulative_exposure(zs, times, "profile")
    total = tr.exposure(zs, "profile").total
    assert cum[0] == 0.0 and cum[-1] == pytest.approx(total, rel=1e-12)
    assert np.all(np.diff(cum) >= -1e-12)
    half = tr.cumulative_exposure(zs, [times[18]], "profile")[0][0]
    assert half == pytest.approx(cum[18], rel=1e-12, abs=1e-15)


def test_max_deviation_no_longer_sets_the_accuracy():
    tr = s_curve()
    zs = ZoneSet([CircleZone([20.0, 5.0], 6.0)])
    exact = tr.exposure(zs).total
    assert tr.exposure(zs, max_deviation=0.5).total == exact
    assert tr.exposure(zs, max_deviation=1e-4).total == exact


# ----------------------------------------------------------------------------- the finding

def test_fig8_reported_risk_is_the_risk_of_the_returned_curve():
    """Issue 14, finding 2: the risk was the closed form of a 1 cm polyline (1.6520 against
    1.5857 for the quadrotor at risk weight 0.003, +4.2 %)."""
    import riskopt

    prob = riskopt.load_problem("problems/paper-fig8-detour.yaml")
    res = riskopt.plan(prob, weights={"risk": 0.003}, model="quadrotor")
    assert res.status.has_solution, res.message
    zone = prob.zones[0]
    ref = oracle(res.trajectory, Oracle(zone.profile.value, zone.weight, zone.center,
                                        zone.radius))
    assert ref > 0.1
    assert res.risk == pytest.approx(ref, rel=1e-6)
    assert res.trajectory.exposure(prob.zones, "profile").error_bound <= 1e-9 * ref


# ----------------------------------------------------------------------------- random pieces

@settings(max_examples=40)
@given(st.lists(st.floats(-20.0, 20.0), min_size=8, max_size=8),
       st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(0.5, 15.0),
       st.sampled_from(["linear", "uniform", "gaussian"]), st.sampled_from(["distance", "time"]))
def test_random_cubic_pieces_and_circles(vals, cx, cy, r, profile, per):
    p = np.array(vals[:4]).reshape(2, 2)
    v = np.array(vals[4:]).reshape(2, 2)
    tr = traj([0.0, 3.0], p, v)
    sigma = r / 3.0 if profile == "gaussian" else None
    zone = CircleZone([cx, cy], r, weight=1.3, profile=profile, sigma=sigma)
    ora = Oracle(profile, 1.3, np.array([cx, cy]), r, sigma=sigma)
    check(tr, [zone], [ora], per, rel=1e-8)


@pytest.mark.parametrize("per", ["distance", "time"])
def test_polynomial_pieces_of_degree_seven(per):
    """The smoothing's layout: ascending powers of local time, two pieces of degree 7."""
    rng = np.random.default_rng(7)
    dur = np.array([3.0, 2.0])
    coef = rng.normal(0.0, 1.0, (2, 8, 2)) / np.array([1, 1, 1, 2, 4, 8, 16, 32])[None, :, None]
    coef[:, 0] = [[0.0, 0.0], [0.0, 0.0]]
    coef[1, 0] = np.polynomial.polynomial.polyval(3.0, coef[0])   # continuous at the knot
    nodes = np.array([0.0, 3.0, 5.0])

    def curve(s):
        s = np.atleast_1d(np.asarray(s, float))
        j = (s >= 3.0).astype(int)
        loc = s - nodes[j]
        d = coef[:, 1:] * np.arange(1, 8)[None, :, None]
        pos, vel = np.zeros((len(s), 2)), np.zeros((len(s), 2))
        for jj in (0, 1):
            m = j == jj
            pos[m] = np.polynomial.polynomial.polyval(loc[m], coef[jj]).T
            vel[m] = np.polynomial.polynomial.polyval(loc[m], d[jj]).T
        return pos, vel

    class Nodes:
        t = nodes

    pos, _ = curve(np.linspace(0, 5, 201))
    c = pos[60] + [0.3, -0.2]
    zones = ZoneSet([CircleZone(c, 1.5, weight=2.0), CircleZone(pos[150], 1.0,
                                                                profile="uniform")])
    ora = [Oracle("linear", 2.0, c, 1.5), Oracle("uniform", 1.0, pos[150], 1.0)]
    rep = piecewise_exposure(dur, coef, zones, "profile", per)
    ref = [oracle(Nodes, o, per, curve=curve) for o in ora]
    assert rep.per_zone.tolist() == pytest.approx(ref, rel=1e-9, abs=1e-12)
    assert min(ref) > 0.1 and rep.error_bound <= 1e-6 * rep.total


def test_double_roots_are_found():
    row, u, _ = real_roots01(np.array([[0.25, -1.0, 1.0], [0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]))
    assert row.tolist() in ([0, 0], [0]) and np.allclose(u, 0.5, atol=1e-7)


# ----------------------------------------------------------------------------- scale

def test_ten_thousand_zones_stay_fast():
    rng = np.random.default_rng(3)
    zs = ZoneSet.from_circles(rng.uniform(-500, 500, (10_000, 2)), rng.uniform(1, 5, 10_000))
    t = np.linspace(0.0, 100.0, 101)
    ang = np.linspace(0, 4 * np.pi, 101)
    p = np.column_stack([400 * np.cos(ang) * t / 100, 400 * np.sin(ang) * t / 100])
    v = np.gradient(p, t, axis=0)
    tr = traj(t, p, v)
    tr.exposure(zs)
    rep = tr.exposure(zs)           # speed is bench material; here: same answer, tight bound
    coef, h = hermite_pieces(tr.t, tr.x[:, 0:2], tr.x[:, 3:5])
    assert pieces_exposure(coef, h, zs).total == rep.total
    assert rep.total > 0 and rep.error_bound <= 1e-9 * rep.total
