"""Trajectory: construction, interpolation, metrics, exposure, serialisation and verify()."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from riskopt.dynamics import (
    FeasibilityReport,
    Interpolation,
    PointMass,
    Quadrotor,
    Trajectory,
    Violation,
    simulate,
    vehicle,
    verify,
)
from riskopt.errors import MetricError, RiskoptTypeError, UnknownNameError, ValidationError

G = 9.81


@pytest.fixture(scope="module")
def pm():
    return PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})


@pytest.fixture(scope="module")
def quad_model():
    return Quadrotor("rpg-quad")


def straight_line(model, *, start=(0.0, 0.0, 5.0), velocity=(2.0, 0.0, 0.0), duration=10.0,
                  n=6):
    """Constant-velocity flight of a drag-free point mass (input: hover thrust)."""
    t = np.linspace(0.0, duration, n)
    p = np.asarray(start) + np.outer(t, velocity)
    x = np.hstack([p, np.tile(velocity, (n, 1))])
    return Trajectory(t, x, np.tile([0.0, 0.0, G], (n - 1, 1)), model)


def hover(model, duration=2.0, n=5, position=(0.0, 0.0, 10.0)):
    t = np.linspace(0.0, duration, n)
    return Trajectory(t, np.tile(model.hover_state(position), (n, 1)),
                      np.tile(model.hover_input(), (n - 1, 1)), model)


# ----------------------------------------------------------------------------- construction

def test_construction_validates_shapes_and_names_the_field(pm):
    x = np.zeros((3, 6))
    with pytest.raises(ValidationError, match=r"u must have shape \(2, 3\) \(one row per "
                                              r"interval for 'zoh'\)"):
        Trajectory([0, 1, 2], x, np.zeros((3, 3)), pm)
    with pytest.raises(ValidationError, match=r"u must have shape \(3, 3\) \(one row per node"):
        Trajectory([0, 1, 2], x, np.zeros((2, 3)), pm, interpolation="cubic")
    with pytest.raises(ValidationError, match=r"x must have shape \(3, 6\)"):
        Trajectory([0, 1, 2], np.zeros((3, 13)), np.zeros((2, 3)), pm)
    with pytest.raises(ValidationError, match=r"strictly increasing \(t\[1\] = 1.0 >= t\[2\]"):
        Trajectory([0, 1, 1], x, np.zeros((2, 3)), pm)
    bad = x.copy()
    bad[1, 4] = np.nan
    with pytest.raises(ValidationError, match=r"x must be finite \(first bad entry at index "
                                              r"\[1, 4\]\)"):
        Trajectory([0, 1, 2], bad, np.zeros((2, 3)), pm)
    with pytest.raises(RiskoptTypeError, match="model must be a Quadrotor or PointMass"):
        Trajectory([0, 1, 2], x, np.zeros((2, 3)), "point-mass")
    with pytest.raises(UnknownNameError, match="'zoh', 'linear', 'cubic'"):
        Trajectory([0, 1, 2], x, np.zeros((2, 3)), pm, interpolation="spline")


def test_arrays_are_read_only_copies(pm):
    x = np.zeros((2, 6))
    tr = Trajectory([0, 1], x, [[0, 0, G]], pm, interpolation=Interpolation.ZOH)
    x[0, 0] = 5.0
    assert tr.x[0, 0] == 0.0
    with pytest.raises(ValueError):
        tr.x[0, 0] = 1.0


def test_input_rules(pm):
    x = np.zeros((4, 6))
    zoh = Trajectory([0, 1, 2, 3], x, [[0, 0, 1], [0, 0, 2], [0, 0, 3]], pm)
    assert zoh.input_at([0.0, 0.999, 1.0, 2.5, 3.0])[:, 2].tolist() == [1, 1, 2, 3, 3]
    t = np.array([0.0, 0.5, 1.5, 2.0, 3.0])
    cubic_u = np.stack([np.zeros(5), t ** 3 - t, 2 + 0 * t], axis=1)
    cub = Trajectory(t, np.zeros((5, 6)), cubic_u, pm, interpolation="cubic")
    s = np.linspace(0.0, 3.0, 17)
    assert np.allclose(cub.input_at(s)[:, 1], s ** 3 - s, atol=1e-12)   # cubics reproduced
    lin = Trajectory(t, np.zeros((5, 6)), cubic_u, pm, interpolation="linear")
    assert lin.input_at(1.0)[1] == pytest.approx((0.5 ** 3 - 0.5 + 1.5 ** 3 - 1.5) / 2)
    with pytest.raises(ValidationError, match=r"must lie in \[0.0, 3.0\] s"):
        cub.input_at(3.5)


def test_sample_hermite_positions_are_exact_for_cubic_motion(pm):
    t = np.linspace(0.0, 4.0, 5)
    p = np.stack([t ** 3 / 6, 2 * t - t ** 2, 0 * t + 5], axis=1)
    v = np.stack([t ** 2 / 2, 2 - 2 * t, 0 * t], axis=1)
    tr = Trajectory(t, np.hstack([p, v]), np.zeros((4, 3)), pm)
    s = np.array([0.3, 1.7, 3.99])
    got = tr.sample(s)
    assert np.allclose(got[:, 0], s ** 3 / 6, atol=1e-14)
    assert np.allclose(got[:, 1], 2 * s - s ** 2, atol=1e-14)
    assert tr.sample(2.0).shape == (6,)


def test_sample_normalises_quaternions(quad_model):
    m = quad_model
    a, b = m.hover_state(), m.hover_state(yaw=1.0)
    tr = Trajectory([0.0, 1.0], [a, b], [m.hover_input()], m)
    q = tr.sample(0.5)[6:10]
    assert np.linalg.norm(q) == pytest.approx(1.0)
    assert 2 * math.atan2(q[3], q[0]) == pytest.approx(0.5)   # nlerp of a pure yaw: exact


def test_length_of_a_line_and_of_a_circle(pm):
    assert straight_line(pm).length == pytest.approx(20.0, rel=1e-14)
    radius, w = 10.0, 0.5
    t = np.linspace(0.0, 2 * math.pi / w, 73)                 # one lap, 5° per node
    p = radius * np.stack([np.cos(w * t), np.sin(w * t), 0 * t], 1)
    v = radius * w * np.stack([-np.sin(w * t), np.cos(w * t), 0 * t], 1)
    tr = Trajectory(t, np.hstack([p, v]), np.zeros((72, 3)), pm)
    assert tr.length == pytest.approx(2 * math.pi * radius, rel=1e-6)


def test_sampled_metrics(quad_model, pm):
    m = quad_model
    x = np.tile(m.hover_state(), (3, 1))
    x[1, 6:10] = [math.cos(0.2), math.sin(0.2), 0.0, 0.0]       # tilt 0.4 rad
    x[2, 3:6] = [3.0, 4.0, 0.0]
    x[2, 10:13] = [0.0, 2.0, 0.0]
    tr = Trajectory([0, 1, 2], x, [[1.0, 2.0, 3.0, 4.0], [2.0, 2.0, 2.0, 2.5]], m)
    assert tr.max_tilt == pytest.approx(0.4)
    assert tr.max_speed == pytest.approx(5.0)
    assert tr.max_body_rate == pytest.approx(2.0)
    assert tr.thrust_range == (1.0, 4.0)
    p = Trajectory([0, 1], np.zeros((2, 6)), [[G, 0.0, G]], pm)
    assert p.max_tilt == pytest.approx(math.pi / 4)
    assert math.isnan(p.max_body_rate)
    lo, hi = p.thrust_range
    assert lo == hi == pytest.approx(pm.vehicle.mass * G * math.sqrt(2) / 4)


# ----------------------------------------------------------------------------- exposure

def linear_closed_form(r, h):
    a = math.sqrt(r * r - h * h)
    return a * r - h * h * math.log((r + a) / h)


def test_exposure_of_a_straight_crossing_matches_the_closed_forms(pm):
    from riskopt.zones import CircleZone, ZoneSet

    tr = straight_line(pm, start=(0.0, 0.0, 30.0), velocity=(2.0, 0.0, 0.5))
    r, h = 3.0, 1.2
    zones = ZoneSet([CircleZone([10.0, h], r), CircleZone([50.0, 0.0], 1.0)])
    slope = math.hypot(2.0, 0.5) / 2.0            # per distance: 3-D arc length per ground metre
    rep = tr.exposure(zones)
    assert rep.total == pytest.approx(slope * linear_closed_form(r, h), rel=1e-12)
    assert rep.per_zone.tolist() == pytest.approx([slope * linear_closed_form(r, h), 0.0])
    chord = tr.exposure(zones, metric="chord")
    assert chord.total == pytest.approx(slope * 2 * math.sqrt(r * r - h * h), rel=1e-12)
    per_time = tr.exposure(zones, per="time")
    assert per_time.total == pytest.approx(linear_closed_form(r, h) / 2.0, rel=1e-10)
    seg = tr.exposure(zones, metric="segment")
    a = math.sqrt(r * r - h * h)
    assert seg.total == pytest.approx(math.acos(h / r) * r * r - h * a, rel=1e-12)


def test_exposure_of_a_curved_flight_within_its_stated_bound(pm):
    """Oracle: adaptive quadrature of the zone density along the Hermite position curve."""
    from riskopt.zones import CircleZone, ZoneSet

    radius, w = 20.0, 0.4
    t = np.linspace(0.0, 4.0, 9)
    p = radius * np.stack([np.cos(w * t), np.sin(w * t), 0 * t + 1], 1)
    v = radius * w * np.stack([-np.sin(w * t), np.cos(w * t), 0 * t], 1)
    tr = Trajectory(t, np.hstack([p, v]), np.zeros((8, 3)), pm)
    zone = CircleZone([radius * math.cos(0.8) + 2.0, radius * math.sin(0.8)], 5.0, weight=2.0)
    zs = ZoneSet([zone])

    def dens(s):
        pos = tr.sample(s)
        vel = (tr.sample(min(s + 1e-6, 4.0)) - tr.sample(max(s - 1e-6, 0.0)))[:3]
        step = min(s + 1e-6, 4.0) - max(s - 1e-6, 0.0)
        return float(zone.density(pos[:2])), float(np.linalg.norm(vel[:2]) / step)

    ref_dist, _ = quad(lambda s: math.prod(dens(s)), 0.0, 4.0, limit=400, epsabs=1e-10)
    ref_time, _ = quad(lambda s: dens(s)[0], 0.0, 4.0, limit=400, epsabs=1e-10)
    delta = 1e-3
    bound = zone.weight * (delta * tr.length + zone.radius * 1e-4)
    assert tr.exposure(zs, max_deviation=delta).total == pytest.approx(ref_dist, abs=bound)
    assert tr.exposure(zs, per="time", max_deviation=delta).total == pytest.approx(
        ref_time, abs=bound / tr.max_speed)


def test_exposure_per_time_counts_hovering(pm):
    from riskopt.zones import CircleZone, ZoneSet

    tr = hover(pm, duration=10.0, position=(1.0, 0.0, 20.0))
    zs = ZoneSet([CircleZone([0.0, 0.0], 3.0), CircleZone([0.0, 0.0], 4.0, profile="uniform")])
    assert tr.exposure(zs).total == 0.0                       # no distance flown
    rep = tr.exposure(zs, per="time")
    assert rep.per_zone.tolist() == pytest.approx([2.0 * 10.0, 3.0 * 10.0])
    assert tr.exposure(zs, metric="profile", per="time").per_zone[1] == pytest.approx(10.0)
    with pytest.raises(MetricError, match="segment"):
        tr.exposure(zs, metric="segment", per="time")


# ----------------------------------------------------------------------------- serialisation

@pytest.mark.parametrize("interp", ["zoh", "cubic"])
def test_to_dict_round_trips_through_json(quad_model, interp):
    m = quad_model
    n = 4
    rows = n - 1 if interp == "zoh" else n
    rng = np.random.default_rng(2)
    tr = Trajectory(np.arange(n) * 0.1, m.hover_state() + 0.01 * rng.standard_normal((n, 13)),
                    m.hover_input() * (1 + 0.1 * rng.standard_normal((rows, 4))), m,
                    interpolation=interp)
    data = json.loads(json.dumps(tr.to_dict()))
    back = Trajectory.from_dict(data)
    assert np.array_equal(back.t, tr.t) and np.array_equal(back.x, tr.x)
    assert np.array_equal(back.u, tr.u) and back.model == tr.model
    assert back.interpolation is tr.interpolation
    with pytest.raises(UnknownNameError, match="trajectory key"):
        Trajectory.from_dict({**data, "extra": 1})
    with pytest.raises(ValidationError, match="state_names"):
        Trajectory.from_dict({**data, "state_names": ["a"]})


# ----------------------------------------------------------------------------- verify

def test_verify_catches_inputs_beyond_a_limit(quad_model):
    m = quad_model
    tmax = m.vehicle.thrust_max
    u = np.tile(m.hover_input(), (4, 1))
    u[2] = tmax + 0.05                  # all four rotors over their max (no torque) for 0.1 s
    tr = simulate(m, m.hover_state([0, 0, 10]), [0.0, 0.1, 0.2, 0.3, 0.4], u)
    report = verify(tr)
    assert not report.ok and not bool(report)
    assert report.max_position_error < 1e-9                      # the states are consistent
    assert [v.limit for v in report.violations] == [f"thrust[{j}].max" for j in range(4)]
    v = report.violations[0]
    assert (v.time, v.bound, v.count) == (0.2, tmax, 1)
    assert v.value == pytest.approx(tmax + 0.05) and v.amount == pytest.approx(0.05)
    text = str(v)
    assert "thrust[0].max violated" in text and "t = 0.2 s" in text and "by 0.05 N" in text
    assert text in str(report)

    def limits_with_rotor_1_at(thrust):
        single = np.tile(m.hover_input(), (4, 1))
        single[2, 1] = thrust
        return [v.limit for v in verify(simulate(m, m.hover_state(), tr.t, single)).violations]

    assert "thrust[1].min" not in limits_with_rotor_1_at(0.0)     # thrust_min = 0 is allowed
    assert "thrust[1].min" in limits_with_rotor_1_at(-0.01)


def test_verify_catches_states_that_disagree_with_the_inputs(pm):
    tr0 = hover(pm, duration=4.0, n=9)
    x = tr0.x.copy()
    x[:, 0] += 0.05 * tr0.t                      # drifts 5 cm/s with zero velocity: impossible
    bad = Trajectory(tr0.t, x, tr0.u, pm)
    report = bad.verify(tol=1e-3, reset=False)   # open loop: the error accumulates
    assert not report.ok
    [v] = [v for v in report.violations if v.limit == "dynamics.position"]
    assert v.time == 4.0 and v.value == pytest.approx(0.2, rel=1e-9) and v.bound == 1e-3
    assert v.count == 8                          # every node after the first
    assert report.max_position_error == pytest.approx(0.2, rel=1e-9)
    assert "t = 4 s" in str(v) and "by 0.199 m" in str(v) and "re-simulation" in str(v)
    default = bad.verify(tol=1e-3)               # per interval: 2.5 cm at every node
    [v] = [v for v in default.violations if v.limit == "dynamics.position"]
    assert not default.ok and v.count == 8 and v.value == pytest.approx(0.025, rel=1e-9)
    assert default.open_loop_drift == pytest.approx(0.2, rel=1e-9)
    assert default.open_loop_drift_time == 4.0


def test_verify_catches_a_bad_quaternion(quad_model):
    m = quad_model
    tr0 = hover(m)
    x = tr0.x.copy()
    x[3, 6:10] *= 1.1
    report = Trajectory(tr0.t, x, tr0.u, m).verify()
    [v] = [v for v in report.violations if v.limit == "quaternion_norm"]
    assert v.time == pytest.approx(1.5) and v.value == pytest.approx(1.1)
    assert v.amount == pytest.approx(0.1) and v.count == 1
    assert "quaternion_norm violated at t = 1.5 s" in str(v) and "|q|" in str(v)


def test_verify_point_mass_tilt_and_speed_limits(pm):
    veh = pm.vehicle
    f = [G * math.tan(1.2), 0.0, G]                 # 1.2 rad > max_tilt 1.05 rad
    tr = simulate(pm, np.zeros(6), np.linspace(0.0, 2.0, 5), np.tile(f, (4, 1)))
    limits = {v.limit: v for v in tr.verify().violations}
    assert limits["tilt"].value == pytest.approx(1.2) and limits["tilt"].bound == veh.max_tilt
    assert set(limits) == {"tilt", "speed"}         # 25 m/s after 2 s > 15 m/s
    assert limits["speed"].time == 2.0
    assert limits["speed"].value == pytest.approx(2.0 * G * math.tan(1.2))


def test_verify_terrain_and_altitude(pm):
    from riskopt.geometry import Rectangle

    tr = straight_line(pm, start=(0.0, 1.0, 5.0), velocity=(2.0, 0.0, -1.0))
    report = tr.verify(terrain=Rectangle(0.0, 15.0, 0.0, 10.0), altitude=(0.5, 100.0))
    limits = {v.limit: v for v in report.violations}
    assert set(limits) == {"terrain.x_max", "altitude.min"}
    assert limits["terrain.x_max"].value == pytest.approx(20.0)
    assert limits["altitude.min"].amount == pytest.approx(5.5)
    assert verify(tr, terrain=Rectangle(-1.0, 21.0, 0.0, 2.0), altitude=(-6.0, 6.0)).ok
    with pytest.raises(RiskoptTypeError, match="terrain must be a Rectangle"):
        tr.verify(terrain=(0, 1, 0, 1))
    with pytest.raises(ValidationError, match="altitude"):
        tr.verify(altitude=(5.0, 1.0))


def test_verify_reset_reports_shooting_defects(pm):
    t = np.linspace(0.0, 2.0, 9)
    tr0 = simulate(pm, [0, 0, 5, 1, 0, 0], t, np.tile([0.5, 0.0, G], (8, 1)))
    x = tr0.x.copy()
    x[5:, 1] += 0.5                                 # a 0.5 m jump at node 5
    tr = Trajectory(t, x, tr0.u, pm)
    open_loop = tr.verify(reset=False)
    [v] = [v for v in open_loop.violations if v.limit == "dynamics.position"]
    assert v.count == 4
    shooting = tr.verify(reset=True)
    [v] = [v for v in shooting.violations if v.limit == "dynamics.position"]
    assert v.count == 1 and v.time == t[5] and v.value == pytest.approx(0.5)
    assert "per interval" in str(shooting)


def test_verify_finds_spline_overshoot_between_nodes(quad_model):
    m = quad_model
    tmax = m.vehicle.thrust_max
    node_u = np.full((6, 4), 0.99 * tmax)
    node_u[3] = 0.6 * tmax                          # the spline rings above tmax nearby
    tr = simulate(m, m.hover_state(), np.linspace(0.0, 0.5, 6), node_u, interpolation="cubic")
    assert np.all(tr.u <= tmax)
    report = tr.verify()
    over = [v for v in report.violations if v.limit.startswith("thrust") and ".max" in v.limit]
    assert over and all(v.time not in tr.t for v in over)
    assert tr.thrust_range[1] > tmax


def test_verify_a_consistent_trajectory_is_ok(quad_model):
    report = hover(quad_model, duration=3.0).verify(tol=1e-9)
    assert report.ok and bool(report)
    assert report.state_errors["attitude"] < 1e-12
    assert str(report).startswith("feasible")
    assert isinstance(report, FeasibilityReport)


def test_verify_rejects_bad_options(pm):
    tr = hover(pm)
    with pytest.raises(ValidationError, match="tol must be > 0"):
        tr.verify(tol=0.0)
    with pytest.raises(RiskoptTypeError):
        verify("not a trajectory")


def test_violation_is_frozen_and_readable():
    v = Violation("speed", 2.0, 16.0, 15.0, 1.0, "m/s", 2)
    assert str(v) == "speed violated at t = 2 s: 16 m/s > 15 m/s (by 1 m/s; 2 samples)"
    with pytest.raises(AttributeError):
        v.amount = 3.0
    low = Violation("altitude.min", 1.0, -1.0, 0.5, 1.5, "m")
    assert "-1 m < 0.5 m" in str(low)


def test_simulate_matches_the_analytic_point_mass(pm):
    f = np.array([1.0, -2.0, G + 0.5])
    tr = simulate(pm, np.zeros(6), np.linspace(0.0, 3.0, 4), np.tile(f, (3, 1)))
    acc = f - [0.0, 0.0, G]
    assert np.allclose(tr.x[:, :3], np.outer(tr.t ** 2 / 2, acc), atol=1e-9)
    assert tr.energy() == pytest.approx(3.0 * float(pm.power(f)), rel=1e-12)
    assert tr.power().shape == (4,)


def test_battery_of_a_trajectory_for_a_named_vehicle():
    m = PointMass(vehicle("crazyflie"))
    s = hover(m, duration=1.0).battery(dt=0.1)
    assert len(s.t) == 11 and 0.0 < 100 - s.final_percent
    assert s.final_percent < 100 * (1 - m.vehicle.battery.initial_charge_used
                                    / m.vehicle.battery.capacity)


@pytest.fixture(scope="module")
def fig10():
    import riskopt

    return riskopt.load_problem("problems/paper-fig10-overlap.yaml")


def _passes_default_verify_and_reports_the_drift(tr, **kw):
    report = tr.verify(**kw)
    assert report.ok, str(report)
    assert report.reset and report.max_position_error <= 1e-3
    strict = tr.verify(reset=False, **kw)                      # the old default
    assert report.open_loop_drift == pytest.approx(strict.max_position_error, rel=1e-9)
    assert report.open_loop_drift_time == strict.open_loop_drift_time
    assert strict.ok == (strict.max_position_error <= 1e-3 and report.ok)
    assert "Open-loop drift" in str(report) and "a figure, not a check" in str(report)
    return report, strict


def test_the_planners_fig10_quadrotor_plan_passes_the_default_verify(fig10):
    """Finding 6 of issue 14: verify() said NOT feasible (0.0465 m open-loop drift) for the
    planner's own verified fig10 trajectory.  The default now checks what the planner
    certifies; the drift is reported as a figure."""
    import riskopt

    res = riskopt.plan(fig10, model="quadrotor")
    assert res.status.has_solution
    report, strict = _passes_default_verify_and_reports_the_drift(
        res.trajectory, terrain=fig10.terrain)
    assert report.open_loop_drift > 1e-3 and not strict.ok      # what the old default said


def test_smoothed_fig10_safest_path_passes_the_default_verify(fig10):
    import riskopt

    sp = riskopt.safest_path(fig10.zones, fig10.start, fig10.goal, clearance=1.0,
                             terrain=fig10.terrain)
    tr = riskopt.smooth(sp, "rpg-quad", altitude=30.0).trajectory
    report, strict = _passes_default_verify_and_reports_the_drift(tr)
    assert report.open_loop_drift > 1e-3 and not strict.ok
