"""Algorithm 2 and Bug2 boundary following: :func:`bug_path` (see
:mod:`riskopt.planners.curvilinear` for the strategies, their bounds and statuses).

``mode="paper"`` (:func:`_run_paper`): follow ST, go round the first zone ST enters ahead (unless
it contains T) to where ST leaves it.  ``mode="boundary"`` (:func:`_run_boundary`): Bug2 on the
union of the grown disks, walking its outer boundary (:class:`_Walker`) from a hit point until ST
is met again closer to T.  Both work on the chords of ST through the disks (:class:`_Chords`).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..geometry import Arc, Rectangle, Straight
from .circles import TWO_PI, arc_inside
from .curvilinear_result import (
    BugMode,
    CurvilinearResult,
    CurvilinearStatus,
    Detour,
    Turn,
    _disks,
    _finish,
    _prepare,
    _Problem,
)
from .disks import Disks

__all__ = ["bug_path"]

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())


# ============================================================================ chords of ST


class _Chords:
    """The chords of ST through the disks, sorted by entry distance, with interval queries."""

    def __init__(self, disks: Disks, S: np.ndarray, T: np.ndarray):
        self.S, self.T = S, T
        self.L = float(math.hypot(*(T - S)))
        self.u = (T - S) / self.L
        self.tol = 10 * disks.eps
        idx, s_in, s_out = disks.chords(S, T)
        order = np.argsort(s_in, kind="stable")
        self.idx, self.s_in, self.s_out = idx[order], s_in[order], s_out[order]
        self.prefmax = np.maximum.accumulate(self.s_out) if len(order) else self.s_out
        self.row = {int(i): j for j, i in enumerate(self.idx.tolist())}

    def point(self, s: float) -> np.ndarray:
        if s >= self.L:
            return self.T.copy()
        return self.S + s * self.u

    def free_ahead(self, s: float) -> bool:
        """Just beyond the point at ``s``, ST is outside every disk."""
        j = int(np.searchsorted(self.s_in, s + self.tol, side="right"))
        return j == 0 or self.prefmax[j - 1] <= s + self.tol

    def inside(self, s: float) -> bool:
        j = int(np.searchsorted(self.s_in, s - self.tol, side="left"))
        return j > 0 and self.prefmax[j - 1] > s + self.tol

    def cover_end(self, s: float) -> float:
        """End of the union of chords covering (or starting at) ``s``."""
        while True:
            j = int(np.searchsorted(self.s_in, s + self.tol, side="right"))
            if j == 0 or self.prefmax[j - 1] <= s + self.tol:
                return s
            s = float(self.prefmax[j - 1])

    def next_hit(self, s: float) -> int | None:
        """Row of the first chord entered at or after ``s``."""
        j = int(np.searchsorted(self.s_in, s - self.tol, side="left"))
        while j < len(self.s_in):
            if self.s_out[j] > s + self.tol:
                return j
            j += 1
        return None


# ============================================================================ Algorithm 2 (paper)


def _paper_arcs(disks: Disks, i: int, A: np.ndarray, u: np.ndarray, S: np.ndarray):
    """Start angle and the ccw / cw sweeps of circle ``i`` from entry A to the exit of ST."""
    c, r = disks.c[i], float(disks.r[i])
    rel = c - S
    hs = float(u[0] * rel[1] - u[1] * rel[0])  # > 0: centre on the left of ST
    h = abs(hs)
    half = math.sqrt(max((r - h) * (r + h), 0.0))
    psi = math.atan2(half, h)
    minor, major = 2 * psi, TWO_PI - 2 * psi
    if hs > 0:
        ccw, cw = minor, -major
    elif hs < 0:
        ccw, cw = major, -minor
    else:
        ccw, cw = math.pi, -math.pi
    theta = math.atan2(A[1] - c[1], A[0] - c[0])
    return theta, ccw, cw


def _order(turn: Turn, len_ccw: float, len_cw: float) -> list[int]:
    if turn is Turn.CCW:
        return [1, -1]
    if turn is Turn.CW:
        return [-1, 1]
    return [1, -1] if len_ccw <= len_cw * (1 + 1e-12) else [-1, 1]


def _run_paper(pb: _Problem, disks: Disks, turn: Turn):
    S, T = pb.S, pb.T
    pieces: list = []
    detours: list = []
    blocked = False
    if pb.S.tolist() == pb.T.tolist():
        return [Straight(S, T)], detours, blocked
    ch = _Chords(disks, S, T)
    cur = S
    s_cur = 0.0
    tol = ch.tol
    for j in range(len(ch.idx)):
        s_in, s_out, i = float(ch.s_in[j]), float(ch.s_out[j]), int(ch.idx[j])
        if s_in < s_cur - tol:
            continue                       # entered behind us (or we are inside it)
        if s_out > ch.L + tol:             # the zone contains T: keep straight
            s_cur = max(s_cur, s_in)
            continue
        A = ch.point(s_in)
        theta, ccw, cw = _paper_arcs(disks, i, A, ch.u, S)
        r = float(disks.r[i])
        chosen = None
        for d in _order(turn, abs(ccw) * r, abs(cw) * r):
            sweep = ccw if d > 0 else cw
            if arc_inside(disks.c[i], r, theta, sweep, pb.terrain, disks.eps):
                chosen = sweep
                break
        zone = int(disks.zone[i])
        if chosen is None:
            blocked = True
            detours.append(Detour((zone,), None, 0.0))
            s_cur = max(s_cur, s_in)
            continue
        if math.hypot(*(A - cur)) > ch.tol:
            pieces.append(Straight(cur, A))
        arc = Arc(disks.c[i], r, theta, chosen)
        pieces.append(arc)
        detours.append(Detour((zone,), Turn.CCW if chosen > 0 else Turn.CW, arc.length))
        cur = ch.point(s_out)
        s_cur = s_out
    if math.hypot(*(T - cur)) > ch.tol or not pieces:
        start = pieces[-1].end if pieces else S
        pieces.append(Straight(start, T))
    return pieces, detours, blocked


# ============================================================================ Bug2 (boundary)


@dataclass
class _Walk:
    arcs: list                 # (disk, start angle, sweep)
    length: float
    leave: float | None        # s of the leave point on ST
    closed: bool               # went once round without a leave point
    fits: bool = True          # inside the terrain
    # for a closed walk: the final approach (arcs up to the nearest point, then straight)
    approach: list | None = None
    approach_len: float = 0.0
    near_point: np.ndarray | None = None


class _Walker:
    """Walks the outer boundary of the union of ``disks`` (exact arcs, canonical vertices)."""

    def __init__(self, disks: Disks, ch: _Chords):
        self.d = disks
        self.ch = ch
        self.tol_a = 1e-10
        self._nbr: dict[int, tuple] = {}
        self._qang: dict[int, float] = {}

    def neighbor_data(self, i: int):
        got = self._nbr.get(i)
        if got is not None:
            return got
        d = self.d
        nb = d.neighbors(i)
        keep, pts0, pts1 = [], [], []
        for m in nb.tolist():
            pts = d.intersections(i, m)
            if len(pts) == 2:
                keep.append(m)
                pts0.append(pts[0])
                pts1.append(pts[1])
        nbk = np.array(keep, dtype=int)
        if keep:
            p0, p1 = np.array(pts0), np.array(pts1)
            ci = d.c[i]
            a0 = np.arctan2(p0[:, 1] - ci[1], p0[:, 0] - ci[0])
            a1 = np.arctan2(p1[:, 1] - ci[1], p1[:, 0] - ci[0])
            low = i < nbk  # row 0 is where circle i enters disk m going counter-clockwise
            ent_ccw = np.where(low, a0, a1)
            ex_ccw = np.where(low, a1, a0)
            ent_pt = np.where(low[:, None], p0, p1)
            ex_pt = np.where(low[:, None], p1, p0)
        else:
            ent_ccw = ex_ccw = np.zeros(0)
            ent_pt = ex_pt = np.zeros((0, 2))
        got = (nbk, ent_ccw, ex_ccw, ent_pt, ex_pt, {m: j for j, m in enumerate(keep)})
        self._nbr[i] = got
        return got

    def exit_angle(self, i: int) -> float | None:
        """Angle on circle i of the point where ST leaves disk i (None if ST does not)."""
        if i in self._qang:
            return self._qang[i]
        row = self.ch.row.get(i)
        val = None
        if row is not None:
            q = self.ch.point(min(float(self.ch.s_out[row]), self.ch.L))
            c = self.d.c[i]
            val = math.atan2(q[1] - c[1], q[0] - c[0])
        self._qang[i] = val
        return val

    def _norm(self, tau: np.ndarray | float):
        tau = np.mod(tau, TWO_PI)
        return np.where(tau > TWO_PI - self.tol_a, 0.0, tau)

    def walk(self, i0: int, theta0: float, d: int, s_hit: float, H: np.ndarray) -> _Walk:
        D = self.d
        ch = self.ch
        tol_a = self.tol_a
        i, th = i0, theta0
        arcs: list = []
        total = 0.0
        max_steps = 12 * D.n + 20
        for _ in range(max_steps):
            ri = float(D.r[i])
            ci = D.c[i]
            nbk, ent_ccw, ex_ccw, ent_pt, ex_pt, _ = self.neighbor_data(i)
            if d > 0:
                a_ent, a_ex, p_ent = ent_ccw, ex_ccw, ent_pt
            else:
                a_ent, a_ex, p_ent = ex_ccw, ent_ccw, ex_pt
            if len(nbk):
                te = self._norm(d * (a_ent - th))
                tx = self._norm(d * (a_ex - th))
                inside = (tx < te) & (tx > tol_a)
                ev = np.where(inside, 0.0, te)
                tau = float(ev.min())
            else:
                ev = np.zeros(0)
                tau = TWO_PI
            # a leave point on this arc?
            qa = self.exit_angle(i)
            if qa is not None:
                row = ch.row[i]
                s_out = float(ch.s_out[row])
                tq = float(self._norm(d * (qa - th)))
                if (tq <= tau + tol_a and s_out > s_hit + ch.tol and s_out <= ch.L + ch.tol
                        and ch.free_ahead(min(s_out, ch.L))):
                    if tq * ri > 0:
                        arcs.append((i, th, d * tq))
                    return _Walk(arcs, total + tq * ri, min(s_out, ch.L), False)
            # back at the hit point?
            if abs(math.hypot(H[0] - ci[0], H[1] - ci[1]) - ri) <= 1e-9 * D.scale:
                th_h = math.atan2(H[1] - ci[1], H[0] - ci[0])
                tH = float(self._norm(d * (th_h - th)))
                if tH * ri <= 1e3 * D.eps and total <= 1e3 * D.eps:
                    tH = TWO_PI                # we are at H: back to it after a full turn
                if tH <= tau + tol_a and total + tH * ri > 1e3 * D.eps:
                    if tH * ri > 0:
                        arcs.append((i, th, d * tH))
                    return _Walk(arcs, total + tH * ri, None, True)
            if not len(nbk):
                # an isolated circle and H not on it: cannot happen; give up
                break
            if tau * ri > 0:
                arcs.append((i, th, d * tau))
            total += tau * ri
            # switch to the outermost circle through the event point
            cand = np.flatnonzero(ev <= tau + tol_a)
            P = p_ent[cand[0]] if not inside[cand[0]] else ci + ri * np.array(
                [math.cos(th + d * tau), math.sin(th + d * tau)])
            n_i = (P - ci) / ri
            best, best_val = None, math.inf
            for j in cand.tolist():
                m = int(nbk[j])
                n_m = (P - D.c[m]) / D.r[m]
                phi = math.atan2(n_i[0] * n_m[1] - n_i[1] * n_m[0], n_i @ n_m)
                if d * phi < best_val:
                    best, best_val = m, d * phi
            # the angle on the new circle of the vertex: its own cached value
            m = best
            nb_m = self.neighbor_data(m)
            jm = nb_m[5].get(i)
            if jm is not None:
                th = float(nb_m[2][jm] if d > 0 else nb_m[1][jm])
            else:
                th = math.atan2(P[1] - D.c[m][1], P[0] - D.c[m][0])
            i = m
        logger.warning("boundary walk did not close after %d steps; crossing instead", max_steps)
        return _Walk(arcs, total, None, False, fits=False)


def _nearest_on_arcs(disks: Disks, arcs: list, P: np.ndarray):
    """Nearest point to P on a chain of arcs: (index of arc, travel angle on it, point, dist)."""
    best = (0, 0.0, None, math.inf)
    for k, (i, th, sw) in enumerate(arcs):
        c, r = disks.c[i], float(disks.r[i])
        span = abs(sw)
        d = 1.0 if sw >= 0 else -1.0
        cands = [0.0, span]
        dv = P - c
        if math.hypot(*dv) > 0:
            t = float(np.mod(d * (math.atan2(dv[1], dv[0]) - th), TWO_PI))
            if t <= span:
                cands.append(t)
        for t in cands:
            q = c + r * np.array([math.cos(th + d * t), math.sin(th + d * t)])
            dist = math.hypot(*(P - q))
            if dist < best[3]:
                best = (k, t, q, dist)
    return best


def _approach(disks: Disks, w: _Walk, T: np.ndarray) -> None:
    """For a closed walk: the arcs from the hit point to the loop's nearest point to T."""
    k, t, q, dist = _nearest_on_arcs(disks, w.arcs, T)
    arcs = list(w.arcs[:k])
    i, th, sw = w.arcs[k] if w.arcs else (None, 0.0, 0.0)
    if w.arcs and t > 0:
        arcs.append((i, th, math.copysign(t, sw)))
    w.approach = arcs
    w.approach_len = sum(abs(a[2]) * float(disks.r[a[0]]) for a in arcs)
    w.near_point = q


def _walk_fits(disks: Disks, arcs: list) -> bool:
    if disks.terrain is None:
        return True
    return all(arc_inside(disks.c[i], float(disks.r[i]), th, sw, disks.terrain, disks.eps)
               for i, th, sw in arcs)


def _walk_dir(walker: _Walker, walks: dict, d: int, hit: tuple, T: np.ndarray) -> _Walk:
    """The walk from a hit point in direction ``d`` (cached in ``walks``), terrain-checked."""
    if d not in walks:
        i, theta, s_h, H = hit
        disks = walker.d
        w = walker.walk(i, theta, d, s_h, H)
        if w.closed:
            _approach(disks, w, T)
            w.fits = w.fits and _walk_fits(disks, w.approach)
        else:
            w.fits = w.fits and _walk_fits(disks, w.arcs)
        walks[d] = w
    return walks[d]


def _score(w: _Walk, ch: _Chords, T: np.ndarray) -> float:
    """Length of a walk plus a lower bound of the rest (for ``turn="shorter"``)."""
    if w.closed:
        return w.approach_len + math.hypot(*(T - w.near_point))
    if w.leave is None:
        return math.inf
    return w.length + (ch.L - w.leave)


def _run_boundary(pb: _Problem, disks: Disks, turn: Turn):
    """Bug2 on the union; ``turn`` chooses the way round at each hit point (see bug_path)."""
    S, T = pb.S, pb.T
    pieces: list = []
    detours: list = []
    blocked = False
    crossed = False
    if S.tolist() == T.tolist():
        return [Straight(S, T)], detours, blocked, crossed
    ch = _Chords(disks, S, T)
    walker = _Walker(disks, ch)

    def add_straight(b: np.ndarray) -> None:
        a = pieces[-1].end if pieces else S
        if math.hypot(*(b - a)) <= ch.tol:
            return
        if pieces and isinstance(pieces[-1], Straight):   # consecutive pieces of ST: merge
            pieces[-1] = Straight(pieces[-1].a, b)
        else:
            pieces.append(Straight(a, b))

    def add_arcs(arcs: list) -> None:
        for i, th, sw in arcs:
            if abs(sw) * float(disks.r[i]) > 0:
                pieces.append(Arc(disks.c[i], float(disks.r[i]), th, sw))

    s = 0.0
    if ch.inside(0.0):
        s = ch.cover_end(0.0)
        add_straight(ch.point(s))
        crossed = True
    while s < ch.L - ch.tol:
        j = ch.next_hit(s)
        if j is None:
            break
        s_h = max(float(ch.s_in[j]), s)
        i = int(ch.idx[j])
        H = ch.point(s_h)
        add_straight(H)
        theta = math.atan2(H[1] - disks.c[i][1], H[0] - disks.c[i][0])
        walks: dict[int, _Walk] = {}
        hit = (i, theta, s_h, H)
        if turn is Turn.SHORTER:
            wc = _walk_dir(walker, walks, 1, hit, T)
            ww = _walk_dir(walker, walks, -1, hit, T)
            order = [1, -1] if _score(wc, ch, T) <= _score(ww, ch, T) * (1 + 1e-12) else [-1, 1]
        else:
            order = [1, -1] if turn is Turn.CCW else [-1, 1]
        chosen = None
        for d in order:
            w = _walk_dir(walker, walks, d, hit, T)
            if w.fits and (w.closed or w.leave is not None):
                chosen = (d, w)
                break
        if chosen is None:
            blocked = True
            crossed = True
            detours.append(Detour((int(disks.zone[i]),), None, 0.0))
            s = ch.cover_end(s_h)
            add_straight(ch.point(s))
            continue
        d, w = chosen
        arcs = w.approach if w.closed else w.arcs
        add_arcs(arcs)
        zs_seq: list[int] = []
        for a in arcs:
            z = int(disks.zone[a[0]])
            if not zs_seq or zs_seq[-1] != z:
                zs_seq.append(z)
        if not zs_seq:
            zs_seq = [int(disks.zone[i])]
        detours.append(Detour(tuple(zs_seq), Turn.CCW if d > 0 else Turn.CW,
                              w.approach_len if w.closed else w.length))
        if w.closed:
            crossed = True
            add_straight(T)
            return pieces, detours, blocked, crossed
        s = float(w.leave)
    add_straight(T)
    return pieces, detours, blocked, crossed


# ============================================================================ public: bug_path


def bug_path(zones: Any, start: Any, goal: Any, *, mode: BugMode | str = "paper",
             turn: Turn | str = "shorter", clearance: float = 0.0,
             terrain: Rectangle | None = None) -> CurvilinearResult:
    """Algorithm 2 (``mode="paper"``) or Bug2 boundary following (``mode="boundary"``).

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
        Circle zones only.
    start, goal : array_like, shape (2,), metres
        S and T.
    mode : {"paper", "boundary"}, keyword-only
        ``"paper"``: Algorithm 2 as written -- at the first zone boundary ST enters ahead, keep
        straight if the zone contains T, else follow that circle to where ST leaves it.
        ``"boundary"``: Bug2 on the union of the disks (follow the union's outer boundary until ST
        is met again closer to T, then continue).  See the module docstring.
    turn : {"shorter", "ccw", "cw"}, keyword-only
        Way round each detour.  ``"shorter"``: in paper mode the shorter arc of each detour (both
        computed; ties go counter-clockwise); in boundary mode, per hit point the way whose walk
        plus the rest of ST is shorter, and the result is also compared with the all-ccw and
        all-cw walks, the shortest kept.
    clearance : float, metres, >= 0, keyword-only
        Circles are followed at radius ``r + clearance``.
    terrain : Rectangle, optional, keyword-only
        A detour that would leave the terrain takes the other way round; if neither fits, the path
        crosses along ST and the status is ``terrain-blocked``.

    Returns
    -------
    CurvilinearResult

    Notes
    -----
    Cost: the chords of ST through all zones come from one vectorized pass, then a sort:
    ``O(k log k)`` for paper mode (a naive version re-tests every zone at every step,
    ``O(k m)`` for ``m`` detours).  Boundary mode adds an STRtree of the disks and, per circle
    visited on the union's boundary, one tree query for its neighbours.

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> zs = ZoneSet.from_circles([[5, 0]], [1.0])
    >>> res = bug_path(zs, [0, 0], [10, 0])           # ST through the centre: half a circle
    >>> round(res.length, 9) == round(8 + 3.141592653589793, 9), res.status.value
    (True, 'zero-risk')
    >>> res.detours[0].turn.value                      # a tie goes counter-clockwise
    'ccw'
    >>> bug_path(zs, [0, 1], [10, 1]).length           # tangent: no detour
    10.0
    >>> bug_path(zs, [0, 0], [10, 0], clearance=0.5).clearance   # the result keeps its clearance
    0.5
    >>> two = ZoneSet.from_circles([[4, 0], [5.5, 0]], [1.0, 1.0])   # overlapping zones
    >>> bug_path(two, [0, 0], [10, 0]).status.value    # the paper's arc crosses the other zone
    'through-zone'
    >>> bug_path(two, [0, 0], [10, 0], mode="boundary").status.value
    'zero-risk'
    """
    m = BugMode.coerce(mode, "mode")
    tr = Turn.coerce(turn, "turn")
    pb = _prepare(zones, start, goal, clearance, terrain)
    return _bug(pb, m, tr)


def _bug(pb: _Problem, m: BugMode, tr: Turn, *, index: bool = True) -> CurvilinearResult:
    if m is BugMode.PAPER:
        # every circle counts (Algorithm 2 goes round a zone inside another one if ST enters it
        # ahead); identical circles need no merging (the copy's entry is then behind)
        zs = pb.zones
        disks = Disks(zs.centers, zs.radii + pb.clearance, zs.circle_ids, scale=pb.scale,
                      terrain=pb.terrain, merge_identical=False, index=index)
        pieces, detours, blocked = _run_paper(pb, disks, tr)
        stats = {"method": "bug-paper", "disks": disks.n}
    else:
        disks = _disks(pb, drop_contained=True, index=index)
        pieces, detours, blocked, _ = _run_boundary(pb, disks, tr)
        if tr is Turn.SHORTER:
            for alt in (Turn.CCW, Turn.CW):
                p2, d2, b2, _ = _run_boundary(pb, disks, alt)
                l1 = math.fsum(p.length for p in pieces)
                l2 = math.fsum(p.length for p in p2)
                if (b2, l2 * (1 + 1e-12)) < (blocked, l1):
                    pieces, detours, blocked = p2, d2, b2
        stats = {"method": "bug-boundary", "disks": disks.n}
    status = CurvilinearStatus.TERRAIN_BLOCKED if blocked else None
    return _finish(pb, pieces, detours, status, stats)
