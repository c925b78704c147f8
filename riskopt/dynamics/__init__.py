"""Vehicles, dynamics models, energy, differential flatness, trajectories and their verification.

The layer above :mod:`riskopt.exposure` and below :mod:`riskopt.problem`: a :class:`Vehicle`
(physical parameters, :mod:`~riskopt.dynamics.vehicles`), its battery and power
(:mod:`~riskopt.dynamics.energy`), a dynamics :class:`Model` (:class:`PointMass`,
:class:`Quadrotor`, :mod:`~riskopt.dynamics.models`), a :class:`Trajectory` of a model
(:mod:`~riskopt.dynamics.trajectory`), its integration :func:`simulate` and independent
feasibility check :func:`verify`, the flat outputs (:mod:`~riskopt.dynamics.flatness`), and
the closed-loop check :func:`track` (:mod:`~riskopt.dynamics.tracking`).

Modules, bottom up (each imports only those before it): ``energy``, ``vehicles``, ``model``,
``quadrotor``, ``pointmass``, ``models``, ``curves``, ``power``, ``groundtrack``,
``polypieces`` and ``exact_risk`` (the risk along the flown curve), ``_trajectory`` (the class), ``simulate``, ``hardzones`` (does a curve touch a hard zone,
with margin: exact, on the continuous curve), ``verify``, ``trajectory`` (the trajectory API:
the class, :func:`simulate` and :func:`verify`), ``flatness``, ``tracking``.

Importing this package does not import CasADi: the models build their CasADi functions on
first use.

Examples
--------
>>> import riskopt.dynamics as dyn
>>> m = dyn.Quadrotor(dyn.vehicle("crazyflie"))
>>> m.nx, m.nu
(13, 4)
"""

from ._trajectory import Interpolation, Trajectory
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
from .hardzones import (
    HardZoneCheck,
    HardZoneHit,
    hard_zone_check,
    path_hard_zone_check,
    pieces_hard_zone_check,
)
from .models import Constraint, Model, ModelKind, PointMass, Quadrotor, make_model, model_from_dict
from .power import PowerModel, battery_along
from .simulate import simulate
from .tracking import TrackingGains, TrackingReport, track
from .vehicles import Vehicle, preset_names, vehicle
from .verify import FeasibilityReport, Violation, verify

__all__ = [
    "Battery",
    "BatteryState",
    "Constraint",
    "FeasibilityReport",
    "FlatState",
    "HardZoneCheck",
    "HardZoneHit",
    "Interpolation",
    "Model",
    "ModelKind",
    "PointMass",
    "PowerModel",
    "Quadrotor",
    "TrackingGains",
    "TrackingReport",
    "Trajectory",
    "Vehicle",
    "Violation",
    "battery_along",
    "battery_discharge",
    "flat_state",
    "flat_trajectory",
    "hard_zone_check",
    "hover_power",
    "ideal_rotor_power",
    "make_model",
    "model_from_dict",
    "path_hard_zone_check",
    "pieces_hard_zone_check",
    "point_mass_power",
    "preset_names",
    "quadrotor_power",
    "rotor_power",
    "rotor_speed",
    "simulate",
    "swarmlab_motor_power",
    "track",
    "verify",
    "vehicle",
]
