"""What the curvilinear planners share: their options (:class:`BugMode`, :class:`Turn`), their
answer (:class:`CurvilinearStatus`, :class:`Detour`, :class:`CurvilinearResult`), and the
validated problem they work on (:class:`_Problem`, built by :func:`_prepare`; :func:`_disks`
grows its circles by the clearance, :func:`_finish` measures a path and makes the result).

The planners are :func:`~riskopt.planners.bug.bug_path` (:mod:`riskopt.planners.bug`) and
:func:`~riskopt.planners.safest.safest_path` (:mod:`riskopt.planners.safest`); the overview is
:mod:`riskopt.planners.curvilinear`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import Choice, as_point, nonnegative
from ..errors import InfeasibleProblemError, RiskoptTypeError, ValidationError
from ..exposure import path_exposure
from ..geometry import Path, Rectangle, Straight
from ..results import Status
from ..zones import ZoneSet, as_zoneset
from .disks import Disks

__all__ = ["BugMode", "Turn", "CurvilinearStatus", "Detour", "CurvilinearResult"]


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
    exposure : float
        Exact exposure of ``path`` to the zones, each with its own risk profile
        (``path_exposure(path, zones, metric="profile")``; m² for linear zones).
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

    @property
    def risk(self) -> float:
        """The path's risk: :attr:`exposure`, which here is each zone's own profile (the
        library-wide meaning of ``risk``; ``exposure`` is a named metric's value)."""
        return self.exposure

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
        >>> from riskopt.planners import safest_path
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
        >>> from riskopt.planners import bug_path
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


def _polygon_message(zs: ZoneSet, who: str) -> str | None:
    """What ``who`` expects of ``zones`` when ``zs`` holds polygon zones (None: it has none),
    phrased to follow the field name ``zones``."""
    ids = [int(i) for i in zs.polygon_ids]
    if not ids:
        return None
    names = ", ".join(f"zones[{i}]" for i in ids[:5]) + (f" and {len(ids) - 5} more"
                                                          if len(ids) > 5 else "")
    verb = "is a polygon zone" if len(ids) == 1 else "are polygon zones"
    return (f"must contain only circle zones for {who} (curvilinear strategies follow circle "
            f"boundaries): "
            f"{names} {verb}; polygon zones are supported by the exposure metrics, the straight "
            "and rectilinear strategies (straight-line evaluation), the nlp strategy and smoothing")


def _prepare(zones: Any, start: Any, goal: Any, clearance: Any, terrain: Any) -> _Problem:
    zs = as_zoneset(zones)
    why = _polygon_message(zs, "the curvilinear planners (paper, boundary, safest)")
    if why is not None:
        raise ValidationError("zones", why)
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
    rep = path_exposure(path, pb.zones, metric="profile")
    # path_exposure's arc quadrature can return -1e-30 for an arc grazing a zone; clamp
    per_zone = np.maximum(np.asarray(rep.per_zone, dtype=float), 0.0)
    per_zone.setflags(write=False)
    total = math.fsum(per_zone.tolist())
    if status is None:
        tol = 1e-12 * max(1.0, pb.r_max ** 2)
        status = CurvilinearStatus.ZERO_RISK if total <= tol else CurvilinearStatus.THROUGH_ZONE
    return CurvilinearResult(path, path.length, total, per_zone, tuple(detours), status, stats,
                             pb.zones, pb.clearance)
