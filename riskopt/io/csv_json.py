"""CSV and JSON tables of a trajectory (every state, input, risk and energy column) or a path
(``s, x, y, z``), and their readers.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._validation import positive
from ..dynamics import Trajectory
from ..geometry import Path
from ._common import (
    _cumulative_energy,
    _cumulative_risk,
    _metadata,
    _path_points,
    _risk_units,
    read_csv,
)
from ._registry import ExportRequest, Writer, Written, register_writer

__all__ = ["CsvWriter", "JsonWriter", "read_csv", "read_json"]


def _traj_table(traj: Any, times: np.ndarray, zones: Any, per: str) -> dict[str, np.ndarray]:
    """Columns of the trajectory at ``times`` (see :func:`~riskopt.io.export` for the list)."""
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


def _units(names: list[str], zones: Any = None, per: str = "distance") -> dict[str, str]:
    u = {"t": "s", "s": "m", "x": "m", "y": "m", "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
         "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "qw": "1", "qx": "1", "qy": "1", "qz": "1",
         "wx": "rad/s", "wy": "rad/s", "wz": "rad/s", "T0": "N", "T1": "N", "T2": "N", "T3": "N",
         "fx": "m/s^2", "fy": "m/s^2", "fz": "m/s^2", "power": "W", "cumulative_energy": "J"}
    u["risk_rate"], u["cumulative_risk"] = _risk_units(zones, per)
    return {n: u.get(n, "") for n in names}


def _columns(obj: Any, request: ExportRequest) -> tuple[dict[str, np.ndarray], float]:
    """The table's columns and the deviation stated for it."""
    if isinstance(obj, Trajectory):
        dt = request.dt
        times = obj.t if dt is None else np.unique(np.append(
            np.arange(obj.t[0], obj.t[-1], positive(dt, "dt")), obj.t[-1]))
        return _traj_table(obj, np.asarray(times, dtype=float), request.zones, request.per), 0.0
    fine = min(request.max_deviation, 0.05)
    pts = _path_points(obj, request.altitude, fine, request.zones)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    cols = {"s": s, "x": pts[:, 0], "y": pts[:, 1], "z": pts[:, 2]}
    return cols, (fine if isinstance(obj, Path) else 0.0)


def _write_table(cols: dict[str, np.ndarray]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = list(cols)
    w.writerow(names)
    data = np.column_stack([np.asarray(cols[n], dtype=float) for n in names])
    for r in data:
        w.writerow([repr(float(v)) if math.isfinite(v) else "nan" for v in r])
    return buf.getvalue()


def _comment(traj: Trajectory) -> str:
    """The first line of a trajectory's CSV: ``# riskopt VERSION; model KIND; vehicle NAME``
    (the model says whether the rows are a quadrotor's or a point mass's)."""
    meta = _metadata(traj, None, None, "distance")
    return (f"# {meta['generator']} {meta['riskopt_version']}; model {meta['model']}; "
            f"vehicle {meta['vehicle']}; frame {meta['frame']}\n")


class CsvWriter(Writer):
    """``csv``: one row per sample, a header of column names (see :func:`~riskopt.io.export`);
    a trajectory's file starts with a ``#`` comment naming riskopt's version, the model
    (``quadrotor`` or ``point-mass``) and the vehicle (:func:`~riskopt.io.read_csv` skips it;
    pandas: ``comment="#"``)."""

    name = "csv"
    suffixes = (".csv",)

    def write(self, obj: Any, request: ExportRequest) -> Written:
        cols, deviation = _columns(obj, request)
        head = _comment(obj) if isinstance(obj, Trajectory) else ""
        return Written(head + _write_table(cols), len(next(iter(cols.values()))), deviation)


class JsonWriter(Writer):
    """``json``: the metadata (generator, problem, vehicle, metrics, units) and the columns."""

    name = "json"
    suffixes = (".json",)

    def write(self, obj: Any, request: ExportRequest) -> Written:
        cols, deviation = _columns(obj, request)
        zones, per = request.zones, request.per
        meta = _metadata(obj, request.problem, zones, per)
        meta["units"] = _units(list(cols), zones, per)
        if zones is not None and "risk_rate" in cols:
            meta["risk_density"] = ("weight x metres inside the zone for linear and "
                                    "quadratic circle zones, the weight for uniform "
                                    f"circles and polygons; integrated per {per}")
        text = json.dumps({**meta, "columns": {k: [None if not math.isfinite(float(v))
                                                    else float(v) for v in np.asarray(c)]
                                                for k, c in cols.items()}}) + "\n"
        return Written(text, len(next(iter(cols.values()))), deviation)


def read_json(file: str | FsPath) -> dict[str, Any]:
    """Read a JSON export: metadata plus ``columns`` as arrays (None -> NaN).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> from riskopt.io import export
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


register_writer(CsvWriter())
register_writer(JsonWriter())
