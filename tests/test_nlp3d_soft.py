"""Soft zones in altitude and time in the NLP (issue 17): the reported risk is exact.

The oracle is written here from the zones' definitions (linear density ``w (r(t) - d)``
inside the disk of centre ``c0 + v t`` and radius ``r0 + g t``, counted only for
``floor < z < ceiling``), integrated along the returned trajectory's own cubic Hermite curve
(built here from its node positions and velocities) by adaptive quadrature between the
boundary and band crossings (found by dense sampling and root bracketing).  The class
returned is checked against a brute-force comparison of every verified candidate on the full
objective computed with that oracle.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from riskopt import plan
from riskopt.problem import Problem
from riskopt.trajopt.ocp import Planner
from riskopt.zones import CircleZone


def hermite(t, x):
    """Position and velocity of the cubic Hermite curve through nodes (t, x) at times s (n,)."""
    p, v = x[:, 0:3], x[:, 3:6]

    def at(s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        i = np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 2)
        h = (t[i + 1] - t[i])[:, None]
        u = (s - t[i])[:, None]
        u = u / h
        h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, \
            -2 * u**3 + 3 * u**2, u**3 - u**2
        d00, d10, d01, d11 = 6 * u**2 - 6 * u, 3 * u**2 - 4 * u + 1, -6 * u**2 + 6 * u, \
            3 * u**2 - 2 * u
        pos = h00 * p[i] + h10 * h * v[i] + h01 * p[i + 1] + h11 * h * v[i + 1]
        vel = (d00 * p[i] + d01 * p[i + 1]) / h + d10 * v[i] + d11 * v[i + 1]
        return pos, vel
    return at


def oracle_risk(traj, zone: dict) -> float:
    """Risk per distance of the trajectory from one soft linear zone (dict of its fields)."""
    t, x = np.asarray(traj.t), np.asarray(traj.x)
    at = hermite(t, x)
    c0, v = np.asarray(zone["center"], float), np.asarray(zone.get("velocity", (0, 0)), float)
    r0, g, w = zone["radius"], zone.get("growth", 0.0), zone["weight"]
    lo, hi = zone.get("floor", -np.inf), zone.get("ceiling", np.inf)

    def parts(s):
        """(n, 3) signed: inside the disk, below the ceiling, above the floor; r, d, speed."""
        pos, vel = at(s)
        s = np.atleast_1d(s)
        r = r0 + g * s
        d = np.hypot(pos[:, 0] - c0[0] - v[0] * s, pos[:, 1] - c0[1] - v[1] * s)
        f = np.column_stack([r - d, hi - pos[:, 2], pos[:, 2] - lo])
        return f, r, d, np.linalg.norm(vel, axis=1)

    def rho_speed(s):
        f, r, d, speed = parts(s)
        return float(np.where(np.all(f > 0, axis=1), w * (r - d) * speed, 0.0)[0])

    grid = np.unique(np.concatenate([np.linspace(a, b, 200) for a, b in zip(t[:-1], t[1:])]))
    f = parts(grid)[0]
    cuts = set(t.tolist())
    for k in range(3):
        fk = f[:, k]
        for j in np.flatnonzero(np.isfinite(fk[:-1]) & (np.sign(fk[:-1]) != np.sign(fk[1:]))):
            cuts.add(brentq(lambda s, k=k: parts(s)[0][0, k], grid[j], grid[j + 1],
                            xtol=1e-14))
    cuts = np.array(sorted(cuts))
    # pieces where the zone is nowhere near contribute nothing
    total = 0.0
    for a, b in zip(cuts[:-1], cuts[1:]):
        mid = parts(np.linspace(a, b, 5))[0]
        if b > a and np.any(np.all(mid > 0, axis=1)):
            total += quad(rho_speed, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0]
    return total


def brute_force_class(res, zone: dict, w: dict) -> tuple[str, set]:
    """The class of the cheapest solved candidate on the full objective (risk from the
    oracle): every seed itself (a trajectory of the model) and its NLP solutions (explored or
    final) that converged; and the
    set of classes compared."""
    best, seen = None, set()
    for c in res.candidates:
        if c.trajectory is None:
            continue
        if c.stage != "seed" and not c.success:
            continue
        obj = w["risk"] * oracle_risk(c.trajectory, zone) + w["time"] * c.trajectory.duration \
            + w["energy"] * float(c.trajectory.energy())
        seen.add(c.homotopy)
        if best is None or obj < best[0]:
            best = (obj, c.homotopy)
    assert best is not None
    return best[1], seen


def check(problem, zone: dict, w: dict, nodes: int):
    res = Planner(problem, model="point-mass", nodes=nodes).solve(weights=w)
    assert res.status.has_solution and res.report.ok, res.message
    exact = oracle_risk(res.trajectory, zone)
    assert abs(res.risk - exact) <= 1e-8 * max(exact, 1e-300), (res.risk, exact)
    best, seen = brute_force_class(res, zone, w)
    assert len(seen) >= 2, seen                  # a real choice between classes
    assert res.homotopy == best, (res.homotopy, best, seen)
    return res, exact


def test_soft_zone_with_a_ceiling():
    # wide and low enough that dipping into it under the ceiling beats going round
    zone = {"center": [30, 0], "radius": 20.0, "weight": 1.0, "ceiling": 20.0}
    p = Problem("soft-ceiling", [CircleZone(zone["center"], zone["radius"], zone["weight"],
                                            "linear", ceiling=zone["ceiling"])],
                start=[0, 0], goal=[60, 0], altitude={"min": 10, "max": 25}, vehicle="crazyflie")
    res, exact = check(p, zone, {"risk": 0.02, "time": 1.0, "energy": 0.001}, 12)
    # some risk, and less than the part of the footprint flown below the ceiling would give
    q = res.trajectory.sample(np.linspace(0, res.time, 4000))
    over_disk = np.hypot(q[:, 0] - 30, q[:, 1]) < 20
    assert exact > 0 and over_disk.any() and np.any(q[over_disk, 2] >= 20)


def test_soft_moving_cell():
    # reaches the route as the drone gets there
    zone = {"center": [25, -15], "radius": 8.0, "weight": 1.0, "velocity": (0, 6.0),
            "growth": 0.2}
    p = Problem("soft-drift", [CircleZone(zone["center"], zone["radius"], zone["weight"],
                                          "linear", velocity=zone["velocity"],
                                          growth=zone["growth"])],
                start=[0, 0], goal=[50, 0], altitude=10, vehicle="crazyflie")
    res, exact = check(p, zone, {"risk": 0.02, "time": 1.0, "energy": 0.0}, 16)
    assert exact > 0


def test_a_plan_touching_a_hard_zone_is_never_a_success():
    # a flyable straight flight, then the same route with a no-fly zone on it: warm started
    # from that flight and given no iterations, the planner has only trajectories through it
    free = Problem("free", [], start=[0, 0], goal=[40, 0], altitude=10, vehicle="crazyflie")
    base = plan(free, model="point-mass", nodes=10)
    assert base.status.has_solution and base.report.ok
    p = free.replace(zones=[CircleZone([20, 0], 5.0, hard=True, ceiling=30)])
    res = Planner(p, model="point-mass", nodes=10,
                  solver_options={"max_iter": 0}).solve(warm_start=base.trajectory)
    q = res.trajectory.sample(np.linspace(0, res.time, 4000))
    assert np.min(np.hypot(q[:, 0] - 20, q[:, 1])) < 5.0          # it does enter the zone
    assert not res.status.has_solution and not res.report.ok
    assert any(v.limit.startswith("hard_zone") for v in res.report.violations)


def test_gaussian_without_sigma_follows_the_growing_radius():
    # the NLP's smoothed density of a growing gaussian zone whose sigma is unset uses
    # sigma = r(t) / 3, as the zone's own density does
    import casadi as ca

    from riskopt.trajopt.ocp.zones3d import density, zones3d_of
    z = CircleZone([30, 0], 12.0, 2.0, "gaussian", growth=0.5)
    p = Problem("g", [z], start=[0, 0], goal=[60, 0], altitude=10)
    ex = zones3d_of(p, margin=1.0, speed=5.0, checks=3)
    x, y, t = 27.0, 1.0, 8.0
    step, smooth = density(ca, ex, x, y, 10.0, t, 1e-4, 5.0)
    r = 12.0 + 0.5 * t
    d2 = (x - 30) ** 2 + y ** 2
    expected = 2.0 * np.exp(-d2 / (2 * (r / 3) ** 2))
    got = float(ca.DM(step + smooth))
    assert abs(got - expected) <= 1e-6 * expected
    assert abs(float(z.density_at(np.array([[x, y, 10.0]]), t)[0]) - expected) <= 1e-12


def test_smoothed_band_and_window_factors():
    # the NLP's smoothed density of a soft zone with a floor, a ceiling and a window is the
    # zone's density inside both and vanishes outside either (sharp smoothing)
    import casadi as ca

    from riskopt.trajopt.ocp.zones3d import density, zones3d_of
    z = CircleZone([30, 0], 12.0, 1.0, "linear", floor=15, ceiling=40, active=[[5, 9]])
    p = Problem("bw", [z], start=[0, 0], goal=[60, 0], altitude={"min": 10, "max": 50})
    ex = zones3d_of(p, margin=1.0, speed=5.0, checks=3)
    for height, t in ((20.0, 7.0), (12.0, 7.0), (45.0, 7.0), (20.0, 3.0), (20.0, 11.0)):
        step, smooth = density(ca, ex, 27.0, 1.0, height, t, 1e-4, 5.0)
        own = float(z.density_at(np.array([[27.0, 1.0, height]]), t)[0])
        assert abs(float(ca.DM(step + smooth)) - own) <= 1e-4 * max(own, 1.0), (height, t)
