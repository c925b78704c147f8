r"""Vehicle models, each defined once symbolically (CasADi) and compiled for simulation.

Both models expose the same interface: ``nx``, ``nu``, ``state_names``, ``input_names``, the
continuous-time dynamics ``x' = f(x, u)`` as a CasADi ``Function`` (:attr:`Model.f`, built
from ``SX`` symbols, callable on ``SX``, ``MX`` or numbers), a fast numeric right-hand side for
simulators (:meth:`Model.numeric_rhs`, the same compiled function evaluated through CasADi's
buffer interface), RK4 steps, limits as bounds and constraint expressions, and the power
model.  CasADi is imported on first use, not when this module is imported.

Conventions (shared by both models and tested in ``tests/test_vehicles.py``)
---------------------------------------------------------------------------
- World frame: ``x, y`` horizontal, ``z`` up (altitude); gravity is ``-g ẑ``.
- Body frame: ``z_b`` along the rotor axes (thrust direction), ``x_b`` forward, ``y_b`` left.
- Quaternion ``q = (w, x, y, z)`` (Hamilton, scalar first) rotates body vectors into the world
  frame: ``v_world = R(q) v_body``; ``q' = ½ q ⊗ (0, omega)`` with ``omega`` in the body frame.
- Rotors (X frame, arm ``l`` on the diagonals, moment arm ``d = l / sqrt(2)``): 0 front-left
  ``(+d, +d)``, 1 front-right ``(+d, -d)``, 2 rear-right ``(-d, -d)``, 3 rear-left ``(-d, +d)``.
  Rotors 0 and 2 spin clockwise seen from above, 1 and 3 counter-clockwise, so their reaction
  torques on the body are ``+c_tau T`` and ``-c_tau T`` about ``z_b``.
- Torque (X frame as in Foehn et al., Science Robotics 2021, with the moment arm ``d``):
  ``tau = [d (T0 - T1 - T2 + T3), d (-T0 - T1 + T2 + T3), c_tau (T0 - T1 + T2 - T3)]``.
  So raising the left rotors (0, 3) rolls the vehicle right-hand about ``x_b`` (it banks and
  accelerates towards ``-y``); raising the front rotors pitches it nose-up (towards ``-x``);
  raising 0 and 2 yaws it counter-clockwise seen from above (``omega_z > 0``).
  rpg_time_optimal's code applies the arm length itself as the lever arm; riskopt uses the X
  frame's geometric ``arm_length / sqrt(2)``.
- Linear drag ``-c_d v`` (world frame, isotropic) on the translational dynamics of both models.

Examples
--------
>>> m = Quadrotor("rpg-quad")
>>> m.nx, m.nu, m.state_names[6:10]
(13, 4, ('qw', 'qx', 'qy', 'qz'))
>>> bool(abs(m.xdot(m.hover_state(), m.hover_input())).max() < 1e-12)
True
>>> PointMass("crazyflie").input_names
('fx', 'fy', 'fz')
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._validation import Choice
from ..errors import RiskoptTypeError, UnknownNameError, ValidationError
from . import energy
from .vehicles import Vehicle, vehicle

__all__ = ["Model", "Quadrotor", "PointMass", "ModelKind", "Constraint", "model_from_dict",
           "make_model"]


class ModelKind(Choice):
    """The vehicle models riskopt knows."""

    QUADROTOR = "quadrotor"
    POINT_MASS = "point-mass"


@dataclass(frozen=True)
class Constraint:
    """A path constraint ``lower <= expr <= upper`` (``expr`` symbolic or numeric).

    Examples
    --------
    >>> c = Constraint("speed_squared", 4.0, 0.0, 25.0)
    >>> c.satisfied()
    True
    """

    name: str
    expr: Any
    lower: float
    upper: float

    def satisfied(self, tol: float = 0.0) -> bool:
        """Whether a numeric ``expr`` lies in ``[lower - tol, upper + tol]`` (all entries)."""
        value = np.asarray(self.expr, dtype=float)
        return bool(np.all((value >= self.lower - tol) & (value <= self.upper + tol)))


def _casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a dependency
        from ..errors import MissingDependencyError

        raise MissingDependencyError("casadi", "the vehicle models") from exc
    return casadi


class Model:
    """Common interface of :class:`Quadrotor` and :class:`PointMass` (not instantiated itself).

    Parameters
    ----------
    vehicle : Vehicle, str or Mapping, default ``"rpg-quad"``
        Anything :func:`~riskopt.trajopt.vehicles.vehicle` accepts.

    Examples
    --------
    >>> m = PointMass("rpg-quad")
    >>> m == PointMass("rpg-quad"), m == Quadrotor("rpg-quad")
    (True, False)
    """

    kind: ClassVar[ModelKind]
    nx: ClassVar[int]
    nu: ClassVar[int]
    state_names: ClassVar[tuple[str, ...]]
    input_names: ClassVar[tuple[str, ...]]
    input_units: ClassVar[str]

    def __init__(self, vehicle: Vehicle | str | Mapping = "rpg-quad"):
        if type(self) is Model:
            raise RiskoptTypeError("Model is abstract: use Quadrotor or PointMass")
        self._vehicle = _as_vehicle(vehicle)

    @property
    def vehicle(self) -> Vehicle:
        """The :class:`~riskopt.trajopt.vehicles.Vehicle` whose parameters the model uses."""
        return self._vehicle

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.vehicle == self.vehicle  # type: ignore

    def __hash__(self) -> int:
        return hash((self.kind.value, self.vehicle))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.vehicle.name!r})"

    # -- the single symbolic definition ----------------------------------------------------
    def _expr(self, x: Any, u: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def f(self):
        """The continuous-time dynamics as a CasADi ``Function`` ``f(x, u) -> xdot``.

        Built once per (model, vehicle) from ``SX`` symbols and cached; call it with ``SX``,
        ``MX`` or numeric arguments, or embed it in an NLP.  Inputs and output are named
        ``x``, ``u`` and ``xdot``.

        Examples
        --------
        >>> f = PointMass("rpg-quad").f
        >>> f.name(), f.size_in(0), f.size_in(1)
        ('point_mass_rpg_quad', (6, 1), (3, 1))
        """
        return _compiled(self)

    def dynamics_sx(self):
        """Fresh ``SX`` symbols and the dynamics expression, ``(x, u, xdot)``.

        Examples
        --------
        >>> x, u, xdot = Quadrotor("crazyflie").dynamics_sx()
        >>> x.shape, u.shape, xdot.shape
        ((13, 1), (4, 1), (13, 1))
        """
        ca = _casadi()
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        return x, u, self._expr(x, u)

    def dynamics(self, x: Any, u: Any) -> Any:
        """``f(x, u)``: symbolic for CasADi arguments, an ndarray for numeric ones.

        Examples
        --------
        >>> PointMass("rpg-quad").dynamics(np.zeros(6), [0, 0, 0]).tolist()
        [0.0, 0.0, 0.0, 0.0, 0.0, -9.81]
        """
        if energy._is_casadi(x) or energy._is_casadi(u):
            return self.f(x, u)
        return self.xdot(x, u)

    def xdot(self, x: Any, u: Any) -> np.ndarray:
        """Numeric ``f(x, u)`` for one state (nx,) or many (m, nx) with inputs (m, nu).

        Examples
        --------
        >>> m = PointMass("rpg-quad")
        >>> m.xdot(np.zeros((2, 6)), [[0, 0, 9.81], [1, 0, 9.81]])[:, 3:].tolist()
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
        """
        xa = np.asarray(x, dtype=float)
        ua = np.asarray(u, dtype=float)
        single = xa.ndim == 1
        xa2 = np.atleast_2d(xa)
        ua2 = np.atleast_2d(ua)
        if xa2.shape[1] != self.nx or ua2.shape[1] != self.nu or len(xa2) != len(ua2):
            raise ValidationError("x, u", f"must have shapes (nx={self.nx},) and "
                                  f"(nu={self.nu},), or (m, {self.nx}) and (m, {self.nu})",
                                  f"shapes {xa.shape} and {ua.shape}")
        out = np.asarray(self.f(xa2.T, ua2.T), dtype=float).T
        return out[0] if single else out

    def numeric_rhs(self) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """A fast numeric ``f(x, u) -> xdot`` for simulators (about 1 µs per call).

        It evaluates the compiled :attr:`f` through private buffers, so each returned callable
        must be used by one thread at a time (get one per thread).

        Examples
        --------
        >>> rhs = Quadrotor("rpg-quad").numeric_rhs()
        >>> m = Quadrotor("rpg-quad")
        >>> bool(np.allclose(rhs(m.hover_state(), m.hover_input()), 0.0))
        True
        """
        fn = self.f
        nx, nu = self.nx, self.nu
        try:
            buf, ev = fn.buffer()
        except AttributeError:  # pragma: no cover - very old casadi
            return lambda x, u: np.asarray(fn(x, u), dtype=float).ravel()
        xa, ua, out = np.zeros(nx), np.zeros(nu), np.zeros(nx)
        buf.set_arg(0, memoryview(xa))
        buf.set_arg(1, memoryview(ua))
        buf.set_res(0, memoryview(out))

        def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
            xa[:] = x
            ua[:] = u
            ev()
            return out.copy()

        rhs._keepalive = (buf, ev)  # type: ignore[attr-defined]
        return rhs

    def rk4(self, x: Any, u: Any, dt: Any, *, steps: int = 1) -> Any:
        """Classical Runge-Kutta steps of ``x' = f(x, u)`` over ``dt`` with ``u`` held.

        Symbolic (SX/MX) in, symbolic out (for multiple shooting); numeric in, ndarray out.

        Parameters
        ----------
        x : (nx,) array or CasADi column
        u : (nu,) array or CasADi column
        dt : float or CasADi scalar
            Total step, s.
        steps : int, keyword-only
            Number of RK4 sub-steps.

        Examples
        --------
        >>> m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
        >>> x1 = m.rk4(np.zeros(6), [0, 0, 0], 1.0)     # free fall is exact under RK4
        >>> round(float(x1[2]), 6), round(float(x1[5]), 6)
        (-4.905, -9.81)
        """
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValidationError("steps", "must be an integer >= 1", steps)
        symbolic = any(energy._is_casadi(a) for a in (x, u, dt))
        if symbolic:
            f = self.f
        else:
            x = np.asarray(x, dtype=float)
            u = np.asarray(u, dtype=float)
            rhs = self.numeric_rhs()

            def f(xx: Any, uu: Any) -> np.ndarray:
                return rhs(xx, uu)
        h = dt / steps
        for _ in range(int(steps)):
            k1 = f(x, u)
            k2 = f(x + h / 2 * k1, u)
            k3 = f(x + h / 2 * k2, u)
            k4 = f(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    # -- equilibrium, limits ---------------------------------------------------------------
    def hover_state(self, position: Any = (0.0, 0.0, 0.0)) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def hover_input(self) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def path_constraints(self, x: Any, u: Any) -> tuple[Constraint, ...]:  # pragma: no cover
        raise NotImplementedError

    def power(self, u: Any, *, smoothing: float = energy.DEFAULT_SMOOTHING) -> Any:
        """Electrical power for inputs ``u`` (numpy (..., nu) or CasADi (nu, m)), W."""
        raise NotImplementedError  # pragma: no cover

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe ``{"kind": ..., "vehicle": {...}}``.

        Examples
        --------
        >>> model_from_dict(PointMass("crazyflie").to_dict()) == PointMass("crazyflie")
        True
        """
        return {"kind": self.kind.value, "vehicle": self.vehicle.to_dict()}


def _as_vehicle(value: Any) -> Vehicle:
    return vehicle(value)


@functools.lru_cache(maxsize=64)
def _compiled(model: Model):
    ca = _casadi()
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    name = f"{model.kind.value}_{model.vehicle.name}".replace("-", "_").replace(" ", "_")
    name = "".join(c for c in name if c.isalnum() or c == "_")
    return ca.Function(name, [x, u], [model._expr(x, u)], ["x", "u"], ["xdot"])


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


class PointMass(Model):
    r"""Point mass: ``x = [p, v]`` (6), ``u = f``, the mass-normalised thrust vector (m/s²).

    Dynamics: ``p' = v``, ``v' = f - [0, 0, g] - c_d v``.

    Limits (from the vehicle): ``|f|`` in ``[4 thrust_min / m, 4 thrust_max / m]``, tilt of
    ``f`` from the vertical ``<= max_tilt`` (as the smooth cone
    ``tan²(max_tilt) f_z² - f_x² - f_y² >= 0`` with ``f_z >= 0``), speed ``<= max_speed``.
    The input box of :meth:`input_bounds` is implied by these.

    Parameters
    ----------
    vehicle : Vehicle, str or Mapping, default ``"rpg-quad"``

    Examples
    --------
    >>> m = PointMass("rpg-quad")
    >>> m.hover_input().tolist()
    [0.0, 0.0, 9.81]
    >>> [c.name for c in m.path_constraints(np.zeros(6), m.hover_input())]
    ['speed_squared', 'thrust_squared', 'tilt_cone']
    """

    kind = ModelKind.POINT_MASS
    nx = 6
    nu = 3
    state_names = ("px", "py", "pz", "vx", "vy", "vz")
    input_names = ("fx", "fy", "fz")
    input_units = "m/s²"

    def _expr(self, x: Any, u: Any) -> Any:
        ca = _casadi()
        veh = self.vehicle
        v = x[3:6]
        vdot = u - ca.vertcat(0, 0, veh.gravity) - veh.drag_coefficient * v
        return ca.vertcat(v, vdot)

    def hover_state(self, position: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
        """``[position, 0, 0, 0]``.

        Examples
        --------
        >>> PointMass().hover_state([1, 2, 3]).tolist()
        [1.0, 2.0, 3.0, 0.0, 0.0, 0.0]
        """
        p = np.asarray(position, dtype=float)
        if p.shape != (3,):
            raise ValidationError("position", "must be 3 numbers (x, y, z), m", position)
        return np.concatenate([p, np.zeros(3)])

    def hover_input(self) -> np.ndarray:
        """``[0, 0, g]``, m/s².

        Examples
        --------
        >>> float(PointMass("crazyflie").hover_input()[2])
        9.81
        """
        return np.array([0.0, 0.0, self.vehicle.gravity])

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lb, ub)`` (3,) implied by the magnitude and tilt limits:
        ``|f_x|, |f_y| <= f_max sin(max_tilt)``, ``f_min cos(max_tilt) <= f_z <= f_max``.

        Examples
        --------
        >>> lb, ub = PointMass("rpg-quad").input_bounds()
        >>> round(float(ub[2]), 4), float(lb[2])
        (32.373, 0.0)
        """
        v = self.vehicle
        fmin, fmax, th = v.thrust_accel_min, v.thrust_accel_max, v.max_tilt
        h = fmax * math.sin(th)
        return np.array([-h, -h, fmin * math.cos(th)]), np.array([h, h, fmax])

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lb, ub)`` (6,): velocity components within ``±max_speed``, positions free.

        Examples
        --------
        >>> PointMass("swarmlab-quad").state_bounds()[1].tolist()
        [inf, inf, inf, 5.0, 5.0, 5.0]
        """
        ub = np.concatenate([np.full(3, np.inf), np.full(3, self.vehicle.max_speed)])
        return -ub, ub

    def path_constraints(self, x: Any, u: Any) -> tuple[Constraint, ...]:
        """``speed_squared``, ``thrust_squared`` in ``[f_min², f_max²]`` and ``tilt_cone >= 0``.

        Works for CasADi columns and numeric arrays (``x`` (6,) or (6, m), ``u`` (3,) or (3, m)).

        Examples
        --------
        >>> m = PointMass("rpg-quad")
        >>> c = m.path_constraints(np.zeros(6), [10.0, 0.0, 9.81])   # 45.5° tilt
        >>> [k.satisfied() for k in c]
        [True, True, True]
        >>> c = m.path_constraints(np.zeros(6), [20.0, 0.0, 9.81])   # 63.9° > 60.2°
        >>> c[2].satisfied()
        False
        """
        v = self.vehicle
        speed2 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5]
        f2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2]
        out = [Constraint("speed_squared", speed2, 0.0, v.max_speed ** 2),
               Constraint("thrust_squared", f2, v.thrust_accel_min ** 2, v.thrust_accel_max ** 2)]
        if v.max_tilt < math.pi / 2 - 1e-9:
            tan2 = math.tan(v.max_tilt) ** 2
            out.append(Constraint("tilt_cone", tan2 * u[2] * u[2] - u[0] * u[0] - u[1] * u[1],
                                  0.0, math.inf))
        return tuple(out)

    def power(self, u: Any, *, smoothing: float = energy.DEFAULT_SMOOTHING) -> Any:
        """Electrical power of thrust vectors ``u`` (numpy (..., 3), or CasADi (3, m)), W.

        Examples
        --------
        >>> m = PointMass("rpg-quad")
        >>> bool(abs(m.power(m.hover_input()) - energy.hover_power(m.vehicle)) < 1e-6)
        True
        """
        return energy.point_mass_power(u, self.vehicle, smoothing=smoothing)


_KINDS: dict[ModelKind, type[Model]] = {ModelKind.QUADROTOR: Quadrotor,
                                         ModelKind.POINT_MASS: PointMass}


def make_model(kind: ModelKind | str, vehicle: Any = "rpg-quad") -> Model:
    """A model by kind name (``"quadrotor"`` or ``"point-mass"``) for a vehicle.

    Examples
    --------
    >>> make_model("point_mass", "crazyflie")
    PointMass('crazyflie')
    """
    return _KINDS[ModelKind.coerce(kind, "model")](vehicle)


def model_from_dict(data: Mapping) -> Model:
    """Inverse of :meth:`Model.to_dict`.

    Examples
    --------
    >>> model_from_dict({"kind": "quadrotor", "vehicle": "rpg-quad"})
    Quadrotor('rpg-quad')
    """
    if not isinstance(data, Mapping):
        raise RiskoptTypeError(f"model must be a mapping with 'kind' and 'vehicle', got "
                               f"{type(data).__name__}")
    for key in data:
        if key not in ("kind", "vehicle"):
            raise UnknownNameError("model key", key, ["kind", "vehicle"])
    if "kind" not in data:
        raise ValidationError("model.kind", "is required ('quadrotor' or 'point-mass')")
    return make_model(data["kind"], data.get("vehicle", "rpg-quad"))
