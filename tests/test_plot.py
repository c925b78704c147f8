"""Every figure renders to PNG with the Agg backend."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import dataclass

import matplotlib
import numpy as np
import pytest

from riskopt import plot
from riskopt.geometry import Arc, Path, Straight
from riskopt.problem import load_problem
from riskopt.trajectory import Trajectory
from riskopt.trajopt import PointMass, Quadrotor
from riskopt.zones import ZoneSet

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def traj():
    m = PointMass({"preset": "swarmlab-quad", "drag_coefficient": 0.0})
    t = np.linspace(0.0, 20.0, 41)
    x = np.zeros((41, 6))
    x[:, 0] = 15 * t
    x[:, 1] = 15 * t
    x[:, 2] = 30.0
    x[:, 3] = x[:, 4] = 15.0
    return Trajectory(t, x, np.tile([0.0, 0.0, 9.81], (40, 1)), m)


def _png_ok(fig, tmp_path, name):
    out = tmp_path / f"{name}.png"
    fig.savefig(out, dpi=60)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 2000


def test_terrain_and_paths(traj, tmp_path):
    prob = load_problem("problems/paper-fig10-overlap.yaml")
    path = Path([Straight([0, 0], [50, 0]), Arc([50, 20], 20, -math.pi / 2, math.pi / 2),
                 Straight([70, 20], [70, 300])])
    fig = plot.plot_terrain(prob, {"straight": Straight([0, 0], [300, 300]), "detour": path,
                                   "flown": traj})
    assert len(fig.axes[0].lines) >= 3
    _png_ok(fig, tmp_path, "terrain")


def test_risk_controls_fig11(traj, tmp_path):
    zones = load_problem("problems/paper-fig10-overlap.yaml").zones
    exact = traj.exposure(zones).total
    assert exact > 0

    fig = plot.plot_risk({"a": traj, "b": traj}, zones)
    rate_ax, cum_ax = fig.axes
    assert len(rate_ax.lines) == len(cum_ax.lines) == 2
    t, cum = cum_ax.lines[0].get_data()
    assert (t[0], t[-1]) == (traj.t[0], traj.t[-1])
    assert np.all(np.diff(cum) >= -1e-12) and cum[0] == 0.0
    assert cum[-1] == pytest.approx(exact, rel=1e-3)
    assert rate_ax.lines[0].get_ydata().min() >= 0 and rate_ax.lines[0].get_ydata().max() > 0
    assert (rate_ax.get_ylabel(), cum_ax.get_ylabel()) == ("risk rate, m^2/s",
                                                           "cumulative risk, m^2")
    _png_ok(fig, tmp_path, "risk")

    speed_ax, input_ax = plot.plot_controls(traj).axes
    np.testing.assert_allclose(speed_ax.lines[0].get_ydata(), 15 * math.sqrt(2), rtol=1e-9)
    assert [ln.get_label() for ln in input_ax.lines] == ["fx", "fy", "fz"]
    np.testing.assert_allclose(input_ax.lines[2].get_ydata(), 9.81)
    _png_ok(speed_ax.figure, tmp_path, "controls")

    fig = plot.plot_fig11(traj, traj, zones, labels=("one", "two"))
    assert len(fig.axes) == 6
    rate1, rate2, cum1, cum2, bat1, bat2 = fig.axes
    assert rate1.get_title().startswith("one: 20.0 s") and rate2.get_title().startswith("two:")
    assert cum1.lines[0].get_ydata()[-1] == pytest.approx(exact, rel=1e-3)
    # battery *used*, as the tables' battery_used (issue 19: the title gave the remaining charge
    # and the curve started at SwarmLab's 97.2 % take-off state of charge)
    used = bat1.lines[0].get_ydata()
    bat = traj.battery()
    np.testing.assert_allclose(used, bat.percent[0] - bat.percent, atol=1e-12)
    assert used[0] == 0.0 and np.all(np.diff(used) >= -1e-12) and used[-1] > 0
    assert f"battery used {bat.percent[0] - bat.final_percent:.2f} %" in rate1.get_title()
    assert bat1.get_ylabel() == "battery used, %"
    note = " ".join(t.get_text() for t in fig.texts)
    assert f"state of charge at take-off: one {bat.percent[0]:.1f} %" in note
    assert bat.percent[0] == pytest.approx(100 * (1 - 0.034 / 1.2), rel=1e-9)  # SwarmLab Q0
    _png_ok(fig, tmp_path, "fig11")

    q = Quadrotor("crazyflie")
    hover = Trajectory([0.0, 1.0], [q.hover_state()] * 2, [q.hover_input()], q)
    # issue 19: four rotor curves drawn on top of each other -> the mean rotor thrust with the
    # bounds, and each rotor's departure from the mean on its own axis
    speed_ax, thrust_ax, spread_ax = plot.plot_controls(hover).axes
    assert thrust_ax.get_ylabel() == "rotor thrust, N"
    np.testing.assert_allclose(thrust_ax.lines[0].get_ydata(), q.hover_input()[0])
    assert len(thrust_ax.lines) == 3                       # the mean and the two bounds
    assert [ln.get_label() for ln in spread_ax.lines] == [f"T{i} - mean" for i in range(4)]
    np.testing.assert_allclose(spread_ax.lines[0].get_ydata(), 0.0, atol=1e-12)   # hovering
    np.testing.assert_allclose(speed_ax.lines[0].get_ydata(), 0.0, atol=1e-12)
    _png_ok(speed_ax.figure, tmp_path, "controls_quad")
    u = np.tile(q.hover_input(), (1, 1))
    u[0, 0] *= 1.02                                        # rotor 0 pushes 2 % harder
    tilt = Trajectory([0.0, 1.0], [q.hover_state()] * 2, u, q)
    _speed, thrust_ax, spread_ax = plot.plot_controls(tilt).axes
    np.testing.assert_allclose(thrust_ax.lines[0].get_ydata(), u[0].mean())
    d0 = spread_ax.lines[0].get_ydata()
    assert d0[0] == pytest.approx(u[0, 0] - u[0].mean()) and d0[0] > 0
    assert len({tuple(ln.get_ydata()[:1]) for ln in spread_ax.lines}) == 2   # T0 apart


@dataclass(frozen=True)
class _Pt:
    time: float
    risk: float
    energy: float


class _Front:
    points = [_Pt(10, 5, 100), _Pt(12, 2, 110), _Pt(15, 1, 130), _Pt(20, 0.9, 160)]

    def knee(self):
        return self.points[1]


def test_pareto(tmp_path):
    fig = plot.plot_pareto(_Front())
    assert any(c.get_label() == "knee" for c in fig.axes[0].collections)
    _png_ok(fig, tmp_path, "pareto")


def test_zones_only(tmp_path):
    from matplotlib.patches import Circle

    fig = plot.plot_terrain(ZoneSet.from_circles([[0, 0]], [1.0]))
    ax = fig.axes[0]
    assert len(fig.axes) == 2                                  # the map and its colour bar
    assert ax.get_title() == "zones" and not ax.lines          # no path, no terrain box
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == 1 and circles[0].get_radius() == 1.0
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x0 < -1 < 1 < x1 and y0 < -1 < 1 < y1 and x1 - x0 < 2.2   # the zone, padded 3 %
    dens = ax.images[0].get_array()
    assert dens.max() == pytest.approx(1.0, abs=0.02) and dens.min() > 0    # masked outside
    _png_ok(fig, tmp_path, "zones")


def test_save_figure_is_atomic(tmp_path, monkeypatch):
    import os

    from riskopt.errors import ValidationError

    fig = plot.plot_terrain(ZoneSet.from_circles([[0, 0]], [1.0]))
    target = tmp_path / "z.png"
    assert plot.save_figure(fig, target, dpi=40) == target
    good = target.read_bytes()
    assert good[:8] == b"\x89PNG\r\n\x1a\n"

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        plot.save_figure(fig, target, dpi=80)
    monkeypatch.undo()
    assert target.read_bytes() == good and [p.name for p in tmp_path.iterdir()] == ["z.png"]
    with pytest.raises(ValidationError, match="already exists"):
        plot.save_figure(fig, target, overwrite=False)


def test_plot_is_an_attribute_of_the_package():
    """``riskopt.plot`` works after ``import riskopt``, and loads matplotlib only when drawing."""
    code = ("import sys, riskopt; f = riskopt.plot.plot_terrain; "
            "assert 'matplotlib' not in sys.modules; "
            "assert riskopt.study.__name__ == 'riskopt.study' and 'plot' in dir(riskopt); "
            "f(riskopt.ZoneSet.from_circles([[0, 0]], [1.0])); "
            "assert 'matplotlib' in sys.modules; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
