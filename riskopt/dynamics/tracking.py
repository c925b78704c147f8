r"""Closed-loop tracking: fly a trajectory with the geometric controller on SE(3) in wind.

:func:`verify` says whether a plan obeys the dynamics and the limits.  :func:`track` says how
closely a real vehicle, flying it with feedback through a disturbance, stays on it: the figure
a pilot cares about.

**Controller** (Lee, Leok & McClamroch, "Geometric tracking control of a quadrotor UAV on
SE(3)", CDC 2010; z up here, so ``f = F · R ẑ``).  With the position and velocity errors
``e_x = p - p_d``, ``e_v = v - v_d``::

    F     = -k_x e_x - k_v e_v + m (a_d + g ẑ + c_d v)        desired force (N)
    b3_d  = F / |F|,  b2_d = b3_d × b1_c / |b3_d × b1_c|,  b1_d = b2_d × b3_d,
    b1_c  = (cos psi_d, sin psi_d, 0),  R_d = [b1_d b2_d b3_d]
    f     = F · R ẑ                                           collective thrust (N)
    e_R   = ½ vee(R_dᵀ R - Rᵀ R_d),  e_Ω = Ω - Rᵀ R_d Ω_d
    M     = -k_R e_R - k_Ω e_Ω + Ω × J Ω - J (hat(Ω) Rᵀ R_d Ω_d - Rᵀ R_d Ω_d')

The term ``m c_d v`` compensates the vehicle's own linear drag at the measured ground velocity
(the controller does not know the wind); Lee et al. have no drag.  ``Ω_d`` and ``Ω_d'`` are
the plan's body rate and angular acceleration (the flat feed-forward, see
:mod:`~riskopt.dynamics.flatness`), not the derivatives of the feedback-corrected ``R_d``
(which need the derivative of the error dynamics): the common practical form, equal to Lee's
on the plan.  The gains are per body axis (``k_R``, ``k_Ω`` diagonal), see
:class:`TrackingGains`.

**Limits saturate the commands.**  ``M`` is written as the rate loop ``M = -k_Ω (Ω - Ω_c) +
...`` with ``Ω_c = Rᵀ R_d Ω_d - k_Ω⁻¹ k_R e_R`` (identical to Lee's law), and ``Ω_c`` is clipped
to the vehicle's body-rate limits; the rotor thrusts ``A⁻¹ [f, M]`` are brought into
``[thrust_min, thrust_max]`` by a moment-priority mixer (the collective thrust gives way first,
the moment is scaled down only when its spread alone exceeds the range, as flight stacks do).
The report counts the time each saturates.  Near free fall (``|F| < 0.05 m g``,
:data:`LOW_FORCE`) ``F`` gives no direction; ``b3_d`` is then the plan's thrust axis (Lee et al.
assume ``|F| > 0``).

**Plant** (the rigid body of :class:`~riskopt.dynamics.quadrotor.Quadrotor`, with wind and a
mass error)::

    p' = v,  m_p v' = R ẑ ΣT - m_p g ẑ - m c_d (v - w),  q' = ½ q ⊗ [0, Ω],
    Ω' = J⁻¹ (τ(T) - Ω × J Ω)

Drag model: linear in the air-relative velocity ``v - w``, with the vehicle's drag coefficient
``c_d`` (1/s, :attr:`Vehicle.drag_coefficient`) times its nominal mass ``m`` (the airframe's
drag force, ``m c_d`` kg/s, does not change with payload).  ``m_p = (1 + mass_error) m``: the
controller believes ``m``; the extra mass sits at the centre of mass (inertia unchanged).  With
``wind = 0`` and ``mass_error = 0`` this is exactly the planning model.  The rotors follow
their commands instantly (the planning model's assumption).

**Reference.**  The plan's own motion: each interval integrated from its stored state under its
inputs (what :func:`verify` checks), at the control times, by the independent integrator of
:mod:`~riskopt.dynamics.simulate`.  For a quadrotor plan ``a_d = R ẑ ΣT / m - g ẑ - c_d v``,
``Ω_d`` is its body rate, ``Ω_d' = J⁻¹ (τ - Ω × J Ω)``, and ``psi_d`` the heading whose
``b1_c`` is orthogonal to the plan's ``y_b`` (so the construction above gives back the plan's
attitude).  A point-mass plan is lifted by :func:`~riskopt.dynamics.flatness.flat_state` (yaw 0)
from its acceleration, jerk and snap (its inputs' derivatives), so a plan whose thrust
direction jumps shows up as tracking error and saturation.

**Simulation.**  The controller runs every ``dt`` (zero-order hold, 500 Hz by default; ``dt``
is shortened so that a whole number of periods spans the flight); the plant is integrated by
classical RK4 over each period, the quaternion renormalised after each step.

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import Quadrotor, Trajectory
>>> m = Quadrotor("rpg-quad")
>>> hover = Trajectory([0.0, 8.0], [m.hover_state([0, 0, 10])] * 2, [m.hover_input()], m)
>>> r = track(hover)                                 # 3 m/s wind, 5 % heavier
>>> round(r.final_error, 4)                          # |(c_d w, 0, -0.05 g)| / 16 s⁻²
0.0641
>>> track(hover, wind=(0, 0, 0), mass_error=0.0).max_error < 1e-12
True
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import positive
from ..errors import RiskoptTypeError, ValidationError
from ._trajectory import Trajectory, _ro
from .curves import horner
from .flatness import flat_state, rotation_to_quaternion
from .model import ModelKind
from .quadrotor import Quadrotor
from .simulate import _states_at
from .vehicles import Vehicle

__all__ = ["TrackingGains", "TrackingReport", "track", "hat", "vee", "attitude_error",
           "DEFAULT_WIND", "DEFAULT_MASS_ERROR"]

logger = logging.getLogger(__name__)

DEFAULT_WIND = (3.0, 0.0, 0.0)
"""The documented disturbance: a steady 3 m/s wind along +x (world frame), m/s."""

DEFAULT_MASS_ERROR = 0.05
"""The documented disturbance: the vehicle is 5 % heavier than its controller believes."""

LOW_FORCE = 0.05
"""Below ``LOW_FORCE m g`` the desired force gives no thrust direction (near free fall): the
controller then keeps the plan's thrust axis as ``b3_d``."""

_E3 = np.array([0.0, 0.0, 1.0])


# ----------------------------------------------------------------------------- SO(3) helpers

def hat(v: Any) -> np.ndarray:
    """The skew matrix of ``v`` (3,): ``hat(v) @ w == cross(v, w)``.

    Examples
    --------
    >>> hat([1.0, 2.0, 3.0]) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    """
    x, y, z = (float(c) for c in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(s: Any) -> np.ndarray:
    """The inverse of :func:`hat`: ``(S[2,1], S[0,2], S[1,0])`` of a skew matrix (3, 3).

    Examples
    --------
    >>> vee(hat([0.1, -0.2, 0.3])).tolist()
    [0.1, -0.2, 0.3]
    """
    s = np.asarray(s, dtype=float)
    return np.array([s[2, 1], s[0, 2], s[1, 0]])


def attitude_error(r_desired: Any, r: Any) -> np.ndarray:
    """Lee et al.'s attitude error ``e_R = ½ vee(R_dᵀ R - Rᵀ R_d)`` (3,), body frame.

    For ``R = R_d exp(hat(theta n))``: ``e_R = sin(theta) n`` (so ``≈ theta n`` for small
    angles).

    Examples
    --------
    >>> c, s = np.cos(0.1), np.sin(0.1)
    >>> attitude_error(np.eye(3), [[c, -s, 0], [s, c, 0], [0, 0, 1]]).round(6).tolist()
    [0.0, 0.0, 0.099833]
    """
    rd = np.asarray(r_desired, dtype=float)
    ra = np.asarray(r, dtype=float)
    m = rd.T @ ra
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def _rotations(q: np.ndarray) -> np.ndarray:
    """Body-to-world matrices (m, 3, 3) of quaternions (m, 4) ``(w, x, y, z)`` (normalised)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
    ], axis=1)


# ----------------------------------------------------------------------------- options

@dataclass(frozen=True, kw_only=True)
class TrackingGains:
    """Gains of the geometric controller, as closed-loop frequencies scaled to the vehicle.

    The gains of Lee et al. are ``k_x = m w_x²`` (N/m), ``k_v = 2 zeta_x m w_x`` (N s/m),
    ``k_R = J w_R²`` (N m/rad) and ``k_Ω = 2 zeta_R J w_R`` (N m s/rad), per body axis with the
    principal inertia ``J``: so every vehicle (rpg-quad, crazyflie, swarmlab-quad, a custom one)
    gets the same closed-loop error dynamics, ``e'' + 2 zeta w e' + w² e = 0`` near the plan.
    The defaults are Lee et al.'s simulation example normalised by its mass (``k_x / m = 16
    s⁻²``, ``k_v / m = 5.6 s⁻¹``), with an attitude loop five times faster, critically damped.

    Attributes
    ----------
    position_frequency : float
        ``w_x``, rad/s (4).
    position_damping : float
        ``zeta_x`` (0.7).
    attitude_frequency : float
        ``w_R``, rad/s (20).  Keep ``w_R dt`` small (0.04 at the default 500 Hz).
    attitude_damping : float
        ``zeta_R`` (1).

    Examples
    --------
    >>> from riskopt.dynamics import vehicle
    >>> k_x, k_v, k_R, k_W = TrackingGains().scaled(vehicle("rpg-quad"))
    >>> round(k_x, 3), round(k_v, 3), k_R.round(4).tolist(), k_W.round(4).tolist()
    (13.6, 4.76, [0.4, 0.4, 0.68], [0.04, 0.04, 0.068])
    """

    position_frequency: float = 4.0
    position_damping: float = 0.7
    attitude_frequency: float = 20.0
    attitude_damping: float = 1.0

    def __post_init__(self) -> None:
        for name in ("position_frequency", "position_damping", "attitude_frequency",
                     "attitude_damping"):
            object.__setattr__(self, name, positive(getattr(self, name), name))

    def scaled(self, vehicle: Vehicle) -> tuple[float, float, np.ndarray, np.ndarray]:
        """``(k_x, k_v, k_R (3,), k_Ω (3,))`` for ``vehicle`` (units in the class docstring)."""
        m, j = vehicle.mass, np.asarray(vehicle.inertia, dtype=float)
        wx, wr = self.position_frequency, self.attitude_frequency
        return (m * wx * wx, 2.0 * self.position_damping * m * wx, j * wr * wr,
                2.0 * self.attitude_damping * j * wr)


# ----------------------------------------------------------------------------- report

@dataclass(frozen=True, eq=False)
class TrackingReport:
    """Result of :func:`track`: how closely the vehicle flew the plan under the disturbance.

    Attributes
    ----------
    max_error : float
        Largest distance between the flown and the planned position, m.
    max_error_time : float
        When it occurs, s.
    rms_error : float
        Root mean square of the position error over the control samples, m.
    final_error : float
        Position error at the end of the plan, m.
    max_attitude_error : float
        Largest angle between the flown and the commanded attitude ``R_d``, rad.
    saturated : bool
        Whether any command saturated (a rotor thrust, or a body-rate command).
    thrust_saturation_time, rate_saturation_time : float
        Time during which at least one rotor thrust (resp. one body-rate command) was clipped
        to the vehicle's limits, s.
    times : ndarray, shape (k + 1,)
        Control times, s.
    states : ndarray, shape (k + 1, 13)
        The flown states ``[p, v, q, Ω]`` at those times.
    reference : ndarray, shape (k + 1, 3)
        The planned positions at those times, m.
    errors : ndarray, shape (k + 1,)
        Position error at those times, m.
    thrusts : ndarray, shape (k, 4)
        The rotor thrusts applied over each control period (after saturation), N.
    wind : tuple of 3 floats
        The steady wind, world frame, m/s.
    mass_error : float
        Relative excess of the plant's mass over the controller's.
    gains : TrackingGains
    dt : float
        Control period, s.
    vehicle : str
        The vehicle's name.

    Examples
    --------
    >>> from riskopt.dynamics import Quadrotor, Trajectory
    >>> m = Quadrotor("crazyflie")
    >>> hover = Trajectory([0.0, 6.0], [m.hover_state([0, 0, 2])] * 2, [m.hover_input()], m)
    >>> r = hover.track()
    >>> print(r)
    crazyflie flying 6 s with the geometric SE(3) controller at 500 Hz, in a steady wind \
(3, 0, 0) m/s (3 m/s) and 5 % heavier than its controller believes: position error at most \
0.0527 m (t = 0.826 s), RMS 0.0479 m, 0.0493 m at the end; attitude error at most 0.0299 rad; \
no command saturated.
    >>> r.states.shape, r.thrusts.shape
    ((3001, 13), (3000, 4))
    """

    max_error: float
    max_error_time: float
    rms_error: float
    final_error: float
    max_attitude_error: float
    saturated: bool
    thrust_saturation_time: float
    rate_saturation_time: float
    times: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    reference: np.ndarray = field(repr=False)
    errors: np.ndarray = field(repr=False)
    thrusts: np.ndarray = field(repr=False)
    wind: tuple = (0.0, 0.0, 0.0)
    mass_error: float = 0.0
    gains: TrackingGains = field(default_factory=TrackingGains)
    dt: float = 0.002
    vehicle: str = ""

    def __str__(self) -> str:
        duration = float(self.times[-1] - self.times[0]) if len(self.times) else 0.0
        speed = float(np.linalg.norm(self.wind))
        air = ("in still air" if speed == 0 else
               f"in a steady wind ({', '.join(f'{w:g}' for w in self.wind)}) m/s "
               f"({speed:.3g} m/s)")
        if self.mass_error == 0:
            mass = "with its exact mass"
        else:
            word = "heavier" if self.mass_error > 0 else "lighter"
            mass = f"{abs(self.mass_error) * 100:.3g} % {word} than its controller believes"
        if not self.saturated:
            sat = "no command saturated"
        else:
            sat = (f"rotor thrusts saturated for {self.thrust_saturation_time:.3g} s and "
                   f"body-rate commands for {self.rate_saturation_time:.3g} s")
        return (f"{self.vehicle} flying {duration:.6g} s with the geometric SE(3) controller "
                f"at {1.0 / self.dt:.4g} Hz, {air} and {mass}: position error at most "
                f"{self.max_error:.3g} m (t = {self.max_error_time:.6g} s), RMS "
                f"{self.rms_error:.3g} m, {self.final_error:.3g} m at the end; attitude error "
                f"at most {self.max_attitude_error:.3g} rad; {sat}.")


# ----------------------------------------------------------------------------- reference

def _derivative(coef: np.ndarray) -> np.ndarray:
    """Pieces (k+1, m, nu), highest power first -> their time derivative."""
    k = coef.shape[0] - 1
    if k == 0:
        return np.zeros_like(coef)
    return coef[:-1] * np.arange(k, 0, -1, dtype=float)[:, None, None]


def _reference(traj: Trajectory, times: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(p, v, a, psi, Ω, Ω', R)`` of the plan at ``times`` (see the module docstring)."""
    model = traj.model
    veh = model.vehicle
    x = _states_at(traj, times)
    g = veh.gravity * _E3
    cd = veh.drag_coefficient
    p, v = x[:, 0:3], x[:, 3:6]
    if model.kind is ModelKind.QUADROTOR:
        u = traj.input_at(times)
        rot = _rotations(x[:, 6:10])
        a = rot[:, :, 2] * (u.sum(axis=1) / veh.mass)[:, None] - g - cd * v
        omega = x[:, 10:13]
        inertia = np.asarray(veh.inertia)
        tau = u @ model.allocation[1:].T
        omega_dot = (tau - np.cross(omega, inertia * omega)) / inertia
    else:
        i = traj._interval(times)
        s = times - traj.t[i]
        c0 = traj._coef[:, i, :]
        c1 = _derivative(c0)
        a = horner(c0, s) - g - cd * v
        jerk = horner(c1, s) - cd * a
        snap = horner(_derivative(c1), s) - cd * jerk
        fs = flat_state(Quadrotor(veh), np.stack([p, v, a, jerk, snap]), yaw=0.0, times=times)
        rot, omega, omega_dot = fs.rotation, fs.body_rates, fs.angular_acceleration
    psi = np.arctan2(-rot[:, 0, 1], rot[:, 1, 1])      # b1_c orthogonal to the plan's y_b
    return p, v, a, psi, omega, omega_dot, rot


# ----------------------------------------------------------------------------- plant

def _plant(veh: Vehicle, mass_error: float, wind: np.ndarray):
    """``rhs(x, T) -> x'`` of the disturbed rigid body (module docstring)."""
    jx, jy, jz = (float(j) for j in veh.inertia)
    d, c_tau, g = veh.moment_arm, veh.torque_coefficient, veh.gravity
    mp = veh.mass * (1.0 + mass_error)
    drag = veh.mass * veh.drag_coefficient / mp            # 1/s, on the plant's mass
    wxa, wya, wza = (float(w) for w in wind)

    def rhs(x: np.ndarray, thrust: np.ndarray) -> np.ndarray:
        _, _, _, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = x.tolist()
        t0, t1, t2, t3 = thrust.tolist()
        acc = (t0 + t1 + t2 + t3) / mp
        tau_x = d * (t0 - t1 - t2 + t3)
        tau_y = d * (-t0 - t1 + t2 + t3)
        tau_z = c_tau * (t0 - t1 + t2 - t3)
        return np.array([
            vx, vy, vz,
            2 * (qx * qz + qw * qy) * acc - drag * (vx - wxa),
            2 * (qy * qz - qw * qx) * acc - drag * (vy - wya),
            (qw * qw - qx * qx - qy * qy + qz * qz) * acc - g - drag * (vz - wza),
            0.5 * (-qx * wx - qy * wy - qz * wz),
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy + qz * wx - qx * wz),
            0.5 * (qw * wz + qx * wy - qy * wx),
            (tau_x - (jz - jy) * wy * wz) / jx,
            (tau_y - (jx - jz) * wz * wx) / jy,
            (tau_z - (jy - jx) * wx * wy) / jz])

    return rhs


def _rk4(rhs, x: np.ndarray, thrust: np.ndarray, h: float) -> np.ndarray:
    k1 = rhs(x, thrust)
    k2 = rhs(x + 0.5 * h * k1, thrust)
    k3 = rhs(x + 0.5 * h * k2, thrust)
    k4 = rhs(x + h * k3, thrust)
    out = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    out[6:10] /= math.sqrt(float(out[6:10] @ out[6:10]))
    return out


# ----------------------------------------------------------------------------- controller

def _mix(thrusts: np.ndarray, collective: float, lo: float, hi: float) -> np.ndarray:
    """Rotor thrusts within ``[lo, hi]`` keeping the moment first (a moment-priority mixer).

    The collective part (``collective / 4`` per rotor) is shifted to make room for the moment
    part; only when the moment's spread alone exceeds ``hi - lo`` is it scaled down.

    Examples
    --------
    >>> _mix(np.array([1.0, 3.0, 1.0, 3.0]), 8.0, 0.0, 2.5).tolist()      # keeps the ±1 moment
    [0.5, 2.5, 0.5, 2.5]
    """
    if thrusts.min() >= lo and thrusts.max() <= hi:
        return thrusts
    part = thrusts - 0.25 * collective
    spread = float(part.max() - part.min())
    if spread > hi - lo:
        part = part * ((hi - lo) / spread)
    base = min(max(0.25 * collective, lo - float(part.min())), hi - float(part.max()))
    return np.clip(base + part, lo, hi)


class _Controller:
    """Lee et al.'s law with the saturations (module docstring), on plain floats (fast)."""

    def __init__(self, veh: Vehicle, gains: TrackingGains):
        self.m, self.g, self.cd = veh.mass, veh.gravity, veh.drag_coefficient
        self.inertia = tuple(float(j) for j in veh.inertia)
        k_x, k_v, k_r, k_w = gains.scaled(veh)
        self.k_x, self.k_v = float(k_x), float(k_v)
        self.k_w = tuple(float(k) for k in k_w)
        self.ratio = tuple(float(r) for r in k_r / k_w)
        self.alloc_inv = np.linalg.inv(Quadrotor(veh).allocation).tolist()
        self.t_lo, self.t_hi = veh.thrust_min, veh.thrust_max
        self.rate_max = (veh.max_body_rate_xy, veh.max_body_rate_xy, veh.max_body_rate_z)

    def __call__(self, x: np.ndarray, p_d, v_d, a_d, psi_d: float, om_d, omd_d, b3_ref):
        """``(thrusts (4,), thrust clipped, rate clipped, e_R (3,), attitude error angle)``."""
        px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = x.tolist()
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        r = ((1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)),
             (2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)),
             (2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)))
        m, kx, kv, cd = self.m, self.k_x, self.k_v, self.cd
        ad = a_d.tolist()
        pd, vd = p_d.tolist(), v_d.tolist()
        f = [-kx * (px - pd[0]) - kv * (vx - vd[0]) + m * (ad[0] + cd * vx),
             -kx * (py - pd[1]) - kv * (vy - vd[1]) + m * (ad[1] + cd * vy),
             -kx * (pz - pd[2]) - kv * (vz - vd[2]) + m * (ad[2] + self.g + cd * vz)]
        fn = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        if fn < LOW_FORCE * m * self.g:          # no direction to follow: keep the plan's
            b3 = tuple(b3_ref.tolist())
        else:
            b3 = (f[0] / fn, f[1] / fn, f[2] / fn)
        c, s = math.cos(psi_d), math.sin(psi_d)
        b2 = (-b3[2] * s, b3[2] * c, b3[0] * s - b3[1] * c)            # b3 × (c, s, 0)
        bn = math.sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2])
        b2 = (b2[0] / bn, b2[1] / bn, b2[2] / bn)
        b1 = (b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2],
              b2[0] * b3[1] - b2[1] * b3[0])
        rd = ((b1[0], b2[0], b3[0]), (b1[1], b2[1], b3[1]), (b1[2], b2[2], b3[2]))
        collective = f[0] * r[0][2] + f[1] * r[1][2] + f[2] * r[2][2]
        rel = [[r[0][i] * rd[0][j] + r[1][i] * rd[1][j] + r[2][i] * rd[2][j]
                for j in range(3)] for i in range(3)]                  # Rᵀ R_d
        e_r = (0.5 * (rel[1][2] - rel[2][1]), 0.5 * (rel[2][0] - rel[0][2]),
               0.5 * (rel[0][1] - rel[1][0]))                          # ½ vee(R_dᵀR - RᵀR_d)
        od, odd = om_d.tolist(), omd_d.tolist()
        ff = [rel[i][0] * od[0] + rel[i][1] * od[1] + rel[i][2] * od[2] for i in range(3)]
        ffd = [rel[i][0] * odd[0] + rel[i][1] * odd[1] + rel[i][2] * odd[2] for i in range(3)]
        om = (wx, wy, wz)
        jx, jy, jz = self.inertia
        jw = (jx * wx, jy * wy, jz * wz)
        gyro = (wy * jw[2] - wz * jw[1], wz * jw[0] - wx * jw[2], wx * jw[1] - wy * jw[0])
        oxf = (wy * ff[2] - wz * ff[1], wz * ff[0] - wx * ff[2], wx * ff[1] - wy * ff[0])
        rate_clipped = False
        moment = []
        for i in range(3):
            cmd = ff[i] - self.ratio[i] * e_r[i]
            lim = self.rate_max[i]
            if abs(cmd) > lim:
                cmd, rate_clipped = math.copysign(lim, cmd), True
            moment.append(-self.k_w[i] * (om[i] - cmd) + gyro[i]
                          - self.inertia[i] * (oxf[i] - ffd[i]))
        wrench = (collective, moment[0], moment[1], moment[2])
        thrusts = np.array([sum(a * b for a, b in zip(row, wrench, strict=True))
                            for row in self.alloc_inv])
        clipped = _mix(thrusts, collective, self.t_lo, self.t_hi)
        cos_angle = 0.5 * (rel[0][0] + rel[1][1] + rel[2][2] - 1.0)
        angle = math.acos(min(1.0, max(-1.0, cos_angle)))
        return (clipped, bool(np.any(clipped != thrusts)), rate_clipped, np.array(e_r),
                angle)


# ----------------------------------------------------------------------------- track

def track(trajectory: Trajectory, *, wind: Any = DEFAULT_WIND,
          mass_error: float = DEFAULT_MASS_ERROR, gains: TrackingGains | None = None,
          dt: float = 0.002, start: Any = None) -> TrackingReport:
    """Fly ``trajectory`` in closed loop with the geometric SE(3) controller; report the error.

    The controller, the plant, the disturbance and the reference are stated in the module
    docstring (:mod:`riskopt.dynamics.tracking`).

    Parameters
    ----------
    trajectory : Trajectory
        A quadrotor plan, or a point-mass plan (lifted by flatness with yaw 0).
    wind : array_like of 3 floats, keyword-only
        Steady wind in the world frame, m/s (default ``(3, 0, 0)``: 3 m/s along +x).
    mass_error : float, keyword-only
        The plant's mass is ``(1 + mass_error)`` times the controller's (default 0.05), > -1.
    gains : TrackingGains, optional, keyword-only
        Default ``TrackingGains()``, scaled to the trajectory's vehicle.
    dt : float, keyword-only
        Control period, s (default 0.002: 500 Hz).
    start : array_like of 13 floats, optional, keyword-only
        The plant's initial state ``[p, v, q, Ω]``; default the plan's.

    Returns
    -------
    TrackingReport

    Examples
    --------
    >>> from riskopt.dynamics import Quadrotor, Trajectory
    >>> m = Quadrotor("swarmlab-quad")
    >>> hover = Trajectory([0.0, 5.0], [m.hover_state([0, 0, 5])] * 2, [m.hover_input()], m)
    >>> r = track(hover, wind=(0, 0, 0), mass_error=0.0, start=m.hover_state([0.1, 0, 5]))
    >>> round(r.max_error, 6), r.max_error_time, r.final_error < 1e-6    # converges back
    (0.1, 0.0, True)
    """
    if not isinstance(trajectory, Trajectory):
        raise RiskoptTypeError(f"trajectory must be a Trajectory, got "
                               f"{type(trajectory).__name__}")
    w = np.asarray(wind, dtype=float)
    if w.shape != (3,) or not np.all(np.isfinite(w)):
        raise ValidationError("wind", "must be 3 finite numbers (world frame), m/s", wind)
    mass_error = float(mass_error)
    if not (math.isfinite(mass_error) and mass_error > -1.0):
        raise ValidationError("mass_error", "must be a number > -1 (plant mass / controller "
                              "mass - 1)", mass_error)
    gains = TrackingGains() if gains is None else gains
    if not isinstance(gains, TrackingGains):
        raise RiskoptTypeError(f"gains must be TrackingGains, got {type(gains).__name__}")
    dt = positive(dt, "dt")
    tr = trajectory
    veh = tr.model.vehicle
    steps = max(1, math.ceil(tr.duration / dt - 1e-9))
    h = tr.duration / steps
    times = tr.t[0] + h * np.arange(steps + 1)
    times[-1] = tr.t[-1]
    p_d, v_d, a_d, psi_d, om_d, omd_d, rot_d = _reference(tr, times)
    if start is None:
        x = tr.x[0].copy() if tr.model.kind is ModelKind.QUADROTOR else np.concatenate(
            [p_d[0], v_d[0], rotation_to_quaternion(rot_d[:1])[0], om_d[0]])
    else:
        x = np.array(start, dtype=float)
        if x.shape != (13,) or not np.all(np.isfinite(x)):
            raise ValidationError("start", "must be 13 finite numbers [p, v, q, omega]", start)
    x[6:10] /= np.linalg.norm(x[6:10])
    control = _Controller(veh, gains)
    rhs = _plant(veh, mass_error, w)
    states = np.empty((steps + 1, 13))
    states[0] = x
    thrusts = np.empty((steps, 4))
    sat = np.zeros((steps, 2), dtype=bool)
    att = np.zeros(steps)
    for k in range(steps):
        u, sat[k, 0], sat[k, 1], _, att[k] = control(x, p_d[k], v_d[k], a_d[k], psi_d[k],
                                                     om_d[k], omd_d[k], rot_d[k, :, 2])
        x = _rk4(rhs, x, u, h)
        if not np.all(np.isfinite(x)):
            raise ValidationError("trajectory", f"cannot be tracked: the closed loop diverged "
                                  f"at t = {times[k + 1]:.6g} s")
        states[k + 1] = x
        thrusts[k] = u
    errors = np.linalg.norm(states[:, 0:3] - p_d, axis=1)
    kmax = int(np.argmax(errors))
    report = TrackingReport(
        float(errors[kmax]), float(times[kmax]), float(np.sqrt(np.mean(errors ** 2))),
        float(errors[-1]), float(att.max()), bool(sat.any()),
        float(sat[:, 0].sum() * h), float(sat[:, 1].sum() * h),
        _ro(times), _ro(states), _ro(np.array(p_d)), _ro(errors), _ro(thrusts),
        tuple(float(c) for c in w), mass_error, gains, h, veh.name)
    logger.debug("track: %s", report)
    return report


def _trajectory_track(self: Trajectory, **options: Any) -> TrackingReport:
    """:func:`track` this trajectory (same keyword options).

    Attached to :class:`~riskopt.dynamics.trajectory.Trajectory` as ``Trajectory.track``.

    """
    return track(self, **options)


Trajectory.track = _trajectory_track  # type: ignore[attr-defined]
