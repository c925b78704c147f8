r"""The point-mass model, :class:`PointMass` (conventions in :mod:`riskopt.dynamics.models`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ValidationError
from . import energy
from .model import Constraint, Model, ModelKind, _casadi

__all__ = ["PointMass"]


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
