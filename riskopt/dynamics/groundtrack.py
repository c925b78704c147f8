r"""Exposure of a timed ground track: a polyline whose points carry times.

:meth:`~riskopt.dynamics.trajectory.Trajectory.exposure` integrates the densities along the
trajectory's actual curve (:mod:`riskopt.dynamics.exact_risk`); it hands a dense polyline of the
curve (:meth:`~riskopt.dynamics.trajectory.Trajectory.dense_positions`) here only for
``metric="segment"``, Lemma 1's area, which is defined for straight pieces and not as a
density.  This module remains the exposure of a given timed polyline (flight logs, samples).
Per distance, the polyline's exposure is
:func:`riskopt.exposure.path_exposure`'s closed forms.  Per time, each segment's distance
integral is divided by its mean speed (length over duration), and a segment with no
horizontal motion (hover, vertical climb) adds ``rho(p) dt`` at its midpoint, with the zones'
own densities (:meth:`CircleZone.density <riskopt.zones.CircleZone.density>`), the metric's
profile applied to the circle zones as :mod:`riskopt.exposure` does.

Examples
--------
>>> import numpy as np
>>> from riskopt.zones import ZoneSet
>>> zs = ZoneSet.from_circles([[0, 0]], [2.0])
>>> times = np.array([0.0, 10.0])                     # ten seconds of hover 1 m off centre
>>> track_exposure(times, np.array([[1.0, 0.0], [1.0, 0.0]]), zs, "linear", "time").total
10.0
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import MetricError
from ..exposure import METRIC_PROFILES, ExposureReport, Metric, Per, path_exposure
from ..zones import CircleZone, ZoneSet, as_zoneset

__all__ = ["track_exposure"]



def _zone_density(zone: Any, metric: Metric, points: np.ndarray) -> np.ndarray:
    """Density (m,) of one zone at ``points`` (m, 2) under ``metric`` (not ``segment``)."""
    if isinstance(zone, CircleZone) and metric is not Metric.PROFILE:
        d = np.hypot(points[:, 0] - zone.center[0], points[:, 1] - zone.center[1])
        out = METRIC_PROFILES[metric].density(d, zone.radius, zone.weight)
    else:
        out = zone.density(points)
    return np.asarray(out, dtype=float).reshape(len(points))


def track_exposure(times: np.ndarray, xy: np.ndarray, zones: ZoneSet | Any,
                   metric: Metric | str = "linear", per: Per | str = "distance"
                   ) -> ExposureReport:
    """Exposure of the polyline ``xy`` flown at the sample ``times``.

    Parameters
    ----------
    times : ndarray, shape (m,)
        Increasing sample times, s.
    xy : ndarray, shape (m, 2)
        Ground-track samples, m.
    zones : ZoneSet or sequence of zones
    metric : str, default ``"linear"``
        ``linear``, ``chord``, ``quadratic``, ``profile`` or ``segment`` (see
        :mod:`riskopt.exposure`).
    per : {"distance", "time"}
        See the module docstring.

    Returns
    -------
    ExposureReport
        ``per_piece`` refers to the polyline's segments.

    Raises
    ------
    MetricError
        For ``segment`` per time when some segment does not move horizontally.
    """
    zs = as_zoneset(zones)
    met = Metric.coerce(metric, "metric")
    pr = Per.coerce(per, "per")
    if pr is Per.DISTANCE:
        return path_exposure(xy, zs, metric=met, per=pr)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    dt = np.diff(times)
    still = seg <= 1e-12 * max(1.0, float(np.max(np.abs(xy))))
    speed = np.where(still, 1.0, seg / dt)
    report = path_exposure(xy, zs, metric=met, per=pr, speed=speed)
    if not np.any(still) or len(zs) == 0:
        return report
    if met is Metric.SEGMENT:
        raise MetricError("metric", "'segment' (an area) has no time integral while the "
                          "vehicle does not move horizontally; use 'linear' or 'chord'",
                          met.value)
    mid = 0.5 * (xy[:-1][still] + xy[1:][still])
    dose = np.array([_zone_density(z, met, mid) * dt[still] for z in zs])  # (k, m_still)
    per_piece = report.per_piece.copy()
    per_piece[still] += dose.sum(axis=0)
    per_zone = report.per_zone + dose.sum(axis=1)
    return type(report)(float(math.fsum(per_zone)), per_zone, per_piece, report.metric,
                        report.per)
