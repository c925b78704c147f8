"""PX4 trajectory setpoints (``.px4.csv``): ``TrajectorySetpoint`` fields in NED (``x`` north,
``y`` east, ``z`` down) every ``dt`` (default 0.02 s), timestamps in microseconds; and their
reader.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._validation import positive
from ._common import _yaw_of, read_csv
from ._registry import ExportRequest, Writer, Written, register_writer

__all__ = ["Px4Writer", "read_px4"]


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


def read_px4(file: str | FsPath) -> dict[str, np.ndarray]:
    """Read a PX4 setpoint CSV (NED): column name -> array (timestamp in microseconds).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from riskopt.dynamics import PointMass, Trajectory
    >>> from riskopt.io import export
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> t = np.linspace(0, 2, 5)
    >>> x = np.zeros((5, 6)); x[:, 0] = 3 * t; x[:, 2] = 10; x[:, 3] = 3    # east at 3 m/s
    >>> pm = PointMass({"preset": "crazyflie", "drag_coefficient": 0.0})
    >>> traj = Trajectory(t, x, np.tile([0, 0, 9.81], (4, 1)), pm)
    >>> sp = read_px4(export(traj, d / "s.px4.csv", dt=0.5, lift=True).path)  # point mass
    >>> sp["timestamp"][:3].tolist(), [float(sp[k][-1]) for k in ("y", "z", "vy")]  # NED
    ([0.0, 500000.0, 1000000.0], [6.0, -10.0, 3.0])
    """
    return read_csv(file)


class Px4Writer(Writer):
    """``px4``: setpoints sampled every ``dt``; yaw the Z-Y-X Euler yaw (a point-mass
    trajectory reaches it only lifted to the quadrotor, ``export(..., lift=True)``)."""

    name = "px4"
    suffixes = (".px4.csv",)
    needs_trajectory = True
    flyable = True

    def write(self, obj: Any, request: ExportRequest) -> Written:
        text, items = _px4(obj, positive(request.dt if request.dt is not None else 0.02, "dt"))
        return Written(text, items, 0.0)


register_writer(Px4Writer())
