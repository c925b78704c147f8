r"""Curvilinear strategies (Section V of the paper): Algorithm 2, boundary following, safest paths.

Three planners from a start ``S`` to a goal ``T`` among circular zones, all returning a
:class:`CurvilinearResult` whose path is made of exact :class:`~riskopt.geometry.Straight` and
:class:`~riskopt.geometry.Arc` pieces (arcs are arcs, never polygons), with its exact exposure
(linear metric; other metrics through ``path_exposure(result.path, zones, metric=...)``).

:func:`bug_path` with ``mode="paper"``
    Algorithm 2 as written.  Follow the segment ST; at the first zone boundary that ST enters
    ahead, keep straight if the zone contains T, otherwise follow that circle (radius
    ``r + clearance``) to the point where ST leaves it, and continue on ST.  Each zone is gone round
    at most once, so the path has at most ``2 m + 1`` pieces for ``m <= k`` detours, and
    (Theorem 5) zero risk when the zones are pairwise disjoint and S, T lie outside them.  With
    overlapping zones the arcs may cross other zones; that risk is reported exactly.

:func:`bug_path` with ``mode="boundary"``
    Bug2 (Lumelsky and Stepanov) on the union of the (grown) disks, with ST as the M-line: at a hit
    point, follow the outer boundary of the union -- arcs of several circles joined at their
    intersection points -- until ST is met again closer to T where moving along ST towards T
    leaves the union; then continue on ST.  Zero risk whenever S and T are outside all zones and T
    is not enclosed by a zone component.  Length at most ``|ST| + sum_i n_i p_i / 2`` (Bug2's
    bound: ``p_i`` the perimeter of the outer boundary of component ``i``, ``n_i`` the number of
    times ST crosses it).  Where S is inside the union the path first leaves along ST; where T
    cannot be reached without risk (T inside a zone or enclosed), the walk goes once round the
    component and the final approach enters along the shortest straight line from its boundary
    to T.

:func:`safest_path`
    The exact shortest zero-risk path when one exists: common-tangent segments and boundary arcs,
    found by A* on the tangent visibility graph (built lazily, one circle at a time, pruned with
    an upper bound from the boundary-following path; see *Notes* there).  When none exists (S or
    T inside a zone, zones closing the terrain, T enclosed), or when ``risk_weight`` is given, it
    minimises ``length + risk_weight * exposure`` over the graph extended with crossing edges,
    and certifies the result with a proven lower bound on the continuous optimum
    (``stats["lower_bound"]``, ``stats["relative_gap"]``); :func:`safest_tradeoff` sweeps the
    weight.

``clearance`` grows every circle by that many metres for the geometry (the path keeps at least
that distance from every zone); exposure is always measured against the zones as given.
``terrain`` (a :class:`~riskopt.geometry.Rectangle`) must contain S and T; paths stay inside it.

**Sampling.**  ``result.sample(max_deviation)`` (that is, ``result.path.sample(max_deviation,
avoid=zones)``) gives a polyline within ``max_deviation`` of the path that enters no zone the
path does not enter, so the polyline of a zero-risk result is zero-risk (up to a documented
rounding-level penetration, see :meth:`~riskopt.geometry.Path.sample`): arcs are sampled
circumscribed, split at their point nearest to each neighbouring zone, and refined locally where a
sampled segment still enters a zone.  The plain ``result.path.sample(max_deviation)``
(circumscribed) stays outside the zone each arc goes round, but can enter a neighbouring zone
where the exact path passes within ``max_deviation`` of it (e.g. through a gap narrower than that
between two zones); it is zero-risk when ``clearance >= max_deviation`` and the path keeps the
clearance (every zero-risk boundary or safest path; paper-mode paths when the grown disks are
disjoint).

Statuses (:class:`CurvilinearStatus`):

====================  ==========================================================================
``zero-risk``         the path enters no zone (exposure below ``1e-12 max(1, r_max²)``);
                      for :func:`safest_path`: the shortest such path, exactly
``through-zone``      the strategy's path enters zones (paper-mode arcs through overlaps, S or T
                      inside a zone, T enclosed by a zone component)
``terrain-blocked``   a detour fitted in the terrain neither way round; the path crossed the
                      zone(s) along ST instead (:func:`bug_path`)
``no-zero-risk-path`` :func:`safest_path`: no path keeps ``clearance`` from every zone (with
                      ``clearance = 0``: no zero-risk path exists); the path minimises
                      ``length + w * exposure`` on the crossing graph (``w`` in ``stats``)
``weighted``          :func:`safest_path` with ``risk_weight``: the minimiser of
                      ``length + risk_weight * exposure`` on the crossing graph
====================  ==========================================================================
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import Choice, as_float, as_point, nonnegative
from ..errors import InfeasibleProblemError, RiskoptTypeError, ValidationError
from ..exposure import path_exposure
from ..geometry import Arc, Path, Rectangle, Straight
from ..results import Status
from ..zones import ZoneSet, as_zoneset
from .graph import TWO_PI, Disks, TangentGraph, arc_inside

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())

__all__ = [
    "BugMode",
    "Turn",
    "CurvilinearStatus",
    "Detour",
    "CurvilinearResult",
    "bug_path",
    "safest_path",
    "safest_tradeoff",
    "DEFAULT_RISK_WEIGHT",
]

DEFAULT_RISK_WEIGHT = 100.0
"""Default ``risk_weight`` times the mean zone radius: a crossing of a zone of radius ``r``
through its centre (linear exposure ``r²``) costs as much as ``100 r`` of extra length."""


class BugMode(Choice):
    """How :func:`bug_path` goes round a zone (accepts the string names)."""

    PAPER = "paper"
    BOUNDARY = "boundary"


class Turn(Choice):
    """Which way round: ``cw``, ``ccw``, or ``shorter`` (both computed, ties go ``ccw``)."""

    CW = "cw"
    CCW = "ccw"
    SHORTER = "shorter"


class CurvilinearStatus(Status):
    """Outcome of a curvilinear planner (see the module docstring; accepts the string names).

    Every status carries a path (``has_solution`` is always True: a ``terrain-blocked`` path
    crosses the zones along ST, a ``no-zero-risk-path`` one is the best length/risk compromise
    found).  Only ``zero-risk`` is optimal in the risk: a ``weighted`` or ``no-zero-risk-path``
    path is the optimum over the crossing graph, an upper bound on the continuous optimum with an
    a-posteriori certificate (``stats["relative_gap"]``), not a proven optimum.

    Examples
    --------
    >>> [(s.name, s.has_solution, s.is_optimal) for s in CurvilinearStatus]
    [('zero-risk', True, True), ('through-zone', True, False), ('terrain-blocked', True, False),
     ('no-zero-risk-path', True, False), ('weighted', True, False)]
    """

    ZERO_RISK = "zero-risk"
    THROUGH_ZONE = "through-zone"
    TERRAIN_BLOCKED = "terrain-blocked"
    NO_ZERO_RISK_PATH = "no-zero-risk-path"
    WEIGHTED = "weighted"


@dataclass(frozen=True)
class Detour:
    """One detour of a path.

    Attributes
    ----------
    zones : tuple of int
        Indices (in the zone set) of the zones whose boundaries the detour follows, in order.
    turn : Turn or None
        ``Turn.CCW`` (zone on the left) or ``Turn.CW``; None when the zone was crossed along ST
        because no detour fitted in the terrain.
    length : float, metres
        Length of the boundary-following part (0 for a crossing).
    """

    zones: tuple[int, ...]
    turn: Turn | None
    length: float


@dataclass(frozen=True)
class CurvilinearResult:
    """Result of :func:`bug_path` or :func:`safest_path`.

    Attributes
    ----------
    path : Path
        Exact Straight and Arc pieces from the start to the goal.
    length : float, metres
    exposure : float, m²
        Exact linear-metric exposure of ``path`` to the zones (``path_exposure(path, zones)``).
    per_zone : ndarray, shape (k,)
        Contribution of each zone, in the zone set's order.
    detours : tuple of Detour
    status : CurvilinearStatus
    stats : dict
        Planner statistics (method, graph sizes, bounds, the risk weight used, ...).  For the
        crossing graph of :func:`safest_path` also ``cost``, ``lower_bound``, ``gap`` and
        ``relative_gap``: the a-posteriori optimality certificate (see its *Notes*).
    zones : ZoneSet or None
        The zones the path was planned against (as given, without the clearance); used by
        :meth:`sample`.  Not compared.
    clearance : float, metres
        The clearance the path was planned with (the ``clearance`` given to :func:`bug_path`,
        :func:`safest_path` or :func:`safest_tradeoff`): circles were followed at ``r +
        clearance``, so a zero-risk path smoothed within a corridor of ``clearance`` stays
        zero-risk.
    """

    path: Path
    length: float
    exposure: float
    per_zone: np.ndarray
    detours: tuple[Detour, ...]
    status: CurvilinearStatus
    stats: dict = field(default_factory=dict, compare=False)
    zones: ZoneSet | None = field(default=None, compare=False, repr=False)
    clearance: float = 0.0

    def sample(self, max_deviation: float) -> np.ndarray:
        """A polyline within ``max_deviation`` metres of the path that enters no zone the path
        does not enter: ``path.sample(max_deviation, avoid=zones)``.

        So the polyline of a zero-risk result has zero risk (up to rounding: a penetration depth
        of at most ``2e-12`` times the coordinate scale, see :meth:`~riskopt.geometry.Path.sample`).
        To keep a clearance ``c`` as well, use ``path.sample(d, avoid=zones.inflated(c))``.
        Without known zones (``zones`` is None) this is the plain circumscribed sampling.

        Parameters
        ----------
        max_deviation : float, metres, > 0

        Returns
        -------
        ndarray, shape (m, 2)

        Examples
        --------
        >>> from riskopt.zones import ZoneSet
        >>> from riskopt.exposure import path_exposure
        >>> zs = ZoneSet.from_circles([[0, 0], [2.01, 0], [-2.01, 0]], [1.0, 1.0, 1.0])
        >>> res = safest_path(zs, [0, -3], [0, 3])
        >>> res.exposure, path_exposure(res.path.sample(0.1), zs).total > 1e-3
        (0.0, True)
        >>> path_exposure(res.sample(0.1), zs).total < 1e-20
        True
        """
        return self.path.sample(max_deviation, avoid=self.zones)

    def cost(self, risk_weight: float) -> float:
        """``length + risk_weight * exposure``.

        Examples
        --------
        >>> from riskopt.zones import ZoneSet
        >>> res = bug_path(ZoneSet([]), [0, 0], [3, 4])
        >>> res.cost(2.0)
        5.0
        """
        return self.length + float(risk_weight) * self.exposure


# ============================================================================ preparation


@dataclass
class _Problem:
    zones: ZoneSet
    S: np.ndarray
    T: np.ndarray
    clearance: float
    terrain: Rectangle | None
    scale: float
    r_max: float
    cache: dict = field(default_factory=dict)


def _prepare(zones: Any, start: Any, goal: Any, clearance: Any, terrain: Any) -> _Problem:
    zs = as_zoneset(zones)
    if len(zs.polygon_ids):
        raise ValidationError("zones", "must contain only circle zones (the curvilinear planners "
                              "follow circle boundaries)", f"{len(zs.polygon_ids)} polygon zone(s)")
    S = as_point(start, "start")
    T = as_point(goal, "goal")
    c = nonnegative(clearance, "clearance")
    if terrain is not None and not isinstance(terrain, Rectangle):
        raise RiskoptTypeError(f"terrain must be a Rectangle or None, got {terrain!r}")
    if terrain is not None:
        for name, p in (("start", S), ("goal", T)):
            if not terrain.contains(p):
                raise InfeasibleProblemError(
                    name, f"must lie in the terrain x in [{terrain.x_min}, {terrain.x_max}], "
                    f"y in [{terrain.y_min}, {terrain.y_max}]", p.tolist())
    scale = max(1.0, float(np.max(np.abs(S))), float(np.max(np.abs(T))))
    if len(zs.radii):
        scale = max(scale, float(np.max(np.abs(zs.centers) + zs.radii[:, None])) + c)
    if terrain is not None:
        scale = max(scale, *(abs(v) for v in terrain.as_tuple()))
    r_max = float(zs.radii.max()) if len(zs.radii) else 0.0
    return _Problem(zs, S, T, c, terrain, scale, r_max)


def _disks(pb: _Problem, *, drop_contained: bool, index: bool = True) -> Disks:
    zs = pb.zones
    return Disks(zs.centers, zs.radii + pb.clearance, zs.circle_ids, scale=pb.scale,
                 terrain=pb.terrain, drop_contained=drop_contained, index=index)


def _finish(pb: _Problem, pieces: list, detours: list, status: CurvilinearStatus | None,
            stats: dict) -> CurvilinearResult:
    if not pieces:
        pieces = [Straight(pb.S, pb.T)]
    path = Path(tuple(pieces))
    rep = path_exposure(path, pb.zones)
    # path_exposure's arc quadrature can return -1e-30 for an arc grazing a zone; clamp
    per_zone = np.maximum(np.asarray(rep.per_zone, dtype=float), 0.0)
    per_zone.setflags(write=False)
    total = math.fsum(per_zone.tolist())
    if status is None:
        tol = 1e-12 * max(1.0, pb.r_max ** 2)
        status = CurvilinearStatus.ZERO_RISK if total <= tol else CurvilinearStatus.THROUGH_ZONE
    return CurvilinearResult(path, path.length, total, per_zone, tuple(detours), status, stats,
                             pb.zones, pb.clearance)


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


# ============================================================================ public: safest_path


def _default_weight(pb: _Problem) -> float:
    r = pb.zones.radii
    return DEFAULT_RISK_WEIGHT / float(np.mean(r)) if len(r) else 0.0


def _graph_result(pb: _Problem, gp, status: CurvilinearStatus, stats: dict) -> CurvilinearResult:
    detours = [Detour((int(zone),), Turn.CCW if sw > 0 else Turn.CW, length)
               for zone, sw, length in gp.arcs]
    stats = {**stats, **gp.stats, "graph_cost": gp.cost}
    return _finish(pb, list(gp.pieces), detours, status, stats)


# ============================================================================ lower bound


_SLAB_COLUMNS = 512
"""Strips of the terrain's cross-section bound (see :func:`_slab_floor`)."""


def _zone_floors(pb: _Problem) -> tuple[np.ndarray, np.ndarray]:
    r"""Per zone, a lower bound on the linear exposure of *every* path from S to T, and whether
    the zone contains S or T.

    With ``d(s)`` the distance of the path's point to the zone's centre, ``|d'| <= 1``, so for
    ``Psi(d) = (r - d)_+^2 / 2`` (``-Psi' = (r - d)_+`` the density) the exposure of a piece
    running from ``d0`` to ``d1`` is ``>= |Psi(d0) - Psi(d1)|``.  A path reaching at most
    ``t = max d`` has exposure ``>= A(t) = Psi(d_S) + Psi(d_T) - 2 Psi(t)`` (out to ``t`` and
    back) and ``>= B(t) = (r - t) |ST|`` (density ``>= r - t`` all along); ``A`` increases and
    ``B`` decreases in ``t``, so ``min_t max(A, B)`` over ``t in [max(d_S, d_T), r]`` is a bound:
    ``|ST| s*`` at the crossing ``s* = r - t``, root of ``s² + |ST| s = Psi(d_S) + Psi(d_T)``,
    or ``|Psi(d_S) - Psi(d_T)|`` when the crossing lies beyond ``t = max(d_S, d_T)``.
    """
    zs = pb.zones
    c, r = zs.centers, zs.radii
    if not len(r):
        return np.zeros(0), np.zeros(0, dtype=bool)
    dS = np.hypot(*(c - pb.S).T)
    dT = np.hypot(*(c - pb.T).T)
    psS = 0.5 * np.clip(r - dS, 0.0, None) ** 2
    psT = 0.5 * np.clip(r - dT, 0.0, None) ** 2
    L = float(math.hypot(*(pb.T - pb.S)))
    s_max = np.clip(r - np.maximum(dS, dT), 0.0, None)
    tot = psS + psT
    s_star = 2 * tot / (L + np.sqrt(L * L + 4 * tot)) if L > 0 else np.sqrt(tot)
    floor = np.where(s_star < s_max, L * s_star, np.abs(psS - psT))
    return zs.weights * floor, (dS < r) | (dT < r)


def _slab_floor(pb: _Problem, axis: int, keep: np.ndarray) -> float:
    r"""``∫ m(x) dx`` over the strip between S and T along ``axis`` (0: x), a lower bound with
    ``m(x)`` the smallest linear density (zones ``keep``) on the terrain's cross-section at ``x``.

    Per column ``[x0, x1]`` (``_SLAB_COLUMNS`` of them), a zone's density at ``(x, y)`` is at least
    ``w (r - hypot(a, y - c_y))_+`` with ``a = max(|x0 - c_x|, |x1 - c_x|)``; the sum of these over
    the zones is concave between the points where a term vanishes, so its minimum over
    ``y in [y_min, y_max]`` is at one of those points or an end: exact, no sampling in ``y``.
    """
    tr = pb.terrain
    zs = pb.zones
    lo_hi = ((tr.x_min, tr.x_max), (tr.y_min, tr.y_max))
    lo, hi = sorted((float(pb.S[axis]), float(pb.T[axis])))
    ylo, yhi = lo_hi[1 - axis]
    if hi <= lo or not np.any(keep):
        return 0.0
    xs = np.linspace(lo, hi, _SLAB_COLUMNS + 1)
    boxes = np.zeros((_SLAB_COLUMNS, 4))
    boxes[:, axis], boxes[:, 2 + axis] = xs[:-1], xs[1:]
    boxes[:, 1 - axis], boxes[:, 3 - axis] = ylo, yhi
    col, zi = zs.query_boxes(boxes)          # circle zones only: tree index = zone index
    ok = keep[zi]
    col, zi = col[ok], zi[ok]
    cx, cy = zs.centers[zi, axis], zs.centers[zi, 1 - axis]
    a = np.maximum(np.abs(xs[col] - cx), np.abs(xs[col + 1] - cx))
    r, w = zs.radii[zi], zs.weights[zi]
    live = a < r
    col, cy, a, r, w = col[live], cy[live], a[live], r[live], w[live]
    if not col.size:
        return 0.0
    half = np.sqrt((r - a) * (r + a))
    order = np.argsort(col, kind="stable")
    col, cy, a, r, w, half = col[order], cy[order], a[order], r[order], w[order], half[order]
    starts = np.searchsorted(col, np.arange(_SLAB_COLUMNS), side="left")
    ends = np.searchsorted(col, np.arange(_SLAB_COLUMNS), side="right")
    m = np.zeros(_SLAB_COLUMNS)
    full = np.flatnonzero(ends > starts)
    for i in full.tolist():
        sl = slice(starts[i], ends[i])
        yb = np.concatenate([[ylo, yhi], np.clip(cy[sl] - half[sl], ylo, yhi),
                             np.clip(cy[sl] + half[sl], ylo, yhi)])
        dens = w[sl][None, :] * np.clip(r[sl][None, :] - np.hypot(a[sl][None, :],
                                                                    yb[:, None] - cy[sl][None, :]),
                                        0.0, None)
        m[i] = float(dens.sum(axis=1).min())
    return float(np.dot(m, np.diff(xs)))


def _lower_bound(pb: _Problem, w: float) -> float:
    r"""A proven lower bound on ``min over all paths of length + w * exposure`` (linear metric,
    paths in the terrain): the largest of

    * ``|ST| + w sum_j F_j`` with ``F_j`` from :func:`_zone_floors`;
    * with a terrain, per axis: ``|S_x - T_x| + w ∫ m(x) dx + w sum_{j in A} F_j`` (``m`` from
      :func:`_slab_floor` without the zones ``A`` that contain S or T), and the same with every
      zone in ``m`` and no ``F_j``.  (``phi(x)``, ``phi' = 1 + w m(x)``, has gradient at most
      ``1 + w`` density in the terrain, so ``∫ (1 + w ρ) ds >= phi(T_x) - phi(S_x)``.)
    """
    if "floors" not in pb.cache:
        F, in_st = _zone_floors(pb)
        slabs = []
        if pb.terrain is not None and len(F):
            for axis in (0, 1):
                d = abs(float(pb.T[axis] - pb.S[axis]))
                slabs.append((d, _slab_floor(pb, axis, np.ones(len(F), dtype=bool)), 0.0))
                if np.any(in_st):
                    slabs.append((d, _slab_floor(pb, axis, ~in_st), math.fsum(F[in_st].tolist())))
        pb.cache["floors"] = (math.fsum(F.tolist()), slabs)
    f_all, slabs = pb.cache["floors"]
    L = float(math.hypot(*(pb.T - pb.S)))
    return max([L + w * f_all] + [d + w * (m + f) for d, m, f in slabs])


def _certify(res: CurvilinearResult, pb: _Problem, w: float) -> CurvilinearResult:
    lb = _lower_bound(pb, w)
    cost = res.cost(w)
    res.stats.update({"cost": cost, "lower_bound": lb, "gap": max(cost - lb, 0.0),
                      "relative_gap": max(cost - lb, 0.0) / cost if cost > 0 else 0.0})
    return res


def _weighted(pb: _Problem, disks: Disks, w: float, status: CurvilinearStatus, stats: dict,
              upper: float = math.inf) -> CurvilinearResult:
    S, T = pb.S, pb.T
    zs = pb.zones
    zd = Disks(zs.centers, zs.radii, zs.circle_ids, scale=pb.scale, merge_identical=False)
    zw = np.asarray(zs.weights, dtype=float)
    probe = TangentGraph(disks, S, T, weight=w, zones=zd, zone_w=zw)
    j_st = float(math.hypot(*(T - S)) + w * probe.seg_exposure(S[None, :], T[None, :])[0])
    ub = min(j_st, upper)
    keep = (np.hypot(*(disks.c - S).T) + np.hypot(*(disks.c - T).T) - 2 * disks.r
            <= ub * (1 + 1e-9) + 10 * disks.eps) if disks.n else np.zeros(0, dtype=bool)
    sub = disks.subset(keep)
    g = TangentGraph(sub, S, T, weight=w, zones=zd, zone_w=zw, upper=ub)
    gp = g.run()
    if gp is None:  # cannot happen: S -> T is an edge
        raise RuntimeError("internal error: the weighted graph lost the edge S -> T")
    arcs = [(int(sub.zone[i]), sw, ln) for i, sw, ln in gp.arcs]
    gp.arcs = arcs
    res = _graph_result(pb, gp, status, {**stats, "risk_weight": w, "upper_bound": ub})
    return _certify(res, pb, w)


def safest_path(zones: Any, start: Any, goal: Any, *, clearance: float = 0.0,
                terrain: Rectangle | None = None,
                risk_weight: float | None = None) -> CurvilinearResult:
    """The shortest zero-risk path, or the best length/risk compromise when there is none.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
        Circle zones only.
    start, goal : array_like, shape (2,), metres
    clearance : float, metres, >= 0, keyword-only
        The path keeps at least this distance from every zone.
    terrain : Rectangle, optional, keyword-only
        The path stays inside it (S and T must lie in it).
    risk_weight : float, 1/m, >= 0, optional, keyword-only
        When given, minimise ``length + risk_weight * exposure`` (linear metric) over the crossing
        graph, even if a zero-risk path exists.  When None and no zero-risk path exists, the same
        with ``risk_weight = DEFAULT_RISK_WEIGHT / mean radius``.

    Returns
    -------
    CurvilinearResult
        ``status`` is ``zero-risk`` (the exact shortest zero-risk path), ``no-zero-risk-path`` or
        ``weighted``; ``stats["risk_weight"]`` holds the weight used by the crossing graph, and
        for crossing-graph results ``stats["lower_bound"]`` / ``stats["relative_gap"]`` certify
        how far the result can be from the true optimum (see *Notes*).  ``result.sample(d)``
        gives a polyline that enters no zone the path does not enter.

    Notes
    -----
    **Zero-risk graph.**  Nodes: S, T, the tangent points on each circle of the common tangents
    with every other circle and of the tangents from S and T.  Edges: those segments when they
    enter no disk, and the arcs between consecutive nodes of a circle that no other disk covers
    (nor the terrain's outside).  The shortest path among disjoint or overlapping disks is made of
    such pieces, so A* on this graph is exact.  It is made practical for large ``k`` by:

    * an upper bound ``U``, the length of the zero-risk boundary-following path
      (:func:`bug_path` in boundary mode); disks outside the ellipse ``|x-S| + |x-T| <= U`` are
      dropped and a tangent segment ``pq`` is tested only when
      ``min(|Sp| + |pq| + |qT|, |Sq| + |pq| + |pT|) <= U``.  Neither step changes the optimum: any
      path through a dropped disk or a dropped segment is longer than ``U``.
    * lazy construction: a circle's tangents are computed and tested when A* first reaches it, so
      circles the search never reaches cost nothing;
    * visibility tests vectorized, first against the disks near the circle, then against the
      disks whose boxes the STRtree finds along the remaining segments.

    No pair of circles is skipped for being far apart, so optimality is kept for every ``k``.

    **Crossing graph** (no zero-risk path, or ``risk_weight`` given).  The same nodes plus, on each
    circle, its intersection points with the overlapping circles, 24 equally spaced boundary
    samples, and the nearest boundary point of a disk containing S or T.  Edges: every tangent
    segment and every arc (covered or not), the common chord of each pair of overlapping circles,
    straight crossings from S and to T to every sample, and between the samples of a circle and of
    the circles overlapping it, and ST itself; cost ``length + w * exposure`` (exposure of arcs by
    16-point Gauss-Legendre on the exact in/out angles, relative error about 1e-12).  A* with the
    bound ``length(ST) + w * exposure(ST)`` keeps it exact over this graph.

    *How far from optimal.*  No a-priori factor is known: the result is the optimum over the
    graph, so an upper bound on the continuous optimum ``J*`` of ``length + w * exposure``, which
    it can exceed because inside a zone the continuous optimum bends (it trades length for lower
    density, like refraction) and its crossing points need not be graph nodes.  It is never worse
    than ST, than the shortest zero-risk path (so it tends to it as ``w`` grows) or than following
    the union's boundary.  Each crossing-graph result therefore carries an *a-posteriori
    certificate* in ``stats``: ``cost`` (``length + w * exposure``, exact), ``lower_bound`` (a
    proven lower bound on ``J*`` over all paths in the terrain), ``gap = cost - lower_bound`` and
    ``relative_gap = gap / cost``: the result is within ``relative_gap`` of the true optimum.
    The bound is the largest of

    * ``|ST| + w sum_j F_j``: along any path the distance ``d`` to a zone's centre changes at
      most as fast as arc length, so with ``Psi(d) = (r - d)_+² / 2`` (``-Psi'`` the linear
      density) a piece from ``d0`` to ``d1`` has exposure ``>= w_j |Psi(d0) - Psi(d1)|``.  A zone
      holding S but not T gives ``F_j = w_j Psi(d_S)`` (the radial exit); one holding both gives
      ``F_j = w_j min_t max(Psi(d_S) + Psi(d_T) - 2 Psi(t), (r - t) |ST|)`` over the farthest
      distance ``t`` the path reaches (out and back, or density ``>= r - t`` all along);
    * with a terrain, per axis, ``|S_x - T_x| + w ∫ m(x) dx`` with ``m(x)`` a lower bound of the
      density on the terrain's cross-section at ``x`` (exact minimum over ``y``, 512 strips in
      ``x``; the zones holding S or T may be left out of ``m`` and counted by their ``F_j``).
      This is what certifies walls that close the terrain.

    It is tight when the optimum leaves a zone radially or is straight; on walls of 2-4
    overlapping disks closing the terrain (the tests) the relative gap was 0.4-5 %, with S or T
    inside a zone about 3-4 %, and up to about 30 % with S and T in the same zone (the bound
    does not see that going round outside beats staying in).  Empirically, the result was also
    within 0.12 % of a dense graph of chords between 96 boundary samples per circle, and within
    7 % without the samples and chords: the gap comes from where the crossing enters and leaves
    the zones.  Computing the bound takes tens of milliseconds (0.2 s for ``k = 10^4``).
    Cost: ``O(k)`` extra nodes and, per circle reached, ``O(24² m)`` crossing edges for ``m``
    overlapping circles; slower than the zero-risk graph (seconds for ``k`` = 1000).

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> zs = ZoneSet.from_circles([[5, 0]], [1.0])
    >>> res = safest_path(zs, [0, 0], [10, 0])
    >>> res.status.value, round(res.length, 6)   # 2 tangents + an arc: 2 sqrt(24) + 2 asin(1/5)
    ('zero-risk', 10.200675)
    >>> res.exposure
    0.0
    >>> inside = safest_path(zs, [5, 0], [10, 0])           # the start is inside the zone
    >>> inside.status.value
    'no-zero-risk-path'
    >>> st = inside.stats                # certificate: within relative_gap of the true optimum
    >>> st["lower_bound"] <= st["cost"], round(st["relative_gap"], 3)
    (True, 0.0)
    >>> safest_path(ZoneSet([]), [0, 0], [3, 4]).length
    5.0
    """
    pb = _prepare(zones, start, goal, clearance, terrain)
    w = None if risk_weight is None else nonnegative(risk_weight, "risk_weight")
    return _safest(pb, w)


def _safest(pb: _Problem, w: float | None, *, index: bool = True, prune: bool = True
            ) -> CurvilinearResult:
    S, T = pb.S, pb.T
    if S.tolist() == T.tolist():
        return _finish(pb, [Straight(S, T)], [], None if w is None else CurvilinearStatus.WEIGHTED,
                       {"method": "safest", "risk_weight": w})
    disks = _disks(pb, drop_contained=True, index=index)
    stats: dict = {"method": "safest"}
    if w is not None:
        return _weighted(pb, disks, w, CurvilinearStatus.WEIGHTED, stats)
    s_in = disks.containing(S).size > 0
    t_in = disks.containing(T).size > 0
    if not s_in and not t_in:
        upper = math.inf
        if prune and disks.n:
            pieces, _, blocked, crossed = _run_boundary(pb, disks, Turn.SHORTER)
            if not blocked and not crossed:
                upper = math.fsum(p.length for p in pieces)
        stats["upper_bound"] = upper
        sub = disks
        if math.isfinite(upper) and disks.n:
            keep = (np.hypot(*(disks.c - S).T) + np.hypot(*(disks.c - T).T) - 2 * disks.r
                    <= upper * (1 + 1e-9) + 10 * disks.eps)
            sub = disks.subset(keep)
        g = TangentGraph(sub, S, T, upper=upper)
        gp = g.run()
        if gp is not None:
            gp.arcs = [(int(sub.zone[i]), sw, ln) for i, sw, ln in gp.arcs]
            return _graph_result(pb, gp, CurvilinearStatus.ZERO_RISK, stats)
        logger.info("no zero-risk path from %s to %s; using the crossing graph", S, T)
        stats["zero_risk_search"] = dict(g.stats)
    w = _default_weight(pb)
    return _weighted(pb, disks, w, CurvilinearStatus.NO_ZERO_RISK_PATH, stats)


def safest_tradeoff(zones: Any, start: Any, goal: Any, *, weights: Sequence[float] | None = None,
                    clearance: float = 0.0,
                    terrain: Rectangle | None = None) -> list[CurvilinearResult]:
    """Trade-off paths between length and exposure: :func:`safest_path` over risk weights.

    Parameters
    ----------
    zones, start, goal, clearance, terrain
        As in :func:`safest_path`.
    weights : sequence of float, 1/m, >= 0, optional, keyword-only
        Risk weights ``w`` (each result minimises ``length + w * exposure`` on the crossing graph).
        Default: 13 values from ``1e-3 / r`` to ``1e3 / r`` (geometric), ``r`` the mean radius.

    Returns
    -------
    list of CurvilinearResult
        One per weight, sorted by increasing weight (status ``weighted``).  Since every result is
        an exact minimiser over the same graph, exposure does not increase and length does not
        decrease along the list.  Each carries the optimality certificate of
        :func:`safest_path` (``stats["lower_bound"]``, ``stats["relative_gap"]``).

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> zs = ZoneSet.from_circles([[5, 0]], [1.0])
    >>> front = safest_tradeoff(zs, [0, 0], [10, 0], weights=[0.01, 100.0])
    >>> [round(r.length, 3) for r in front], [round(r.exposure, 3) for r in front]
    ([10.0, 10.201], [1.0, 0.0])
    """
    pb = _prepare(zones, start, goal, clearance, terrain)
    if weights is None:
        r = float(np.mean(pb.zones.radii)) if len(pb.zones.radii) else 1.0
        ws = np.geomspace(1e-3, 1e3, 13) / r
    else:
        try:
            ws = np.array(weights, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise RiskoptTypeError(f"weights must be a sequence of numbers, got {weights!r}"
                                   ) from exc
        for j, v in enumerate(ws.tolist()):
            nonnegative(as_float(v, f"weights[{j}]"), f"weights[{j}]")
    return [_safest(pb, float(v)) for v in np.sort(ws)]
