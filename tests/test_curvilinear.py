"""Curvilinear strategies: Algorithm 2, Bug2 boundary following, the shortest zero-risk path.

Oracles are independent of riskopt's planners: shortest paths around inscribed / circumscribed
polygons of the disks (a plain visibility graph built with shapely and networkx), shapely unions
for components, perimeters and crossings (Bug2's bound), networkx components of the overlap graph,
and a dense graph of chords between boundary samples for the crossing graph.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
import shapely

from riskopt.errors import (
    InfeasibleProblemError,
    RiskoptTypeError,
    UnknownNameError,
    ValidationError,
)
from riskopt.exposure import path_exposure
from riskopt.geometry import Arc, Path, Rectangle, Straight
from riskopt.planners import curvilinear as cv
from riskopt.planners.curvilinear import (
    CurvilinearStatus,
    Turn,
    bug_path,
    safest_path,
    safest_tradeoff,
)
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

from .oracles import dist_to_path

# ----------------------------------------------------------------------------- oracles and data


def polygon_shortest(centers, radii, S, T, n, kind, terrain=None):
    """Shortest S-T path around regular n-gons inscribed in (``kind="in"``) or circumscribed
    about (``"out"``) the disks: visibility graph of the union's vertices, Dijkstra."""
    centers = np.asarray(centers, float).reshape(-1, 2)
    radii = np.asarray(radii, float)
    S = np.asarray(S, float)
    T = np.asarray(T, float)
    if len(radii) == 0:
        return float(np.hypot(*(T - S)))
    ang = 2 * np.pi * np.arange(n) / n
    rr = radii if kind == "in" else radii / np.cos(np.pi / n)
    polys = [shapely.Polygon(c + r * np.stack([np.cos(ang), np.sin(ang)], 1))
             for c, r in zip(centers, rr)]
    union = shapely.union_all(polys)
    scale = max(1.0, float(np.abs(centers).max() + rr.max()))
    shrunk = union.buffer(-1e-9 * scale)
    shapely.prepare(shrunk)
    pts = [S, T]
    for g in getattr(union, "geoms", [union]):
        for ring in [g.exterior, *g.interiors]:
            pts.extend(np.asarray(ring.coords)[:-1])
    P = np.array(pts)
    if terrain is not None:
        inside = terrain.contains(P, tol=1e-9)
        inside[:2] = True
        P = P[inside]
    I, J = np.triu_indices(len(P), 1)
    lines = shapely.linestrings(np.stack([P[I], P[J]], 1))
    ok = ~shapely.intersects(lines, shrunk)
    G = nx.Graph()
    G.add_weighted_edges_from(zip(I[ok].tolist(), J[ok].tolist(),
                                  np.hypot(*(P[I] - P[J]).T)[ok].tolist()))
    try:
        return nx.dijkstra_path_length(G, 0, 1)
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        return math.inf


def union_polygons(centers, radii, n=256):
    """Union of circumscribed n-gons (contains the disks), as a list of polygons."""
    ang = 2 * np.pi * np.arange(n) / n
    rr = np.asarray(radii) / np.cos(np.pi / n)
    u = shapely.union_all([shapely.Polygon(c + r * np.stack([np.cos(ang), np.sin(ang)], 1))
                           for c, r in zip(centers, rr)])
    return list(getattr(u, "geoms", [u]))


def disjoint_disks(rng, k, side, rmin=0.5, rmax=2.0, gap=1e-3):
    c, r = [], []
    while len(r) < k:
        cc = rng.uniform(rmax, side - rmax, 2)
        rr = rng.uniform(rmin, rmax)
        if all(math.hypot(*(cc - q)) > rr + s + gap for q, s in zip(c, r)):
            c.append(cc)
            r.append(rr)
    return np.array(c).reshape(-1, 2), np.array(r)


def endpoints(rng, side, c, r, margin=1e-3):
    """S on the left side, T on the right side, both outside every disk."""
    for _ in range(1000):
        S = np.array([0.0, rng.uniform(0, side)])
        T = np.array([side, rng.uniform(0, side)])
        if (len(r) == 0 or (np.all(np.hypot(*(c - S).T) > r + margin)
                            and np.all(np.hypot(*(c - T).T) > r + margin))):
            return S, T
    raise RuntimeError("no free endpoints")


def connected(c, r, S, T, side):
    """S and T in the same free component (checked with circumscribed polygons: conservative)."""
    if len(r) == 0:
        return True
    free = shapely.box(-side, -side, 2 * side, 2 * side).difference(
        shapely.union_all(union_polygons(c, r, 128)))
    for g in getattr(free, "geoms", [free]):
        if g.contains(shapely.Point(S)):
            return bool(g.contains(shapely.Point(T)))
    return False


def overlap_components(c, r):
    """Zone index -> list of the zones in its overlap component (networkx)."""
    G = nx.Graph()
    G.add_nodes_from(range(len(r)))
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            if math.hypot(*(c[i] - c[j])) < r[i] + r[j]:
                G.add_edge(i, j)
    comp = {}
    for cc in nx.connected_components(G):
        for i in cc:
            comp[i] = sorted(cc)
    return comp


def min_clearance(pts, c, r):
    """Smallest signed distance from sampled points to the zone boundaries."""
    if len(r) == 0:
        return math.inf
    return float((np.hypot(pts[:, None, 0] - c[None, :, 0], pts[:, None, 1] - c[None, :, 1])
                  - r[None, :]).min())


def near_tangent_disks(rng, k, side, gaps=(0.0, 1e-12, 1e-3, 0.01, 0.05)):
    """Random chains of 3 disks, each (nearly) tangent to the previous one, with the given gaps
    (narrow passages that shortest paths squeeze through)."""
    c = rng.uniform(1, side - 1, (k, 2))
    r = rng.uniform(0.5, 2.5, k)
    for i in range(1, k):
        if i % 3:
            u = rng.normal(size=2)
            g = gaps[int(rng.integers(len(gaps)))]
            c[i] = c[i - 1] + u / np.hypot(*u) * (r[i - 1] + r[i] + g)
    return c, r


def check_path(res, S, T):
    p = res.path
    assert isinstance(p, Path)
    assert np.allclose(p.start, S, atol=1e-9) and np.allclose(p.end, T, atol=1e-9)
    assert all(isinstance(q, (Straight, Arc)) for q in p)
    assert res.length == pytest.approx(p.length, rel=1e-12, abs=1e-12)


# ----------------------------------------------------------------------------- Theorem 5


@pytest.mark.parametrize("seed", range(8))
def test_theorem5_disjoint_zones_zero_risk_both_modes(seed):
    rng = np.random.default_rng(seed)
    side = 30.0
    c, r = disjoint_disks(rng, int(rng.integers(3, 25)), side)
    S, T = endpoints(rng, side, c, r)
    zs = ZoneSet.from_circles(c, r)
    lens = {}
    for mode in ("paper", "boundary"):
        for turn in ("cw", "ccw", "shorter"):
            res = bug_path(zs, S, T, mode=mode, turn=turn)
            check_path(res, S, T)
            assert res.exposure <= 1e-12
            assert res.status is CurvilinearStatus.ZERO_RISK
            assert res.exposure == pytest.approx(path_exposure(res.path, zs).total, abs=1e-12)
            # at most one detour per zone, a straight between detours
            assert len(res.path) <= 2 * len(res.detours) + 1 <= 2 * len(r) + 1
            lens[mode, turn] = res.length
            detoured = [d.zones[0] for d in res.detours]
            assert len(set(detoured)) == len(detoured)
            bound = float(np.hypot(*(T - S))) + sum(
                (math.pi if turn == "shorter" else 2 * math.pi) * r[z] for z in detoured)
            assert res.length <= bound + 1e-9
    # disjoint zones: the union's boundary is the circles, so Bug2 is Algorithm 2
    for turn in ("cw", "ccw", "shorter"):
        assert lens["boundary", turn] == pytest.approx(lens["paper", turn], rel=1e-12)
    assert lens["paper", "shorter"] <= min(lens["paper", "cw"], lens["paper", "ccw"]) + 1e-9


@pytest.mark.parametrize("seed", range(8))
def test_theorem5_overlapping_zones_boundary_mode_zero_risk_and_bug2_bound(seed):
    rng = np.random.default_rng(100 + seed)
    side = 20.0
    k = int(rng.integers(5, 30))
    c = rng.uniform(1, side - 1, (k, 2))
    r = rng.uniform(0.5, 2.5, k)
    S, T = endpoints(rng, side, c, r)
    # the seeds are chosen so that a zero-risk path exists (a precondition, not a skip)
    assert connected(c, r, S, T, side), "T enclosed for this seed: choose another seed"
    zs = ZoneSet.from_circles(c, r)
    polys = union_polygons(c, r)
    st = shapely.LineString([S, T])
    bug2 = float(np.hypot(*(T - S)))
    n_entries = 0
    for g in polys:
        n_i = len(getattr(st.intersection(g.exterior), "geoms", [None])) if st.intersects(
            g.exterior) else 0
        bug2 += 0.5 * n_i * g.exterior.length
        n_entries += n_i // 2 + n_i % 2
    comp = overlap_components(c, r)
    paper = bug_path(zs, S, T, mode="paper")
    check_path(paper, S, T)
    assert len(paper.path) <= 2 * len(r) + 1
    for turn in ("cw", "ccw", "shorter"):
        res = bug_path(zs, S, T, mode="boundary", turn=turn)
        check_path(res, S, T)
        assert res.exposure <= 1e-12
        assert res.status is CurvilinearStatus.ZERO_RISK
        assert res.length <= bug2 * (1 + 1e-3)
        assert len(res.detours) <= n_entries
        arcs = sum(isinstance(p, Arc) for p in res.path)
        assert arcs == sum(len(d.zones) for d in res.detours)
        assert len(res.path) <= arcs + len(res.detours) + 1
        for d in res.detours:
            # one walk covers at most the outer boundary of one component (<= 6 m arcs)
            assert len(d.zones) <= 6 * len(comp[d.zones[0]])
            assert set(d.zones) <= set(comp[d.zones[0]])
    # the paper's arcs cross other zones: its risk is reported exactly
    assert paper.exposure == pytest.approx(path_exposure(paper.path, zs).total, rel=1e-12,
                                           abs=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_clearance_keeps_distance(seed):
    rng = np.random.default_rng(200 + seed)
    side = 20.0
    k = 12
    c = rng.uniform(2, side - 2, (k, 2))
    r = rng.uniform(0.5, 2.0, k)
    clr = 0.3
    S, T = endpoints(rng, side, c, r + clr)
    zs = ZoneSet.from_circles(c, r)
    assert connected(c, r + clr, S, T, side), "T enclosed for this seed: choose another seed"
    for res in (bug_path(zs, S, T, mode="boundary", clearance=clr),
                safest_path(zs, S, T, clearance=clr)):
        assert res.status is CurvilinearStatus.ZERO_RISK
        pts = res.path.sample(1e-3)
        assert min_clearance(pts, c, r) >= clr - 1e-3 - 1e-9
    grown = ZoneSet.from_circles(c, r + clr)
    assert safest_path(zs, S, T, clearance=clr).length == pytest.approx(
        safest_path(grown, S, T).length, rel=1e-12)


# ----------------------------------------------------------------------------- safest path


@pytest.mark.parametrize("seed", range(10))
def test_safest_between_inscribed_and_circumscribed_polygon_paths(seed):
    rng = np.random.default_rng(300 + seed)
    side = 20.0
    k = int(rng.integers(1, 7))
    c = rng.uniform(2, side - 2, (k, 2))
    r = rng.uniform(0.8, 3.5, k)
    n = 32
    S, T = endpoints(rng, side, c, r / math.cos(math.pi / n), margin=1e-2)
    terrain = Rectangle(0, side, 0, side) if seed % 3 == 0 else None
    res = safest_path(ZoneSet.from_circles(c, r), S, T, terrain=terrain)
    lo = polygon_shortest(c, r, S, T, n, "in", terrain)
    hi = polygon_shortest(c, r, S, T, n, "out", terrain)
    if res.status is CurvilinearStatus.ZERO_RISK:
        check_path(res, S, T)
        assert lo - 1e-7 <= res.length <= hi + 1e-7
        assert res.exposure <= 1e-12
        if terrain is not None:
            b = res.path.bounds()
            assert b[0] >= -1e-9 and b[1] >= -1e-9 and b[2] <= side + 1e-9 and b[3] <= side + 1e-9
    else:
        assert hi == math.inf


def polygon_bound_gaps(c, r, S, T, L):
    """Gaps hi - lo of the inscribed / circumscribed polygon bounds for n = 8, 16, 32, 64
    vertices, each checked to bracket the exact length ``L``."""
    gaps = []
    for n in (8, 16, 32, 64):
        lo = polygon_shortest(c, r, S, T, n, "in")
        hi = polygon_shortest(c, r, S, T, n, "out")
        assert lo - 1e-9 <= L <= hi + 1e-9
        gaps.append(hi - lo)
    return gaps


def test_safest_bounds_close_in_as_polygons_refine():
    c = np.array([[6.0, 9.0], [10.0, 11.5], [14.0, 8.0], [11.0, 5.0]])
    r = np.array([2.5, 1.8, 2.2, 1.5])
    S, T = np.array([0.0, 9.5]), np.array([20.0, 8.5])
    L = safest_path(ZoneSet.from_circles(c, r), S, T).length
    gaps = polygon_bound_gaps(c, r, S, T, L)
    assert all(a > b for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] < 2e-3 * L


@pytest.mark.parametrize("seed", range(4))
def test_safest_bounds_close_in_on_random_instances(seed):
    """Disks scattered along ST (so the path detours): the inscribed / circumscribed polygon
    bounds bracket the exact length and their gap shrinks like 1/n² (about 1/4 per doubling)."""
    rng = np.random.default_rng(800 + seed)
    S, T = np.array([0.0, rng.uniform(7, 13)]), np.array([20.0, rng.uniform(7, 13)])
    k = int(rng.integers(2, 5))
    t = np.sort(rng.uniform(0.2, 0.8, k))
    c = S + t[:, None] * (T - S) + rng.uniform(-1.5, 1.5, (k, 2))
    r = rng.uniform(1.0, 3.0, k)
    res = safest_path(ZoneSet.from_circles(c, r), S, T)
    assert res.status is CurvilinearStatus.ZERO_RISK and res.path.arcs
    L = res.length
    gaps = polygon_bound_gaps(c, r, S, T, L)
    assert gaps[0] > 0
    assert all(b < 0.4 * a for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] < 2e-3 * L


@pytest.mark.parametrize("seed", range(6))
def test_paper_mode_length_bound_with_clearance_and_overlaps(seed):
    """Algorithm 2's length is at most |ST| + sum of pi (r + clearance) over the detoured zones
    (2 pi with a fixed turn), with clearance and on overlapping zone sets."""
    rng = np.random.default_rng(900 + seed)
    side = 20.0
    k = int(rng.integers(12, 25))
    if seed % 2:
        c, r = disjoint_disks(rng, k, side)
    else:
        c, r = rng.uniform(1, side - 1, (k, 2)), rng.uniform(0.5, 2.5, k)    # overlapping
    clr = (0.0, 0.2, 0.7)[seed % 3]
    S, T = endpoints(rng, side, c, r + clr)
    zs = ZoneSet.from_circles(c, r)
    st_len = float(np.hypot(*(T - S)))
    detoured_any = False
    for turn in ("shorter", "ccw", "cw"):
        res = bug_path(zs, S, T, mode="paper", turn=turn, clearance=clr)
        check_path(res, S, T)
        factor = math.pi if turn == "shorter" else 2 * math.pi
        detoured = [d.zones[0] for d in res.detours if d.turn is not None]
        assert len(set(detoured)) == len(detoured)
        assert res.length <= st_len + sum(factor * (r[z] + clr) for z in detoured) + 1e-9
        for arc in res.path.arcs:                   # arcs follow the grown circles
            assert any(np.allclose(arc.center, c[z]) and arc.radius == pytest.approx(r[z] + clr)
                       for z in detoured)
        detoured_any |= bool(detoured)
    assert detoured_any


@pytest.mark.parametrize("seed", range(6))
def test_safest_no_longer_than_zero_risk_bug_paths_and_pruning_is_exact(seed):
    rng = np.random.default_rng(400 + seed)
    side = 25.0
    k = int(rng.integers(8, 30))
    c = rng.uniform(1, side - 1, (k, 2))
    r = rng.uniform(0.5, 2.5, k)
    S, T = endpoints(rng, side, c, r)
    zs = ZoneSet.from_circles(c, r)
    res = safest_path(zs, S, T)
    if res.status is not CurvilinearStatus.ZERO_RISK:
        assert not connected(c, r, S, T, side)
        return
    assert res.exposure <= 1e-12
    for mode in ("paper", "boundary"):
        b = bug_path(zs, S, T, mode=mode)
        if b.status is CurvilinearStatus.ZERO_RISK:
            assert res.length <= b.length + 1e-9
    # the upper-bound pruning and the STRtree do not change the optimum
    pb = cv._prepare(zs, S, T, 0.0, None)
    plain = cv._safest(pb, None, index=False, prune=False)
    assert plain.length == pytest.approx(res.length, rel=1e-12)


# ----------------------------------------------------------------------------- sampling


@pytest.mark.parametrize("seed", range(4))
def test_sampled_polylines_of_zero_risk_paths_stay_outside(seed):
    rng = np.random.default_rng(500 + seed)
    side = 20.0
    k = 15
    c = rng.uniform(1, side - 1, (k, 2))
    r = rng.uniform(0.5, 2.5, k)
    dev = 0.05
    S, T = endpoints(rng, side, c, r + dev)
    zs = ZoneSet.from_circles(c, r)
    assert connected(c, r + dev, S, T, side), "T enclosed for this seed: choose another seed"
    # paper mode keeps the clearance only when the grown disks are disjoint too
    dc, dr = disjoint_disks(np.random.default_rng(seed), 10, side, gap=2 * dev + 1e-3)
    S2, T2 = endpoints(rng, side, dc, dr + dev)
    cases = [(bug_path(zs, S, T, mode="boundary", clearance=dev), c, r),
             (safest_path(zs, S, T, clearance=dev), c, r),
             (bug_path(ZoneSet.from_circles(dc, dr), S2, T2, clearance=dev), dc, dr)]
    for res, cc, rr in cases:
        assert res.status is CurvilinearStatus.ZERO_RISK
        for d in (dev, dev / 10):
            pts = res.path.sample(d)
            assert min_clearance(pts, cc, rr) >= -1e-12
            assert path_exposure(pts, ZoneSet.from_circles(cc, rr)).total <= 1e-12
    # without clearance each arc's polyline is circumscribed about its own zone
    for res in (bug_path(zs, S, T, mode="boundary"), safest_path(zs, S, T)):
        for piece in res.path.arcs:
            pts = piece.sample(0.1)
            assert np.all(np.hypot(*(pts - piece.center).T) >= piece.radius * (1 - 1e-12))


def test_result_sample_avoids_neighbouring_zones_counterexample():
    zs = ZoneSet.from_circles([[0, 0], [2.01, 0], [-2.01, 0]], [1.0, 1.0, 1.0])
    res = safest_path(zs, [0, -3], [0, 3])
    assert res.status is CurvilinearStatus.ZERO_RISK and res.exposure == 0.0
    assert res.zones is zs
    assert path_exposure(res.path.sample(0.1), zs).total > 6e-3        # the audit's 6.9e-3
    for dev in (0.5, 0.1, 0.01, 1e-3):
        pts = res.sample(dev)
        np.testing.assert_array_equal(pts, res.path.sample(dev, avoid=zs))
        assert path_exposure(pts, zs).total <= 1e-12
        assert min_clearance(pts, zs.centers, zs.radii) >= -1e-12
        assert dist_to_path(pts, res.path).max() <= dev * (1 + 1e-9)


def test_avoid_aware_samples_of_zero_risk_results_have_zero_exposure():
    """safest_path and boundary-mode bug_path among disks with (nearly) tangent neighbours:
    every zero-risk result samples to a zero-risk polyline within max_deviation of the path."""
    rng = np.random.default_rng(700)
    side = 20.0
    checked = plain_entered = 0
    for _ in range(48):
        c, r = near_tangent_disks(rng, int(rng.integers(6, 30)), side)
        S, T = endpoints(rng, side, c, r)
        zs = ZoneSet.from_circles(c, r)
        for res in (safest_path(zs, S, T), bug_path(zs, S, T, mode="boundary")):
            if res.status is not CurvilinearStatus.ZERO_RISK or res.exposure > 0:
                continue
            for dev in (0.3, 0.05, 1e-3):
                pts = res.sample(dev)
                assert path_exposure(pts, zs).total <= 1e-12
                assert min_clearance(pts, c, r) >= -1e-12 * side
                assert dist_to_path(pts, res.path).max() <= dev * (1 + 1e-9)
                np.testing.assert_allclose(pts[[0, -1]], [S, T], atol=1e-12)
                checked += 1
                plain_entered += path_exposure(res.path.sample(dev), zs).total > 1e-12
    assert checked >= 80
    assert plain_entered >= 5          # the family does defeat the plain circumscribed sampling


def test_union_vertex_notches_sample_outside_both_disks():
    """At a vertex of the union both circles curve away from the free side, so the circumscribed
    polylines of the two arcs stay out of both disks, even for barely overlapping disks."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        r2 = 10 ** rng.uniform(-1, 1)
        delta = 10 ** rng.uniform(-9, -0.5) * min(1.0, r2)
        c = np.array([[0.0, 0.0], [1.0 + r2 - delta, 0.0]])
        r = np.array([1.0, r2])
        zs = ZoneSet.from_circles(c, r)
        S, T = np.array([-1.5, 0.0]), np.array([c[1, 0] + r2 + 0.5, 0.0])
        for turn in ("cw", "ccw"):
            res = bug_path(zs, S, T, mode="boundary", turn=turn)
            assert len(res.path.arcs) == 2 and res.exposure <= 1e-12
            pts = res.path.sample(10 ** rng.uniform(-4, -0.5) * min(1.0, r2))
            assert min_clearance(pts, c, r) >= -1e-12 * (1 + r2)


# ----------------------------------------------------------------------------- degenerate geometry


def test_tangent_line_is_not_a_crossing():
    zs = ZoneSet.from_circles([[5.0, 1.0], [8.0, -2.0]], [1.0, 2.0])
    for res in (bug_path(zs, [0, 0], [10, 0]), bug_path(zs, [0, 0], [10, 0], mode="boundary"),
                safest_path(zs, [0, 0], [10, 0])):
        assert res.length == 10.0 and res.detours == () and len(res.path) == 1
        assert res.exposure == 0.0


def test_line_through_a_centre_ties_go_counter_clockwise():
    zs = ZoneSet.from_circles([[5.0, 0.0]], [2.0])
    for mode in ("paper", "boundary"):
        res = bug_path(zs, [0, 0], [10, 0], mode=mode)
        assert res.detours[0].turn is Turn.CCW
        assert res.path.arcs[0].sweep > 0
        assert res.length == pytest.approx(10 - 4 + 2 * math.pi, rel=1e-14)
        cw = bug_path(zs, [0, 0], [10, 0], mode=mode, turn="cw")
        assert cw.length == pytest.approx(res.length, rel=1e-14)
        assert cw.path.arcs[0].sweep < 0
        # the arc goes round the side the turn says: ccw passes below the line (y < 0)
        assert res.path.point_at(5.0)[1] < 0 < cw.path.point_at(5.0)[1]


def test_three_circles_through_one_point():
    p = np.array([2.0, 1.0])
    normals = [math.radians(a) for a in (40.0, 90.0, 140.0)]
    c = np.array([p - 1.5 * np.array([math.cos(a), math.sin(a)]) for a in normals])
    r = np.full(3, 1.5)
    assert np.allclose(np.hypot(*(c - p).T), r, atol=1e-14)
    zs = ZoneSet.from_circles(c, r)
    S, T = np.array([-3.0, -0.2]), np.array([7.0, -0.2])
    lens = []
    for turn in ("cw", "ccw"):
        res = bug_path(zs, S, T, mode="boundary", turn=turn)
        check_path(res, S, T)
        assert res.exposure <= 1e-12
        lens.append(res.length)
    over_top = bug_path(zs, S, T, mode="boundary", turn="cw")
    # over the top the walk passes the triple point: only the two outer circles are followed
    assert over_top.detours[0].zones == (0, 2)
    assert min(np.hypot(*(over_top.path.sample(1e-4) - p).T)) < 1e-3
    res = safest_path(zs, S, T)
    n = 64
    assert polygon_shortest(c, r, S, T, n, "in") - 1e-9 <= res.length
    assert res.length <= polygon_shortest(c, r, S, T, n, "out") + 1e-9


def test_identical_circles_count_twice_in_risk_once_in_geometry():
    one = ZoneSet.from_circles([[5.0, 0.0]], [1.0])
    two = ZoneSet.from_circles([[5.0, 0.0], [5.0, 0.0]], [1.0, 1.0])
    S, T = [0.0, 0.3], [10.0, 0.0]
    for f in (lambda z: bug_path(z, S, T), lambda z: bug_path(z, S, T, mode="boundary"),
              lambda z: safest_path(z, S, T)):
        a, b = f(one), f(two)
        assert a.length == pytest.approx(b.length, rel=1e-14) and b.exposure <= 1e-12
    w = safest_path(two, S, T, risk_weight=1e-3)
    assert w.per_zone.shape == (2,) and w.per_zone[0] == pytest.approx(w.per_zone[1])
    assert w.exposure == pytest.approx(2 * path_exposure(w.path, one).total, rel=1e-12)


@pytest.mark.parametrize("S", [[4.0, 0.0], [5.0, 1.0], [6.0, 0.0]])
def test_start_on_a_boundary(S):
    zs = ZoneSet.from_circles([[5.0, 0.0]], [1.0])
    T = [10.0, 0.2]
    for res in (bug_path(zs, S, T), bug_path(zs, S, T, mode="boundary"), safest_path(zs, S, T)):
        check_path(res, S, T)
        assert res.status is CurvilinearStatus.ZERO_RISK and res.exposure <= 1e-12
        assert all(p.length > 1e-9 for p in res.path)


def test_start_equals_goal_and_no_zones():
    zs = ZoneSet.from_circles([[5.0, 0.0]], [1.0])
    for res in (bug_path(zs, [1, 1], [1, 1]), safest_path(zs, [1, 1], [1, 1]),
                bug_path(zs, [5, 0], [5, 0], mode="boundary")):
        assert res.length == 0.0 and res.exposure == 0.0
    for f in (bug_path, safest_path):
        res = f(ZoneSet([]), [0, 0], [3, 4])
        assert res.length == 5.0 and res.per_zone.shape == (0,)
        assert res.status is CurvilinearStatus.ZERO_RISK
    assert bug_path([], [0, 0], [3, 4], mode="boundary").length == 5.0


def test_start_or_goal_inside_a_zone():
    zs = ZoneSet.from_circles([[5.0, 0.0]], [1.0])
    S_in, T = np.array([5.0, 0.5]), np.array([10.0, 0.0])
    for mode in ("paper", "boundary"):
        res = bug_path(zs, S_in, T, mode=mode)
        assert res.status is CurvilinearStatus.THROUGH_ZONE
        # leaves along ST
        first = res.path[0]
        assert isinstance(first, Straight)
        u = (T - S_in) / np.hypot(*(T - S_in))
        assert abs(first.direction[0] * u[1] - first.direction[1] * u[0]) < 1e-12
    S, T_in = np.array([0.0, 0.0]), np.array([5.2, 0.3])
    paper = bug_path(zs, S, T_in)
    assert len(paper.path) == 1                      # the zone contains T: keep straight
    res = bug_path(zs, S, T_in, mode="boundary")
    assert res.status is CurvilinearStatus.THROUGH_ZONE
    last = res.path[-1]
    # final approach along the shortest straight line from the boundary
    assert last.length == pytest.approx(1.0 - math.hypot(0.2, 0.3), rel=1e-12)
    assert res.exposure < paper.exposure
    for s, t in ((S_in, T), (S, T_in)):
        safe = safest_path(zs, s, t)
        assert safe.status is CurvilinearStatus.NO_ZERO_RISK_PATH
        w = safe.stats["risk_weight"]
        straight = Path([Straight(s, t)])
        assert safe.cost(w) <= straight.length + w * path_exposure(straight, zs).total + 1e-9


def test_goal_enclosed_by_a_ring_of_zones():
    ang = np.linspace(0, 2 * np.pi, 13)[:-1]
    c = np.c_[10 + 3 * np.cos(ang), 3 * np.sin(ang)]
    zs = ZoneSet.from_circles(c, np.ones(12))
    S, T = np.array([0.0, 0.0]), np.array([10.0, 0.5])
    res = bug_path(zs, S, T, mode="boundary")
    check_path(res, S, T)
    assert res.status is CurvilinearStatus.THROUGH_ZONE
    # went round the ring's outer boundary once, then straight in from its nearest point
    ring = union_polygons(c, np.ones(12), 1024)[0]
    assert res.path[-1].length == pytest.approx(ring.exterior.distance(shapely.Point(T)),
                                                rel=1e-3)
    safe = safest_path(zs, S, T)
    assert safe.status is CurvilinearStatus.NO_ZERO_RISK_PATH
    assert safe.cost(safe.stats["risk_weight"]) <= res.cost(safe.stats["risk_weight"]) + 1e-9


def test_zones_overlapping_the_terrain_sides():
    terrain = Rectangle(0, 20, 0, 10)
    low = ZoneSet.from_circles([[10.0, 1.0]], [2.0])     # cut by the side y = 0
    S, T = [0.0, 1.0], [20.0, 1.0]
    for mode in ("paper", "boundary"):
        for turn in ("cw", "ccw", "shorter"):
            res = bug_path(low, S, T, mode=mode, turn=turn, terrain=terrain)
            assert res.status is CurvilinearStatus.ZERO_RISK
            assert res.detours[0].turn is Turn.CW              # the ccw way leaves the terrain
            assert res.path.bounds()[1] >= -1e-9
        free = bug_path(low, S, T, mode=mode, turn="ccw")
        assert free.detours[0].turn is Turn.CCW and free.path.bounds()[1] < 0
    res = safest_path(low, S, T, terrain=terrain)
    assert res.status is CurvilinearStatus.ZERO_RISK and res.path.bounds()[1] >= -1e-9
    c, r = np.array([[10.0, 1.0]]), np.array([2.0])
    assert polygon_shortest(c, r, S, T, 64, "in", terrain) - 1e-9 <= res.length
    assert res.length <= polygon_shortest(c, r, S, T, 64, "out", terrain) + 1e-9
    # a wall across the terrain: no detour fits either way
    wall = ZoneSet.from_circles([[10.0, 0.0], [10.0, 5.0], [10.0, 10.0]], [3.0, 3.0, 3.0])
    S, T = [0.0, 5.5], [20.0, 4.0]
    blocked = bug_path(wall, S, T, mode="boundary", terrain=terrain)
    assert blocked.status is CurvilinearStatus.TERRAIN_BLOCKED
    assert blocked.detours[0].turn is None and blocked.exposure > 0
    paper = bug_path(wall, S, T, terrain=terrain)
    assert paper.status is CurvilinearStatus.THROUGH_ZONE and paper.path.bounds()[3] <= 10 + 1e-9
    safe = safest_path(wall, S, T, terrain=terrain)
    assert safe.status is CurvilinearStatus.NO_ZERO_RISK_PATH
    b = safe.path.bounds()
    assert b[1] >= -1e-9 and b[3] <= 10 + 1e-9
    w = safe.stats["risk_weight"]
    for other in (blocked, paper, Path([Straight(S, T)])):
        expo = other.exposure if hasattr(other, "exposure") else path_exposure(other, wall).total
        assert safe.cost(w) <= other.length + w * expo + 1e-9
    assert safest_path(wall, S, T).status is CurvilinearStatus.ZERO_RISK   # no terrain: round


# ----------------------------------------------------------------------------- trade-off


def dense_graph_cost(c, r, S, T, w, zs, n, terrain):
    """Oracle: Dijkstra over chords between n boundary samples per circle, S and T."""
    ang = 2 * np.pi * np.arange(n) / n
    P = np.vstack([S, T] + [ci + ri * np.stack([np.cos(ang), np.sin(ang)], 1)
                            for ci, ri in zip(c, r)])
    keep = terrain.contains(P)
    keep[:2] = True
    P = P[keep]
    I, J = np.triu_indices(len(P), 1)
    pts = np.empty((2 * len(I), 2))
    pts[0::2], pts[1::2] = P[I], P[J]
    E = path_exposure(pts, zs).per_piece[0::2]
    G = nx.Graph()
    G.add_weighted_edges_from(zip(I.tolist(), J.tolist(),
                                  (np.hypot(*(P[I] - P[J]).T) + w * E).tolist()))
    return nx.dijkstra_path_length(G, 0, 1)


@pytest.mark.parametrize("seed", range(3))
def test_crossing_graph_close_to_a_dense_graph(seed):
    rng = np.random.default_rng(600 + seed)
    m = int(rng.integers(2, 4))
    c = np.column_stack([10 + rng.uniform(-1, 1, m), np.linspace(0, 10, m)])
    r = 10 / (m - 1) * 0.5 + rng.uniform(0.3, 1.0, m)
    zs = ZoneSet.from_circles(c, r)
    terrain = Rectangle(0, 20, 0, 10)
    S, T = np.array([0.0, rng.uniform(1, 9)]), np.array([20.0, rng.uniform(1, 9)])
    for wr in (0.3, 3.0):
        w = wr / float(np.mean(r))
        res = safest_path(zs, S, T, terrain=terrain, risk_weight=w)
        assert res.status is CurvilinearStatus.WEIGHTED
        dense = dense_graph_cost(c, r, S, T, w, zs, 48, terrain)
        assert res.cost(w) <= dense * 1.005
        # the certificate: a proven lower bound on the continuous optimum
        st = res.stats
        assert st["cost"] == pytest.approx(res.cost(w), rel=1e-12)
        assert float(np.hypot(*(T - S))) <= st["lower_bound"] <= min(res.cost(w), dense)
        assert st["gap"] == pytest.approx(res.cost(w) - st["lower_bound"], rel=1e-9, abs=1e-12)
        assert 0 <= st["relative_gap"] < 0.06


def test_lower_bound_is_tight_for_a_radial_exit_and_below_every_path():
    zs = ZoneSet.from_circles([[5.0, 0.0]], [2.0], weights=[1.5])
    # from the centre straight out: the bound w * w_j * r² / 2 is the exposure itself
    for w in (0.1, 1.0, 30.0):
        res = safest_path(zs, [5, 0], [10, 0], risk_weight=w)
        assert res.stats["lower_bound"] == pytest.approx(5 + w * 1.5 * 2.0, rel=1e-12)
        assert res.stats["relative_gap"] <= 1e-12
    # S and T inside the same zone: the out-and-back bound, below the dense graph's optimum
    c, r = np.array([[5.0, 0.0]]), np.array([2.0])
    zs1 = ZoneSet.from_circles(c, r)
    terrain = Rectangle(0, 10, -5, 5)
    for S, T in (([5.9, 0.0], [4.2, 0.3]), ([5.0, 1.0], [5.0, -1.2])):
        S, T = np.array(S), np.array(T)
        for w in (0.3, 3.0, 30.0):
            res = safest_path(zs1, S, T, risk_weight=w, terrain=terrain)
            lb = res.stats["lower_bound"]
            d = np.hypot(*(c[0] - np.array([S, T])).T)
            radial = float(np.hypot(*(T - S))) + w * abs((r[0] - d[0]) ** 2 - (r[0] - d[1]) ** 2) / 2
            assert radial <= lb <= min(res.cost(w), dense_graph_cost(c, r, S, T, w, zs1, 32,
                                                                     terrain)) + 1e-9
    # random zones, end points (some inside), weights: below the result and random polylines
    rng = np.random.default_rng(5)
    for trial in range(12):
        k = int(rng.integers(1, 5))
        c = rng.uniform(2, 8, (k, 2))
        r = rng.uniform(0.5, 3, k)
        zsr = ZoneSet.from_circles(c, r, rng.uniform(0.5, 2, k))
        terrain = Rectangle(0, 10, 0, 10) if trial % 2 else None
        S, T = rng.uniform(0, 10, (2, 2))
        if trial % 3 == 0:
            S, T = c[0] + rng.uniform(-0.4, 0.4, (2, 2)) * r[0]
        w = 10 ** rng.uniform(-1, 1.5)
        res = safest_path(zsr, S, T, risk_weight=w, terrain=terrain)
        lb = res.stats["lower_bound"]
        assert lb <= res.cost(w) * (1 + 1e-12)
        for _ in range(50):
            P = np.vstack([S, rng.uniform(0, 10, (int(rng.integers(0, 3)), 2)), T])
            cost = np.hypot(*np.diff(P, axis=0).T).sum() + w * path_exposure(P, zsr).total
            assert lb <= cost * (1 + 1e-12)


def test_tradeoff_is_monotone_and_bounded():
    zs = ZoneSet.from_circles([[6.0, 5.0], [10.0, 5.5], [14.0, 4.5], [10.0, 1.0]],
                              [2.0, 2.5, 2.0, 1.5])
    S, T = [0.0, 5.0], [20.0, 5.0]
    front = safest_tradeoff(zs, S, T, weights=[1e-3, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 1e3])
    assert all(f.status is CurvilinearStatus.WEIGHTED for f in front)
    L = [f.length for f in front]
    E = [f.exposure for f in front]
    assert all(a <= b + 1e-9 for a, b in zip(L, L[1:]))
    assert all(a >= b - 1e-9 for a, b in zip(E, E[1:]))
    straight = Path([Straight(S, T)])
    e_st = path_exposure(straight, zs).total
    safe = safest_path(zs, S, T)
    assert front[0].length == pytest.approx(20.0, rel=1e-6)        # w -> 0: straight
    assert front[-1].exposure <= 1e-9                                # w -> inf: zero risk
    assert front[-1].length == pytest.approx(safe.length, rel=1e-9)
    for w, f in zip([1e-3, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 1e3], front):
        assert f.cost(w) <= 20.0 + w * e_st + 1e-9
        assert f.cost(w) <= safe.length + 1e-9
        assert 20.0 <= f.stats["lower_bound"] <= f.cost(w)
    default = safest_tradeoff(zs, S, T)
    assert len(default) == 13


# ----------------------------------------------------------------------------- interface


def test_result_fields_and_status_enum():
    zs = ZoneSet([CircleZone([5, 0], 1.0, weight=2.0), CircleZone([5, 3], 1.0)])
    res = bug_path(zs, [0, 0], [10, 0.5])
    assert res.per_zone.shape == (2,)
    rep = path_exposure(res.path, zs)
    assert res.exposure == pytest.approx(rep.total, abs=1e-15)
    assert res.status == "zero-risk" and CurvilinearStatus.coerce("zero_risk") is res.status
    with pytest.raises(AttributeError):
        res.length = 1.0
    paper = bug_path(ZoneSet.from_circles([[4, 0], [5.5, 0]], [1.0, 1.0]), [0, 0], [10, 0])
    assert paper.status is CurvilinearStatus.THROUGH_ZONE
    assert paper.per_zone[1] > 0 and paper.per_zone[0] == pytest.approx(0.0, abs=1e-12)
    assert path_exposure(paper.path, paper_zones := ZoneSet.from_circles(
        [[4, 0], [5.5, 0]], [1.0, 1.0]), metric="chord").total > 0
    del paper_zones


def test_bad_input_raises_named_errors():
    zs = ZoneSet.from_circles([[5, 0]], [1.0])
    with pytest.raises(UnknownNameError, match="mode.*'paper'.*'boundary'"):
        bug_path(zs, [0, 0], [1, 1], mode="papr")
    with pytest.raises(UnknownNameError, match="turn"):
        bug_path(zs, [0, 0], [1, 1], turn="left")
    with pytest.raises(ValidationError, match="clearance must be >= 0, got -1.0"):
        bug_path(zs, [0, 0], [1, 1], clearance=-1.0)
    with pytest.raises(ValidationError, match="zones must contain only circle zones"):
        safest_path(ZoneSet([PolygonZone([[0, 0], [1, 0], [0, 1]])]), [3, 3], [4, 4])
    with pytest.raises(InfeasibleProblemError, match="goal must lie in the terrain"):
        bug_path(zs, [0, 0], [30, 0], terrain=Rectangle(0, 20, 0, 10))
    with pytest.raises(RiskoptTypeError, match="terrain must be a Rectangle"):
        safest_path(zs, [0, 0], [1, 1], terrain=(0, 20, 0, 10))
    with pytest.raises(ValidationError, match="risk_weight must be >= 0"):
        safest_path(zs, [0, 0], [1, 1], risk_weight=-2)
    with pytest.raises(ValidationError, match=r"start must be a point"):
        bug_path(zs, [0, 0, 0], [1, 1])
    with pytest.raises(ValidationError, match=r"weights\[1\] must be >= 0"):
        safest_tradeoff(zs, [0, 0], [1, 1], weights=[1.0, -1.0])


def test_index_free_baseline_gives_the_same_paths():
    rng = np.random.default_rng(11)
    c = rng.uniform(0, 40, (60, 2))
    r = rng.uniform(0.5, 2.5, 60)
    S, T = endpoints(rng, 40.0, c, r)
    zs = ZoneSet.from_circles(c, r)
    pb = cv._prepare(zs, S, T, 0.0, None)
    for mode in (cv.BugMode.PAPER, cv.BugMode.BOUNDARY):
        a = cv._bug(pb, mode, Turn.SHORTER)
        b = cv._bug(pb, mode, Turn.SHORTER, index=False)
        assert a.length == pytest.approx(b.length, rel=1e-13)


def test_benchmark_script_quick_run():
    import importlib.util
    from pathlib import Path as FsPath

    here = FsPath(__file__).resolve().parents[1] / "examples" / "benchmarks" / "bench_curvilinear.py"
    spec = importlib.util.spec_from_file_location("bench_curvilinear", here)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = mod.run(quick=True, repeats=1)
    assert rows and all({"benchmark", "size", "median_s", "baseline_s", "ratio", "target_s",
                         "met", "same_path", "exposure", "zero_risk"} <= set(row)
                        for row in rows)
    assert len(rows) == 6
    # exactness, not timing: every fast planner gives the baseline's path
    assert all(row["same_path"] for row in rows)
    for row in rows:
        assert row["exposure"] >= 0 and row["zero_risk"] == (row["exposure"] <= 1e-12)
        if row["family"] == "sparse" or row["function"] != "bug_path[paper]":
            # disjoint disks (Theorem 5), boundary following and the safest path: zero risk
            assert row["zero_risk"], row
