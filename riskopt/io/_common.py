"""What the writers of :mod:`riskopt.io` share: the inputs (unwrapping results, polylines, the
origin), the CSV reader, sampling (dense points, Douglas-Peucker waypoints kept as safe as the input), the
cumulative risk and energy, the risk units, the metadata block and the MAVLink mission items.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._version import __version__
from ..dynamics import Trajectory
from ..dynamics.hardzones import hard_zone_check, path_hard_zone_check
from ..errors import ExportError, RiskoptTypeError, ValidationError
from ..exposure import path_exposure
from ..geo import enu_to_geodetic
from ..geometry import Arc, Path, Straight
from ..planners.hard import hard_margin
from ..problem import Origin
from ..zones import CircleZone, Profile

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3


# ----------------------------------------------------------------------------- inputs


def _unwrap(obj: Any) -> tuple[Any, Any]:
    """(trajectory_or_path, original): results with .trajectory / .path are unwrapped."""
    if isinstance(obj, (Trajectory, Path, Straight, Arc, np.ndarray, list, tuple)):
        return obj, obj
    for attr in ("trajectory", "path"):
        inner = getattr(obj, attr, None)
        if inner is not None:
            return inner, obj
    raise RiskoptTypeError("export needs a Trajectory, a Path (or Straight/Arc/polyline), or a "
                           f"result with a 'trajectory' or 'path'; got {type(obj).__name__}")


def _as_path(obj: Any) -> Path | np.ndarray:
    if isinstance(obj, (Straight, Arc)):
        return Path([obj])
    if isinstance(obj, (list, tuple, np.ndarray)):
        arr = np.asarray(obj, dtype=float)
        if arr.ndim != 2 or arr.shape[1] not in (2, 3) or len(arr) < 2:
            raise ValidationError("path", "must be a polyline of shape (n, 2) or (n, 3), n >= 2",
                                  f"shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValidationError("path", "must contain only finite coordinates", arr.tolist()[:4])
        return arr
    return obj


def _origin(origin: Any, problem: Any, needed: bool, fmt: str) -> Any:
    if origin is None and problem is not None:
        origin = getattr(problem, "origin", None)
    if origin is None:
        if needed:
            raise ValidationError("origin", f"is required for the geographic format "
                                  f"'{fmt}': pass origin=(lat, lon, alt) or a problem "
                                  "with an 'origin'", None)
        return None
    if isinstance(origin, Mapping):
        origin = Origin(**origin)
    if not hasattr(origin, "lat"):
        origin = Origin(*list(origin))
    return origin


def read_csv(file: str | FsPath) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`~riskopt.io.export` (csv, crazyflie or px4): column name ->
    array (``#`` comment lines, such as a trajectory's model line, are skipped).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> from riskopt.io import export
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> cols = read_csv(export(Straight([0, 0], [3, 4]), d / "line.csv", altitude=10).path)
    >>> list(cols), float(cols["s"][-1]), float(cols["z"][0])
    (['s', 'x', 'y', 'z'], 5.0, 10.0)
    """
    with open(file, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(line for line in fh if not line.startswith("#")))
    if not rows:
        raise ValidationError("file", "is empty", str(file))
    head, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body], dtype=float).reshape(len(body),
                                                                                  len(head))
    return {h: data[:, i] for i, h in enumerate(head)}


def _hard_zone_guard(obj: Any, zones: Any, problem: Any, altitude: float, margin: Any,
                     allow: bool, target: Any) -> tuple[str, ...]:
    """The pre-write step of every writer: the trajectory (or path, at ``altitude``) against
    every hard zone plus ``margin`` (default: the problem's
    :func:`~riskopt.planners.hard.hard_margin`, else 0), exactly
    (:mod:`riskopt.dynamics.hardzones`).  A violation raises :class:`ExportError` naming the
    zone and the time (or the distance along the path), unless ``allow`` (then a note says
    so).  Returns the notes."""
    if zones is None or not zones.any_hard:
        return ()
    m = (hard_margin(problem) if problem is not None else 0.0) if margin is None else float(margin)
    if isinstance(obj, Trajectory):
        chk = hard_zone_check(obj, zones, margin=m)
    else:
        chk = path_hard_zone_check(obj, zones, margin=m, altitude=altitude)
    if chk.ok:
        return (f"checked clear of the {chk.checked} hard zones (margin {m:g} m)",)
    if allow:
        return (f"WRITTEN DESPITE a hard zone (allow_hard_zones=True): {chk}",)
    raise ExportError(f"refusing to write {target}: the flight touches a hard (no-fly) zone: "
                      f"{chk}; re-plan (every strategy treats hard zones as obstacles) or pass "
                      "allow_hard_zones=True (--allow-hard-zones) to write it anyway")


# ----------------------------------------------------------------------------- sampling


def _cumulative_risk(traj: Any, times: np.ndarray, zones: Any, per: str) -> np.ndarray:
    """Exposure accumulated up to each time: the exact risk of the trajectory's own pieces
    (:meth:`~riskopt.Trajectory.cumulative_exposure`, each zone's own profile as the NLP's exact
    risk), so its last value is ``PlanResult.risk`` and its derivative the ``risk_rate`` column
    (``zones.density`` times the ground speed, or the density itself per time)."""
    times = np.asarray(times, dtype=float)
    t0, tf = float(traj.t[0]), float(traj.t[-1])
    tq = np.clip(times, t0, tf)
    order = np.argsort(tq, kind="stable")
    cum, _ = traj.cumulative_exposure(zones, tq[order], "profile", per)
    out = np.empty(len(tq))
    out[order] = cum
    return out


def _cumulative_energy(traj: Any, times: np.ndarray) -> np.ndarray:
    """Energy used up to each time, J (exact for zero-order-hold inputs, else trapezoids on
    eight sub-steps per interval)."""
    t = traj.t
    if getattr(traj.interpolation, "value", traj.interpolation) == "zoh":
        p = np.asarray(traj.model.power(traj.u), dtype=float)
        node = np.concatenate([[0.0], np.cumsum(p * np.diff(t))])
        i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
        return node[i] + p[i] * (times - t[i])
    fine = np.unique(np.concatenate([np.linspace(t[j], t[j + 1], 9) for j in range(len(t) - 1)]))
    pw = traj.power(fine)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (pw[1:] + pw[:-1]) * np.diff(fine))])
    return np.interp(times, fine, cum)


def _path_points(path: Any, altitude: float, max_deviation: float, zones: Any = None
                 ) -> np.ndarray:
    """Polyline (m, 3) of a path: arcs sampled circumscribed (outside their circle) and kept out
    of the circle zones that the exact arcs avoid (:meth:`~riskopt.geometry.Path.sample`)."""
    if isinstance(path, np.ndarray):
        if path.shape[1] == 3:
            return path
        return np.column_stack([path, np.full(len(path), altitude)])
    circles = None if zones is None or not len(zones.circle_ids) else (
        zones.subset(zones.circle_ids))
    pts = path.sample(max_deviation, avoid=circles)
    return np.column_stack([pts, np.full(len(pts), altitude)])


def _trajectory_points(traj: Any, max_deviation: float) -> tuple[np.ndarray, np.ndarray]:
    try:
        return traj.dense_positions(max_deviation)
    except AttributeError:  # pragma: no cover
        tt = np.linspace(traj.t[0], traj.t[-1], 50 * len(traj.t))
        return tt, traj.sample(tt)[:, 0:3]


def _douglas_peucker(pts: np.ndarray, tol: float) -> np.ndarray:
    """Indices of a subset of ``pts`` (m, 3) whose polyline is within ``tol`` of every point."""
    keep = np.zeros(len(pts), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = pts[i], pts[j]
        seg = pts[i + 1:j]
        d = b - a
        dd = float(d @ d)
        if dd == 0:
            dist = np.linalg.norm(seg - a, axis=1)
        else:
            t = np.clip((seg - a) @ d / dd, 0.0, 1.0)
            dist = np.linalg.norm(seg - (a + t[:, None] * d), axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return np.flatnonzero(keep)


def _waypoints(obj: Any, *, zones: Any, altitude: float, max_deviation: float
               ) -> tuple[np.ndarray, np.ndarray | None, float, list[str]]:
    """Waypoints (w, 3), their times (or None), the stated deviation, notes."""
    notes: list[str] = []
    fine = min(max_deviation / 4.0, 0.05)
    if isinstance(obj, Trajectory):
        times, dense = _trajectory_points(obj, fine)
    else:
        times, dense = None, _path_points(obj, altitude, fine, zones)
    idx = _douglas_peucker(dense, max_deviation - fine)
    if zones is not None and len(zones):
        base = path_exposure(dense[:, 0:2], zones, metric="profile").total
        for _ in range(60):
            wp = dense[idx]
            per = path_exposure(wp[:, 0:2], zones, metric="profile").per_piece
            bad = np.flatnonzero(per > base + 1e-12)
            if not bad.size:
                break
            added = []
            for b in bad:
                i, j = idx[b], idx[b + 1]
                if j > i + 1:
                    added.append((i + j) // 2)
            if not added:
                notes.append("the waypoint polyline could not be made as safe as the input")
                break
            idx = np.unique(np.concatenate([idx, added]))
        if base == 0 and path_exposure(dense[idx][:, 0:2], zones,
                                       metric="profile").total == 0:
            notes.append("the waypoint polyline has zero exposure, like the input")
    return dense[idx], (None if times is None else times[idx]), max_deviation, notes


def _yaw_of(traj: Any, convention: str = "zyx") -> np.ndarray | None:
    """Yaw at the nodes (unwrapped), ENU, rad; None for a model without attitude.

    ``"zyx"``: the Z-Y-X Euler yaw (heading of body ``x``; PX4's setpoint yaw).  ``"zxy"``: the
    yaw of Mellinger's construction (``x_c = (cos yaw, sin yaw, 0)``, body ``y`` = ``z_b x x_c``
    normalised), which the Crazyflie's controller and :func:`~riskopt.trajopt.flat_state` use:
    a constant flat yaw stays constant here while the vehicle tilts."""
    if traj.model.nx < 13:
        return None
    w, x, y, z = (traj.x[:, 6 + i] for i in range(4))
    if convention == "zxy":
        yaw = np.arctan2(2 * (w * z - x * y), 1 - 2 * (x ** 2 + z ** 2))
    else:
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y ** 2 + z ** 2))
    return np.unwrap(yaw)


# ----------------------------------------------------------------------------- metadata


# circle profiles whose density is the bare weight times a dimensionless factor
_WEIGHT_VALUED = frozenset({Profile.UNIFORM, Profile.GAUSSIAN})


def _risk_units(zones: Any, per: str) -> tuple[str, str]:
    """Units of the ``risk_rate`` and ``cumulative_risk`` columns.

    The risk density (:meth:`~riskopt.zones.ZoneSet.density`) is ``weight x metres`` for circle
    zones with a ``linear`` or ``quadratic`` profile and the bare ``weight`` (dimensionless) for
    ``uniform`` and ``gaussian`` circles (``w`` times a step or ``exp(-d²/2sigma²)``) and
    polygons; the risk integrates it per metre of ground track (``per="distance"``: rate =
    density x ground speed) or per second (``per="time"``)."""
    kinds = {"m" if isinstance(z, CircleZone) and z.profile not in _WEIGHT_VALUED else "1"
             for z in (zones if zones is not None else [])}
    if kinds == {"m"}:
        return ("m^2/s", "m^2") if per == "distance" else ("m", "m*s")
    if kinds == {"1"}:
        return ("m/s", "m") if per == "distance" else ("1", "s")
    # mixed profiles: the density's own unit differs between zones
    return (("density*m/s", "density*m") if per == "distance" else ("density", "density*s"))


def _metadata(traj_or_path: Any, problem: Any, zones: Any, per: str) -> dict[str, Any]:
    meta: dict[str, Any] = {"generator": "riskopt", "riskopt_version": __version__,
                            "frame": "ENU (x east, y north, z up), metres"}
    if problem is not None:
        meta["problem"] = problem.name
    if isinstance(traj_or_path, Trajectory):
        meta["vehicle"] = traj_or_path.model.vehicle.name
        meta["model"] = traj_or_path.model.kind.value
        meta["metrics"] = {"duration_s": traj_or_path.duration, "length_m": traj_or_path.length,
                           "energy_J": traj_or_path.energy()}
        if zones is not None:
            meta["metrics"]["risk"] = traj_or_path.exposure(zones, "profile", per).total
            meta["metrics"]["risk_metric"] = f"profile (each zone's own density), per {per}"
    elif isinstance(traj_or_path, Path):
        meta["metrics"] = {"length_m": traj_or_path.length}
        if zones is not None:
            meta["metrics"]["risk"] = path_exposure(traj_or_path, zones, metric="profile").total
            meta["metrics"]["risk_metric"] = "profile (each zone's own density), per distance"
    return meta


# ----------------------------------------------------------------------------- MAVLink missions

MissionItem = tuple[int, int, list, float, float, float]


def _mission(points: np.ndarray, times: np.ndarray | None, traj: Any, origin: Any, *,
             takeoff: bool, land: bool, speed_tolerance: float, cruise_speed: float | None
             ) -> tuple[list[MissionItem], float]:
    """(command, frame, params[0:4], lat, lon, alt) items and the cruise speed."""
    lla = enu_to_geodetic(points, origin)
    items: list[MissionItem] = []
    speeds: np.ndarray | None = None
    if times is not None and traj is not None:
        seg_len = np.linalg.norm(np.diff(points, axis=0), axis=1)
        seg_dt = np.diff(times)
        speeds = np.where(seg_dt > 0, seg_len / np.maximum(seg_dt, 1e-12), 0.0)
    cruise = cruise_speed if cruise_speed is not None else (
        float(np.median(speeds)) if speeds is not None and len(speeds) else 5.0)
    if takeoff:
        items.append((MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None],
                      lla[0, 0], lla[0, 1], float(points[0, 2])))
    current = None
    for k in range(len(points)):
        if k == 0 and takeoff:
            continue
        if speeds is not None and k >= 1:
            v = float(speeds[k - 1])
            if v > 0 and (current is None or abs(v - current) > speed_tolerance):
                items.append((MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, [1, round(v, 3), -1, 0],
                              0.0, 0.0, 0.0))
                current = v
        items.append((MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None],
                      lla[k, 0], lla[k, 1], float(points[k, 2])))
    if land:
        items.append((MAV_CMD_NAV_LAND, MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None],
                      lla[-1, 0], lla[-1, 1], 0.0))
    return items, cruise


def _mission_of(obj: Any, request: Any) -> tuple[list[MissionItem], float, float, list[str]]:
    """The mission of a trajectory or path (plan and WPL): items, cruise speed, the waypoint
    polyline's deviation and notes."""
    pts, times, deviation, notes = _waypoints(obj, zones=request.zones,
                                              altitude=request.altitude,
                                              max_deviation=request.max_deviation)
    mission, cruise = _mission(pts, times, obj if isinstance(obj, Trajectory) else None,
                               request.origin, takeoff=request.takeoff, land=request.land,
                               speed_tolerance=request.speed_tolerance,
                               cruise_speed=request.cruise_speed)
    return mission, cruise, deviation, notes
