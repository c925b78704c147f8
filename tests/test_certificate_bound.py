"""The crossing graph's lower bound (issue 19: "tighten the lower bound"): the polar floor of a
zone holding S or T (:func:`riskopt.planners.certificate._polar_floor`) is checked against brute
force, paths whose cost the test integrates itself, and against the bound it tightens.

Oracle: ``length + w * exposure`` of a polyline by the midpoint rule on 1000 sub-steps per
piece, the density read from :meth:`ZoneSet.density` (the zones' own profiles); a lower bound
must stay below every such path, up to the quadrature's error (allowed: 1e-3 relative, above
the midpoint rule's error where a piece crosses a step density's rim, at most one sub-step's
worth of density per crossing).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from riskopt.geometry import Rectangle
from riskopt.planners.certificate import _zone_floors
from riskopt.planners.curvilinear_result import _prepare
from riskopt.planners.safest import safest_path
from riskopt.zones import CircleZone, ZoneSet


def quadrature_cost(P: np.ndarray, zs: ZoneSet, w: float, n: int = 1000) -> float:
    """length + w * exposure of the polyline ``P`` (midpoint rule, ``n`` steps a piece)."""
    a, b = P[:-1], P[1:]
    length = np.hypot(*(b - a).T)
    t = (np.arange(n) + 0.5) / n
    pts = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 2)
    dens = zs.density(pts).reshape(len(a), n).mean(axis=1)
    return float(np.sum(length * (1.0 + w * dens)))


def _old_bound(zs, S, T, w):
    """The bound before the polar floor: |ST| + w * sum of the per-zone floors."""
    F, _ = _zone_floors(_prepare(zs, S, T, 0.0, None))
    return float(math.hypot(*(T - S))) + w * float(F.sum())


def _paths(rng, S, T, c, r, count):
    """Brute-force candidates: the straight line, ways round the zone at several radii, and
    random polylines with 1-3 interior points around the zone."""
    out = [np.vstack([S, T])]
    for rad in (0.5 * r, r, 1.05 * r, 1.3 * r):
        for sgn in (1, -1):
            a0 = math.atan2(*(S - c)[::-1])
            a1 = math.atan2(*(T - c)[::-1])
            sweep = (a1 - a0) % (2 * math.pi)
            if sgn < 0:
                sweep -= 2 * math.pi
            ang = a0 + np.linspace(0, sweep, 14)[1:-1]
            ring = c + rad * np.column_stack([np.cos(ang), np.sin(ang)])
            out.append(np.vstack([S, ring, T]))
    for _ in range(count):
        k = int(rng.integers(1, 4))
        out.append(np.vstack([S, c + rng.uniform(-1.5, 1.5, (k, 2)) * r, T]))
    return out


@pytest.mark.parametrize("profile", ["linear", "uniform", "quadratic", "gaussian"])
def test_polar_floor_is_below_every_brute_force_path(profile):
    rng = np.random.default_rng({"linear": 1, "uniform": 2, "quadratic": 3, "gaussian": 4}[profile])
    for _ in range(3):
        c = np.array([5.0, 5.0])
        r = float(rng.uniform(1.0, 3.0))
        kw = {"sigma": 0.4 * r} if profile == "gaussian" else {}
        zone = CircleZone(c, r, weight=float(rng.uniform(0.5, 2.0)), profile=profile, **kw)
        other = CircleZone(c + rng.uniform(-3, 3, 2), float(rng.uniform(0.5, 1.5)))
        zs = ZoneSet([zone, other])
        S = c + rng.uniform(-0.7, 0.7, 2) * r            # S in the zone, T in or out of it
        T = c + rng.uniform(-0.7, 0.7, 2) * r if rng.uniform() < 0.7 else c + [2.5 * r, 0.3]
        for w in (0.3, 3.0, 30.0):
            res = safest_path(zs, S, T, risk_weight=w)
            lb = res.stats["lower_bound"]
            assert lb <= res.cost(w) * (1 + 1e-9)
            for P in _paths(rng, S, T, c, r, 20):
                assert lb <= quadrature_cost(P, zs, w) * (1 + 1e-3)


def test_polar_floor_tightens_the_bound_where_s_and_t_share_a_zone():
    # the cases the docstring named as the worst (S and T in the same zone): the relative gap
    # shrinks, and the new bound is never below the old one
    c, r = np.array([[5.0, 0.0]]), np.array([2.0])
    zs = ZoneSet.from_circles(c, r)
    terrain = Rectangle(0, 10, -5, 5)
    gaps_old, gaps_new = [], []
    for S, T in (([5.9, 0.0], [4.2, 0.3]), ([5.0, 1.0], [5.0, -1.2]), ([3.2, 0.0], [6.8, 0.1])):
        S, T = np.array(S), np.array(T)
        for w in (0.3, 3.0, 30.0):
            res = safest_path(zs, S, T, risk_weight=w, terrain=terrain)
            cost, lb = res.cost(w), res.stats["lower_bound"]
            old = _old_bound(zs, S, T, w)
            assert old <= lb + 1e-12 <= cost * (1 + 1e-9) + 1e-12
            assert lb <= quadrature_cost(np.vstack([S, T]), zs, w) * (1 + 1e-3)
            gaps_old.append((cost - old) / cost)
            gaps_new.append((cost - lb) / cost)
    assert max(gaps_new) < max(gaps_old)
    assert float(np.mean(gaps_new)) < 0.6 * float(np.mean(gaps_old))


def test_polar_floor_is_exact_for_a_radial_exit():
    # from the centre straight out: length + w w_j r² / 2 is the cost of the optimum
    zs = ZoneSet.from_circles([[5.0, 0.0]], [2.0], weights=[1.5])
    for w in (0.1, 1.0, 30.0):
        res = safest_path(zs, [5, 0], [10, 0], risk_weight=w)
        assert res.stats["lower_bound"] == pytest.approx(5 + w * 1.5 * 2.0, rel=1e-12)
