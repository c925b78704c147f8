"""Exact planar geometry: straight and circular-arc pieces, paths, the rectangular terrain, and the
circle math the planners need (intersections, tangents, common tangents).

Arcs are arcs: a :class:`Path` made of :class:`Straight` and :class:`Arc` pieces has an exact length
and exact exposure.  Polylines appear only when a user asks for them (:meth:`Path.sample`), and the
default sampling of an arc is *circumscribed* (it stays on or outside the arc's circle), so a path
that goes around a zone along its boundary still has zero risk once sampled.

Conventions: points are ``ndarray`` of shape ``(2,)`` in metres; angles in radians, measured
counter-clockwise from the +x axis; an arc's ``sweep`` is positive counter-clockwise.

Tangency is not a crossing: a line at distance exactly ``r`` from a centre does not enter the disk.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ._validation import as_float, as_point, as_points, positive
from .errors import GeometryError, RiskoptTypeError, ValidationError

__all__ = [
    "Straight",
    "Arc",
    "Piece",
    "Path",
    "Rectangle",
    "line_circle_intersections",
    "segment_circle_intersections",
    "circle_circle_intersections",
    "tangents_from_point",
    "common_tangents",
]

TWO_PI = 2.0 * math.pi


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _ro(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


_AVOID_TOL = 1e-12
"""Zone-aware sampling: a sub-arc entering a zone deeper than this times the scale is a crossing
(not refined), and a zone inside the arc's disk grown by it is ignored."""
_AVOID_MIN_DEV = 1e-13
"""Zone-aware sampling: sub-arcs are not bisected below this deviation times the scale."""
_AVOID_BUDGET = 20_000
"""Zone-aware sampling: most bisections per arc (a safety stop)."""


def _seg_dist(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from each point ``p[i]`` to the segment ``a[i] -> b[i]``, shape (n,)."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[:, None] * d
    return np.hypot(p[:, 0] - q[:, 0], p[:, 1] - q[:, 1])


def _avoid_zones(avoid: object, side: str):
    from .zones import as_zoneset

    if side != "outside":
        raise ValidationError("side", "must be 'outside' with avoid (inscribed chords cut into "
                              "the zone each arc goes round)", side)
    zs = as_zoneset(avoid)
    if len(zs.polygon_ids):
        raise ValidationError("avoid", "must contain only circle zones",
                              f"{len(zs.polygon_ids)} polygon zone(s)")
    return zs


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
            zs = _avoid_zones(avoid, side)
            if len(zs.radii):
                return self._sample_avoiding(dev, zs)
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

    def _sample_avoiding(self, dev: float, zs) -> np.ndarray:
        """Circumscribed polyline refined so that it enters no zone of ``zs`` the arc does not
        enter (see :meth:`Path.sample`)."""
        r, c = self.radius, self.center
        total = abs(self.sweep)
        sgn = 1.0 if self.sweep >= 0 else -1.0
        x0, y0, x1, y1 = self.bounds()
        _, ti = zs.query_boxes(np.array([[x0 - dev, y0 - dev, x1 + dev, y1 + dev]]))
        ti = ti[ti < len(zs.circle_ids)]
        if total == 0 or ti.size == 0:
            return self.sample(dev)
        cc, rc = zs.centers[ti], zs.radii[ti]
        scale = max(1.0, abs(x0), abs(y0), abs(x1), abs(y1),
                    float(np.max(np.abs(cc) + rc[:, None])))
        tol = _AVOID_TOL * scale
        rho = np.hypot(cc[:, 0] - c[0], cc[:, 1] - c[1])
        # a zone inside the arc's disk (grown by tol) cannot be entered by a circumscribed polyline
        far = rho + rc > r + tol
        cc, rc, rho = cc[far], rc[far], rho[far]
        if rc.size == 0:
            return self.sample(dev)
        phi = np.mod((np.arctan2(cc[:, 1] - c[1], cc[:, 0] - c[0]) - self.start_angle) * sgn,
                     TWO_PI)                                   # closest angle, from the start
        # split at the closest point of each nearby zone outside the disk: the polyline then lies
        # in the half-plane bounded by the tangent there, which such a zone does not enter
        gap = rho - r - rc
        split = (gap >= -tol) & (gap <= dev) & (phi > 0) & (phi < total)
        h_max = min(max(math.acos(min(1.0, 1.0 / (1.0 + dev / r))), 1e-6), math.pi / 4)
        knots = np.unique(np.concatenate([[0.0, total], phi[split]]))
        parts = [np.linspace(a, b, max(1, math.ceil((b - a) / (2 * h_max))) + 1)[:-1]
                 for a, b in zip(knots[:-1], knots[1:])]
        lo = np.concatenate(parts)
        hi = np.append(lo[1:], total)
        keep_pt = np.isin(hi, knots)                          # tent ends kept as vertices
        dev_min = _AVOID_MIN_DEV * scale
        ends = self._tent_points
        done_lo, done_hi, done_keep = [], [], []
        budget = _AVOID_BUDGET
        while lo.size:
            pa, v, pb = ends(lo, hi)
            half = 0.5 * (hi - lo)
            tent_dev = r * (1.0 / np.cos(half) - 1.0)
            ii, jj = np.meshgrid(np.arange(lo.size), np.arange(rc.size), indexing="ij")
            ii, jj = ii.ravel(), jj.ravel()
            d_tent = np.minimum(_seg_dist(pa[ii], v[ii], cc[jj]), _seg_dist(v[ii], pb[ii], cc[jj]))
            bad = d_tent < rc[jj]
            ii, jj = ii[bad], jj[bad]
            # the exact sub-arc's distance to the zone: refine only where the arc stays out
            inside = (phi[jj] >= lo[ii]) & (phi[jj] <= hi[ii])
            d_arc = np.where(inside, np.abs(rho[jj] - r),
                             np.minimum(np.hypot(*(pa[ii] - cc[jj]).T),
                                        np.hypot(*(pb[ii] - cc[jj]).T)))
            ok = (d_arc - rc[jj] >= -tol) & (tent_dev[ii] > dev_min)
            refine = np.zeros(lo.size, dtype=bool)
            refine[ii[ok]] = True
            n_ref = int(refine.sum())
            if n_ref > budget:                               # safety stop (never reached in tests)
                refine[np.flatnonzero(refine)[budget:]] = False
                n_ref = budget
            budget -= n_ref
            done_lo.append(lo[~refine])
            done_hi.append(hi[~refine])
            done_keep.append(keep_pt[~refine])
            mid = 0.5 * (lo[refine] + hi[refine])
            lo = np.concatenate([lo[refine], mid])
            hi = np.concatenate([mid, hi[refine]])
            keep_pt = np.concatenate([np.zeros(n_ref, dtype=bool), keep_pt[refine]])
        lo, hi = np.concatenate(done_lo), np.concatenate(done_hi)
        keep_pt = np.concatenate(done_keep)
        order = np.argsort(lo, kind="stable")
        lo, hi, keep_pt = lo[order], hi[order], keep_pt[order]
        _, v, pb = ends(lo, hi)
        pts = np.empty((2 * lo.size, 2))
        pts[0::2] = v
        pts[1::2] = pb
        mask = np.ones(2 * lo.size, dtype=bool)
        mask[1::2] = keep_pt
        out = np.vstack([self.start[None, :], pts[mask]])
        out[-1] = self.end
        return out

    def _tent_points(self, lo: np.ndarray, hi: np.ndarray):
        """Start point, outer vertex and end point of the circumscribed tent over each
        sub-arc ``[lo, hi]`` (angles travelled from the start)."""
        r, c = self.radius, self.center
        sgn = 1.0 if self.sweep >= 0 else -1.0
        a0 = self.start_angle + sgn * lo
        a1 = self.start_angle + sgn * hi
        am = self.start_angle + sgn * 0.5 * (lo + hi)
        rr = r / np.cos(0.5 * (hi - lo))
        pa = c + r * np.stack([np.cos(a0), np.sin(a0)], axis=1)
        pb = c + r * np.stack([np.cos(a1), np.sin(a1)], axis=1)
        v = c + rr[:, None] * np.stack([np.cos(am), np.sin(am)], axis=1)
        return pa, v, pb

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


@dataclass(frozen=True, eq=False)
class Path:
    """A continuous sequence of :class:`Straight` and :class:`Arc` pieces.

    Parameters
    ----------
    pieces : sequence of Straight or Arc
        Each piece must start where the previous one ends (within ``1e-9`` times the path's
        scale, plus 1e-12 m).  An empty path is not allowed.

    Examples
    --------
    >>> import math
    >>> p = Path([Straight([0, 0], [1, 0]), Arc([1, 1], 1.0, -math.pi / 2, math.pi / 2),
    ...           Straight([2, 1], [2, 3])])
    >>> round(p.length, 12) == round(3 + math.pi / 2, 12)
    True
    >>> p.end.tolist()
    [2.0, 3.0]
    >>> Path([Straight([0, 0], [1, 0]), Straight([2, 0], [3, 0])])
    Traceback (most recent call last):
    ...
    riskopt.errors.GeometryError: pieces[1] must start where pieces[0] ends (gap 1 m), got [2.0, 0.0]
    """

    pieces: tuple[Piece, ...]

    def __post_init__(self) -> None:
        if isinstance(self.pieces, (Straight, Arc)):
            pieces: tuple[Piece, ...] = (self.pieces,)
        else:
            try:
                pieces = tuple(self.pieces)
            except TypeError as exc:
                raise RiskoptTypeError(
                    f"pieces must be a sequence of Straight/Arc, got {self.pieces!r}") from exc
        if not pieces:
            raise GeometryError("pieces", "must contain at least one piece", [])
        for i, piece in enumerate(pieces):
            if not isinstance(piece, (Straight, Arc)):
                raise RiskoptTypeError(f"pieces[{i}] must be a Straight or an Arc, got {piece!r}")
        scale = max(1.0, max(max(abs(v) for v in pc.bounds()) for pc in pieces))
        for i in range(1, len(pieces)):
            gap = float(np.hypot(*(pieces[i].start - pieces[i - 1].end)))
            if gap > 1e-9 * scale + 1e-12:
                raise GeometryError(f"pieces[{i}]", f"must start where pieces[{i - 1}] ends "
                                    f"(gap {gap:.3g} m)", pieces[i].start.tolist())
        object.__setattr__(self, "pieces", pieces)

    @classmethod
    def from_polyline(cls, points: np.ndarray | Sequence[Sequence[float]]) -> Path:
        """A path of straight pieces through ``points`` (shape (n, 2), n >= 2).

        Examples
        --------
        >>> Path.from_polyline([[0, 0], [3, 4], [3, 5]]).length
        6.0
        """
        pts = as_points(points, "points", min_count=2)
        return cls(tuple(Straight(pts[i], pts[i + 1]) for i in range(len(pts) - 1)))

    @property
    def start(self) -> np.ndarray:
        """First point, shape (2,)."""
        return self.pieces[0].start

    @property
    def end(self) -> np.ndarray:
        """Last point, shape (2,)."""
        return self.pieces[-1].end

    @property
    def length(self) -> float:
        """Exact length (m): straight lengths plus ``radius * |sweep|`` of each arc."""
        return float(math.fsum(p.length for p in self.pieces))

    @property
    def arcs(self) -> tuple[Arc, ...]:
        """The arc pieces."""
        return tuple(p for p in self.pieces if isinstance(p, Arc))

    def __len__(self) -> int:
        return len(self.pieces)

    def __iter__(self):
        return iter(self.pieces)

    def __getitem__(self, i: int) -> Piece:
        return self.pieces[i]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Path) and self.pieces == other.pieces

    def __hash__(self) -> int:
        return hash(self.pieces)

    def reversed(self) -> Path:
        """The path run from its end to its start."""
        return Path(tuple(p.reversed() for p in reversed(self.pieces)))

    def __add__(self, other: Path) -> Path:
        return Path(self.pieces + other.pieces)

    def sample(self, max_deviation: float, *, side: str = "outside",
               avoid: object = None) -> np.ndarray:
        """A polyline within ``max_deviation`` metres of the path, shape (m, 2).

        Parameters
        ----------
        max_deviation : float, metres, > 0
            Largest distance from a point of the polyline to the path.
        side : {"outside", "inside"}, keyword-only
            How arcs are sampled (see :meth:`Arc.sample`): circumscribed (default; the polyline
            stays on or outside each arc's circle) or inscribed chords.  Straight pieces keep their
            end points exactly either way.
        avoid : ZoneSet or iterable of CircleZone, optional, keyword-only
            Zones the polyline must stay out of wherever the path itself does.  None (default):
            plain sampling.  Requires ``side="outside"``; polygon zones are refused.

        Returns
        -------
        ndarray, shape (m, 2)
            Starts at :attr:`start` and ends at :attr:`end`.

        Notes
        -----
        Without ``avoid`` the circumscribed polyline of an arc stays outside the arc's own
        circle, but its outward bulge (up to ``max_deviation``) can enter a *neighbouring* zone
        that the exact arc passes closer than ``max_deviation``.

        With ``avoid``, each arc is sampled as circumscribed "tents" (two half-edges tangent to
        the circle at the ends of a sub-arc, meeting at an outer vertex), and then:

        1. the arc is split at the point nearest to each zone outside its disk that lies within
           ``max_deviation`` of its circle, and that point is a vertex: the whole polyline then
           lies in the half-plane bounded by the tangent there, which such a zone (exactly
           tangent included) does not enter;
        2. every half-edge is tested exactly against the nearby zones (distance from the zone's
           centre to the segment below the radius; candidates from the zone set's STRtree);
           a tent that enters a zone which its exact sub-arc does not enter (by more than
           ``1e-12 * scale``) is bisected, and the halves tested again.  A tent within ``g`` of
           its sub-arc cannot enter a zone at distance ``> g`` from the sub-arc, so positive gaps
           close after ``O(log(max_deviation / gap))`` bisections, locally.

        Bisection stops when a tent deviates less than ``1e-13 * scale`` from its sub-arc
        (``scale`` = ``max(1, largest coordinate magnitude of the arc and its nearby zones)``).
        A tent still entering a zone then does so only through a zero gap with rounding noise
        (an arc ending exactly on another circle, or tangent to it), and by at most
        ``2e-12 * scale`` metres (penetration depth, the sub-arc's own tolerance plus the final
        deviation); its linear exposure is then far below 1e-20 m².  Zones inside the arc's disk
        grown by ``1e-12 * scale`` (the arc's own zone, a zone inside the clearance) are never
        entered by a circumscribed polyline and are not tested.  Parts of the path that enter a
        zone are sampled as without ``avoid``; straight pieces are exact.  A safety stop of 20000
        bisections per arc bounds the work (reached only by pathological input).

        Examples
        --------
        >>> import math
        >>> p = Path([Straight([-1, -1], [0, -1]), Arc([0, 0], 1.0, -math.pi / 2, math.pi)])
        >>> pts = p.sample(1e-3)
        >>> pts.shape[1], bool(np.all(np.hypot(*pts[1:].T) >= 1 - 1e-12))
        (2, True)

        An arc round the middle one of three zones 0.01 m apart (it keeps 0.01 m from the west
        one): the plain polyline's bulge enters the west zone, the zone-aware one does not, and
        has a vertex where the gap is narrowest.

        >>> from riskopt.zones import ZoneSet
        >>> from riskopt.exposure import path_exposure
        >>> zs = ZoneSet.from_circles([[0, 0], [2.01, 0], [-2.01, 0]], [1.0, 1.0, 1.0])
        >>> p = Path([Arc([0, 0], 1.0, -2.8, -0.68)])           # west side, clockwise
        >>> path_exposure(p.sample(0.1), zs).total > 0
        True
        >>> pts = p.sample(0.1, avoid=zs)
        >>> path_exposure(pts, zs).total
        0.0
        >>> bool(np.any(np.all(np.abs(pts - [-1.0, 0.0]) < 1e-12, axis=1)))
        True
        """
        if avoid is not None:
            avoid = _avoid_zones(avoid, side)
        chunks = [self.pieces[0].sample(max_deviation, side=side, avoid=avoid)]
        for piece in self.pieces[1:]:
            chunks.append(piece.sample(max_deviation, side=side, avoid=avoid)[1:])
        return np.vstack(chunks)

    @property
    def points(self) -> np.ndarray:
        """A polyline for plotting: deviation at most 0.1 % of the path's length, shape (m, 2)."""
        return self.sample(max(self.length, 1e-9) * 1e-3)

    def point_at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` from the start (clipped to the path)."""
        s = min(max(float(s), 0.0), self.length)
        for piece in self.pieces:
            if s <= piece.length:
                return piece.point_at(s)
            s -= piece.length
        return self.end.copy()

    def bounds(self) -> tuple[float, float, float, float]:
        """Exact bounding box (x_min, y_min, x_max, y_max)."""
        b = np.array([p.bounds() for p in self.pieces])
        return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()),
                float(b[:, 3].max()))

    def __repr__(self) -> str:
        return f"Path({len(self.pieces)} pieces, length={self.length:.6g} m)"


@dataclass(frozen=True)
class Rectangle:
    """The paper's terrain: an axis-aligned rectangle, traversed along x.

    Traversal runs from the side ``x = x_min`` to the side ``x = x_max``; the "long sides" of the
    paper are the lines ``y = y_min`` and ``y = y_max``.  A zero-height rectangle
    (``y_min == y_max``) is allowed (a corridor of width zero).

    Examples
    --------
    >>> t = Rectangle(0, 300, 0, 100)
    >>> t.width, t.height, t.area
    (300.0, 100.0, 30000.0)
    >>> t.contains([[10, 10], [400, 10]]).tolist()
    [True, False]
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self) -> None:
        for name in ("x_min", "x_max", "y_min", "y_max"):
            object.__setattr__(self, name, as_float(getattr(self, name), name))
        if not self.x_max > self.x_min:
            raise ValidationError("x_max", f"must be > x_min = {self.x_min}", self.x_max)
        if not self.y_max >= self.y_min:
            raise ValidationError("y_max", f"must be >= y_min = {self.y_min}", self.y_max)

    @property
    def width(self) -> float:
        """Extent along x (m)."""
        return self.x_max - self.x_min

    @property
    def height(self) -> float:
        """Extent along y (m)."""
        return self.y_max - self.y_min

    @property
    def area(self) -> float:
        """Area (m²)."""
        return self.width * self.height

    @property
    def center(self) -> np.ndarray:
        """Centre point, shape (2,)."""
        return np.array([(self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2])

    def contains(self, points: np.ndarray | Sequence[float], *, tol: float = 0.0) -> np.ndarray:
        """Whether each point lies in the closed rectangle (grown by ``tol``): bool (n,)."""
        p = np.asarray(points, dtype=float)
        return ((p[..., 0] >= self.x_min - tol) & (p[..., 0] <= self.x_max + tol)
                & (p[..., 1] >= self.y_min - tol) & (p[..., 1] <= self.y_max + tol))

    def as_tuple(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max)."""
        return (self.x_min, self.x_max, self.y_min, self.y_max)


# ----------------------------------------------------------------------------- circle math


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
