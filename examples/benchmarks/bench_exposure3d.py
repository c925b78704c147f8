"""Benchmark: the cost of bands and time in the exact exposure, against the planar static case.

One seeded scene: a climbing, weaving flight (a :class:`~riskopt.dynamics.Trajectory` of cubic
Hermite pieces, 20 -> 120 m over 600 m) through ``k`` circle zones.  Every row computes the exact
risk of that same trajectory against the same circles (centres, radii, profiles), adding one
attribute at a time, and its baseline is the planar static case (the same circles with no band,
no motion, no windows) timed in the same process:

* ``bands``: floors and ceilings that the climb crosses (each zone's band is a root of z(u));
* ``moving``: every circle drifting at 2-6 m/s (a swept candidate box, the moving root);
* ``growing``: every circle growing at 0.2-1 m/s (moving and growing);
* ``windows``: two activity windows per zone (exact cuts);
* ``all``: bands, motion, growth and windows together.

The closed forms along straight legs (:func:`riskopt.exposure3d.legs_exposure`) are timed the
same way on the trajectory's 1 cm polyline, against :func:`riskopt.exposure.path_exposure` of
its plan view (the planar static closed forms).  ``ratio`` is ``baseline_s / median_s`` (below 1:
the new dimension costs that factor); ``error_bound`` is the exact risk's stated bound.

Run ``python examples/benchmarks/bench_exposure3d.py [--quick]``; ``run(quick)`` returns the rows.
"""

from __future__ import annotations

import os
import sys

import numpy as np
from _common import format_table, median_time, row

from riskopt.dynamics import PointMass, Trajectory
from riskopt.exposure import path_exposure
from riskopt.exposure3d import legs_exposure
from riskopt.zones import ZoneSet


def scene(k: int, nodes: int, seed: int = 0):
    """The trajectory and the zone arrays (centres, radii, profiles, floors, ceilings,
    velocities, growths)."""
    rng = np.random.default_rng(seed)
    T = 100.0
    t = np.linspace(0.0, T, nodes)
    x = 6.0 * t
    w = 2 * np.pi * 3 / T
    pos = np.column_stack([x, 40.0 * np.sin(w * t), 20.0 + t])
    vel = np.column_stack([np.full(nodes, 6.0), 40.0 * w * np.cos(w * t), np.ones(nodes)])
    traj = Trajectory(t, np.hstack([pos, vel]), np.zeros((nodes - 1, 3)), PointMass("rpg-quad"))
    centers = np.column_stack([rng.uniform(-20, 620, k), rng.uniform(-60, 60, k)])
    radii = rng.uniform(3.0, 15.0, k)
    profiles = rng.choice(["linear", "uniform", "gaussian"], k).tolist()
    floors = rng.uniform(0.0, 80.0, k)
    ceilings = floors + rng.uniform(10.0, 60.0, k)
    ang = rng.uniform(0, 2 * np.pi, k)
    speed = rng.uniform(2.0, 6.0, k)
    velocities = np.column_stack([speed * np.cos(ang), speed * np.sin(ang)])
    growths = rng.uniform(0.2, 1.0, k)
    return traj, dict(centers=centers, radii=radii, profile=profiles), floors, ceilings, \
        velocities, growths


def windows(zs: ZoneSet, seed: int = 1) -> ZoneSet:
    """The same zones, each active in two windows of the 100 s flight."""
    rng = np.random.default_rng(seed)
    out = []
    for z in zs.zones:
        a = np.sort(rng.uniform(0.0, 100.0, 4))
        out.append(type(z)(**{**_fields(z), "active": [[a[0], a[1]], [a[2], a[3]]]}))
    return ZoneSet(out)


def _fields(z):
    return dict(center=z.center, radius=z.radius, weight=z.weight, profile=z.profile,
                sigma=z.sigma, velocity=z.velocity, growth=z.growth, floor=z.floor,
                ceiling=z.ceiling)


def run(quick: bool = False) -> list[dict]:
    k, nodes = (100, 60) if quick else (400, 200)
    repeats = 3 if quick else 5
    traj, base, floors, ceilings, velocities, growths = scene(k, nodes)
    planar = ZoneSet.from_circles(base["centers"], base["radii"], profile=base["profile"])
    cases = {
        "bands": ZoneSet.from_circles(**base, floors=floors, ceilings=ceilings),
        "moving": ZoneSet.from_circles(**base, velocities=velocities),
        "growing": ZoneSet.from_circles(**base, velocities=velocities, growths=growths),
        "windows": windows(planar),
        "all": windows(ZoneSet.from_circles(**base, floors=floors, ceilings=ceilings,
                                            velocities=velocities, growths=growths)),
    }
    size = f"{nodes - 1} pieces x {k} zones"
    rows = []
    base_s, ref = median_time(lambda: traj.exposure(planar, "profile"), repeats=repeats)
    rows.append(row("exact risk, planar static (baseline)", size, base_s, base_s, None,
                    total=ref.total, error_bound=ref.error_bound))
    for name, zs in cases.items():
        for per in ("distance", "time"):
            s, rep = median_time(lambda zs=zs, per=per: traj.exposure(zs, "profile", per),
                                 repeats=repeats)
            b, _ = median_time(lambda per=per: traj.exposure(planar, "profile", per),
                               repeats=repeats)
            rows.append(row(f"exact risk, {name}, per {per}", size, s, b, None,
                            total=rep.total, error_bound=rep.error_bound))
    times, pts = traj.dense_positions(0.01)
    lsize = f"{len(pts) - 1} legs x {k} zones"
    b, flat = median_time(lambda: path_exposure(pts[:, :2], planar, metric="profile"),
                          repeats=repeats)
    for name in ("bands", "moving"):
        zs = cases[name]
        s, rep = median_time(lambda zs=zs: legs_exposure(pts, zs, times=times, metric="profile"),
                             repeats=repeats)
        rows.append(row(f"closed forms on legs, {name} (baseline: plan view static)", lsize, s, b,
                        None, total=rep.total, planar_total=flat.total))
    return rows


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    before = os.getloadavg()
    rows = run(quick)
    after = os.getloadavg()
    print(f"bench_exposure3d{' --quick' if quick else ''}: load average (1 min) {before[0]:.2f} "
          f"before, {after[0]:.2f} after, on {os.cpu_count()} cores; OMP_NUM_THREADS="
          f"{os.environ.get('OMP_NUM_THREADS', 'unset')}\n")
    print(format_table(rows))
