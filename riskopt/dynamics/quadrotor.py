r"""The rigid-body quadrotor model, :class:`Quadrotor` (conventions in :mod:`riskopt.dynamics.models`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ValidationError
from . import energy
from .model import Constraint, Model, ModelKind, _casadi

__all__ = ["Quadrotor"]


class Quadrotor(Model):
    r"""Rigid-body quadrotor: ``x = [p, v, q, omega]`` (13), ``u`` = four rotor thrusts (N).

    Dynamics (Foehn et al., Science Robotics 2021; conventions in the module docstring)::

        p'     = v
        v'     = R(q) [0, 0, (T0 + T1 + T2 + T3) / m] - [0, 0, g] - c_d v
        q'     = ½ q ⊗ [0, omega]
        omega' = J⁻¹ (tau - omega × J omega)

    ``R(q) ẑ`` is written with the homogeneous form ``(2(xz + wy), 2(yz - wx), w² - x² - y² + z²)``
    which equals the rotation of ``ẑ`` for a unit quaternion.

    Limits: thrust per rotor in ``[thrust_min, thrust_max]`` (input bounds), ``|omega_x|,
    |omega_y| <= max_body_rate_xy``, ``|omega_z| <= max_body_rate_z`` (state bounds), tilt
    ``<= max_tilt`` and speed ``<= max_speed`` (path constraints).

    Parameters
    ----------
    vehicle : Vehicle, str or Mapping, default ``"rpg-quad"``

    Examples
    --------
    >>> m = Quadrotor("crazyflie")
    >>> m.hover_input().round(6).tolist()
    [0.066218, 0.066218, 0.066218, 0.066218]
    >>> lb, ub = m.input_bounds()
    >>> ub.tolist()
    [0.149, 0.149, 0.149, 0.149]
    """

    kind = ModelKind.QUADROTOR
    nx = 13
    nu = 4
    state_names = ("px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz")
    input_names = ("T0", "T1", "T2", "T3")
    input_units = "N"

    @property
    def allocation(self) -> np.ndarray:
        """Matrix ``A`` (4, 4) with ``[sum T, tau_x, tau_y, tau_z] = A T`` (N, N m).

        Examples
        --------
        >>> Quadrotor("rpg-quad").allocation[0].tolist()
        [1.0, 1.0, 1.0, 1.0]
        """
        d = self.vehicle.moment_arm
        c = self.vehicle.torque_coefficient
        return np.array([[1.0, 1.0, 1.0, 1.0],
                         [d, -d, -d, d],
                         [-d, -d, d, d],
                         [c, -c, c, -c]])

    def thrusts_from_wrench(self, collective: Any, torque: Any) -> np.ndarray:
        """Rotor thrusts (..., 4) from the collective thrust (...,) N and torque (..., 3) N m.

        The inverse of :attr:`allocation`.

        Examples
        --------
        >>> m = Quadrotor("rpg-quad")
        >>> m.thrusts_from_wrench(8.0, [0, 0, 0]).tolist()
        [2.0, 2.0, 2.0, 2.0]
        """
        c = np.asarray(collective, dtype=float)
        tau = np.asarray(torque, dtype=float)
        wrench = np.concatenate([c[..., None], tau], axis=-1)
        return np.linalg.solve(self.allocation, wrench[..., None])[..., 0]

    def _expr(self, x: Any, u: Any) -> Any:
        ca = _casadi()
        veh = self.vehicle
        jx, jy, jz = veh.inertia
        d, c_tau, cd, m, g = (veh.moment_arm, veh.torque_coefficient, veh.drag_coefficient,
                              veh.mass, veh.gravity)
        v = x[3:6]
        qw, qx, qy, qz = x[6], x[7], x[8], x[9]
        wx, wy, wz = x[10], x[11], x[12]
        t0, t1, t2, t3 = u[0], u[1], u[2], u[3]
        acc = (t0 + t1 + t2 + t3) / m
        vdot = ca.vertcat(2 * (qx * qz + qw * qy) * acc,
                          2 * (qy * qz - qw * qx) * acc,
                          (qw * qw - qx * qx - qy * qy + qz * qz) * acc - g) - cd * v
        qdot = 0.5 * ca.vertcat(-qx * wx - qy * wy - qz * wz,
                                qw * wx + qy * wz - qz * wy,
                                qw * wy + qz * wx - qx * wz,
                                qw * wz + qx * wy - qy * wx)
        tau_x = d * (t0 - t1 - t2 + t3)
        tau_y = d * (-t0 - t1 + t2 + t3)
        tau_z = c_tau * (t0 - t1 + t2 - t3)
        wdot = ca.vertcat((tau_x - (jz - jy) * wy * wz) / jx,
                          (tau_y - (jx - jz) * wz * wx) / jy,
                          (tau_z - (jy - jx) * wx * wy) / jz)
        return ca.vertcat(v, vdot, qdot, wdot)

    def hover_state(self, position: Any = (0.0, 0.0, 0.0), yaw: float = 0.0) -> np.ndarray:
        """Hover at ``position`` (m) with heading ``yaw`` (rad): v = 0, omega = 0.

        Examples
        --------
        >>> Quadrotor().hover_state([1, 2, 3])[:7].tolist()
        [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]
        """
        p = np.asarray(position, dtype=float)
        if p.shape != (3,):
            raise ValidationError("position", "must be 3 numbers (x, y, z), m", position)
        x = np.zeros(13)
        x[:3] = p
        x[6] = math.cos(yaw / 2)
        x[9] = math.sin(yaw / 2)
        return x

    def hover_input(self) -> np.ndarray:
        """``[m g / 4] * 4``, N.

        Examples
        --------
        >>> round(float(Quadrotor("swarmlab-quad").hover_input().sum()), 5)
        2.90376
        """
        return np.full(4, self.vehicle.hover_thrust)

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lb, ub)`` of the thrusts, each (4,), N.

        Examples
        --------
        >>> Quadrotor("rpg-quad").input_bounds()[0].tolist()
        [0.0, 0.0, 0.0, 0.0]
        """
        v = self.vehicle
        return np.full(4, v.thrust_min), np.full(4, v.thrust_max)

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lb, ub)`` (13,): body rates boxed, velocity components within ``±max_speed``,
        quaternion components in ``[-1, 1]``, positions free (``±inf``).

        Examples
        --------
        >>> lb, ub = Quadrotor("rpg-quad").state_bounds()
        >>> ub[10:].tolist()
        [15.0, 15.0, 0.3]
        """
        v = self.vehicle
        ub = np.concatenate([np.full(3, np.inf), np.full(3, v.max_speed), np.ones(4),
                             [v.max_body_rate_xy, v.max_body_rate_xy, v.max_body_rate_z]])
        return -ub, ub

    def path_constraints(self, x: Any, u: Any) -> tuple[Constraint, ...]:
        """Smooth constraints on the state: ``speed_squared <= max_speed²`` and
        ``cos_tilt = 1 - 2 (qx² + qy²) >= cos(max_tilt)`` (valid for unit quaternions).

        Works for CasADi columns and for numeric arrays (``x`` (nx,) or (nx, m)).

        Examples
        --------
        >>> m = Quadrotor("rpg-quad")
        >>> [c.name for c in m.path_constraints(m.hover_state(), m.hover_input())]
        ['speed_squared', 'cos_tilt']
        >>> all(c.satisfied() for c in m.path_constraints(m.hover_state(), m.hover_input()))
        True
        """
        v = self.vehicle
        speed2 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5]
        cos_tilt = 1 - 2 * (x[7] * x[7] + x[8] * x[8])
        return (Constraint("speed_squared", speed2, 0.0, v.max_speed ** 2),
                Constraint("cos_tilt", cos_tilt, math.cos(v.max_tilt), 1.0))

    def power(self, u: Any, *, smoothing: float = energy.DEFAULT_SMOOTHING) -> Any:
        """Electrical power of thrusts ``u`` (numpy (..., 4), or CasADi (4, m)), W.

        Examples
        --------
        >>> m = Quadrotor("rpg-quad")
        >>> bool(abs(m.power(m.hover_input()) - energy.hover_power(m.vehicle)) < 1e-6)
        True
        """
        return energy.quadrotor_power(u, self.vehicle, smoothing=smoothing)
