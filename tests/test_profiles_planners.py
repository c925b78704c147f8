"""Planners with non-linear risk profiles (the gaussian plume, mixed with linear zones): the
rectilinear strategies with ``metric="profile"`` against dense grids over their parameters, and
the safest-path fallback against a grid Dijkstra on ``1 + w rho``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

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


def _grid(zs, starts, ends) -> float:
    """The least exposure over the straight segments ``starts[i] -> ends[i]`` (shape (n, 2)),
    each the exact ``path_exposure`` of that one segment.  They are evaluated in a single call as
    the even pieces of the polyline ``s0 e0 s1 e1 ...`` (a polyline's pieces are independent;
    the odd pieces are the legs back, dropped); a few are recomputed one by one as a check."""
    starts, ends = np.broadcast_arrays(np.asarray(starts, float), np.asarray(ends, float))
    pts = np.empty((2 * len(starts), 2))
    pts[0::2], pts[1::2] = starts, ends
    values = path_exposure(pts, zs, metric="profile").per_piece[0::2]
    for i in (0, len(values) // 2, int(np.argmin(values))):
        one = path_exposure([starts[i], ends[i]], zs, metric="profile").total
        assert values[i] == pytest.approx(one, rel=1e-12, abs=1e-14)
    return float(values.min())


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
    grid = _grid(zs, np.column_stack([np.zeros_like(ys), ys]),
                 np.column_stack([np.full_like(ys, 10.0), ys]))
    _check(res, zs, grid)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("mixed", [False, True])
def test_best_ray_gaussian(seed, mixed):
    zs = _zones(seed, mixed)
    start = (0.0, 2.0)
    res = best_ray(zs, BOX, start, metric="profile", tol=TOL)
    ys = np.linspace(BOX.y_min, BOX.y_max, 4001)
    grid = _grid(zs, start, np.column_stack([np.full_like(ys, 10.0), ys]))
    _check(res, zs, grid)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("mixed", [False, True])
def test_best_crossing_gaussian(seed, mixed):
    zs = _zones(seed, mixed)
    res = best_crossing(zs, BOX, metric="profile", tol=TOL)
    ys = np.linspace(BOX.y_min, BOX.y_max, 121)
    a, b = (g.ravel() for g in np.meshgrid(ys, ys, indexing="ij"))   # every (a, b) pair
    grid = _grid(zs, np.column_stack([np.zeros_like(a), a]),
                 np.column_stack([np.full_like(b, 10.0), b]))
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
    error.  The graph is solved with scipy's Dijkstra (``scipy.sparse.csgraph``)."""
    xs = np.linspace(box.x_min, box.x_max, n + 1)
    ys = np.linspace(box.y_min, box.y_max, n + 1)
    hx, hy = xs[1] - xs[0], ys[1] - ys[0]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    node = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    steps = [(i, j) for i in range(-2, 3) for j in range(-2, 3)
             if (i, j) != (0, 0) and math.gcd(abs(i), abs(j)) == 1]
    src, dst, wgt = [], [], []
    for di, dj in steps:
        if (di, dj) < (0, 0):     # the reverse of a step below: the same 4 points, same cost
            continue
        i0, i1 = max(0, -di), n + 1 - max(0, di)          # sources whose target is on the grid
        j0, j1 = max(0, -dj), n + 1 - max(0, dj)
        x, y = X[i0:i1, j0:j1].ravel(), Y[i0:i1, j0:j1].ravel()
        q = np.concatenate([np.column_stack([x + f * di * hx, y + f * dj * hy])
                            for f in (0.125, 0.375, 0.625, 0.875)])
        rho = zs.density(q).reshape(4, -1).mean(axis=0)
        cost = math.hypot(di * hx, dj * hy) * (1.0 + w * rho)
        a, b = node[i0:i1, j0:j1].ravel(), node[i0 + di:i1 + di, j0 + dj:j1 + dj].ravel()
        src += [a, b]             # the edge (i, j) -> (i + di, j + dj) and its reverse
        dst += [b, a]
        wgt += [cost, cost]
    graph = coo_matrix((np.concatenate(wgt), (np.concatenate(src), np.concatenate(dst))),
                       shape=(node.size, node.size)).tocsr()
    s = node[round((S[0] - box.x_min) / hx), round((S[1] - box.y_min) / hy)]
    t = node[round((T[0] - box.x_min) / hx), round((T[1] - box.y_min) / hy)]
    return float(dijkstra(graph, indices=s)[t])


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
