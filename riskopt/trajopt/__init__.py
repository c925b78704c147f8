"""Vehicles, dynamics models, energy, differential flatness (and, later, smoothing and the NLP).

Importing this package does not import CasADi: the models build their CasADi functions on
first use.

Examples
--------
>>> import riskopt.trajopt as to
>>> m = to.Quadrotor(to.vehicle("crazyflie"))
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
from .vehicles import Vehicle, preset_names, vehicle

__all__ = [
    "Battery",
    "BatteryState",
    "Constraint",
    "FlatState",
    "Model",
    "ModelKind",
    "PointMass",
    "Quadrotor",
    "Vehicle",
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
    "swarmlab_motor_power",
    "vehicle",
]
