r"""Point-mass motions the replanner builds without the NLP: the previous plan shifted in time,
braking to a hover, a plan cut to a window, and the warm start.

All of them are :class:`~riskopt.dynamics.Trajectory` objects of the
:class:`~riskopt.dynamics.PointMass` with linear inputs (the replanner's form), integrated by
the same RK4 step as the NLP (:mod:`.horizon`), split where a cut falls inside an interval.

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import PointMass
>>> m = PointMass("rpg-quad")
>>> tr = braking(m, 0.0, m.hover_state([0, 0, 10]) + [0, 0, 0, 4, 0, 0], nodes=10,
...              interval=0.2, decel=5.0, altitude=10.0)
>>> bool(np.linalg.norm(tr.x[-1, 3:6]) < 1e-2), bool(tr.x[-1, 0] < 2.5)    # stopped
(True, True)
>>> cut = window(tr, 0.0, 0.1)
>>> cut.t.tolist(), bool(np.allclose(cut.x[0], tr.x[0]))
([0.0, 0.1], True)
"""

from __future__ import annotations

import numpy as np

from ..dynamics import PointMass, Trajectory

__all__ = ["rk4", "state_at", "shifted", "braking", "window", "resample"]


def rk4(model: PointMass, x: np.ndarray, ua: np.ndarray, ub: np.ndarray, h: float) -> np.ndarray:
    """One RK4 step of the point mass over ``h`` s with the input linear from ``ua`` to
    ``ub`` (m/s²)."""
    veh = model.vehicle
    g = np.array([0.0, 0.0, veh.gravity])
    cd = veh.drag_coefficient

    def f(xx, u):
        return np.concatenate([xx[3:6], u - g - cd * xx[3:6]])

    um = 0.5 * (ua + ub)
    k1 = f(x, ua)
    k2 = f(x + 0.5 * h * k1, um)
    k3 = f(x + 0.5 * h * k2, um)
    k4 = f(x + h * k3, ub)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def state_at(traj: Trajectory, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``(x, u)`` of a linear-input point-mass plan at time ``t`` (inside it): the interval's
    stored state integrated to ``t``."""
    i = int(np.clip(np.searchsorted(traj.t, t, side="right") - 1, 0, traj.n - 2))
    u = traj.input_at(t)
    tau = t - traj.t[i]
    if tau <= 1e-12:
        return traj.x[i].copy(), traj.u[i].copy()
    return rk4(traj.model, traj.x[i], traj.u[i], u, tau), u


def window(traj: Trajectory, t0: float, t1: float) -> Trajectory:
    """The plan on ``[t0, t1]`` (inside its span): its nodes there plus the two cut points."""
    inner = traj.t[(traj.t > t0 + 1e-9) & (traj.t < t1 - 1e-9)]
    times = np.concatenate([[t0], inner, [t1]])
    xs, us = [], []
    for tk in times:
        x, u = state_at(traj, float(tk))
        xs.append(x)
        us.append(u)
    return Trajectory(times, np.array(xs), np.array(us), traj.model, interpolation="linear")


def shifted(traj: Trajectory, t: float) -> Trajectory | None:
    """The plan from ``t`` on (None when fewer than a tenth of a second of it is left)."""
    if traj.t[-1] - t < 0.1 or t < traj.t[0]:
        return None
    return window(traj, t, float(traj.t[-1]))


def braking(model: PointMass, t: float, x0: np.ndarray, *, nodes: int, interval: float,
            decel: float, altitude: float, u0: np.ndarray | None = None) -> Trajectory:
    """Brake from ``x0`` (6,) to a hover and hold it: the horizontal acceleration is
    ``-v / tau`` (``tau = max(2 interval, 0.4 s)``, an exponential stop) capped at ``decel``
    m/s², the altitude held by a critically damped correction (1.5 rad/s); ``nodes`` intervals
    of ``interval`` s, the input linear from ``u0`` (default the hover thrust)."""
    veh = model.vehicle
    g, cd = veh.gravity, veh.drag_coefficient
    w = 1.5                                                 # rad/s, altitude hold
    tau = max(2.0 * interval, 0.4)
    xs = [np.asarray(x0, dtype=float)]
    us = [model.hover_input() if u0 is None else np.asarray(u0, dtype=float)]
    for _ in range(nodes):
        x = xs[-1]
        vh = x[3:5]
        ah = -vh / tau
        norm = float(np.hypot(*ah))
        if norm > decel:
            ah = ah * (decel / norm)
        az = w * w * (altitude - x[2]) - 2 * w * x[5]
        u = np.array([ah[0] + cd * vh[0], ah[1] + cd * vh[1], g + az + cd * x[5]])
        xs.append(rk4(model, x, us[-1], u, interval))
        us.append(u)
    times = t + interval * np.arange(nodes + 1)
    return Trajectory(times, np.array(xs), np.array(us), model, interpolation="linear")


def resample(traj: Trajectory, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States and inputs of a plan at ``times`` (the warm start of the next replan), vectorized:
    inside the plan its nodes' cubic Hermite positions (and linear velocities) and its
    inputs; after its end, its last state coasting at its last velocity, its last input."""
    end = float(traj.t[-1])
    tq = np.clip(times, traj.t[0], end)
    xs = traj.sample(tq)
    us = traj.input_at(tq)
    late = times > end
    if np.any(late):
        xs[late, 0:3] = traj.x[-1, 0:3] + np.outer(times[late] - end, traj.x[-1, 3:6])
    return xs, us
