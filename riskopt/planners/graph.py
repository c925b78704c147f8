"""The tangent visibility graph of the curvilinear planners, and A* on it (internal module).

The public entry points are :func:`riskopt.planners.curvilinear.bug_path`,
:func:`~riskopt.planners.curvilinear.safest_path` and
:func:`~riskopt.planners.curvilinear.safest_tradeoff`; the disks the graph is built on are
:class:`~riskopt.planners.disks.Disks`, the circle primitives (common tangents, arcs, their
exposure) are in :mod:`riskopt.planners.circles`; both are re-exported here under their old
names.

:class:`TangentGraph`
    A* over the tangent visibility graph, built lazily one circle at a time.  Nodes are S, T and
    points on circles: the end points of the common tangents of two circles and of the tangents
    from S and T.  Edges are those tangent segments and the arcs between consecutive nodes of a
    circle.  In *zero-risk* mode a segment is an edge only when it enters no disk (tangency is not
    a crossing) and an arc only when no other disk covers it; in *weighted* mode every segment and
    arc is an edge, with cost ``length + w * exposure`` (the original zones, each with its own
    profile), and the graph also holds the circles' intersection points and the nearest boundary points of the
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

from ..zones import ZoneSet
from .circles import TWO_PI, _blocked_gaps, arc_exposures, arc_inside, pair_tangents
from .disks import Disks, segment_exposures, terrain_points
from .graph_path import _S, _T, GraphPath, GraphTooLargeError, reconstruct

__all__ = ["TangentGraph", "GraphPath", "GraphTooLargeError", "MAX_SEGMENTS",
           "ZERO_RISK_SEGMENTS", "HORIZON_RADII", "LOCAL_DISKS", "Disks", "pair_tangents", "arc_inside", "TWO_PI"]

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())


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
_KT = 48          # key slots per (circle, partner): tangent types 0-3, intersections 4-5,
_NSAMP = 24       # boundary samples 8..31, terrain points 32..43 (weighted mode)
MAX_SEGMENTS = 4_000_000
"""Segments the weighted crossing graph may test before it gives up (:class:`GraphTooLargeError`):
bounds its time and memory (about 10^6 segments a few seconds, memory in blocks)."""
ZERO_RISK_SEGMENTS = 1_000_000
"""Segments the exact zero-risk graph of ``safest_path`` may test (about ``4 k`` per circle
reached, ``k`` disks; 2 x 10^5 for the benchmarks' k = 1000) before the local graph."""
HORIZON_RADII = 16.0
"""Horizon of the local graphs, in median disk radii (see :class:`TangentGraph`)."""
LOCAL_DISKS = 2000
"""Past this many disks the weighted crossing graph of ``safest_path`` is the local one (its
``O(k)`` long edges per circle, each with its exposure, took minutes on 10^4 zones)."""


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
    zone_w, zone_set : ndarray or None, ZoneSet or None
        Weights of ``zones`` and their risk profiles (row ``i`` is circle ``i``; None: linear).
    upper : float
        An upper bound on the optimal cost (``inf`` if unknown): edges that cannot lie on a path
        of cost ``<= upper`` are never tested.
    max_segments : int
        :meth:`run` raises :class:`GraphTooLargeError` after testing this many segments
        (:data:`MAX_SEGMENTS`), which bounds its time and memory.
    horizon : float, metres
        Common tangents only between circles at most this far apart (gap between the circles);
        ``inf`` (the default) keeps every pair, which makes the graph exact.  A finite horizon
        gives the *local* graph: a path on it is a true path of the graph's kind (zero-risk in
        zero-risk mode), but the shortest one may need a longer tangent.  In zero-risk mode S
        and T still get their tangents to every circle; in weighted mode only the circles
        within the horizon of S or T get their edges from S or to T (``S -> T`` stays).
    """

    def __init__(self, disks: Disks, S: np.ndarray, T: np.ndarray, *, weight: float | None = None,
                 zones: Disks | None = None, zone_w: np.ndarray | None = None,
                 zone_set: ZoneSet | None = None, upper: float = math.inf,
                 max_segments: int = MAX_SEGMENTS, horizon: float = math.inf):
        self.d = disks
        self.S = np.asarray(S, dtype=float)
        self.T = np.asarray(T, dtype=float)
        self.w = weight
        self.zones = zones
        self.zone_w, self.zone_set = zone_w, zone_set
        n = disks.n
        self.P = n + 5
        self.SC, self.TC, self.SX, self.TX, self.SP = n, n + 1, n + 2, n + 3, n + 4
        self.upper = upper
        self.max_segments = int(max_segments)
        self.horizon = float(horizon)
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
        """Exposure of segments ``a[j] -> b[j]`` to the original zones, shape (m,)."""
        return segment_exposures(self.zones, self.zone_w, a, b, self.zone_set)

    def _seg_costs(self, a: np.ndarray, b: np.ndarray, near: np.ndarray | None) -> np.ndarray:
        length = np.hypot(*(b - a).T) if len(a) else np.zeros(0)
        self.stats["segments_tested"] += len(a)
        if self.stats["segments_tested"] > self.max_segments:
            raise GraphTooLargeError(self.stats["segments_tested"], self.max_segments,
                                     "crossing" if self.w is not None else "zero-risk")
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
            keys, pos, kind = self._point_nodes(S, self._seen_from(S), self.SC, self.SX)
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
        if d.terrain is not None:
            # where the circle meets the terrain's sides, and the corners inside it: a crossing
            # along the terrain's edge enters and leaves the zone there
            tp = terrain_points(d.c[i], float(d.r[i]), d.terrain)
            pos = np.vstack([pos, tp])
            keys = np.concatenate([keys, self.key(i, self.SP, 32 + np.arange(len(tp)))])
        ok = d.in_terrain(pos)
        return keys[ok], pos[ok]

    def _sample_edges_from_point(self, P: np.ndarray, relax) -> None:
        """Crossing edges from S to the boundary samples of every circle (within the horizon)."""
        keys, pos = [], []
        for i in self._seen_from(P).tolist():
            k, p = self._samples(i)
            keys.append(k)
            pos.append(p)
        if not keys:
            return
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
        keep_t = self._prune(pos, tk) & (self._seen_from(self.T, i).size > 0)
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
        partners = self._partners(i)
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
                if self.w is None and not d.index:
                    keep &= ~d.covered_points(p, np.full(len(p), i))
                m_idx, ti, p, q = m_idx[keep], ti[keep], p[keep], q[keep]
                if m_idx.size == 0:
                    continue
                # with the index, blocked() marches along the segments from both ends, which
                # finds a start inside another disk (covered_points) and the disks near the
                # circle in its first pieces, and drops the segment there
                near = None if d.index else self._near_circle(i)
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
        tk, tp, tkind = self._point_nodes(self.T, self._seen_from(self.T, i), self.TC, self.TX)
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

    def _seen_from(self, P: np.ndarray, i: int | None = None) -> np.ndarray:
        """The circles (all, or ``[i]``) with edges from ``P`` (S or T): all, or in weighted
        mode with a finite :attr:`horizon` those within it of ``P``."""
        d, idx = self.d, np.arange(self.d.n) if i is None else np.array([i])
        if self.w is None or not math.isfinite(self.horizon) or not idx.size:
            return idx
        gap = np.hypot(*(d.c[idx] - P).T) - d.r[idx]
        return idx[gap <= self.horizon]

    def _partners(self, i: int) -> np.ndarray:
        """The circles not built yet that get common tangents with circle ``i``: every one, or
        with a finite :attr:`horizon` those whose gap to circle ``i`` is at most it."""
        d = self.d
        if math.isfinite(self.horizon):
            ci, ri = d.c[i], float(d.r[i])
            m = ri + self.horizon + float(d.r.max())
            _, cand = d.query_boxes(np.array([[ci[0] - m, ci[1] - m, ci[0] + m, ci[1] + m]]))
            gap = np.hypot(*(d.c[cand] - ci).T) - ri - d.r[cand]
            partners = np.unique(cand[(gap <= self.horizon) & ~self.built[cand]])
        else:
            partners = np.flatnonzero(~self.built)
        return partners[partners != i]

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
            groups = None if self.zone_set is None else self.zone_set.profile_groups(zi)
            expo = arc_exposures(ci, ri, ang[todo], gap[todo], z.c[zi], z.r[zi], self.zone_w[zi],
                                 groups)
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
                return reconstruct(self, parent, gu)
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
