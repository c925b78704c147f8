r"""Power, energy and battery models.

Two independent pieces:

**Momentum-theory rotor power** (e.g. Leishman, *Principles of Helicopter Aerodynamics*).  The ideal (induced) power of a rotor of radius
``R`` producing thrust ``T`` in hover is ``P_i = T^{3/2} / sqrt(2 rho A)``, ``A = pi R²``.  The
electrical power drawn is ``P_i / (FM * eta)`` with the rotor's figure of merit ``FM`` and the
motor/ESC efficiency ``eta``; the vehicle adds a constant ``board_power`` (avionics, computer).
riskopt applies this hover formula at every instant (forward-flight relief of the induced power
is ignored, which over-estimates the power of fast cruise: a conservative choice).

The expression is written with ``(T² + eps²)^{3/4}`` instead of ``T^{3/2}``: it equals
``|T|^{3/2}`` for ``eps = 0``, is smooth everywhere for ``eps > 0`` (the NLP needs a twice
differentiable objective that does not produce NaN if an iterate steps below ``T = 0``), and
differs from ``T^{3/2}`` by a relative ``0.75 eps²/T²`` (for the default ``eps = 1e-6`` N:
2e-10 at the Crazyflie's hover thrust of 0.066 N, 2e-13 at 2 N).  Every power function
accepts numpy arrays *and* CasADi ``SX``/``MX`` symbols, without importing CasADi unless it is
given one.

**The SwarmLab battery** (Soria, Schiano, Floreano, IROS 2020; lis-epfl/swarmlab
``Drone.update_battery`` and ``param_battery.m``), stepped with a fixed time step ``dt`` (SwarmLab's is 0.01 s):

1. ``i_k = P_k / V_{k}`` (current from the total electrical power and the last voltage);
2. ``i_f = mean`` of the last ``current_window`` (5) currents; the window starts filled with
   zeros, as in SwarmLab (``Drone.i = zeros(5, 1)``), so the first steps under-count;
3. ``Q_{k+1} = Q_k + i_f dt / 3600`` (Ah), ``Q_0 = 0.034`` Ah;
4. ``V_{k+1} = e0 + e1 (Q/Qf) + e2 (Q/Qf)² - R i_f - A exp(-B (Qf - Q))``, ``V_0 = 12.59`` V.

The battery percentage riskopt reports is the state of charge ``100 (1 - Q / Qf)`` (SwarmLab
itself reports none; the paper's companion plots a linear ``0.034 t`` "%" curve instead).

SwarmLab computes the motor power from the motor speed with its own fitted polynomial
(:func:`swarmlab_motor_power`); :func:`rotor_speed` converts thrust to speed through the
propeller constant ``T = C_prop omega²``.

Examples
--------
>>> from riskopt.dynamics.vehicles import vehicle
>>> round(hover_power(vehicle("swarmlab-quad")), 2)      # W, momentum theory
13.99
>>> rpm = rotor_speed(0.296 * 9.81 / 4, 2.98e-6) * 30 / 3.141592653589793
>>> round(4 * swarmlab_motor_power(rpm), 2)                 # W, SwarmLab's polynomial
14.03
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from .._validation import as_float, nonnegative, positive
from ..errors import RiskoptTypeError, ValidationError

__all__ = [
    "AIR_DENSITY",
    "SWARMLAB_RPM_POWER",
    "Battery",
    "BatteryState",
    "battery_discharge",
    "hover_power",
    "ideal_rotor_power",
    "point_mass_power",
    "quadrotor_power",
    "rotor_power",
    "rotor_speed",
    "swarmlab_motor_power",
]

AIR_DENSITY = 1.225
"""Sea-level standard air density, kg/m³."""

SWARMLAB_RPM_POWER = (0.73, 1.31e-7, 4.03e-15, -1.22e-23, 1.65e-31)
"""SwarmLab's motor power fit ``p0 (p1 rpm² + p2 rpm⁴ + p3 rpm⁶ + p4 rpm⁸)`` W (param_battery.m)."""

DEFAULT_SMOOTHING = 1e-6
"""Default ``eps`` (N) of the smooth ``(T² + eps²)^{3/4}`` form of ``T^{3/2}``."""


def _is_casadi(value: Any) -> bool:
    return type(value).__module__.split(".")[0] == "casadi"


def _numeric(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{name} must be a number, an array or a CasADi symbol, "
                               f"got {value!r}") from exc
    return arr


def _finish(arr: np.ndarray) -> Any:
    return float(arr) if np.ndim(arr) == 0 else arr


def ideal_rotor_power(thrust: Any, rotor_radius: float, *, air_density: float = AIR_DENSITY,
                      smoothing: float = 0.0) -> Any:
    """Ideal (momentum-theory) hover power of one rotor, ``T^{3/2} / sqrt(2 rho pi R²)``.

    Parameters
    ----------
    thrust : float, ndarray or CasADi SX/MX
        Rotor thrust, N (elementwise).
    rotor_radius : float
        Rotor radius ``R``, m.
    air_density : float, keyword-only
        ``rho``, kg/m³ (default 1.225).
    smoothing : float, keyword-only
        ``eps`` of the smooth form ``(T² + eps²)^{3/4}``, N (0: exactly ``|T|^{3/2}``).

    Returns
    -------
    float, ndarray or CasADi expression
        Power, W, same shape as ``thrust``.

    Examples
    --------
    >>> round(ideal_rotor_power(1.0, 0.1), 6)            # 1 / sqrt(2 * 1.225 * pi * 0.01)
    3.604475
    >>> ideal_rotor_power([0.0, 4.0], 0.1).round(4).tolist()
    [0.0, 28.8358]
    """
    r = positive(rotor_radius, "rotor_radius")
    rho = positive(air_density, "air_density")
    eps = nonnegative(smoothing, "smoothing")
    k = 1.0 / math.sqrt(2.0 * rho * math.pi * r * r)
    if _is_casadi(thrust):
        return k * (thrust * thrust + eps * eps) ** 0.75
    t = _numeric(thrust, "thrust")
    return _finish(k * (t * t + eps * eps) ** 0.75)


def rotor_power(thrust: Any, vehicle: Any, *, smoothing: float = DEFAULT_SMOOTHING) -> Any:
    """Electrical power of one rotor: ideal power over ``figure_of_merit * efficiency``.

    Parameters
    ----------
    thrust : float, ndarray or CasADi SX/MX
        Rotor thrust, N (elementwise).
    vehicle : Vehicle
        Supplies ``rotor_radius``, ``figure_of_merit``, ``efficiency``, ``air_density``.
    smoothing : float, keyword-only
        ``eps`` (N) of the smooth ``(T² + eps²)^{3/4}`` form.

    Returns
    -------
    float, ndarray or CasADi expression
        Power, W (board power not included).

    Examples
    --------
    >>> from riskopt.dynamics.vehicles import vehicle
    >>> v = vehicle("rpg-quad")
    >>> p = rotor_power(v.mass * v.gravity / 4, v)
    >>> round(p, 2)
    35.59
    """
    ideal = ideal_rotor_power(thrust, vehicle.rotor_radius, air_density=vehicle.air_density,
                              smoothing=smoothing)
    return ideal / (vehicle.figure_of_merit * vehicle.efficiency)


def quadrotor_power(thrusts: Any, vehicle: Any, *, smoothing: float = DEFAULT_SMOOTHING) -> Any:
    """Total electrical power of a quadrotor: four rotors plus the board.

    Parameters
    ----------
    thrusts : array_like (..., 4) or CasADi SX/MX of shape (4, m)
        Rotor thrusts, N.  Numpy: the last axis holds the four rotors.  CasADi: the rows do
        (a (4, 1) column gives a scalar expression).
    vehicle : Vehicle
    smoothing : float, keyword-only
        See :func:`rotor_power`.

    Returns
    -------
    float, ndarray (...) or CasADi expression (1, m)
        Power, W.

    Examples
    --------
    >>> from riskopt.dynamics.vehicles import vehicle
    >>> v = vehicle("crazyflie")
    >>> round(quadrotor_power([v.mass * v.gravity / 4] * 4, v), 2)   # = hover_power(v)
    8.6
    """
    if _is_casadi(thrusts):
        import casadi

        if thrusts.shape[0] != 4:
            raise ValidationError("thrusts", "must have 4 rows (one per rotor)",
                                  f"shape {thrusts.shape}")
        return casadi.sum1(rotor_power(thrusts, vehicle, smoothing=smoothing)) \
            + vehicle.board_power
    t = _numeric(thrusts, "thrusts")
    if t.ndim == 0 or t.shape[-1] != 4:
        raise ValidationError("thrusts", "must have shape (..., 4)", f"shape {t.shape}")
    return _finish(np.sum(rotor_power(t, vehicle, smoothing=smoothing), axis=-1)
                   + vehicle.board_power)


def point_mass_power(thrust_accel: Any, vehicle: Any, *,
                     smoothing: float = DEFAULT_SMOOTHING) -> Any:
    """Electrical power of the point-mass model: its collective thrust shared by four rotors.

    The collective thrust is ``m |f|`` for the mass-normalised thrust vector ``f``; each of the
    four rotors carries a quarter of it (the point mass has no attitude dynamics).

    Parameters
    ----------
    thrust_accel : array_like (..., 3) or CasADi SX/MX of shape (3, m)
        Mass-normalised thrust vector ``f``, m/s².
    vehicle : Vehicle
    smoothing : float, keyword-only
        See :func:`rotor_power` (no square root of ``|f|`` is taken: ``T² = m² f·f / 16``).

    Returns
    -------
    float, ndarray (...) or CasADi expression (1, m)
        Power, W.

    Examples
    --------
    >>> from riskopt.dynamics.vehicles import vehicle
    >>> v = vehicle("rpg-quad")
    >>> bool(abs(point_mass_power([0, 0, v.gravity], v) - hover_power(v)) < 1e-9)
    True
    """
    m = vehicle.mass
    k = 1.0 / (math.sqrt(2.0 * vehicle.air_density * math.pi * vehicle.rotor_radius ** 2)
               * vehicle.figure_of_merit * vehicle.efficiency)
    eps = nonnegative(smoothing, "smoothing")
    if _is_casadi(thrust_accel):
        import casadi

        if thrust_accel.shape[0] != 3:
            raise ValidationError("thrust_accel", "must have 3 rows", f"shape {thrust_accel.shape}")
        t2 = (m * m / 16.0) * casadi.sum1(thrust_accel * thrust_accel)
        return 4.0 * k * (t2 + eps * eps) ** 0.75 + vehicle.board_power
    f = _numeric(thrust_accel, "thrust_accel")
    if f.ndim == 0 or f.shape[-1] != 3:
        raise ValidationError("thrust_accel", "must have shape (..., 3)", f"shape {f.shape}")
    t2 = (m * m / 16.0) * np.sum(f * f, axis=-1)
    return _finish(4.0 * k * (t2 + eps * eps) ** 0.75 + vehicle.board_power)


def hover_power(vehicle: Any) -> float:
    """Electrical power in hover, W: ``4 P(m g / 4) + board_power`` (no smoothing).

    Examples
    --------
    >>> from riskopt.dynamics.vehicles import vehicle
    >>> round(hover_power(vehicle("rpg-quad")), 1)
    147.4
    """
    t = vehicle.mass * vehicle.gravity / 4.0
    return float(4.0 * rotor_power(t, vehicle, smoothing=0.0) + vehicle.board_power)


def rotor_speed(thrust: Any, prop_constant: float) -> Any:
    """Rotor angular speed from thrust, ``omega = sqrt(T / C_prop)``, rad/s.

    Parameters
    ----------
    thrust : float or array_like
        N (negative values are clipped to 0).
    prop_constant : float
        ``C_prop`` in ``T = C_prop omega²``, N s²/rad².

    Examples
    --------
    >>> round(rotor_speed(1.9072, 2.98e-6), 3)     # SwarmLab's full throttle: k_omega = 800
    800.0
    """
    c = positive(prop_constant, "prop_constant")
    t = np.clip(_numeric(thrust, "thrust"), 0.0, None)
    return _finish(np.sqrt(t / c))


def swarmlab_motor_power(rpm: Any, coefficients: tuple = SWARMLAB_RPM_POWER) -> Any:
    """SwarmLab's motor power fit, ``p0 (p1 rpm² + p2 rpm⁴ + p3 rpm⁶ + p4 rpm⁸)``, W per motor.

    Parameters
    ----------
    rpm : float or array_like
        Motor speed, revolutions per minute.
    coefficients : tuple of 5 floats
        ``(p0, p1, p2, p3, p4)``; default SwarmLab's ``param_battery.m``.

    Examples
    --------
    >>> round(swarmlab_motor_power(4000.0), 4)
    2.2546
    """
    p0, p1, p2, p3, p4 = (float(c) for c in coefficients)
    r2 = _numeric(rpm, "rpm") ** 2
    return _finish(p0 * r2 * (p1 + r2 * (p2 + r2 * (p3 + r2 * p4))))


@dataclass(frozen=True)
class Battery:
    """Parameters of the SwarmLab battery model (defaults: SwarmLab's 3S, 1.2 Ah pack).

    Parameters
    ----------
    capacity : float
        ``Qf``, Ah (1.20).
    initial_charge_used : float
        ``Q0``, Ah, charge already used at the start (0.034).
    initial_voltage : float
        ``V0``, V (12.59).
    voltage_coefficients : tuple of 3 floats
        ``(e0, e1, e2)``, V, of ``e0 + e1 (Q/Qf) + e2 (Q/Qf)²`` ((12.69, -3.14, 1.58)).
    exp_amplitude : float
        ``A``, V, of the end-of-charge drop ``A exp(-B (Qf - Q))`` (1.53).
    exp_rate : float
        ``B``, 1/Ah (29.89).
    internal_resistance : float
        ``R``, ohm (0.061).
    current_window : int
        Length of the moving average on the current, samples (5).

    Examples
    --------
    >>> b = Battery()
    >>> b.capacity, b.initial_voltage
    (1.2, 12.59)
    >>> one_cell = b.scaled(voltage_factor=1 / 3, capacity=0.25)
    >>> round(one_cell.initial_voltage, 3), one_cell.capacity
    (4.197, 0.25)
    """

    capacity: float = 1.20
    initial_charge_used: float = 0.034
    initial_voltage: float = 12.59
    voltage_coefficients: tuple = (12.69, -3.14, 1.58)
    exp_amplitude: float = 1.53
    exp_rate: float = 29.89
    internal_resistance: float = 0.061
    current_window: int = 5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "capacity", positive(self.capacity, "capacity"))
        set_(self, "initial_charge_used",
             nonnegative(self.initial_charge_used, "initial_charge_used"))
        if self.initial_charge_used >= self.capacity:
            raise ValidationError("initial_charge_used", f"must be < capacity = {self.capacity} Ah",
                                  self.initial_charge_used)
        set_(self, "initial_voltage", positive(self.initial_voltage, "initial_voltage"))
        try:
            coeffs = tuple(self.voltage_coefficients)
        except TypeError:
            coeffs = ()
        if len(coeffs) != 3:
            raise ValidationError("voltage_coefficients", "must be 3 numbers (e0, e1, e2), V",
                                  self.voltage_coefficients)
        set_(self, "voltage_coefficients",
             tuple(as_float(c, f"voltage_coefficients[{i}]") for i, c in enumerate(coeffs)))
        set_(self, "exp_amplitude", nonnegative(self.exp_amplitude, "exp_amplitude"))
        set_(self, "exp_rate", nonnegative(self.exp_rate, "exp_rate"))
        set_(self, "internal_resistance",
             nonnegative(self.internal_resistance, "internal_resistance"))
        w = self.current_window
        if isinstance(w, bool) or not isinstance(w, (int, np.integer)) or w < 1:
            raise ValidationError("current_window", "must be an integer >= 1", w)
        set_(self, "current_window", int(w))

    def scaled(self, *, voltage_factor: float, capacity: float) -> Battery:
        """The same chemistry for another pack: voltages times ``voltage_factor`` (cells ratio),
        charges scaled to ``capacity`` (Ah), ``B`` and the resistance rescaled to match.

        Examples
        --------
        >>> Battery().scaled(voltage_factor=4 / 3, capacity=1.5).capacity
        1.5
        """
        f = positive(voltage_factor, "voltage_factor")
        c = positive(capacity, "capacity")
        k = c / self.capacity
        return Battery(capacity=c, initial_charge_used=self.initial_charge_used * k,
                       initial_voltage=self.initial_voltage * f,
                       voltage_coefficients=tuple(e * f for e in self.voltage_coefficients),
                       exp_amplitude=self.exp_amplitude * f, exp_rate=self.exp_rate / k,
                       internal_resistance=self.internal_resistance * f / k,
                       current_window=self.current_window)

    def voltage(self, charge_used: Any, current: Any) -> Any:
        """Terminal voltage ``e0 + e1 q + e2 q² - R i - A exp(-B (Qf - Q))``, ``q = Q / Qf``, V.

        Examples
        --------
        >>> round(Battery().voltage(0.034, 0.0), 4)
        12.6023
        """
        e0, e1, e2 = self.voltage_coefficients
        q_used = _numeric(charge_used, "charge_used")
        q = q_used / self.capacity
        out = (e0 + e1 * q + e2 * q * q - self.internal_resistance * _numeric(current, "current")
               - self.exp_amplitude * np.exp(-self.exp_rate * (self.capacity - q_used)))
        return _finish(out)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping of the parameters.

        Examples
        --------
        >>> Battery().to_dict()["capacity"]
        1.2
        """
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["voltage_coefficients"] = list(self.voltage_coefficients)
        return out


@dataclass(frozen=True, eq=False)
class BatteryState:
    """Battery history along a flight (arrays of shape (n,)).

    Attributes
    ----------
    t : ndarray
        Times, s.
    power : ndarray
        Electrical power drawn on ``[t_k, t_{k+1})``, W (the last entry repeats the previous).
    current : ndarray
        Filtered current, A (0 at the start).
    voltage : ndarray
        Terminal voltage, V.
    charge_used : ndarray
        Charge used since the pack was full, Ah.
    percent : ndarray
        State of charge ``100 (1 - charge_used / capacity)``, %.
    battery : Battery

    Examples
    --------
    >>> s = battery_discharge([0.0, 1.0, 2.0], [10.0, 10.0])
    >>> s.percent.shape, round(s.final_percent, 3)
    ((3,), 97.156)
    """

    t: np.ndarray
    power: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    charge_used: np.ndarray
    percent: np.ndarray
    battery: Battery = field(default_factory=Battery)

    @property
    def final_percent(self) -> float:
        """State of charge at the end, %."""
        return float(self.percent[-1])

    @property
    def depleted(self) -> bool:
        """Whether the charge used reached the capacity."""
        return bool(self.percent[-1] <= 0.0)


def battery_discharge(t: Any, power: Any, battery: Battery | None = None) -> BatteryState:
    """Step the SwarmLab battery model along a power history.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times, s (SwarmLab uses a uniform 0.01 s step).
    power : array_like, shape (n - 1,)
        Total electrical power on each step ``[t_k, t_{k+1})``, W.
    battery : Battery, optional
        Default :class:`Battery` (SwarmLab's pack).

    Returns
    -------
    BatteryState

    Examples
    --------
    One 0.01 s step at 20 W from SwarmLab's initial state (the five-sample window holds one
    current and four zeros):

    >>> s = battery_discharge([0.0, 0.01], [20.0])
    >>> i = 20.0 / 12.59 / 5
    >>> bool(abs(s.charge_used[1] - (0.034 + i * 0.01 / 3600)) < 1e-15)
    True
    >>> round(float(s.voltage[1]), 6)              # V = V(Q1) - R i
    12.582919
    """
    bat = Battery() if battery is None else battery
    if not isinstance(bat, Battery):
        raise RiskoptTypeError(f"battery must be a Battery, got {type(bat).__name__}")
    tt = _numeric(t, "t").ravel()
    pw = _numeric(power, "power").ravel()
    n = len(tt)
    if n < 1 or not np.all(np.isfinite(tt)):
        raise ValidationError("t", "must be a non-empty array of finite times, s", tt.tolist()[:5])
    if n > 1 and not np.all(np.diff(tt) > 0):
        raise ValidationError("t", "must be strictly increasing", tt.tolist()[:5])
    if pw.shape != (n - 1,):
        raise ValidationError("power", f"must have shape ({n - 1},) (one value per step)",
                              f"shape {pw.shape}")
    if not np.all(np.isfinite(pw)):
        raise ValidationError("power", "must be finite", pw.tolist()[:5])
    dt = np.diff(tt)
    window = np.zeros(bat.current_window)
    current = np.zeros(n)
    voltage = np.empty(n)
    charge = np.empty(n)
    voltage[0] = bat.initial_voltage
    charge[0] = bat.initial_charge_used
    e0, e1, e2 = bat.voltage_coefficients
    qf, big_a, big_b, res = bat.capacity, bat.exp_amplitude, bat.exp_rate, bat.internal_resistance
    v, q = voltage[0], charge[0]
    w = len(window)
    for k in range(n - 1):
        if v <= 0.0:  # exhausted pack: the model has no meaning past this point
            current[k + 1:], charge[k + 1:], voltage[k + 1:] = 0.0, q, 0.0
            break
        window[k % w] = pw[k] / v
        i_f = float(np.sum(window)) / w
        q = q + i_f * dt[k] / 3600.0
        x = q / qf
        v = (e0 + e1 * x + e2 * x * x - res * i_f
             - big_a * math.exp(min(-big_b * (qf - q), 700.0)))
        current[k + 1] = i_f
        charge[k + 1] = q
        voltage[k + 1] = max(v, 0.0)
    pw_full = np.append(pw, pw[-1] if n > 1 else 0.0)
    percent = 100.0 * (1.0 - charge / qf)
    for arr in (tt, pw_full, current, voltage, charge, percent):
        arr.setflags(write=False)
    return BatteryState(tt, pw_full, current, voltage, charge, percent, bat)
