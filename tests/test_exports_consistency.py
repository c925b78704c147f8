"""Exports that agree with themselves (issue 19): the Crazyflie pieces are continuous up to jerk
and within the tolerance on every shipped problem, the PX4 derivatives are the derivatives of
the PX4 position, the WPL file flies the same yaw as the ``.plan``, GeoJSON names its frame."""

from __future__ import annotations

import json
import math
from pathlib import Path as FsPath

import numpy as np
import pytest

import riskopt
from riskopt import exports as ex
from riskopt.dynamics import Trajectory
from riskopt.geometry import Straight

ROOT = FsPath(__file__).resolve().parents[1]
PROBLEMS = sorted((ROOT / "problems").glob("*.yaml"))
ORIGIN = (45.4215, -75.6972, 70.0)


def _joint_jumps(dur: np.ndarray, coef: np.ndarray) -> list[float]:
    """Largest relative jump of position, velocity, acceleration and jerk (x, y, z) at the
    joints of Crazyflie pieces."""
    out = []
    for der in range(4):
        fac = np.array([math.factorial(k) / math.factorial(k - der) if k >= der else 0.0
                        for k in range(8)])
        pw = np.array([max(k - der, 0) for k in range(8)])
        end = np.einsum("k,nkd->nd", fac, coef[:-1] * dur[:-1, None, None]
                        ** pw[None, :, None])[:, 0:3]
        start = fac[der] * coef[1:, der, 0:3]
        scale = 1.0 + np.max(np.abs(np.concatenate([end, start])))
        out.append(float(np.max(np.abs(end - start)) / scale) if len(end) else 0.0)
    return out


@pytest.fixture(scope="module")
def flights():
    """One cheap flyable trajectory per shipped problem: the smoothed straight line from start
    to goal at the problem's altitude (delivery-corridor is the 290 s, 4 km one)."""
    out = {}
    for f in PROBLEMS:
        p = riskopt.load_problem(f)
        a, b = p.endpoints()
        res = riskopt.smooth([list(a)[:2], list(b)[:2]], p.resolved_vehicle,
                             altitude=p.altitude)
        out[f.stem] = res
    return out


@pytest.mark.parametrize("name", [f.stem for f in PROBLEMS])
def test_crazyflie_fit_is_continuous_and_within_tolerance(flights, name, tmp_path):
    traj = flights[name].trajectory           # the bare trajectory: the pieces are fitted
    rep = ex.export(traj, tmp_path / "f.crazyflie.csv", tolerance=0.05)
    assert any(n.startswith("fitted") for n in rep.notes)
    dur, coef = ex.read_crazyflie(rep.path)
    assert len(dur) <= ex.CRAZYFLIE_MAX_PIECES
    assert dur.sum() == pytest.approx(traj.duration, rel=1e-12)
    ts = np.linspace(traj.t[0], traj.t[-1], 5003)
    err = np.max(np.linalg.norm(ex._eval_pieces(dur, coef, ts, traj.t[0])[:, 0:3]
                                - traj.sample(ts)[:, 0:3], axis=1))
    assert rep.max_deviation <= 0.05 and err <= rep.max_deviation + 1e-6, (name, err)
    jumps = _joint_jumps(dur, coef)
    assert max(jumps) < 1e-7, (name, jumps)          # C3: position, velocity, acc, jerk
    # both ends: exact position and velocity
    first, last = ex._eval_pieces(dur, coef, np.array([traj.t[0], traj.t[-1]]), traj.t[0])
    np.testing.assert_allclose(first[0:3], traj.x[0, 0:3], atol=1e-6)
    np.testing.assert_allclose(last[0:3], traj.x[-1, 0:3], atol=1e-6)


def test_crazyflie_long_flight_is_no_longer_km_off(flights, tmp_path):
    """The 290 s delivery corridor: 3.57 km off with 2.6 km joint jumps before the fit was done
    in normalised time; the copied smooth pieces (55 > 31) cannot be used, so it is fitted."""
    res = flights["delivery-corridor"]
    assert res.duration > 250
    rep = ex.export(res, tmp_path / "d.crazyflie.csv")
    assert rep.max_deviation <= 0.05 and rep.items == ex.CRAZYFLIE_MAX_PIECES


@pytest.fixture(scope="module")
def coarse():
    """An NLP-like quadrotor trajectory: nodes about 1 s apart, held inputs, turning."""
    res = riskopt.smooth([[0, 0], [60, 0], [60, 40]], "rpg-quad", corridor=1.0)
    tr = res.trajectory
    k = max(1, int(round(1.0 / np.median(np.diff(tr.t)))))
    idx = np.unique(np.r_[np.arange(0, len(tr.t), k), len(tr.t) - 1])
    return Trajectory(tr.t[idx], tr.x[idx], tr.u[idx[:-1]], tr.model)


def test_px4_derivatives_are_derivatives_of_the_position(coarse, tmp_path):
    rep = ex.export(coarse, tmp_path / "c.px4.csv", dt=0.02)
    c = ex.read_px4(rep.path)
    t = np.minimum(c["timestamp"] * 1e-6, coarse.t[-1])     # microseconds, rounded
    dt = np.diff(t)
    # steps inside one node interval: the position is a cubic, so the trapezoid rule with its
    # end correction is exact for the velocity and the trapezoid rule for the acceleration
    left = np.searchsorted(coarse.t, t[:-1], side="right")
    inside = left == np.searchsorted(coarse.t, t[1:] - 1e-9, side="right")
    assert inside.sum() > 0.9 * len(inside)
    for p, v, a in (("x", "vx", "ax"), ("y", "vy", "ay"), ("z", "vz", "az")):
        dx = np.diff(c[p]) - dt * (c[v][1:] + c[v][:-1]) / 2 + dt ** 2 * np.diff(c[a]) / 12
        dv = np.diff(c[v]) - dt * (c[a][1:] + c[a][:-1]) / 2
        assert np.max(np.abs(dx[inside])) < 1e-9, p
        assert np.max(np.abs(dv[inside])) < 1e-9, p
        # and, as a finite difference over the whole file (0.96 m/s and 8.9 m/s^2 before)
        assert np.max(np.abs(np.gradient(c[p], t) - c[v])[1:-1]) < 0.05, p
    # the position is the trajectory's own
    enu = coarse.sample(t)[:, 0:3]
    np.testing.assert_allclose(np.column_stack([c["y"], c["x"], -c["z"]]), enu, atol=1e-9)
    # the yaw rate is the slope of the exported yaw (NED: -d yaw_enu/dt), away from the nodes
    yaw = np.unwrap(c["yaw"])
    np.testing.assert_allclose((np.diff(yaw) / dt)[inside], c["yawspeed"][:-1][inside],
                               atol=1e-9)
    assert any("derivatives of the position" in n for n in rep.notes)


def test_wpl_flies_the_same_yaw_as_the_plan(tmp_path):
    line = Straight([0, 0], [100, 0])
    plan = json.loads(ex.export(line, tmp_path / "m.plan", origin=ORIGIN).path.read_text())
    items = plan["mission"]["items"]
    wpl = ex.read_wpl(ex.export(line, tmp_path / "m.waypoints", origin=ORIGIN).path)[1:]
    assert [it["command"] for it in items] == [it["command"] for it in wpl]
    for a, b in zip(items, wpl):
        pa = [math.nan if v is None else float(v) for v in a["params"][0:4]]
        np.testing.assert_array_equal(pa, b["params"])     # NaN where the .plan has null
    assert any(math.isnan(it["params"][3]) for it in wpl if it["command"] == 16)


def test_geojson_names_its_coordinate_frame(tmp_path):
    gj = json.loads(ex.export(Straight([0, 0], [100, 0]), tmp_path / "r.geojson",
                              origin=ORIGIN).path.read_text())
    props = gj["features"][0]["properties"]
    assert "WGS84" in props["frame"] and "ENU" not in props["frame"]
    assert props["origin"] == list(ORIGIN)
