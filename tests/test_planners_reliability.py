"""Reliability of the planners (issue 19): the crossing graph against a grid, start == goal,
polygon zones."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from riskopt import Problem
from riskopt.errors import ValidationError
from riskopt.geometry import Rectangle
from riskopt.planners.dispatch import plan_path, unsupported_zones
from riskopt.planners.safest import safest_path
from riskopt.zones import CircleZone, PolygonZone, ZoneSet


def grid_cost(zs, terrain, S, T, w, h):
    """Oracle: Dijkstra on an 8-neighbour grid of spacing ``h`` over the terrain, edge cost
    ``length * (c(u) + c(v)) / 2`` with ``c = 1 + w * ZoneSet.density``.

    Its discretisation error: lengths are the octile metric (up to 8.2 % above Euclidean for
    directions between the axes and diagonals, exact along them), S and T are snapped to the
    nearest node (``<= h / sqrt(2)``), and the trapezoid rule errs by ``O(h)`` where a path
    crosses a zone's rim (the density's kink) — so it is not a bound either way, but a fine grid
    follows the terrain's edges exactly, where the crossing graph once missed the cheap crossing.
    """
    x = np.arange(terrain.x_min, terrain.x_max + h / 2, h)
    y = np.arange(terrain.y_min, terrain.y_max + h / 2, h)
    nx, ny = len(x), len(y)
    X, Y = np.meshgrid(x, y, indexing="ij")
    c = 1 + w * zs.density(np.column_stack([X.ravel(), Y.ravel()]))
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, vals = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        a = idx[0:nx - dx, max(0, -dy):ny - max(0, dy)].ravel()
        b = idx[dx:nx, max(0, dy):ny - max(0, -dy)].ravel()
        rows.append(a)
        cols.append(b)
        vals.append(h * np.hypot(dx, dy) * 0.5 * (c[a] + c[b]))
    G = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(nx * ny, nx * ny)).tocsr()
    si = idx[int(round((S[0] - terrain.x_min) / h)), int(round((S[1] - terrain.y_min) / h))]
    ti = idx[int(round((T[0] - terrain.x_min) / h)), int(round((T[1] - terrain.y_min) / h))]
    return float(dijkstra(G, directed=False, indices=si)[ti])


def test_wall_of_disks_fallback_not_worse_than_a_grid():
    # a wall of 5 overlapping disks closing the terrain (seed 7 of the search that found the
    # case: the crossing graph cost 17 % more than the grid before it had terrain-side nodes)
    rng = np.random.default_rng(7)
    m = int(rng.integers(2, 6))
    c = np.column_stack([10 + rng.uniform(-2, 2, m),
                         np.linspace(rng.uniform(-2, 1), rng.uniform(9, 12), m)])
    r = np.full(m, 0.0) + (c[1, 1] - c[0, 1]) * 0.5 + rng.uniform(0.3, 1.5, m)
    zs = ZoneSet.from_circles(c, r)
    terrain = Rectangle(0, 20, 0, 10)
    S = np.array([rng.uniform(0, 4), rng.uniform(0, 10)])
    T = np.array([rng.uniform(16, 20), rng.uniform(0, 10)])
    res = safest_path(zs, S, T, terrain=terrain)
    assert res.status.value == "no-zero-risk-path"
    w = res.stats["risk_weight"]
    grid = grid_cost(zs, terrain, S, T, w, 0.02)
    assert res.cost(w) <= grid
    assert res.stats["lower_bound"] <= grid


def _problem(zones, start, goal):
    return Problem("p", zones, start=start, goal=goal, terrain=Rectangle(0, 20, 0, 10))


@pytest.mark.parametrize("strategy", ["paper", "boundary", "safest", "straight"])
def test_start_equal_goal_names_the_goal(strategy):
    prob = _problem(ZoneSet.from_circles([[10, 5]], [2.0]), [3, 3], [3, 3])
    with pytest.raises(ValidationError, match="goal must differ from start") as err:
        plan_path(prob, strategy)
    assert err.value.field == "goal"


def test_polygon_zones_refused_naming_them_and_the_strategies_that_support_them():
    zs = ZoneSet([CircleZone([10, 5], 2.0), PolygonZone([[2, 2], [4, 2], [4, 4]])])
    prob = _problem(zs, [1, 5], [19, 5])
    for strategy in ("paper", "boundary", "safest"):
        msg = unsupported_zones(strategy, zs)
        assert msg is not None and "zones[1] is a polygon zone" in msg and "nlp" in msg
        with pytest.raises(ValidationError, match="zones must contain only circle zones") as err:
            plan_path(prob, strategy)
        assert "zones[1]" in str(err.value) and "exposure metrics" in str(err.value)
    for strategy in ("straight", "rectilinear", "nlp"):
        assert unsupported_zones(strategy, zs) is None
