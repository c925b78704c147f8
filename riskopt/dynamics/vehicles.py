r"""Vehicle parameters, presets and the :func:`vehicle` factory.

A :class:`Vehicle` is a frozen, validated set of physical parameters in SI units.  It is the
single source of the numbers both vehicle models use: ``Quadrotor(vehicle)`` (rigid body, four
rotor thrusts) and ``PointMass(vehicle)`` (mass-normalised thrust vector), or equivalently
``vehicle.quadrotor()`` / ``vehicle.point_mass()`` (see :mod:`riskopt.dynamics.models`).

Presets
-------
Published values with their sources; the rest are riskopt's documented choices.

================  ============================  ======================  =========================
field             ``rpg-quad``                  ``crazyflie``           ``swarmlab-quad``
================  ============================  ======================  =========================
mass (kg)         0.85 [R]                      0.027 [G]               0.296 [S]
arm_length (m)    0.15 [R]                      0.0397 [G]              0.225 [S]
inertia (kg m²)   1e-3, 1e-3, 1.7e-3 [R]        2.3951e-5, ..3.2347e-5  4.856e-3, .., 8.801e-3 [S]
thrust (N/motor)  0 ... 3.3 m g / 4 = 6.879 [R] 0 ... 0.149 [G]         0 ... C k² = 1.9072 [S]
torque coeff (m)  0.05 [R]                      km/kf = 0.02513 [G]     CD/C = 0.03826 [S]
drag (1/s)        0.3 (c)                       0.206 [G]               Ax/m = 0.845 [S]
body rate xy, z   15, 0.3 [R]                   10, 3 (c)               25, 5 [S']
max tilt (rad)    1.05 [GC]                     0.698 = 40° (c)         0.698 = 40° [S]
max speed (m/s)   15 (c)                        8.33 = 30 km/h [G]      5 [S]
rotor radius (m)  0.0635 = 5 in (c)             0.02313 [G]             0.10 (c)
figure of merit   0.6 (c)                       0.4 (c, calibrated)     0.75 (c, calibrated)
efficiency        0.8 (c)                       0.32 (c, calibrated)    0.85 (c, calibrated)
board power (W)   5 (c)                         0.3 (c)                 0 [S]
prop constant     --                            kf = 2.8816e-8 [G]      2.98e-6 [S]
battery           SwarmLab scaled 4S 1.5 Ah (c) scaled 1S 0.25 Ah (c)   SwarmLab 3S 1.2 Ah [S]
================  ============================  ======================  =========================

[R] uzh-rpg/rpg_time_optimal ``quads/quad.yaml`` (Foehn et al., Science Robotics 2021);
[G] gym-pybullet-drones ``cf2x.urdf`` (Crazyflie 2.x; kf, km converted from rpm to rad/s; the
drag is its ``drag_coeff_xy`` times the four hover rotor speeds over the mass);
[S] lis-epfl/swarmlab ``param_quadcopter.m``, ``param_battery.m`` (the linear-drag
coefficient Ax = 0.25 kg/s, the yaw coefficient CD = 1.14e-7 N m s² over C_prop);
[S'] the later SwarmLab ``param_quadcopter.m`` (p_max = q_max = 25, r_max = 5 rad/s);
[GC] GCOPTER (ZJU-FAST-Lab) default tilt limit; (c) riskopt's choice:

- rpg-quad: rpg_time_optimal ships without drag (``c_d = 0`` unless ``v_max`` is set); 0.3 1/s
  is a moderate rotor drag.  15 m/s and a 5-inch propeller suit a 0.85 kg, 0.15 m-arm racer; the
  5 W board covers a flight controller and a small companion computer.
- crazyflie: body-rate limits well inside the gyro range, 40° tilt as SwarmLab's; FM x eta is
  calibrated so that hover draws about 8.6 W, i.e. 6.5 min on 0.925 Wh (the Crazyflie 2.x
  flies 6-7 min on its 250 mAh, 3.7 V battery).
- swarmlab-quad: R = 0.1 m (an 8-inch propeller fits the 0.225 m arm, and matches SwarmLab's
  propeller inertia 3.357e-5 kg m² for a 10 g blade); FM x eta is calibrated so that the
  momentum-theory hover power matches SwarmLab's rpm-power fit at hover (14.0 W) within 0.5 %.
- Battery packs other than SwarmLab's are its curve scaled by :meth:`Battery.scaled`.

A vehicle given as a mapping (problem files) takes :class:`Vehicle` field names, optionally a
``preset`` key to start from a preset; without a preset, ``mass``, ``arm_length``, ``inertia``
and ``thrust_max`` are required and the other fields take the class defaults.

Examples
--------
>>> v = vehicle("crazyflie")
>>> v.mass, v.thrust_max
(0.027, 0.149)
>>> round(v.thrust_to_weight, 2)
2.25
>>> vehicle({"preset": "rpg-quad", "mass": 1.0}).mass
1.0
>>> vehicle("crazyfly")
Traceback (most recent call last):
...
riskopt.errors.UnknownNameError: vehicle must be one of 'rpg-quad', 'crazyflie', 'swarmlab-quad', got 'crazyfly' (did you mean 'crazyflie'?)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

from .._validation import nonnegative, positive
from ..errors import InfeasibleProblemError, RiskoptTypeError, UnknownNameError, ValidationError
from .energy import AIR_DENSITY, Battery

__all__ = ["Vehicle", "vehicle", "preset_names", "GRAVITY"]

GRAVITY = 9.81
"""Standard gravity used by the presets, m/s²."""


@dataclass(frozen=True)
class Vehicle:
    """Physical parameters of a quadrotor (SI units), validated on construction.

    Parameters
    ----------
    mass : float
        kg, > 0.
    arm_length : float
        Distance from the centre of mass to each rotor, m.  The rotors sit on the diagonals of
        an X frame, so the moment arm about the body x and y axes is
        ``moment_arm = arm_length / sqrt(2)``.
    inertia : tuple of 3 floats
        Principal moments ``(Jx, Jy, Jz)``, kg m² (each > 0 and satisfying the triangle
        inequalities of a rigid body).
    thrust_max : float
        Largest thrust of one rotor, N.  The vehicle must hover: ``4 thrust_max > m g``.
    thrust_min : float
        Smallest thrust of one rotor, N, ``0 <= thrust_min < thrust_max`` and
        ``4 thrust_min < m g``.
    torque_coefficient : float
        ``c_tau``: yaw reaction torque per unit thrust, m.
    drag_coefficient : float
        ``c_d``: linear drag acceleration per unit velocity, 1/s (``v' = ... - c_d v``).
    max_body_rate_xy, max_body_rate_z : float
        Limits on ``|omega_x|, |omega_y|`` and on ``|omega_z|``, rad/s.
    max_tilt : float
        Largest angle between the thrust axis and the vertical, rad, in ``(0, pi/2]``.
    max_speed : float
        m/s.
    rotor_radius : float, optional
        m (default ``0.45 arm_length``).
    figure_of_merit, efficiency : float
        Rotor figure of merit and motor/ESC efficiency, in ``(0, 1]``.
    board_power : float
        Constant electrical power of the avionics, W.
    prop_constant : float or None
        ``C_prop`` in ``T = C_prop omega²`` (N s²/rad²), if known (for rotor speeds).
    battery : Battery or mapping
        Pack parameters for :func:`~riskopt.dynamics.energy.battery_discharge`.
    gravity : float
        m/s² (9.81).
    air_density : float
        kg/m³ (1.225).
    name : str
        A label (the preset's name, or ``"custom"``).
    source : str
        Where the numbers come from.

    Notes
    -----
    ``vehicle.quadrotor()`` and ``vehicle.point_mass()`` return ``Quadrotor(vehicle)`` and
    ``PointMass(vehicle)``; :mod:`riskopt.dynamics.models` (above this module, loaded with
    :mod:`riskopt.dynamics`) attaches them.

    Examples
    --------
    >>> v = Vehicle(mass=1.0, arm_length=0.2, inertia=(0.01, 0.01, 0.018), thrust_max=5.0)
    >>> round(v.hover_thrust, 4), round(v.moment_arm, 4), v.rotor_radius
    (2.4525, 0.1414, 0.09)
    >>> v.quadrotor().nx, v.point_mass().nu
    (13, 3)
    >>> Vehicle(mass=1.0, arm_length=0.2, inertia=(0.01, 0.01, 0.018), thrust_max=2.0)
    Traceback (most recent call last):
    ...
    riskopt.errors.InfeasibleProblemError: thrust_max must be > m g / 4 = 2.4525 N for the vehicle to hover, got 2.0
    """

    mass: float
    arm_length: float
    inertia: tuple
    thrust_max: float
    thrust_min: float = 0.0
    torque_coefficient: float = 0.025
    drag_coefficient: float = 0.3
    max_body_rate_xy: float = 10.0
    max_body_rate_z: float = 3.0
    max_tilt: float = math.radians(60.0)
    max_speed: float = 10.0
    rotor_radius: float | None = None
    figure_of_merit: float = 0.6
    efficiency: float = 0.8
    board_power: float = 0.0
    prop_constant: float | None = None
    battery: Battery = field(default_factory=Battery)
    gravity: float = GRAVITY
    air_density: float = AIR_DENSITY
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("mass", "arm_length", "thrust_max", "torque_coefficient",
                     "max_body_rate_xy", "max_body_rate_z", "max_tilt", "max_speed",
                     "figure_of_merit", "efficiency", "gravity", "air_density"):
            set_(self, name, positive(getattr(self, name), name))
        for name in ("thrust_min", "drag_coefficient", "board_power"):
            set_(self, name, nonnegative(getattr(self, name), name))
        try:
            inertia = tuple(self.inertia)
        except TypeError:
            inertia = ()
        if len(inertia) != 3:
            raise ValidationError("inertia", "must be 3 principal moments (Jx, Jy, Jz), kg m²",
                                  self.inertia)
        inertia = tuple(positive(j, f"inertia[{i}]") for i, j in enumerate(inertia))
        jx, jy, jz = inertia
        for a, b, c, label in ((jx, jy, jz, "Jz"), (jy, jz, jx, "Jx"), (jz, jx, jy, "Jy")):
            if c > (a + b) * (1 + 1e-12):
                raise ValidationError("inertia", f"must satisfy the triangle inequalities of a "
                                      f"rigid body ({label} <= sum of the other two)", inertia)
        set_(self, "inertia", inertia)
        if self.rotor_radius is None:
            set_(self, "rotor_radius", 0.45 * self.arm_length)
        else:
            set_(self, "rotor_radius", positive(self.rotor_radius, "rotor_radius"))
        for name in ("figure_of_merit", "efficiency"):
            if getattr(self, name) > 1.0:
                raise ValidationError(name, "must be in (0, 1]", getattr(self, name))
        if self.max_tilt > math.pi / 2 + 1e-12:
            raise ValidationError("max_tilt", "must be in (0, pi/2] rad", self.max_tilt)
        if self.prop_constant is not None:
            set_(self, "prop_constant", positive(self.prop_constant, "prop_constant"))
        if isinstance(self.battery, Mapping):
            set_(self, "battery", _battery_from_mapping(self.battery))
        elif not isinstance(self.battery, Battery):
            raise RiskoptTypeError(f"battery must be a Battery or a mapping, got "
                                   f"{type(self.battery).__name__}")
        if not isinstance(self.name, str) or not isinstance(self.source, str):
            raise RiskoptTypeError("name and source must be strings")
        if not self.thrust_max > self.thrust_min:
            raise ValidationError("thrust_max", f"must be > thrust_min = {self.thrust_min} N",
                                  self.thrust_max)
        weight = self.mass * self.gravity
        if not 4.0 * self.thrust_max > weight:
            raise InfeasibleProblemError("thrust_max", f"must be > m g / 4 = {weight / 4:.5g} N "
                                         "for the vehicle to hover", self.thrust_max)
        if not 4.0 * self.thrust_min < weight:
            raise InfeasibleProblemError("thrust_min", f"must be < m g / 4 = {weight / 4:.5g} N "
                                         "for the vehicle to hover", self.thrust_min)

    # -- derived quantities -------------------------------------------------------------
    @property
    def weight(self) -> float:
        """``m g``, N."""
        return self.mass * self.gravity

    @property
    def hover_thrust(self) -> float:
        """Thrust of each rotor in hover, ``m g / 4``, N."""
        return self.weight / 4.0

    @property
    def thrust_to_weight(self) -> float:
        """``4 thrust_max / (m g)``."""
        return 4.0 * self.thrust_max / self.weight

    @property
    def moment_arm(self) -> float:
        """Lever arm of each rotor about the body x and y axes, ``arm_length / sqrt(2)``, m."""
        return self.arm_length / math.sqrt(2.0)

    @property
    def thrust_accel_min(self) -> float:
        """Smallest mass-normalised collective thrust, ``4 thrust_min / m``, m/s²."""
        return 4.0 * self.thrust_min / self.mass

    @property
    def thrust_accel_max(self) -> float:
        """Largest mass-normalised collective thrust, ``4 thrust_max / m``, m/s²."""
        return 4.0 * self.thrust_max / self.mass

    # -- conversions --------------------------------------------------------------------
    def replace(self, **changes: Any) -> Vehicle:
        """A validated copy with some fields changed.

        Examples
        --------
        >>> vehicle("rpg-quad").replace(drag_coefficient=0.0).drag_coefficient
        0.0
        """
        bad = [k for k in changes if k not in _FIELD_NAMES]
        if bad:
            raise UnknownNameError("vehicle key", bad[0], _FIELD_NAMES)
        if "name" not in changes:
            changes["name"] = self.name if self.name.endswith("(modified)") or \
                self.name == "custom" else f"{self.name} (modified)"
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping of every field (``vehicle(v.to_dict()) == v``).

        Examples
        --------
        >>> d = vehicle("swarmlab-quad").to_dict()
        >>> d["mass"], d["inertia"]
        (0.296, [0.004856, 0.004856, 0.008801])
        >>> vehicle(d) == vehicle("swarmlab-quad")
        True
        """
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "inertia":
                value = list(value)
            elif f.name == "battery":
                value = value.to_dict()
            out[f.name] = value
        return out


_FIELD_NAMES = tuple(f.name for f in fields(Vehicle))
_REQUIRED = ("mass", "arm_length", "inertia", "thrust_max")


def _battery_from_mapping(mapping: Mapping) -> Battery:
    valid = [f.name for f in fields(Battery)]
    for key in mapping:
        if key not in valid:
            raise UnknownNameError("battery key", key, valid)
    try:
        return Battery(**dict(mapping))
    except ValidationError as exc:
        raise exc.prefixed("battery") from None


def _kf_rad(kf_rpm: float) -> float:
    """N/rpm² -> N s²/rad²."""
    return kf_rpm * (30.0 / math.pi) ** 2


def _presets() -> dict[str, Vehicle]:
    g = GRAVITY
    rpg = Vehicle(
        name="rpg-quad", mass=0.85, arm_length=0.15, inertia=(1e-3, 1e-3, 1.7e-3),
        thrust_min=0.0, thrust_max=3.3 * g * 0.85 / 4, torque_coefficient=0.05,
        drag_coefficient=0.3, max_body_rate_xy=15.0, max_body_rate_z=0.3, max_tilt=1.05,
        max_speed=15.0, rotor_radius=0.0635, figure_of_merit=0.6, efficiency=0.8,
        board_power=5.0, prop_constant=None,
        battery=Battery().scaled(voltage_factor=4.0 / 3.0, capacity=1.5),
        source="uzh-rpg/rpg_time_optimal quads/quad.yaml (mass, arm, inertia, TWR 3.3, body "
               "rates, torque coefficient); GCOPTER tilt 1.05 rad; drag, speed, rotor, "
               "efficiencies, board power and battery: riskopt choices")
    kf = 3.16e-10  # N/rpm², cf2x.urdf
    m_cf = 0.027
    omega_hover = math.sqrt(m_cf * g / (4 * _kf_rad(kf)))
    cf = Vehicle(
        name="crazyflie", mass=m_cf, arm_length=0.0397, inertia=(2.3951e-5, 2.3951e-5, 3.2347e-5),
        thrust_min=0.0, thrust_max=0.149, torque_coefficient=7.94e-12 / kf,
        drag_coefficient=round(9.1785e-7 * 4 * omega_hover / m_cf, 4),
        max_body_rate_xy=10.0, max_body_rate_z=3.0, max_tilt=math.radians(40.0),
        max_speed=30.0 / 3.6, rotor_radius=2.31348e-2, figure_of_merit=0.4, efficiency=0.32,
        board_power=0.3, prop_constant=_kf_rad(kf),
        battery=Battery().scaled(voltage_factor=1.0 / 3.0, capacity=0.25),
        source="gym-pybullet-drones cf2x.urdf (mass, arm, inertia, TWR 2.25, kf, km, drag, "
               "propeller radius, 30 km/h); body rates, tilt, efficiencies (calibrated to 6.5 "
               "min on 0.925 Wh), board power and battery: riskopt choices")
    sl = Vehicle(
        name="swarmlab-quad", mass=0.296, arm_length=0.225,
        inertia=(4.856e-3, 4.856e-3, 8.801e-3), thrust_min=0.0, thrust_max=2.98e-6 * 800.0 ** 2,
        torque_coefficient=1.14e-7 / 2.98e-6, drag_coefficient=round(0.25 / 0.296, 4),
        max_body_rate_xy=25.0, max_body_rate_z=5.0, max_tilt=math.radians(40.0),
        max_speed=5.0, rotor_radius=0.10, figure_of_merit=0.75, efficiency=0.85,
        board_power=0.0, prop_constant=2.98e-6, battery=Battery(),
        source="lis-epfl/swarmlab param_quadcopter.m and param_battery.m (mass, inertia, arm, "
               "k_omega = 800 rad/s, C_prop = 2.98e-6, CD, Ax, tilt 40 deg, v_max 5 m/s, "
               "battery); rotor radius and efficiencies (calibrated to SwarmLab's rpm-power "
               "fit at hover): riskopt choices")
    return {v.name: v for v in (rpg, cf, sl)}


PRESETS: dict[str, Vehicle] = _presets()


def preset_names() -> tuple[str, ...]:
    """Names accepted by :func:`vehicle`.

    Examples
    --------
    >>> preset_names()
    ('rpg-quad', 'crazyflie', 'swarmlab-quad')
    """
    return tuple(PRESETS)


def vehicle(name_or_mapping: Any = "rpg-quad") -> Vehicle:
    """A :class:`Vehicle` from a preset name, a mapping of parameters, or a Vehicle.

    Parameters
    ----------
    name_or_mapping : str, Mapping or Vehicle, default ``"rpg-quad"``
        A preset name (case-insensitive, ``_`` or ``-``); a mapping of :class:`Vehicle` field
        names, optionally with ``preset`` (start from that preset and override); or a Vehicle
        (returned as is).

    Returns
    -------
    Vehicle

    Raises
    ------
    UnknownNameError
        An unknown preset name or mapping key (the valid ones are listed).
    ValidationError, InfeasibleProblemError
        An invalid parameter, or a vehicle that cannot hover.

    Examples
    --------
    >>> vehicle("SwarmLab_Quad").name
    'swarmlab-quad'
    >>> v = vehicle({"mass": 0.5, "arm_length": 0.1, "inertia": [2e-3, 2e-3, 3e-3],
    ...              "thrust_max": 3.0})
    >>> v.name, v.thrust_min
    ('custom', 0.0)
    >>> vehicle({"preset": "rpg-quad", "masss": 1})
    Traceback (most recent call last):
    ...
    riskopt.errors.UnknownNameError: vehicle key must be one of 'preset', 'mass', 'arm_length', 'inertia', 'thrust_max', 'thrust_min', 'torque_coefficient', 'drag_coefficient', 'max_body_rate_xy', 'max_body_rate_z', 'max_tilt', 'max_speed', 'rotor_radius', 'figure_of_merit', 'efficiency', 'board_power', 'prop_constant', 'battery', 'gravity', 'air_density', 'name', 'source', got 'masss' (did you mean 'mass'?)
    >>> vehicle({"preset": "rpg-quad", "mass": -1})
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: vehicle.mass must be > 0, got -1.0
    """
    if isinstance(name_or_mapping, Vehicle):
        return name_or_mapping
    if isinstance(name_or_mapping, str):
        key = name_or_mapping.strip().lower().replace("_", "-")
        if key not in PRESETS:
            raise UnknownNameError("vehicle", name_or_mapping, list(PRESETS))
        return PRESETS[key]
    if isinstance(name_or_mapping, Mapping):
        data = dict(name_or_mapping)
        valid = ("preset",) + _FIELD_NAMES
        for key in data:
            if key not in valid:
                raise UnknownNameError("vehicle key", key, valid)
        preset = data.pop("preset", None)
        if preset is not None:
            base = vehicle(preset).to_dict()
            if data and "name" not in data:
                base["name"] = f"{base['name']} (modified)"
            base.update(data)
            data = base
        else:
            missing = [k for k in _REQUIRED if k not in data]
            if missing:
                raise ValidationError(f"vehicle.{missing[0]}", "is required when no preset is "
                                      f"given (required: {', '.join(_REQUIRED)}; or give "
                                      f"'preset': one of {', '.join(PRESETS)})")
        try:
            return Vehicle(**data)
        except ValidationError as exc:
            raise exc.prefixed("vehicle") from None
    raise RiskoptTypeError(f"vehicle must be a preset name ({', '.join(PRESETS)}), a mapping of "
                           f"parameters or a Vehicle, got {type(name_or_mapping).__name__}")
