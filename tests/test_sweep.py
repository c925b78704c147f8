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


WEIGHTS = [0.0, 0.05, 0.5, 5.0]
BUDGETS = [0.5, 2.0, 4.0]


@pytest.fixture(scope="module")
def front(one_zone):
    return sweep(one_zone, risk_weights=WEIGHTS, model="pointmass", nodes=24,
                 risk_budgets=BUDGETS)


def _weighted(front):
    return [p for p, b in zip(front.all, front.budgets) if math.isnan(b)]


def _budgeted(front):
    return [(b, p) for p, b in zip(front.all, front.budgets) if not math.isnan(b)]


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


def _same_solutions(seq, par):
    """Each solve of ``par`` matches the same weight's or budget's solve of ``seq``."""
    assert par.weights[:len(WEIGHTS)] == seq.weights[:len(WEIGHTS)]
    assert len(par.all) == len(par.weights) == len(par.budgets)
    index = {(w, b): p for p, w, b in zip(seq.all, seq.weights, seq.budgets)
             if not math.isnan(w)}
    index.update({("budget", b): p for b, p in _budgeted(seq)})
    for p, w, b in zip(par.all, par.weights, par.budgets):
        q = index[("budget", b) if math.isnan(w) else (w, b)]
        assert p.time == pytest.approx(q.time, rel=2e-3)
        assert p.risk == pytest.approx(q.risk, rel=2e-2, abs=1e-3)


def test_dask_local_cluster_gives_the_same_front(one_zone, front):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        par = sweep(one_zone, risk_weights=WEIGHTS, model="pointmass", nodes=24,
                    risk_budgets=[2.0], executor=client)
    assert par.stats["executor"] == "Client"
    _same_solutions(front, par)
    assert par.all[-1].status.value == "optimal" and par.all[-1].budget_met


def test_process_pool_gives_the_sequential_front_and_reports_progress(one_zone, front):
    calls = []
    par = sweep(one_zone, risk_weights=WEIGHTS, model="pointmass", nodes=24,
                risk_budgets=BUDGETS, workers=2, progress=lambda d, t: calls.append((d, t)))
    assert par.stats["executor"] == "ProcessPoolExecutor"
    _same_solutions(front, par)
    assert len(par.points) == len(front.points)
    for p, q in zip(par.points, front.points):
        assert p.time == pytest.approx(q.time, rel=2e-3)
        assert p.risk == pytest.approx(q.risk, rel=2e-2, abs=1e-3)
    # two chunks of weights, then two chunks of budgets: budget solves report progress too
    total = len(WEIGHTS) + len(BUDGETS)
    assert calls == [(2, total), (4, total), (6, total), (7, total)]


def test_sequential_progress_counts_every_solve(one_zone):
    calls = []
    sweep(one_zone, risk_weights=[0.0, 5.0], model="pointmass", nodes=24, risk_budgets=[2.0],
          progress=lambda d, t: calls.append((d, t)))
    assert calls == [(1, 3), (2, 3), (3, 3)]


# ---------------------------------------------------------------- epsilon-constraint


def test_budget_points_are_optimal_exact_and_no_slower_than_weighted_sums(front):
    weighted = _weighted(front)
    points = _budgeted(front)
    assert [b for b, _ in points] == BUDGETS
    zones = _zones()
    for b, p in points:
        assert p.status.value == "optimal", (b, p.message)
        assert p.budget_met is True and p.risk_budget == b
        exact = p.trajectory.exposure(zones).total          # independent of the NLP
        assert exact == pytest.approx(p.risk, rel=1e-9, abs=1e-12)
        assert exact <= b * (1 + 1e-6)
        assert exact >= 0.95 * b                            # the budget is used
        meeting = [q.time for q in weighted if q.risk <= b * (1 + 1e-6)]
        assert meeting and p.time <= min(meeting) * (1 + 1e-9)
        # strictly faster here: the zone can be crossed a little (the budget's worth)
        assert p.time < min(meeting) - 5e-3
        assert any(q is p for q in front.points)            # and on the front
    times = [p.time for _, p in points]
    assert times == sorted(times, reverse=True)             # a smaller budget is slower


def test_budget_solves_without_warm_starts(one_zone, front):
    cold = sweep(one_zone, risk_weights=[0.0, 5.0], model="pointmass", nodes=24,
                 risk_budgets=[2.0], warm_start=False)
    p = cold.all[-1]
    assert p.status.value == "optimal" and p.budget_met
    assert p.time <= min(q.time for q in _weighted(cold) if q.risk <= 2.0) * (1 + 1e-9)
    assert p.time == pytest.approx(dict(_budgeted(front))[2.0].time, rel=2e-3)


@pytest.fixture(scope="module")
def uniform_zone():
    """A uniform zone (risk = chord length) 0.5 m off the straight line: the time it takes to
    shorten the chord grows faster than the chord shrinks, so the front between crossing
    straight and going round is concave (non-convex): no weighted sum lands inside it."""
    return Problem("uniform-zone", [CircleZone([10.0, 0.5], 3.0, profile="uniform")],
                   start=[0, 0], goal=[20, 0], altitude=5, vehicle="crazyflie")


def _unsupported_margin(point, others) -> float:
    """min over weights w >= 0 of (T + w R of ``point``) - min over ``others`` of (T + w R).

    Positive: for every weight some other point has a smaller weighted sum, so no weighted
    sum (solved to its global optimum) returns ``point``.  The difference is concave and
    piecewise linear in w, so its minimum is at w = 0, at a breakpoint of the lower envelope
    (two others' lines crossing, or one crossing the point's own line), or at w -> inf.
    """
    t = np.array([q.time for q in others])
    r = np.array([q.risk for q in others])
    ws = {0.0}
    lines = list(zip(t, r)) + [(point.time, point.risk)]
    for i, (ti, ri) in enumerate(lines):
        for tj, rj in lines[i + 1:]:
            if ri != rj and (tj - ti) / (ri - rj) > 0:
                ws.add((tj - ti) / (ri - rj))
    if r.min() >= point.risk:
        return -math.inf                           # safest of all: large weights pick it
    return min(point.time + w * point.risk - float(np.min(t + w * r)) for w in ws)


def test_epsilon_constraint_finds_points_no_weighted_sum_finds(uniform_zone):
    zones = uniform_zone.zones
    front = sweep(uniform_zone, risk_weights=[0.0, 0.01, 0.1, 1.0], model="pointmass",
                  nodes=24, risk_budgets=[4.5, 3.0])
    weighted = _weighted(front)
    straight = min(weighted, key=lambda q: q.time)
    round_ = min(weighted, key=lambda q: (q.risk, q.time))
    assert round_.risk == 0.0 and straight.risk > 5.5          # both ends were found
    for b, p in _budgeted(front):
        assert p.status.value == "optimal", (b, p.message)
        assert p.trajectory.exposure(zones).total <= b * (1 + 1e-6)
        assert p.risk >= 0.9 * b
        assert straight.time < p.time < round_.time
        assert any(q is p for q in front.points)               # on the front
        # above the lower convex hull of every weighted-sum point by more than solver noise
        assert _unsupported_margin(p, weighted) > 5e-3, b


def test_unsupported_margin_oracle():
    from types import SimpleNamespace as P

    ends = [P(time=0.0, risk=1.0), P(time=1.0, risk=0.0)]
    assert _unsupported_margin(P(time=0.5, risk=0.8), ends) == pytest.approx(0.3)
    assert _unsupported_margin(P(time=0.5, risk=0.2), ends) < 0      # below the chord


def test_bad_input(one_zone):
    from riskopt.errors import RiskoptTypeError, ValidationError

    with pytest.raises(ValidationError, match="risk_weights must be finite and >= 0"):
        sweep(one_zone, risk_weights=[-1.0])
    with pytest.raises(RiskoptTypeError, match="submit"):
        sweep(one_zone, risk_weights=[0.0], executor=object())
    with pytest.raises(RiskoptTypeError, match=r"^progress must be a callable .*got 5 \(int\)"):
        sweep(one_zone, risk_weights=[0.0], progress=5)
    with pytest.raises(ValidationError, match="weights must give one value per result"):
        ParetoFront.from_results([], weights=[0.0])


def test_a_point_meets_a_budget_exactly_when_the_planner_says_it_does(one_zone):
    """One tolerance: the sweep counts a weighted-sum point as meeting a budget (warm starts,
    best of several solves) exactly when the Planner's budget_met would say so."""
    from types import SimpleNamespace as P

    from riskopt.plan import Planner
    from riskopt.sweep import _best, _meets

    planner = Planner(one_zone, model="point-mass", nodes=10)        # no solve
    scale = 1e-9 * 9.0                                               # 1e-9 w r² of the zone
    for budget in (0.0, 2.0):
        edge = budget * (1 + 1e-6)
        for risk, met in ((budget, True), (edge + 0.5 * scale, True), (edge + 2 * scale, False)):
            point = P(time=1.0, risk=risk, energy=0.0, status="optimal", objective=1.0)
            assert _meets(point, budget, planner) is met
            assert met is (planner.budget_excess(risk, budget) <= 0)
    # a solve of that very budget keeps its own word (budget_met), decided the same way
    solved = P(time=1.0, risk=2.0, energy=0.0, status="optimal", objective=1.0, risk_budget=2.0,
               budget_met=False)
    assert not _meets(solved, 2.0, planner)
    # and the best of several tries prefers the one meeting the budget, at the Planner's edge
    inside = P(time=2.0, risk=0.5 * scale, energy=0.0, status="optimal", objective=2.0)
    outside = P(time=1.0, risk=2 * scale, energy=0.0, status="optimal", objective=1.0)
    assert _best([outside, inside], 0.0, planner) is inside


# ---------------------------------------------------------------- the knee, empty fronts


def _synthetic(points):
    from types import SimpleNamespace as P

    pts = tuple(P(time=float(t), risk=float(r), energy=0.0, status="optimal")
                for t, r in points)
    return ParetoFront(pts, pts, (0.0,) * len(pts), (math.nan,) * len(pts), "synthetic")


def _knee_oracle(times, risks) -> int:
    """The documented rule computed independently: project every point (time and risk scaled
    to [0, 1]) onto the chord from the fastest to the safest point and take the farthest."""
    t = (np.asarray(times) - min(times)) / (max(times) - min(times))
    r = (np.asarray(risks) - min(risks)) / (max(risks) - min(risks))
    a = np.array([t[0], r[0]])
    u = np.array([t[-1], r[-1]]) - a
    u /= np.linalg.norm(u)
    best, arg = -1.0, 0
    for i, q in enumerate(zip(t, r)):
        v = np.array(q) - a
        dist = float(np.linalg.norm(v - (v @ u) * u))
        if dist > best + 1e-12:
            best, arg = dist, i
    return arg


def test_knee_matches_the_documented_rule_on_synthetic_fronts():
    rng = np.random.default_rng(1)
    for trial in range(40):
        n = int(rng.integers(3, 12))
        t = np.sort(rng.uniform(10, 1000, n))
        r = np.sort(rng.uniform(0, 50, n))[::-1] ** (1 + trial % 3)
        f = _synthetic(zip(t, r))
        assert f.knee() is f.points[_knee_oracle(t, r)]
        # the rule is scale-free: seconds to hours, risk times 1e6
        g = _synthetic(zip(t / 3600, r * 1e6))
        assert g.points.index(g.knee()) == f.points.index(f.knee())
    lshape = _synthetic([(100, 9), (101, 1), (130, 0)])
    assert lshape.knee() is lshape.points[1]
    two = _synthetic([(1, 2), (2, 1)])
    assert two.knee() is two.points[0]                         # fewer than three: the fastest
    one = _synthetic([(1, 2)])
    assert one.knee() is one.points[0]


def test_empty_front_knee_is_the_least_bad_failed_solution(tmp_path):
    from types import SimpleNamespace as P

    from riskopt.errors import ValidationError

    failed = (P(time=5.0, risk=math.nan, energy=1.0, status="failed"),
              P(time=7.0, risk=2.0, energy=1.0, status="failed"),
              P(time=6.0, risk=3.0, energy=1.0, status="failed"))
    empty = ParetoFront((), failed, (0.0, 1.0, 2.0), (math.nan,) * 3, "all-failed")
    knee = empty.knee()
    assert knee is failed[1] and knee.status == "failed"      # never None (DESIGN 6.7)
    rows = empty.rows()
    assert not any(r["on_front"] or r["knee"] for r in rows)   # not marked: not on the front
    assert len(empty.to_csv(tmp_path / "f.csv").read_text().splitlines()) == 4
    data = json.loads(empty.to_json(tmp_path / "f.json").read_text())
    assert data["solutions"][0]["risk"] is None
    with pytest.raises(ValidationError, match="no solution"):
        ParetoFront((), (), (), ()).knee()


def test_auto_budgets_go_in_the_largest_risk_gaps():
    from types import SimpleNamespace as P

    from riskopt.sweep import _auto_budgets

    res = [P(time=1.0, risk=10.0), P(time=2.0, risk=9.0), P(time=3.0, risk=1.0),
           P(time=4.0, risk=0.5), P(time=2.5, risk=9.5)]            # the last is dominated
    assert _auto_budgets(res, 1) == [5.0]
    assert _auto_budgets(res, 2) == [9.5, 5.0]
    assert _auto_budgets(res, 0) == [] and _auto_budgets(res[:1], 3) == []


def test_default_model_is_the_quadrotor_and_rows_name_the_model(one_zone, front, monkeypatch):
    """Issue 14, finding 1: ``sweep(problem)`` plans on the quadrotor unless told otherwise
    (checked on the Planner it builds, without solving), and every row, CSV line and JSON
    solution of a front names the model that produced it."""
    import inspect
    import sys

    sweep_module = sys.modules["riskopt.sweep"]          # riskopt.sweep is the function
    assert inspect.signature(sweep).parameters["model"].default == "quadrotor"
    seen = {}

    class Stop(Exception):
        pass

    def fake_planner(problem, **kwargs):
        seen.update(kwargs)
        raise Stop

    monkeypatch.setattr(sweep_module, "Planner", fake_planner)
    with pytest.raises(Stop):
        sweep(one_zone, n=2, nodes=8)
    assert seen["model"] == "quadrotor"
    assert {row["model"] for row in front.rows()} == {"point-mass"}       # asked for
    assert all(p.trajectory.model.kind.value == "point-mass" for p in front.all)


def test_front_files_name_the_model(front, tmp_path):
    import csv

    table = list(csv.DictReader(front.to_csv(tmp_path / "f.csv").open()))
    assert {r["model"] for r in table} == {"point-mass"}
    data = json.loads(front.to_json(tmp_path / "f.json").read_text())
    assert data["models"] == ["point-mass"]
    assert {s["model"] for s in data["solutions"]} == {"point-mass"}
