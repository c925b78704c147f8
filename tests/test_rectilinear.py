"""Rectilinear strategies (Algorithm 1, Theorem 4, Corollary 3) against independent oracles.

Oracles: ``path_exposure`` of candidate lines (batched as the odd pieces of a zig-zag polyline),
a dense grid of lines plus local refinement (scipy) as the brute force, and finite differences
for the derivative enclosures behind the certificates.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path as FsPath

import numpy as np
import pytest
from scipy.optimize import minimize, minimize_scalar

from riskopt.errors import MetricError, RiskoptTypeError, UnknownNameError, ValidationError
from riskopt.exposure import linear_integral, path_exposure
from riskopt.geometry import Rectangle
from riskopt.planners import (
    RectilinearResult,
    RectilinearStatus,
    best_crossing,
    best_offset,
    best_ray,
)
from riskopt.planners import rectilinear as rl
from riskopt.scenarios import strip_family
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

METRICS = ["segment", "linear", "chord", "quadratic"]


# ----------------------------------------------------------------------------- oracles


def batch_exposure(a, b, zones, metric):
    """Exposure of each segment a[i] -> b[i] (shape (n, 2)) by path_exposure."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    pts = np.empty((2 * len(a), 2))
    pts[0::2], pts[1::2] = a, b
    return path_exposure(pts, zones, metric=metric).per_piece[0::2]


def offset_fn(zones, box, metric):
    def f(c):
        c = np.atleast_1d(np.asarray(c, dtype=float))
        return batch_exposure(np.column_stack([np.full(len(c), box.x_min), c]),
                              np.column_stack([np.full(len(c), box.x_max), c]), zones, metric)
    return f


def ray_fn(zones, box, start, metric):
    def f(y):
        y = np.atleast_1d(np.asarray(y, dtype=float))
        return batch_exposure(np.tile(start, (len(y), 1)),
                              np.column_stack([np.full(len(y), box.x_max), y]), zones, metric)
    return f


def crossing_fn(zones, box, metric):
    def f(p):
        p = np.atleast_2d(np.asarray(p, dtype=float))
        return batch_exposure(np.column_stack([np.full(len(p), box.x_min), p[:, 0]]),
                              np.column_stack([np.full(len(p), box.x_max), p[:, 1]]), zones,
                              metric)
    return f


def brute_1d(f, lo, hi, n=3001):
    """Dense grid plus bounded local refinement around the best grid points."""
    x = np.linspace(lo, hi, n)
    v = f(x)
    best = float(v.min())
    for j in np.argsort(v)[:6]:
        a, b = x[max(j - 1, 0)], x[min(j + 1, n - 1)]
        res = minimize_scalar(lambda t: float(f(t)[0]), bounds=(a, b), method="bounded",
                              options={"xatol": 1e-12})
        best = min(best, float(res.fun))
    return best


def brute_2d(f, lo, hi, n=61):
    g = np.linspace(lo, hi, n)
    aa, bb = np.meshgrid(g, g, indexing="ij")
    p = np.column_stack([aa.ravel(), bb.ravel()])
    v = f(p)
    best = float(v.min())
    step = g[1] - g[0]
    for j in np.argsort(v)[:4]:
        res = minimize(lambda q: float(f(np.clip(q, lo, hi))[0]), p[j], method="Nelder-Mead",
                       options={"xatol": 1e-10, "fatol": 1e-15, "maxfev": 400,
                                "initial_simplex": p[j] + step * np.array([[0, 0], [1, 0],
                                                                           [0, 1]])})
        best = min(best, float(res.fun))
    return best


# ----------------------------------------------------------------------------- instances


def instance(seed: int):
    """A seeded random terrain and zone set of one of six kinds."""
    rng = np.random.default_rng(seed)
    box = Rectangle(0.0, float(rng.uniform(3, 10)), 0.0, float(rng.uniform(1, 3)))
    kind = seed % 6
    w, h = box.width, box.height
    if kind == 0:    # dense
        k = 25
        c = np.column_stack([rng.uniform(-0.5, w + 0.5, k), rng.uniform(-0.3, h + 0.3, k)])
        r = rng.uniform(0.2, 1.2, k)
    elif kind == 1:  # sparse
        k = 4
        c = np.column_stack([rng.uniform(0, w, k), rng.uniform(0, h, k)])
        r = rng.uniform(0.05, 0.4, k)
    elif kind == 2:  # straddling the sides x = x_min, x = x_max (partial crossings)
        k = 8
        side = rng.choice([0.0, w], k)
        r = rng.uniform(0.3, 1.0, k)
        c = np.column_stack([side + rng.uniform(-0.8, 0.8, k) * r, rng.uniform(0, h, k)])
    elif kind == 3:  # touching pairs
        k0 = 4
        c0 = np.column_stack([rng.uniform(0.5, w - 0.5, k0), rng.uniform(0, h, k0)])
        r0 = rng.uniform(0.2, 0.6, k0)
        r1 = rng.uniform(0.2, 0.6, k0)
        ang = rng.uniform(0, 2 * np.pi, k0)
        c1 = c0 + (r0 + r1)[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
        c, r = np.vstack([c0, c1]), np.concatenate([r0, r1])
    elif kind == 4:  # concentric
        k0 = 3
        c0 = np.column_stack([rng.uniform(0, w, k0), rng.uniform(0, h, k0)])
        c = np.repeat(c0, 3, axis=0)
        r = np.concatenate([np.sort(rng.uniform(0.1, 1.0, 3)) for _ in range(k0)])
    else:            # identical copies
        k0 = 4
        c0 = np.column_stack([rng.uniform(0, w, k0), rng.uniform(0, h, k0)])
        r0 = rng.uniform(0.2, 0.8, k0)
        c, r = np.repeat(c0, 2, axis=0), np.repeat(r0, 2)
    wts = rng.uniform(0.5, 2.0, len(r))
    return box, ZoneSet.from_circles(c, r, wts)


def check_certificate(res: RectilinearResult, zones, metric: str, tol: float):
    pe = path_exposure(res.path, zones, metric=metric)
    assert res.exposure == pytest.approx(pe.total, rel=1e-12, abs=1e-300)
    np.testing.assert_allclose(res.per_zone, pe.per_zone, rtol=1e-12, atol=1e-300)
    assert 0.0 <= res.lower_bound <= res.exposure
    assert res.gap == pytest.approx(res.exposure - res.lower_bound, abs=1e-15)
    assert res.gap <= tol * max(1.0, res.exposure)
    assert res.status is RectilinearStatus.OPTIMAL


# ----------------------------------------------------------------------------- optimality


@pytest.mark.parametrize("metric", METRICS)
def test_best_offset_matches_brute_force(metric):
    tol = 1e-9
    for seed in range(18):
        box, zs = instance(seed)
        res = best_offset(zs, box, metric=metric, tol=tol)
        check_certificate(res, zs, metric, tol)
        c = float(res.parameter[0])
        assert box.y_min <= c <= box.y_max
        np.testing.assert_array_equal(res.entry, [box.x_min, c])
        np.testing.assert_array_equal(res.exit, [box.x_max, c])
        bf = brute_1d(offset_fn(zs, box, metric), box.y_min, box.y_max)
        assert res.exposure <= bf + tol * max(1.0, bf), (seed, res.exposure, bf)
        assert res.lower_bound <= bf + 1e-12 * max(1.0, bf)


@pytest.mark.parametrize("metric", METRICS)
def test_best_ray_matches_brute_force(metric):
    tol = 1e-9
    for seed in range(18):
        box, zs = instance(seed)
        rng = np.random.default_rng(100 + seed)
        starts = [rng.uniform([box.x_min, box.y_min], [box.x_max, box.y_max]),
                  np.array([box.x_min, rng.uniform(box.y_min, box.y_max)]),   # on a side
                  zs.centers[seed % len(zs.centers)].clip([box.x_min, box.y_min],
                                                          [box.x_max, box.y_max])]
        for s in starts[: 1 + seed % 3]:
            res = best_ray(zs, box, s, metric=metric, tol=tol)
            check_certificate(res, zs, metric, tol)
            np.testing.assert_array_equal(res.entry, s)
            assert res.exit[0] == box.x_max
            bf = brute_1d(ray_fn(zs, box, s, metric), box.y_min, box.y_max)
            assert res.exposure <= bf + tol * max(1.0, bf), (seed, s, res.exposure, bf)


@pytest.mark.parametrize("metric", ["segment", "linear", "chord"])
def test_best_crossing_matches_brute_force(metric):
    tol = 1e-6
    for seed in (0, 2, 3, 4, 7, 11):
        box, zs = instance(seed)
        res = best_crossing(zs, box, metric=metric, tol=tol)
        check_certificate(res, zs, metric, tol)
        bf = brute_2d(crossing_fn(zs, box, metric), box.y_min, box.y_max)
        assert res.exposure <= bf + tol * max(1.0, bf), (seed, res.exposure, bf)
        # all straight crossings include the horizontal ones
        horiz = best_offset(zs, box, metric=metric)
        assert res.exposure <= horiz.exposure + tol * max(1.0, horiz.exposure)


def test_crossing_with_zones_bunched_on_one_side():
    # every centre in the left fifth (and some left of the terrain): empty candidate buckets
    rng = np.random.default_rng(9)
    k = 80
    zs = ZoneSet.from_circles(np.column_stack([rng.uniform(-0.5, 2, k), rng.uniform(0, 1, k)]),
                              rng.uniform(0.03, 0.12, k))
    box = Rectangle(0, 10, 0, 1)
    res = best_crossing(zs, box)
    check_certificate(res, zs, "segment", 1e-6)
    bf = brute_2d(crossing_fn(zs, box, "segment"), 0, 1)
    assert res.exposure <= bf + 1e-6 * max(1, bf)
    np.testing.assert_allclose(res.profile(np.array([[0.2, 0.9], [0.5, 0.5]])),
                               crossing_fn(zs, box, "segment")([[0.2, 0.9], [0.5, 0.5]]),
                               rtol=1e-12)


def test_profile_metric_and_weights():
    rng = np.random.default_rng(5)
    box = Rectangle(0, 6, 0, 2)
    k = 9
    profiles = rng.choice(["linear", "uniform", "quadratic"], k).tolist()
    zs = ZoneSet.from_circles(np.column_stack([rng.uniform(-1, 7, k), rng.uniform(-0.5, 2.5, k)]),
                              rng.uniform(0.3, 1.2, k), rng.uniform(0.5, 2.0, k), profiles)
    res = best_offset(zs, box, metric="profile")
    check_certificate(res, zs, "profile", 1e-9)
    bf = brute_1d(offset_fn(zs, box, "profile"), 0, 2)
    assert res.exposure <= bf + 1e-9 * max(1, bf)
    # scaling every weight scales the exposure and keeps the answer
    scaled = ZoneSet.from_circles(zs.centers, zs.radii, 3.0 * zs.weights, profiles)
    res3 = best_offset(scaled, box, metric="profile")
    assert res3.exposure == pytest.approx(3 * res.exposure, rel=1e-9)
    assert res3.parameter[0] == pytest.approx(res.parameter[0], abs=1e-6)


# ----------------------------------------------------------------------------- the bounds


def _random_cells(rng, n, lo, hi):
    a = rng.uniform(lo, hi, n)
    w = (hi - lo) * 10 ** rng.uniform(-4, -0.5, n)
    return a, np.minimum(a + w, hi)


@pytest.mark.parametrize("metric", METRICS)
def test_enclosures_contain_values_and_derivatives(metric):
    """The certificate rests on two per-term facts, checked here by sampling: the term is >= its
    per-cell lower bound, and its difference quotients lie in the derivative enclosure."""
    rng = np.random.default_rng(42)
    box, zs = instance(0)
    terms = rl._Terms(zs, rl.Metric.coerce(metric))
    fams = [rl._Parallel(terms, box, 0.0), rl._Parallel(terms, box, 0.07),
            rl._Ray(terms, box, np.array([1.0, 0.7])), rl._Ray(terms, box, zs.centers[3])]
    n = 4000
    z = rng.integers(0, len(terms), n)
    for fam in fams:
        lo, hi = _random_cells(rng, n, box.y_min, box.y_max)
        tl, tu = fam.values(lo, z), fam.values(hi, z)
        lbt, gl, gh, conc, deficit = fam.enclose(lo, hi, np.arange(n), z, tl, tu)
        deficit = np.zeros(n) if deficit is None else deficit
        for t in rng.uniform(0, 1, (3, n)):
            x = lo + t * (hi - lo)
            v = fam.values(x, z)
            assert np.all(v >= lbt - 1e-12 * (1 + v))
            # mean value theorem: a difference quotient over any piece of the cell is a
            # derivative at a point of the cell, so no truncation slack is needed
            x2 = x + 0.3 * (hi - x)
            ok = x2 > x
            step = np.where(ok, x2 - x, 1.0)
            fd = (fam.values(x2, z) - v) / step
            slack = 1e-13 * (1 + np.abs(v)) / step
            fin = np.isfinite(gl) & np.isfinite(gh) & ok
            assert np.all(fd[fin] >= gl[fin] - slack[fin])
            assert np.all(fd[fin] <= gh[fin] + slack[fin])
            # concave terms lie above their secant (less the deficit of near-concave ones)
            sec = tl + t * (tu - tl) - deficit
            assert np.all(v[conc] >= sec[conc] - 1e-12 * (1 + v[conc]))
    # 2-D boxes of crossings
    fam = rl._Crossing(terms, box)
    al, au = _random_cells(rng, n, box.y_min, box.y_max)
    bl, bu = _random_cells(rng, n, box.y_min, box.y_max)
    relevant, lbt, g = fam.enclose(al, au, bl, bu, z)
    zz = z[relevant]
    a0, a1, b0, b1 = al[relevant], au[relevant], bl[relevant], bu[relevant]
    for ta, tb in rng.uniform(0, 1, (3, 2, len(zz))):
        ya, yb = a0 + ta * (a1 - a0), b0 + tb * (b1 - b0)
        v = fam.values(ya, yb, zz)
        assert np.all(v >= lbt - 1e-12 * (1 + v))
        for j, (dy_a, dy_b) in enumerate(((0.3, 0.0), (0.0, 0.3))):
            ya2 = ya + dy_a * (a1 - ya)
            yb2 = yb + dy_b * (b1 - yb)
            step = (ya2 - ya) + (yb2 - yb)
            ok = step > 0
            step = np.where(ok, step, 1.0)
            fd = (fam.values(ya2, yb2, zz) - v) / step
            g_lo, g_hi = g[j]
            fin = np.isfinite(g_lo) & np.isfinite(g_hi) & ok
            slack = 1e-13 * (1 + np.abs(v)) / step
            assert np.all(fd[fin] >= g_lo[fin] - slack[fin])
            assert np.all(fd[fin] <= g_hi[fin] + slack[fin])
    # zones deemed irrelevant to a box contribute nothing to any of its lines
    far = ~relevant
    ya, yb = 0.5 * (al[far] + au[far]), 0.5 * (bl[far] + bu[far])
    assert np.all(fam.values(ya, yb, z[far]) == 0.0)


def test_ray_chord_secant_bound_on_cells():
    """The rotating line's chord terms of zones in s_x <= x <= x_max are near-concave in the exit
    height: on a cell with chords at both ends and slopes |t| <= 1/sqrt(2), the term is at least
    its secant less the deficit max(0, (f1/g1 - f0/g0)(g1 - g0)) / 4, g = cos(angle)
    (_Ray.enclose).  Checked against a dense evaluation on many seeded cells, steep ones too, and
    the bound must be second order: the deficit is at most a quarter of |f1 - f0| |Δg| / g."""
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(16):
        if trial < 12:
            # tall terrains give steep lines (|t| > 1/sqrt(2)), where the flag must be off
            box = Rectangle(0.0, float(rng.uniform(2, 8)), 0.0, float(rng.uniform(0.5, 12)))
            k = 30
            c = np.column_stack([rng.uniform(-0.5, box.x_max + 0.5, k),
                                 rng.uniform(-0.5, box.y_max + 0.5, k)])
            r = rng.uniform(0.05, 1.0, k)
            start = np.array([rng.uniform(0, 0.4 * box.x_max), rng.uniform(0, box.y_max)])
        else:
            # where the chord is not concave in t (the pure secant fails): disks just right of
            # S (X close to r) and slopes up to about 1/sqrt(2), beyond it for the last two
            half = 2.8 if trial < 14 else 6.0
            box = Rectangle(0.0, 4.0, -half, half)
            k = 30
            r = rng.uniform(0.3, 1.0, k)
            c = np.column_stack([r * (1 + 10 ** rng.uniform(-9, -1, k)), rng.uniform(-1, 1, k)])
            start = np.array([0.0, 0.0])
        zs = ZoneSet.from_circles(c, r, rng.uniform(0.5, 2.0, k))
        terms = rl._Terms(zs, rl.Metric.CHORD)
        fam = rl._Ray(terms, box, start)
        n = 3000
        z = rng.integers(0, k, n)
        lo, hi = _random_cells(rng, n, box.y_min, box.y_max)
        tl, tu = fam.values(lo, z), fam.values(hi, z)
        lbt, gl, gh, conc, deficit = fam.enclose(lo, hi, np.arange(n), z, tl, tu)
        slope = np.maximum(np.abs(lo - start[1]), np.abs(hi - start[1])) / (box.x_max - start[0])
        assert not np.any(conc & (slope > math.sqrt(0.5)))
        assert not np.any(conc & ~fam.full[z])
        assert np.all(deficit[~conc] == 0.0) and np.all(deficit >= 0.0)
        m = np.flatnonzero(conc)
        t = np.linspace(0.0, 1.0, 65)
        x = lo[m, None] + t * (hi[m] - lo[m])[:, None]
        v = fam.values(x.ravel(), np.repeat(z[m], len(t))).reshape(x.shape)
        sec = tl[m, None] + t * (tu[m] - tl[m])[:, None] - deficit[m, None]
        assert np.all(v >= sec - 1e-12 * (1 + v))
        assert np.all(v >= lbt[m, None] - 1e-12 * (1 + v))
        # second order: the deficit is small next to the change of the term over the cell
        g0 = np.cos(np.arctan2(lo[m] - start[1], box.x_max - start[0]))
        g1 = np.cos(np.arctan2(hi[m] - start[1], box.x_max - start[0]))
        # (f1/g1 - f0/g0) = (f1 - f0)/g1 + f0 (g0 - g1)/(g0 g1)
        dg = np.abs(g1 - g0)
        assert np.all(deficit[m] <= 0.25 * (np.abs(tu[m] - tl[m]) * dg / g1
                                            + tl[m] * dg ** 2 / (g0 * g1)) * (1 + 1e-12))
        checked += m.size
    assert checked > 1000   # the near-concave case is exercised


def test_lower_bound_holds_when_the_budget_runs_out():
    box, zs = instance(0)
    res = best_crossing(zs, box, max_evaluations=50)
    assert res.status is RectilinearStatus.GAP_LIMIT
    assert res.gap > 1e-6 * max(1, res.exposure)
    full = best_crossing(zs, box)
    assert res.lower_bound <= full.exposure
    assert res.exposure >= full.lower_bound
    assert res.exposure == pytest.approx(path_exposure(res.path, zs, metric="segment").total,
                                         rel=1e-12)
    # the same for the one-dimensional searches (a dense instance: no zero-risk gap)
    dense, strip = strip_family(400, seed=1)
    for solve in (lambda b: best_offset(dense, strip, metric="linear", max_evaluations=b),
                  lambda b: best_ray(dense, strip, [0, 0.5], metric="linear",
                                     max_evaluations=b)):
        cut, full = solve(1), solve(None)
        assert cut.status is RectilinearStatus.GAP_LIMIT
        assert cut.lower_bound <= full.exposure <= cut.exposure
        assert full.status is RectilinearStatus.OPTIMAL


# ----------------------------------------------------------------------------- profile shapes


def _second_differences(f, lo, hi, n=801):
    x = np.linspace(lo, hi, n)
    v = f(x)
    return v[:-2] - 2 * v[1:-1] + v[2:], np.abs(v).max()


def test_segment_profile_convex_between_centres():
    """Lemma 1's area: every term is convex on each side of its centre, partial crossings
    included (its derivative in h is minus the traversed chord), so the offset profile is convex
    between consecutive centres."""
    box = Rectangle(0, 6, 0, 3)
    zs = ZoneSet.from_circles([[0.2, 0.6], [3.0, 1.4], [5.9, 2.1], [6.3, 1.0], [2.0, 2.6]],
                              [0.9, 0.7, 1.0, 0.8, 0.6], [1.0, 2.0, 0.5, 1.5, 1.0])
    res = best_offset(zs, box)
    knots = np.unique(np.clip(np.concatenate([[0, 3], zs.centers[:, 1]]), 0, 3))
    for lo, hi in zip(knots[:-1], knots[1:]):
        d2, scale = _second_differences(res.profile, lo + 1e-9, hi - 1e-9)
        assert np.all(d2 >= -1e-12 * scale)
    # across a centre the profile has a concave kink: not convex there
    d2, scale = _second_differences(res.profile, 1.2, 1.6)
    assert d2.min() < -1e-6 * scale


def test_chord_profile_concave_and_minimum_at_an_event():
    box = Rectangle(0, 6, 0, 3)
    zs = ZoneSet.from_circles([[0.3, 0.8], [3.0, 1.6], [5.8, 2.2], [2.0, 0.2], [4.0, 2.9],
                               [1.5, 2.4]], [0.9, 0.8, 1.0, 0.7, 0.9, 0.8])
    res = best_offset(zs, box, metric="chord")
    # events: the ends of each zone's shadow (tangent lines, or lines through the points where
    # the circle meets a side x = x_min / x_max), computed here independently
    e = np.maximum(0, np.maximum(box.x_min - zs.centers[:, 0], zs.centers[:, 0] - box.x_max))
    rho = np.sqrt(zs.radii ** 2 - e ** 2)
    events = np.concatenate([zs.centers[:, 1] - rho, zs.centers[:, 1] + rho, [0.0, 3.0]])
    knots = np.unique(np.clip(events, 0, 3))
    for lo, hi in zip(knots[:-1], knots[1:]):
        d2, scale = _second_differences(res.profile, lo + 1e-9, hi - 1e-9)
        assert np.all(d2 <= 1e-12 * scale)
    assert np.min(np.abs(events - res.parameter[0])) <= 1e-9
    check_certificate(res, zs, "chord", 1e-9)


def test_linear_term_has_no_global_shape():
    """The linear-density term changes from concave to convex at h = t* r, t* ~ 0.55243: no
    convexity to exploit, hence the derivative-enclosure branch and bound."""
    r = 1.0
    h = np.linspace(0.0, r, 20001)
    v = linear_integral(r, h)
    d2 = v[:-2] - 2 * v[1:-1] + v[2:]
    flip = h[1:-1][np.flatnonzero(np.diff(np.sign(d2)))]
    assert flip.size == 1 and flip[0] == pytest.approx(0.55243, abs=1e-4)
    # and the planner is still exact on it (brute force in test_best_offset_matches_brute_force)
    zs = ZoneSet.from_circles([[3, 0.0], [3, 1.0]], [0.8, 0.8])
    res = best_offset(zs, Rectangle(0, 6, 0, 1), metric="linear")
    assert res.parameter[0] == pytest.approx(0.5, abs=1e-9)
    bf = brute_1d(offset_fn(zs, Rectangle(0, 6, 0, 1), "linear"), 0, 1)
    assert res.exposure <= bf + 1e-9


# ----------------------------------------------------------------------------- Corollary 3


BENCH = FsPath(__file__).resolve().parents[1] / "examples" / "benchmarks"


def _bench_rectilinear():
    """examples/benchmarks/bench_rectilinear.py as a module (it puts its folder on sys.path)."""
    saved = list(sys.path)
    try:
        spec = importlib.util.spec_from_file_location("bench_rectilinear",
                                                      BENCH / "bench_rectilinear.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path[:] = saved
    return mod


def test_direction_scheme_against_certified_optimum_on_strip():
    """The paper's claim |V_opt - V| <= A / n for best_crossing(n_directions=n), on the
    benchmark's own instance (strip family, k = 1000, seed 0, A = 100) and its n (about 3 s)."""
    bench = _bench_rectilinear()
    zs, strip = strip_family(1_000, seed=0)
    np.testing.assert_array_equal(zs.centers, bench.strip(1_000).centers)
    np.testing.assert_array_equal(zs.radii, bench.strip(1_000).radii)
    assert strip == bench.TERRAIN
    opt = best_crossing(zs, strip)
    check_certificate(opt, zs, "segment", 1e-6)
    for n in (4, 16, 64, 256):
        res = best_crossing(zs, strip, n_directions=n)
        assert res.status is RectilinearStatus.OPTIMAL
        assert res.exposure >= opt.lower_bound
        # the paper's claim holds on this family (A = 100 here)
        assert res.exposure - opt.lower_bound <= strip.area / n
        ya, yb = res.parameter
        assert strip.y_min <= ya <= strip.y_max and strip.y_min <= yb <= strip.y_max
    # one direction is the horizontal one: Algorithm 1
    one = best_crossing(zs, strip, n_directions=1)
    assert one.parameter[0] == one.parameter[1]
    assert one.exposure == pytest.approx(best_offset(zs, strip).exposure, abs=1e-6)


def test_benchmark_script_quick_run_is_exact():
    """bench_rectilinear.py --quick: every row is certified (status optimal, gap within its tol),
    the certified answer is never worse than the naive grid by more than tol, and the paper's
    A / n bound holds in its rows.  No timing is asserted."""
    bench = _bench_rectilinear()
    rows = bench.run(quick=True, repeats=1)
    names = {(r["benchmark"], r["size"]) for r in rows}
    assert {("best_offset", 1_000), ("best_ray", 10_000), ("best_crossing certified", 100),
            ("best_crossing n_directions=256", 100)} <= names
    for r in rows:
        scale = max(1.0, r["exposure"])
        assert r["status"] == "optimal", r
        assert 0.0 <= r["gap"] <= r["tol"] * scale, r
        if r.get("naive - ours") is not None:
            assert r["naive - ours"] >= -r["tol"] * scale, r
        if "bound holds" in r:
            assert r["bound holds"] is True and r["V_n - V_opt"] >= -r["tol"] * scale, r
        assert r["median_s"] > 0


def test_direction_scheme_bound_fails_in_general():
    """Counterexample to Corollary 3's |V_opt - V| <= A/n: a zero-risk corridor along the
    diagonal, lined on both sides with heavy zones.  Every line of a fixed other direction crosses
    the diagonal, hence a zone, and the weights make that cost exceed A / n; the bound is not
    scale invariant (A is an area, V an area times a weight, and stacked zones add up)."""
    box = Rectangle(0, 10, 0, 1)
    xs = np.arange(0.25, 10, 0.5)
    ys = xs / 10
    nrm = np.array([-1.0, 10.0]) / math.hypot(1, 10)
    r = 0.3
    centres = np.vstack([np.column_stack([xs, ys]) + r * nrm,
                         np.column_stack([xs, ys]) - r * nrm])
    zs = ZoneSet.from_circles(centres, r, 50.0)
    opt = best_crossing(zs, box)
    assert opt.exposure <= 1e-6                       # the diagonal (0, 0) -> (10, 1)
    for n in (4, 16):
        res = best_crossing(zs, box, n_directions=n)
        assert res.exposure - opt.exposure > box.area / n
    # with the paper's directions i pi / n only the horizontal one is feasible here
    assert best_offset(zs, box).exposure - opt.exposure > box.area / 16


# ----------------------------------------------------------------------------- degenerate input


def test_no_zones():
    box = Rectangle(0, 5, 1, 3)
    for zs in (ZoneSet([]), [], None):
        res = best_offset(zs, box)
        assert res.parameter.tolist() == [2.0] and res.exposure == 0.0 and res.gap == 0.0
    assert best_ray([], box, [1.0, 1.0]).exit.tolist() == [5.0, 2.0]
    assert best_crossing([], box).parameter.tolist() == [2.0, 2.0]
    assert best_crossing([], box, n_directions=3).parameter.tolist() == [2.0, 2.0]
    # zones outside the terrain's strip x_min < x < x_max do not count
    far = ZoneSet.from_circles([[-3, 2], [9, 2]], [1.0, 1.0])
    res = best_offset(far, box)
    assert res.exposure == 0.0 and res.per_zone.tolist() == [0.0, 0.0]


def test_zero_risk_gap_closest_to_the_middle():
    box = Rectangle(0, 10, 0, 4)
    # shadows (-1, 1.6) and (1.8, 5): the free gap [1.6, 1.8] is nearest to the middle at 1.8
    zs = ZoneSet.from_circles([[3, 0.3], [7, 3.4]], [1.3, 1.6])
    res = best_offset(zs, box)
    assert res.exposure == 0.0 and res.lower_bound == 0.0
    assert res.parameter[0] == pytest.approx(1.8, abs=1e-10)   # up to the rounding margin
    assert path_exposure(res.path, zs, metric="chord").total == 0.0   # not even touching
    # the tie rule for equal non-zero optima: mirror images -> closest to the middle, then lower
    sym = ZoneSet.from_circles([[2, 0.1], [2, 1.9], [5, 1.0]], [0.7, 0.7, 0.6])
    res = best_offset(sym, Rectangle(0, 10, 0, 2))
    f = offset_fn(sym, Rectangle(0, 10, 0, 2), "segment")
    c = res.parameter[0]
    assert c < 1.0
    assert float(f(2 - c)[0]) == pytest.approx(res.exposure, rel=1e-12)


def test_start_on_the_boundary_and_inside_a_zone():
    box = Rectangle(0, 10, 0, 2)
    zs = ZoneSet([CircleZone([5, 1], 0.8), CircleZone([9.5, 0.2], 0.6, weight=2.0)])
    # from the centre every direction crosses a quarter disk: all exits tie, the middle wins
    res = best_ray(zs, box, [5, 1])
    assert res.exit.tolist() == [10.0, 1.0]
    assert res.exposure == pytest.approx(math.pi * 0.8 ** 2 / 4, rel=1e-12)
    # a start on the bottom side and one inside the cut zone (partial crossings)
    for s in ([3.0, 0.0], [9.6, 0.1], [0.0, 2.0]):
        res = best_ray(zs, box, s)
        check_certificate(res, zs, "segment", 1e-9)
        bf = brute_1d(ray_fn(zs, box, np.array(s), "segment"), 0, 2)
        assert res.exposure <= bf + 1e-9 * max(1, bf)
    # a start on the exit side is already out
    res = best_ray(zs, box, [10.0, 0.5])
    assert res.exposure == 0.0 and res.exit.tolist() == [10.0, 0.5] and res.path.length == 0


def test_zero_height_terrain():
    box = Rectangle(0, 10, 1, 1)
    zs = ZoneSet.from_circles([[5, 1.2], [2, 0.5]], [0.5, 0.6])
    exact = float(offset_fn(zs, box, "segment")(1.0)[0])
    for res in (best_offset(zs, box), best_crossing(zs, box),
                best_crossing(zs, box, n_directions=4), best_ray(zs, box, [0, 1])):
        assert res.exposure == pytest.approx(exact, rel=1e-12)
        assert res.gap == 0.0 and res.status is RectilinearStatus.OPTIMAL


def test_bad_input_raises_named_errors():
    box = Rectangle(0, 10, 0, 2)
    zs = ZoneSet.from_circles([[5, 1]], [0.5])
    for bad in (0, -1e-3):
        with pytest.raises(ValidationError, match="tol must be > 0"):
            best_offset(zs, box, tol=bad)
        with pytest.raises(ValidationError, match="tol"):
            best_crossing(zs, box, tol=bad)
        with pytest.raises(ValidationError, match="tol"):
            best_ray(zs, box, [0, 1], tol=bad)
    with pytest.raises(ValidationError, match=r"start must lie in the terrain.*got \[11.0, 1.0\]"):
        best_ray(zs, box, [11.0, 1.0])
    with pytest.raises(ValidationError, match="start"):
        best_ray(zs, box, [5.0, -0.1])
    with pytest.raises(UnknownNameError, match="metric must be one of"):
        best_offset(zs, box, metric="area")
    with pytest.raises(ValidationError, match="n_directions"):
        best_crossing(zs, box, n_directions=0)
    with pytest.raises(RiskoptTypeError, match="terrain must be a Rectangle"):
        best_offset(zs, "terrain")
    poly = ZoneSet([PolygonZone([[1, 0], [2, 0], [2, 1]]), CircleZone([5, 1], 0.5)])
    for metric in ("segment", "chord"):
        with pytest.raises(MetricError, match="must be circle zones"):
            best_offset(poly, box, metric=metric)
    with pytest.raises(ValidationError, match="max_evaluations"):
        best_offset(zs, box, max_evaluations=0)


def test_result_profile_and_types():
    box, zs = instance(4)
    res = best_crossing(zs, box)
    p = np.array([[0.1, 0.2], res.parameter])
    np.testing.assert_allclose(res.profile(p), crossing_fn(zs, box, "segment")(p), rtol=1e-12)
    assert res.profile(res.parameter) == pytest.approx(res.exposure, rel=1e-12)
    with pytest.raises(ValidationError, match="shape"):
        res.profile([0.1, 0.2, 0.3])
    off = best_offset(zs, box)
    assert isinstance(off.profile(0.3), float)
    assert off.profile(np.zeros((2, 3))).shape == (2, 3)
    assert RectilinearStatus.coerce("optimal") is RectilinearStatus.OPTIMAL
    assert off.status == "optimal" and off.problem == "offset"
    assert len(off.path) == 1 and off.path.length == pytest.approx(box.width)
    with pytest.raises(AttributeError):
        off.exposure = 0.0  # frozen
