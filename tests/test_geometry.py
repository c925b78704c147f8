"""Geometry: exact lengths, sampling sides, circle math at tangency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from riskopt.errors import GeometryError, RiskoptTypeError, ValidationError
from riskopt.geometry import (
    Arc,
    Path,
    Rectangle,
    Straight,
    circle_circle_intersections,
    common_tangents,
    segment_circle_intersections,
    tangents_from_point,
)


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
