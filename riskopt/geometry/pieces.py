"""The exact pieces of a path: :class:`Straight` segments and circular :class:`Arc` s.

Each piece knows its exact length, points at an arc length, its bounding box, and how to sample
itself as a polyline; an arc's default polyline is *circumscribed* (on or outside its circle),
and with ``avoid`` it also stays out of the zones the arc avoids (:mod:`riskopt.geometry.avoid`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_float, as_point, positive
from ..errors import ValidationError
from .avoid import avoid_zones, sample_arc_avoiding
from .circles import TWO_PI, _unit

__all__ = ["Straight", "Arc", "Piece"]


@dataclass(frozen=True, eq=False)
class Straight:
    """A straight piece from ``a`` to ``b``.

    Parameters
    ----------
    a, b : array_like, shape (2,), metres
        Start and end points (finite).  ``a == b`` is allowed (a zero-length piece).

    Examples
    --------
    >>> s = Straight([0, 0], [3, 4])
    >>> s.length
    5.0
    >>> s.point_at(2.5).tolist()
    [1.5, 2.0]
    """

    a: np.ndarray
    b: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", as_point(self.a, "a"))
        object.__setattr__(self, "b", as_point(self.b, "b"))

    @property
    def start(self) -> np.ndarray:
        """Start point, shape (2,)."""
        return self.a

    @property
    def end(self) -> np.ndarray:
        """End point, shape (2,)."""
        return self.b

    @property
    def length(self) -> float:
        """Exact length (m)."""
        return float(math.hypot(*(self.b - self.a)))

    @property
    def direction(self) -> np.ndarray:
        """Unit direction, shape (2,) (``[1, 0]`` for a zero-length piece)."""
        d = self.b - self.a
        n = math.hypot(*d)
        return d / n if n > 0 else np.array([1.0, 0.0])

    def point_at(self, s: float | np.ndarray) -> np.ndarray:
        """Point(s) at arc length ``s`` from the start: shape (2,) or (m, 2)."""
        s = np.asarray(s, dtype=float)
        return self.a + s[..., None] * self.direction

    def reversed(self) -> Straight:
        """The same piece run backwards."""
        return Straight(self.b, self.a)

    def sample(self, max_deviation: float = 0.0, *, side: str = "outside",
               avoid: object = None) -> np.ndarray:
        """The two end points, shape (2, 2): a straight piece is its own polyline (``side`` and
        ``avoid`` change nothing: the polyline is the exact piece)."""
        return np.vstack([self.a, self.b])

    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the piece."""
        return (min(self.a[0], self.b[0]), min(self.a[1], self.b[1]),
                max(self.a[0], self.b[0]), max(self.a[1], self.b[1]))

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Straight) and np.array_equal(self.a, other.a)
                and np.array_equal(self.b, other.b))

    def __hash__(self) -> int:
        return hash((tuple(self.a), tuple(self.b)))

    def __repr__(self) -> str:
        return f"Straight(a={self.a.tolist()}, b={self.b.tolist()})"

@dataclass(frozen=True, eq=False)
class Arc:
    """A circular arc of ``radius`` about ``center`` from ``start_angle`` through ``sweep``.

    Parameters
    ----------
    center : array_like, shape (2,), metres
    radius : float, metres, > 0
    start_angle : float, radians
        Angle of the start point, counter-clockwise from +x.
    sweep : float, radians
        Signed angle travelled: > 0 counter-clockwise, < 0 clockwise, ``|sweep| <= 2 pi``.

    Examples
    --------
    >>> import math
    >>> arc = Arc([0, 0], 2.0, 0.0, math.pi / 2)
    >>> round(arc.length, 12) == round(math.pi, 12)
    True
    >>> arc.end.round(12).tolist()
    [0.0, 2.0]
    >>> Arc([0, 0], 1.0, 0.0, -math.pi).is_clockwise
    True
    """

    center: np.ndarray
    radius: float
    start_angle: float
    sweep: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, "center"))
        object.__setattr__(self, "radius", positive(self.radius, "radius"))
        object.__setattr__(self, "start_angle", as_float(self.start_angle, "start_angle"))
        sweep = as_float(self.sweep, "sweep")
        if abs(sweep) > TWO_PI * (1 + 1e-12):
            raise ValidationError("sweep", "must satisfy |sweep| <= 2*pi", sweep)
        object.__setattr__(self, "sweep", sweep)

    @property
    def end_angle(self) -> float:
        """``start_angle + sweep`` (radians)."""
        return self.start_angle + self.sweep

    @property
    def is_clockwise(self) -> bool:
        """True when the arc runs clockwise (``sweep < 0``)."""
        return self.sweep < 0

    @property
    def start(self) -> np.ndarray:
        """Start point, shape (2,)."""
        return self.center + self.radius * _unit(self.start_angle)

    @property
    def end(self) -> np.ndarray:
        """End point, shape (2,)."""
        return self.center + self.radius * _unit(self.end_angle)

    @property
    def length(self) -> float:
        """Exact length ``radius * |sweep|`` (m)."""
        return self.radius * abs(self.sweep)

    def angle_at(self, s: float | np.ndarray) -> np.ndarray:
        """Polar angle (radians) at arc length ``s`` from the start."""
        return self.start_angle + np.sign(self.sweep) * np.asarray(s, dtype=float) / self.radius

    def point_at(self, s: float | np.ndarray) -> np.ndarray:
        """Point(s) at arc length ``s`` from the start: shape (2,) or (m, 2)."""
        ang = self.angle_at(s)
        return self.center + self.radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)

    def reversed(self) -> Arc:
        """The same arc run backwards."""
        return Arc(self.center, self.radius, self.end_angle, -self.sweep)

    def sample(self, max_deviation: float, *, side: str = "outside",
               avoid: object = None) -> np.ndarray:
        """A polyline within ``max_deviation`` metres of the arc, shape (m, 2).

        Parameters
        ----------
        max_deviation : float, metres, > 0
            Largest distance between the polyline and the arc.
        side : {"outside", "inside"}, keyword-only
            ``"outside"`` (default): circumscribed — every point of the polyline is at distance
            ``>= radius`` from the centre (its edges are tangent to the circle), so a path that
            skirts a zone along its boundary keeps zero risk.  ``"inside"``: inscribed chords
            (vertices on the circle).
        avoid : ZoneSet or iterable of CircleZone, optional, keyword-only
            Zones the polyline must not enter where the arc itself does not: see
            :meth:`Path.sample` (requires ``side="outside"``).

        Examples
        --------
        >>> import math
        >>> arc = Arc([0, 0], 1.0, 0.0, math.pi)
        >>> pts = arc.sample(0.01)
        >>> bool(np.all(np.hypot(*pts.T) >= 1.0 - 1e-12))
        True
        >>> pts[0].round(12).tolist(), pts[-1].round(12).tolist()
        ([1.0, 0.0], [-1.0, 0.0])
        """
        dev = positive(max_deviation, "max_deviation")
        r = self.radius
        if side not in ("outside", "inside"):
            raise ValidationError("side", "must be 'outside' or 'inside'", side)
        if avoid is not None:
            zs = avoid_zones(avoid, side)
            if len(zs.radii):
                return sample_arc_avoiding(self, dev, zs)
        # chord half-angle h: outside deviation r (1/cos h - 1), inside r (1 - cos h)
        if side == "outside":
            h = math.acos(min(1.0, 1.0 / (1.0 + dev / r)))
        else:
            h = math.acos(max(-1.0, 1.0 - dev / r))
        h = min(max(h, 1e-6), math.pi / 4)
        n = max(1, math.ceil(abs(self.sweep) / (2 * h)))
        step = self.sweep / n
        if side == "inside":
            ang = self.start_angle + step * np.arange(n + 1)
            return self.center + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        # vertices at the intersections of tangents at the sub-arc ends
        mid = self.start_angle + step * (np.arange(n) + 0.5)
        rr = r / math.cos(step / 2)
        verts = self.center + rr * np.stack([np.cos(mid), np.sin(mid)], axis=1)
        return np.vstack([self.start, verts, self.end])

    def contains_angle(self, angle: np.ndarray) -> np.ndarray:
        """Whether the polar angle(s) lie on the arc (inclusive)."""
        rel = self.relative_angle(angle)
        return rel <= abs(self.sweep) + 1e-15

    def relative_angle(self, angle: np.ndarray) -> np.ndarray:
        """Angle travelled from the start to reach ``angle``, in [0, 2 pi)."""
        d = (np.asarray(angle, dtype=float) - self.start_angle) * (1.0 if self.sweep >= 0 else -1.0)
        return np.mod(d, TWO_PI)

    def bounds(self) -> tuple[float, float, float, float]:
        """Exact bounding box (x_min, y_min, x_max, y_max)."""
        pts = [self.start, self.end]
        for k in range(4):
            ang = k * math.pi / 2
            if self.contains_angle(ang):
                pts.append(self.center + self.radius * _unit(ang))
        arr = np.array(pts)
        return (float(arr[:, 0].min()), float(arr[:, 1].min()),
                float(arr[:, 0].max()), float(arr[:, 1].max()))

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Arc) and np.array_equal(self.center, other.center)
                and self.radius == other.radius and self.start_angle == other.start_angle
                and self.sweep == other.sweep)

    def __hash__(self) -> int:
        return hash((tuple(self.center), self.radius, self.start_angle, self.sweep))

    def __repr__(self) -> str:
        return (f"Arc(center={self.center.tolist()}, radius={self.radius!r}, "
                f"start_angle={self.start_angle!r}, sweep={self.sweep!r})")


Piece = Straight | Arc
