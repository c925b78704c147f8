"""What the rectilinear planners return: :class:`RectilinearStatus` and
:class:`RectilinearResult`, built from a search's answer by :func:`_result` (with the exact
per-zone exposure of the answer, :func:`_per_zone`)."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import ValidationError
from ...exposure import (
    Metric,
)
from ...geometry import Path, Straight
from ...results import Status
from ...zones import ZoneSet
from .kernels import _Terms

log = logging.getLogger(__name__)
log.addHandler(logging.NullHandler())


class RectilinearStatus(Status):
    """Outcome of a rectilinear search (accepts the string names).

    ``OPTIMAL``: ``gap <= tol * max(1, exposure)``.  ``GAP_LIMIT``: the evaluation budget ran out
    first; the result is the best line found and ``lower_bound`` is still proven.  Both carry a
    line (``has_solution``); only ``OPTIMAL`` is optimal.

    Examples
    --------
    >>> [(s.name, s.has_solution, s.is_optimal) for s in RectilinearStatus]
    [('optimal', True, True), ('gap-limit', True, False)]
    """

    OPTIMAL = "optimal"
    GAP_LIMIT = "gap-limit"



# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class RectilinearResult:
    """Answer of a rectilinear search.

    Attributes
    ----------
    entry, exit : ndarray, shape (2,), metres
        End points of the crossing (``entry`` is the start ``S`` for :func:`best_ray`).
    path : Path
        One :class:`~riskopt.geometry.Straight` from ``entry`` to ``exit``.
    exposure : float
        Exact exposure of ``path`` in ``metric`` (m² for ``segment``/``linear``/``quadratic``,
        m for ``chord``), weights included.
    per_zone : ndarray, shape (k,)
        Contribution of each zone of the zone set, in its order.
    lower_bound : float
        A proven lower bound on the optimum of the problem solved (for ``best_crossing`` with
        ``n_directions``, of the best line in those directions).
    gap : float
        ``exposure - lower_bound`` (>= 0).
    evaluations : int
        Number of candidate lines whose exposure was evaluated.
    status : RectilinearStatus
        ``OPTIMAL`` when ``gap <= tol * max(1, exposure)``, else ``GAP_LIMIT``.
    metric : Metric
    problem : str
        ``"offset"``, ``"ray"`` or ``"crossing"``.
    parameter : ndarray
        The optimal parameter: ``[c]``, ``[y_exit]`` or ``[y_in, y_out]``.
    clearance : float, metres
        The clearance the line was planned with: always 0.0 (a rectilinear crossing minimises
        the exposure; it keeps no distance from the zones).
    """

    entry: np.ndarray
    exit: np.ndarray
    path: Path
    exposure: float
    per_zone: np.ndarray
    lower_bound: float
    gap: float
    evaluations: int
    status: RectilinearStatus
    metric: Metric
    problem: str
    parameter: np.ndarray
    _profile: Callable[[np.ndarray], np.ndarray] = field(repr=False, compare=False)
    clearance: float = 0.0

    def profile(self, values: Any) -> Any:
        """Exposure as a function of the problem's parameter (vectorized, for plotting).

        Parameters
        ----------
        values : array_like
            Offsets ``c`` (``"offset"``), exit heights (``"ray"``), shape (n,); or
            ``(y_in, y_out)`` pairs, shape (n, 2) (``"crossing"``).  Heights outside the
            terrain are allowed (the line is still clipped to ``x_min <= x <= x_max``).

        Returns
        -------
        ndarray, shape (n,), or float for a single value.

        Examples
        --------
        >>> from riskopt.geometry import Rectangle
        >>> from riskopt.planners.rectilinear import best_offset
        >>> from riskopt.zones import ZoneSet
        >>> zs = ZoneSet.from_circles([[5.0, 0.5]], [0.25])
        >>> res = best_offset(zs, Rectangle(0, 10, 0, 1))
        >>> res.profile([0.5, 0.75, 1.0]).round(6).tolist()
        [0.098175, 0.0, 0.0]
        """
        arr = np.asarray(values, dtype=float)
        if self.problem == "crossing":
            if arr.shape[-1:] != (2,):
                raise ValidationError("values", "must have shape (n, 2) of (y_in, y_out) pairs",
                                      f"shape {arr.shape}")
            out = self._profile(arr.reshape(-1, 2))
            return float(out[0]) if arr.ndim == 1 else out.reshape(arr.shape[:-1])
        out = self._profile(arr.reshape(-1))
        return float(out[0]) if arr.ndim == 0 else out.reshape(arr.shape)



def _result(zs, metric, problem, param, entry, exit_, lower, evaluations, tol, prof):
    entry = np.asarray(entry, dtype=float)
    exit_ = np.asarray(exit_, dtype=float)
    piece = Straight(entry, exit_)
    per_zone = _per_zone(zs, metric, entry, exit_)
    exposure = float(math.fsum(per_zone))
    lower = float(min(max(lower, 0.0), exposure))
    gap = exposure - lower
    status = (RectilinearStatus.OPTIMAL if gap <= tol * max(1.0, exposure)
              else RectilinearStatus.GAP_LIMIT)
    if status is RectilinearStatus.GAP_LIMIT:
        log.info("%s search stopped with gap %.3g (exposure %.6g, %d evaluations)", problem, gap,
                 exposure, evaluations)
    for arr in (entry, exit_, per_zone, param):
        arr.setflags(write=False)
    return RectilinearResult(entry, exit_, Path([piece]), exposure, per_zone, lower, gap,
                             int(evaluations), status, metric, problem,
                             np.asarray(param, dtype=float), prof)


def _per_zone(zs: ZoneSet, metric: Metric, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exposure of the segment a -> b to each zone (the same formulas as path_exposure)."""
    out = np.zeros(len(zs))
    if len(zs.radii) == 0:
        return out
    d = b - a
    length = math.hypot(*d)
    if length == 0:
        return out
    u = d / length
    terms = _Terms(zs, metric)
    rel = zs.centers - a
    foot = rel[:, 0] * u[0] + rel[:, 1] * u[1]
    h = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
    near = h < terms.r
    z = np.flatnonzero(near)
    vals = terms.value(z, h[z], -foot[z], length - foot[z])
    out[zs.circle_ids[z]] = vals
    return out

