"""Trajectory optimisation (smoothing, the NLP), and the models of :mod:`riskopt.dynamics` re-exported.

Importing this package does not import CasADi: the models build their CasADi functions on
first use.

Examples
--------
>>> import riskopt.trajopt as to
>>> m = to.Quadrotor(to.vehicle("crazyflie"))
>>> m.nx, m.nu
(13, 4)
"""

from ..dynamics import (
    Battery,
    BatteryState,
    Constraint,
    FlatState,
    Model,
    ModelKind,
    PointMass,
    Quadrotor,
    Vehicle,
    battery_discharge,
    flat_state,
    flat_trajectory,
    hover_power,
    ideal_rotor_power,
    make_model,
    model_from_dict,
    point_mass_power,
    preset_names,
    quadrotor_power,
    rotor_power,
    rotor_speed,
    swarmlab_motor_power,
    vehicle,
)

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
