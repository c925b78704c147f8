"""Pareto sweeps: front properties, the knee, files, and a real Dask LocalCluster."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from riskopt.problem import Problem
from riskopt.sweep import ParetoFront, non_dominated, sweep
from riskopt.zones import CircleZone


@pytest.fixture(scope="module")
def one_zone():
    return Problem("one-zone", [CircleZone([10.0, 0.4], 3.0)], start=[0, 0], goal=[20, 0],
                   altitude=5, vehicle="crazyflie")


@pytest.fixture(scope="module")
def front(one_zone):
    return sweep(one_zone, risk_weights=[0.0, 0.05, 0.5, 5.0], model="pointmass", nodes=24,
                 n_budgets=1)


def test_non_dominated_brute_force():
    rng = np.random.default_rng(0)
    t, r = rng.uniform(0, 1, 60), rng.uniform(0, 1, 60)
    idx = set(non_dominated(t, r).tolist())
    for i in range(60):
        dominated = any(t[j] <= t[i] and r[j] <= r[i] and (t[j] < t[i] or r[j] < r[i])
                        for j in range(60))
        assert (i in idx) != dominated


def test_front_is_non_dominated_and_sorted(front):
    assert isinstance(front, ParetoFront) and len(front.points) >= 2
    times = [p.time for p in front.points]
    risks = [p.risk for p in front.points]
    assert times == sorted(times)
    assert all(a > b for a, b in zip(risks, risks[1:]))           # risk falls as time grows
    # every solution is on the front or dominated by a front point
    for p in front.all:
        assert any(q.time <= p.time * (1 + 1e-6) and q.risk <= p.risk * (1 + 1e-6) + 1e-12
                   for q in front.points)
    # the risk of every point is the exact risk of its trajectory
    for p in front.points:
        assert p.risk == pytest.approx(p.trajectory.exposure(_zones()).total, rel=1e-9,
                                       abs=1e-12)
        assert p.report.ok


def _zones():
    from riskopt.zones import ZoneSet

    return ZoneSet([CircleZone([10.0, 0.4], 3.0)])


def test_weighted_sum_trade_off(front):
    ws = [(w, p) for w, p in zip(front.weights, front.all) if not math.isnan(w)]
    lo, hi = ws[0][1], ws[-1][1]
    assert hi.risk < lo.risk and hi.time >= lo.time - 1e-6
    assert hi.risk <= 1e-6                     # with a large weight the plan goes round


def test_knee_and_files(front, tmp_path):
    knee = front.knee()
    assert knee in front.points
    front.to_csv(tmp_path / "f.csv")
    data = json.loads(front.to_json(tmp_path / "f.json").read_text())
    assert len(data["solutions"]) == len(front.all)
    assert sum(s["on_front"] for s in data["solutions"]) == len(front.points)
    assert sum(s["knee"] for s in data["solutions"]) == 1
    assert (tmp_path / "f.csv").read_text().splitlines()[0].startswith("risk_weight,")


def test_dask_local_cluster_gives_the_same_front(one_zone, front):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        par = sweep(one_zone, risk_weights=[0.0, 0.05, 0.5, 5.0], model="pointmass", nodes=24,
                    risk_budgets=None, executor=client)
    seq = [(p.time, p.risk) for p, b in zip(front.all, front.budgets) if math.isnan(b)]
    got = [(p.time, p.risk) for p in par.all]
    assert len(got) == len(seq)
    for (t1, r1), (t2, r2) in zip(sorted(seq), sorted(got)):
        assert t2 == pytest.approx(t1, rel=2e-3)
        assert r2 == pytest.approx(r1, rel=2e-2, abs=1e-3)


def test_bad_input(one_zone):
    from riskopt.errors import RiskoptTypeError, ValidationError

    with pytest.raises(ValidationError, match="risk_weights must be finite and >= 0"):
        sweep(one_zone, risk_weights=[-1.0])
    with pytest.raises(RiskoptTypeError, match="submit"):
        sweep(one_zone, risk_weights=[0.0], executor=object())
