r"""Exposure in altitude and time: closed forms along straight 3-D legs, timed or not.

A zone counts a point only strictly between its ``floor`` and ``ceiling`` (a vertical cylinder,
or a prism for a polygon) and only while it is active (windows ``[t0, t1)``, seconds from
departure); a circle may drift, ``c(t) = c0 + v t``, and grow, ``r(t) = r0 + g t``
(:mod:`riskopt.zones`).  The exposure of a flight is ``∫ rho(p(t), t) ds`` (``ds`` the 3-D arc
length) or ``∫ rho(p(t), t) dt``.

**Closed forms.**  Along a straight leg ``p(λ) = a + λ (b - a)``, ``λ in [0, 1]``, flown at
constant velocity from ``t_a`` to ``t_b``:

- the band is an interval of ``λ`` (``z`` is linear in ``λ``), and so is each activity window
  (``t`` is linear in ``λ``): the leg is clipped to their intersection;
- against a circle of fixed radius moving at constant velocity, the leg seen from the zone's
  centre is again a straight chord, from ``a - c(t_a)`` to ``b - c(t_b)`` (length ``L'``), flown
  at constant speed; so the profiles' closed forms (:mod:`riskopt.exposure`) give
  ``I' = ∫ rho dl'`` over the clipped part, and ``∫ rho ds = (L / L') I'`` (``L`` the leg's
  3-D length) and ``∫ rho dt = (t_b - t_a) / L' · I'``; when ``L' = 0`` (the zone moves with
  the vehicle, or a hover over a static zone) the density is constant along the leg;
- a polygon (static, uniform) contributes its weight times the 3-D length (or time) of the
  clipped leg whose plan view lies inside it, exactly (shapely's intersection).

A growing circle has no such closed form (its radius changes along the chord):
:func:`riskopt.dynamics.track_exposure` integrates it adaptively with an error bound
(:mod:`riskopt.dynamics.exact_risk`, whose pieces are cut where ``|p(t) - c(t)|² - r(t)²``, a
polynomial, changes sign).  Without ``z`` (points of shape ``(n, 2)``) the bands are ignored:
the plan view, in which every zone counts at every height (an upper bound).

**Shrinking zones.**  A radius ``r0 + g t`` with ``g < 0`` reaches 0 at ``t = r0 / -g``; a zone
that would do so while it is active during the flight is bad input (:func:`check_radii` raises
a :class:`~riskopt.errors.ValidationError` naming ``zones[i].growth``): end it with an ``active``
window instead.

Examples
--------
>>> from riskopt.zones import CircleZone
>>> colony = CircleZone([50, 0], 10.0, ceiling=60.0)
>>> low = [[0, 0, 40], [100, 0, 40]]
>>> legs_exposure(low, colony).total, legs_exposure([[0, 0, 80], [100, 0, 80]], colony).total
(100.0, 0.0)
>>> climb = [[40, 0, 50], [60, 0, 70]]          # crosses the ceiling at x = 50 (the centre)
>>> round(legs_exposure(climb, colony, metric="chord").total, 12)   # 3-D length under 60 m
14.142135623731
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._validation import as_points
from .errors import MetricError, ValidationError
from .exposure import METRIC_PROFILES, ExposureReport, Metric, Per, segment_area
from .zones import ZoneSet, as_zoneset

__all__ = ["check_radii", "leg_times", "legs_exposure"]


def check_radii(zones: Any, t_end: float, t_start: float = 0.0) -> None:
    """Raise when a shrinking circle reaches radius 0 while active within ``[t_start, t_end]``.

    Parameters
    ----------
    zones : ZoneSet or sequence of zones
    t_end, t_start : float, s
        The flight's time span, seconds from departure.

    Raises
    ------
    ValidationError
        Naming ``zones[i].growth``.

    Examples
    --------
    >>> from riskopt.zones import CircleZone
    >>> cell = CircleZone([0, 0], 100.0, growth=-2.0)          # gone at t = 50 s
    >>> check_radii([cell], 40.0)
    >>> check_radii([cell], 60.0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: zones[0].growth shrinks the radius to 0 at t = 50 s, while the zone is active within the flight's [0, 60] s (end the zone by then with an 'active' window, or use growth >= -1.66667 m/s), got -2.0
    >>> check_radii([CircleZone([0, 0], 100.0, growth=-2.0, active=[[0, 50]])], 60.0)
    """
    zs = as_zoneset(zones)
    for row in np.flatnonzero(zs.growths < 0):
        g = float(zs.growths[row])
        vanish = float(zs.radii[row]) / -g
        if vanish >= t_end:
            continue
        j = int(zs.circle_ids[row])
        active = zs.zones[j].active
        lo = max(vanish, t_start)
        if active is None or any(t1 > lo and t0 < t_end for t0, t1 in active):
            raise ValidationError(
                f"zones[{j}].growth", f"shrinks the radius to 0 at t = {vanish:.6g} s, while "
                f"the zone is active within the flight's [{t_start:.6g}, {t_end:.6g}] s (end "
                f"the zone by then with an 'active' window, or use growth >= "
                f"{-float(zs.radii[row]) / max(t_end, 1e-300):.6g} m/s)", g)


def leg_times(points: Any, speed: Any, t0: float = 0.0) -> np.ndarray:
    """Times (n,) of a polyline flown at ``speed`` (m/s, scalar or one per leg) from ``t0``.

    Examples
    --------
    >>> leg_times([[0, 0, 10], [30, 40, 10], [30, 40, 20]], 5.0).tolist()
    [0.0, 10.0, 12.0]
    """
    p = np.asarray(points, dtype=float)
    length = np.linalg.norm(np.diff(p, axis=0), axis=1)
    v = np.broadcast_to(np.asarray(speed, dtype=float), length.shape)
    if not np.all(np.isfinite(v) & (v > 0)):
        raise ValidationError("speed", "must be finite and > 0 (m/s)", v.tolist()[:5])
    return float(t0) + np.concatenate([[0.0], np.cumsum(length / v)])


def _times(points: np.ndarray, times: Any, speed: Any, t0: float) -> np.ndarray | None:
    if times is None:
        return None if speed is None else leg_times(points, speed, t0)
    if speed is not None:
        raise ValidationError("speed", "cannot be given with times (the times set the speeds)",
                              speed)
    t = np.asarray(times, dtype=float).reshape(-1)
    if t.shape != (len(points),) or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValidationError("times", f"must be {len(points)} finite, nondecreasing times (s), "
                              "one per point", np.asarray(times).tolist()[:5])
    return t


def _clip(lo: np.ndarray, hi: np.ndarray, za: np.ndarray, dz: np.ndarray, floor: np.ndarray,
          ceil: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``[lo, hi]`` intersected with the ``λ`` where ``floor < za + λ dz < ceil``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        lf = np.where(dz != 0, (floor - za) / dz, np.nan)
        lc = np.where(dz != 0, (ceil - za) / dz, np.nan)
    flat = dz == 0
    inside = (za > floor) & (za < ceil)
    a = np.where(flat, np.where(inside, 0.0, 1.0), np.fmin(lf, lc))
    b = np.where(flat, np.where(inside, 1.0, 0.0), np.fmax(lf, lc))
    return np.maximum(lo, np.nan_to_num(a, nan=-np.inf)), np.minimum(hi, np.nan_to_num(b, nan=np.inf))


def _pairs(A: np.ndarray, B: np.ndarray, ta, tb, zs: ZoneSet) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (leg, tree index) pairs; a moving circle's box is swept over the leg's time."""
    lo, hi = np.minimum(A[:, :2], B[:, :2]), np.maximum(A[:, :2], B[:, :2])
    li, ti = zs.query_boxes(np.column_stack([lo, hi]))
    moving = np.flatnonzero(zs.velocities.any(axis=1))
    if moving.size == 0:
        return li, ti
    keep = ~np.isin(ti, moving)
    li, ti = li[keep], ti[keep]
    c0 = zs.centers[moving][None] + ta[:, None, None] * zs.velocities[moving][None]
    c1 = zs.centers[moving][None] + tb[:, None, None] * zs.velocities[moving][None]
    r = zs.radii[moving][None, :, None]
    hit = np.all((np.minimum(c0, c1) - r < hi[:, None]) & (np.maximum(c0, c1) + r > lo[:, None]),
                 axis=2)
    lm, rm = np.nonzero(hit)
    return np.concatenate([li, lm]), np.concatenate([ti, moving[rm]])


def _windows(leg, zone, lo, hi, ta, tb, zs):
    """Split each (leg, zone, [lo, hi]) by the zone's activity windows (times linear in λ)."""
    if zs.is_static:
        return leg, zone, lo, hi
    out = [[], [], [], []]
    plain = np.ones(len(leg), dtype=bool)
    for j, z in enumerate(zs.zones):
        if z.active is None:
            continue
        m = np.flatnonzero(zone == j)
        plain[m] = False
        if m.size == 0:
            continue
        a, dt = ta[leg[m]], tb[leg[m]] - ta[leg[m]]
        for w0, w1 in z.active:
            with np.errstate(divide="ignore", invalid="ignore"):
                l0 = np.where(dt > 0, (w0 - a) / dt, np.where(a >= w0, -np.inf, np.inf))
                l1 = np.where(dt > 0, (w1 - a) / dt, np.where(a < w1, np.inf, -np.inf))
            for lst, v in zip(out, (leg[m], zone[m], np.maximum(lo[m], l0),
                                    np.minimum(hi[m], l1))):
                lst.append(v)
    for lst, v in zip(out, (leg[plain], zone[plain], lo[plain], hi[plain])):
        lst.append(v)
    return tuple(np.concatenate(v) for v in out)


def legs_exposure(points: Any, zones: Any, *, times: Any = None, speed: Any = None,
                  t0: float = 0.0, metric: Metric | str = "linear",
                  per: Per | str = "distance") -> ExposureReport:
    """Exact exposure of a polyline of straight legs, in 3-D and in time (closed forms).

    Parameters
    ----------
    points : array_like, shape (n, 3) or (n, 2), metres
        The legs' ends ``x, y, z`` (without ``z`` the bands are ignored: the plan view).
    zones : ZoneSet or sequence of zones
        Bands, activity windows and circles moving at constant velocity are exact; a growing
        circle is refused (see the module docstring: :func:`riskopt.dynamics.track_exposure`).
    times : array_like, shape (n,), s, keyword-only, optional
        When each point is flown (seconds from departure; each leg at constant velocity).
    speed : float or array_like, shape (n - 1,), m/s, keyword-only, optional
        Instead of ``times``: the legs are flown at this speed from ``t0`` (:func:`leg_times`).
    t0 : float, s, keyword-only, default 0
        Start time with ``speed``.
    metric : Metric or str, keyword-only, default ``"linear"``
        As :func:`riskopt.exposure.path_exposure`; ``segment`` (an area in plan view, of the
        in-band part of each leg) only with static circles.
    per : {"distance", "time"}, keyword-only
        ``∫ rho ds`` (3-D arc length) or ``∫ rho dt``.

    Returns
    -------
    ExposureReport
        ``per_piece`` per leg (n - 1,), ``per_zone`` (k,).

    Raises
    ------
    ValidationError
        ``times`` when the zones move or have windows (or ``per="time"``) and neither
        ``times`` nor ``speed`` is given; ``zones[i].growth`` for a growing circle.

    Examples
    --------
    >>> from riskopt.zones import CircleZone
    >>> cell = CircleZone([50, -20], 5.0, velocity=(0, 2))   # at (50, 0) at t = 10 s: 10 m across
    >>> round(legs_exposure([[0, 0, 30], [100, 0, 30]], cell, speed=5.0, metric="chord").total, 9)
    9.284766909
    >>> legs_exposure([[0, 0, 30], [100, 0, 30]], cell)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: times are needed: zones[0] moves, grows or has active windows, so the exposure depends on when each point is flown (give times= or speed=, or use Trajectory.exposure), got None
    """
    zs = as_zoneset(zones)
    met = Metric.coerce(metric, "metric")
    pr = Per.coerce(per, "per")
    dim = 3 if np.ndim(points) == 2 and np.shape(points)[1] == 3 else 2
    pts = as_points(points, "points", dim=dim, min_count=2)
    t = _times(pts, times, speed, t0)
    n, k = len(pts) - 1, len(zs)
    if t is None and not zs.is_static:
        j = next(i for i, z in enumerate(zs.zones) if not z.is_static)
        raise ValidationError("times", f"are needed: zones[{j}] moves, grows or has active "
                              "windows, so the exposure depends on when each point is flown "
                              "(give times= or speed=, or use Trajectory.exposure)", None)
    if t is None and pr is Per.TIME:
        raise ValidationError("times", "are needed with per='time' (give times= or speed=)",
                              None)
    grow = np.flatnonzero(zs.growths != 0)
    if grow.size:
        j = int(zs.circle_ids[grow[0]])
        raise ValidationError(f"zones[{j}].growth", "has no closed form along a leg (the radius "
                              "changes along the chord); riskopt.dynamics.track_exposure "
                              "integrates growing zones adaptively with an error bound",
                              float(zs.growths[grow[0]]))
    if met is Metric.SEGMENT and (len(zs.polygon_ids) or not zs.is_static):
        raise MetricError("metric", "'segment' (Lemma 1's area) is defined for static circle "
                          "zones only; use 'chord' or 'profile'", "segment")
    A, B = pts[:-1], pts[1:]
    ta = t[:-1] if t is not None else np.zeros(n)
    tb = t[1:] if t is not None else np.zeros(n)
    length = np.linalg.norm(B - A, axis=1)
    flat = np.hypot(*(B[:, :2] - A[:, :2]).T)
    per_piece, per_zone = np.zeros(n), np.zeros(k)
    if k == 0:
        return ExposureReport(0.0, per_zone, per_piece, met, pr)
    leg, ti = _pairs(A, B, ta, tb, zs)
    zone = zs.tree_ids[ti] if len(ti) else ti
    lo, hi = np.zeros(len(leg)), np.ones(len(leg))
    if pts.shape[1] == 3 and zs.has_bands:
        lo, hi = _clip(lo, hi, A[leg, 2], B[leg, 2] - A[leg, 2], zs.floors[zone],
                       zs.ceilings[zone])
    leg, zone, lo, hi = _windows(leg, zone, lo, hi, ta, tb, zs)
    ok = hi > lo
    leg, zone, lo, hi = leg[ok], zone[ok], lo[ok], hi[ok]
    scale = (tb - ta) if pr is Per.TIME else length        # per unit of λ
    val = np.zeros(len(leg))
    row_of = np.full(k, -1)
    row_of[zs.circle_ids] = np.arange(len(zs.circle_ids))
    rows = row_of[zone]
    circ = rows >= 0
    if np.any(circ):
        val[circ] = _circles(A, B, ta, tb, zs, met, pr, leg[circ], rows[circ], lo[circ],
                             hi[circ], scale, flat)
    if np.any(~circ):
        val[~circ] = _polygons(A, B, zs, leg[~circ], zone[~circ], lo[~circ], hi[~circ],
                               scale, flat)
    np.add.at(per_piece, leg, val)
    np.add.at(per_zone, zone, val)
    return ExposureReport(float(math.fsum(per_zone)), per_zone, per_piece, met, pr)


def _circles(A, B, ta, tb, zs, met, pr, leg, rows, lo, hi, scale, flat) -> np.ndarray:
    """Closed forms of the (leg, circle row, [lo, hi]) parts in the zones' moving frames."""
    v = zs.velocities[rows]
    a = A[leg, :2] - zs.centers[rows] - ta[leg][:, None] * v
    b = B[leg, :2] - zs.centers[rows] - tb[leg][:, None] * v
    d = b - a
    rel = np.hypot(d[:, 0], d[:, 1])
    r, w = zs.radii[rows], zs.weights[rows]
    out = np.zeros(len(leg))
    move = rel > 0
    safe = np.where(move, rel, 1.0)
    u = d / safe[:, None]
    foot = -(a[:, 0] * u[:, 0] + a[:, 1] * u[:, 1])
    h = np.abs(a[:, 0] * u[:, 1] - a[:, 1] * u[:, 0])
    s0, s1 = lo * rel - foot, hi * rel - foot
    dist = np.hypot(a[:, 0], a[:, 1])                     # constant when rel == 0
    groups = (zs.profile_groups(rows) if met is Metric.PROFILE
              else [(METRIC_PROFILES.get(met), np.arange(len(rows)), {})])
    for prof, m, params in groups:
        if prof is None:                                   # 'segment': an area in plan view
            area = segment_area(r[m], h[m], s0[m], s1[m]) * w[m]
            if pr is Per.TIME:
                area = area * np.where(flat[leg[m]] > 0, (tb - ta)[leg[m]]
                                       / np.where(flat[leg[m]] > 0, flat[leg[m]], 1.0), 0.0)
            out[m] = np.where(move[m], area, 0.0)
            continue
        line = prof.line_integral(r[m], h[m], s0[m], s1[m], **params) * w[m]
        const = prof.density(dist[m], r[m], w[m], **params) * (hi[m] - lo[m])
        out[m] = np.where(move[m], line * scale[leg[m]] / safe[m], const * scale[leg[m]])
    return out


def _polygons(A, B, zs, leg, zone, lo, hi, scale, flat) -> np.ndarray:
    """Weight times the part of each clipped leg whose plan view is inside the polygon."""
    import shapely

    d = B[leg, :2] - A[leg, :2]
    p0 = A[leg, :2] + lo[:, None] * d
    p1 = A[leg, :2] + hi[:, None] * d
    polys = np.array([zs.zones[int(j)].polygon for j in zone], dtype=object)
    weight = np.array([zs.zones[int(j)].weight for j in zone])
    moving = flat[leg] > 0
    out = np.zeros(len(leg))
    if np.any(moving):
        m = moving
        lines = shapely.linestrings(np.stack([p0[m], p1[m]], axis=1))
        rings = np.array([p.exterior for p in polys[m]], dtype=object)
        inside = (shapely.length(shapely.intersection(lines, polys[m]))
                  - shapely.length(shapely.intersection(lines, rings)))
        out[m] = np.maximum(inside, 0.0) / flat[leg[m]] * scale[leg[m]] * weight[m]
    if np.any(~moving):
        m = ~moving
        ins = np.array([shapely.contains_xy(p, x, y) for p, (x, y) in zip(polys[m], p0[m])])
        out[m] = ins * weight[m] * (hi[m] - lo[m]) * scale[leg[m]]
    return out
