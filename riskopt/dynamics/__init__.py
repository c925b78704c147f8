"""Vehicles, dynamics models, energy, differential flatness, trajectories and their verification.

The layer above :mod:`riskopt.exposure` and below :mod:`riskopt.problem`: a :class:`Vehicle`
(physical parameters, :mod:`~riskopt.dynamics.vehicles`), its battery and power
(:mod:`~riskopt.dynamics.energy`), a dynamics :class:`Model` (:class:`PointMass`,
:class:`Quadrotor`, :mod:`~riskopt.dynamics.models`), the flat outputs
(:mod:`~riskopt.dynamics.flatness`), and a :class:`Trajectory` of a model with its independent
feasibility check :func:`verify` (:mod:`~riskopt.dynamics.trajectory`).

Importing this package does not import CasADi: the models build their CasADi functions on
first use.

Examples
--------
>>> import riskopt.dynamics as dyn
>>> m = dyn.Quadrotor(dyn.vehicle("crazyflie"))
>>> m.nx, m.nu
(13, 4)
"""

from .energy import (
    Battery,
    BatteryState,
    battery_discharge,
    hover_power,
    ideal_rotor_power,
    point_mass_power,
    quadrotor_power,
    rotor_power,
    rotor_speed,
    swarmlab_motor_power,
)
from .flatness import FlatState, flat_state, flat_trajectory
from .models import Constraint, Model, ModelKind, PointMass, Quadrotor, make_model, model_from_dict
from .trajectory import (
    FeasibilityReport,
    Interpolation,
    PowerModel,
    Trajectory,
    Violation,
    simulate,
    verify,
)
from .vehicles import Vehicle, preset_names, vehicle

__all__ = [
    "Battery",
    "BatteryState",
    "Constraint",
    "FeasibilityReport",
    "FlatState",
    "Interpolation",
    "Model",
    "ModelKind",
    "PointMass",
    "PowerModel",
    "Quadrotor",
    "Trajectory",
    "Vehicle",
    "Violation",
    "battery_discharge",
    "flat_state",
    "flat_trajectory",
    "hover_power",
    "ideal_rotor_power",
    "make_model",
    "model_from_dict",
    "point_mass_power",
    "preset_names",
    "quadrotor_power",
    "rotor_power",
    "rotor_speed",
    "simulate",
    "swarmlab_motor_power",
    "verify",
    "vehicle",
]
