"""Geometry: exact lengths, sampling sides, circle math at tangency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from riskopt.errors import GeometryError, RiskoptTypeError, ValidationError
from riskopt.exposure import path_exposure
from riskopt.geometry import (
    Arc,
    Path,
    Rectangle,
    Straight,
    circle_circle_intersections,
    common_tangents,
    line_circle_intersections,
    segment_circle_intersections,
    tangents_from_point,
)
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

from .oracles import dist_to_path


def test_path_length_and_continuity():
    arc = Arc([1, 1], 1.0, -math.pi / 2, math.pi / 2)
    p = Path([Straight([0, 0], [1, 0]), arc, Straight([2, 1], [2, 5])])
    assert p.length == pytest.approx(5 + math.pi / 2, rel=1e-15)
    assert p.point_at(1 + math.pi / 4).tolist() == pytest.approx(
        [1 + math.sqrt(0.5), 1 - math.sqrt(0.5)])
    with pytest.raises(GeometryError, match=r"pieces\[1\] must start where pieces\[0\] ends"):
        Path([Straight([0, 0], [1, 0]), Straight([1, 0.1], [2, 0])])
    with pytest.raises(GeometryError):
        Path([])
    with pytest.raises(RiskoptTypeError):
        Path([Straight([0, 0], [1, 0]), "arc"])
    assert p.reversed().reversed() == p
    assert p.reversed().length == pytest.approx(p.length, rel=1e-15)


def test_bad_coordinates_raise():
    with pytest.raises(ValidationError, match="finite"):
        Straight([0, np.nan], [1, 1])
    with pytest.raises(ValidationError, match="finite"):
        Arc([np.inf, 0], 1.0, 0.0, 1.0)
    with pytest.raises(ValidationError, match="radius must be > 0"):
        Arc([0, 0], 0.0, 0.0, 1.0)
    with pytest.raises(ValidationError, match="sweep"):
        Arc([0, 0], 1.0, 0.0, 7.0)
    with pytest.raises(ValidationError, match="x_max must be > x_min"):
        Rectangle(1, 0, 0, 1)


@settings(max_examples=60, deadline=None)
@given(r=st.floats(0.1, 100), start=st.floats(-7, 7), sweep=st.floats(-6.28, 6.28),
       dev=st.floats(1e-4, 0.5))
def test_arc_sampling_sides(r, start, sweep, dev):
    arc = Arc([1.0, -2.0], r, start, sweep)
    dev = dev * r
    out = arc.sample(dev, side="outside")
    dist = np.hypot(*(out - arc.center).T)
    assert np.all(dist >= r * (1 - 1e-12))
    assert np.all(dist <= r + dev * (1 + 1e-9))
    # every edge stays outside the circle too: its closest point to the centre
    a, b = out[:-1], out[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", arc.center - a, d) / np.maximum(
        np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
    closest = a + t[:, None] * d
    assert np.all(np.hypot(*(closest - arc.center).T) >= r * (1 - 1e-12))
    np.testing.assert_allclose(out[0], arc.start, atol=1e-9 * r)
    np.testing.assert_allclose(out[-1], arc.end, atol=1e-9 * r)
    ins = arc.sample(dev, side="inside")
    np.testing.assert_allclose(np.hypot(*(ins - arc.center).T), r, rtol=1e-12)


def test_segment_circle_tangency_is_not_a_crossing():
    t0, t1, hit = segment_circle_intersections([-5, 1], [5, 1], [[0, 0]], [1.0])
    assert not hit[0]
    t0, t1, hit = segment_circle_intersections([-5, 0], [5, 0], [[0, 0]], [1.0])
    assert hit[0] and t0[0] == pytest.approx(0.4) and t1[0] == pytest.approx(0.6)
    # segment ending inside the disk
    t0, t1, hit = segment_circle_intersections([-5, 0], [0, 0], [[0, 0]], [1.0])
    assert hit[0] and t1[0] == 1.0


@settings(max_examples=60, deadline=None)
@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(0, 2 * math.pi),
       st.floats(-5, 5), st.floats(-5, 5), st.floats(0.1, 4))
def test_line_circle_points_lie_on_both_and_the_segment_agrees(px, py, theta, cx, cy, r):
    u = np.array([math.cos(theta), math.sin(theta)])
    s0, s1, hit = line_circle_intersections([px, py], 3.0 * u, [[cx, cy]], [r])
    h = abs((cx - px) * u[1] - (cy - py) * u[0])          # distance from the centre to the line
    assert bool(hit[0]) == (h < r)
    if hit[0]:
        for s in (s0[0], s1[0]):                            # on the line and on the circle
            q = np.array([px, py]) + s * u
            assert math.hypot(q[0] - cx, q[1] - cy) == pytest.approx(r, rel=1e-9, abs=1e-9)
        assert s0[0] <= s1[0]
        # the segment between two far points of the line sees the same crossing
        a, b = np.array([px, py]) - 50 * u, np.array([px, py]) + 50 * u
        t0, t1, seg_hit = segment_circle_intersections(a, b, [[cx, cy]], [r])
        if s1[0] - s0[0] > 0:
            assert seg_hit[0]
            assert 100 * t0[0] - 50 == pytest.approx(s0[0], abs=1e-9)
            assert 100 * t1[0] - 50 == pytest.approx(s1[0], abs=1e-9)


def test_line_circle_tangency_and_bad_direction():
    _, _, hit = line_circle_intersections([0, 1], [1, 0], [[0, 0], [0, 0.5]], [1.0, 1.0])
    assert hit.tolist() == [False, True]                    # tangent: not a crossing
    with pytest.raises(GeometryError, match="direction must be a non-zero vector"):
        line_circle_intersections([0, 0], [0, 0], [[0, 0]], [1.0])


def test_circle_circle_cases():
    pts = circle_circle_intersections([0, 0], 2, [3, 0], 2)
    assert pts.shape == (2, 2)
    np.testing.assert_allclose(np.hypot(*pts.T), 2)
    np.testing.assert_allclose(np.hypot(*(pts - [3, 0]).T), 2)
    assert circle_circle_intersections([0, 0], 1, [0, 0], 1).shape == (0, 2)   # identical
    assert circle_circle_intersections([0, 0], 3, [0.5, 0], 1).shape == (0, 2)  # nested
    assert circle_circle_intersections([0, 0], 2, [1, 0], 1).shape == (1, 2)    # internal tangency


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-10, 10), y=st.floats(-10, 10), r=st.floats(0.1, 5))
def test_tangents_from_point_are_tangent(x, y, r):
    p = np.array([x, y])
    c = np.array([0.5, -0.3])
    tans = tangents_from_point(p, c, r)
    d = math.hypot(*(p - c))
    if d < r:
        assert tans.shape == (0, 2)
        return
    for t in tans:
        assert math.hypot(*(t - c)) == pytest.approx(r, rel=1e-12)
        if d > r * (1 + 1e-9):
            assert np.dot(t - c, p - t) == pytest.approx(0, abs=1e-9 * d * r)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-10, 10), y=st.floats(-10, 10), r1=st.floats(0.1, 4), r2=st.floats(0.1, 4))
def test_common_tangents_touch_both_circles(x, y, r1, r2):
    c1, c2 = np.array([0.0, 0.0]), np.array([x, y])
    d = math.hypot(x, y)
    tans = common_tangents(c1, r1, c2, r2)
    expected = (2 if d > abs(r1 - r2) else 0) + (2 if d > r1 + r2 else 0)
    assert len(tans) == expected
    for p1, p2, kind in tans:
        assert math.hypot(*(p1 - c1)) == pytest.approx(r1, rel=1e-9)
        assert math.hypot(*(p2 - c2)) == pytest.approx(r2, rel=1e-9)
        u = p2 - p1
        n = np.hypot(*u)
        if n < 1e-9:
            continue
        # the line is perpendicular to both radii
        assert abs(np.dot(u, p1 - c1)) <= 1e-7 * n * r1
        assert abs(np.dot(u, p2 - c2)) <= 1e-7 * n * r2
        side1 = u[0] * (c1 - p1)[1] - u[1] * (c1 - p1)[0]
        side2 = u[0] * (c2 - p1)[1] - u[1] * (c2 - p1)[0]
        assert (side1 * side2 > 0) == (kind == "outer")


def test_rectangle_zero_height_and_contains():
    t = Rectangle(0, 10, 2, 2)
    assert t.height == 0 and t.area == 0
    assert t.contains([5, 2]) and not t.contains([5, 2.1])


# ----------------------------------------------------------------------------- zone-aware sampling


def max_penetration(pts, c, r):
    """Largest depth by which a polyline segment enters a disk (<= 0: none enters)."""
    a, b = pts[:-1], pts[1:]
    d = b - a
    out = -np.inf
    for cc, rr in zip(c, r):
        t = np.clip(np.einsum("ij,ij->i", cc - a, d) / np.maximum(np.einsum("ij,ij->i", d, d),
                                                                  1e-300), 0, 1)
        out = max(out, float((rr - np.hypot(*(a + t[:, None] * d - cc).T)).max()))
    return out


def test_sample_avoid_counterexample_three_zones():
    zs = ZoneSet.from_circles([[0, 0], [2.01, 0], [-2.01, 0]], [1.0, 1.0, 1.0])
    S, T = np.array([0.0, -3.0]), np.array([0.0, 3.0])
    # the shortest path round the middle zone, west side: tangent, arc, tangent
    alpha = math.acos(1 / 3)
    a0 = -math.pi / 2 - alpha
    arc = Arc([0, 0], 1.0, a0, -(math.pi - 2 * alpha))
    p = Path([Straight(S, arc.start), arc, Straight(arc.end, T)])
    assert path_exposure(p, zs).total == 0.0
    assert path_exposure(p.sample(0.1), zs).total > 1e-3          # the plain bulge enters
    for dev in (0.5, 0.1, 0.01, 1e-4):
        pts = p.sample(dev, avoid=zs)
        assert path_exposure(pts, zs).total <= 1e-20
        assert max_penetration(pts, zs.centers, zs.radii) <= 1e-15
        assert dist_to_path(pts, p).max() <= dev * (1 + 1e-9)
        np.testing.assert_array_equal(pts[0], S)
        np.testing.assert_array_equal(pts[-1], T)
        if dev > 0.01:   # the bulge could reach the west zone: a vertex where the gap is narrowest
            assert np.min(np.hypot(*(pts - [-1.0, 0.0]).T)) < 1e-12


def test_sample_avoid_none_or_no_zones_is_plain_sampling():
    arc = Arc([1.0, 2.0], 1.5, 0.3, -2.0)
    p = Path([Straight([0, 0], arc.start), arc])
    far = ZoneSet.from_circles([[50.0, 50.0]], [1.0])
    for dev in (0.3, 1e-3):
        plain = p.sample(dev)
        np.testing.assert_array_equal(p.sample(dev, avoid=None), plain)
        np.testing.assert_array_equal(p.sample(dev, avoid=ZoneSet([])), plain)
        np.testing.assert_array_equal(p.sample(dev, avoid=far), plain)
        np.testing.assert_array_equal(p.sample(dev, avoid=[CircleZone([50, 50], 1.0)]), plain)
    with pytest.raises(ValidationError, match="side must be 'outside' with avoid"):
        p.sample(0.1, side="inside", avoid=far)
    with pytest.raises(ValidationError, match="avoid must contain only circle zones"):
        p.sample(0.1, avoid=[PolygonZone([[0, 0], [1, 0], [0, 1]])])


@pytest.mark.parametrize("gap", [0.0, 1e-15, 1e-9, 1e-3])
def test_sample_avoid_tangent_and_near_tangent_neighbours(gap):
    """A neighbour touching (or nearly) the arc inside its span, at an end, or crossing its
    circle beyond its end (a vertex of the union): no sampled segment enters it."""
    rng = np.random.default_rng(int(gap * 1e15) % 1000)
    for _ in range(40):
        r = 10 ** rng.uniform(-1, 1)
        start = rng.uniform(-math.pi, math.pi)
        sweep = rng.choice([-1, 1]) * rng.uniform(0.2, 2 * math.pi - 0.2)
        arc = Arc(rng.uniform(-5, 5, 2), r, start, sweep)
        rj = 10 ** rng.uniform(-1, 1)
        where = rng.uniform(0, 1) if rng.uniform() < 0.6 else float(rng.choice([0.0, 1.0]))
        ang = start + sweep * where
        u = np.array([math.cos(ang), math.sin(ang)])
        zones = [(arc.center + u * (r + rj + gap), rj)]
        # a zone crossing the circle beyond the arc's end, with the end on its boundary
        beyond = arc.end_angle + np.sign(sweep) * 0.3
        v = np.array([math.cos(beyond), math.sin(beyond)])
        cj = arc.center + v * (r + 0.5 * rj)
        zones.append((cj, float(np.hypot(*(cj - arc.end)))))
        c = np.array([z[0] for z in zones])
        rr = np.array([z[1] for z in zones])
        zs = ZoneSet.from_circles(c, rr)
        p = Path([arc])
        if path_exposure(p, zs).total > 0:
            continue
        for dev in (0.3 * r, 1e-2 * r, 1e-4 * r):
            pts = p.sample(dev, avoid=zs)
            scale = max(1.0, float(np.abs(c).max() + rr.max()), float(np.abs(pts).max()))
            assert max_penetration(pts, c, rr) <= 2e-12 * scale
            assert path_exposure(pts, zs).total <= 1e-12
            assert dist_to_path(pts, p).max() <= dev * (1 + 1e-9)
            assert len(pts) <= len(p.sample(dev)) + 200


def test_sample_avoid_leaves_crossings_alone_and_terminates():
    """Where the arc itself runs through a zone, nothing can be done: sampled as usual."""
    arc = Arc([0.0, 0.0], 2.0, 0.0, math.pi)
    zs = ZoneSet.from_circles([[0.0, 2.0], [0.0, 0.0]], [0.5, 2.0])   # crossed; its own zone
    plain = Path([arc]).sample(1e-3)
    pts = Path([arc]).sample(1e-3, avoid=zs)
    assert len(pts) <= len(plain) + 4
    assert path_exposure(pts, zs).total == pytest.approx(path_exposure(Path([arc]), zs).total,
                                                         rel=1e-3)


@settings(max_examples=60, deadline=None)
@given(r=st.floats(0.1, 10), start=st.floats(-4, 4), sweep=st.floats(-6.2, 6.2),
       dev=st.floats(1e-4, 0.5), seed=st.integers(0, 2**31))
def test_sample_avoid_random_zones_outside_the_arc(r, start, sweep, dev, seed):
    arc = Arc([0.5, -0.5], r, start, sweep)
    rng = np.random.default_rng(seed)
    c = arc.center + rng.uniform(-3 * r, 3 * r, (12, 2))
    rho = np.hypot(*(c - arc.center).T)
    # radii so that each zone stays outside the arc's circle, some tangent, some with a gap
    rr = np.clip(rho - r, 0.0, None) * rng.choice([1.0, 1 - 1e-9, 0.9, 0.5], 12)
    keep = rr > 1e-3 * r
    zs = ZoneSet.from_circles(c[keep], rr[keep]) if keep.any() else ZoneSet([])
    dev = dev * r
    pts = Path([arc]).sample(dev, avoid=zs)
    if keep.any():
        scale = max(1.0, float(np.abs(c).max() + rr.max()) + r)
        assert max_penetration(pts, c[keep], rr[keep]) <= 2e-12 * scale
    assert path_exposure(pts, zs).total <= 1e-12
    assert dist_to_path(pts, Path([arc])).max() <= dev * (1 + 1e-9)
