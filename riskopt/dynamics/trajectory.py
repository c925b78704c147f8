r"""Trajectories of a vehicle model, their metrics, and independent feasibility verification.

A :class:`Trajectory` holds node times ``t (n,)``, states ``x (n, nx)`` and inputs ``u`` of a
model (:class:`~riskopt.dynamics.models.Quadrotor` or
:class:`~riskopt.dynamics.models.PointMass`), and says how the inputs run between the nodes:

- ``"zoh"`` (default, multiple shooting): ``u`` has shape ``(n - 1, nu)``; row ``i`` is held
  on ``[t_i, t_{i+1})`` (and at ``t_n``, the last row).
- ``"linear"`` (first-order hold): ``u`` has shape ``(n, nu)``, the values at the nodes,
  joined linearly.
- ``"cubic"``: ``u`` has shape ``(n, nu)``, joined by the not-a-knot cubic spline through
  them (scipy's ``CubicSpline``).  Trajectories from differential flatness use it: the spline
  reproduces the smooth flat inputs to ``O(h⁴)``, where a hold is only ``O(h²)`` accurate.

States between nodes (:meth:`Trajectory.sample`) are interpolated: positions by the cubic
Hermite curve through the node positions and velocities (``p' = v`` in both models), the
other states linearly, quaternions normalised after linear interpolation.

:func:`verify` (also :meth:`Trajectory.verify`) re-integrates the model from ``x0`` with the
trajectory's inputs (scipy ``solve_ivp``, DOP853, tight tolerances, one integration per
interval so the integrator never steps over a change of input), compares the states, and
checks every limit; :func:`simulate` builds a trajectory by the same integration.

This module gathers the trajectory API; the code lives in ``_trajectory`` (the class),
:mod:`~riskopt.dynamics.simulate`, :mod:`~riskopt.dynamics.verify`,
:mod:`~riskopt.dynamics.groundtrack` (exposure) and :mod:`~riskopt.dynamics.power` (battery).

Examples
--------
>>> from riskopt.dynamics import PointMass
>>> m = PointMass("rpg-quad")
>>> traj = simulate(m, m.hover_state([0, 0, 10]), [0.0, 1.0, 2.0],
...                 [[1.0, 0.0, 9.81], [-1.0, 0.0, 9.81]])
>>> traj.duration, traj.positions.shape
(2.0, (3, 3))
>>> report = traj.verify()
>>> report.ok, report.max_position_error < 1e-8
(True, True)
"""

from ._trajectory import Interpolation, Trajectory
from .power import PowerModel
from .simulate import simulate
from .verify import FeasibilityReport, Violation, verify

__all__ = [
    "Interpolation",
    "PowerModel",
    "Trajectory",
    "Violation",
    "FeasibilityReport",
    "verify",
    "simulate",
]
