"""riskopt.replan: receding-horizon replanning in closed loop (issue 15).

Oracles are independent of the replanner: the flown rigid-body states of the tracking
simulator, sampled densely (500 Hz, refined by linear interpolation to 1 cm), against the zone
in the test's own geometry; no timing is asserted (speed lives in bench_replan.py).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import riskopt
from riskopt.errors import RiskoptTypeError, ValidationError
from riskopt.problem import Problem
from riskopt.replan import Replanner, ReplanOptions, ReplanStatus, fly
from riskopt.zones import CircleZone, PolygonZone

APPEAR = 1.5                                   # s: the storm cell pops up across the route
STORM = ((32.0, 0.5), 6.0)                     # centre, radius (m)
GOAL = (55.0, 0.0)


def _problem() -> Problem:
    return Problem("storm", [CircleZone([15, -12], 4.0)], start=[0, 0], goal=list(GOAL),
                   altitude=10, vehicle="rpg-quad")


def _zones(t: float):
    known = [CircleZone([15, -12], 4.0)]
    return known + [CircleZone(*STORM)] if t >= APPEAR else known


def _dense(times: np.ndarray, xy: np.ndarray, step: float = 0.01):
    """The flown polyline refined so consecutive points are at most ``step`` m apart."""
    out_t, out_p = [times[:1]], [xy[:1]]
    for j in range(len(times) - 1):
        n = max(1, int(np.ceil(np.hypot(*(xy[j + 1] - xy[j])) / step)))
        s = np.arange(1, n + 1) / n
        out_t.append(times[j] + s * (times[j + 1] - times[j]))
        out_p.append(xy[j] + s[:, None] * (xy[j + 1] - xy[j]))
    return np.concatenate(out_t), np.concatenate(out_p)


@pytest.fixture(scope="module")
def flight():
    rp = Replanner(_problem(), horizon=3.0)
    return rp, fly(rp, zones=_zones)


def test_storm_cell_blocks_the_route_it_appears_on(flight):
    """The scenario is meaningful: when the storm appears, the straight line from the drone to
    the goal crosses it (the drone must go round)."""
    _, f = flight
    k = int(np.searchsorted(f.times, APPEAR))
    a, b = f.positions[k, :2], np.array(GOAL)
    c, r = np.array(STORM[0]), STORM[1]
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    line = a + s * (b - a)
    assert np.min(np.hypot(*(line - c).T)) < 0.5 * r
    assert a[0] < c[0] - r - 5.0                       # and it is still well ahead


def test_closed_loop_reaches_the_goal_without_entering_the_new_zone(flight):
    rp, f = flight
    assert f.arrived
    end = f.positions[-1]
    assert np.hypot(*(end[:2] - np.array(GOAL))) <= rp.options.goal_tolerance
    assert np.linalg.norm(f.states[-1, 3:6]) <= rp.options.goal_tolerance
    t, xy = _dense(f.times, f.positions[:, :2])
    after = t >= APPEAR
    dist = np.hypot(*(xy[after] - np.array(STORM[0])).T)
    assert dist.min() > STORM[1]                       # never inside the storm cell
    other = np.hypot(*(xy - np.array([15.0, -12.0])).T)
    assert other.min() > 4.0                           # nor the zone known from the start
    # the flown path's risk, by the test's own quadrature of the linear profile
    # w max(0, r - d) per metre, over the refined polyline: zero
    ds = np.hypot(*np.diff(xy, axis=0).T)
    mid = 0.5 * (xy[1:] + xy[:-1])
    rho = np.maximum(0.0, STORM[1] - np.hypot(*(mid - np.array(STORM[0])).T))
    assert float(np.sum(rho[after[1:]] * ds[after[1:]])) == 0.0
    assert f.risk == 0.0


def test_replans_at_ten_hertz_and_goes_round_the_new_zone(flight):
    rp, f = flight
    steps = f.steps
    times = np.array([s.time for s in steps])
    assert np.allclose(np.diff(times), rp.options.period)          # one replan per 0.1 s
    assert len(steps) == len(f.plans)
    changed = [s.time for s in steps if s.zones_changed]
    assert changed and abs(changed[0] - APPEAR) < rp.options.period
    assert all(s.status.has_solution for s in steps)
    # each plan starts where and when the drone was: the replanner re-plans from the state
    for plan, s in zip(f.plans, steps, strict=True):
        k = int(np.argmin(np.abs(f.times - s.time)))
        assert plan.t[0] == pytest.approx(s.time)
        assert np.allclose(plan.x[0, :3], f.positions[k], atol=1e-9)
    # after the storm appears, the plans predict a path that stays out of it too
    for plan, s in zip(f.plans, steps, strict=True):
        if s.time >= APPEAR:
            p = plan.sample(np.linspace(plan.t[0], plan.t[-1], 301))[:, :2]
            assert np.hypot(*(p - np.array(STORM[0])).T).min() > STORM[1]


def test_a_moving_growing_zone_is_predicted_and_never_entered():
    """A zone with a known drift and growth crosses the route as the drone gets there: the
    flown path, against the zone where it was at each instant, stays out of it."""
    zone = CircleZone([30, 12], 4.0, velocity=(0, -2.0), growth=0.2)
    p = Problem("crossing", [zone], start=[0, 0], goal=list(GOAL), altitude=10,
                vehicle="rpg-quad")
    rp = Replanner(p)
    f = fly(rp)
    assert f.arrived
    t, xy = _dense(f.times, f.positions[:, :2])
    # the test's own geometry of the moving disk: centre c0 + v t, radius r0 + g t
    centre = np.array([30.0, 12.0]) + t[:, None] * np.array([0.0, -2.0])
    radius = 4.0 + 0.2 * t
    assert np.min(np.hypot(*(xy - centre).T) - radius) > 0.0
    # meaningful: when the drone reached x = 30, the route's point (30, 0) was inside the zone
    k = int(np.argmax(xy[:, 0] >= 30.0))
    assert np.hypot(30.0 - centre[k, 0], 0.0 - centre[k, 1]) < radius[k]
    assert f.risk == 0.0


def test_a_budget_too_small_for_any_solve_still_returns_flyable_plans():
    p = Problem("hop", [], start=[0, 0], goal=[20, 0], altitude=10, vehicle="rpg-quad")
    rp = Replanner(p, options=ReplanOptions(budget=1e-7, max_iter=1))
    x = rp.initial_state()
    x[3] = 2.0                                                      # moving at 2 m/s
    plan = rp.step(0.0, x)
    assert isinstance(plan, riskopt.Trajectory)
    assert rp.history[0].status is ReplanStatus.BRAKING
    assert rp.history[0].status.is_fallback and rp.history[0].status.has_solution
    # braking really stops: the plan's end is (nearly) at rest, re-simulated independently
    sim = riskopt.simulate(plan.model, plan.x[0], plan.t, plan.u, interpolation="linear")
    assert np.linalg.norm(sim.x[-1, 3:6]) < 1e-2
    assert np.allclose(sim.x[:, :3], plan.x[:, :3], atol=1e-3)
    later = rp.step(0.1, plan.sample(0.1))
    assert later.t[0] == pytest.approx(0.1)
    assert rp.history[1].status.has_solution
    assert len(rp.history) == 2


def test_bad_inputs_name_the_field():
    p = _problem()
    with pytest.raises(ValidationError, match="zones"):
        Replanner(Problem("poly", [PolygonZone([[5, -1], [7, -1], [6, 1]])], start=[0, 0],
                          goal=[10, 0], altitude=10))
    rp = Replanner(p, options=ReplanOptions(nodes=5, horizon=1.0))
    with pytest.raises(ValidationError, match="state"):
        rp.step(0.0, [0.0, 1.0])
    rp.step(1.0, rp.initial_state())
    with pytest.raises(ValidationError, match="t must not be before"):
        rp.step(0.5, rp.initial_state())
    with pytest.raises(ValidationError, match="horizon"):
        Replanner(p, horizon=-1.0)
    with pytest.raises(ValidationError, match="period"):
        ReplanOptions(period=5.0, horizon=1.0)
    with pytest.raises(RiskoptTypeError, match="options"):
        Replanner(p, options={"nodes": 5})


def test_replanner_is_exported_lazily():
    assert riskopt.Replanner is Replanner and "Replanner" in riskopt.__all__
    code = ("import sys, riskopt; assert 'riskopt.replan' not in sys.modules; "
            "riskopt.Replanner; assert 'riskopt.replan' in sys.modules; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.stdout.strip() == "ok", out.stderr
