"""Hard (no-fly) zones: the exact check of the continuous curve against an independent dense
sampling oracle, and (below) planners, smoothing, verify, exporters and the command line."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from riskopt.dynamics import PointMass, Trajectory, verify
from riskopt.dynamics.hardzones import hard_zone_check, path_hard_zone_check
from riskopt.zones import CircleZone, PolygonZone, ZoneSet

# ----------------------------------------------------------------------------- the oracle


def _oracle(tr: Trajectory, zones: ZoneSet, margin: float, n: int = 400_001):
    """Dense sampling of the flown curve (Trajectory.sample, the curve itself): per hard zone,
    (first time within zone + margin, deepest penetration), honouring bands, motion, windows."""
    tt = np.linspace(tr.t[0], tr.t[-1], n)
    p = tr.sample(tt)[:, 0:3]
    out = {}
    for j, z in enumerate(zones):
        if not z.hard:
            continue
        if isinstance(z, CircleZone):
            c = z.center[None, :] + tt[:, None] * z.velocity[None, :]
            r = z.radius + z.growth * tt
            alive = r > 0
            depth = r + margin - np.hypot(p[:, 0] - c[:, 0], p[:, 1] - c[:, 1])
            depth = np.where(alive, depth, -np.inf)
        else:
            pts = shapely.points(p[:, 0], p[:, 1])
            dist = shapely.distance(z.polygon.exterior, pts)
            inside = shapely.contains(z.polygon, pts)
            depth = margin + np.where(inside, dist, -dist)
        band = (p[:, 2] > z.floor - margin) & (p[:, 2] < z.ceiling + margin)
        act = np.ones(n, dtype=bool)
        if z.active is not None:
            act = np.zeros(n, dtype=bool)
            for t0, t1 in z.active:
                act |= (tt >= t0) & (tt < t1)
        depth = np.where(band & act, depth, -np.inf)
        if depth.max() > 0:
            out[j] = (float(tt[np.argmax(depth > 0)]), float(depth.max()))
        else:
            out[j] = (None, float(depth.max()))
    return out, float(tt[1] - tt[0])


def _random_trajectory(rng, n_nodes=6, span=40.0, z=(20.0, 60.0)):
    m = PointMass()
    t = np.cumsum(np.r_[0.0, rng.uniform(2.0, 6.0, n_nodes - 1)])
    pos = np.column_stack([np.linspace(0, span, n_nodes) + rng.normal(0, 3, n_nodes),
                           rng.normal(0, 6, n_nodes), rng.uniform(*z, n_nodes)])
    vel = rng.normal(0, 3, (n_nodes, 3))
    x = np.column_stack([pos, vel])
    return Trajectory(t, x, np.tile([0, 0, 9.81], (n_nodes - 1, 1)), m)


def _random_zones(rng):
    zs = []
    for _ in range(4):
        kw = {}
        if rng.random() < 0.4:
            kw["floor"], kw["ceiling"] = sorted(rng.uniform(10, 70, 2))
        if rng.random() < 0.3:
            a = rng.uniform(0, 15)
            kw["active"] = [[a, a + rng.uniform(3, 12)]]
        if rng.random() < 0.3:
            kw["velocity"] = tuple(rng.normal(0, 1.0, 2))
            kw["growth"] = float(rng.normal(0, 0.2))
        zs.append(CircleZone(rng.uniform([0, -10], [40, 10]), rng.uniform(2, 7), hard=True,
                             **kw))
    cx, cy = rng.uniform([0, -10], [40, 10])
    ang = np.sort(rng.uniform(0, 2 * np.pi, 5))
    rad = rng.uniform(2, 7, 5)
    ring = np.column_stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)])
    pkw = {}
    if rng.random() < 0.5:
        pkw["ceiling"] = float(rng.uniform(25, 60))
    zs.append(PolygonZone(ring, hard=True, **pkw))
    zs.append(CircleZone([20, 0], 30.0))          # soft: never a violation
    return ZoneSet(zs)


@pytest.mark.parametrize("seed", range(12))
def test_exact_check_matches_dense_oracle(seed):
    rng = np.random.default_rng(seed)
    tr = _random_trajectory(rng)
    zs = _random_zones(rng)
    margin = float(rng.choice([0.0, 0.5, 1.5]))
    chk = hard_zone_check(tr, zs, margin=margin)
    oracle, dt = _oracle(tr, zs, margin)
    speed = float(np.max(np.linalg.norm(tr.sample(np.linspace(tr.t[0], tr.t[-1], 2001))[:, 3:6],
                                        axis=1)))
    got = {h.zone: h for h in chk.hits}
    assert len(zs) - 1 not in got                      # the soft zone is never a hit
    for j, (t_in, depth) in oracle.items():
        if abs(depth) < 2e-3 * max(1.0, speed):        # a grazing pass: either answer is fine
            continue
        if t_in is None:
            assert j not in got, (j, got[j])
        else:
            assert j in got, (j, t_in, depth)
            assert abs(got[j].time - t_in) <= 2 * dt + 1e-9
            assert got[j].depth == pytest.approx(depth, rel=0.05, abs=0.05)
    assert chk.ok == (not got)


def test_leg_between_outside_waypoints_is_caught():
    """Both nodes are outside the zone; the cubic leg between them cuts it."""
    m = PointMass()
    x = [[0, -6, 30, 4, 6, 0], [20, -6, 30, 4, -6, 0]]          # bows up to y = -1.5
    tr = Trajectory([0.0, 5.0], x, [[0, 0, 9.81]], m)
    zone = CircleZone([10, 0], 2.0, hard=True, identifier="R-1")
    assert np.all(np.hypot(*(tr.positions[:, 0:2] - zone.center).T) > 2.0 + 1.0)
    chk = hard_zone_check(tr, [zone], margin=0.2)
    assert not chk.ok and chk.first.zone == 0 and "R-1" in chk.first.label
    rep = verify(tr, zones=[zone], margin=0.2, reset=True)
    assert not rep.ok and any(v.limit.startswith("hard_zone") for v in rep.violations)
    assert rep.hard_zones is not None and not rep.hard_zones.ok
    # the same leg as the straight chord between the waypoints would have missed it
    assert path_hard_zone_check(tr.positions, [zone], margin=0.2).ok


def test_bands_and_windows():
    m = PointMass()
    x = [[0, 0, 50, 2, 0, 0], [20, 0, 50, 2, 0, 0]]
    tr = Trajectory([0.0, 10.0], x, [[0, 0, 9.81]], m)
    below = CircleZone([10, 0], 2.0, hard=True, ceiling=40)
    assert hard_zone_check(tr, [below]).ok
    assert not hard_zone_check(tr, [below], margin=11).ok          # margin is vertical too
    later = CircleZone([10, 0], 2.0, hard=True, active=[[6.5, 100]])  # there at t in [4, 6]
    assert hard_zone_check(tr, [later]).ok
    sooner = CircleZone([10, 0], 2.0, hard=True, active=[[5.5, 100]])
    chk = hard_zone_check(tr, [sooner])
    assert not chk.ok and chk.first.time == pytest.approx(5.5)
    # departure later than the trajectory's t = 0: the windows shift
    assert not hard_zone_check(tr, [later], time_offset=2.0).ok


# ----------------------------------------------------------------------------- planners

from riskopt import Problem, Rectangle  # noqa: E402
from riskopt.planners.dispatch import plan_path  # noqa: E402
from riskopt.planners.hard import HardStatus, hard_margin  # noqa: E402
from riskopt.strategies import run_strategy  # noqa: E402
from riskopt.trajopt.smoothing import smooth  # noqa: E402

_MIDDLE = CircleZone([10, 0], 2.0, hard=True)


def _wall(hard_middle: bool, all_hard: bool = False, **kw) -> Problem:
    """Nine overlapping zones across the terrain; the middle one nearly weightless."""
    zones = [CircleZone([10, y], 2.0, weight=1e-6 if y == 0 else 1.0,
                        hard=all_hard or (hard_middle and y == 0), identifier=f"W{y:+d}", **kw)
             for y in range(-12, 13, 3)]
    return Problem("wall", zones, start=[0, 0], goal=[20, 0], terrain=Rectangle(-1, 21, -13, 13),
                   vehicle="crazyflie", altitude=5)


def _crosses(path_or_traj, zone=_MIDDLE, margin=0.0) -> bool:
    if isinstance(path_or_traj, Trajectory):
        return not hard_zone_check(path_or_traj, [zone], margin=margin).ok
    return not path_hard_zone_check(path_or_traj, [zone], margin=margin).ok


@pytest.mark.parametrize("strategy", ["safest", "rectilinear"])
def test_planners_route_around_a_hard_zone_the_soft_one_crosses(strategy):
    soft = _wall(False)
    path, _, status = plan_path(soft, strategy)
    assert _crosses(path), "the weightless soft zone is the cheap crossing"
    hard = _wall(True)
    path, raw, status = plan_path(hard, strategy)
    assert status != "infeasible"
    m = hard_margin(hard)
    assert not _crosses(path, margin=m)
    # dense oracle on the path itself: every sampled point outside the zone plus margin
    pts = path.sample(1e-3)
    assert np.min(np.hypot(pts[:, 0] - 10, pts[:, 1])) >= 2.0 + m - 1e-3


def test_safest_flight_keeps_out_and_risk_counts_soft_zones_only():
    res = run_strategy(_wall(True), "safest")
    assert res.hard_zones is not None and res.hard_zones.ok and res.verified
    m = hard_margin(_wall(True))
    tt = np.linspace(res.trajectory.t[0], res.trajectory.t[-1], 200_001)
    p = res.trajectory.sample(tt)[:, 0:2]
    assert np.min(np.hypot(p[:, 0] - 10, p[:, 1])) >= 2.0 + m - 1e-6
    # the risk is the flight's exposure to the soft zones alone
    soft = ZoneSet([z for z in _wall(True).zones if not z.hard])
    assert res.risk == pytest.approx(res.trajectory.exposure(soft, "profile").total, rel=1e-9)


def test_wall_of_hard_zones_is_infeasible_and_named():
    prob = _wall(True, all_hard=True)
    for strategy in ("safest", "rectilinear", "straight", "boundary"):
        path, raw, status = plan_path(prob, strategy)
        assert status == "infeasible" and raw.status is HardStatus.INFEASIBLE
        assert not raw.status.has_solution
        assert sorted(raw.blocking) == list(range(9))          # the whole wall
        assert "W+0" in raw.message or "W-3" in raw.message or "W+3" in raw.message
    res = run_strategy(prob, "safest")
    assert not res.hard_zones_clear and res.fallback_or_worse and not res.verified
    assert res.status.startswith("infeasible")
    assert any(s is HardStatus.INFEASIBLE for s in res.statuses)


def test_band_out_of_the_flight_does_not_block_and_in_band_does():
    above = _wall(True, all_hard=True, floor=50)            # the flight is at 5 m
    path, _, status = plan_path(above, "safest")
    assert status != "infeasible" and _crosses(path)        # flies under the wall
    res = run_strategy(above, "straight")
    assert res.hard_zones_clear and res.verified
    below = _wall(True, all_hard=True, ceiling=10)          # up to 10 m: blocks
    assert plan_path(below, "safest")[2] == "infeasible"


def test_windowed_hard_zones_are_planned_always_active_and_cleared_by_times():
    # the wall exists only from 1000 s on: planned as an obstacle (infeasible in plan view),
    # but the flight (a few seconds) is long past before it appears: accepted by its times
    late = _wall(True, all_hard=True, active=[[1000, 2000]])
    assert plan_path(late, "straight")[2] == "infeasible"
    res = run_strategy(late, "straight")
    assert res.hard_zones_clear and not any(s is HardStatus.INFEASIBLE for s in res.statuses)
    assert not res.fallback_or_worse and res.verified
    assert "by the flight's altitude and times" in res.status
    early = _wall(True, all_hard=True, active=[[0, 2000]])
    assert not run_strategy(early, "straight").hard_zones_clear


@pytest.mark.parametrize("zone", [CircleZone([8.8, 1.2], 0.8, hard=True),
                                  PolygonZone([[8, 0.5], [9.5, 0.5], [9.5, 2], [8, 2]],
                                              hard=True)])
def test_smoothing_corridor_cannot_cut_a_hard_corner(zone):
    path = [[0, 0], [10, 0], [10, 10]]              # the corner's inside is within the corridor
    cut = smooth(path, "crazyflie", corridor=1.5, altitude=1.0)
    assert _crosses(cut.trajectory, zone, 0.1), "without carving the curve cuts the corner"
    res = smooth(path, "crazyflie", corridor=1.5, altitude=1.0, keep_out=[zone],
                 keep_out_margin=0.1)
    assert res.status.has_solution and not _crosses(res.trajectory, zone, 0.1)
    assert res.max_deviation <= 1.5


# ----------------------------------------------------------------------------- exporters, CLI

import json  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path as FsPath  # noqa: E402

from riskopt import io as rio  # noqa: E402
from riskopt.errors import ExportError  # noqa: E402
from riskopt.geometry import Path, Straight  # noqa: E402
from riskopt.problem import Origin, load_problem  # noqa: E402

ROOT = FsPath(__file__).resolve().parents[1]


@pytest.mark.parametrize("fmt", rio.formats())
def test_every_exporter_refuses_a_flight_through_a_hard_zone(fmt, tmp_path):
    prob = Problem("x", [CircleZone([10, 0], 2.0, hard=True, identifier="NFZ-9")],
                   start=[0, 0], goal=[20, 0], altitude=5, vehicle="crazyflie",
                   origin=Origin(45.0, 7.0, 300.0))
    sm = smooth([[0, 0], [20, 0]], "crazyflie", altitude=5.0)        # straight through it
    target = sm if fmt == "crazyflie" else sm.trajectory
    out = tmp_path / f"f{rio.writer(fmt).suffix}"
    with pytest.raises(ExportError, match=r"NFZ-9.*t = [0-9.]+ s"):
        rio.export(target, out, format=fmt, problem=prob)
    assert not out.exists()
    rep = rio.export(target, out, format=fmt, problem=prob, allow_hard_zones=True)
    assert out.exists() and any("DESPITE" in n for n in rep.notes)
    # a path (no times) is checked too, at the problem's altitude
    if not rio.writer(fmt).needs_trajectory:
        with pytest.raises(ExportError, match="NFZ-9"):
            rio.export(Path([Straight([0, 0], [20, 0])]), tmp_path / f"p{rio.writer(fmt).suffix}",
                       format=fmt, problem=prob)
    # a flight clear of it is written
    clear = smooth([[0, 5], [20, 5]], "crazyflie", altitude=5.0)
    rio.export(clear if fmt == "crazyflie" else clear.trajectory,
               tmp_path / f"ok{rio.writer(fmt).suffix}", format=fmt, problem=prob)


def _cli(*args):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "riskopt", *args], capture_output=True,
                          text=True, env=env, timeout=600, cwd=ROOT)


def test_problem_file_and_cli(tmp_path):
    prob = load_problem(ROOT / "problems" / "hard-nofly.yaml")
    assert prob.zones.hard.tolist() == [True, True, True, False]
    ok = _cli("solve", "problems/hard-nofly.yaml", "--strategy", "safest", "--json")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    s = json.loads(ok.stdout)
    assert s["hard_zones_clear"] and s["verified"]
    bad = _cli("solve", "problems/hard-nofly.yaml", "--strategy", "straight", "--out",
               str(tmp_path), "--export", "csv")
    assert bad.returncode == 1 and "Traceback" not in bad.stderr
    assert "infeasible" in bad.stdout and "EVT-1" in bad.stdout
    assert "refusing to write" in bad.stdout and not list(tmp_path.glob("*.csv"))
    forced = _cli("solve", "problems/hard-nofly.yaml", "--strategy", "straight", "--out",
                  str(tmp_path), "--export", "csv", "--allow-hard-zones")
    assert forced.returncode == 1 and list(tmp_path.glob("*.csv"))    # written, still exit 1


def test_cli_wall_blocks_every_route(tmp_path):
    f = _wall(True, all_hard=True).save(tmp_path / "wall.yaml")
    res = _cli("solve", str(f), "--strategy", "safest")
    assert res.returncode == 1 and "infeasible" in res.stdout
    assert "a wall of 9 hard zones" in res.stdout and "W+0" in res.stdout.replace("\n", "")
