"""The corridor: path primitives and the convex polygons each Bézier piece is kept in.

The path is read into primitives (:class:`_Prim`: a straight or an arc with local arc
length); each Bézier piece gets a convex polygon inside the tube of radius ``corridor`` about
its stretch of path (:func:`_faces` about one primitive, :func:`_chord_faces` about a stretch
spanning several), and the polygons of all pieces form the :class:`Corridor` of the result
(see :mod:`riskopt.trajopt.smoothing`, *Corridor*).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import GeometryError, RiskoptTypeError, ValidationError
from ...geometry import Arc, Path, Straight

__all__ = ["Corridor"]


@dataclass(frozen=True)
class _Prim:
    """A straight (``center`` None) or an arc of the input path, with local arc length s."""

    a: np.ndarray            # start point
    length: float
    direction: np.ndarray | None = None    # straight
    center: np.ndarray | None = None       # arc
    radius: float = 0.0
    start_angle: float = 0.0
    sign: float = 1.0

    @property
    def is_arc(self) -> bool:
        return self.center is not None

    def point(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if not self.is_arc:
            return self.a + s[..., None] * self.direction
        ang = self.start_angle + self.sign * s / self.radius
        return self.center + self.radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)

    def tangent(self, s: float) -> np.ndarray:
        if not self.is_arc:
            return self.direction
        ang = self.start_angle + self.sign * s / self.radius
        return self.sign * np.array([-math.sin(ang), math.cos(ang)])

    def distance(self, pts: np.ndarray) -> np.ndarray:
        """Exact distance (n,) from points (n, 2) to the primitive."""
        if not self.is_arc:
            d = pts - self.a
            s = np.clip(d @ self.direction, 0.0, self.length)
            return np.linalg.norm(d - s[:, None] * self.direction, axis=1)
        d = pts - self.center
        rho = np.linalg.norm(d, axis=1)
        ang = np.arctan2(d[:, 1], d[:, 0])
        sweep = self.length / self.radius
        rel = np.mod(self.sign * (ang - self.start_angle), 2 * math.pi)
        on = rel <= sweep
        ends = np.minimum(np.linalg.norm(pts - self.point(0.0), axis=1),
                          np.linalg.norm(pts - self.point(self.length), axis=1))
        return np.where(on, np.abs(rho - self.radius), ends)


def _as_path(path: Any) -> Path:
    if isinstance(path, Path):
        return path
    if isinstance(path, (Straight, Arc)):
        return Path((path,))
    if isinstance(path, (list, tuple, np.ndarray)):
        try:
            pts = np.array(path, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RiskoptTypeError("path must be a Path, a Straight/Arc piece or a polyline "
                                   "array of shape (n, 2)") from exc
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValidationError("path", "must be a polyline of shape (n, 2) with n >= 2, m",
                                  f"shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValidationError("path", "must contain only finite coordinates", "NaN or inf")
        return Path.from_polyline(pts)
    raise RiskoptTypeError(f"path must be a Path, a Straight/Arc piece or a polyline array of "
                           f"shape (n, 2), got {type(path).__name__}")


def _primitives(path: Path) -> list[_Prim]:
    scale = max(1.0, max(abs(v) for v in path.bounds()))
    tol = 1e-9 * scale
    prims: list[_Prim] = []
    for piece in path.pieces:
        if piece.length <= tol:
            continue
        if isinstance(piece, Straight):
            prims.append(_Prim(a=piece.a.copy(), length=piece.length,
                               direction=piece.direction.copy()))
        else:
            prims.append(_Prim(a=piece.start.copy(), length=piece.length,
                               center=piece.center.copy(), radius=float(piece.radius),
                               start_angle=float(piece.start_angle),
                               sign=1.0 if piece.sweep >= 0 else -1.0))
    if not prims:
        raise GeometryError("path", "must have a positive length (m)", float(path.length))
    return prims


def _turn_angle(u: np.ndarray, v: np.ndarray) -> float:
    return float(math.atan2(abs(u[0] * v[1] - u[1] * v[0]), float(u @ v)))


@dataclass(frozen=True, eq=False)
class Corridor:
    """The convex polygons the control points of each Bézier piece are constrained to.

    Polygon ``j`` is ``{x : normals[j, f] · x <= offsets[j, f]}`` over its faces
    ``f < counts[j]`` (further rows are padding: zero normal, zero offset).  Every polygon lies
    inside the tube of radius ``width`` about the input path (module docstring), faces bounding
    the tube already pulled in by ``margin``.

    Attributes
    ----------
    width : float
        The corridor (m).
    margin : float
        How far the tube faces were pulled in, m.
    normals : ndarray, shape (m, f, 2)
    offsets : ndarray, shape (m, f), m
    counts : ndarray of int, shape (m,)
    kinds : ndarray of int, shape (m, f)
        0 a tube face, 1 the start gate, 2 the end gate, -1 padding.
    reference : ndarray, shape (m, 8, 2)
        Reference control points: the path's points at equal arc-length fractions ``i/7`` of
        each piece's stretch of path, m (the QP's variables are offsets from them, and the
        tie-breaker term pulls towards their Bézier curve).
    headings : ndarray, shape (m,)
        Direction of each piece (of the chord of its stretch of path), rad: the speed polygon
        of the piece is oriented along it.

    Examples
    --------
    >>> import numpy as np
    >>> from riskopt.trajopt.smoothing import smooth
    >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=1.0)
    >>> c = res.corridor
    >>> c.normals.shape[0] == res.polynomial.n_pieces, c.width
    (True, 1.0)
    >>> bool(np.all(c.violation(res.control_points) <= 1e-7))
    True
    """

    width: float
    margin: float
    normals: np.ndarray
    offsets: np.ndarray
    counts: np.ndarray
    kinds: np.ndarray
    reference: np.ndarray
    headings: np.ndarray

    def violation(self, control_points: Any, *, tube_only: bool = False) -> np.ndarray:
        """Largest ``normal · P - offset`` per piece (m,) over its control points (m, k, 2), m.

        ``tube_only=True`` checks only the faces that bound the tube (not the gates between
        consecutive polygons).

        Examples
        --------
        >>> from riskopt.trajopt.smoothing import smooth
        >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=1.0)
        >>> float(res.corridor.violation(res.control_points + [0.0, 5.0]).max()) > 3.9
        True
        """
        p = np.asarray(control_points, dtype=float)
        v = np.einsum("mfd,mkd->mfk", self.normals, p) - self.offsets[:, :, None]
        use = self.kinds == 0 if tube_only else self.kinds >= 0
        v = np.where(use[:, :, None], v, -np.inf)
        return v.max(axis=(1, 2))


@dataclass
class _Seg:
    prim: int                    # primitive index, or -1 for a piece spanning several
    s0: float                    # global arc length at the start, m
    s1: float
    normals: list
    offsets: list
    kinds: list
    ref: np.ndarray              # (8, 2) reference control points
    heading: float               # direction of the velocity polygon, rad


def _faces(pr: _Prim, s0: float, s1: float, c: float, margin: float
           ) -> tuple[list, list, list]:
    """Faces (normal, offset, kind) of the convex polygon about ``pr`` between s0 and s1."""
    pa, pb = pr.point(s0), pr.point(s1)
    ua, ub = pr.tangent(s0), pr.tangent(s1)
    normals = [-ua, ub]
    offsets = [float(-ua @ pa), float(ub @ pb)]
    kinds = [1, 2]
    if not pr.is_arc:
        n = np.array([-pr.direction[1], pr.direction[0]])
        for sgn in (1.0, -1.0):
            normals.append(sgn * n)
            offsets.append(float(sgn * n @ pa) + c - margin)
            kinds.append(0)
        return normals, offsets, kinds
    phi = (s1 - s0) / pr.radius
    R = pr.radius
    a0 = pr.start_angle + pr.sign * s0 / R
    mid = a0 + pr.sign * phi / 2
    m = np.array([math.cos(mid), math.sin(mid)])
    if R - c + margin > 0:
        normals.append(-m)
        offsets.append(float(-m @ pr.center) - (R - c + margin))
        kinds.append(0)
    outer = R + c - margin
    # chords of the outer circle: each must keep the arc inside with room c/2
    half = math.acos(min(1.0, (R + 0.5 * c) / outer)) if outer > R + 0.5 * c else 0.0
    q = 1 if half <= 0 else max(1, min(6, math.ceil(phi / (2 * half))))
    for i in range(q):
        ang = a0 + pr.sign * phi * (i + 0.5) / q
        mi = np.array([math.cos(ang), math.sin(ang)])
        normals.append(mi)
        offsets.append(float(mi @ pr.center) + outer * math.cos(phi / (2 * q)))
        kinds.append(0)
    return normals, offsets, kinds


def _parts(prims: list[_Prim], cum: np.ndarray, sa: float, sb: float) -> list[tuple]:
    """The primitives' local pieces ``(k, s0, s1)`` covering global arc lengths [sa, sb]."""
    out = []
    for k in range(len(prims)):
        a, b = max(sa, cum[k]), min(sb, cum[k + 1])
        if b > a or (sa == sb and cum[k] <= sa <= cum[k + 1]):
            out.append((k, a - cum[k], b - cum[k]))
    return out


def _path_points(prims: list[_Prim], cum: np.ndarray, s: np.ndarray) -> np.ndarray:
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(prims) - 1)
    out = np.empty((len(s), 2))
    for kk in np.unique(k):
        sel = k == kk
        out[sel] = prims[kk].point(np.clip(s[sel] - cum[kk], 0.0, prims[kk].length))
    return out


def _chord_deviation(prims: list[_Prim], parts: list[tuple], a: np.ndarray,
                     n: np.ndarray) -> float:
    """Exact largest ``|n · (p - a)|`` over the path points of ``parts``."""
    dev = 0.0
    for k, s0, s1 in parts:
        pr = prims[k]
        pts = [pr.point(s0), pr.point(s1)]
        if pr.is_arc:
            for sgn in (1.0, -1.0):
                theta = math.atan2(sgn * n[1], sgn * n[0])
                rel = ((pr.sign * (theta - pr.start_angle)) % (2 * math.pi)) * pr.radius
                if s0 <= rel <= s1:
                    pts.append(pr.point(rel))
        dev = max(dev, max(abs(float(n @ (p - a))) for p in pts))
    return dev


def _chord_faces(prims: list[_Prim], parts: list[tuple], pa: np.ndarray, pb: np.ndarray,
                 c: float, margin: float, fill: float):
    """Rectangle about the chord ``pa -> pb`` of half-width ``c - delta`` (``delta``: the
    path's largest distance from the chord line), or None if ``delta > fill * c``.

    Inside the tube: a point at chord coordinate ``s`` in [0, L] and lateral offset
    ``|l| <= c - delta`` is within ``|l| + delta <= c`` of the path point with the same chord
    coordinate (which exists by continuity, the path running from ``s = 0`` to ``s = L``)."""
    d = pb - pa
    length = float(np.hypot(*d))
    if length <= 0:
        return None
    u = d / length
    n = np.array([-u[1], u[0]])
    delta = _chord_deviation(prims, parts, pa, n)
    if delta > fill * c:
        return None
    normals = [-u, u, n, -n]
    offsets = [float(-u @ pa), float(u @ pb), float(n @ pa) + c - delta - margin,
               float(-n @ pa) + c - delta - margin]
    return normals, offsets, [1, 2, 0, 0]


def _corridor_of(segs: list[_Seg], c: float, margin: float) -> Corridor:
    m = len(segs)
    kmax = max(len(s.normals) for s in segs)
    normals = np.zeros((m, kmax, 2))
    offsets = np.zeros((m, kmax))
    kinds = np.full((m, kmax), -1, dtype=int)
    counts = np.zeros(m, dtype=int)
    for j, s in enumerate(segs):
        k = len(s.normals)
        normals[j, :k] = np.array(s.normals)
        offsets[j, :k] = s.offsets
        kinds[j, :k] = s.kinds
        counts[j] = k
    ref = np.stack([s.ref for s in segs])
    head = np.array([s.heading for s in segs])
    for arr in (normals, offsets, kinds, counts, ref, head):
        arr.setflags(write=False)
    return Corridor(c, margin, normals, offsets, counts, kinds, ref, head)
