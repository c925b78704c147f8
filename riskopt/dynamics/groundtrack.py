r"""Exposure of a timed track: a polyline whose points carry times (and heights).

:meth:`~riskopt.dynamics.trajectory.Trajectory.exposure` integrates the densities along the
trajectory's actual curve (:mod:`riskopt.dynamics.exact_risk`); it hands a dense polyline of the
curve (:meth:`~riskopt.dynamics.trajectory.Trajectory.dense_positions`) here only for
``metric="segment"``, Lemma 1's area, which is defined for straight pieces and not as a
density.  This module remains the exposure of a given timed polyline (flight logs, samples),
each leg flown at constant velocity between its points.

The legs' closed forms are :func:`riskopt.exposure3d.legs_exposure`'s: bands, activity windows
and circles moving at constant velocity are exact; a hover (a leg with no horizontal motion)
adds ``rho dt`` per time (and its vertical length per distance).  A growing circle has no
closed form: its part is the exact risk of the legs as degree-1 polynomial pieces (adaptive
Gauss-Kronrod with an error bound, :func:`~riskopt.dynamics.exact_risk.pieces_exposure`), and
the report is then a :class:`~riskopt.dynamics.exact_risk.RiskReport` carrying that bound.

Examples
--------
>>> import numpy as np
>>> from riskopt.zones import ZoneSet
>>> zs = ZoneSet.from_circles([[0, 0]], [2.0])
>>> times = np.array([0.0, 10.0])                     # ten seconds of hover 1 m off centre
>>> track_exposure(times, np.array([[1.0, 0.0], [1.0, 0.0]]), zs, "linear", "time").total
10.0
>>> cell = ZoneSet.from_circles([[0, 0]], [2.0], growths=0.1)      # r = 2 + 0.1 t
>>> rep = track_exposure(times, np.array([[1.0, 0.0], [1.0, 0.0]]), cell, "linear", "time")
>>> round(rep.total, 12), rep.error_bound < 1e-12            # ∫ (1 + 0.1 t) dt over 10 s
(15.0, True)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import MetricError, ValidationError
from ..exposure import ExposureReport, Metric, Per
from ..exposure3d import legs_exposure
from ..zones import ZoneSet, as_zoneset
from .exact_risk import RiskReport, pieces_exposure

__all__ = ["track_exposure"]


def track_exposure(times: np.ndarray, xy: np.ndarray, zones: ZoneSet | Any,
                   metric: Metric | str = "linear", per: Per | str = "distance"
                   ) -> ExposureReport:
    """Exposure of the polyline ``xy`` flown at the sample ``times``.

    Parameters
    ----------
    times : ndarray, shape (m,)
        Nondecreasing sample times, s (seconds from departure, the zones' clock).
    xy : ndarray, shape (m, 2) or (m, 3)
        Track samples, m (with heights ``z`` the zones' bands count; ``per="distance"`` is
        then the 3-D length).
    zones : ZoneSet or sequence of zones
    metric : str, default ``"linear"``
        ``linear``, ``chord``, ``quadratic``, ``profile`` or ``segment`` (see
        :mod:`riskopt.exposure`).
    per : {"distance", "time"}
        See the module docstring.

    Returns
    -------
    ExposureReport
        ``per_piece`` refers to the polyline's segments; a ``RiskReport`` (with its error
        bound) when a zone grows.

    Raises
    ------
    MetricError
        For ``segment`` per time when some segment does not move horizontally, or with
        moving zones.
    """
    zs = as_zoneset(zones)
    met = Metric.coerce(metric, "metric")
    pr = Per.coerce(per, "per")
    pts = np.asarray(xy, dtype=float)
    t = np.asarray(times, dtype=float).reshape(-1)
    if met is Metric.SEGMENT and pr is Per.TIME and len(zs):
        seg = np.hypot(*np.diff(pts[:, :2], axis=0).T)
        if np.any(seg <= 1e-12 * max(1.0, float(np.max(np.abs(pts[:, :2]))))):
            raise MetricError("metric", "'segment' (an area) has no time integral while the "
                              "vehicle does not move horizontally; use 'linear' or 'chord'",
                              met.value)
    grow = np.zeros(len(zs), dtype=bool)
    grow[zs.circle_ids[zs.growths != 0]] = True
    if not grow.any():
        return legs_exposure(pts, zs, times=t, metric=met, per=pr)
    if met is Metric.SEGMENT:
        raise MetricError("metric", "'segment' (Lemma 1's area) is defined for static circle "
                          "zones only; use 'chord' or 'profile'", met.value)
    if t.shape != (len(pts),) or np.any(np.diff(t) < 0):
        raise ValidationError("times", f"must be {len(pts)} nondecreasing times (s)", t.shape)
    rest, grown = np.flatnonzero(~grow), np.flatnonzero(grow)
    base = legs_exposure(pts, zs.subset(rest), times=t, metric=met, per=pr)
    dt = np.diff(t)
    legs = np.flatnonzero(dt > 0)        # a leg of no duration is an instant: no growth seen
    coef = np.stack([pts[:-1], pts[1:] - pts[:-1]], axis=1)[legs]
    per_piece = base.per_piece.copy()
    per_zone = np.zeros(len(zs))
    per_zone[rest] = base.per_zone
    err = np.zeros(len(zs))
    if len(legs):
        # each leg is its own run of pieces, starting at its own time
        for start, stop in _runs(legs):
            rep = pieces_exposure(coef[start:stop], dt[legs[start:stop]], zs.subset(grown),
                                  met, pr, t0=float(t[legs[start]]))
            per_piece[legs[start:stop]] += rep.per_piece
            per_zone[grown] += rep.per_zone
            err[grown] += rep.per_zone_error
    return RiskReport(float(math.fsum(per_zone)), per_zone, per_piece, met, pr,
                      float(math.fsum(err)), err)


def _runs(legs: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges of ``legs`` whose leg numbers are consecutive (contiguous in time)."""
    cut = np.flatnonzero(np.diff(legs) != 1) + 1
    edges = np.concatenate([[0], cut, [len(legs)]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]
