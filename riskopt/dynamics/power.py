r"""Electrical power along a flight and the battery state it leads to (:class:`PowerModel`).

:meth:`~riskopt.dynamics.trajectory.Trajectory.battery` samples a trajectory's inputs on the
battery model's time grid and hands them to :func:`battery_along`, which turns them into
electrical power (momentum theory, or SwarmLab's rpm-power fit) and steps the battery
(:func:`~riskopt.dynamics.energy.battery_discharge`).

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import Quadrotor
>>> m = Quadrotor("swarmlab-quad")
>>> grid = np.linspace(0.0, 60.0, 6001)
>>> s = battery_along(m, grid, np.tile(m.hover_input(), (6000, 1)))
>>> round(s.final_percent, 2)
95.61
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._validation import Choice
from ..errors import RiskoptTypeError, ValidationError
from .energy import Battery, BatteryState, battery_discharge, rotor_speed, swarmlab_motor_power
from .model import Model, ModelKind
from .vehicles import _battery_from_mapping

__all__ = ["PowerModel", "battery_along"]


class PowerModel(Choice):
    """Power model for :meth:`~riskopt.dynamics.trajectory.Trajectory.battery`.

    ``momentum``: momentum theory (:mod:`riskopt.dynamics.energy`), as
    :meth:`~riskopt.dynamics.trajectory.Trajectory.energy`.
    ``swarmlab``: SwarmLab's rpm-power fit, rotor speeds from the vehicle's ``prop_constant``.
    """

    MOMENTUM = "momentum"
    SWARMLAB = "swarmlab"


def battery_along(model: Model, grid: np.ndarray, u: np.ndarray, *,
                  power: PowerModel | str = "momentum", battery: Any = None) -> BatteryState:
    """Battery state on ``grid`` when the inputs ``u`` are flown between its points.

    Parameters
    ----------
    model : Quadrotor or PointMass
    grid : ndarray, shape (m,)
        Increasing times of the battery model, s.
    u : ndarray, shape (m - 1, nu)
        Inputs held on each step (the trajectory's inputs at the steps' midpoints).
    power, battery : keyword-only
        As in :meth:`Trajectory.battery <riskopt.dynamics.trajectory.Trajectory.battery>`.

    Returns
    -------
    BatteryState
    """
    pm = PowerModel.coerce(power, "power")
    veh = model.vehicle
    if battery is None:
        bat = veh.battery
    elif isinstance(battery, Battery):
        bat = battery
    elif isinstance(battery, Mapping):
        bat = _battery_from_mapping(battery)
    else:
        raise RiskoptTypeError(f"battery must be a Battery or a mapping, got "
                               f"{type(battery).__name__}")
    if pm is PowerModel.MOMENTUM:
        pw = np.asarray(model.power(u), dtype=float)
    else:
        if veh.prop_constant is None:
            raise ValidationError("power", f"'swarmlab' needs the vehicle's prop_constant "
                                  f"(vehicle {veh.name!r} has none); use 'momentum'",
                                  pm.value)
        if model.kind is ModelKind.QUADROTOR:
            thrusts = u
        else:
            thrusts = np.repeat(veh.mass * np.linalg.norm(u, axis=1, keepdims=True) / 4, 4,
                                axis=1)
        rpm = rotor_speed(thrusts, veh.prop_constant) * 30.0 / math.pi
        pw = np.sum(swarmlab_motor_power(rpm), axis=1) + veh.board_power
    return battery_discharge(grid, pw, bat)
