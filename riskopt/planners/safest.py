"""The shortest zero-risk path and the length/risk compromise: :func:`safest_path` and
:func:`safest_tradeoff` (see :mod:`riskopt.planners.curvilinear` for the overview and statuses).

A* on the zero-risk tangent graph (:class:`~riskopt.planners.graph.TangentGraph`), pruned with
the boundary-following path as an upper bound; when no zero-risk path exists, or a risk weight is
given, the weighted crossing graph (:func:`_weighted`), whose result carries the certificate of
:mod:`riskopt.planners.certificate`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._validation import as_float, nonnegative
from ..errors import RiskoptTypeError
from ..geometry import Rectangle, Straight
from .bug import _run_boundary
from .certificate import _certify
from .curvilinear_result import (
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
from .graph import (
    HORIZON_RADII,
    LOCAL_DISKS,
    ZERO_RISK_SEGMENTS,
    GraphTooLargeError,
    TangentGraph,
)

__all__ = ["safest_path", "safest_tradeoff", "DEFAULT_RISK_WEIGHT"]

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())

DEFAULT_RISK_WEIGHT = 100.0
"""Default ``risk_weight`` times the mean zone radius: a crossing of a zone of radius ``r``
through its centre (linear exposure ``r²``) costs as much as ``100 r`` of extra length."""


def _default_weight(pb: _Problem) -> float:
    r = pb.zones.radii
    return DEFAULT_RISK_WEIGHT / float(np.mean(r)) if len(r) else 0.0


def _graph_result(pb: _Problem, gp, status: CurvilinearStatus, stats: dict) -> CurvilinearResult:
    detours = [Detour((int(zone),), Turn.CCW if sw > 0 else Turn.CW, length)
               for zone, sw, length in gp.arcs]
    stats = {**stats, **gp.stats, "graph_cost": gp.cost}
    return _finish(pb, list(gp.pieces), detours, status, stats)



def _weighted(pb: _Problem, disks: Disks, w: float, status: CurvilinearStatus, stats: dict,
              upper: float = math.inf) -> CurvilinearResult:
    S, T = pb.S, pb.T
    zs = pb.zones
    zd = Disks(zs.centers, zs.radii, zs.circle_ids, scale=pb.scale, merge_identical=False)
    zw = np.asarray(zs.weights, dtype=float)
    probe = TangentGraph(disks, S, T, weight=w, zones=zd, zone_w=zw, zone_set=zs)
    j_st = float(math.hypot(*(T - S)) + w * probe.seg_exposure(S[None, :], T[None, :])[0])
    ub = min(j_st, upper)
    keep = (np.hypot(*(disks.c - S).T) + np.hypot(*(disks.c - T).T) - 2 * disks.r
            <= ub * (1 + 1e-9) + 10 * disks.eps) if disks.n else np.zeros(0, dtype=bool)
    sub = disks.subset(keep)
    horizon = math.inf
    if sub.n > LOCAL_DISKS:
        horizon = HORIZON_RADII * sub.r_med
        local = (f"the crossing graph on {sub.n} disks (more than LOCAL_DISKS = {LOCAL_DISKS}) "
                 f"is the local one (edges between circles at most {horizon:.4g} m apart, from "
                 "S and to T within that distance): the result is certified by its lower bound "
                 "but is not the optimum over the full crossing graph")
        logger.warning("%s", local)
        stats = {**stats, "degraded": (stats["degraded"] + "; " + local)
                 if "degraded" in stats else local}
    g = TangentGraph(sub, S, T, weight=w, zones=zd, zone_w=zw, zone_set=zs, upper=ub,
                     horizon=horizon)
    try:
        gp = g.run()
    except GraphTooLargeError as exc:
        # degrade, saying so: the straight line, certified like any crossing-graph result
        logger.warning("%s; returning the straight line S -> T (certified by its lower bound)",
                       exc)
        res = _finish(pb, [Straight(S, T)], [], status,
                      {**stats, "risk_weight": w, "upper_bound": ub, "degraded": "; ".join(
                          [x for x in (stats.get("degraded"), str(exc)) if x]),
                       **g.stats})
        return _certify(res, pb, w)
    if gp is None:  # cannot happen: S -> T is an edge
        raise RuntimeError("internal error: the weighted graph lost the edge S -> T")
    arcs = [(int(sub.zone[i]), sw, ln) for i, sw, ln in gp.arcs]
    gp.arcs = arcs
    res = _graph_result(pb, gp, status, {**stats, "risk_weight": w, "upper_bound": ub})
    return _certify(res, pb, w)


def _zero_risk_search(sub: Disks, S: np.ndarray, T: np.ndarray, upper: float):
    """A* on the exact zero-risk graph within :data:`~riskopt.planners.graph.ZERO_RISK_SEGMENTS`
    segment tests, else on the local graph (horizon ``HORIZON_RADII`` median radii): ``(path or
    None, the graph searched, None or why the result is not proven shortest)``."""
    g = TangentGraph(sub, S, T, upper=upper, max_segments=ZERO_RISK_SEGMENTS)
    try:
        return g.run(), g, None
    except GraphTooLargeError as exc:
        h = HORIZON_RADII * sub.r_med
        why = (f"{exc}: the path is the shortest on the local zero-risk graph (common tangents "
               f"between circles at most {h:.4g} m apart), zero-risk but not proven the "
               "shortest")
        logger.warning("%s", why)
    g = TangentGraph(sub, S, T, upper=upper, horizon=h)
    try:
        return g.run(), g, why
    except GraphTooLargeError as exc:
        return None, g, f"{why}; {exc}"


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
        When given, minimise ``length + risk_weight * exposure`` (each zone with its own risk
        profile, as ``path_exposure(..., metric="profile")``) over the crossing graph, even if a zero-risk path exists.  When None and no zero-risk path exists, the same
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
    * visibility tests vectorized: each segment is cut into pieces of about 4 median radii and
      the STRtree queried with the pieces' boxes, from both ends inwards, a segment dropped at
      the first disk it enters (among many disks a long tangent is blocked within its first
      pieces; a query with the whole segment's box would return every disk of the rectangle
      it spans).

    No pair of circles is skipped for being far apart, so optimality is kept, within a budget
    of :data:`~riskopt.planners.graph.ZERO_RISK_SEGMENTS` segment tests (every circle reached
    gets a tangent to each of the ``k`` others, so ``O(k)`` tests per circle: thousands of
    zones spread over a large terrain exhaust it).  Past it the search is redone on the
    *local* graph, common tangents only between circles at most
    :data:`~riskopt.planners.graph.HORIZON_RADII` median radii apart (S and T keep theirs to
    every circle): its path is zero-risk, but not proven the shortest; ``stats["degraded"]``
    says so (also logged as a warning).  If the local graph finds no path, the
    boundary-following path is returned (zero-risk, ``stats["degraded"]`` again), else the
    crossing graph runs with the same note.  On 10^4 zones over 10 km (issue 19's case) this
    takes tens of seconds and about 200 MB.

    **Crossing graph** (no zero-risk path, or ``risk_weight`` given).  The same nodes plus, on each
    circle, its intersection points with the overlapping circles, 24 equally spaced boundary
    samples, and the nearest boundary point of a disk containing S or T.  Edges: every tangent
    segment and every arc (covered or not), the common chord of each pair of overlapping circles,
    straight crossings from S and to T to every sample, and between the samples of a circle and of
    the circles overlapping it, and ST itself; cost ``length + w * exposure``, each zone with its
    own profile (segments by the profile's closed form; arcs of linear zones by 16-point
    Gauss-Legendre on the exact in/out angles, of other zones by the profile's ``arc_integral``,
    relative error about 1e-12).  A* with the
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
      most as fast as arc length, so with ``Psi(d)`` the zone's density integrated along a
      radius from ``d`` to ``r`` (``(r - d)_+² / 2`` for the linear profile; the profile's
      ``line_integral`` at ``h = 0``) a piece from ``d0`` to ``d1`` has exposure
      ``>= w_j |Psi(d0) - Psi(d1)|``.  A zone
      holding S but not T gives ``F_j = w_j Psi(d_S)`` (the radial exit); one holding both gives
      ``F_j = w_j min_t max(Psi(d_S) + Psi(d_T) - 2 Psi(t), rho(t) |ST|)`` over the farthest
      distance ``t`` the path reaches (out and back, or density ``>= rho(t)`` all along; closed
      form for linear zones, bisection for the others);
    * with a terrain, per axis, ``|S_x - T_x| + w ∫ m(x) dx`` with ``m(x)`` a lower bound of the
      density on the terrain's cross-section at ``x`` (exact minimum over ``y`` for linear zones,
      a cell-wise bound for densities not concave along it such as a gaussian; 512 strips in
      ``x``; the zones holding S or T may be left out of ``m`` and counted by their ``F_j``).
      This is what certifies walls that close the terrain.
    * for a zone holding S or T, the *polar* floor of
      :func:`~riskopt.planners.certificate._polar_floor`: length and the zone's exposure bounded
      together in polar coordinates about its centre (``J >= sqrt(R² + Θ²)``, ``R`` the radial
      and ``Θ`` the angular part of ``∫ (1 + w ρ) ds``), plus the other zones' ``F_j``.

    *Bounded work.*  The crossing graph tests at most
    :data:`~riskopt.planners.graph.MAX_SEGMENTS` segments (time and memory bounded); past that
    (thousands of overlapping zones) the result is the straight line ``S -> T``, with the same
    certificate and ``stats["degraded"]`` saying why (also logged as a warning).  On more
    than :data:`~riskopt.planners.graph.LOCAL_DISKS` disks it is the local graph (edges
    between circles at most ``HORIZON_RADII`` median radii apart, from S and to T within
    that distance, and ``S -> T``): still certified by the lower bound, which is independent
    of the graph, and ``stats["degraded"]`` says so.
    The crossing graph also has nodes where each circle meets the terrain's sides, and the
    terrain's corners inside it, so that a crossing along the terrain's edge is found.

    It is tight when the optimum leaves a zone radially or is straight; on walls of 2-4
    overlapping disks closing the terrain (the tests) the relative gap was 0.4-5 %, with S or T
    inside a zone about 3-4 %.  With S and T in the same zone the gap was up to 56 % before the
    polar floor (it let the path run out to the rim for free) and is 5-24 % with it
    (``tests/test_certificate_bound.py``).  Empirically, the result was also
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
        boundary = None
        if prune and disks.n:
            pieces, detours, blocked, crossed = _run_boundary(pb, disks, Turn.SHORTER)
            if not blocked and not crossed:
                upper = math.fsum(p.length for p in pieces)
                boundary = (pieces, detours)
        stats["upper_bound"] = upper
        sub = disks
        if math.isfinite(upper) and disks.n:
            keep = (np.hypot(*(disks.c - S).T) + np.hypot(*(disks.c - T).T) - 2 * disks.r
                    <= upper * (1 + 1e-9) + 10 * disks.eps)
            sub = disks.subset(keep)
        gp, g, degraded = _zero_risk_search(sub, S, T, upper)
        if degraded is not None:
            stats["degraded"] = degraded
        if gp is not None:
            gp.arcs = [(int(sub.zone[i]), sw, ln) for i, sw, ln in gp.arcs]
            return _graph_result(pb, gp, CurvilinearStatus.ZERO_RISK, stats)
        if degraded is not None and boundary is not None:
            # the local graph found nothing, the boundary-following path is zero-risk
            stats["degraded"] = degraded + "; the boundary-following path is returned"
            return _finish(pb, list(boundary[0]), list(boundary[1]),
                           CurvilinearStatus.ZERO_RISK, {**stats, **g.stats})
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
