"""Momentum-theory power and the SwarmLab battery, against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from riskopt.dynamics import (
    Battery,
    PointMass,
    Quadrotor,
    Trajectory,
    battery_discharge,
    hover_power,
    ideal_rotor_power,
    point_mass_power,
    quadrotor_power,
    rotor_power,
    rotor_speed,
    swarmlab_motor_power,
    vehicle,
)
from riskopt.errors import RiskoptTypeError, ValidationError

PRESETS = ("rpg-quad", "crazyflie", "swarmlab-quad")


def momentum_by_hand(thrust, v):
    """P = T^1.5 / sqrt(2 rho A) / (FM eta), REFERENCE §4, written out."""
    area = math.pi * v.rotor_radius ** 2
    return thrust ** 1.5 / math.sqrt(2 * 1.225 * area) / (v.figure_of_merit * v.efficiency)


@pytest.mark.parametrize("name", PRESETS)
def test_hover_power_equals_the_momentum_theory_value(name):
    v = vehicle(name)
    t_hover = v.mass * 9.81 / 4
    expected = 4 * momentum_by_hand(t_hover, v) + v.board_power
    assert hover_power(v) == pytest.approx(expected, rel=1e-12)
    # default smoothing eps = 1e-6 N: relative 0.75 eps²/T² (2e-10 for the Crazyflie)
    assert rotor_power(t_hover, v) == pytest.approx(momentum_by_hand(t_hover, v), rel=1e-9)
    for model in (Quadrotor(v), PointMass(v)):
        assert model.power(model.hover_input()) == pytest.approx(expected, rel=1e-9)


def test_ideal_power_scaling_laws():
    # P ∝ T^1.5 and ∝ 1/R
    p1 = ideal_rotor_power(2.0, 0.1)
    assert ideal_rotor_power(8.0, 0.1) == pytest.approx(8 * p1, rel=1e-12)
    assert ideal_rotor_power(2.0, 0.2) == pytest.approx(p1 / 2, rel=1e-12)
    assert ideal_rotor_power(2.0, 0.1, air_density=1.225 / 4) == pytest.approx(2 * p1)


def test_smoothing_is_exact_at_zero_and_tiny_elsewhere():
    t = np.array([0.0, 1e-3, 0.5, 3.0])
    exact = ideal_rotor_power(t, 0.1, smoothing=0.0)
    assert exact[0] == 0.0
    assert np.allclose(exact, np.abs(t) ** 1.5 * ideal_rotor_power(1.0, 0.1), rtol=1e-14)
    smooth = ideal_rotor_power(t, 0.1, smoothing=1e-6)
    assert np.allclose(smooth[1:], exact[1:], rtol=1e-6)
    assert smooth[0] > 0  # never exactly 0 ...
    assert ideal_rotor_power(-0.5, 0.1, smoothing=1e-6) > 0  # ... and no NaN below 0


def test_power_works_on_casadi_symbols_and_is_smooth():
    import casadi as ca

    v = vehicle("rpg-quad")
    T = ca.SX.sym("T", 4)
    p = quadrotor_power(T, v)
    hess = ca.Function("h", [T], [ca.hessian(p, T)[0]])
    f = ca.Function("p", [T], [p])
    u = np.array([1.0, 2.0, 3.0, 0.0])
    assert float(f(u)) == pytest.approx(quadrotor_power(u, v), rel=1e-12)
    assert np.all(np.isfinite(np.asarray(hess(u))))  # smooth at T = 0
    fsym = ca.SX.sym("f", 3)
    g = ca.Function("g", [fsym], [point_mass_power(fsym, v)])
    fv = np.array([1.0, -2.0, 9.0])
    assert float(g(fv)) == pytest.approx(point_mass_power(fv, v), rel=1e-12)
    mx = ca.MX.sym("T", 4)
    assert float(ca.Function("m", [mx], [quadrotor_power(mx, v)])(u)) == pytest.approx(
        quadrotor_power(u, v), rel=1e-12)


def test_point_mass_power_shares_the_collective_thrust_over_four_rotors():
    v = vehicle("crazyflie")
    f = np.array([[1.0, 2.0, 9.0], [0.0, 0.0, 12.0]])
    each = v.mass * np.linalg.norm(f, axis=1) / 4
    assert np.allclose(point_mass_power(f, v),
                       quadrotor_power(np.repeat(each[:, None], 4, axis=1), v), rtol=1e-12)


def test_power_shape_errors():
    v = vehicle("crazyflie")
    with pytest.raises(ValidationError, match=r"\(\.\.\., 4\)"):
        quadrotor_power([1.0, 2.0], v)
    with pytest.raises(ValidationError, match=r"\(\.\.\., 3\)"):
        point_mass_power([1.0, 2.0], v)
    with pytest.raises(RiskoptTypeError):
        ideal_rotor_power("x", 0.1)


def test_crazyflie_preset_hover_endurance_matches_its_battery():
    """REFERENCE §4: 6-7 min on 0.925 Wh; the preset's efficiencies are calibrated to it."""
    minutes = 0.925 / hover_power(vehicle("crazyflie")) * 60
    assert 6.0 <= minutes <= 7.0


def test_swarmlab_preset_momentum_power_matches_swarmlab_fit_at_hover():
    v = vehicle("swarmlab-quad")
    rpm = rotor_speed(v.hover_thrust, v.prop_constant) * 30 / math.pi
    assert 4 * swarmlab_motor_power(rpm) == pytest.approx(hover_power(v), rel=5e-3)


def test_swarmlab_motor_power_and_rotor_speed_by_hand():
    # full throttle: omega = k_omega = 800 rad/s, rpm = 800 * 30 / pi
    assert rotor_speed(2.98e-6 * 800.0 ** 2, 2.98e-6) == pytest.approx(800.0, rel=1e-12)
    rpm = 800.0 * 30 / math.pi
    by_hand = 0.73 * (1.31e-7 * rpm ** 2 + 4.03e-15 * rpm ** 4 - 1.22e-23 * rpm ** 6
                      + 1.65e-31 * rpm ** 8)
    assert swarmlab_motor_power(rpm) == pytest.approx(by_hand, rel=1e-12)
    assert swarmlab_motor_power(np.array([0.0, rpm])).tolist() == pytest.approx([0.0, by_hand])


# ----------------------------------------------------------------------------- battery

def swarmlab_by_hand(powers, dt, n_window=5):
    """REFERENCE §2 formulas, step by step (V0 = 12.59, Q0 = 0.034, Qf = 1.2, zero window)."""
    v, q = 12.59, 0.034
    window = [0.0] * n_window
    out = []
    for p in powers:
        window = window[1:] + [p / v]
        i = sum(window) / n_window
        q = q + i * dt / 3600
        v = (12.69 - 3.14 * (q / 1.2) + 1.58 * (q / 1.2) ** 2 - 0.061 * i
             - 1.53 * math.exp(-29.89 * (1.2 - q)))
        out.append((i, q, v))
    return out


def test_swarmlab_battery_reproduces_a_hand_computed_step():
    s = battery_discharge([0.0, 0.01], [20.0])
    i = 20.0 / 12.59 / 5          # one current in the five-sample window
    q = 0.034 + i * 0.01 / 3600
    v = 12.69 - 3.14 * q / 1.2 + 1.58 * (q / 1.2) ** 2 - 0.061 * i - 1.53 * math.exp(
        -29.89 * (1.2 - q))
    assert s.current[1] == pytest.approx(i, rel=1e-14)
    assert s.charge_used[1] == pytest.approx(q, rel=1e-14)
    assert s.voltage[1] == pytest.approx(v, rel=1e-14)
    assert s.percent[1] == pytest.approx(100 * (1 - q / 1.2), rel=1e-14)
    assert (s.voltage[0], s.charge_used[0], s.current[0]) == (12.59, 0.034, 0.0)


def test_swarmlab_battery_moving_window_over_many_steps():
    powers = [20.0, 35.0, 10.0, 50.0, 5.0, 40.0, 30.0, 25.0]
    s = battery_discharge(np.arange(len(powers) + 1) * 0.01, powers)
    for k, (i, q, v) in enumerate(swarmlab_by_hand(powers, 0.01), start=1):
        assert s.current[k] == pytest.approx(i, rel=1e-13)
        assert s.charge_used[k] == pytest.approx(q, rel=1e-13)
        assert s.voltage[k] == pytest.approx(v, rel=1e-13)


def test_battery_scaled_pack_and_validation():
    b = Battery().scaled(voltage_factor=1 / 3, capacity=0.25)
    assert b.initial_voltage == pytest.approx(12.59 / 3)
    assert b.exp_rate * b.capacity == pytest.approx(29.89 * 1.2)
    assert b.initial_charge_used / b.capacity == pytest.approx(0.034 / 1.2)
    with pytest.raises(ValidationError, match="capacity must be > 0"):
        Battery(capacity=-1.0)
    with pytest.raises(ValidationError, match="current_window"):
        Battery(current_window=0)
    with pytest.raises(ValidationError, match=r"power must have shape \(2,\)"):
        battery_discharge([0.0, 1.0, 2.0], [1.0])
    with pytest.raises(ValidationError, match="strictly increasing"):
        battery_discharge([0.0, 0.0], [1.0])


def test_battery_drains_to_empty_and_stops():
    s = battery_discharge(np.linspace(0, 3600, 3601), np.full(3600, 40.0))
    assert s.depleted and s.voltage.min() >= 0.0
    assert np.all(np.diff(s.charge_used) >= 0)


def test_trajectory_battery_uses_the_trajectory_power():
    m = Quadrotor("swarmlab-quad")
    tr = Trajectory([0.0, 2.0], [m.hover_state()] * 2, [m.hover_input()], m)
    s = tr.battery(dt=0.01)
    assert len(s.t) == 201 and s.t[-1] == 2.0
    assert np.allclose(s.power[:-1], hover_power(m.vehicle), rtol=1e-9)
    ref = swarmlab_by_hand([hover_power(m.vehicle)] * 200, 0.01)
    assert s.charge_used[-1] == pytest.approx(ref[-1][1], rel=1e-12)
    assert s.voltage[-1] == pytest.approx(ref[-1][2], rel=1e-12)
    rpm = rotor_speed(m.vehicle.hover_thrust, m.vehicle.prop_constant) * 30 / math.pi
    sl = tr.battery(power="swarmlab")
    assert np.allclose(sl.power[:-1], 4 * swarmlab_motor_power(rpm))
    with pytest.raises(ValidationError, match="prop_constant"):
        Trajectory([0.0, 1.0], [Quadrotor().hover_state()] * 2, [Quadrotor().hover_input()],
                   Quadrotor()).battery(power="swarmlab")


def test_trajectory_energy_hover_and_ramp():
    m = Quadrotor("rpg-quad")
    hover = Trajectory([0.0, 4.0, 10.0], [m.hover_state()] * 3, [m.hover_input()] * 2, m)
    assert hover.energy() == pytest.approx(10.0 * hover_power(m.vehicle), rel=1e-9)
    # first-order hold: thrust ramps from 1 N to 3 N per rotor over 2 s; oracle: scipy quad
    ramp = Trajectory([0.0, 2.0], [m.hover_state()] * 2, [[1.0] * 4, [3.0] * 4], m,
                      interpolation="linear")
    ref, _ = quad(lambda t: float(quadrotor_power([1.0 + t] * 4, m.vehicle)), 0.0, 2.0,
                  epsabs=1e-12, epsrel=1e-12)
    assert ramp.energy() == pytest.approx(ref, rel=1e-10)
