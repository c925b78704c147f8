"""The working disks of the curvilinear planners (internal module).

:class:`Disks`: the zones' circles grown by the clearance, with identical circles merged (and,
for the union-based strategies, circles inside another disk dropped), an STRtree of their boxes,
vectorized segment/disk tests, the chords of a segment, the arcs of a circle covered by the
other disks, and the exact intersection points of two circles (computed once per pair, so that
walking from either circle meets the same point).

Geometry is exact up to a penetration tolerance ``eps = 1e-12 * scale`` (``scale`` = the
problem's coordinate magnitude): a segment that enters a disk by less than ``eps`` is taken as
tangent.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from .. import profiles
from ..geometry import Rectangle
from ..zones import ZoneSet

__all__ = ["Disks", "segment_exposures", "terrain_points"]

_CHUNK = 400_000  # (segment, disk) pairs per dense block
_SEG_CHUNK = 20_000  # segments per block of segment_exposures
_PIECE_CHUNK = 200_000  # segment pieces per STRtree query of Disks.query_segments
_PIECE_RADII = 4.0
"""Longest piece of a segment queried in the STRtree, in median disk radii
(:meth:`Disks.query_segments`): short enough that a piece's box holds a few disks, long enough
that a segment across a terrain of ``k`` disks is only ``O(sqrt(k))`` pieces."""


def _boxes(c: np.ndarray, r: np.ndarray):
    return shapely.box(c[:, 0] - r, c[:, 1] - r, c[:, 0] + r, c[:, 1] + r)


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
        res = self.tree.query(shapely.box(b[:, 0], b[:, 1], b[:, 2], b[:, 3]))
        return res[0].astype(int), res[1].astype(int)

    def query_segments(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, disk) candidate pairs: a superset of the disks whose box meets the segment.

        With the index, each segment is cut into pieces of at most :data:`_PIECE_RADII` median
        radii and the STRtree is queried with the pieces' boxes; the pairs are those of the
        pieces, each (segment, disk) once, sorted by segment.  The pieces' boxes cover the
        segment, so no disk it meets is missed; the candidates are the disks within about
        ``_PIECE_RADII`` median radii of the segment, O(length / r_med) of them, not every disk of
        the rectangle it spans (O(k) per long diagonal segment: minutes on 10^4 zones).  Memory
        stays bounded: at most :data:`_PIECE_CHUNK` pieces are queried at once.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        if not self.index or self.n == 0 or len(a) == 0:
            return self.query_boxes(np.column_stack([np.minimum(a, b), np.maximum(a, b)]))
        step = _PIECE_RADII * self.r_med
        length = np.hypot(*(b - a).T)
        if step > 0:
            # at most a quarter chunk per segment (longer pieces: more candidates, still a
            # superset), so that a tiny median radius cannot blow the memory up
            count = np.clip(np.ceil(length / step), 1, _PIECE_CHUNK // 4).astype(np.int64)
        else:
            count = np.ones(len(a), dtype=np.int64)
        segs, disks = [], []
        start = 0
        while start < len(a):
            # as many segments as fit in one chunk of pieces (at least one)
            csum = np.cumsum(count[start:])
            stop = start + max(1, int(np.searchsorted(csum, _PIECE_CHUNK, side="right")))
            cnt = count[start:stop]
            seg = np.repeat(np.arange(start, stop), cnt)
            first = np.repeat(np.cumsum(cnt) - cnt, cnt)
            j = np.arange(len(seg)) - first
            t0 = (j / cnt[seg - start])[:, None]
            t1 = ((j + 1) / cnt[seg - start])[:, None]
            d = b[seg] - a[seg]
            p, q = a[seg] + t0 * d, a[seg] + t1 * d
            lo, hi = np.minimum(p, q), np.maximum(p, q)
            res = self.tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
            si = seg[res[0]]
            di = res[1].astype(np.int64)
            if len(si) and cnt.max() > 1:       # a disk met by two pieces: once
                key = np.unique(si * self.n + di)
                si, di = key // self.n, key % self.n
            segs.append(si)
            disks.append(di)
            start = stop
        return np.concatenate(segs).astype(int), np.concatenate(disks).astype(int)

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
        if rest.size and not self.index:
            step = max(1, _CHUNK // 8)
            for s in range(0, rest.size, step):
                part = rest[s:s + step]
                si, di = self.query_boxes(np.column_stack([np.minimum(a[part], b[part]),
                                                           np.maximum(a[part], b[part])]))
                if si.size:
                    hit = self._hits(a[part][si], b[part][si], di)
                    out[part[si[hit]]] = True
        elif rest.size:
            self._march(a, b, rest, out)
        return out

    def _march(self, a: np.ndarray, b: np.ndarray, rest: np.ndarray, out: np.ndarray) -> None:
        """Mark in ``out`` the segments ``rest`` that enter a disk, testing their pieces (as
        :meth:`query_segments` cuts them) from both ends inwards, one piece per end and round,
        and dropping a segment as soon as it is blocked.  The same pieces as
        :meth:`query_segments`, so the same answer; but among many disks a long segment is
        usually blocked within its first pieces, so its far pieces are never queried."""
        step = _PIECE_RADII * self.r_med
        length = np.hypot(*(b[rest] - a[rest]).T)
        count = (np.clip(np.ceil(length / step), 1, _PIECE_CHUNK // 4).astype(np.int64)
                 if step > 0 else np.ones(len(rest), dtype=np.int64))
        alive = np.arange(len(rest))
        j = 0
        while alive.size:
            hp = count[alive] - 1 - j
            ok = hp >= j
            alive, hp = alive[ok], hp[ok]
            if not alive.size:
                break
            for s in range(0, alive.size, _PIECE_CHUNK // 2):
                al, hq = alive[s:s + _PIECE_CHUNK // 2], hp[s:s + _PIECE_CHUNK // 2]
                two = hq != j
                loc = np.concatenate([al, al[two]])
                piece = np.concatenate([np.full(len(al), j), hq[two]])
                seg = rest[loc]
                t0 = (piece / count[loc])[:, None]
                t1 = ((piece + 1) / count[loc])[:, None]
                d = b[seg] - a[seg]
                p, q = a[seg] + t0 * d, a[seg] + t1 * d
                lo, hi = np.minimum(p, q), np.maximum(p, q)
                res = self.tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
                if len(res[0]):
                    si = seg[res[0]]
                    hit = self._hits(a[si], b[si], res[1].astype(int))
                    out[si[hit]] = True
            alive = alive[~out[rest[alive]]]
            j += 1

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


def terrain_points(c: np.ndarray, r: float, terrain: Rectangle) -> np.ndarray:
    """Where the circle ``(c, r)`` meets the terrain's four sides (0 to 8 points), then the
    terrain's corners inside the circle (0 to 4), shape (m, 2); points may lie outside the
    terrain (the caller keeps those inside)."""
    pts = []
    for axis, v in ((0, terrain.x_min), (0, terrain.x_max), (1, terrain.y_min),
                    (1, terrain.y_max)):
        h = abs(v - float(c[axis]))
        if h < r:
            half = math.sqrt((r - h) * (r + h))
            for sgn in (-1.0, 1.0):
                p = [0.0, 0.0]
                p[axis] = v
                p[1 - axis] = float(c[1 - axis]) + sgn * half
                pts.append(p)
    for x in (terrain.x_min, terrain.x_max):
        for y in (terrain.y_min, terrain.y_max):
            if math.hypot(x - c[0], y - c[1]) < r:
                pts.append([x, y])
    return np.array(pts, dtype=float).reshape(-1, 2)


def segment_exposures(zones: Disks | None, weights: np.ndarray | None, a: np.ndarray,
                      b: np.ndarray, zone_set: ZoneSet | None = None) -> np.ndarray:
    """Exposure of segments ``a[j] -> b[j]`` to the weighted disks ``zones``, each zone with its
    own profile's closed form (:meth:`~riskopt.profiles.RiskProfile.line_integral`).

    Parameters
    ----------
    zones : Disks or None
        The zone circles (None: no zones, zero exposure).
    weights : ndarray, shape (zones.n,)
        The zones' weights.
    a, b : array_like, shape (m, 2)
        Segment ends.
    zone_set : ZoneSet, optional
        The zones' profiles: circle row ``i`` of ``zone_set`` is disk ``i`` of ``zones``
        (None: the linear profile for every zone).

    Returns
    -------
    ndarray, shape (m,)
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    out = np.zeros(len(a))
    z = zones
    if z is None or z.n == 0 or len(a) == 0:
        return out
    # bounded memory: the (segment, zone) pairs of one block at a time, a block being at most
    # _SEG_CHUNK segments and about _PIECE_CHUNK of their STRtree pieces (long segments among
    # many zones have many candidate zones each)
    pieces = (np.ceil(np.hypot(*(b - a).T) / (_PIECE_RADII * z.r_med)) if z.r_med > 0
              else np.ones(len(a)))
    if len(a) > 1 and (len(a) > _SEG_CHUNK or float(pieces.sum()) > _PIECE_CHUNK):
        csum = np.cumsum(np.maximum(pieces, 1.0))
        s = 0
        while s < len(a):
            base = csum[s - 1] if s else 0.0
            e = int(np.searchsorted(csum, base + _PIECE_CHUNK, side="right"))
            e = min(max(e, s + 1), s + _SEG_CHUNK, len(a))
            out[s:e] = segment_exposures(z, weights, a[s:e], b[s:e], zone_set)
            s = e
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
    if zone_set is None:
        groups = [(profiles.LINEAR, np.arange(len(di)), {})]
    else:
        groups = zone_set.profile_groups(di)
    val = np.zeros(len(di))
    r, s0, s1 = z.r[di], -foot, length - foot
    for prof, where, params in groups:
        val[where] = prof.line_integral(r[where], h[where], s0[where], s1[where], **params)
    val = val * weights[di]
    np.add.at(out, si, val)
    return out
