"""Vehicle parameters and presets; the CasADi models against analytic physics."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from riskopt.dynamics import PointMass, Quadrotor, Vehicle, make_model, model_from_dict, vehicle
from riskopt.dynamics.vehicles import preset_names
from riskopt.errors import (
    InfeasibleProblemError,
    RiskoptTypeError,
    UnknownNameError,
    ValidationError,
)

G = 9.81
PRESETS = ("rpg-quad", "crazyflie", "swarmlab-quad")


def no_drag(name: str) -> Vehicle:
    return vehicle({"preset": name, "drag_coefficient": 0.0})


def integrate(model, x0, u, t_end):
    """Independent integration of the model with a constant input (scipy, tight tolerances)."""
    sol = solve_ivp(lambda t, y: model.xdot(y, u), (0.0, t_end), np.asarray(x0, float),
                    method="DOP853", rtol=1e-12, atol=1e-12)
    assert sol.success
    return sol.y[:, -1]


def quat_about(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


# ----------------------------------------------------------------------------- presets

@pytest.mark.parametrize("name, mass, arm, inertia, tmax, rates, ctau", [
    ("rpg-quad", 0.85, 0.15, (1e-3, 1e-3, 1.7e-3), 3.3 * G * 0.85 / 4, (15.0, 0.3), 0.05),
    ("crazyflie", 0.027, 0.0397, (2.3951e-5, 2.3951e-5, 3.2347e-5), 0.149, None, 0.0251),
    ("swarmlab-quad", 0.296, 0.225, (4.856e-3, 4.856e-3, 8.801e-3), 1.9, None, None),
])
def test_presets_carry_the_reference_values(name, mass, arm, inertia, tmax, rates, ctau):
    v = vehicle(name)
    assert v.name == name
    assert v.mass == mass and v.arm_length == arm and v.inertia == inertia
    assert v.thrust_min == 0.0
    assert v.thrust_max == pytest.approx(tmax, rel=5e-3)
    if rates:
        assert (v.max_body_rate_xy, v.max_body_rate_z) == rates
    if ctau:
        assert v.torque_coefficient == pytest.approx(ctau, rel=2e-3)
    assert v.source  # every preset says where its numbers come from
    assert v.thrust_to_weight > 1.0


def test_preset_derived_values():
    sl = vehicle("swarmlab-quad")
    assert 4 * sl.thrust_max == pytest.approx(7.6, abs=0.05)        # REFERENCE §2: ~7.6 N
    assert sl.max_tilt == pytest.approx(math.radians(40))
    assert sl.max_speed == 5.0
    cf = vehicle("crazyflie")
    assert cf.thrust_to_weight == pytest.approx(2.25, abs=0.01)
    rpg = vehicle("rpg-quad")
    assert rpg.thrust_to_weight == pytest.approx(3.3)
    assert rpg.moment_arm == pytest.approx(0.15 / math.sqrt(2))


def test_unknown_preset_lists_the_valid_names():
    with pytest.raises(UnknownNameError) as info:
        vehicle("crazyfly")
    msg = str(info.value)
    for name in PRESETS:
        assert repr(name) in msg
    assert "'crazyfly'" in msg and "did you mean 'crazyflie'" in msg
    assert isinstance(info.value, KeyError) and isinstance(info.value, ValueError)
    assert preset_names() == PRESETS


def test_preset_names_are_case_and_separator_insensitive():
    assert vehicle("RPG_Quad") is vehicle("rpg-quad")


def test_mapping_with_preset_overrides_and_round_trips_through_json():
    v = vehicle({"preset": "crazyflie", "mass": 0.03, "max_speed": 2.0})
    assert v.mass == 0.03 and v.max_speed == 2.0 and v.arm_length == 0.0397
    assert v.name == "crazyflie (modified)"
    back = vehicle(json.loads(json.dumps(v.to_dict())))
    assert back == v and hash(back) == hash(v)


def test_mapping_without_preset_needs_the_core_fields():
    v = vehicle({"mass": 1.0, "arm_length": 0.2, "inertia": [0.01, 0.01, 0.018],
                 "thrust_max": 4.0})
    assert v.name == "custom" and v.rotor_radius == pytest.approx(0.09)
    with pytest.raises(ValidationError, match="vehicle.thrust_max is required"):
        vehicle({"mass": 1.0, "arm_length": 0.2, "inertia": [0.01, 0.01, 0.018]})


def test_unknown_mapping_key_suggests_the_closest():
    with pytest.raises(UnknownNameError, match="did you mean 'thrust_max'"):
        vehicle({"preset": "rpg-quad", "thrust_maxx": 9.0})
    with pytest.raises(UnknownNameError, match="battery key"):
        vehicle({"preset": "rpg-quad", "battery": {"capacityy": 1.0}})


@pytest.mark.parametrize("changes, field, fragment", [
    ({"mass": -1.0}, "vehicle.mass", "must be > 0, got -1.0"),
    ({"mass": 0.0}, "vehicle.mass", "must be > 0, got 0.0"),
    ({"thrust_min": -0.5}, "vehicle.thrust_min", "must be >= 0, got -0.5"),
    ({"thrust_min": 7.0, "thrust_max": 6.0}, "vehicle.thrust_max", "must be > thrust_min"),
    ({"inertia": [1e-3, 1e-3]}, "vehicle.inertia", "3 principal moments"),
    ({"inertia": [1e-3, 1e-3, 5e-3]}, "vehicle.inertia", "triangle inequalities"),
    ({"max_tilt": 2.0}, "vehicle.max_tilt", "(0, pi/2]"),
    ({"efficiency": 1.5}, "vehicle.efficiency", "(0, 1]"),
    ({"battery": {"capacity": 0.01}}, "vehicle.battery.initial_charge_used", "< capacity"),
])
def test_invalid_parameters_name_the_field_value_and_expectation(changes, field, fragment):
    with pytest.raises(ValidationError) as info:
        vehicle({"preset": "rpg-quad", **changes})
    assert str(info.value).startswith(field)
    assert fragment in str(info.value)


def test_vehicle_that_cannot_hover_is_infeasible():
    with pytest.raises(InfeasibleProblemError) as info:
        vehicle({"preset": "rpg-quad", "thrust_max": 2.0})   # 4 x 2 N < 0.85 kg x g
    msg = str(info.value)
    assert msg.startswith("vehicle.thrust_max") and "hover" in msg and "2.0846" in msg
    with pytest.raises(InfeasibleProblemError, match="thrust_min"):
        vehicle({"preset": "rpg-quad", "thrust_min": 2.5})   # cannot come down to hover


def test_non_numbers_and_bad_types():
    with pytest.raises(RiskoptTypeError, match="mass must be a number"):
        vehicle({"preset": "rpg-quad", "mass": "heavy"})
    with pytest.raises(RiskoptTypeError, match="preset name"):
        vehicle(3.0)


def test_replace_validates():
    v = vehicle("rpg-quad")
    assert v.replace(max_speed=3.0).max_speed == 3.0
    with pytest.raises(ValidationError):
        v.replace(max_speed=-3.0)
    with pytest.raises(UnknownNameError):
        v.replace(speed=3.0)


def test_vehicle_to_model_both_ways():
    v = vehicle("crazyflie")
    assert v.quadrotor() == Quadrotor(v) == Quadrotor("crazyflie")
    assert v.point_mass() == PointMass(v)
    assert make_model("point-mass", v) == PointMass(v)
    assert model_from_dict(Quadrotor(v).to_dict()) == Quadrotor(v)
    with pytest.raises(UnknownNameError, match="quadrotor"):
        make_model("helicopter", v)


# ----------------------------------------------------------------------------- physics

@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("model_cls", [Quadrotor, PointMass])
def test_hover_is_an_equilibrium(name, model_cls):
    m = model_cls(name)
    x = m.hover_state([3.0, -2.0, 40.0])
    assert np.allclose(m.xdot(x, m.hover_input()), 0.0, atol=1e-12)
    assert np.allclose(m.numeric_rhs()(x, m.hover_input()), 0.0, atol=1e-12)


def test_hover_with_a_heading_is_an_equilibrium():
    m = Quadrotor("rpg-quad")
    assert np.allclose(m.xdot(m.hover_state(yaw=1.2), m.hover_input()), 0.0, atol=1e-12)


@pytest.mark.parametrize("model_cls, u", [(Quadrotor, np.zeros(4)), (PointMass, np.zeros(3))])
def test_free_fall_matches_g_t2_over_2(model_cls, u):
    m = model_cls(no_drag("swarmlab-quad"))
    x = integrate(m, m.hover_state([0.0, 0.0, 100.0]), u, 2.0)
    assert x[2] == pytest.approx(100.0 - G * 2.0 ** 2 / 2, abs=1e-9)
    assert x[5] == pytest.approx(-G * 2.0, abs=1e-9)
    assert np.allclose(x[[0, 1, 3, 4]], 0.0, atol=1e-12)


def test_free_fall_with_linear_drag_matches_the_analytic_solution():
    m = Quadrotor("swarmlab-quad")
    c = m.vehicle.drag_coefficient
    t = 3.0
    x = integrate(m, m.hover_state(), np.zeros(4), t)
    assert x[5] == pytest.approx(-G / c * (1 - math.exp(-c * t)), rel=1e-10)
    assert x[2] == pytest.approx(-G / c * (t - (1 - math.exp(-c * t)) / c), rel=1e-10)


@pytest.mark.parametrize("axis", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
def test_constant_tilt_manoeuvre_matches_its_analytic_acceleration(axis):
    """Equal thrusts (no torque), attitude tilted by 0.3 rad: the thrust direction stays fixed
    and the translational motion is v' = R e_z 4T/m - g e_z - c v."""
    m = Quadrotor("rpg-quad")
    veh = m.vehicle
    x0 = m.hover_state()
    x0[6:10] = quat_about(axis, 0.3)
    thrust = 1.2 * veh.hover_thrust
    u = np.full(4, thrust)
    n = np.asarray(axis) / np.linalg.norm(axis)
    # Rodrigues: R e_z for rotation by 0.3 about n
    ez = np.array([0.0, 0.0, 1.0])
    rez = (ez * math.cos(0.3) + np.cross(n, ez) * math.sin(0.3)
           + n * np.dot(n, ez) * (1 - math.cos(0.3)))
    acc = rez * 4 * thrust / veh.mass - G * ez
    assert np.allclose(m.xdot(x0, u)[3:6], acc, atol=1e-12)
    c, t = veh.drag_coefficient, 1.5
    x = integrate(m, x0, u, t)
    assert np.allclose(x[3:6], acc / c * (1 - math.exp(-c * t)), atol=1e-9)
    assert np.allclose(x[0:3], acc / c * (t - (1 - math.exp(-c * t)) / c), atol=1e-9)
    assert np.allclose(x[6:10], x0[6:10], atol=1e-12) and np.allclose(x[10:], 0.0, atol=1e-12)


def test_point_mass_tilted_thrust_acceleration():
    m = PointMass(no_drag("crazyflie"))
    f = np.array([3.0, -1.0, 11.0])
    x = integrate(m, np.zeros(6), f, 2.0)
    acc = f - [0.0, 0.0, G]
    assert np.allclose(x[:3], acc * 2.0 ** 2 / 2, atol=1e-9)


def test_yaw_torque_spins_counter_clockwise_seen_from_above():
    """Raising rotors 0 and 2 (clockwise props, reaction +c_tau T) yaws the body positively."""
    m = Quadrotor("crazyflie")
    veh = m.vehicle
    delta = 0.01 * veh.hover_thrust
    u = m.hover_input() + delta * np.array([1.0, -1.0, 1.0, -1.0])
    alpha = 4 * veh.torque_coefficient * delta / veh.inertia[2]
    xd = m.xdot(m.hover_state(), u)
    assert xd[12] == pytest.approx(alpha, rel=1e-12) and alpha > 0
    assert np.allclose(xd[10:12], 0.0) and np.allclose(xd[3:6], 0.0, atol=1e-12)
    t = 0.8
    x = integrate(m, m.hover_state(), u, t)
    yaw = 2 * math.atan2(x[9], x[6])
    assert yaw == pytest.approx(0.5 * alpha * t ** 2, rel=1e-9) and yaw > 0
    assert x[12] == pytest.approx(alpha * t, rel=1e-10)


def test_roll_and_pitch_sign_conventions():
    m = Quadrotor(no_drag("rpg-quad"))
    veh = m.vehicle
    d, delta = veh.moment_arm, 0.05
    left = m.hover_input() + delta * np.array([1.0, 0.0, 0.0, 1.0])   # rotors 0, 3 (y > 0)
    xd = m.xdot(m.hover_state(), left)
    assert xd[10] == pytest.approx(2 * d * delta / veh.inertia[0], rel=1e-12)   # roll, +x
    x = integrate(m, m.hover_state(), left, 0.3)
    assert x[4] < 0          # banks right: accelerates towards -y
    front = m.hover_input() + delta * np.array([1.0, 1.0, 0.0, 0.0])  # rotors 0, 1 (x > 0)
    xd = m.xdot(m.hover_state(), front)
    assert xd[11] == pytest.approx(-2 * d * delta / veh.inertia[1], rel=1e-12)  # nose up
    x = integrate(m, m.hover_state(), front, 0.3)
    assert x[3] < 0          # moves backwards (-x)


def test_gyroscopic_coupling_follows_euler_equations():
    m = Quadrotor("swarmlab-quad")
    jx, jy, jz = m.vehicle.inertia
    x = m.hover_state()
    x[10:13] = [1.0, 2.0, 0.5]
    wx, wy, wz = x[10:13]
    wdot = m.xdot(x, m.hover_input())[10:13]
    assert np.allclose(wdot, [(jy - jz) * wy * wz / jx, (jz - jx) * wz * wx / jy,
                              (jx - jy) * wx * wy / jz], rtol=1e-12)


def test_quaternion_kinematics_rotate_at_the_body_rate():
    """A constant body rate about x (no torque, no gyroscopic term) gives
    q(t) = q0 ⊗ (cos(w t / 2), sin(w t / 2) e_x): rotation about the *body* axis."""
    m = Quadrotor("rpg-quad")
    x0 = m.hover_state(yaw=0.4)
    x0[10] = 0.7
    t = 0.5
    q = integrate(m, x0, m.hover_input(), t)[6:10]
    w1, v1 = math.cos(0.2), np.array([0.0, 0.0, math.sin(0.2)])
    w2, v2 = math.cos(0.7 * t / 2), np.array([math.sin(0.7 * t / 2), 0.0, 0.0])
    expected = np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])
    assert np.allclose(q, expected, atol=1e-10)


def test_rk4_matches_scipy_on_a_manoeuvre():
    m = Quadrotor("rpg-quad")
    x0 = m.hover_state()
    x0[3:6] = [2.0, -1.0, 0.5]
    x0[10:13] = [0.3, -0.2, 0.1]
    u = m.hover_input() * np.array([1.05, 0.97, 1.02, 0.99])
    ref = integrate(m, x0, u, 0.2)
    assert np.allclose(m.rk4(x0, u, 0.2, steps=20), ref, atol=1e-9)


def test_casadi_function_works_symbolically_and_matches_numbers():
    import casadi as ca

    for m in (Quadrotor("crazyflie"), PointMass("crazyflie")):
        x, u, xdot = m.dynamics_sx()
        assert isinstance(xdot, ca.SX) and xdot.shape == (m.nx, 1)
        xm, um = ca.MX.sym("x", m.nx), ca.MX.sym("u", m.nu)
        fm = ca.Function("g", [xm, um], [m.f(xm, um), m.rk4(xm, um, 0.1, steps=2)])
        rng = np.random.default_rng(1)
        xv = m.hover_state() + 0.1 * rng.standard_normal(m.nx)
        uv = m.hover_input() * 1.1
        out, step = fm(xv, uv)
        assert np.allclose(np.asarray(out).ravel(), m.xdot(xv, uv), atol=1e-14)
        assert np.allclose(np.asarray(step).ravel(), m.rk4(xv, uv, 0.1, steps=2), atol=1e-14)
        assert m.f is m.f  # compiled once per (model, vehicle)
        cons = m.path_constraints(x, u)
        cf = ca.Function("c", [x, u], [ca.vertcat(*[c.expr for c in cons])])
        num = np.array([float(np.asarray(c.expr)) for c in m.path_constraints(xv, uv)])
        assert np.allclose(np.asarray(cf(xv, uv)).ravel(), num)


def test_vectorised_xdot_matches_row_by_row():
    m = Quadrotor("rpg-quad")
    rng = np.random.default_rng(0)
    xs = m.hover_state() + 0.1 * rng.standard_normal((5, 13))
    us = m.hover_input() * (1 + 0.1 * rng.standard_normal((5, 4)))
    rhs = m.numeric_rhs()
    assert np.allclose(m.xdot(xs, us), [rhs(a, b) for a, b in zip(xs, us, strict=True)])
    with pytest.raises(ValidationError, match="shapes"):
        m.xdot(np.zeros(6), np.zeros(4))


def test_bounds_and_constraints_encode_the_vehicle_limits():
    q = Quadrotor("rpg-quad")
    lb, ub = q.input_bounds()
    assert lb.tolist() == [0.0] * 4 and ub == pytest.approx([q.vehicle.thrust_max] * 4)
    slb, sub = q.state_bounds()
    assert sub[10:].tolist() == [15.0, 15.0, 0.3] and np.all(np.isinf(sub[:3]))
    x = q.hover_state()
    x[6:10] = quat_about([1.0, 0.0, 0.0], 1.2)   # 68.8 deg > 60.2 deg
    speed, tilt = q.path_constraints(x, q.hover_input())
    assert speed.satisfied() and not tilt.satisfied()
    assert tilt.expr == pytest.approx(math.cos(1.2))
    p = PointMass("rpg-quad")
    lb, ub = p.input_bounds()
    f_max = 4 * p.vehicle.thrust_max / p.vehicle.mass
    assert ub[2] == pytest.approx(f_max) and ub[0] == pytest.approx(f_max * math.sin(1.05))
    _, thrust, cone = p.path_constraints(np.zeros(6), [0.0, 0.0, 1.2 * f_max])
    assert not thrust.satisfied() and cone.satisfied()


def test_model_repr_equality_and_bad_vehicle():
    assert repr(Quadrotor("crazyflie")) == "Quadrotor('crazyflie')"
    assert Quadrotor("crazyflie") != PointMass("crazyflie")
    assert len({Quadrotor("crazyflie"), Quadrotor("crazyflie")}) == 1
    with pytest.raises(UnknownNameError):
        Quadrotor("nope")


def test_import_riskopt_does_not_import_casadi():
    code = ("import sys, riskopt, riskopt.trajopt, riskopt.trajectory\n"
            "from riskopt.trajopt import Quadrotor, PointMass, vehicle\n"
            "m = Quadrotor(vehicle('crazyflie')); p = PointMass('rpg-quad')\n"
            "tr = riskopt.trajectory.Trajectory([0, 1], [m.hover_state()] * 2,"
            " [m.hover_input()], m)\n"
            "tr.energy(); tr.length; tr.to_dict()\n"
            "assert 'casadi' not in sys.modules, 'casadi imported'\n"
            "m.f\n"
            "assert 'casadi' in sys.modules\n")
    subprocess.run([sys.executable, "-c", code], check=True)
