"""Initial guesses of the NLP from trajectories, and trajectories from its solutions.

:func:`_resample` puts a trajectory of any model on the NLP's grid (states at the nodes, inputs
held over the intervals), converting between the models (quadrotor to point mass by the
thrust direction, point mass to quadrotor by differential flatness, :func:`_lift`);
:func:`densify` refines the intervals of a solution whose cubic Hermite position curve leaves
the terrain box or starts/ends at rest (without changing the flight).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.interpolate import make_lsq_spline

from ...dynamics import Model, ModelKind, Trajectory, flat_state
from ...errors import ValidationError

__all__ = ["densify"]


def _resample(traj: Any, model: Model, N: int, T: float | None = None):
    """States (N+1, nx) and held inputs (N, nu) of ``model`` at N intervals of a trajectory.

    Converts between the models: quadrotor -> point mass uses ``f = R(q) e3 sum(T) / m``;
    point mass -> quadrotor lifts the position curve by differential flatness.
    """
    src = traj.model
    T = traj.duration if T is None else T
    tq = traj.t[0] + np.linspace(0.0, traj.duration, N + 1)
    mid = 0.5 * (tq[:-1] + tq[1:])
    if src.kind is model.kind:
        X = traj.sample(tq)
        U = _mean_input(traj, tq)
        if model.kind is ModelKind.QUADROTOR:
            X[:, 6:10] /= np.linalg.norm(X[:, 6:10], axis=1, keepdims=True)
        return X, U
    if model.kind is ModelKind.POINT_MASS:
        X = traj.sample(tq)[:, 0:6]
        xs = traj.sample(mid)
        us = traj.input_at(mid)
        q = xs[:, 6:10] / np.linalg.norm(xs[:, 6:10], axis=1, keepdims=True)
        w, x, y, z = q.T
        e3 = np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), w * w - x * x - y * y + z * z])
        U = e3 * (us.sum(axis=1) / src.vehicle.mass)[:, None]
        return X, U
    return _lift(traj, model, tq)


def _mean_input(traj: Any, tq: np.ndarray) -> np.ndarray:
    """Mean input over each interval of the grid ``tq`` (3-point Gauss-Legendre)."""
    xg, wg = np.polynomial.legendre.leggauss(3)
    h = np.diff(tq)
    out = 0.0
    for xk, wk in zip(xg, wg):
        out = out + 0.5 * wk * traj.input_at(tq[:-1] + 0.5 * (xk + 1) * h)
    return np.asarray(out)


def _lift(traj: Any, model: Model, tq: np.ndarray):
    """Quadrotor guess from a point-mass trajectory: septic LSQ spline + flatness."""
    T0, T1 = float(traj.t[0]), float(traj.t[-1])
    n = len(traj.t) - 1
    fine = np.linspace(T0, T1, 8 * n + 1)
    P = traj.sample(fine)[:, 0:3]
    k = 7
    n_int = max(2, n // 2)
    inner = np.linspace(T0, T1, n_int + 1)[1:-1]
    knots = np.r_[[T0] * (k + 1), inner, [T1] * (k + 1)]
    spl = make_lsq_spline(fine, P, knots, k=k)
    d = np.stack([spl(tq, j) for j in range(5)])
    try:
        fs = flat_state(model, d)
    except ValidationError:
        d[2:] = 0.0
        fs = flat_state(model, d)
    X = fs.x
    xg, wg = np.polynomial.legendre.leggauss(3)
    h = np.diff(tq)
    U = 0.0
    for xk, wk in zip(xg, wg):
        tm = tq[:-1] + 0.5 * (xk + 1) * h
        dm = np.stack([spl(tm, j) for j in range(5)])
        try:
            U = U + 0.5 * wk * flat_state(model, dm).u
        except ValidationError:
            U = U + 0.5 * wk * np.tile(model.hover_input(), (len(tm), 1))
    return X, np.asarray(U)


def densify(traj: Trajectory, lo: np.ndarray, hi: np.ndarray, pieces: int = 8) -> Trajectory:
    """Split the first and last intervals, and any whose position curve leaves the box.

    The trajectory's position between nodes is the cubic Hermite curve of the node
    positions and velocities.  From hover the true motion grows like ``t^3`` or ``t^4``,
    which a single cubic follows with a small overshoot backwards (at most ``1/27`` of the
    first interval's displacement); with a start on a side of the terrain that overshoot
    leaves it.  Splitting an interval into ``pieces`` sub-intervals, with the states of an
    accurate integration of the same held input at the new nodes, shrinks the overshoot by
    ``pieces^4`` without changing the flight (inputs, node states, duration).

    Parameters
    ----------
    traj : Trajectory
    lo, hi : ndarray, shape (3,)
        The box (terrain and altitude band), m.
    pieces : int
        Sub-intervals of a split interval.

    Returns
    -------
    Trajectory
    """
    t, X, U = traj.t, traj.x, traj.u
    n = len(t) - 1
    frac = np.array([0.2, 0.4, 0.6, 0.8])
    tq = (t[:-1, None] + frac[None, :] * np.diff(t)[:, None]).ravel()
    P = traj.sample(tq)[:, 0:3].reshape(n, len(frac), 3)
    bad = np.any((P < lo - 1e-9) | (P > hi + 1e-9), axis=(1, 2))
    bad[0] = bad[-1] = True
    if not np.any(bad):
        return traj
    model = traj.model
    rhs = model.numeric_rhs()
    quad = model.kind is ModelKind.QUADROTOR
    nt, nxs, nus = [t[:1]], [X[:1]], []
    for k in range(n):
        if not bad[k]:
            nt.append(t[k + 1:k + 2])
            nxs.append(X[k + 1:k + 2])
            nus.append(U[k:k + 1])
            continue
        h = (t[k + 1] - t[k]) / pieces
        xi = X[k].copy()
        sub = []
        for _ in range(pieces - 1):
            for _ in range(16):
                k1 = rhs(xi, U[k])
                k2 = rhs(xi + h / 32 * k1, U[k])
                k3 = rhs(xi + h / 32 * k2, U[k])
                k4 = rhs(xi + h / 16 * k3, U[k])
                xi = xi + h / 96 * (k1 + 2 * k2 + 2 * k3 + k4)
            if quad:
                xi[6:10] /= np.linalg.norm(xi[6:10])
            sub.append(xi.copy())
        nt.append(t[k] + h * np.arange(1, pieces))
        nt.append(t[k + 1:k + 2])
        nxs.append(np.array(sub))
        nxs.append(X[k + 1:k + 2])
        nus.append(np.repeat(U[k:k + 1], pieces, axis=0))
    return Trajectory(np.concatenate(nt), np.concatenate(nxs), np.concatenate(nus), model)
