"""Disk geometry for the curvilinear planners and the tangent visibility graph (internal module).

The public entry points are :func:`riskopt.planners.curvilinear.bug_path`,
:func:`~riskopt.planners.curvilinear.safest_path` and
:func:`~riskopt.planners.curvilinear.safest_tradeoff`; this module holds what they share:

:class:`Disks`
    The zones' circles grown by the clearance, with identical circles merged (and, for the
    union-based strategies, circles inside another disk dropped), an STRtree of their boxes,
    vectorized segment/disk tests, the chords of a segment, the arcs of a circle covered by the
    other disks, and the exact intersection points of two circles (computed once per pair, so that
    walking from either circle meets the same point).

:class:`TangentGraph`
    A* over the tangent visibility graph, built lazily one circle at a time.  Nodes are S, T and
    points on circles: the end points of the common tangents of two circles and of the tangents
    from S and T.  Edges are those tangent segments and the arcs between consecutive nodes of a
    circle.  In *zero-risk* mode a segment is an edge only when it enters no disk (tangency is not
    a crossing) and an arc only when no other disk covers it; in *weighted* mode every segment and
    arc is an edge, with cost ``length + w * exposure`` (linear metric, the original zones), and
    the graph also holds the circles' intersection points and the nearest boundary points of the
    disks that contain S or T.

Geometry is exact up to a penetration tolerance ``eps = 1e-12 * scale`` (``scale`` = the
problem's coordinate magnitude): a segment that enters a disk by less than ``eps`` is taken as
tangent.
"""

from __future__ import annotations

import heapq
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ..exposure import linear_integral
from ..geometry import Arc, Rectangle, Straight

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())

__all__ = ["Disks", "TangentGraph", "GraphPath", "pair_tangents", "arc_inside", "TWO_PI"]

TWO_PI = 2.0 * math.pi
_CHUNK = 400_000  # (segment, disk) pairs per dense block


def _boxes(c: np.ndarray, r: np.ndarray):
    import shapely

    return shapely.box(c[:, 0] - r, c[:, 1] - r, c[:, 0] + r, c[:, 1] + r)


def arc_inside(center: np.ndarray, radius: float, start: float, sweep: float,
               terrain: Rectangle | None, tol: float) -> bool:
    """Whether the arc lies in the terrain (grown by ``tol``); True without a terrain."""
    if terrain is None:
        return True
    a0, a1 = (start, start + sweep) if sweep >= 0 else (start + sweep, start)
    xs = [math.cos(a0), math.cos(a1)]
    ys = [math.sin(a0), math.sin(a1)]
    k0 = math.ceil(a0 / (math.pi / 2))
    k1 = math.floor(a1 / (math.pi / 2))
    for kk in range(k0, min(k1, k0 + 4) + 1):
        ang = kk * math.pi / 2
        xs.append(math.cos(ang))
        ys.append(math.sin(ang))
    cx, cy = float(center[0]), float(center[1])
    return (cx + radius * min(xs) >= terrain.x_min - tol and cx + radius * max(xs) <= terrain.x_max
            + tol and cy + radius * min(ys) >= terrain.y_min - tol
            and cy + radius * max(ys) <= terrain.y_max + tol)


def pair_tangents(c1: np.ndarray, r1: np.ndarray, c2: np.ndarray, r2: np.ndarray, tol: float = 0.0):
    """Common tangents of circle pairs, vectorized.

    Parameters
    ----------
    c1, c2 : ndarray, shape (m, 2)
    r1, r2 : ndarray, shape (m,)
    tol : float
        A tangent type exists when the centre distance exceeds its threshold by ``tol``.

    Returns
    -------
    p1, p2 : ndarray, shape (m, 4, 2)
        Tangent points on circle 1 and circle 2; types 0, 1 are outer (same formulas and order as
        :func:`riskopt.geometry.common_tangents`), 2, 3 inner.
    ok : ndarray of bool, shape (m, 4)
    """
    dv = c2 - c1
    d = np.hypot(dv[:, 0], dv[:, 1])
    base = np.arctan2(dv[:, 1], dv[:, 0])
    safe = np.where(d > 0, d, 1.0)
    p1 = np.empty((len(d), 4, 2))
    p2 = np.empty((len(d), 4, 2))
    ok = np.zeros((len(d), 4), dtype=bool)
    ao = np.arccos(np.clip((r1 - r2) / safe, -1.0, 1.0))
    ai = np.arccos(np.clip((r1 + r2) / safe, -1.0, 1.0))
    for t, (alpha, sgn2, cond) in enumerate(((ao, 1.0, d > np.abs(r1 - r2) + tol),
                                             (ai, -1.0, d > r1 + r2 + tol))):
        for s, sgn in enumerate((-1.0, 1.0)):
            ang = base + sgn * alpha
            n = np.stack([np.cos(ang), np.sin(ang)], axis=1)
            j = 2 * t + s
            p1[:, j] = c1 + r1[:, None] * n
            p2[:, j] = c2 + sgn2 * r2[:, None] * n
            ok[:, j] = cond
    return p1, p2, ok


_GLX, _GLW = np.polynomial.legendre.leggauss(16)


def arc_exposures(center: np.ndarray, radius: float, start: np.ndarray, sweep: np.ndarray,
                  zc: np.ndarray, zr: np.ndarray, zw: np.ndarray) -> np.ndarray:
    """Linear-metric exposure of arcs of one circle to a few zones, vectorized.

    Parameters
    ----------
    center : ndarray, shape (2,); radius : float
        The arcs' circle.
    start, sweep : ndarray, shape (g,)
        Start angles and (positive) sweeps, radians.
    zc, zr, zw : ndarray, shapes (z, 2), (z,), (z,)
        Zone centres, radii and weights.

    Returns
    -------
    ndarray, shape (g,), m²
        ``sum_zones w ∫ (r - d)_+ ds`` along each arc, by composite 16-point Gauss-Legendre on
        the exact in/out angles (split where the arc passes nearest the zone's centre; the
        integrand is analytic on each piece), relative error about 1e-12.  Used for graph edge
        costs; results are reported with :func:`riskopt.exposure.path_exposure`.
    """
    start = np.asarray(start, dtype=float).reshape(-1)
    sweep = np.asarray(sweep, dtype=float).reshape(-1)
    g, z = len(start), len(zr)
    out = np.zeros(g)
    if g == 0 or z == 0:
        return out
    dv = zc - center
    big_d = np.hypot(dv[:, 0], dv[:, 1])
    beta = np.arctan2(dv[:, 1], dv[:, 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        kap = (big_d ** 2 + radius ** 2 - zr ** 2) / (2 * big_d * radius)
    kap = np.where(big_d > 0, kap, np.where(zr > radius, -2.0, 2.0))
    half = np.arccos(np.clip(kap, -1.0, 1.0))
    gi, zi = np.nonzero(np.broadcast_to(kap < 1.0, (g, z)))
    if gi.size == 0:
        return out
    rel = np.mod(beta[zi] - start[gi], TWO_PI)
    lo_l, hi_l, pair_l, mid_l = [], [], [], []
    for shift in (-TWO_PI, 0.0, TWO_PI):
        c = rel + shift
        lo = np.maximum(0.0, c - half[zi])
        hi = np.minimum(sweep[gi], c + half[zi])
        ok = hi > lo
        for a_, b_ in ((lo, np.minimum(hi, np.maximum(c, lo))), (np.maximum(lo, np.minimum(c, hi)), hi)):
            m = ok & (b_ > a_)
            lo_l.append(a_[m])
            hi_l.append(b_[m])
            pair_l.append(np.flatnonzero(m))
            mid_l.append(c[m])
    lo = np.concatenate(lo_l)
    hi = np.concatenate(hi_l)
    pair = np.concatenate(pair_l)
    cen = np.concatenate(mid_l)
    if lo.size == 0:
        return out
    # pieces touching the nearest point (a near-kink of d when the arc passes close to the zone's
    # centre) are graded geometrically towards it; the others are split uniformly
    nsub = 8
    toward_lo = np.abs(lo - cen) <= np.abs(hi - cen)
    span = hi - lo
    graded = np.concatenate([[0.0], np.geomspace(1e-7, 1.0, nsub)])
    uniform = np.linspace(0.0, 1.0, nsub + 1)
    near = (np.abs(lo - cen) < 1e-14 * (1 + np.abs(cen))) | (np.abs(hi - cen) < 1e-14 * (1 + np.abs(cen)))
    frac = np.where(near[:, None], graded[None, :], uniform[None, :])
    edges = np.where(toward_lo[:, None], lo[:, None] + span[:, None] * frac,
                     hi[:, None] - span[:, None] * frac)
    edges = np.sort(edges, axis=1)
    a_, b_ = edges[:, :-1], edges[:, 1:]
    x = 0.5 * (a_ + b_)[..., None] + 0.5 * (b_ - a_)[..., None] * _GLX
    zz = zi[pair]
    dd, rr = big_d[zz][:, None, None], zr[zz][:, None, None]
    psi = x - cen[:, None, None]
    d2 = (dd - radius) ** 2 + 4 * dd * radius * np.sin(0.5 * psi) ** 2
    f = np.where(d2 < rr * rr, (rr * rr - d2) / (rr + np.sqrt(d2)), 0.0)
    val = (0.5 * (b_ - a_)[..., None] * f * _GLW).sum(axis=(1, 2)) * radius * zw[zz]
    np.add.at(out, gi[pair], val)
    return out


class Disks:
    """Working disks of a planning problem (zone circles grown by the clearance).

    Parameters
    ----------
    centers : ndarray, shape (k, 2), metres
    radii : ndarray, shape (k,), metres (already grown by the clearance)
    zone_ids : ndarray of int, shape (k,)
        Zone index (in the user's ZoneSet) of each circle.
    scale : float
        Coordinate magnitude; the penetration tolerance is ``1e-12 * scale``.
    terrain : Rectangle or None
    drop_contained : bool
        Drop circles whose disk lies inside another disk (they never touch the union boundary).
    merge_identical : bool
        Merge identical circles (the lowest index is kept); False keeps every circle (and
        ignores ``drop_contained``), e.g. to index the zones themselves for exposure.
    index : bool
        Use the STRtree for candidate searches (``False``: test every disk, for baselines).
    """

    def __init__(self, centers: np.ndarray, radii: np.ndarray, zone_ids: np.ndarray, *,
                 scale: float, terrain: Rectangle | None = None, drop_contained: bool = True,
                 merge_identical: bool = True, index: bool = True):
        c = np.asarray(centers, dtype=float).reshape(-1, 2)
        r = np.asarray(radii, dtype=float).reshape(-1)
        z = np.asarray(zone_ids, dtype=int).reshape(-1)
        self.scale = float(scale)
        self.eps = 1e-12 * self.scale
        self.terrain = terrain
        self.index = bool(index)
        keep = self._reduce(c, r, drop_contained) if merge_identical else np.arange(len(r))
        self.c = np.ascontiguousarray(c[keep])
        self.r = np.ascontiguousarray(r[keep])
        self.zone = z[keep]
        self.n = len(self.r)
        self.r_med = float(np.median(self.r)) if self.n else 0.0
        self._tree = None
        self._nb: dict[int, np.ndarray] = {}
        self._cover: dict[tuple[int, bool], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._xpts: dict[tuple[int, int], np.ndarray] = {}

    # ------------------------------------------------------------------ construction
    def _reduce(self, c: np.ndarray, r: np.ndarray, drop_contained: bool) -> np.ndarray:
        n = len(r)
        if n < 2:
            return np.arange(n)
        import shapely

        boxes = _boxes(c, r)
        a, b = shapely.STRtree(boxes).query(boxes)
        m = a != b
        a, b = a[m], b[m]
        dd = np.hypot(c[a, 0] - c[b, 0], c[a, 1] - c[b, 1])
        eps = self.eps
        ident = (dd <= eps) & (np.abs(r[a] - r[b]) <= eps)
        drop = np.zeros(n, dtype=bool)
        drop[b[ident & (a < b)]] = True
        if drop_contained:
            drop[b[(dd + r[b] <= r[a] + eps) & ~ident]] = True
        return np.flatnonzero(~drop)

    def subset(self, mask: np.ndarray) -> Disks:
        """The disks where ``mask`` is True (already reduced; a new index)."""
        out = Disks.__new__(Disks)
        out.scale, out.eps, out.terrain, out.index = self.scale, self.eps, self.terrain, self.index
        out.c = np.ascontiguousarray(self.c[mask])
        out.r = np.ascontiguousarray(self.r[mask])
        out.zone = self.zone[mask]
        out.n = len(out.r)
        out.r_med = float(np.median(out.r)) if out.n else 0.0
        out._tree, out._nb, out._cover, out._xpts = None, {}, {}, {}
        return out

    @property
    def tree(self):
        """shapely STRtree over the disks' bounding boxes."""
        if self._tree is None:
            import shapely

            self._tree = shapely.STRtree(_boxes(self.c, self.r))
        return self._tree

    # ------------------------------------------------------------------ candidate searches
    def query_boxes(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(box, disk) pairs whose boxes overlap; ``boxes`` shape (m, 4) as (x0, y0, x1, y1)."""
        b = np.asarray(boxes, dtype=float).reshape(-1, 4)
        if self.n == 0 or len(b) == 0:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        if not self.index:
            bi = np.repeat(np.arange(len(b)), self.n)
            di = np.tile(np.arange(self.n), len(b))
            return bi, di
        import shapely

        res = self.tree.query(shapely.box(b[:, 0], b[:, 1], b[:, 2], b[:, 3]))
        return res[0].astype(int), res[1].astype(int)

    def query_segments(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, disk) candidate pairs: the disk's box meets the segment's box."""
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        return self.query_boxes(np.column_stack([lo, hi]))

    def neighbors(self, i: int) -> np.ndarray:
        """Disks whose boxes overlap circle ``i``'s box (``i`` excluded)."""
        nb = self._nb.get(i)
        if nb is None:
            ci, ri = self.c[i], self.r[i]
            _, nb = self.query_boxes(np.array([[ci[0] - ri, ci[1] - ri, ci[0] + ri, ci[1] + ri]]))
            nb = nb[nb != i]
            dd = np.hypot(self.c[nb, 0] - ci[0], self.c[nb, 1] - ci[1])
            nb = nb[dd < ri + self.r[nb]]
            self._nb[i] = nb
        return nb

    # ------------------------------------------------------------------ exact tests
    def _hits(self, a: np.ndarray, b: np.ndarray, di: np.ndarray) -> np.ndarray:
        """Whether segments a[j] -> b[j] enter disk di[j] by more than eps (elementwise)."""
        d = b - a
        l2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
        cx = self.c[di, 0] - a[:, 0]
        cy = self.c[di, 1] - a[:, 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(l2 > 0, (cx * d[:, 0] + cy * d[:, 1]) / np.where(l2 > 0, l2, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        fx = t * d[:, 0] - cx
        fy = t * d[:, 1] - cy
        rr = self.r[di] - self.eps
        return fx * fx + fy * fy < rr * rr

    def blocked(self, a: np.ndarray, b: np.ndarray, *, near: np.ndarray | None = None) -> np.ndarray:
        """Which segments ``a[j] -> b[j]`` enter some disk (tangency is not a crossing).

        ``near`` (disk indices) are tested densely first; the STRtree finds the rest.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        m = len(a)
        out = np.zeros(m, dtype=bool)
        if m == 0 or self.n == 0:
            return out
        if near is not None and len(near) and self.index:
            step = max(1, _CHUNK // len(near))
            for s in range(0, m, step):
                sl = slice(s, min(m, s + step))
                aa = np.repeat(a[sl], len(near), axis=0)
                bb = np.repeat(b[sl], len(near), axis=0)
                di = np.tile(near, sl.stop - sl.start)
                out[sl] = self._hits(aa, bb, di).reshape(-1, len(near)).any(axis=1)
        rest = np.flatnonzero(~out)
        if rest.size:
            step = max(1, _CHUNK // 8)
            for s in range(0, rest.size, step):
                part = rest[s:s + step]
                si, di = self.query_segments(a[part], b[part])
                if si.size:
                    hit = self._hits(a[part][si], b[part][si], di)
                    out[part[si[hit]]] = True
        return out

    def covered_points(self, p: np.ndarray, owner: np.ndarray | None = None) -> np.ndarray:
        """Which points lie inside some disk by more than eps (the ``owner`` disk excluded)."""
        p = np.asarray(p, dtype=float).reshape(-1, 2)
        out = np.zeros(len(p), dtype=bool)
        if len(p) == 0 or self.n == 0:
            return out
        bi, di = self.query_boxes(np.column_stack([p, p]))
        if owner is not None:
            keep = di != np.asarray(owner)[bi]
            bi, di = bi[keep], di[keep]
        dx = p[bi, 0] - self.c[di, 0]
        dy = p[bi, 1] - self.c[di, 1]
        rr = self.r[di] - self.eps
        out[bi[dx * dx + dy * dy < rr * rr]] = True
        return out

    def containing(self, p: np.ndarray) -> np.ndarray:
        """Disks containing point ``p`` by more than eps."""
        bi, di = self.query_boxes(np.array([[p[0], p[1], p[0], p[1]]]))
        dd = np.hypot(self.c[di, 0] - p[0], self.c[di, 1] - p[1])
        return di[dd < self.r[di] - self.eps]

    def in_terrain(self, p: np.ndarray) -> np.ndarray:
        """Which points lie in the terrain (grown by eps); all True without one."""
        p = np.asarray(p, dtype=float).reshape(-1, 2)
        if self.terrain is None:
            return np.ones(len(p), dtype=bool)
        return self.terrain.contains(p, tol=self.eps)

    def chords(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The chords of the segment ``a -> b`` (``a != b``) through the disks it enters.

        Returns
        -------
        idx : ndarray of int, shape (m,)
            Disks the segment enters by more than eps (tangency is not a crossing).
            Cost O(k), one vectorized pass.
        s_in, s_out : ndarray, shape (m,), metres
            Unclipped distances from ``a`` along the line of the entry and exit points
            (``s_in < 0`` when ``a`` is inside, ``s_out > |ab|`` when ``b`` is inside).
        """
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        length = math.hypot(*(b - a))
        u = (b - a) / length
        # one vectorized pass over all disks: for a single segment this is cheaper than building
        # and querying an index (O(k) against O(k log k))
        idx = np.arange(self.n)
        rel = self.c - a
        foot = rel @ u
        h = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
        r = self.r[idx]
        half = np.sqrt(np.clip((r - h) * (r + h), 0.0, None))
        s_in, s_out = foot - half, foot + half
        ok = (h < r - self.eps) & (np.minimum(s_out, length) > np.maximum(s_in, 0.0))
        return idx[ok], s_in[ok], s_out[ok]

    # ------------------------------------------------------------------ circle coverage
    def cover(self, i: int, shrink: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arcs of circle ``i`` inside the other disks: (centre angle, half width, disk index).

        With ``shrink`` the other disks are shrunk by eps (a point within eps of their boundary is
        not covered).  A half width of pi means the whole circle is covered.
        """
        key = (i, shrink)
        got = self._cover.get(key)
        if got is not None:
            return got
        nb = self.neighbors(i)
        ci, ri = self.c[i], self.r[i]
        dv = self.c[nb] - ci
        dd = np.hypot(dv[:, 0], dv[:, 1])
        rm = self.r[nb] - (self.eps if shrink else 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            kap = (dd * dd + ri * ri - rm * rm) / (2 * dd * ri)
        kap = np.where(dd > 0, kap, np.where(rm > ri, -2.0, 2.0))
        ok = kap < 1.0
        half = np.arccos(np.clip(kap[ok], -1.0, 1.0))
        beta = np.arctan2(dv[ok, 1], dv[ok, 0])
        got = (beta, half, nb[ok])
        self._cover[key] = got
        return got

    def terrain_cover(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Arcs of circle ``i`` outside the terrain (by more than eps): (centre angle, half width)."""
        t = self.terrain
        if t is None:
            return np.zeros(0), np.zeros(0)
        cx, cy = self.c[i]
        ri = self.r[i]
        e = self.eps
        out_b, out_h = [], []
        for gap, ang in ((cx - (t.x_min - e), math.pi), ((t.x_max + e) - cx, 0.0),
                         (cy - (t.y_min - e), -math.pi / 2), ((t.y_max + e) - cy, math.pi / 2)):
            if gap < ri:
                out_b.append(ang)
                out_h.append(math.acos(max(-1.0, gap / ri)))
        return np.array(out_b), np.array(out_h)

    def intersections(self, i: int, m: int) -> np.ndarray:
        """The two intersection points of circles ``i`` and ``m``, shape (2, 2), or (0, 2).

        Computed once per unordered pair, with the lower index as "circle 1"; row 0 is to the right
        of the line from the lower-index centre to the other (as
        :func:`riskopt.geometry.circle_circle_intersections`).
        """
        a, b = (i, m) if i < m else (m, i)
        got = self._xpts.get((a, b))
        if got is not None:
            return got
        c1, c2 = self.c[a], self.c[b]
        r1, r2 = float(self.r[a]), float(self.r[b])
        dv = c2 - c1
        d = math.hypot(*dv)
        if d == 0 or d >= r1 + r2 or d <= abs(r1 - r2):
            got = np.zeros((0, 2))
        else:
            x = (d * d + r1 * r1 - r2 * r2) / (2 * d)
            # r1 - x and r1 + x in factored form (no cancellation near tangency)
            ym = (r1 + r2 - d) * (d + r2 - r1) / (2 * d)
            yp = (r1 + d - r2) * (r1 + d + r2) / (2 * d)
            y = math.sqrt(max(ym * yp, 0.0))
            uu = dv / d
            nn = np.array([-uu[1], uu[0]])
            base = c1 + x * uu
            got = np.vstack([base - y * nn, base + y * nn])
        self._xpts[(a, b)] = got
        return got


# ============================================================================ the graph search


@dataclass
class _Circle:
    """Nodes of one built circle, sorted by angle, with their gap (arc) and segment edges."""

    keys: np.ndarray            # (n,) int64
    ang: np.ndarray             # (n,) sorted in [-pi, pi)
    pos: np.ndarray             # (n, 2)
    far: np.ndarray             # (n,) int64 partner node key, or _NONE
    far_pos: np.ndarray         # (n, 2)
    seg_cost: np.ndarray        # (n,) cost of the segment edge (inf: none)
    link: np.ndarray            # (n,) bool: the partner is the same point (zero-length link)
    gap: np.ndarray             # (n,) angle from node g to node g+1 (counter-clockwise)
    gap_ok: np.ndarray          # (n,) bool: the arc is an edge
    gap_free: np.ndarray        # (n,) bool: the arc is not covered by another disk
    gap_cost: np.ndarray        # (n,) cost of the arc edge (inf: none)
    index: dict = field(default_factory=dict)


_NONE = -3
_S = -1
_T = -2
_KT = 32          # key slots per (circle, partner): tangent types 0-3, intersections 4-5,
_NSAMP = 24       # boundary samples 8..31 (weighted mode)


@dataclass
class GraphPath:
    """A path found on the tangent graph: pieces, their disks and turns, the search cost."""

    pieces: list
    arcs: list          # (disk index, sweep, length) of each arc piece
    cost: float
    stats: dict


class TangentGraph:
    """A* on the tangent visibility graph of ``disks`` from ``S`` to ``T``.

    Parameters
    ----------
    disks : Disks
        Reduced disks (contained ones dropped).
    S, T : ndarray, shape (2,)
    weight : float or None
        None: zero-risk graph (edges that enter no disk).  A float ``w >= 0``: the weighted
        crossing graph, edge cost ``length + w * exposure`` against ``zones``.
    zones : Disks or None
        The original (not inflated) zone circles with their weights (``zone_w``) for exposure.
    zone_w : ndarray or None
        Weights of ``zones``.
    upper : float
        An upper bound on the optimal cost (``inf`` if unknown): edges that cannot lie on a path
        of cost ``<= upper`` are never tested.
    """

    def __init__(self, disks: Disks, S: np.ndarray, T: np.ndarray, *, weight: float | None = None,
                 zones: Disks | None = None, zone_w: np.ndarray | None = None,
                 upper: float = math.inf):
        self.d = disks
        self.S = np.asarray(S, dtype=float)
        self.T = np.asarray(T, dtype=float)
        self.w = weight
        self.zones = zones
        self.zone_w = zone_w
        n = disks.n
        self.P = n + 5
        self.SC, self.TC, self.SX, self.TX, self.SP = n, n + 1, n + 2, n + 3, n + 4
        self.upper = upper
        self.circ: dict[int, _Circle] = {}
        self.built = np.zeros(n, dtype=bool)
        self.incoming: dict[int, list] = {}
        self.s_nodes: dict[int, list] = {}
        self.extra: dict[int, list] = {}
        self.pos: dict[int, tuple[float, float]] = {_S: (float(S[0]), float(S[1])),
                                                    _T: (float(T[0]), float(T[1]))}
        self.stats = {"disks": n, "circles_built": 0, "segments_tested": 0, "nodes_expanded": 0}

    # ---------------------------------------------------------------- keys
    def key(self, i, m, t):
        return (np.asarray(i, dtype=np.int64) * self.P + m) * _KT + t

    def circle_of(self, key: int) -> int:
        return int(key // _KT // self.P)

    # ---------------------------------------------------------------- costs
    def _ub(self) -> float:
        return self.upper * (1 + 1e-9) + 10 * self.d.eps

    def seg_exposure(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Linear-metric exposure of segments ``a[j] -> b[j]`` to the original zones, shape (m,)."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        out = np.zeros(len(a))
        z = self.zones
        if z is None or z.n == 0 or len(a) == 0:
            return out
        si, di = z.query_segments(a, b)
        if si.size == 0:
            return out
        d = b[si] - a[si]
        length = np.hypot(d[:, 0], d[:, 1])
        nz = length > 0
        si, di, d, length = si[nz], di[nz], d[nz], length[nz]
        u = d / length[:, None]
        rel = z.c[di] - a[si]
        foot = rel[:, 0] * u[:, 0] + rel[:, 1] * u[:, 1]
        h = np.abs(rel[:, 0] * u[:, 1] - rel[:, 1] * u[:, 0])
        val = np.asarray(linear_integral(z.r[di], h, -foot, length - foot)) * self.zone_w[di]
        np.add.at(out, si, val)
        return out

    def _seg_costs(self, a: np.ndarray, b: np.ndarray, near: np.ndarray | None) -> np.ndarray:
        length = np.hypot(*(b - a).T) if len(a) else np.zeros(0)
        self.stats["segments_tested"] += len(a)
        if self.w is None:
            blk = self.d.blocked(a, b, near=near)
            return np.where(blk, math.inf, length)
        return length + self.w * self.seg_exposure(a, b)

    def _prune(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Segments p -> q that can lie on a path of cost <= upper (in either direction)."""
        if not math.isfinite(self.upper):
            return np.ones(len(p), dtype=bool)
        S, T = self.S, self.T
        ln = np.hypot(*(q - p).T)
        fwd = np.hypot(*(p - S).T) + ln + np.hypot(*(q - T).T)
        bwd = np.hypot(*(q - S).T) + ln + np.hypot(*(p - T).T)
        return np.minimum(fwd, bwd) <= self._ub()

    # ---------------------------------------------------------------- point tangents
    def _point_nodes(self, P: np.ndarray, idx: np.ndarray, code: int, xcode: int):
        """Nodes on circles ``idx`` seen from point ``P`` (S or T).

        Returns keys, positions, kinds (0: tangent point, 1: P on the circle, 2: nearest boundary
        point of a disk containing P (weighted mode only)).
        """
        d = self.d
        c, r = d.c[idx], d.r[idx]
        dv = P - c
        dist = np.hypot(dv[:, 0], dv[:, 1])
        on = np.abs(dist - r) <= d.eps
        out_ = (dist > r) & ~on
        inside = ~out_ & ~on
        keys, pos, kind = [], [], []
        if np.any(out_):
            ii = idx[out_]
            base = np.arctan2(dv[out_, 1], dv[out_, 0])
            alpha = np.arccos(np.clip(r[out_] / dist[out_], -1.0, 1.0))
            for t, sgn in ((0, -1.0), (1, 1.0)):
                ang = base + sgn * alpha
                pos.append(c[out_] + r[out_, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1))
                keys.append(self.key(ii, code, t))
                kind.append(np.zeros(len(ii), dtype=int))
        if np.any(on):
            keys.append(self.key(idx[on], code, 2))
            pos.append(np.repeat(P[None, :], int(on.sum()), axis=0))
            kind.append(np.ones(int(on.sum()), dtype=int))
        if self.w is not None and np.any(inside):
            ii = idx[inside]
            dvi = dv[inside]
            di = dist[inside]
            towards = self.T - self.S if code == self.SC else self.S - self.T
            nrm = math.hypot(*towards)
            fallback = towards / nrm if nrm > 0 else np.array([1.0, 0.0])
            unit = np.where(di[:, None] > 0, dvi / np.where(di > 0, di, 1.0)[:, None],
                            fallback[None, :])
            keys.append(self.key(ii, xcode, 0))
            pos.append(c[inside] + r[inside, None] * unit)
            kind.append(np.full(len(ii), 2))
        if not keys:
            return np.zeros(0, dtype=np.int64), np.zeros((0, 2)), np.zeros(0, dtype=int)
        return np.concatenate(keys), np.concatenate(pos), np.concatenate(kind)

    # ---------------------------------------------------------------- expand S
    def _expand_start(self, relax) -> None:
        d = self.d
        S, T = self.S, self.T
        if d.n:
            keys, pos, kind = self._point_nodes(S, np.arange(d.n), self.SC, self.SX)
        else:
            keys, pos, kind = np.zeros(0, dtype=np.int64), np.zeros((0, 2)), np.zeros(0, dtype=int)
        circles = (keys // _KT // self.P).astype(int)
        ok = d.in_terrain(pos)
        if math.isfinite(self.upper):
            ok &= np.hypot(*(pos - S).T) + np.hypot(*(pos - T).T) <= self._ub()
        if self.w is None:
            ok &= ~d.covered_points(pos, circles)
        keys, pos, kind, circles = keys[ok], pos[ok], kind[ok], circles[ok]
        seg = kind != 1
        cost = np.zeros(len(keys))
        if np.any(seg):
            a = np.repeat(S[None, :], int(seg.sum()), axis=0)
            near = self._near_point(S)
            cost[seg] = self._seg_costs(a, pos[seg], near)
        good = np.isfinite(cost)
        for kk, pp, cc, ii, kd in zip(keys[good].tolist(), pos[good].tolist(), cost[good].tolist(),
                                      circles[good].tolist(), kind[good].tolist()):
            self.pos[kk] = (pp[0], pp[1])
            self.s_nodes.setdefault(ii, []).append(kk)
            relax(kk, cc, _S, ("seg",) if kd != 1 else ("link",))
        if self.w is not None and d.n:
            self._sample_edges_from_point(S, relax)
        # direct S -> T
        c_st = self._seg_costs(S[None, :], T[None, :], self._near_point(S))[0]
        if math.isfinite(c_st):
            relax(_T, c_st, _S, ("seg",))

    def _samples(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Keys and positions of the boundary samples of circle ``i`` (weighted mode)."""
        d = self.d
        ang = TWO_PI * np.arange(_NSAMP) / _NSAMP
        pos = d.c[i] + d.r[i] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        keys = self.key(i, self.SP, 8 + np.arange(_NSAMP))
        ok = d.in_terrain(pos)
        return keys[ok], pos[ok]

    def _sample_edges_from_point(self, P: np.ndarray, relax) -> None:
        """Crossing edges from S to the boundary samples of every circle."""
        d = self.d
        keys, pos = [], []
        for i in range(d.n):
            k, p = self._samples(i)
            keys.append(k)
            pos.append(p)
        keys = np.concatenate(keys)
        pos = np.concatenate(pos).reshape(-1, 2)
        keep = self._prune(np.repeat(P[None, :], len(pos), axis=0), pos)
        keys, pos = keys[keep], pos[keep]
        cost = self._seg_costs(np.repeat(P[None, :], len(pos), axis=0), pos, None)
        for kk, pp, cc in zip(keys.tolist(), pos.tolist(), cost.tolist()):
            relax(kk, cc, _S, ("seg",), (pp[0], pp[1]))

    def _sample_nodes(self, i: int):
        """Samples of circle ``i`` as nodes (segment to T), with crossing edges to the samples of
        the same circle and of the overlapping circles (weighted mode)."""
        d = self.d
        keys, pos = self._samples(i)
        if keys.size == 0:
            return keys, pos
        tk = np.repeat(self.T[None, :], len(pos), axis=0)
        keep_t = self._prune(pos, tk)
        cost_t = np.full(len(pos), math.inf)
        cost_t[keep_t] = self._seg_costs(pos[keep_t], tk[keep_t], None)
        others_k, others_p = [keys], [pos]
        for m in d.neighbors(i).tolist():
            k2, p2 = self._samples(m)
            others_k.append(k2)
            others_p.append(p2)
        ok_ = np.concatenate(others_k)
        op = np.concatenate(others_p).reshape(-1, 2)
        a = np.repeat(pos, len(op), axis=0)
        b = np.tile(op, (len(pos), 1))
        src = np.repeat(keys, len(op))
        dst = np.tile(ok_, len(pos))
        keep = (src != dst) & self._prune(a, b)
        cost = self._seg_costs(a[keep], b[keep], None)
        for u, v, cv, pv in zip(src[keep].tolist(), dst[keep].tolist(), cost.tolist(),
                                b[keep].tolist()):
            self.extra.setdefault(u, []).append((v, cv, (pv[0], pv[1])))
        for u, cv in zip(keys.tolist(), cost_t.tolist()):
            if math.isfinite(cv):
                self.extra.setdefault(u, []).append((_T, cv, None))
        return keys, pos

    def _near_point(self, P: np.ndarray) -> np.ndarray:
        d = self.d
        if d.n == 0:
            return np.zeros(0, dtype=int)
        m = 4 * d.r_med
        _, nb = d.query_boxes(np.array([[P[0] - m, P[1] - m, P[0] + m, P[1] + m]]))
        return nb

    # ---------------------------------------------------------------- build a circle
    def _build(self, i: int) -> _Circle:
        d = self.d
        ci, ri = d.c[i], float(d.r[i])
        self.stats["circles_built"] += 1
        keys_l, pos_l, far_l, fpos_l, cost_l, link_l = [], [], [], [], [], []
        # (a) segments from circles built earlier (their results registered for us)
        for entry in self.incoming.pop(i, []):
            keys_l.append(entry[0])
            pos_l.append(entry[1])
            far_l.append(entry[2])
            fpos_l.append(entry[3])
            cost_l.append(entry[4])
            link_l.append(np.zeros(len(entry[0]), dtype=bool))
        # (b) common tangents with the circles not built yet
        partners = np.flatnonzero(~self.built)
        partners = partners[partners != i]
        if partners.size:
            hi = partners[partners > i]
            lo = partners[partners < i]
            parts = []
            if hi.size:
                p1, p2, ok = pair_tangents(np.repeat(ci[None, :], hi.size, axis=0),
                                           np.full(hi.size, ri), d.c[hi], d.r[hi], d.eps)
                parts.append((hi, p1, p2, ok))
            if lo.size:
                p1, p2, ok = pair_tangents(d.c[lo], d.r[lo], np.repeat(ci[None, :], lo.size, axis=0),
                                           np.full(lo.size, ri), d.eps)
                parts.append((lo, p2, p1, ok))
            for mm, mine, theirs, ok in parts:
                mi, ti = np.nonzero(ok)
                if mi.size == 0:
                    continue
                m_idx = mm[mi]
                p = mine[mi, ti]
                q = theirs[mi, ti]
                keep = self._prune(p, q) & d.in_terrain(p) & d.in_terrain(q)
                if self.w is None:
                    keep &= ~d.covered_points(p, np.full(len(p), i))
                m_idx, ti, p, q = m_idx[keep], ti[keep], p[keep], q[keep]
                if m_idx.size == 0:
                    continue
                near = self._near_circle(i)
                cost = self._seg_costs(p, q, near)
                good = np.isfinite(cost)
                m_idx, ti, p, q, cost = m_idx[good], ti[good], p[good], q[good], cost[good]
                if m_idx.size == 0:
                    continue
                k_mine = self.key(i, m_idx, ti)
                k_theirs = self.key(m_idx, i, ti)
                keys_l.append(k_mine)
                pos_l.append(p)
                far_l.append(k_theirs)
                fpos_l.append(q)
                cost_l.append(cost)
                link_l.append(np.zeros(len(cost), dtype=bool))
                order = np.argsort(m_idx, kind="stable")
                ms = m_idx[order]
                cuts = np.flatnonzero(np.diff(ms)) + 1
                for grp in np.split(order, cuts):
                    self.incoming.setdefault(int(m_idx[grp[0]]), []).append(
                        (k_theirs[grp], q[grp], k_mine[grp], p[grp], cost[grp]))
        # (c) nodes seen from S (arrival points; their edges were made when S was expanded)
        for kk in self.s_nodes.get(i, []):
            keys_l.append(np.array([kk], dtype=np.int64))
            pos_l.append(np.array([self.pos[kk]]))
            far_l.append(np.array([_NONE], dtype=np.int64))
            fpos_l.append(np.array([self.pos[kk]]))
            cost_l.append(np.array([math.inf]))
            link_l.append(np.zeros(1, dtype=bool))
        # (d) nodes seen from T, with their segment (or link) to T
        tk, tp, tkind = self._point_nodes(self.T, np.array([i]), self.TC, self.TX)
        if tk.size:
            keep = d.in_terrain(tp) & self._prune(tp, np.repeat(self.T[None, :], len(tp), axis=0))
            if self.w is None:
                keep &= ~d.covered_points(tp, np.full(len(tp), i))
            tk, tp, tkind = tk[keep], tp[keep], tkind[keep]
            cost = np.zeros(len(tk))
            seg = tkind != 1
            if np.any(seg):
                cost[seg] = self._seg_costs(tp[seg], np.repeat(self.T[None, :], int(seg.sum()), axis=0),
                                            self._near_point(self.T))
            keys_l.append(tk)
            pos_l.append(tp)
            far_l.append(np.full(len(tk), _T, dtype=np.int64))
            fpos_l.append(np.repeat(self.T[None, :], len(tk), axis=0))
            cost_l.append(cost)
            link_l.append(tkind == 1)
        # (e) weighted mode: the intersection points with the overlapping circles (a zero-length
        # link to the same point on the other circle, and the common chord between the two)
        if self.w is not None:
            xk, xp, xf = [], [], []
            chords_a, chords_b, chord_keys = [], [], []
            for m in d.neighbors(i).tolist():
                pts = d.intersections(i, m)
                for t in range(len(pts)):
                    xk.append(int(self.key(i, m, 4 + t)))
                    xf.append(int(self.key(m, i, 4 + t)))
                    xp.append(pts[t])
                if len(pts) == 2 and i < m and bool(np.all(d.in_terrain(pts))):
                    chords_a.append(pts[0])
                    chords_b.append(pts[1])
                    chord_keys.append((int(self.key(i, m, 4)), int(self.key(i, m, 5))))
            if chord_keys:
                cc = self._seg_costs(np.array(chords_a), np.array(chords_b), None)
                for (k0, k1), cv, pa, pb in zip(chord_keys, cc.tolist(), chords_a, chords_b):
                    self.extra.setdefault(k0, []).append((k1, cv, (float(pb[0]), float(pb[1]))))
                    self.extra.setdefault(k1, []).append((k0, cv, (float(pa[0]), float(pa[1]))))
            if xk:
                xp_a = np.array(xp)
                keep = d.in_terrain(xp_a)
                keys_l.append(np.array(xk, dtype=np.int64)[keep])
                pos_l.append(xp_a[keep])
                far_l.append(np.array(xf, dtype=np.int64)[keep])
                fpos_l.append(xp_a[keep])
                cost_l.append(np.zeros(int(keep.sum())))
                link_l.append(np.ones(int(keep.sum()), dtype=bool))
        if self.w is not None:
            sk, sp = self._sample_nodes(i)
            if sk.size:
                keys_l.append(sk)
                pos_l.append(sp)
                far_l.append(np.full(len(sk), _NONE, dtype=np.int64))
                fpos_l.append(sp)
                cost_l.append(np.full(len(sk), math.inf))
                link_l.append(np.zeros(len(sk), dtype=bool))
        if keys_l:
            keys = np.concatenate(keys_l)
            pos = np.concatenate(pos_l).reshape(-1, 2)
            far = np.concatenate(far_l)
            fpos = np.concatenate(fpos_l).reshape(-1, 2)
            cost = np.concatenate(cost_l).astype(float)
            link = np.concatenate(link_l).astype(bool)
        else:
            keys = np.zeros(0, dtype=np.int64)
            pos = fpos = np.zeros((0, 2))
            far = np.zeros(0, dtype=np.int64)
            cost = np.zeros(0)
            link = np.zeros(0, dtype=bool)
        ang = np.arctan2(pos[:, 1] - ci[1], pos[:, 0] - ci[0])
        order = np.argsort(ang, kind="stable")
        keys, ang, pos, far, fpos, cost, link = (keys[order], ang[order], pos[order], far[order],
                                                 fpos[order], cost[order], link[order])
        nn = len(keys)
        gap = np.zeros(nn)
        gap_ok = np.zeros(nn, dtype=bool)
        gap_free = np.zeros(nn, dtype=bool)
        if nn >= 2:
            gap[:-1] = np.diff(ang)
            gap[-1] = ang[0] + TWO_PI - ang[-1]
            beta, half, _ = d.cover(i, True)
            tb, th = d.terrain_cover(i)
            tol = 1e-12
            blocked_cover = _blocked_gaps(ang, beta, half, tol)
            blocked_terrain = _blocked_gaps(ang, tb, th, tol)
            gap_free = ~blocked_cover & ~blocked_terrain
            gap_ok = ~blocked_terrain if self.w is not None else gap_free
        gap_cost = np.where(gap_free, ri * gap, np.inf)
        if self.w is not None and nn >= 2:
            todo = np.flatnonzero(gap_ok & ~gap_free)
            gap_cost[todo] = self._gap_costs(i, ang, gap, todo)
        circ = _Circle(keys, ang, pos, far, fpos, cost, link, gap, gap_ok, gap_free, gap_cost)
        circ.index = dict(zip(keys.tolist(), range(nn)))
        self.circ[i] = circ
        self.built[i] = True
        return circ

    def _near_circle(self, i: int) -> np.ndarray:
        d = self.d
        ci, ri = d.c[i], d.r[i]
        m = ri + 4 * d.r_med
        _, nb = d.query_boxes(np.array([[ci[0] - m, ci[1] - m, ci[0] + m, ci[1] + m]]))
        return nb

    def _gap_costs(self, i: int, ang: np.ndarray, gap: np.ndarray, todo: np.ndarray) -> np.ndarray:
        """Weighted cost of the arcs ``todo`` of circle ``i`` (length + w * exposure)."""
        d = self.d
        ri = float(d.r[i])
        out = ri * gap[todo]
        z = self.zones
        if z is None or z.n == 0 or not todo.size:
            return out
        ci = d.c[i]
        _, zi = z.query_boxes(np.array([[ci[0] - ri, ci[1] - ri, ci[0] + ri, ci[1] + ri]]))
        if zi.size:
            expo = arc_exposures(ci, ri, ang[todo], gap[todo], z.c[zi], z.r[zi], self.zone_w[zi])
            out = out + self.w * expo
        return out

    # ---------------------------------------------------------------- search
    def run(self) -> GraphPath | None:
        """A* from S to T; None when T is not reachable in the graph."""
        T = self.T
        heap: list = []
        g: dict[int, float] = {_S: 0.0}
        parent: dict[int, tuple] = {}
        closed: set[int] = set()
        pos = self.pos

        def relax(v: int, gv: float, u: int, info: tuple, vpos=None) -> None:
            if gv < g.get(v, math.inf):
                g[v] = gv
                parent[v] = (u, info)
                if vpos is not None:
                    pos[v] = vpos
                p = pos[v]
                heapq.heappush(heap, (gv + math.hypot(p[0] - T[0], p[1] - T[1]), gv, v))

        heapq.heappush(heap, (math.hypot(*(self.S - T)), 0.0, _S))
        while heap:
            f, gu, u = heapq.heappop(heap)
            if u in closed or gu > g.get(u, math.inf):
                continue
            closed.add(u)
            self.stats["nodes_expanded"] += 1
            if u == _T:
                return self._reconstruct(parent, gu)
            if u == _S:
                self._expand_start(relax)
                continue
            i = self.circle_of(u)
            circ = self.circ.get(i) or self._build(i)
            idx = circ.index.get(u)
            if idx is None:
                continue
            nn = len(circ.keys)
            if nn >= 2:
                nx = (idx + 1) % nn
                if circ.gap_ok[idx]:
                    cost = circ.gap_cost[idx]
                    v = int(circ.keys[nx])
                    if v not in closed:
                        relax(v, gu + float(cost), u, ("arc", i, idx, 1),
                              (float(circ.pos[nx, 0]), float(circ.pos[nx, 1])))
                pv = (idx - 1) % nn
                if circ.gap_ok[pv]:
                    cost = circ.gap_cost[pv]
                    v = int(circ.keys[pv])
                    if v not in closed:
                        relax(v, gu + float(cost), u, ("arc", i, pv, -1),
                              (float(circ.pos[pv, 0]), float(circ.pos[pv, 1])))
            for v, c, vp in self.extra.get(u, ()):
                if v not in closed and math.isfinite(c):
                    relax(v, gu + c, u, ("seg",), vp)
            far = int(circ.far[idx])
            c = float(circ.seg_cost[idx])
            if far != _NONE and math.isfinite(c) and far not in closed:
                fp = (float(circ.far_pos[idx, 0]), float(circ.far_pos[idx, 1]))
                relax(far, gu + c, u, ("link",) if circ.link[idx] else ("seg",),
                      fp if far != _T else None)
        return None

    def _reconstruct(self, parent: dict, cost: float) -> GraphPath:
        steps = []
        v = _T
        while v != _S:
            u, info = parent[v]
            steps.append((u, v, info))
            v = u
        steps.reverse()
        d = self.d
        pieces: list = []
        arcs: list = []
        pend = None  # (disk, start angle, sweep)

        def flush():
            nonlocal pend
            if pend is not None:
                i, a0, sw = pend
                if abs(sw) * d.r[i] > 0:
                    pieces.append(Arc(d.c[i], float(d.r[i]), a0, sw))
                    arcs.append((i, sw, abs(sw) * float(d.r[i])))
                pend = None

        for u, v, info in steps:
            if info[0] == "arc":
                _, i, gidx, sgn = info
                circ = self.circ[i]
                sw = sgn * float(circ.gap[gidx])
                if pend is not None and pend[0] == i and (pend[2] > 0) == (sw > 0):
                    pend = (i, pend[1], pend[2] + sw)
                else:
                    flush()
                    a_u = float(circ.ang[circ.index[u]])
                    pend = (i, a_u, sw)
            else:
                flush()
                if info[0] == "seg":
                    a = np.array(self.pos[u])
                    b = np.array(self.pos[v])
                    if pieces:
                        a = np.array(pieces[-1].end)
                    if math.hypot(*(b - a)) > 0:
                        pieces.append(Straight(a, b))
        flush()
        if not pieces:
            pieces.append(Straight(self.S, self.T))
        return GraphPath(pieces, arcs, cost, dict(self.stats))


def _blocked_gaps(ang: np.ndarray, beta: np.ndarray, half: np.ndarray, tol: float) -> np.ndarray:
    """Which gaps between sorted angles ``ang`` (gap g from ang[g] to ang[g+1], the last one
    wrapping) overlap one of the intervals ``beta ± half`` by more than ``tol``."""
    n = len(ang)
    out = np.zeros(n, dtype=bool)
    if n == 0 or len(beta) == 0:
        return out
    full = half >= math.pi - tol
    if np.any(full):
        out[:] = True
        return out
    lo = np.mod(beta - half + tol - ang[0], TWO_PI) + ang[0]
    width = 2 * half - 2 * tol
    ok = width > 0
    lo, width = lo[ok], width[ok]
    hi = lo + width
    # gap containing a point x (ang[0] <= x < ang[0] + 2 pi): searchsorted - 1
    g0 = np.searchsorted(ang, lo, side="right") - 1
    hi_w = np.where(hi >= ang[0] + TWO_PI, hi - TWO_PI, hi)
    g1 = np.searchsorted(ang, hi_w, side="right") - 1
    wraps = hi >= ang[0] + TWO_PI
    diff = np.zeros(n + 1, dtype=int)
    for a, b, w in zip(g0.tolist(), g1.tolist(), wraps.tolist()):
        if not w and b >= a:
            diff[a] += 1
            diff[b + 1] -= 1
        elif w and b < a:
            diff[a] += 1
            diff[n] -= 1
            diff[0] += 1
            diff[b + 1] -= 1
        else:  # covers (almost) the whole circle
            diff[0] += 1
            diff[n] -= 1
    out = np.cumsum(diff[:-1]) > 0
    return out
