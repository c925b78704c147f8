"""Differential flatness: round trips through re-simulation, and analytic manoeuvres."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp
from scipy.interpolate import PPoly
from scipy.spatial.transform import Rotation

from riskopt.dynamics import PointMass, Quadrotor, flat_state, flat_trajectory, vehicle
from riskopt.dynamics.flatness import rotation_to_quaternion
from riskopt.errors import ValidationError

T_END = 5.0


def smooth_path() -> PPoly:
    """A smooth degree-7 polynomial flight over 5 s: rest to rest, 6 m forward, 3 m sideways
    with an S-shaped wiggle, 2 m up and back down a little."""
    tau = Polynomial([0.0, 1.0 / T_END])
    step = Polynomial([0, 0, 0, 0, 35, -84, 70, -20])(tau)          # C³ smoothstep 0 -> 1
    bump = (tau ** 2 * (1 - tau) ** 2)
    axes = [6.0 * step + 4.0 * bump,
            -3.0 * step + 6.0 * bump * (1 - 2 * tau),
            10.0 + 2.0 * step - 5.0 * bump]
    coef = np.zeros((8, 1, 3))
    for j, poly in enumerate(axes):
        c = np.zeros(8)
        c[:len(poly.coef)] = poly.coef
        coef[:, 0, j] = c[::-1]
    return PPoly(coef, [0.0, T_END])


PATH = smooth_path()


def yaw(t, nu=0):
    poly = Polynomial([0.2, 0.1, -0.01])    # yaw rate 0.1 -> 0 rad/s (rpg-quad: <= 0.3)
    return poly.deriv(nu)(np.asarray(t)) if nu else poly(np.asarray(t))


def derivs_at(t, k=5):
    return np.stack([PATH(t, j) for j in range(k)])


@pytest.mark.parametrize("preset", ["rpg-quad", "crazyflie"])
@pytest.mark.parametrize("model_cls", [Quadrotor, PointMass])
def test_round_trip_flatness_simulate_positions_within_1e6(preset, model_cls):
    """Polynomial -> flatness -> re-simulate the inputs from x0 (verify: scipy DOP853, interval
    by interval) -> the polynomial's positions, within 1e-6 m over 5 s.  Inputs: the cubic
    spline through the exact flat inputs every 0.02 s."""
    model = model_cls(preset)
    t = np.linspace(0.0, T_END, 251)
    tr = flat_trajectory(model, PATH, t, yaw=yaw if model_cls is Quadrotor else None)
    report = tr.verify(tol=1e-6)
    assert report.ok, str(report)
    assert np.max(np.linalg.norm(report.simulated[:, :3] - PATH(t), axis=1)) < 1e-6
    assert report.max_position_error < 1e-6


def test_round_trip_with_an_independent_continuous_simulation():
    """Same round trip without verify(): one solve_ivp over the whole flight, the input spline
    evaluated inside the right-hand side (which needs tighter tolerances: the adaptive steps
    straddle the spline's knots)."""
    model = Quadrotor("rpg-quad")
    t = np.linspace(0.0, T_END, 251)
    tr = flat_trajectory(model, PATH, t, yaw=yaw)
    sol = solve_ivp(lambda s, y: model.xdot(y, tr.input_at(s)), (0.0, T_END), tr.x[0],
                    method="DOP853", rtol=1e-13, atol=1e-13, dense_output=True)
    tt = np.linspace(0.0, T_END, 23)
    err = np.linalg.norm(sol.sol(tt)[:3].T - PATH(tt), axis=1)
    assert err.max() < 1e-6
    q = sol.sol(tt)[6:10].T
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)


def test_zoh_round_trip_point_mass_meets_its_stated_bound():
    """Holding the interval mean: position error ~ h² max|u(t) - u(0)| / 12 (flatness doc)."""
    model = PointMass("rpg-quad")
    dense = np.linspace(0.0, T_END, 1001)
    u = flat_state(model, derivs_at(dense, 3)).u
    du = np.max(np.linalg.norm(u - u[0], axis=1))
    errors = []
    for h in (0.01, 0.005):
        t = np.linspace(0.0, T_END, round(T_END / h) + 1)
        tr = flat_trajectory(model, PATH, t, interpolation="zoh")
        assert tr.u.shape == (len(t) - 1, 3)
        err = tr.verify(tol=1.0, reset=False).max_position_error
        assert err <= 1.1 * h * h * du / 12
        errors.append(err)
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)   # second order


def test_zoh_round_trip_quadrotor_is_second_order():
    """Honest figure for the quadrotor under a hold: O(h²), amplified by the attitude
    (7e-4 m at h = 0.01 s here), hence the cubic rule for flat trajectories."""
    model = Quadrotor("crazyflie")
    errors = []
    for h in (0.02, 0.01):
        t = np.linspace(0.0, T_END, round(T_END / h) + 1)
        errors.append(flat_trajectory(model, PATH, t, interpolation="zoh")
                      .verify(tol=1.0, reset=False).max_position_error)
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.1)
    assert 1e-5 < errors[1] < 1e-2


@pytest.mark.parametrize("model", [Quadrotor("swarmlab-quad"), PointMass("swarmlab-quad")],
                         ids=["quadrotor", "point-mass"])
def test_flat_states_and_inputs_satisfy_the_dynamics(model):
    """f(x_flat, u_flat) equals the time derivative of x_flat (central differences)."""
    t = np.linspace(0.3, 4.7, 9)
    eps = 1e-5
    quad = isinstance(model, Quadrotor)

    def state(tq):
        y = np.stack([yaw(tq, j) for j in range(3)]) if quad else None
        return flat_state(model, derivs_at(tq), yaw=y)

    s = state(t)
    numeric = (state(t + eps).x - state(t - eps).x) / (2 * eps)
    assert np.allclose(model.xdot(s.x, s.u), numeric, atol=2e-7)


def test_constant_acceleration_tilts_by_atan_a_over_g():
    m = Quadrotor({"preset": "rpg-quad", "drag_coefficient": 0.0})
    d = np.zeros((5, 1, 3))
    d[2, 0] = [2.0, 0.0, 0.0]
    s = flat_state(m, d)
    tilt = math.acos(s.rotation[0, 2, 2])
    assert tilt == pytest.approx(math.atan2(2.0, 9.81), rel=1e-12)
    assert s.rotation[0, 0, 2] > 0                        # thrust axis leans forward (+x)
    assert np.allclose(s.u, m.vehicle.mass * math.hypot(2.0, 9.81) / 4, rtol=1e-12)
    assert np.allclose(s.body_rates, 0.0) and np.allclose(s.torque, 0.0, atol=1e-15)


def test_coordinated_turn_rotates_about_world_z():
    """Circle at constant speed with the yaw turning at the same rate: R(t) = Rz(w t) R(0), so
    the body rates are R(t)^T (0, 0, w), constant, and the torque is w_b x J w_b."""
    m = Quadrotor({"preset": "crazyflie", "drag_coefficient": 0.0})
    radius, w = 2.0, 0.8
    t = np.linspace(0.0, 3.0, 7)
    # k-th derivative of radius (cos w t, sin w t): radius w^k (cos, sin)(w t + k pi / 2)
    d = np.stack([radius * w ** k * np.stack([np.cos(w * t + k * math.pi / 2),
                                              np.sin(w * t + k * math.pi / 2), 0 * t], 1)
                  for k in range(5)])
    d[0, :, 2] += 1.0
    psi = np.stack([0.1 + w * t, np.full_like(t, w), 0 * t])
    fs = flat_state(m, d, yaw=psi)
    expected = np.einsum("nji,j->ni", fs.rotation, [0.0, 0.0, w])
    assert np.allclose(fs.body_rates, expected, atol=1e-12)
    assert np.allclose(fs.body_rates, fs.body_rates[0], atol=1e-12)
    assert np.allclose(fs.angular_acceleration, 0.0, atol=1e-12)
    jw = np.asarray(m.vehicle.inertia) * fs.body_rates
    assert np.allclose(fs.torque, np.cross(fs.body_rates, jw), atol=1e-15)


def test_flatness_singularities_raise_with_the_time():
    m = Quadrotor("rpg-quad")
    d = np.zeros((5, 3, 3))
    d[2, 1] = [0.0, 0.0, -9.81]
    with pytest.raises(ValidationError, match=r"free fall\) at t = 2 s"):
        flat_state(m, d, times=[1.0, 2.0, 3.0])
    d = np.zeros((5, 1, 3))
    d[2, 0] = [-9.81, 0.0, -9.81]           # thrust axis horizontal, along the heading x
    with pytest.raises(ValidationError, match="90° pitch"):
        flat_state(m, d)


def test_flatness_input_validation():
    m = Quadrotor("rpg-quad")
    with pytest.raises(ValidationError, match="to snap"):
        flat_state(m, np.zeros((3, 4, 3)))
    assert flat_state(PointMass("rpg-quad"), np.zeros((3, 4, 3))).x.shape == (4, 6)
    with pytest.raises(ValidationError, match="ambiguous"):
        flat_state(m, np.zeros((5, 4, 3)), yaw=np.zeros(4))
    t = np.linspace(0, 1, 4)
    with pytest.raises(ValidationError, match="4 node times"):
        flat_trajectory(m, derivs_at(t[:3]), t)


def test_flat_trajectory_from_derivative_arrays_matches_the_callable():
    m = PointMass("crazyflie")
    t = np.linspace(0.0, T_END, 41)
    a = flat_trajectory(m, derivs_at(t, 3), t, interpolation="linear")
    b = flat_trajectory(m, PATH, t, interpolation="linear")
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    assert a.interpolation.value == "linear"


def test_rotation_to_quaternion_matches_scipy_on_all_branches():
    rots = Rotation.random(200, random_state=3)
    special = Rotation.from_rotvec([[math.pi, 0, 0], [0, math.pi, 0], [0, 0, math.pi],
                                    [0, 0, 0]])
    for r in (rots, special):
        q = rotation_to_quaternion(r.as_matrix())
        ref = r.as_quat()[:, [3, 0, 1, 2]]     # scipy: (x, y, z, w)
        assert np.allclose(np.abs(np.sum(q * ref, axis=1)), 1.0, atol=1e-12)


def test_rotation_to_quaternion_is_sign_continuous():
    angles = np.linspace(0.0, 4 * math.pi, 101)
    q = rotation_to_quaternion(Rotation.from_rotvec(np.outer(angles, [0, 0, 1])).as_matrix())
    assert q[0, 0] > 0
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0)


def test_flat_quadrotor_states_use_unit_quaternions_and_respect_presets():
    m = Quadrotor(vehicle("swarmlab-quad"))
    t = np.linspace(0.0, T_END, 11)
    tr = flat_trajectory(m, PATH, t)
    assert np.allclose(np.linalg.norm(tr.x[:, 6:10], axis=1), 1.0, atol=1e-14)
    assert tr.thrust_range[1] < m.vehicle.thrust_max
