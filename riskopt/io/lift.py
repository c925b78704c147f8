"""Lifting a point-mass trajectory to the quadrotor before it is written as a flyable file.

A point-mass plan (``model="pointmass"``) holds a thrust *acceleration* per interval and no
attitude: nothing says a quadrotor can follow it (the held thrust direction may turn by a
radian between intervals).  :func:`lift_to_quadrotor` makes the quadrotor trajectory that
flies the same position curve, by differential flatness, and :func:`~riskopt.io.export` writes
a flyable format (``plan``, ``wpl``, ``crazyflie``, ``px4``; :attr:`Writer.flyable`) of a
point-mass trajectory only through it (``lift=True``) and only when the lift passes the
quadrotor :func:`~riskopt.dynamics.verify` (default call).

The lift, step by step:

1. the flat output: the quintic spline (C⁴, so thrust and body rates are continuous) through
   the trajectory's node positions, with its velocity and acceleration at both ends (the
   start and the goal are kept as they are, at rest for a planner's output);
2. the yaw plan: a constant heading (``yaw``, rad, ENU; default 0, east);
3. :func:`~riskopt.dynamics.flatness.flat_trajectory` on
   :class:`~riskopt.dynamics.Quadrotor` of the same vehicle, at ``substeps`` nodes per
   interval of the point-mass trajectory (cubic input rule), so that the per-interval check
   of ``verify`` measures the flight and not the input interpolation.

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import PointMass, Trajectory, verify
>>> t = np.linspace(0, 2, 5)
>>> x = np.zeros((5, 6)); x[:, 0] = 3 * t; x[:, 2] = 10; x[:, 3] = 3    # east at 3 m/s
>>> model = PointMass({"preset": "crazyflie", "drag_coefficient": 0.0})
>>> pm = Trajectory(t, x, np.tile([0, 0, 9.81], (4, 1)), model)
>>> quad = lift_to_quadrotor(pm)
>>> quad.model.kind.value, quad.n, bool(verify(quad).ok)
('quadrotor', 33, True)
>>> bool(np.allclose(quad.sample(t)[:, 0:3], pm.x[:, 0:3]))
True
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from ..dynamics import ModelKind, Quadrotor, Trajectory, flat_trajectory
from ..errors import RiskoptTypeError, ValidationError

__all__ = ["lift_to_quadrotor"]


def lift_to_quadrotor(trajectory: Trajectory, *, yaw: float = 0.0,
                      substeps: int = 8) -> Trajectory:
    """The quadrotor trajectory that flies a point-mass trajectory's position curve.

    Parameters
    ----------
    trajectory : Trajectory
        Of any model; a quadrotor trajectory is returned as it is.
    yaw : float, keyword-only
        The constant heading of the lift, rad (ENU: 0 is east).
    substeps : int, keyword-only
        Nodes of the lift per interval of ``trajectory`` (>= 1).

    Returns
    -------
    Trajectory
        Of :class:`~riskopt.dynamics.Quadrotor` with the trajectory's vehicle.  Not checked
        here: pass it to :func:`~riskopt.dynamics.verify`.

    Raises
    ------
    ValidationError
        The position curve passes through free fall (zero thrust), where no attitude exists.
    """
    if not isinstance(trajectory, Trajectory):
        raise RiskoptTypeError(f"trajectory must be a Trajectory, got "
                               f"{type(trajectory).__name__}")
    if trajectory.model.kind is ModelKind.QUADROTOR:
        return trajectory
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValidationError("substeps", "must be an integer >= 1", substeps)
    t = np.asarray(trajectory.t, dtype=float)
    x = np.asarray(trajectory.x, dtype=float)
    acc = trajectory.model.xdot(x, trajectory.input_at(t))[:, 3:6]
    ends = ([(1, x[0, 3:6]), (2, acc[0])], [(1, x[-1, 3:6]), (2, acc[-1])])
    curve = make_interp_spline(t, x[:, 0:3], k=5, bc_type=ends)
    frac = np.linspace(0.0, 1.0, int(substeps) + 1)[:-1]
    nodes = np.append((t[:-1, None] + frac[None, :] * np.diff(t)[:, None]).ravel(), t[-1])
    return flat_trajectory(Quadrotor(trajectory.model.vehicle), curve, nodes, yaw=float(yaw))
