"""A :class:`Path`: a continuous sequence of exact :class:`~riskopt.geometry.Straight` and
:class:`~riskopt.geometry.Arc` pieces, with its exact length and its (zone-aware) sampling.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validation import as_points
from ..errors import GeometryError, RiskoptTypeError
from .avoid import avoid_zones
from .pieces import Arc, Piece, Straight

__all__ = ["Path"]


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
            avoid = avoid_zones(avoid, side)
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
