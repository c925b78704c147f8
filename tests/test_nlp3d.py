"""The NLP in altitude and time (issue 17) with hard zones as constraints (issue 16).

Each returned trajectory is checked by an oracle written here: the flown curve sampled every
millisecond against the zones' own definitions (centre ``c0 + v t``, radius ``r0 + g t``,
windows ``[t0, t1)``, floor < z < ceiling), independent of the planner's check.
"""

from __future__ import annotations

import numpy as np

from riskopt.problem import Problem
from riskopt.trajopt.ocp import Planner
from riskopt.trajopt.ocp.classes import label
from riskopt.zones import CircleZone

FAST = {"risk": 0.0, "time": 1.0, "energy": 0.0}


def inside_hard(traj, zones) -> np.ndarray:
    """Per hard zone: the deepest plan-view penetration (m, > 0 inside) over samples 1 ms
    apart while the zone is active and the height is in its band."""
    t = np.arange(traj.t[0], traj.t[-1], 1e-3)
    p = traj.sample(t)[:, 0:3]
    out = []
    for z in zones:
        if not z.hard:
            continue
        c = np.asarray(z.center) + t[:, None] * np.asarray(z.velocity)
        r = z.radius + z.growth * t
        d = np.hypot(p[:, 0] - c[:, 0], p[:, 1] - c[:, 1])
        act = np.zeros(len(t), bool) if z.active else np.ones(len(t), bool)
        for t0, t1 in (z.active or ()):
            act |= (t >= t0) & (t < t1)
        live = act & (p[:, 2] > z.floor) & (p[:, 2] < z.ceiling) & (r > 0)
        out.append(float(np.max(np.where(live, r - d, -np.inf), initial=-np.inf)))
    return np.array(out)


def check_result(res, problem, band):
    assert res.status.has_solution and not res.status.is_fallback, res.message
    assert res.report.ok, str(res.report)
    assert np.all(inside_hard(res.trajectory, problem.zones) < 0)
    z = res.trajectory.sample(np.linspace(0, res.time, 2000))[:, 2]
    assert z.min() >= band[0] - 1e-6 and z.max() <= band[1] + 1e-6
    assert res.homotopy == label(res.trajectory, problem)
    assert res.risk == 0.0


def test_over_where_climbing_is_cheaper():
    # a wide no-fly zone with a low ceiling across the route; the band reaches above it
    zone = CircleZone([30, 0], 12.0, hard=True, ceiling=14)
    p = Problem("over", [zone], start=[0, 0], goal=[60, 0],
                altitude={"min": 10, "max": 25}, vehicle="crazyflie")
    res = Planner(p, model="point-mass", nodes=16).solve(
        weights={"risk": 0.0, "time": 1.0, "energy": 0.001})
    check_result(res, p, (10, 25))
    assert res.homotopy == "over"
    # the round classes were considered and are worse on the full objective
    rounds = [c for c in res.candidates if c.stage != "seed" and c.homotopy.startswith("round")
              and c.success]
    assert rounds and min(c.objective for c in rounds) > res.objective
    # over means: above the ceiling wherever it is above the zone's disk
    t = np.linspace(0, res.time, 4000)
    q = res.trajectory.sample(t)
    above_disk = np.hypot(q[:, 0] - 30, q[:, 1]) < 12
    assert above_disk.any() and np.all(q[above_disk, 2] >= 14)


def test_wait_where_the_zone_passes():
    # a prohibited zone active for the first 3 s right on a short route: going round is long
    zone = CircleZone([20, 0], 12.0, hard=True, active=[[0, 3]])
    p = Problem("wait", [zone], start=[0, 0], goal=[40, 0], altitude=10, vehicle="crazyflie")
    res = Planner(p, model="point-mass", nodes=16).solve(weights=FAST)
    check_result(res, p, (9, 11))
    assert res.homotopy == "wait"
    # it crosses the zone's ground after the window closed
    t = np.linspace(0, res.time, 4000)
    q = res.trajectory.sample(t)
    on_ground = np.hypot(q[:, 0] - 20, q[:, 1]) < 12
    assert on_ground.any() and t[on_ground].min() >= 3.0


def test_moving_hard_zone_is_avoided_in_space_time():
    # a drifting cell crossing the route from the side
    cell = CircleZone([25, -30], 6.0, hard=True, velocity=(0, 6.0), growth=0.2)
    p = Problem("drift", [cell], start=[0, 0], goal=[50, 0], altitude=10, vehicle="crazyflie")
    res = Planner(p, model="point-mass", nodes=16).solve(weights=FAST)
    check_result(res, p, (9, 11))
    assert res.homotopy in ("ahead", "wait", "round-left", "round-right")
