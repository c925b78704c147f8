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

Modules: :mod:`riskopt.planners.bug` (Algorithm 2 and boundary following),
:mod:`riskopt.planners.safest` (the shortest zero-risk path and the trade-off),
:mod:`riskopt.planners.certificate` (the crossing graph's lower bound),
:mod:`riskopt.planners.curvilinear_result` (options, statuses, result),
:mod:`riskopt.planners.graph` (the tangent graph), :mod:`riskopt.planners.disks` and
:mod:`riskopt.planners.circles` (disk and circle geometry).  This module re-exports their public
names (and, for the tests and benchmarks, ``_prepare``, ``_bug`` and ``_safest``).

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

from .bug import _bug as _bug
from .bug import bug_path as bug_path
from .curvilinear_result import BugMode as BugMode
from .curvilinear_result import CurvilinearResult as CurvilinearResult
from .curvilinear_result import CurvilinearStatus as CurvilinearStatus
from .curvilinear_result import Detour as Detour
from .curvilinear_result import Turn as Turn
from .curvilinear_result import _prepare as _prepare
from .safest import DEFAULT_RISK_WEIGHT as DEFAULT_RISK_WEIGHT
from .safest import _safest as _safest
from .safest import safest_path as safest_path
from .safest import safest_tradeoff as safest_tradeoff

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
