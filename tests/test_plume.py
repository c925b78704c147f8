"""Gaussian plume zones end to end: the NLP and every ``riskopt solve`` strategy on
problems/plume-release.yaml, the NLP's risk checked against a quadrature written here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from riskopt.cli import main
from riskopt.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]
PLUME = ROOT / "problems" / "plume-release.yaml"

# a risk weight low enough that the best trajectory crosses the plume (at the problem's own
# weight 1 it flies round it at zero risk, which would not test the Gaussian density)
CROSSING = {"risk": 0.02}


def _plume_density(points: np.ndarray, zones) -> np.ndarray:
    """The problem's density written out: ``w exp(-d² / (2 sigma²))`` inside ``r`` (sigma
    default ``r / 3``) for gaussian zones, ``w (r - d)`` for linear ones."""
    rho = np.zeros(len(points))
    for z in zones:
        d = np.hypot(points[:, 0] - z.center[0], points[:, 1] - z.center[1])
        inside = d < z.radius
        if z.profile.value == "gaussian":
            sigma = z.radius / 3.0 if z.sigma is None else z.sigma
            val = z.weight * np.exp(-d * d / (2.0 * sigma * sigma))
        else:
            assert z.profile.value == "linear"
            val = z.weight * (z.radius - d)
        rho += np.where(inside, val, 0.0)
    return rho


@pytest.fixture(scope="module")
def plume_plan():
    from riskopt.plan import plan

    prob = load_problem(PLUME)
    return prob, plan(prob, model="point-mass", nodes=30, weights=CROSSING)


def test_nlp_risk_matches_an_independent_quadrature(plume_plan):
    prob, res = plume_plan
    assert res.status.value in ("optimal", "locally-optimal"), res.message
    assert res.status.is_optimal or res.status.has_solution
    # the reported risk is the exact exposure with the zones' own (gaussian) profiles
    assert res.risk == pytest.approx(
        res.trajectory.exposure(prob.zones, "profile", "distance").total, rel=1e-12)
    per_zone = res.trajectory.exposure(prob.zones, "profile", "distance").per_zone
    assert res.risk > 0.5 and float(np.sum(per_zone[:3])) > 0.5   # it crosses the plume
    # dense midpoint rule of rho |v| dt along the flown (Hermite) ground track
    t = np.linspace(0.0, res.trajectory.duration, 400_001)
    xy = res.trajectory.sample(t)[:, 0:2]
    mid = 0.5 * (xy[1:] + xy[:-1])
    seg = np.hypot(*(xy[1:] - xy[:-1]).T)
    quad = float(np.sum(_plume_density(mid, prob.zones) * seg))
    # the NLP's documented tolerance (risk check: 2 % plus 1e-3 w r² of the largest zone)
    wr2 = max(z.weight * z.radius ** 2 for z in prob.zones)
    assert abs(res.risk - quad) <= 0.02 * quad + 1e-3 * wr2, (res.risk, quad)
    # in fact closer: the exact risk is the closed form on a polyline within 1 cm of the curve,
    # an O(1 cm) error (2.5e-3 relative here), which vanishes with the deviation
    assert res.risk == pytest.approx(quad, rel=5e-3)
    fine = res.trajectory.exposure(prob.zones, "profile", "distance", max_deviation=1e-4).total
    assert fine == pytest.approx(quad, rel=2e-4)
    # the NLP's smoothed estimate sees the gaussian zones (it once ignored them: the estimate
    # was the linear zone's part alone, about 0 here)
    assert abs(res.risk_estimate - res.risk) <= 0.02 * res.risk + 1e-3 * wr2
    assert res.risk_estimate > 0.5 * res.risk


def test_plume_zones_are_step_densities_for_the_refinement():
    from riskopt.trajopt.ocp.risk_model import circle_data, step_zones

    prob = load_problem(PLUME)
    assert step_zones(prob).tolist() == [True, True, True, False]
    sigmas = [dict(c[5]).get("sigma") for c in circle_data(prob)]
    assert sigmas == [10.0, 18.0, 20.0, None]          # the third: r / 3


@pytest.mark.parametrize("strategy", ["straight", "rectilinear", "safest", "paper", "boundary",
                                      "nlp"])
def test_solve_command_on_the_plume(strategy, tmp_path, capsys):
    argv = ["solve", str(PLUME), "--strategy", strategy, "--out", str(tmp_path / "out")]
    if strategy == "nlp":
        argv += ["--model", "pointmass", "--nodes", "30"]
    # the best ray ends where it leaves the terrain, not at the goal: said, and exit code 1
    misses = strategy == "rectilinear"
    assert main(argv) == (1 if misses else 0)
    table = capsys.readouterr().out.splitlines()
    head = table[0].split()
    assert head[:4] == ["strategy", "model", "risk", "(exact)"]
    row = table[2].split()
    assert row[0] == strategy and float(row[2]) >= 0.0 and "yes" in row
    assert ("NO" in row) == misses
