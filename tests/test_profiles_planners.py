"""Planners with non-linear risk profiles (the gaussian plume, mixed with linear zones): the
rectilinear strategies with ``metric="profile"`` against dense grids over their parameters, and
the safest-path fallback against a grid Dijkstra on ``1 + w rho``."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from riskopt.exposure import Metric, path_exposure
from riskopt.geometry import Rectangle
from riskopt.planners.curvilinear import safest_path
from riskopt.planners.rectilinear import best_crossing, best_offset, best_ray
from riskopt.planners.rectilinear.kernels import _Terms
from riskopt.zones import ZoneSet

BOX = Rectangle(0.0, 10.0, 0.0, 4.0)
TOL = 1e-6


def _zones(seed: int, mixed: bool) -> ZoneSet:
    rng = np.random.default_rng(seed)
    k = 9
    c = np.column_stack([rng.uniform(0.5, 9.5, k), rng.uniform(-0.5, 4.5, k)])
    r = rng.uniform(0.6, 1.8, k)
    prof = ["gaussian" if (i % 2 == 0 or not mixed) else "linear" for i in range(k)]
    return ZoneSet.from_circles(c, r, rng.uniform(0.5, 2.0, k), profile=prof,
                                sigmas=np.where(rng.random(k) < 0.5, np.nan, r * rng.uniform(0.2, 0.6, k)))


def _grid(f, values):
    return min(f(v) for v in values)


def _check(res, zs, grid_min):
    scale = max(1.0, grid_min)
    assert res.status.is_optimal
    assert res.exposure <= grid_min + 1e-9 * scale           # never above the grid minimum
    assert res.exposure >= grid_min - 5e-3 * scale           # and close to it (grid resolution)
    assert res.lower_bound <= grid_min + 1e-12 * scale
    assert res.lower_bound <= res.exposure
    exact = path_exposure(res.path, zs, metric="profile").total
    assert res.exposure == pytest.approx(exact, rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("mixed", [False, True])
def test_best_offset_gaussian(seed, mixed):
    zs = _zones(seed, mixed)
    res = best_offset(zs, BOX, metric="profile", tol=TOL)
    ys = np.linspace(BOX.y_min, BOX.y_max, 4001)
    grid = _grid(lambda y: path_exposure([[0, y], [10, y]], zs, metric="profile").total, ys)
    _check(res, zs, grid)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("mixed", [False, True])
def test_best_ray_gaussian(seed, mixed):
    zs = _zones(seed, mixed)
    start = (0.0, 2.0)
    res = best_ray(zs, BOX, start, metric="profile", tol=TOL)
    ys = np.linspace(BOX.y_min, BOX.y_max, 4001)
    grid = _grid(lambda y: path_exposure([start, [10, y]], zs, metric="profile").total, ys)
    _check(res, zs, grid)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("mixed", [False, True])
def test_best_crossing_gaussian(seed, mixed):
    zs = _zones(seed, mixed)
    res = best_crossing(zs, BOX, metric="profile", tol=TOL)
    ys = np.linspace(BOX.y_min, BOX.y_max, 121)
    grid = min(path_exposure([[0, a], [10, b]], zs, metric="profile").total
               for a in ys for b in ys)
    _check(res, zs, grid)


def test_gaussian_is_a_step_not_a_chord():
    zs = ZoneSet.from_circles([[1, 1], [3, 1], [5, 1]], 1.0,
                              profile=["gaussian", "uniform", "linear"])
    t = _Terms(zs, Metric.PROFILE)
    assert t.steps().tolist() == [True, True, False]
    assert t.chords().tolist() == [False, True, False]
    g = _Terms(ZoneSet.from_circles([[1, 1]], 1.0, profile="gaussian"), Metric.PROFILE)
    assert g.single and g.steps() and not g.chords()


# ----------------------------------------------------------------------------- safest path


def _grid_dijkstra(zs, S, T, box, w, n):
    """Shortest ``∫ (1 + w rho) ds`` on a 16-neighbour grid of ``n x n`` cells (4-point
    midpoint rule per edge): the continuous optimum approximated from above, up to the rule's
    error."""
    xs = np.linspace(box.x_min, box.x_max, n + 1)
    ys = np.linspace(box.y_min, box.y_max, n + 1)
    hx, hy = xs[1] - xs[0], ys[1] - ys[0]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    steps = [(i, j) for i in range(-2, 3) for j in range(-2, 3)
             if (i, j) != (0, 0) and math.gcd(abs(i), abs(j)) == 1]
    cost = {}
    for di, dj in steps:          # cost of the edge (i, j) -> (i + di, j + dj), every node
        q = np.stack([np.column_stack([(X + f * di * hx).ravel(), (Y + f * dj * hy).ravel()])
                      for f in (0.125, 0.375, 0.625, 0.875)])
        rho = zs.density(q.reshape(-1, 2)).reshape(4, n + 1, n + 1).mean(axis=0)
        cost[di, dj] = math.hypot(di * hx, dj * hy) * (1.0 + w * rho)
    s = (round((S[0] - box.x_min) / hx), round((S[1] - box.y_min) / hy))
    t = (round((T[0] - box.x_min) / hx), round((T[1] - box.y_min) / hy))
    dist = {s: 0.0}
    heap = [(0.0, s)]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if (i, j) == t:
            return d
        if d > dist.get((i, j), math.inf):
            continue
        for di, dj in steps:
            a, b = i + di, j + dj
            if 0 <= a <= n and 0 <= b <= n:
                nd = d + float(cost[di, dj][i, j])
                if nd < dist.get((a, b), math.inf):
                    dist[a, b] = nd
                    heapq.heappush(heap, (nd, (a, b)))
    return math.inf


@pytest.mark.parametrize("mixed", [False, True])
def test_safest_path_gaussian_wall(mixed):
    # a wall of overlapping zones closing the terrain: no zero-risk path
    c = [[5.0, 0.3], [5.0, 1.6], [5.0, 2.9], [5.3, 4.0]]
    prof = ["gaussian", "linear", "gaussian", "linear"] if mixed else "gaussian"
    zs = ZoneSet.from_circles(c, [0.9, 0.9, 0.9, 0.9], [1.0, 2.0, 1.5, 1.0], profile=prof,
                              sigmas=[0.4, np.nan, 0.3, 0.5])
    box = Rectangle(0.0, 10.0, 0.0, 4.0)
    S, T = np.array([1.0, 2.0]), np.array([9.0, 2.0])
    res = safest_path(zs, S, T, terrain=box)
    assert res.status.value == "no-zero-risk-path"
    w = res.stats["risk_weight"]
    exact = path_exposure(res.path, zs, metric="profile").total
    assert res.exposure == pytest.approx(exact, rel=1e-9)
    cost, lb = res.stats["cost"], res.stats["lower_bound"]
    assert cost == pytest.approx(res.length + w * res.exposure, rel=1e-12)
    assert lb <= cost
    grid = _grid_dijkstra(zs, S, T, box, w, 120)
    assert lb <= grid * (1 + 1e-3)      # the grid's quadrature is itself ~1e-4 off
    assert cost <= grid * 1.03


def test_safest_path_starts_in_a_plume():
    zs = ZoneSet.from_circles([[5.0, 2.0]], [2.0], [3.0], profile="gaussian", sigmas=[0.7])
    box = Rectangle(0.0, 10.0, 0.0, 4.0)
    S, T = np.array([5.5, 2.0]), np.array([9.0, 2.0])
    res = safest_path(zs, S, T, terrain=box)
    w = res.stats["risk_weight"]
    assert res.exposure == pytest.approx(path_exposure(res.path, zs, metric="profile").total,
                                         rel=1e-9)
    cost, lb = res.stats["cost"], res.stats["lower_bound"]
    grid = _grid_dijkstra(zs, S, T, box, w, 120)
    assert lb <= cost and lb <= grid * (1 + 1e-3)     # the exit is radial: lb == cost here
    assert cost <= grid * 1.03
