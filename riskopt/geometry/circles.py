"""Circle math the planners need: where lines and segments cross circles, where two circles
meet, tangents from a point and the common tangents of two circles.

Conventions (as in :mod:`riskopt.geometry`): points are ``ndarray`` of shape ``(2,)`` in metres,
angles in radians counter-clockwise from +x.  Tangency is not a crossing: a line at distance
exactly ``r`` from a centre does not enter the disk.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ..errors import GeometryError

__all__ = [
    "TWO_PI",
    "line_circle_intersections",
    "segment_circle_intersections",
    "circle_circle_intersections",
    "tangents_from_point",
    "common_tangents",
]

#: a full turn, radians
TWO_PI = 2.0 * math.pi


def _unit(angle: float) -> np.ndarray:
    """The unit vector at polar ``angle`` (radians), shape (2,)."""
    return np.array([math.cos(angle), math.sin(angle)])


def line_circle_intersections(p: Iterable[float], direction: Iterable[float],
                              centers: np.ndarray, radii: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the infinite line through ``p`` along ``direction`` crosses each circle.

    Parameters
    ----------
    p : array_like, shape (2,)
        A point of the line, m.
    direction : array_like, shape (2,)
        Its direction (any non-zero length; normalised here).
    centers : array_like, shape (k, 2)
    radii : array_like, shape (k,)

    Returns
    -------
    s_in, s_out : ndarray, shape (k,)
        Signed distances along the unit direction from ``p`` (m) where the line enters and
        leaves each open disk (``s_in < s_out``); both 0 where it does not enter.
    hit : ndarray of bool, shape (k,)
        True where the line crosses the open disk.  A tangent line (distance exactly r) is not
        a crossing.

    Examples
    --------
    >>> s0, s1, hit = line_circle_intersections([0, 0], [2, 0], [[5, 0], [5, 1]], [1, 1])
    >>> s0.tolist(), s1.tolist(), hit.tolist()
    ([4.0, 0.0], [6.0, 0.0], [True, False])
    """
    p = np.asarray(p, dtype=float)
    d = np.asarray(direction, dtype=float)
    norm = math.hypot(*d)
    if not norm > 0:
        raise GeometryError("direction", "must be a non-zero vector", d.tolist())
    u = d / norm
    c = np.atleast_2d(np.asarray(centers, dtype=float))
    r = np.atleast_1d(np.asarray(radii, dtype=float))
    rel = c - p
    s_foot = rel @ u
    h = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
    half = np.sqrt(np.clip((r - h) * (r + h), 0.0, None))
    hit = h < r
    return (np.where(hit, s_foot - half, 0.0), np.where(hit, s_foot + half, 0.0), hit)


def segment_circle_intersections(a: Iterable[float], b: Iterable[float], centers: np.ndarray,
                                 radii: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the segment ``a -> b`` runs inside each circle (vectorized over circles).

    Parameters
    ----------
    a, b : array_like, shape (2,)
        Segment end points (``a != b``).
    centers : array_like, shape (k, 2)
    radii : array_like, shape (k,)

    Returns
    -------
    t_in, t_out : ndarray, shape (k,)
        Parameters in [0, 1] along the segment (``a + t (b - a)``) of the part inside the open
        disk; both 0 where the segment does not enter.
    hit : ndarray of bool, shape (k,)
        True where the segment runs through the open disk for a positive length.  A tangent
        segment (distance exactly r) is not a hit.

    Examples
    --------
    >>> t0, t1, hit = segment_circle_intersections([-2, 0], [2, 0], [[0, 0], [0, 1]], [1, 1])
    >>> t0.tolist(), t1.tolist(), hit.tolist()
    ([0.25, 0.0], [0.75, 0.0], [True, False])
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    length = math.hypot(*(b - a))
    if length == 0:
        raise GeometryError("b", "must differ from a (zero-length segment)", b.tolist())
    l0, l1, on_line = line_circle_intersections(a, b - a, centers, radii)
    s0 = np.clip(l0, 0.0, length)
    s1 = np.clip(l1, 0.0, length)
    hit = on_line & (s1 > s0)
    t0 = np.where(hit, s0 / length, 0.0)
    t1 = np.where(hit, s1 / length, 0.0)
    return t0, t1, hit


def circle_circle_intersections(c1: Iterable[float], r1: float, c2: Iterable[float],
                                r2: float) -> np.ndarray:
    """Intersection points of two circles, shape (m, 2) with m in {0, 1, 2}.

    Tangent circles give one point; identical or concentric circles give none.  The two points
    are ordered counter-clockwise as seen from ``c1`` (the first is to the right of ``c1 -> c2``).

    Examples
    --------
    >>> circle_circle_intersections([0, 0], 1, [1, 0], 1).round(6).tolist()
    [[0.5, -0.866025], [0.5, 0.866025]]
    >>> circle_circle_intersections([0, 0], 1, [2, 0], 1).tolist()
    [[1.0, 0.0]]
    >>> circle_circle_intersections([0, 0], 1, [5, 0], 1).shape
    (0, 2)
    """
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    dv = c2 - c1
    d = math.hypot(*dv)
    if d == 0 or d > r1 + r2 or d < abs(r1 - r2):
        return np.zeros((0, 2))
    x = (d * d + r1 * r1 - r2 * r2) / (2 * d)
    y2 = r1 * r1 - x * x
    u = dv / d
    n = np.array([-u[1], u[0]])
    base = c1 + x * u
    if y2 <= 0 or d == r1 + r2 or d == abs(r1 - r2):
        return base[None, :]
    y = math.sqrt(y2)
    return np.vstack([base - y * n, base + y * n])


def tangents_from_point(p: Iterable[float], center: Iterable[float], radius: float) -> np.ndarray:
    """Tangent points on a circle seen from ``p``, shape (m, 2), m in {0, 1, 2}.

    None when ``p`` is inside the circle; one (``p`` itself) when ``p`` is on it.  With two, the
    first lies clockwise and the second counter-clockwise (as seen from the centre) of the ray
    from the centre towards ``p``.

    Examples
    --------
    >>> tangents_from_point([2, 0], [0, 0], 1).round(6).tolist()
    [[0.5, -0.866025], [0.5, 0.866025]]
    """
    p = np.asarray(p, dtype=float)
    c = np.asarray(center, dtype=float)
    dv = p - c
    d = math.hypot(*dv)
    if d < radius:
        return np.zeros((0, 2))
    if d == radius:
        return p[None, :].copy()
    base = math.atan2(dv[1], dv[0])
    alpha = math.acos(radius / d)
    return np.vstack([c + radius * _unit(base - alpha), c + radius * _unit(base + alpha)])


def common_tangents(c1: Iterable[float], r1: float, c2: Iterable[float],
                    r2: float) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """The common tangent segments of two circles.

    Returns
    -------
    list of (p1, p2, kind)
        ``p1`` on circle 1, ``p2`` on circle 2, ``kind`` is ``"outer"`` (both circles on the
        same side of the line) or ``"inner"`` (the line separates them).  Up to four: two outer
        when neither circle contains the other, two inner when the disks are disjoint; touching
        circles share a degenerate tangent (``p1 == p2``), which is omitted.

    Examples
    --------
    >>> tans = common_tangents([0, 0], 1, [4, 0], 1)
    >>> sorted(k for _, _, k in tans)
    ['inner', 'inner', 'outer', 'outer']
    >>> [(p1.round(6).tolist(), p2.round(6).tolist()) for p1, p2, k in tans if k == "outer"]
    [([0.0, -1.0], [4.0, -1.0]), ([0.0, 1.0], [4.0, 1.0])]
    """
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    dv = c2 - c1
    d = math.hypot(*dv)
    out: list[tuple[np.ndarray, np.ndarray, str]] = []
    if d == 0:
        return out
    base = math.atan2(dv[1], dv[0])
    # outer: normal n with n.(c2-c1) = r1 - r2 ; tangent points c_i + r_i n
    if d > abs(r1 - r2):
        alpha = math.acos((r1 - r2) / d)
        for sgn in (-1.0, 1.0):
            n = _unit(base + sgn * alpha)
            out.append((c1 + r1 * n, c2 + r2 * n, "outer"))
    # inner: n.(c2-c1) = r1 + r2 ; points c1 + r1 n, c2 - r2 n
    if d > r1 + r2:
        alpha = math.acos((r1 + r2) / d)
        for sgn in (-1.0, 1.0):
            n = _unit(base + sgn * alpha)
            out.append((c1 + r1 * n, c2 - r2 * n, "inner"))
    return out
