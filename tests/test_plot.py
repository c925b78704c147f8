"""Every figure renders to PNG with the Agg backend."""

from __future__ import annotations

import math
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
    _png_ok(plot.plot_risk({"a": traj}, zones), tmp_path, "risk")
    _png_ok(plot.plot_controls(traj), tmp_path, "controls")
    _png_ok(plot.plot_fig11(traj, traj, zones), tmp_path, "fig11")
    q = Quadrotor("crazyflie")
    hover = Trajectory([0.0, 1.0], [q.hover_state()] * 2, [q.hover_input()], q)
    _png_ok(plot.plot_controls(hover), tmp_path, "controls_quad")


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
    _png_ok(plot.plot_terrain(ZoneSet.from_circles([[0, 0]], [1.0])), tmp_path, "zones")
