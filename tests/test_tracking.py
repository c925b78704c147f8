"""Closed-loop tracking (riskopt.dynamics.tracking): Lee et al.'s SE(3) controller in wind."""

import math

import numpy as np
import pytest

import riskopt
from riskopt.dynamics import PointMass, Quadrotor, TrackingGains, Trajectory, track, vehicle
from riskopt.dynamics.tracking import _Controller, _plant, attitude_error, hat, vee
from riskopt.errors import RiskoptTypeError, ValidationError

PRESETS = ("rpg-quad", "crazyflie", "swarmlab-quad")


def rot(axis, angle):
    """exp(hat(angle n)) by Rodrigues."""
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    k = hat(n)
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def hover(model, duration=8.0, position=(0.0, 0.0, 10.0)):
    return Trajectory([0.0, duration], [model.hover_state(position)] * 2,
                      [model.hover_input()], model)


@pytest.fixture(scope="module")
def corner():
    """A smoothed corner (rpg-quad, 6.2 s, 35 m): quadrotor-flyable by construction."""
    res = riskopt.smooth(np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 15.0]]), "rpg-quad",
                         corridor=1.0, altitude=10.0)
    return res.trajectory


# ----------------------------------------------------------------------------- SO(3)

def test_hat_vee_and_the_attitude_error_on_hand_made_rotations():
    rng = np.random.default_rng(3)
    v, w = rng.normal(size=3), rng.normal(size=3)
    assert np.allclose(hat(v) @ w, np.cross(v, w)) and np.allclose(hat(v).T, -hat(v))
    assert np.allclose(vee(hat(v)), v)
    assert np.allclose(attitude_error(np.eye(3), np.eye(3)), 0.0)
    for axis, angle in (([1, 0, 0], 0.01), ([0, 1, 0], -0.2), ([1, 2, -2], 1.0)):
        n = np.asarray(axis, float) / np.linalg.norm(axis)
        r_d = rot(rng.normal(size=3), 0.7)                    # any desired attitude
        e = attitude_error(r_d, r_d @ rot(n, angle))          # R = R_d exp(theta n)
        assert np.allclose(e, math.sin(angle) * n, atol=1e-14)   # exact: sin(theta) n
        assert np.linalg.norm(e - angle * n) <= abs(angle) ** 3 / 6 + 1e-15   # small angle
    # the controller's own e_R (inline, on floats) for a plant rolled 0.05 rad at hover
    m = Quadrotor("rpg-quad")
    ctrl = _Controller(m.vehicle, TrackingGains())
    x = m.hover_state([0, 0, 10])
    r = rot([1, 0, 0], 0.05)
    x[6:10] = [math.cos(0.025), math.sin(0.025), 0.0, 0.0]
    z = np.zeros(3)
    thrusts, _, _, e_r, angle = ctrl(x, x[:3], z, z, 0.0, z, z, np.array([0, 0, 1.0]))
    assert np.allclose(e_r, attitude_error(np.eye(3), r), atol=1e-15)
    assert e_r[0] == pytest.approx(math.sin(0.05), rel=1e-12) and angle == pytest.approx(0.05)
    k_x, k_v, k_r, k_w = TrackingGains().scaled(m.vehicle)
    moment = m.allocation[1:] @ thrusts                        # unsaturated: -k_R e_R
    assert moment == pytest.approx(-k_r * e_r, abs=1e-12)


def test_plant_without_disturbance_is_the_planning_model():
    rng = np.random.default_rng(7)
    for name in PRESETS:
        m = Quadrotor(name)
        rhs, model_rhs = _plant(m.vehicle, 0.0, np.zeros(3)), m.numeric_rhs()
        for _ in range(5):
            x = rng.normal(size=13)
            x[6:10] /= np.linalg.norm(x[6:10])
            u = rng.uniform(0, m.vehicle.thrust_max, 4)
            assert np.allclose(rhs(x, u), model_rhs(x, u), rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------- hover

def test_hover_at_the_start_point_stays_put():
    m = Quadrotor("rpg-quad")
    r = track(hover(m), wind=(0, 0, 0), mass_error=0.0)
    assert r.max_error < 1e-12 and r.final_error < 1e-12 and not r.saturated
    assert np.allclose(r.states[:, :3], [0, 0, 10], atol=1e-12)


@pytest.mark.parametrize("name", PRESETS)
def test_hover_in_the_documented_disturbance_settles_where_the_gains_say(name):
    """Steady state of the PD law: e_x = (c_d w - eps g z) / w_x² (wind 3 m/s, eps = 5 %)."""
    m = Quadrotor(name)
    r = track(hover(m))
    veh, g = m.vehicle, TrackingGains()
    expect = np.array([veh.drag_coefficient * 3.0, 0.0, -0.05 * veh.gravity])
    expect /= g.position_frequency ** 2
    offset = r.states[-1, :3] - [0, 0, 10]
    assert offset == pytest.approx(expect, rel=1e-4, abs=1e-9)
    assert r.final_error == pytest.approx(np.linalg.norm(expect), rel=1e-4)
    assert 0 < r.max_error < 1.2 * np.linalg.norm(expect) and not r.saturated


def test_gains_scale_with_the_vehicle_so_three_presets_recover_alike():
    """k_x = m w², k_R = J w_R²: a 0.1 m offset decays along the same curve on every preset
    (exactly when their drag coefficients agree: the drag term couples through the attitude
    lag; within 2 % of the offset with the presets' own drag)."""
    def recovery(veh):
        m = Quadrotor(veh)
        r = track(hover(m, 4.0), wind=(0, 0, 0), mass_error=0.0,
                  start=m.hover_state([0.1, 0.0, 10.0]))
        assert not r.saturated and r.final_error < 1e-4
        return r.errors

    for name in PRESETS:
        veh = vehicle(name)
        k_x, k_v, k_r, k_w = TrackingGains().scaled(veh)
        assert (k_x / veh.mass, k_v / veh.mass) == pytest.approx((16.0, 5.6))
        assert k_r / np.asarray(veh.inertia) == pytest.approx([400.0] * 3)
        assert k_w / np.asarray(veh.inertia) == pytest.approx([40.0] * 3)
    same_drag = [recovery(vehicle({"preset": n, "drag_coefficient": 0.3})) for n in PRESETS]
    own_drag = [recovery(vehicle(n)) for n in PRESETS]
    for k in (1, 2):
        assert np.max(np.abs(same_drag[0] - same_drag[k])) < 1e-9
        assert np.max(np.abs(own_drag[0] - own_drag[k])) < 2e-3
    with pytest.raises(ValidationError, match="position_frequency"):
        TrackingGains(position_frequency=0.0)


# ----------------------------------------------------------------------------- a plan

def test_no_disturbance_follows_a_smoothed_trajectory_within_a_millimetre(corner):
    """The oracle: exact mass, still air -> the plan itself, up to the 500 Hz hold."""
    r = corner.track(wind=(0, 0, 0), mass_error=0.0)
    assert r.max_error < 1.5e-3 and r.rms_error < 6e-4 and not r.saturated
    assert r.max_attitude_error < 5e-3
    finer = corner.track(wind=(0, 0, 0), mass_error=0.0, dt=0.001)
    assert finer.max_error < 0.6 * r.max_error                 # the hold is the only error
    assert r.times[0] == corner.t[0] and r.times[-1] == corner.t[-1]
    assert r.reference[-1] == pytest.approx(corner.x[-1, :3], abs=1e-6)


def test_disturbance_error_is_bounded_nonzero_and_grows_with_the_wind(corner):
    errors = [track(corner, wind=(w, 0.0, 0.0)).max_error for w in (0.0, 3.0, 6.0)]
    assert 0.01 < errors[0] < errors[1] < errors[2] < 0.3
    r = track(corner)                                          # the documented default
    assert r.wind == (3.0, 0.0, 0.0) and r.mass_error == 0.05
    assert r.max_error == errors[1] and 0 < r.rms_error <= r.max_error
    text = str(r)
    assert "steady wind (3, 0, 0) m/s" in text and "5 % heavier" in text
    assert f"{r.max_error:.3g} m" in text and "\n" not in text


def test_a_point_mass_plan_is_lifted_by_flatness():
    pm = PointMass("rpg-quad")
    tr = Trajectory([0.0, 3.0], [pm.hover_state([1, 2, 5])] * 2, [pm.hover_input()], pm)
    r = tr.track(wind=(0, 0, 0), mass_error=0.0)
    assert r.max_error < 1e-12 and r.states.shape == (1501, 13)


def test_track_rejects_bad_options():
    m = Quadrotor("crazyflie")
    tr = hover(m, 1.0)
    with pytest.raises(RiskoptTypeError):
        track("not a trajectory")
    with pytest.raises(ValidationError, match="wind"):
        track(tr, wind=(1.0, 2.0))
    with pytest.raises(ValidationError, match="mass_error"):
        track(tr, mass_error=-1.0)
    with pytest.raises(RiskoptTypeError, match="gains"):
        track(tr, gains={"position_frequency": 2.0})
    with pytest.raises(ValidationError, match="dt"):
        track(tr, dt=0.0)
    with pytest.raises(ValidationError, match="start"):
        track(tr, start=np.zeros(6))
