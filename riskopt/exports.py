"""Writers (and readers) for the files users fly with: CSV, JSON, QGroundControl ``.plan``,
MAVLink ``QGC WPL 110``, GeoJSON, Crazyflie polynomial trajectories and PX4 setpoints.

:func:`export` takes a :class:`~riskopt.trajectory.Trajectory`, a :class:`~riskopt.geometry.Path`
(or a piece or an (n, 2|3) polyline), or any result object with a ``trajectory`` or ``path``
attribute (plans, smoothing, planners).

* Geometric formats (``csv``, ``json``, ``plan``, ``wpl``, ``geojson``) accept paths and
  trajectories.  Time-based formats (``crazyflie``, ``px4``) need a trajectory: smooth a path
  first (:func:`riskopt.smooth`), since a path with corners has no kinematically consistent
  time law.
* Geographic formats (``plan``, ``wpl``, ``geojson``) need an ``origin`` (lat, lon, alt of the
  local frame's origin), given directly or by the problem; positions are converted exactly
  (:mod:`riskopt.geo`).
* Every writer is atomic (a temporary file, then a rename): a failure leaves no partial file
  and an existing file untouched.

Frames: riskopt's local frame is East-North-Up (``x`` east, ``y`` north, ``z`` altitude above
the origin).  PX4 setpoints are written in NED (``x`` north, ``y`` east, ``z`` down).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ._io import atomic_write
from ._validation import Choice, positive
from .errors import ExportError, RiskoptTypeError, ValidationError
from .geometry import Arc, Path, Straight

__all__ = ["ExportFormat", "ExportReport", "export", "read_csv", "read_json", "read_plan",
           "read_wpl", "read_crazyflie", "read_px4", "CRAZYFLIE_MAX_PIECES"]

#: the Crazyflie firmware holds at most 31 polynomial pieces (4096 bytes, 132 bytes a piece)
CRAZYFLIE_MAX_PIECES = 31

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3


class ExportFormat(Choice):
    """File formats of :func:`export` (accepts the string names)."""

    CSV = "csv"
    JSON = "json"
    PLAN = "plan"
    WPL = "wpl"
    GEOJSON = "geojson"
    CRAZYFLIE = "crazyflie"
    PX4 = "px4"


_SUFFIX = {".csv": ExportFormat.CSV, ".json": ExportFormat.JSON, ".plan": ExportFormat.PLAN,
           ".waypoints": ExportFormat.WPL, ".wpl": ExportFormat.WPL,
           ".geojson": ExportFormat.GEOJSON}


@dataclass(frozen=True)
class ExportReport:
    """What :func:`export` wrote.

    Attributes
    ----------
    path : pathlib.Path
    format : ExportFormat
    items : int
        Rows, waypoints, features or polynomial pieces written.
    max_deviation : float or None
        Metres: largest distance between what was written and the input (waypoint polyline
        or polynomial fit); 0 for exact formats, None where not applicable.
    notes : tuple of str
    """

    path: FsPath
    format: ExportFormat
    items: int
    max_deviation: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)


# ----------------------------------------------------------------------------- inputs


def _unwrap(obj: Any) -> tuple[Any, Any]:
    """(trajectory_or_path, original): results with .trajectory / .path are unwrapped."""
    from .trajectory import Trajectory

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


def _origin(origin: Any, problem: Any, needed: bool, fmt: ExportFormat) -> Any:
    if origin is None and problem is not None:
        origin = getattr(problem, "origin", None)
    if origin is None:
        if needed:
            raise ValidationError("origin", f"is required for the geographic format "
                                  f"'{fmt.value}': pass origin=(lat, lon, alt) or a problem "
                                  "with an 'origin'", None)
        return None
    if isinstance(origin, Mapping):
        from .problem import Origin

        origin = Origin(**origin)
    if not hasattr(origin, "lat"):
        vals = list(origin)
        from .problem import Origin

        origin = Origin(*vals)
    return origin


# ----------------------------------------------------------------------------- sampling


def _traj_table(traj: Any, times: np.ndarray, zones: Any, per: str) -> dict[str, np.ndarray]:
    """Columns of the trajectory at ``times`` (see :func:`export` for the list)."""
    model = traj.model
    state = traj.sample(times)
    u = traj.input_at(times)
    xdot = model.xdot(state, u)
    cols: dict[str, np.ndarray] = {"t": times}
    for i, nm in enumerate(("x", "y", "z", "vx", "vy", "vz")):
        cols[nm] = state[:, i]
    for i, nm in enumerate(("ax", "ay", "az")):
        cols[nm] = xdot[:, 3 + i]
    q = _attitude(traj, state, u)
    for i, nm in enumerate(("qw", "qx", "qy", "qz")):
        cols[nm] = q[:, i]
    if model.nx >= 13:
        for i, nm in enumerate(("wx", "wy", "wz")):
            cols[nm] = state[:, 10 + i]
    else:
        for nm in ("wx", "wy", "wz"):
            cols[nm] = np.full(len(times), np.nan)
    for i, nm in enumerate(model.input_names):
        cols[nm] = u[:, i]
    if zones is not None and len(zones):
        rho = np.asarray(zones.density(state[:, 0:2]), dtype=float)
        speed = np.linalg.norm(state[:, 3:5], axis=1)
        cols["risk_rate"] = rho * speed if per == "distance" else rho
        cols["cumulative_risk"] = _cumulative_risk(traj, times, zones, per)
    power = traj.power(times)
    cols["power"] = power
    cols["cumulative_energy"] = _cumulative_energy(traj, times)
    return cols


def _attitude(traj: Any, state: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Quaternions (m, 4): the quadrotor's own, or the point mass's thrust direction (yaw 0)."""
    if traj.model.nx >= 13:
        return state[:, 6:10]
    f = np.asarray(u, dtype=float)
    n = np.linalg.norm(f, axis=1, keepdims=True)
    zb = np.where(n > 0, f / np.where(n > 0, n, 1.0), np.array([0.0, 0.0, 1.0]))
    # shortest rotation from e_z to z_b
    w = 1.0 + zb[:, 2]
    q = np.column_stack([w, -zb[:, 1], zb[:, 0], np.zeros(len(zb))])
    norm = np.linalg.norm(q, axis=1, keepdims=True)
    flip = norm[:, 0] < 1e-12
    q[flip] = [0.0, 1.0, 0.0, 0.0]
    norm[flip] = 1.0
    return q / norm


def _cumulative_risk(traj: Any, times: np.ndarray, zones: Any, per: str) -> np.ndarray:
    """Exposure accumulated up to each time: exact exposure of the dense polyline, cumulated.

    Each zone's own profile (metric ``"profile"``, as the NLP's exact risk), so that its
    derivative is the ``risk_rate`` column (``zones.density`` times the ground speed, or the
    density itself per time)."""
    from .exposure import path_exposure

    try:
        dense_t, dense_p = traj.dense_positions(0.01)
    except AttributeError:  # pragma: no cover - older Trajectory
        dense_t = np.linspace(traj.t[0], traj.t[-1], 20 * len(traj.t))
        dense_p = traj.sample(dense_t)[:, 0:3]
    xy = dense_p[:, 0:2]
    if per == "time":
        seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        dt = np.diff(dense_t)
        still = seg <= 1e-12
        speed = np.where(still, 1.0, seg / dt)
        rep = path_exposure(xy, zones, metric="profile", per="time", speed=speed)
        pieces = rep.per_piece.copy()
        mid = 0.5 * (xy[:-1] + xy[1:])
        pieces[still] = zones.density(mid[still]) * dt[still] if np.any(still) else 0.0
    else:
        pieces = path_exposure(xy, zones, metric="profile").per_piece
    cum = np.concatenate([[0.0], np.cumsum(pieces)])
    return np.interp(times, dense_t, cum)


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
    from .exposure import path_exposure
    from .trajectory import Trajectory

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


# ----------------------------------------------------------------------------- writers


def _write_table(cols: dict[str, np.ndarray]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = list(cols)
    w.writerow(names)
    data = np.column_stack([np.asarray(cols[n], dtype=float) for n in names])
    for r in data:
        w.writerow([repr(float(v)) if math.isfinite(v) else "nan" for v in r])
    return buf.getvalue()


def _risk_units(zones: Any, per: str) -> tuple[str, str]:
    """Units of the ``risk_rate`` and ``cumulative_risk`` columns.

    The risk density (:meth:`~riskopt.zones.ZoneSet.density`) is ``weight x metres`` for circle
    zones with a ``linear`` or ``quadratic`` profile and the bare ``weight`` (dimensionless) for
    ``uniform`` circles and polygons; the risk integrates it per metre of ground track
    (``per="distance"``: rate = density x ground speed) or per second (``per="time"``)."""
    from .zones import CircleZone, Profile

    kinds = {"m" if isinstance(z, CircleZone) and z.profile is not Profile.UNIFORM else "1"
             for z in (zones if zones is not None else [])}
    if kinds == {"m"}:
        return ("m^2/s", "m^2") if per == "distance" else ("m", "m*s")
    if kinds == {"1"}:
        return ("m/s", "m") if per == "distance" else ("1", "s")
    # mixed profiles: the density's own unit differs between zones
    return (("density*m/s", "density*m") if per == "distance" else ("density", "density*s"))


def _units(names: list[str], zones: Any = None, per: str = "distance") -> dict[str, str]:
    u = {"t": "s", "s": "m", "x": "m", "y": "m", "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
         "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "qw": "1", "qx": "1", "qy": "1", "qz": "1",
         "wx": "rad/s", "wy": "rad/s", "wz": "rad/s", "T0": "N", "T1": "N", "T2": "N", "T3": "N",
         "fx": "m/s^2", "fy": "m/s^2", "fz": "m/s^2", "power": "W", "cumulative_energy": "J"}
    u["risk_rate"], u["cumulative_risk"] = _risk_units(zones, per)
    return {n: u.get(n, "") for n in names}


def _metadata(traj_or_path: Any, problem: Any, zones: Any, per: str) -> dict[str, Any]:
    from . import __version__
    from .trajectory import Trajectory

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
            from .exposure import path_exposure

            meta["metrics"]["risk"] = path_exposure(traj_or_path, zones, metric="profile").total
            meta["metrics"]["risk_metric"] = "profile (each zone's own density), per distance"
    return meta


def _plan_item(seq: int, command: int, frame: int, params: list, alt: float) -> dict[str, Any]:
    return {"type": "SimpleItem", "autoContinue": True, "command": command, "doJumpId": seq,
            "frame": frame, "params": params, "AMSLAltAboveTerrain": None, "Altitude": alt,
            "AltitudeMode": 1}


def _mission(points: np.ndarray, times: np.ndarray | None, traj: Any, origin: Any, *,
             takeoff: bool, land: bool, speed_tolerance: float, cruise_speed: float | None
             ) -> tuple[list[tuple[int, int, list, float, float, float]], float]:
    """(command, frame, params[0:4], lat, lon, alt) items and the cruise speed."""
    from .geo import enu_to_geodetic

    lla = enu_to_geodetic(points, origin)
    items: list[tuple[int, int, list, float, float, float]] = []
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


def _plan_text(items: list, origin: Any, cruise: float) -> str:
    out = []
    for seq, (cmd, frame, p, lat, lon, alt) in enumerate(items, start=1):
        if cmd == MAV_CMD_DO_CHANGE_SPEED:
            params = [p[0], p[1], p[2], 0, 0, 0, 0]
            out.append(_plan_item(seq, cmd, frame, params, 0))
        else:
            params = [p[0], p[1], p[2], p[3], round(lat, 9), round(lon, 9), round(alt, 3)]
            out.append(_plan_item(seq, cmd, frame, params, round(alt, 3)))
    plan = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2,
                        "cruiseSpeed": round(float(cruise), 3), "hoverSpeed": 5,
                        "globalPlanAltitudeMode": 1,
                        "plannedHomePosition": [origin.lat, origin.lon, origin.alt],
                        "items": out},
            "geoFence": {"version": 2, "circles": [], "polygons": []},
            "rallyPoints": {"version": 2, "points": []}}
    return json.dumps(plan, indent=4) + "\n"


def _wpl_text(items: list, origin: Any) -> str:
    def num(v: Any) -> str:
        if v is None:
            return "0"
        f = float(v)
        return str(int(f)) if f.is_integer() else repr(round(f, 9))

    lines = ["QGC WPL 110",
             "\t".join(["0", "1", str(MAV_FRAME_GLOBAL), str(MAV_CMD_NAV_WAYPOINT), "0", "0", "0",
                        "0", f"{origin.lat:.9f}", f"{origin.lon:.9f}", num(origin.alt), "1"])]
    for seq, (cmd, frame, p, lat, lon, alt) in enumerate(items, start=1):
        if cmd == MAV_CMD_DO_CHANGE_SPEED:
            lat_s, lon_s, alt_s = "0", "0", "0"
        else:
            lat_s, lon_s, alt_s = f"{lat:.9f}", f"{lon:.9f}", num(alt)
        lines.append("\t".join([str(seq), "0", str(frame), str(cmd), num(p[0]), num(p[1]),
                                num(p[2]), num(p[3]), lat_s, lon_s, alt_s, "1"]))
    return "\n".join(lines) + "\n"


def _geojson_text(points: np.ndarray, origin: Any, zones: Any, meta: dict[str, Any]) -> str:
    from .geo import enu_to_geodetic
    from .zones import CircleZone

    def lonlat(pts: np.ndarray) -> list[list[float]]:
        lla = enu_to_geodetic(pts, origin)
        return [[round(float(b), 9), round(float(a), 9), round(float(c), 3)] for a, b, c in lla]

    feats = [{"type": "Feature", "geometry": {"type": "LineString", "coordinates": lonlat(points)},
              "properties": {"kind": "route", **{k: v for k, v in meta.items()
                                                 if not isinstance(v, dict)},
                             **meta.get("metrics", {})}}]
    for i, z in enumerate(zones if zones is not None else []):
        if isinstance(z, CircleZone):
            n = 64
            rr = z.radius / math.cos(math.pi / n)      # circumscribed: contains the disk
            ang = 2 * math.pi * np.arange(n + 1) / n
            ring = z.center + rr * np.column_stack([np.cos(ang), np.sin(ang)])
            props = {"kind": "zone", "index": i, "shape": "circle", "radius_m": z.radius,
                     "center": lonlat(np.array([[*z.center, 0.0]]))[0][:2],
                     "weight": z.weight, "profile": z.profile.value,
                     "approximation": f"circumscribed {n}-gon"}
        else:
            ring = np.vstack([z.vertices, z.vertices[:1]])
            x, y = ring[:, 0], ring[:, 1]
            if 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) < 0:
                ring = ring[::-1]
            props = {"kind": "zone", "index": i, "shape": "polygon", "weight": z.weight,
                     "profile": z.profile.value}
        coords = lonlat(np.column_stack([ring, np.zeros(len(ring))]))
        coords = [c[:2] for c in coords]
        coords[-1] = coords[0]
        feats.append({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [coords]},
                      "properties": props})
    return json.dumps({"type": "FeatureCollection", "features": feats}, indent=1) + "\n"


# ----------------------------------------------------------------------------- crazyflie


def _poly_from_result(original: Any) -> Any:
    for attr in ("polynomial", "spline", "pieces", "representation"):
        rep = getattr(original, attr, None)
        if rep is not None and hasattr(rep, "durations") and hasattr(rep, "coefficients"):
            return rep
    return None


def _fit_pieces(traj: Any, n_pieces: int, yaw: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares degree-7 pieces (C3 at joints, exact p and v at both ends).

    Returns durations (n,) and coefficients (n, 8, 4) ascending in local time (x, y, z, yaw).
    """
    deg = 7
    nc = deg + 1
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    edges = np.linspace(t0, t1, n_pieces + 1)
    dur = np.diff(edges)
    m_per = 24
    ts = np.concatenate([np.linspace(edges[i], edges[i + 1], m_per, endpoint=False)
                         for i in range(n_pieces)] + [edges[-1:]])
    targets = traj.sample(ts)[:, 0:3]
    if yaw is not None:
        targets = np.column_stack([targets, np.interp(ts, traj.t, yaw)])
    else:
        targets = np.column_stack([targets, np.zeros(len(ts))])
    n_var = n_pieces * nc
    piece = np.minimum(np.searchsorted(edges, ts, side="right") - 1, n_pieces - 1)
    tau = ts - edges[piece]
    a_mat = np.zeros((len(ts), n_var))
    for k in range(nc):
        a_mat[np.arange(len(ts)), piece * nc + k] = tau ** k

    def basis(tau_: float, der: int) -> np.ndarray:
        row = np.zeros(nc)
        for k in range(der, nc):
            row[k] = math.factorial(k) / math.factorial(k - der) * tau_ ** (k - der)
        return row

    cons = []
    rhs_rows = []
    s0, s1 = traj.sample(np.array([t0, t1]))
    ends = {0: (s0[0:3], s0[3:6]), 1: (s1[0:3], s1[3:6])}
    for end, (p, v) in ends.items():
        i = 0 if end == 0 else n_pieces - 1
        tau_ = 0.0 if end == 0 else dur[-1]
        for der, val in ((0, p), (1, v)):
            row = np.zeros(n_var)
            row[i * nc:(i + 1) * nc] = basis(tau_, der)
            cons.append(row)
            yv = 0.0 if yaw is None else (float(yaw[0] if end == 0 else yaw[-1]) if der == 0
                                          else 0.0)
            rhs_rows.append(np.concatenate([np.asarray(val, dtype=float), [yv]]))
    for i in range(n_pieces - 1):
        for der in range(4):
            row = np.zeros(n_var)
            row[i * nc:(i + 1) * nc] = basis(dur[i], der)
            row[(i + 1) * nc:(i + 2) * nc] = -basis(0.0, der)
            cons.append(row)
            rhs_rows.append(np.zeros(4))
    c_mat = np.array(cons)
    d = np.array(rhs_rows)
    if yaw is None:
        # yaw: only continuity, values from targets (zero)
        pass
    # small snap regularisation keeps the system well posed on short pieces
    reg = np.zeros((n_var, n_var))
    for i in range(n_pieces):
        for k in range(4, nc):
            for j in range(4, nc):
                ck = math.factorial(k) / math.factorial(k - 4)
                cj = math.factorial(j) / math.factorial(j - 4)
                p_ = k + j - 8 + 1
                reg[i * nc + k, i * nc + j] = ck * cj * dur[i] ** p_ / p_
    scale = 1e-10 * max(1.0, float(np.trace(a_mat.T @ a_mat))) / max(np.trace(reg), 1e-300)
    h = a_mat.T @ a_mat + scale * reg
    kkt = np.block([[h, c_mat.T], [c_mat, np.zeros((len(c_mat), len(c_mat)))]])
    rhs = np.vstack([a_mat.T @ targets, d])
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:n_var]
    return dur, sol.reshape(n_pieces, nc, 4)


def _eval_pieces(dur: np.ndarray, coef: np.ndarray, ts: np.ndarray, t0: float) -> np.ndarray:
    edges = t0 + np.concatenate([[0.0], np.cumsum(dur)])
    i = np.clip(np.searchsorted(edges, ts, side="right") - 1, 0, len(dur) - 1)
    tau = ts - edges[i]
    powers = tau[:, None] ** np.arange(coef.shape[1])[None, :]
    return np.einsum("mk,mkd->md", powers, coef[i])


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


def _crazyflie(traj: Any, original: Any, *, max_pieces: int, tolerance: float
               ) -> tuple[str, int, float, list[str]]:
    notes: list[str] = []
    if not 1 <= max_pieces:
        raise ValidationError("max_pieces", "must be >= 1", max_pieces)
    if max_pieces > CRAZYFLIE_MAX_PIECES:
        notes.append(f"max_pieces={max_pieces} exceeds the firmware's {CRAZYFLIE_MAX_PIECES} "
                     "pieces (4096 bytes)")
    check_t = np.linspace(traj.t[0], traj.t[-1], 2001)
    truth = traj.sample(check_t)[:, 0:3]
    yaw = _yaw_of(traj, "zxy")
    rep = _poly_from_result(original)
    coef = dur = None
    if rep is not None:
        c = np.asarray(rep.coefficients, dtype=float)
        dd = np.asarray(rep.durations, dtype=float)
        if c.ndim == 3 and c.shape[1] <= 8 and len(dd) <= max_pieces:
            full = np.zeros((len(dd), 8, 4))
            dims = min(c.shape[2], 4)
            full[:, :c.shape[1], :dims] = c[:, :, :dims]
            if dims == 2:
                full[:, 0, 2] = float(np.median(truth[:, 2]))
            if dims < 4 and yaw is not None and np.ptp(yaw) > 1e-9:
                full = None      # a turning yaw the pieces do not carry: fit all four instead
            elif dims < 4 and yaw is not None:
                full[:, 0, 3] = float(yaw[0])
            if full is not None:
                coef, dur = full, dd
                notes.append("pieces copied from the smooth representation")
    if coef is None:
        n = min(max_pieces, max(1, math.ceil(traj.duration / 1.0)))
        while True:
            dur, coef = _fit_pieces(traj, n, yaw)
            err = float(np.max(np.linalg.norm(
                _eval_pieces(dur, coef, check_t, traj.t[0])[:, 0:3] - truth, axis=1)))
            if err <= tolerance or n >= max_pieces:
                break
            n = min(max_pieces, 2 * n)
        notes.append(f"fitted {n} degree-7 pieces (least squares, C3 at the joints)")
    fit = _eval_pieces(dur, coef, check_t, traj.t[0])
    err = float(np.max(np.linalg.norm(fit[:, 0:3] - truth, axis=1)))
    if yaw is not None:
        diff = fit[:, 3] - np.interp(check_t, traj.t, yaw)
        yaw_err = float(np.max(np.abs(np.angle(np.exp(1j * diff)))))   # modulo 2 pi
        notes.append(f"yaw within {yaw_err:.2g} rad of the trajectory's (Mellinger convention)")
    if err > tolerance:
        raise ExportError(f"the Crazyflie fit with {len(dur)} pieces deviates {err:.3g} m from "
                          f"the trajectory (tolerance {tolerance:g} m); pass max_pieces > "
                          f"{len(dur)} (the firmware holds at most {CRAZYFLIE_MAX_PIECES}) or a "
                          "larger tolerance")
    header = ["Duration"] + [f"{ax}^{k}" for ax in ("x", "y", "z", "yaw") for k in range(8)]
    lines = [",".join(header)]
    for i in range(len(dur)):
        vals = [dur[i]] + [coef[i, k, d] for d in range(4) for k in range(8)]
        lines.append(",".join(repr(float(v)) for v in vals))
    return "\n".join(lines) + "\n", len(dur), err, notes


# ----------------------------------------------------------------------------- px4


def _px4(traj: Any, dt: float) -> tuple[str, int]:
    n = max(2, int(math.floor(traj.duration / dt + 1e-9)) + 1)
    ts = traj.t[0] + dt * np.arange(n)
    ts = ts[ts <= traj.t[-1] + 1e-12]
    if ts[-1] < traj.t[-1] - 1e-9:
        ts = np.append(ts, traj.t[-1])
    state = traj.sample(ts)
    acc = traj.model.xdot(state, traj.input_at(ts))[:, 3:6]
    yaw_enu = _yaw_of(traj)
    cols = {
        "timestamp": np.round((ts - ts[0]) * 1e6).astype(np.int64),
        "x": state[:, 1], "y": state[:, 0], "z": -state[:, 2],
        "vx": state[:, 4], "vy": state[:, 3], "vz": -state[:, 5],
        "ax": acc[:, 1], "ay": acc[:, 0], "az": -acc[:, 2],
        "jerk_x": np.full(len(ts), np.nan), "jerk_y": np.full(len(ts), np.nan),
        "jerk_z": np.full(len(ts), np.nan),
    }
    if yaw_enu is not None:
        yaw = np.interp(ts, traj.t, yaw_enu)
        ned = np.pi / 2 - yaw
        cols["yaw"] = (ned + np.pi) % (2 * np.pi) - np.pi
        cols["yawspeed"] = -np.gradient(yaw, ts) if len(ts) > 2 else np.zeros(len(ts))
    else:
        cols["yaw"] = np.full(len(ts), np.nan)
        cols["yawspeed"] = np.full(len(ts), np.nan)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(cols))
    for r in range(len(ts)):
        row = [str(int(cols["timestamp"][r]))]
        for k in list(cols)[1:]:
            v = float(cols[k][r])
            row.append(repr(v) if math.isfinite(v) else "nan")
        w.writerow(row)
    return buf.getvalue(), len(ts)


# ----------------------------------------------------------------------------- export


def export(trajectory_or_path: Any, file: str | FsPath, *, format: ExportFormat | str | None = None,
           origin: Any = None, problem: Any = None, zones: Any = None, altitude: float | None = None,
           per: str = "distance", overwrite: bool = True, max_deviation: float = 1.0,
           dt: float | None = None, takeoff: bool = True, land: bool = True,
           speed_tolerance: float = 0.5, cruise_speed: float | None = None,
           max_pieces: int = CRAZYFLIE_MAX_PIECES, tolerance: float = 0.05) -> ExportReport:
    """Write a trajectory or a path to a file that users fly with.

    Parameters
    ----------
    trajectory_or_path : Trajectory, Path, Straight, Arc, ndarray (n, 2|3), or a result object
        Results with a ``trajectory`` (plans, smoothing) or ``path`` (planners) attribute are
        unwrapped; a smoothing result's polynomial pieces are written as they are to Crazyflie.
    file : path-like
    format : ExportFormat or str, keyword-only, optional
        Default from the suffix: ``.csv``, ``.json``, ``.plan``, ``.waypoints``/``.wpl``,
        ``.geojson``; ``crazyflie`` and ``px4`` (both CSV) must be named.
    origin : Origin, (lat, lon, alt) or mapping, optional
        Geo-reference of the local frame (required by plan, wpl, geojson unless ``problem`` has
        one).  ``alt`` is the home altitude (AMSL); waypoint altitudes are relative to it.
    problem : Problem, optional
        Supplies the name, zones, altitude and origin.
    zones : ZoneSet, optional
        Adds risk rate and cumulative risk columns (CSV/JSON), keeps waypoints as safe as the
        input (plan/wpl), and writes the zones (GeoJSON).
    altitude : float, m, optional
        Altitude of a 2-D path (default: the problem's, else 30 m).
    per : {"distance", "time"}
        How the risk columns integrate.
    overwrite : bool
        With ``False`` an existing file raises instead of being replaced.
    max_deviation : float, m
        Plan/WPL: the polyline through the waypoints stays within this distance of the input.
    dt : float, s, optional
        CSV/JSON of a trajectory: sample every ``dt`` (default: the node times); PX4: setpoint
        period (default 0.02 s).
    takeoff, land : bool
        Plan/WPL: start with a takeoff item at the first point, end with a land item.
    speed_tolerance : float, m/s
        Plan/WPL: a DO_CHANGE_SPEED item is written where the speed changes by more than this.
    cruise_speed : float, m/s, optional
        Plan: the mission's cruise speed (default: the trajectory's median speed, else 5).
    max_pieces : int
        Crazyflie: most polynomial pieces (the firmware holds 31).
    tolerance : float, m
        Crazyflie: largest allowed fit error.

    Returns
    -------
    ExportReport

    Notes
    -----
    CSV/JSON columns of a trajectory: ``t``; ``x, y, z`` (m); ``vx, vy, vz`` (m/s);
    ``ax, ay, az`` (m/s², from the dynamics); ``qw, qx, qy, qz`` (attitude; for the point mass,
    the thrust direction with zero yaw); ``wx, wy, wz`` (body rates, rad/s; NaN for the point
    mass); the inputs (``T0..T3`` in N, or ``fx, fy, fz`` in m/s²); with zones ``risk_rate``
    (dR/dt: the zones' density times the ground speed per distance, the density per time) and
    ``cumulative_risk`` (exact exposure of the dense ground track up to t, each zone's own
    profile); ``power`` (W) and ``cumulative_energy`` (J).  A path gives ``s, x, y, z``.

    The density is ``weight x metres`` inside linear and quadratic circle zones and the bare
    weight inside uniform circles and polygons, so with linear zones ``risk_rate`` is in m²/s
    and ``cumulative_risk`` in m² per distance (m and m·s per time); the JSON ``units`` state
    them (``density*m`` and the like when the profiles are mixed).

    Crazyflie: a smoothing result's pieces (``x, y, z, yaw``) are copied as they are; otherwise
    degree-7 pieces are fitted to the trajectory.  The yaw written is the heading the
    Crazyflie's controller takes (Mellinger's: ``x_c = (cos yaw, sin yaw, 0)``, body ``y``
    perpendicular to it), PX4's yaw is the Z-Y-X Euler yaw its setpoints take; the two differ
    while the vehicle is tilted.  ``max_deviation`` of the report is the fit's position error.

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> from riskopt.geometry import Path, Straight
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> rep = export(Path([Straight([0, 0], [100, 0])]), d / "line.plan",
    ...              origin=(45.0, -75.0, 70.0))
    >>> plan = json.loads((d / "line.plan").read_text())
    >>> plan["fileType"], [it["command"] for it in plan["mission"]["items"]]
    ('Plan', [22, 16, 21])
    """
    from .trajectory import Trajectory

    target = FsPath(file)
    inner, original = _unwrap(trajectory_or_path)
    obj = inner if isinstance(inner, Trajectory) else _as_path(inner)
    if format is None:
        name = target.name.lower()
        if name.endswith(".crazyflie.csv"):
            fmt = ExportFormat.CRAZYFLIE
        elif name.endswith(".px4.csv"):
            fmt = ExportFormat.PX4
        elif target.suffix.lower() in _SUFFIX:
            fmt = _SUFFIX[target.suffix.lower()]
        else:
            raise ValidationError("format", "must be given for this file name (suffixes: "
                                  + ", ".join(sorted(_SUFFIX)) + ")", target.name)
    else:
        fmt = ExportFormat.coerce(format, "format")
    if zones is None and problem is not None:
        zones = problem.zones
    if zones is not None:
        from .zones import as_zoneset

        zones = as_zoneset(zones)
    alt = float(altitude) if altitude is not None else float(getattr(problem, "altitude", 30.0))
    max_dev = positive(max_deviation, "max_deviation")
    is_traj = isinstance(obj, Trajectory)
    geo = fmt in (ExportFormat.PLAN, ExportFormat.WPL, ExportFormat.GEOJSON)
    org = _origin(origin, problem, geo, fmt)
    notes: list[str] = []
    deviation: float | None = 0.0
    if fmt in (ExportFormat.CRAZYFLIE, ExportFormat.PX4) and not is_traj:
        raise ExportError(f"the '{fmt.value}' format needs a time-parameterised trajectory, got "
                          "a path; smooth it first: riskopt.smooth(path, vehicle)")
    if fmt is ExportFormat.CSV or fmt is ExportFormat.JSON:
        if is_traj:
            times = obj.t if dt is None else np.unique(np.append(
                np.arange(obj.t[0], obj.t[-1], positive(dt, "dt")), obj.t[-1]))
            cols = _traj_table(obj, np.asarray(times, dtype=float), zones, per)
        else:
            pts = _path_points(obj, alt, min(max_dev, 0.05), zones)
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
            cols = {"s": s, "x": pts[:, 0], "y": pts[:, 1], "z": pts[:, 2]}
            deviation = min(max_dev, 0.05) if isinstance(obj, Path) else 0.0
        if fmt is ExportFormat.CSV:
            text = _write_table(cols)
        else:
            meta = _metadata(obj, problem, zones, per)
            meta["units"] = _units(list(cols), zones, per)
            if zones is not None and "risk_rate" in cols:
                meta["risk_density"] = ("weight x metres inside the zone for linear and "
                                        "quadratic circle zones, the weight for uniform "
                                        f"circles and polygons; integrated per {per}")
            text = json.dumps({**meta, "columns": {k: [None if not math.isfinite(float(v))
                                                        else float(v) for v in np.asarray(c)]
                                                    for k, c in cols.items()}}) + "\n"
        items = len(next(iter(cols.values())))
    elif fmt in (ExportFormat.PLAN, ExportFormat.WPL):
        pts, times, deviation, notes = _waypoints(obj, zones=zones, altitude=alt,
                                                  max_deviation=max_dev)
        mission, cruise = _mission(pts, times, obj if is_traj else None, org, takeoff=takeoff,
                                   land=land, speed_tolerance=speed_tolerance,
                                   cruise_speed=cruise_speed)
        text = _plan_text(mission, org, cruise) if fmt is ExportFormat.PLAN else _wpl_text(
            mission, org)
        items = len(mission)
    elif fmt is ExportFormat.GEOJSON:
        if is_traj:
            _, pts = _trajectory_points(obj, min(max_dev, 0.1))
            idx = _douglas_peucker(pts, min(max_dev, 0.1))
            pts = pts[idx]
        else:
            pts = _path_points(obj, alt, min(max_dev, 0.1), zones)
        deviation = min(max_dev, 0.1) * (2 if is_traj else 1)
        text = _geojson_text(pts, org, zones, _metadata(obj, problem, zones, per))
        items = 1 + (len(zones) if zones is not None else 0)
    elif fmt is ExportFormat.CRAZYFLIE:
        text, items, deviation, notes = _crazyflie(obj, original, max_pieces=int(max_pieces),
                                                   tolerance=positive(tolerance, "tolerance"))
    else:
        text, items = _px4(obj, positive(dt if dt is not None else 0.02, "dt"))
    path = atomic_write(target, text, overwrite=overwrite)
    return ExportReport(path, fmt, int(items), deviation, tuple(notes))


# ----------------------------------------------------------------------------- readers


def read_csv(file: str | FsPath) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`export` (csv, crazyflie or px4): column name -> array.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> cols = read_csv(export(Straight([0, 0], [3, 4]), d / "line.csv", altitude=10).path)
    >>> list(cols), float(cols["s"][-1]), float(cols["z"][0])
    (['s', 'x', 'y', 'z'], 5.0, 10.0)
    """
    with open(file, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ValidationError("file", "is empty", str(file))
    head, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body], dtype=float).reshape(len(body),
                                                                                  len(head))
    return {h: data[:, i] for i, h in enumerate(head)}


def read_json(file: str | FsPath) -> dict[str, Any]:
    """Read a JSON export: metadata plus ``columns`` as arrays (None -> NaN).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> from riskopt.zones import ZoneSet
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> zones = ZoneSet.from_circles([[5, 0]], [1.0])
    >>> data = read_json(export(Straight([0, 0], [10, 0]), d / "line.json", zones=zones).path)
    >>> data["generator"], data["metrics"]["risk"], data["units"]["x"]
    ('riskopt', 1.0, 'm')
    >>> float(data["columns"]["x"][-1])
    10.0
    """
    data = json.loads(FsPath(file).read_text(encoding="utf-8"))
    data["columns"] = {k: np.array([np.nan if v is None else v for v in c], dtype=float)
                       for k, c in data.get("columns", {}).items()}
    return data


def read_plan(file: str | FsPath) -> dict[str, Any]:
    """Read a QGroundControl ``.plan`` (JSON) and check its top-level layout.

    Raises :class:`~riskopt.errors.ValidationError` naming a missing top-level key.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> plan = read_plan(export(Straight([0, 0], [100, 0]), d / "m.plan",
    ...                         origin=(45.0, -75.0, 70.0)).path)
    >>> plan["mission"]["plannedHomePosition"], len(plan["mission"]["items"])
    ([45.0, -75.0, 70.0], 3)
    """
    data = json.loads(FsPath(file).read_text(encoding="utf-8"))
    for key in ("fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"):
        if key not in data:
            raise ValidationError(f"plan.{key}", "is missing", str(file))
    return data


def read_wpl(file: str | FsPath) -> list[dict[str, Any]]:
    """Read a ``QGC WPL 110`` file: one dict per item (index, current, frame, command, params,
    lat, lon, alt, autocontinue).

    The first item (index 0) is the home position; a line without 12 tab-separated fields
    raises :class:`~riskopt.errors.ValidationError`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> items = read_wpl(export(Straight([0, 0], [100, 0]), d / "m.waypoints",
    ...                         origin=(45.0, -75.0, 70.0)).path)
    >>> [(it["index"], it["command"]) for it in items]
    [(0, 16), (1, 22), (2, 16), (3, 21)]
    >>> items[0]["lat"], items[0]["alt"]
    (45.0, 70.0)
    """
    lines = FsPath(file).read_text(encoding="utf-8").splitlines()
    if not lines or lines[0].strip() != "QGC WPL 110":
        raise ValidationError("file", "must start with 'QGC WPL 110'", lines[:1])
    out = []
    for k, line in enumerate(lines[1:], start=2):
        parts = line.split("\t")
        if len(parts) != 12:
            raise ValidationError(f"line {k}", "must have 12 tab-separated fields", len(parts))
        out.append({"index": int(parts[0]), "current": int(parts[1]), "frame": int(parts[2]),
                    "command": int(parts[3]), "params": [float(v) for v in parts[4:8]],
                    "lat": float(parts[8]), "lon": float(parts[9]), "alt": float(parts[10]),
                    "autocontinue": int(parts[11])})
    return out


def read_crazyflie(file: str | FsPath) -> tuple[np.ndarray, np.ndarray]:
    """Read a Crazyflie polynomial CSV: durations (m,) and coefficients (m, 8, 4) ascending in
    local time for x, y, z, yaw.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.trajopt.smoothing import smooth
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=0.5, yaw=0.3)
    >>> dur, coef = read_crazyflie(export(res, d / "f.crazyflie.csv").path)
    >>> coef.shape[1:], bool(abs(dur.sum() - res.duration) < 1e-9)
    ((8, 4), True)
    >>> coef[:, 0, 3].tolist() == [0.3] * len(dur)           # yaw^0 of every piece
    True
    """
    cols = read_csv(file)
    names = list(cols)
    if len(names) != 33 or names[0] != "Duration":
        raise ValidationError("header", "must have 33 columns starting with 'Duration'", names[:3])
    dur = cols["Duration"]
    coef = np.stack([np.column_stack([cols[f"{ax}^{k}"] for k in range(8)])
                     for ax in ("x", "y", "z", "yaw")], axis=2)
    return dur, coef


def read_px4(file: str | FsPath) -> dict[str, np.ndarray]:
    """Read a PX4 setpoint CSV (NED): column name -> array (timestamp in microseconds).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from riskopt.trajectory import Trajectory
    >>> from riskopt.trajopt import PointMass
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> t = np.linspace(0, 2, 5)
    >>> x = np.zeros((5, 6)); x[:, 0] = 3 * t; x[:, 2] = 10; x[:, 3] = 3    # east at 3 m/s
    >>> traj = Trajectory(t, x, np.tile([0, 0, 9.81], (4, 1)), PointMass("crazyflie"))
    >>> sp = read_px4(export(traj, d / "s.px4.csv", dt=0.5).path)
    >>> sp["timestamp"][:3].tolist(), [float(sp[k][-1]) for k in ("y", "z", "vy")]  # NED
    ([0.0, 500000.0, 1000000.0], [6.0, -10.0, 3.0])
    """
    return read_csv(file)
