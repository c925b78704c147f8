r"""Differential flatness: from a smooth position trajectory (and yaw) to states and inputs.

**Point mass.**  ``x = [p, v]`` and ``u = f = a + g ẑ + c_d v``: position to acceleration.

**Quadrotor** (Mellinger & Kumar 2011, with the isotropic linear drag of
:mod:`riskopt.dynamics.models`).  With the thrust acceleration ``t = a + g ẑ + c_d v``
(``t' = j + c_d a``, ``t'' = s + c_d j``):

- collective thrust ``F = m |t|``, body axis ``z_b = t / |t|``;
- heading: ``x_c = (cos psi, sin psi, 0)``, ``y_b = z_b × x_c / |z_b × x_c|``,
  ``x_b = y_b × z_b``, ``R = [x_b y_b z_b]`` (body to world), ``q`` from ``R``;
- body rates from ``R' = R [omega]×``: ``omega_x = z_b · y_b'``, ``omega_y = x_b · z_b'``,
  ``omega_z = y_b · x_b'``, and ``omega'`` by differentiating those once more;
- torque ``tau = J omega' + omega × J omega``; rotor thrusts from the allocation inverse,
  ``T = A⁻¹ [F, tau]``.

The derivatives of the unit vectors are propagated exactly (second-order Taylor jets through
the normalisations and cross products), so the map needs the position to snap and the yaw to
its second derivative.  It is singular in free fall (``|t| = 0``) and when the thrust axis
points along the heading ``x_c``; both raise a :class:`~riskopt.errors.ValidationError`
naming the time.

**From a flat output to a** :class:`~riskopt.trajectory.Trajectory`
(:func:`flat_trajectory`).  The states at the nodes are exact.  How well the trajectory's
inputs reproduce the smooth flat inputs depends on the interpolation rule, with node spacing
``h``:

- ``"cubic"`` (default): the not-a-knot spline through the exact node inputs, error
  ``O(h⁴ max|u''''|)``.  A smooth polynomial flown for 5 s with ``h = 0.02`` s re-simulates to
  within 1e-6 m, quadrotor included (``tests/test_flatness.py``).
- ``"zoh"``: each interval holds the *mean* of the flat input over it (3-point Gauss-Legendre
  when the position is a callable).  Mean-holding keeps the velocity exact to ``O(h³)`` per
  interval but leaves a position error per interval of ``h³ u'/12``, which accumulates to about
  ``h² max_t |u(t) - u(0)| / 12`` for the point mass (measured at 0.8-0.9 of it, with drag),
  ``O(h²)`` in any case.  For the quadrotor the attitude error is amplified by gravity
  (``~ g t²``): hold intervals must be much finer (or use ``"cubic"``).

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import Quadrotor
>>> m = Quadrotor("rpg-quad")
>>> d = np.zeros((5, 1, 3)); d[2, 0] = [1.0, 0.0, 0.0]    # 1 m/s² forward, at rest
>>> s = flat_state(m, d)
>>> round(float(np.degrees(np.arccos(s.rotation[0, 2, 2]))), 4)   # pitch forward: atan(a / g)
5.8204
>>> bool(abs(s.u.sum() - m.vehicle.mass * np.hypot(1.0, 9.81)) < 1e-12)    # m |a + g|
True
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import RiskoptTypeError, ValidationError
from ._trajectory import Interpolation, Trajectory
from .model import Model, ModelKind

__all__ = ["FlatState", "flat_state", "flat_trajectory", "rotation_to_quaternion"]

Jet = tuple  # (value, first derivative, second derivative); vectors (n, 3), scalars (n,)


@dataclass(frozen=True, eq=False)
class FlatState:
    """States and inputs from the flat outputs, at ``n`` times.

    Attributes
    ----------
    x : ndarray, shape (n, nx)
        States (order ``model.state_names``).
    u : ndarray, shape (n, nu)
        Inputs: rotor thrusts (N) or the mass-normalised thrust vector (m/s²).
    thrust : ndarray, shape (n,)
        Collective thrust ``m |a + g ẑ + c_d v|``, N.
    rotation : ndarray, shape (n, 3, 3) or None
        Body-to-world rotation ``[x_b y_b z_b]`` (quadrotor only).
    body_rates : ndarray, shape (n, 3) or None
        ``omega``, rad/s (quadrotor only).
    angular_acceleration : ndarray, shape (n, 3) or None
        ``omega'``, rad/s² (quadrotor only).
    torque : ndarray, shape (n, 3) or None
        Body torque, N m (quadrotor only).

    Examples
    --------
    >>> from riskopt.dynamics import PointMass
    >>> d = np.zeros((3, 2, 3))
    >>> flat_state(PointMass("rpg-quad"), d).u.tolist()
    [[0.0, 0.0, 9.81], [0.0, 0.0, 9.81]]
    """

    x: np.ndarray
    u: np.ndarray
    thrust: np.ndarray
    rotation: np.ndarray | None = None
    body_rates: np.ndarray | None = None
    angular_acceleration: np.ndarray | None = None
    torque: np.ndarray | None = None


# ----------------------------------------------------------------------------- Taylor jets

def _dot(a: Jet, b: Jet) -> Jet:
    s = lambda p, q: np.sum(p * q, axis=-1)  # noqa: E731
    return (s(a[0], b[0]), s(a[1], b[0]) + s(a[0], b[1]),
            s(a[2], b[0]) + 2 * s(a[1], b[1]) + s(a[0], b[2]))


def _cross(a: Jet, b: Jet) -> Jet:
    c = np.cross
    return (c(a[0], b[0]), c(a[1], b[0]) + c(a[0], b[1]),
            c(a[2], b[0]) + 2 * c(a[1], b[1]) + c(a[0], b[2]))


def _scale(s: Jet, a: Jet) -> Jet:
    s0, s1, s2 = (x[:, None] for x in s)
    return (s0 * a[0], s1 * a[0] + s0 * a[1], s2 * a[0] + 2 * s1 * a[1] + s0 * a[2])


def _normalize(a: Jet) -> tuple[Jet, np.ndarray]:
    n2 = _dot(a, a)
    r0 = 1.0 / np.sqrt(n2[0])
    r1 = -0.5 * r0 ** 3 * n2[1]
    r2 = -0.5 * r0 ** 3 * n2[2] + 0.75 * r0 ** 5 * n2[1] ** 2
    return _scale((r0, r1, r2), a), np.sqrt(n2[0])


def rotation_to_quaternion(rot: Any) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)`` (n, 4) of rotation matrices (n, 3, 3), sign-continuous.

    Shepperd's method (numerically stable for every rotation); consecutive quaternions are
    given the same hemisphere (``q_k · q_{k-1} >= 0``), the first one ``w >= 0``.

    Examples
    --------
    >>> c, s = np.cos(0.3), np.sin(0.3)
    >>> rotation_to_quaternion([[[c, -s, 0], [s, c, 0], [0, 0, 1]]]).round(6).tolist()
    [[0.988771, 0.0, 0.0, 0.149438]]
    """
    r = np.asarray(rot, dtype=float).reshape(-1, 3, 3)
    n = len(r)
    q = np.empty((n, 4))
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    diag = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    case = np.argmax(diag, axis=1)
    for k in range(4):
        idx = case == k
        if not np.any(idx):
            continue
        m = r[idx]
        if k == 0:
            w = 0.5 * np.sqrt(1.0 + tr[idx])
            q[idx] = np.stack([w, (m[:, 2, 1] - m[:, 1, 2]) / (4 * w),
                               (m[:, 0, 2] - m[:, 2, 0]) / (4 * w),
                               (m[:, 1, 0] - m[:, 0, 1]) / (4 * w)], axis=1)
        else:
            i = k - 1
            j, l = (i + 1) % 3, (i + 2) % 3
            big = 0.5 * np.sqrt(np.maximum(1.0 + m[:, i, i] - m[:, j, j] - m[:, l, l], 0.0))
            out = np.empty((idx.sum(), 4))
            out[:, 0] = (m[:, l, j] - m[:, j, l]) / (4 * big)
            out[:, 1 + i] = big
            out[:, 1 + j] = (m[:, j, i] + m[:, i, j]) / (4 * big)
            out[:, 1 + l] = (m[:, l, i] + m[:, i, l]) / (4 * big)
            q[idx] = out
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    if n:
        if q[0, 0] < 0:
            q[0] = -q[0]
        for k in range(1, n):
            if np.dot(q[k], q[k - 1]) < 0:
                q[k] = -q[k]
    return q


# ----------------------------------------------------------------------------- flat maps

def _as_derivs(derivatives: Any, need: int) -> np.ndarray:
    try:
        d = np.asarray(derivatives, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError("derivatives must be an array of shape (k, n, 3)") from exc
    if d.ndim == 2 and d.shape[1] == 3:
        d = d[:, None, :]
    if d.ndim != 3 or d.shape[2] != 3 or d.shape[0] < need:
        raise ValidationError("derivatives", f"must have shape (k >= {need}, n, 3): position "
                              "and its derivatives" + (" to snap" if need == 5 else
                                                       " to acceleration"),
                              f"shape {d.shape}")
    if not np.all(np.isfinite(d[:need])):
        raise ValidationError("derivatives", "must be finite", "NaN or inf")
    return d[:need]


def _as_yaw(yaw: Any, n: int) -> np.ndarray:
    out = np.zeros((3, n))
    if yaw is None:
        return out
    y = np.asarray(yaw, dtype=float)
    if y.ndim == 0:
        out[0] = float(y)
        return out
    if y.ndim == 1 and y.shape[0] == n and n > 3:
        raise ValidationError("yaw", "must be (m, n) with m <= 3 rows (yaw, its rate and its "
                              "acceleration): a 1-D array is ambiguous", f"shape {y.shape}")
    if y.ndim == 1:
        y = y[:, None] if n == 1 else y[None, :]
    if y.ndim != 2 or y.shape[0] > 3 or y.shape[1] != n:
        raise ValidationError("yaw", f"must be a number or an array of shape (m <= 3, {n}): "
                              "yaw (rad) and optionally its first two derivatives",
                              f"shape {y.shape}")
    out[: y.shape[0]] = y
    if not np.all(np.isfinite(out)):
        raise ValidationError("yaw", "must be finite", "NaN or inf")
    return out


def flat_state(model: Model, derivatives: Any, *, yaw: Any = None,
               times: Any = None) -> FlatState:
    """States and inputs of a model from the flat outputs (position derivatives and yaw).

    Parameters
    ----------
    model : Quadrotor or PointMass
    derivatives : array_like, shape (k, n, 3)
        ``[p, v, a, j, s]`` at ``n`` times (m, m/s, m/s², m/s³, m/s⁴); ``k >= 5`` for the
        quadrotor, ``k >= 3`` for the point mass (extra rows are ignored).
    yaw : float or array_like of shape (m <= 3, n), keyword-only
        Heading ``psi`` (rad) and optionally ``psi'``, ``psi''`` (missing rows are 0); default
        0.  Ignored by the point mass.
    times : array_like, shape (n,), keyword-only
        Only used to name the time in error messages.

    Returns
    -------
    FlatState

    Examples
    --------
    Hover is the trivial flat output:

    >>> from riskopt.dynamics import Quadrotor
    >>> m = Quadrotor("crazyflie")
    >>> s = flat_state(m, np.zeros((5, 1, 3)))
    >>> bool(np.allclose(s.u, m.hover_input()) and np.allclose(s.x, m.hover_state()))
    True
    """
    if not isinstance(model, Model):
        raise RiskoptTypeError(f"model must be a Quadrotor or PointMass, got "
                               f"{type(model).__name__}")
    veh = model.vehicle
    quad = model.kind is ModelKind.QUADROTOR
    d = _as_derivs(derivatives, 5 if quad else 3)
    n = d.shape[1]
    tt = np.arange(n, dtype=float) if times is None else np.asarray(times, dtype=float)
    g = np.array([0.0, 0.0, veh.gravity])
    cd = veh.drag_coefficient
    tvec = d[2] + g + cd * d[1]
    thrust = veh.mass * np.linalg.norm(tvec, axis=1)
    if not quad:
        x = np.concatenate([d[0], d[1]], axis=1)
        return FlatState(x, tvec, thrust)
    small = np.linalg.norm(tvec, axis=1) < 1e-9 * max(1.0, veh.gravity)
    if np.any(small):
        k = int(np.argmax(small))
        raise ValidationError("derivatives", f"give zero thrust (free fall) at t = "
                              f"{tt[k]:.6g} s, where the attitude is undefined",
                              d[2, k].tolist())
    psi = _as_yaw(yaw, n)
    t_jet = (tvec, d[3] + cd * d[2], d[4] + cd * d[3])
    zb, _ = _normalize(t_jet)
    c, s = np.cos(psi[0]), np.sin(psi[0])
    zero = np.zeros(n)
    xc = (np.stack([c, s, zero], axis=1),
          np.stack([-s * psi[1], c * psi[1], zero], axis=1),
          np.stack([-s * psi[2] - c * psi[1] ** 2, c * psi[2] - s * psi[1] ** 2, zero], axis=1))
    yb_raw = _cross(zb, xc)
    if np.any(np.linalg.norm(yb_raw[0], axis=1) < 1e-9):
        k = int(np.argmax(np.linalg.norm(yb_raw[0], axis=1) < 1e-9))
        raise ValidationError("yaw", f"is singular at t = {tt[k]:.6g} s: the thrust axis "
                              "points along the heading (90° pitch)", float(psi[0, k]))
    yb, _ = _normalize(yb_raw)
    xb = _cross(yb, zb)
    dot0 = lambda a, b: np.sum(a * b, axis=1)  # noqa: E731
    omega = np.stack([dot0(zb[0], yb[1]), dot0(xb[0], zb[1]), dot0(yb[0], xb[1])], axis=1)
    omega_dot = np.stack([dot0(zb[1], yb[1]) + dot0(zb[0], yb[2]),
                          dot0(xb[1], zb[1]) + dot0(xb[0], zb[2]),
                          dot0(yb[1], xb[1]) + dot0(yb[0], xb[2])], axis=1)
    rot = np.stack([xb[0], yb[0], zb[0]], axis=2)
    inertia = np.asarray(veh.inertia)
    torque = inertia * omega_dot + np.cross(omega, inertia * omega)
    thrusts = model.thrusts_from_wrench(thrust, torque)
    q = rotation_to_quaternion(rot)
    x = np.concatenate([d[0], d[1], q, omega], axis=1)
    return FlatState(x, thrusts, thrust, rot, omega, omega_dot, torque)


def _eval_flat(position: Callable, tq: np.ndarray, k: int) -> np.ndarray:
    return np.stack([np.asarray(position(tq, j), dtype=float).reshape(len(tq), 3)
                     for j in range(k)])


def flat_trajectory(model: Model, position: Callable | Any, t: Any, *, yaw: Any = None,
                    interpolation: Any = "cubic"):
    """A :class:`~riskopt.trajectory.Trajectory` of ``model`` from a flat output.

    Parameters
    ----------
    model : Quadrotor or PointMass
    position : callable or array_like
        Either a callable ``position(t, nu) -> (m, 3)`` giving the ``nu``-th derivative at
        the times ``t`` (the calling convention of scipy's ``PPoly``, ``BPoly`` and
        ``CubicSpline``), or the derivatives at ``t`` as an array of shape (k, n, 3) (see
        :func:`flat_state`).
    t : array_like, shape (n,)
        Node times, s.
    yaw : None, float, callable or array_like (m <= 3, n), keyword-only
        Heading: a constant, a callable ``yaw(t, nu) -> (m,)`` like ``position``, or values
        and derivatives at ``t``.
    interpolation : {"cubic", "linear", "zoh"}, keyword-only
        Input rule of the result (accuracy in the module docstring).  With ``"zoh"`` each
        interval holds the mean flat input over it: 3-point Gauss-Legendre if ``position``
        is a callable, else the mean of its two node values.

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from scipy.interpolate import PPoly
    >>> from riskopt.dynamics import PointMass
    >>> m = PointMass("rpg-quad")
    >>> coef = np.zeros((4, 1, 3)); coef[0, 0] = [0.1, -0.05, 0.02]   # a cubic, 0 <= t <= 5
    >>> path = PPoly(coef, [0.0, 5.0])
    >>> tr = flat_trajectory(m, path, np.linspace(0.0, 5.0, 51))
    >>> bool(tr.verify().max_position_error < 1e-9)
    True
    """
    interp = Interpolation.coerce(interpolation, "interpolation")
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or len(tt) < 2:
        raise ValidationError("t", "must be a 1-D array of at least 2 node times, s", t)
    k = 5 if model.kind is ModelKind.QUADROTOR else 3

    def yaw_at(tq: np.ndarray) -> Any:
        if callable(yaw):
            return np.stack([np.asarray(yaw(tq, j), dtype=float).reshape(len(tq))
                             for j in range(3)])
        return yaw

    if callable(position):
        derivs = _eval_flat(position, tt, k)
    else:
        derivs = _as_derivs(position, k)
        if derivs.shape[1] != len(tt):
            raise ValidationError("position", f"must hold derivatives at the {len(tt)} node "
                                  "times", f"shape {derivs.shape}")
        if not callable(yaw) and yaw is not None and np.ndim(yaw) > 0 and np.shape(yaw)[-1] != len(tt):
            raise ValidationError("yaw", f"must hold values at the {len(tt)} node times",
                                  f"shape {np.shape(yaw)}")
    fs = flat_state(model, derivs, yaw=yaw_at(tt), times=tt)
    if interp is not Interpolation.ZOH:
        return Trajectory(tt, fs.x, fs.u, model, interpolation=interp)
    if callable(position):
        xg, wg = np.polynomial.legendre.leggauss(3)
        h = np.diff(tt)
        u = np.zeros((len(tt) - 1, model.nu))
        for xk, wk in zip(xg, wg, strict=True):
            tq = tt[:-1] + 0.5 * (xk + 1.0) * h
            fq = flat_state(model, _eval_flat(position, tq, k), yaw=yaw_at(tq),
                            times=tq)
            u += 0.5 * wk * fq.u
    else:
        u = 0.5 * (fs.u[:-1] + fs.u[1:])
    return Trajectory(tt, fs.x, u, model, interpolation=interp)

