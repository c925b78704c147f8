"""PX4 trajectory setpoints (``.px4.csv``): ``TrajectorySetpoint`` fields in NED (``x`` north,
``y`` east, ``z`` down) every ``dt`` (default 0.02 s), timestamps in microseconds; and their
reader.

One interpolant: the position is the trajectory's (the cubic Hermite through the node positions
and velocities) and ``vx..vz``, ``ax..az`` are its first and second derivatives; the yaw is
linear between the node yaws and ``yawspeed`` its slope.  The jerk fields are NaN (not given).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._validation import positive
from ..dynamics.polypieces import hermite_pieces
from ._common import _yaw_of, read_csv
from ._registry import ExportRequest, Writer, Written, register_writer

__all__ = ["Px4Writer", "read_px4"]


def _hermite_derivatives(traj: Any, ts: np.ndarray) -> tuple[np.ndarray, ...]:
    """Position, velocity, acceleration and jerk (m, 3) each at ``ts``: the cubic Hermite
    through the node positions and velocities (:meth:`~riskopt.dynamics.Trajectory.sample`'s
    position) and its derivatives, so each is the derivative of the one before.  At a node the
    piece that starts there is used (the acceleration jumps at the nodes, the jerk is constant
    on each interval)."""
    coef, h = hermite_pieces(traj.t, traj.x[:, 0:3], traj.x[:, 3:6])
    i = np.clip(np.searchsorted(traj.t, ts, side="right") - 1, 0, len(h) - 1)
    c, hh = coef[i], h[i][:, None]
    u = ((ts - traj.t[i]) / h[i])[:, None]
    pos = c[:, 0] + u * (c[:, 1] + u * (c[:, 2] + u * c[:, 3]))
    vel = (c[:, 1] + u * (2 * c[:, 2] + 3 * u * c[:, 3])) / hh
    acc = (2 * c[:, 2] + 6 * u * c[:, 3]) / hh ** 2
    jerk = 6 * c[:, 3] / hh ** 3
    return pos, vel, acc, jerk


def _px4(traj: Any, dt: float) -> tuple[str, int, list[str]]:
    n = max(2, int(math.floor(traj.duration / dt + 1e-9)) + 1)
    ts = traj.t[0] + dt * np.arange(n)
    ts = ts[ts <= traj.t[-1] + 1e-12]
    if ts[-1] < traj.t[-1] - 1e-9:
        ts = np.append(ts, traj.t[-1])
    pos, vel, acc, _jerk = _hermite_derivatives(traj, ts)
    model_acc = traj.model.xdot(traj.sample(ts), traj.input_at(ts))[:, 3:6]
    gap = float(np.max(np.linalg.norm(acc - model_acc, axis=1)))
    notes = ["velocity and acceleration are the derivatives of the position (the cubic Hermite "
             "through the nodes); the model's acceleration (thrust, drag, gravity) differs by "
             f"up to {gap:.3g} m/s^2"]
    yaw_enu = _yaw_of(traj)
    cols = {
        "timestamp": np.round((ts - ts[0]) * 1e6).astype(np.int64),
        "x": pos[:, 1], "y": pos[:, 0], "z": -pos[:, 2],
        "vx": vel[:, 1], "vy": vel[:, 0], "vz": -vel[:, 2],
        "ax": acc[:, 1], "ay": acc[:, 0], "az": -acc[:, 2],
        "jerk_x": np.full(len(ts), np.nan), "jerk_y": np.full(len(ts), np.nan),
        "jerk_z": np.full(len(ts), np.nan),
    }
    if yaw_enu is not None:
        # linear between the node yaws; its rate is the slope of the interval
        yaw = np.interp(ts, traj.t, yaw_enu)
        i = np.clip(np.searchsorted(traj.t, ts, side="right") - 1, 0, len(traj.t) - 2)
        rate = np.diff(yaw_enu) / np.diff(traj.t)
        ned = np.pi / 2 - yaw
        cols["yaw"] = (ned + np.pi) % (2 * np.pi) - np.pi
        cols["yawspeed"] = -rate[i]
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
    return buf.getvalue(), len(ts), notes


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
        text, items, notes = _px4(obj, positive(request.dt if request.dt is not None else 0.02,
                                                "dt"))
        return Written(text, items, 0.0, tuple(notes))


register_writer(Px4Writer())
