"""Closed forms against quadrature; path exposure properties (additivity, invariance, scaling)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from riskopt import exposure as ex
from riskopt.errors import MetricError, RiskoptTypeError, UnknownNameError, ValidationError
from riskopt.geometry import Arc, Path, Straight
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

from .oracles import (
    arc_line_integral,
    circle_boundaries,
    density_line_integral,
    line_integral_oracle,
)

FNS = {
    "segment": ex.segment_area,
    "linear": ex.linear_integral,
    "chord": ex.chord_length,
    "quadratic": ex.quadratic_integral,
}


def _rel(v: float, o: float) -> float:
    return abs(v - o) / abs(o) if o != 0 else abs(v)


def _cases(seed: int, n: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        r = 10 ** rng.uniform(-2, 2)
        mode = rng.integers(5)
        if mode == 0:
            h = r * rng.uniform(0, 1)
        elif mode == 1:
            h = r * (1 - 10 ** rng.uniform(-12, -1))      # h -> r
        elif mode == 2:
            h = r * 10 ** rng.uniform(-12, -1)            # h -> 0
        elif mode == 3:
            h = 0.0
        else:
            h = r                                         # tangent
        a = math.sqrt(max((r - h) * (r + h), 0.0))
        s0, s1 = np.sort(rng.uniform(-1.3 * a - 1e-3, 1.3 * a + 1e-3, 2))
        kind = rng.integers(4)
        if kind == 0:
            s1 = s0 + abs(s0) * 10 ** rng.uniform(-9, -3)  # very short piece
        elif kind == 1:
            s1 = a * (1 - 10 ** rng.uniform(-12, -3))       # ends just inside the chord
            s0 = s1 - max(a, 1e-12) * 10 ** rng.uniform(-6, 0)
        elif kind == 2:
            s1 = s0                                         # empty piece
        yield r, h, s0, s1


@pytest.mark.parametrize("kind", sorted(FNS))
def test_closed_forms_match_quadrature(kind):
    fn = FNS[kind]
    worst = 0.0
    for r, h, s0, s1 in _cases(1234 + len(kind), 400):
        for lo, hi in ((s0, s1), (-np.inf, np.inf), (s0, np.inf), (-np.inf, s1)):
            val = float(fn(r, h, lo, hi))
            ora = line_integral_oracle(kind, r, h, lo, hi)
            worst = max(worst, _rel(val, ora) if ora > 1e-300 else abs(val) / r ** 2)
    assert worst <= 1e-10


@settings(max_examples=300, deadline=None)
@given(r=st.floats(1e-3, 1e3), t=st.floats(0, 1), u0=st.floats(-1.5, 1.5),
       u1=st.floats(-1.5, 1.5), kind=st.sampled_from(sorted(FNS)))
@example(r=119.5, t=0.0234375, u0=1.0, u1=-2.2250738585072014e-308, kind="linear")  # oracle
def test_closed_forms_hypothesis(r, t, u0, u1, kind):
    h = r * t
    a = math.sqrt(max((r - h) * (r + h), 0.0))
    s0, s1 = sorted((u0 * a, u1 * a))
    val = float(FNS[kind](r, h, s0, s1))
    ora = line_integral_oracle(kind, r, h, s0, s1)
    assert val >= 0
    assert abs(val - ora) <= 1e-10 * abs(ora) + 1e-14 * r * r


def test_known_values_and_lemma1_vs_line_integral():
    # at h = 0 Lemma 1's area is pi r^2/2 while the line integral of r - d is r^2
    assert ex.segment_area(3.0, 0.0) == pytest.approx(math.pi * 9 / 2, rel=1e-15)
    assert ex.linear_integral(3.0, 0.0) == pytest.approx(9.0, rel=1e-15)
    assert ex.chord_length(3.0, 0.0) == 6.0
    assert ex.quadratic_integral(3.0, 0.0) == pytest.approx(4 * 27 / 9, rel=1e-15)
    # eq. (1) written as in the paper
    r, h = 2.0, 0.7
    a = math.sqrt(r * r - h * h)
    assert ex.segment_area(r, h) == pytest.approx(math.acos(h / r) * r * r - h * a, rel=1e-14)
    assert ex.linear_integral(r, h) == pytest.approx(a * r - h * h * math.log((r + a) / h),
                                                     rel=1e-14)
    # partial over the whole chord equals the full crossing
    for fn in FNS.values():
        assert fn(r, h, -a, a) == pytest.approx(fn(r, h), rel=1e-13)


def test_ufunc_like_shapes():
    out = ex.linear_integral(np.ones((3, 1)), np.linspace(0, 1, 4)[None, :])
    assert out.shape == (3, 4)
    assert isinstance(ex.chord_length(1.0, 0.5), float)
    with pytest.raises(ValidationError, match="r must be > 0"):
        ex.segment_area(-1.0, 0.0)


# ----------------------------------------------------------------------------- paths

def _random_zones(rng, k, *, profile="linear"):
    return ZoneSet.from_circles(rng.uniform(0, 10, (k, 2)), rng.uniform(0.3, 2.0, k),
                                rng.uniform(0.5, 2.0, k), profile)


@pytest.mark.parametrize("metric", ["linear", "chord", "quadratic", "profile"])
def test_polyline_matches_brute_force(metric):
    rng = np.random.default_rng(7)
    profiles = rng.choice(["linear", "uniform", "quadratic"], 12).tolist()
    zs = ZoneSet.from_circles(rng.uniform(0, 10, (12, 2)), rng.uniform(0.3, 2.0, 12),
                              rng.uniform(0.5, 2.0, 12), profiles)
    pts = rng.uniform(0, 10, (8, 2))
    rep = ex.path_exposure(pts, zs, metric=metric)
    forced = {"linear": "linear", "chord": "uniform", "quadratic": "quadratic"}.get(metric)
    dens_zs = zs if forced is None else ZoneSet.from_circles(zs.centers, zs.radii, zs.weights,
                                                             forced)
    ora = density_line_integral(dens_zs.density, pts)
    assert rep.total == pytest.approx(ora, rel=1e-8, abs=1e-10)
    assert rep.per_zone.shape == (12,)
    assert rep.per_piece.shape == (7,)
    assert math.fsum(rep.per_piece) == pytest.approx(rep.total, rel=1e-12)


@pytest.mark.parametrize("metric", ["linear", "chord", "quadratic"])
def test_arc_matches_quadrature(metric):
    rng = np.random.default_rng(11)
    prof = {"linear": "linear", "chord": "uniform", "quadratic": "quadratic"}[metric]
    for _ in range(25):
        zs = ZoneSet.from_circles(rng.uniform(-3, 3, (4, 2)), rng.uniform(0.5, 3.0, 4),
                                  profile=prof)
        arc = Arc(rng.uniform(-1, 1, 2), rng.uniform(0.5, 4), rng.uniform(-4, 4),
                  rng.uniform(-2 * math.pi, 2 * math.pi))
        rep = ex.path_exposure(arc, zs, metric=metric)
        ora = arc_line_integral(zs.density, arc.center, arc.radius, arc.start_angle, arc.sweep,
                                boundaries=circle_boundaries(zs.centers, zs.radii))
        assert rep.total == pytest.approx(ora, rel=1e-10, abs=1e-12)


def test_arc_through_zone_centre_exact():
    # arc of radius 1 about the origin passing through the zone centre (1, 0): a kink at d = 0
    zs = ZoneSet([CircleZone([1.0, 0.0], 0.5)])
    arc = Arc([0, 0], 1.0, -1.0, 2.0)
    # d(psi) = 2 sin(|psi|/2); exact: 2 ∫_0^{psi*} (0.5 - 2 sin(p/2)) dp, psi* = 2 asin(1/4)
    ps = 2 * math.asin(0.25)
    exact = 2 * (0.5 * ps - 4 * (1 - math.cos(ps / 2)))
    assert ex.path_exposure(arc, zs).total == pytest.approx(exact, rel=1e-12)


def test_segment_metric_rejects_arcs_and_polygons():
    zs = ZoneSet([CircleZone([0, 0], 1.0)])
    with pytest.raises(MetricError, match="straight pieces only"):
        ex.path_exposure(Arc([0, 0], 1.0, 0, 1.0), zs, metric="segment")
    pz = ZoneSet([PolygonZone([[0, -1], [1, -1], [1, 1], [0, 1]])])
    with pytest.raises(MetricError, match="circle zones only"):
        ex.path_exposure([[-1, 0], [2, 0]], pz, metric="segment")
    # refused before any work, not only when a zone is near the piece: never a silent 0.0
    far = Arc([100, 100], 1.0, 0, 1.0)
    for zones in (zs, ZoneSet([]), []):
        with pytest.raises(MetricError, match="straight pieces only"):
            ex.path_exposure(far, zones, metric="segment")
        with pytest.raises(MetricError, match="straight pieces only"):
            ex.path_exposure(Path([Straight([99, 100], [101, 100]), far]), zones,
                             metric="segment")
    with pytest.raises(MetricError, match="circle zones only"):
        ex.path_exposure([[50, 50], [60, 50]], pz, metric="segment")


@pytest.mark.parametrize("fn", [ex.segment_area, ex.linear_integral, ex.chord_length,
                                ex.quadratic_integral])
def test_closed_forms_reject_non_finite_input(fn):
    for args, field in [((np.nan, 0.5), "r"), ((np.inf, 0.5), "r"), ((1.0, np.nan), "h"),
                        ((1.0, -np.inf), "h"), (([1.0, 2.0], [0.1, np.nan]), "h"),
                        ((1.0, 0.2, np.nan, 0.5), "s0"), ((1.0, 0.2, -0.5, np.nan), "s1")]:
        with pytest.raises(ValidationError, match=rf"^{field} must be"):
            fn(*args)
    # infinite ends mean an unbounded line, the same as None
    assert fn(1.0, 0.2, -np.inf, np.inf) == pytest.approx(fn(1.0, 0.2), rel=1e-15)


def test_polygon_zone_exact_length():
    pz = ZoneSet([PolygonZone([[0, -1], [2, -1], [2, 1], [0, 1]], weight=0.5)])
    assert ex.path_exposure([[-1, 0], [3, 0]], pz).total == pytest.approx(1.0, rel=1e-14)
    # running along an edge: the boundary carries no risk
    assert ex.path_exposure([[-1, 1], [3, 1]], pz).total == pytest.approx(0.0, abs=1e-14)
    # an arc of radius 1 about (1, 0): the half inside x in [0, 2], |y| < 1 is all of it
    # except the two points on y = ±1; the whole circle lies in the square's closure
    arc = Arc([1, 0], 0.9, 0.0, 2 * math.pi)
    assert ex.path_exposure(arc, pz).total == pytest.approx(0.5 * 2 * math.pi * 0.9, rel=1e-12)


coords = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(x0=coords, y0=coords, x1=coords, y1=coords, t=st.floats(0.01, 0.99),
       metric=st.sampled_from(["linear", "chord", "quadratic", "segment"]))
def test_splitting_a_straight_changes_nothing(x0, y0, x1, y1, t, metric):
    assume(math.hypot(x1 - x0, y1 - y0) > 1e-3)
    zs = ZoneSet.from_circles([[0, 0], [1, 1], [-2, 1]], [2.0, 1.0, 1.5], [1.0, 2.0, 0.5])
    mid = [x0 + t * (x1 - x0), y0 + t * (y1 - y0)]
    whole = ex.path_exposure([[x0, y0], [x1, y1]], zs, metric=metric).total
    split = ex.path_exposure([[x0, y0], mid, [x1, y1]], zs, metric=metric).total
    assert split == pytest.approx(whole, rel=1e-9, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(start=st.floats(-3, 3), sweep=st.floats(-6.2, 6.2), t=st.floats(0.05, 0.95))
def test_splitting_an_arc_changes_nothing(start, sweep, t):
    assume(abs(sweep) > 1e-3)
    zs = ZoneSet.from_circles([[1, 0], [0, 2]], [1.2, 1.5])
    arc = Arc([0, 0], 1.5, start, sweep)
    a1 = Arc([0, 0], 1.5, start, t * sweep)
    a2 = Arc([0, 0], 1.5, start + t * sweep, (1 - t) * sweep)
    whole = ex.path_exposure(arc, zs).total
    split = ex.path_exposure(Path([a1, a2]), zs).total
    assert split == pytest.approx(whole, rel=1e-10, abs=1e-13)


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(-math.pi, math.pi), dx=st.floats(-50, 50), dy=st.floats(-50, 50),
       lam=st.floats(0.1, 10), w=st.floats(0.1, 10))
def test_rigid_motion_invariance_and_scaling(theta, dx, dy, lam, w):
    rng = np.random.default_rng(3)
    centers = rng.uniform(0, 5, (5, 2))
    radii = rng.uniform(0.5, 1.5, 5)
    pts = rng.uniform(0, 5, (6, 2))
    arc = Arc([2.0, 2.0], 1.3, 0.3, 2.5)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    shift = np.array([dx, dy])

    def move(p):
        return p @ rot.T + shift

    base = ZoneSet.from_circles(centers, radii)
    moved = ZoneSet.from_circles(move(centers), radii)
    for metric in ("linear", "chord", "segment"):
        e0 = ex.path_exposure(pts, base, metric=metric).total
        e1 = ex.path_exposure(move(pts), moved, metric=metric).total
        assert e1 == pytest.approx(e0, rel=1e-9, abs=1e-12)
    marc = Arc(move(arc.center), arc.radius, arc.start_angle + theta, arc.sweep)
    assert ex.path_exposure(marc, moved).total == pytest.approx(
        ex.path_exposure(arc, base).total, rel=1e-9, abs=1e-12)
    # scaling lengths by lam: linear/segment scale lam², chord lam; weights multiply
    scaled = ZoneSet.from_circles(lam * centers, lam * radii, w)
    for metric, power in (("linear", 2), ("segment", 2), ("quadratic", 2), ("chord", 1)):
        e0 = ex.path_exposure(pts, base, metric=metric).total
        e1 = ex.path_exposure(lam * pts, scaled, metric=metric).total
        assert e1 == pytest.approx(w * lam ** power * e0, rel=1e-9, abs=1e-12)


def test_per_time_divides_by_speed():
    zs = ZoneSet.from_circles([[5, 0]], [1.0])
    rep = ex.path_exposure([[0, 0], [5, 0], [10, 0]], zs, per="time", speed=[1.0, 4.0])
    assert rep.total == pytest.approx(0.5 + 0.5 / 4, rel=1e-14)
    with pytest.raises(ValidationError, match="speed is required"):
        ex.path_exposure([[0, 0], [10, 0]], zs, per="time")


def test_empty_zones_and_bad_input():
    assert ex.path_exposure(Straight([0, 0], [1, 1]), ZoneSet([])).total == 0.0
    assert ex.path_exposure(Straight([0, 0], [1, 1]), []).per_zone.shape == (0,)
    with pytest.raises(UnknownNameError, match="metric must be one of .*did you mean 'linear'"):
        ex.path_exposure([[0, 0], [1, 1]], [], metric="lineer")
    with pytest.raises(ValidationError, match="finite"):
        ex.path_exposure([[0, 0], [np.nan, 1]], [])
    with pytest.raises(RiskoptTypeError):
        ex.path_exposure("a path", [])


def test_mixed_path_equals_sum_of_pieces():
    rng = np.random.default_rng(5)
    zs = _random_zones(rng, 20)
    p = Path([Straight([0, 0], [3, 0]), Arc([3, 2], 2.0, -math.pi / 2, math.pi),
              Straight([3, 4], [0, 4])])
    total = ex.path_exposure(p, zs).total
    parts = sum(ex.path_exposure(pc, zs).total for pc in p)
    assert total == pytest.approx(parts, rel=1e-13)
    dens = zs.density
    ora = (density_line_integral(dens, np.array([[0, 0], [3, 0]]))
           + arc_line_integral(dens, [3, 2], 2.0, -math.pi / 2, math.pi,
                               boundaries=circle_boundaries(zs.centers, zs.radii))
           + density_line_integral(dens, np.array([[3, 4], [0, 4]])))
    assert total == pytest.approx(ora, rel=1e-8)


def test_benchmark_script_quick_run_agrees_with_the_naive_loop():
    """examples/benchmarks/bench_exposure.py (small sizes): ours equals the naive double loop."""
    import importlib.util
    from pathlib import Path as FsPath

    here = FsPath(__file__).resolve().parents[1] / "examples" / "benchmarks"
    spec = importlib.util.spec_from_file_location("bench_exposure", here / "bench_exposure.py")
    mod = importlib.util.module_from_spec(spec)
    import sys

    sys.path.insert(0, str(here))
    try:
        spec.loader.exec_module(mod)
        rows = mod.run(quick=True)
    finally:
        sys.path.remove(str(here))
    assert len(rows) == 2
    assert all(r["agree"] is True and r["total"] > 0 for r in rows)
    assert rows[0]["total"] == rows[1]["total"]


def test_gaussian_zones_polyline_and_arc_match_quadrature():
    rng = np.random.default_rng(23)
    profiles = rng.choice(["linear", "gaussian", "uniform"], 10).tolist()
    zs = ZoneSet.from_circles(rng.uniform(0, 10, (10, 2)), rng.uniform(0.5, 3.0, 10),
                              rng.uniform(0.5, 2.0, 10), profiles,
                              sigmas=rng.choice([np.nan, 0.4, 1.5], 10))
    pts = rng.uniform(0, 10, (8, 2))
    rep = ex.path_exposure(pts, zs, metric="profile")
    assert rep.total == pytest.approx(density_line_integral(zs.density, pts), rel=1e-8,
                                      abs=1e-10)
    for _ in range(10):
        arc = Arc(rng.uniform(3, 7, 2), rng.uniform(0.5, 4), rng.uniform(-4, 4),
                  rng.uniform(-2 * math.pi, 2 * math.pi))
        rep = ex.path_exposure(arc, zs, metric="profile")
        ora = arc_line_integral(zs.density, arc.center, arc.radius, arc.start_angle, arc.sweep,
                                boundaries=circle_boundaries(zs.centers, zs.radii))
        assert rep.total == pytest.approx(ora, rel=1e-9, abs=1e-11)
    # a fixed metric overrides the zone's profile; the linear closed form is the profile's
    assert ex.path_exposure(pts, zs, metric="linear").total == pytest.approx(
        ex.path_exposure(pts, ZoneSet.from_circles(zs.centers, zs.radii, zs.weights)).total,
        rel=1e-14)
