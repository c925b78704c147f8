"""The strategy runner: flown geometric strategies keep their risk, metrics are exact."""

from __future__ import annotations

import numpy as np
import pytest

from riskopt.errors import UnknownNameError
from riskopt.exposure import path_exposure
from riskopt.geometry import Straight
from riskopt.problem import load_problem
from riskopt.strategies import Strategy, companion_risk, plan_path, run_strategy
from riskopt.trajectory import Trajectory
from riskopt.trajopt import PointMass
from riskopt.zones import ZoneSet


@pytest.fixture(scope="module")
def fig8():
    return load_problem("problems/paper-fig8-detour.yaml")


@pytest.mark.parametrize("name", ["boundary", "safest"])
def test_zero_risk_strategies_stay_zero_risk_when_flown(fig8, name):
    res = run_strategy(fig8, name, cruise_speed=8.0)
    assert res.path_risk == 0.0
    assert res.risk == 0.0                       # exact exposure of the flown trajectory
    assert res.min_boundary_distance > 0
    assert res.verified
    assert res.time > 0 and res.energy > 0 and 0 < res.battery_used < 100


def test_straight_metrics_are_the_exact_ones(fig8):
    res = run_strategy(fig8, "straight", cruise_speed=8.0)
    line = Straight(fig8.start, fig8.goal)
    assert res.path_risk == path_exposure(line, fig8.zones).total
    assert res.segment == path_exposure(line, fig8.zones, metric="segment").total
    assert res.risk == pytest.approx(res.trajectory.exposure(fig8.zones).total, rel=1e-12)
    assert res.risk > 0
    # the safest path is longer but has no risk: the trade-off the paper describes
    safe = run_strategy(fig8, "safest", cruise_speed=8.0, verify=False)
    assert safe.length > res.length and safe.risk < res.risk


def test_risk_uses_each_zones_profile_like_the_nlp():
    """A uniform zone's risk is time in zone (its chord), not the linear density's integral."""
    from riskopt.problem import Problem
    from riskopt.zones import CircleZone

    prob = Problem(name="mixed", zones=[CircleZone([3, 0], 1.0, profile="uniform"),
                                        CircleZone([7, 0.5], 1.0)], start=[0, 0], goal=[10, 0])
    res = run_strategy(prob, "straight", fly_path=False)
    line = Straight(prob.start, prob.goal)
    assert res.path_risk == pytest.approx(2.0 + path_exposure(line, prob.zones[1:]).total,
                                          rel=1e-14)         # chord of the uniform zone: 2 r
    assert res.path_risk != path_exposure(line, prob.zones, metric="linear").total


def test_rectilinear_is_theorem_4(fig8):
    from riskopt.planners import best_ray

    path, raw, _ = plan_path(fig8, "rectilinear")
    ref = best_ray(fig8.zones, fig8.terrain, fig8.start, metric="segment")
    assert np.allclose(path.end, ref.exit) and raw.exposure == ref.exposure


def test_companion_counter_by_hand():
    m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
    t = np.linspace(0.0, 10.0, 11)
    x = np.zeros((11, 6))
    x[:, 0] = 8.0 * t
    x[:, 3] = 8.0
    tr = Trajectory(t, x, np.tile([0, 0, 9.81], (10, 1)), m)
    zones = ZoneSet.from_circles([[40.0, 5.0]], [10.0])
    counter, dmin = companion_risk(tr, zones)
    expected = 0.0
    for k in range(21):                           # every 0.5 s over 10 s
        px = 8.0 * 0.5 * k
        d = np.hypot(px - 40.0, 5.0) - 10.0
        if d < 10.0:
            expected += 0.1 * (10.0 - d)
    assert counter == pytest.approx(expected, rel=1e-12)
    assert dmin == pytest.approx(-5.0, abs=1e-9)


def test_strategy_names():
    assert Strategy.coerce("SAFEST") is Strategy.SAFEST
    with pytest.raises(UnknownNameError, match="did you mean 'paper'"):
        Strategy.coerce("papr", "strategy")


def test_long_final_piece_keeps_rotor_thrusts_inside_limits():
    """The study's 3-zone companion configuration, safest path at 8 m/s: a rotor thrust used to
    dip below 0 N between the limit samples of the long final (braking) piece, so the flown
    trajectory failed verify although the smoother reported optimal."""
    from riskopt.study import _problem

    prob = _problem({"blocks": 2, "radii": "fixed", "route": "companion", "seed": 2021})
    res = run_strategy(prob, "safest", cruise_speed=8.0)
    assert res.verified
    assert res.trajectory.u.min() >= res.trajectory.model.vehicle.thrust_min


def test_a_flight_the_battery_cannot_power_is_not_verified():
    """A short zero-risk hop on an rpg-quad whose pack holds a few seconds of flight: the
    flight is dynamically fine but the pack is empty before the end, so it is not verified
    and its status says so (the battery model run here on the flown trajectory)."""
    from riskopt import Problem

    tiny = {"preset": "rpg-quad", "battery": {"capacity": 0.002, "initial_charge_used": 0.0}}
    prob = Problem("short-hop", [], start=[0, 0], goal=[60, 0], vehicle=tiny)
    res = run_strategy(prob, "safest")
    bat = res.trajectory.battery()
    assert bat.depleted and res.battery_used >= bat.percent[0] - 1e-9
    assert not res.verified and "battery DEPLETED" in res.status
    assert res.trajectory.verify(reset=True).ok            # the dynamics alone pass
    roomy = run_strategy(prob.replace(vehicle="rpg-quad"), "safest")
    assert roomy.verified and "DEPLETED" not in roomy.status
