"""Pareto sweeps of exact risk against flight time, on one machine or a Dask cluster.

:func:`sweep` solves the planning problem for a log-spaced grid of risk weights (time weight 1,
the weighted-sum form) and then, to find the points a weighted sum cannot reach on a non-convex
front, for a set of risk budgets (the epsilon-constraint form: minimise time subject to the
risk <= budget).  Every solution is re-evaluated exactly (its trajectory's exact risk, time and
energy); a non-dominated filter on (time, risk) gives the front
(:class:`~riskopt.pareto.ParetoFront`, re-exported here).

Budget solves start from what the weighted sums found: each is warm-started from the fastest
known solution meeting its budget and from the one just above it, so a budget point is never
slower than a weighted-sum point meeting the same budget, and finds the points between them
(on a non-convex front, points no weight reaches).

Execution: one :class:`~riskopt.plan.Planner` is built and re-solved along the weights with
warm starts (no rebuilds).  With an ``executor`` (any :class:`concurrent.futures.Executor`,
``workers=N`` for a process pool, or a ``dask.distributed.Client``) the weights, then the
budgets, are split into contiguous chunks, each solved by its own Planner warm-starting along
its chunk (the budget chunks receive the weighted-sum solutions as warm starts); results are
the same within solver tolerance.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from ._pool import stop, worker_initializer
from .errors import RiskoptTypeError, ValidationError
from .exposure import Per, path_exposure
from .geometry import Straight
from .pareto import ParetoFront, _is_fallback, _usable, non_dominated
from .plan import SEED_NAMES, Planner, WarmStartPool
from .problem import Objective, problem_from_dict

__all__ = ["ParetoFront", "sweep", "default_risk_weights", "non_dominated"]

log = logging.getLogger(__name__)


def default_risk_weights(problem: Any, n: int, *, span: float = 1e3) -> np.ndarray:
    """``n`` risk weights: 0, then log-spaced around the straight line's break-even weight.

    The break-even weight ``w0 = T0 / R0`` makes risk and time terms equal on the straight
    start-to-goal line flown at the vehicle's cruise speed (``T0`` its time, ``R0`` its exact
    linear exposure of the soft zones as they are at departure: the grid's scale only, never a
    reported number); the grid spans ``w0 / sqrt(span)`` to ``w0 sqrt(span)``.

    Examples
    --------
    >>> from riskopt import load_problem
    >>> w = default_risk_weights(load_problem("problems/paper-fig10-overlap.yaml"), 5)
    >>> len(w), float(w[0])
    (5, 0.0)
    """
    if n < 2:
        raise ValidationError("n", "must be >= 2", n)
    s, g = problem.endpoints()
    line = Straight(s, g)
    zones = problem.zones.at(0.0)       # only the grid's scale: the zones as at departure,
    zones = zones.subset(zones.soft_ids)  # the soft ones (hard zones are constraints)
    r0 = path_exposure(line, zones).total
    speed = 5.0
    t0 = max(line.length, 1e-9) / speed
    w0 = t0 / r0 if r0 > 0 else 1.0
    return np.concatenate([[0.0], w0 * np.logspace(-0.5 * math.log10(span),
                                                   0.5 * math.log10(span), n - 1)])


def _make_planner(problem_data: dict, model: str, nodes: Any, planner_options: dict):
    prob = problem_from_dict(problem_data)
    return Planner(prob, model=model, nodes=nodes, **planner_options)


def _objective(problem: Any, risk: float, time_weight: float, energy_weight: float,
               per: Any) -> Objective:
    """The :class:`~riskopt.problem.Objective` of one solve (risk per ``per``, default the
    problem's), with the field names :meth:`~riskopt.plan.Planner.solve` uses in its errors."""
    per = problem.objective.per if per is None else Per.coerce(per, "per")
    try:
        return Objective(risk, time_weight, energy_weight, per)
    except ValidationError as exc:
        raise exc.prefixed("weights") from None


def _meets(res: Any, budget: float, planner: Any) -> bool:
    """Whether a solution's exact risk meets ``budget``: a solve of this budget says so in
    ``budget_met``; any other is held to the same tolerance, the planner's
    :meth:`~riskopt.plan.Planner.budget_excess`."""
    if not _usable(res):
        return False
    if getattr(res, "risk_budget", None) == budget and getattr(res, "budget_met", None) \
            is not None:
        return bool(res.budget_met)
    return planner.budget_excess(float(res.risk), budget) <= 0


def _best(results: list, budget: float | None, planner: Any = None) -> Any:
    """The best of several solves of one point: least objective (weights); for a budget
    (``planner`` judges whether it is met), the least objective among those meeting it (a
    converged NLP solution before a fallback at the same objective), else the least risk."""
    ok = [r for r in results if _usable(r)]
    if not ok:
        return results[0]
    if budget is None:
        return min(ok, key=lambda r: r.objective)
    met = [r for r in ok if _meets(r, budget, planner)]
    if met:
        return min(met, key=lambda r: (round(float(r.objective), 9), _is_fallback(r)))
    return min(ok, key=lambda r: r.risk)


def _budget_starts(known: Sequence, budget: float, max_classes: int, planner: Any) -> list:
    """Warm starts of a budget solve from the solutions already known.

    The fastest solution meeting the budget in each of the ``max_classes`` fastest homotopy
    classes (ways round the zones) that have one, then the solution nearest to the budget from
    above (least risk over it): the first start is feasible, so the budget solve is never
    slower than it; the last starts on the other side of the trade-off.
    """
    ok = [r for r in known if _usable(r) and getattr(r, "trajectory", None) is not None]
    starts: list = []
    classes: set = set()
    for r in sorted((r for r in ok if _meets(r, budget, planner)), key=lambda r: float(r.time)):
        way = tuple(getattr(r, "way_round", ()) or ())
        if way not in classes and len(classes) < max(1, max_classes):
            classes.add(way)
            starts.append(r)
    above = [r for r in ok if not _meets(r, budget, planner)]
    if above:
        starts.append(min(above, key=lambda r: (float(r.risk), float(r.time))))
    return starts


def _run(planner: Any, objectives: list[Objective], budgets: list[float],
         budget_objective: Objective | None, warm_start: bool, max_classes: int,
         progress: Callable[[], None] | None = None, known: Sequence = ()) -> list:
    """Solve weighted sums, then budgets, with one Planner (weighted sums first, in order).

    ``objectives`` are the weighted sums' objectives and ``budget_objective`` the budget
    solves' (risk weight 0; None when there are no budgets); each goes to
    :meth:`~riskopt.plan.Planner.solve` as it is.

    Weighted sums: the first and the last solve are cold (multi-start from every seed, which
    finds the homotopy classes that matter at both ends of the weight range); the others are
    warm-started from every class seen so far, ranked by the full objective
    (:class:`~riskopt.plan.WarmStartPool`).

    Budgets: each is warm-started from the known solutions that bracket it
    (:func:`_budget_starts` over ``known``, the weighted sums of this run and the budgets
    solved before it) and the best admissible result kept; a cold multi-start, with those
    solutions as extra seeds, runs when no warm solve meets the budget or when
    ``warm_start`` is False.
    """
    out = _run_weights(planner, objectives, warm_start, max_classes, progress) \
        if objectives else []
    seen = list(known) + out
    wts = budget_objective
    for b in budgets:
        starts = _budget_starts(seen, b, max_classes, planner)
        tries = []
        if warm_start:
            tries = [planner.solve(weights=wts, risk_budget=b, warm_start=s)
                     for s in starts]
        if not any(_meets(r, b, planner) and not r.status.is_fallback for r in tries):
            seeds = list(SEED_NAMES) + [s.trajectory for s in starts]
            tries.append(planner.solve(weights=wts, risk_budget=b, seeds=seeds))
        res = _best(tries, b, planner)
        seen.append(res)
        out.append(res)
        if progress:
            progress()
    return out


def _run_weights(planner: Any, objectives: list[Objective], warm_start: bool,
                 max_classes: int, progress: Callable[[], None] | None = None) -> list:
    pool = WarmStartPool(max_classes)
    out = []
    jobs = list(objectives)
    cold = {0, len(jobs) - 1} if warm_start else set(range(len(jobs)))
    early: dict[int, Any] = {}
    if warm_start and len(jobs) > 1:      # the last job's cold solve first, to fill the pool
        early[len(jobs) - 1] = planner.solve(weights=jobs[-1])
        pool.add(early[len(jobs) - 1])
    for j, wts in enumerate(jobs):
        if j in early:
            res = early[j]
            if pool.items:
                tries = [res] + [planner.solve(weights=wts, warm_start=s)
                                 for s in pool.starts(wts)]
                res = _best(tries, None)
        elif j in cold or not pool.items:
            res = planner.solve(weights=wts)
        else:
            tries = [planner.solve(weights=wts, warm_start=s)
                     for s in pool.starts(wts)]
            res = _best(tries, None)
            for r in tries:
                pool.add(r)
        pool.add(res)
        out.append(res)
        if progress:
            progress()
    return out


def _shippable(res: Any, *, light: bool = False) -> Any:
    """A result to send between processes: without the CasADi warm-start data (it refers to
    one process's solver); ``light`` also drops the candidate list (the trajectory of every
    local solution), for results sent only as warm starts."""
    if dataclasses.is_dataclass(res) and hasattr(res, "_warm"):
        extra = {"candidates": ()} if light and hasattr(res, "candidates") else {}
        return dataclasses.replace(res, _warm=None, **extra)
    return res


def _solve_chunk(problem_data: dict, model: str, nodes: Any, objectives: list[Objective],
                 budgets: list[float], budget_objective: Objective | None, warm_start: bool,
                 planner_options: dict, max_classes: int = 2, known: Sequence = ()) -> list:
    """Solve a chunk of weighted sums (then budgets) with its own Planner (an executor task;
    the objectives travel pickled, as they are)."""
    planner = _make_planner(problem_data, model, nodes, planner_options)
    out = _run(planner, objectives, budgets, budget_objective, warm_start, max_classes,
               known=known)
    return [_shippable(r) for r in out]


def _chunks(values: Sequence, k: int) -> list[list]:
    k = max(1, min(k, len(values)))
    bounds = np.linspace(0, len(values), k + 1).round().astype(int)
    return [list(values[bounds[i]:bounds[i + 1]]) for i in range(k) if bounds[i + 1] > bounds[i]]


def _auto_budgets(results: list, n: int) -> list[float]:
    """Budgets in the largest risk gaps of the weighted-sum front."""
    if n <= 0 or len(results) < 2:
        return []
    t = [r.time for r in results]
    rk = [r.risk for r in results]
    idx = non_dominated(t, rk)
    risks = sorted({float(rk[i]) for i in idx}, reverse=True)
    if len(risks) < 2:
        return []
    gaps = sorted(((risks[i] - risks[i + 1], i) for i in range(len(risks) - 1)), reverse=True)
    out = []
    for _, i in gaps[:n]:
        out.append(0.5 * (risks[i] + risks[i + 1]))
    return sorted(out, reverse=True)


def _count(value: Any, field: str, lo: int) -> int:
    """An integer argument >= ``lo`` (a bool or a non-integral float is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer, float)):
        raise RiskoptTypeError(f"{field} must be an integer, got {value!r:.60} "
                               f"({type(value).__name__})")
    if not math.isfinite(value) or value != int(value):
        raise ValidationError(field, "must be an integer", value)
    if int(value) < lo:
        raise ValidationError(field, f"must be >= {lo}", value)
    return int(value)


def sweep(problem: Any, *, n: int = 20, risk_weights: Sequence[float] | None = None,
          risk_budgets: Sequence[float] | str | None = "auto", n_budgets: int | None = None,
          model: str = "quadrotor", nodes: int | None = None, per: Any = None,
          executor: Any = None, workers: int | None = None, warm_start: bool = True,
          progress: Callable[[int, int], None] | None = None, time_weight: float = 1.0,
          energy_weight: float = 0.0, planner_options: dict | None = None,
          max_classes: int = 2) -> ParetoFront:
    """Sweep risk against flight time and return the Pareto front.

    Parameters
    ----------
    problem : Problem
    n : int, keyword-only
        Number of weighted-sum solves (ignored when ``risk_weights`` is given).
    risk_weights : sequence of float, optional
        Default :func:`default_risk_weights`.
    risk_budgets : sequence of float, "auto" or None
        Epsilon-constraint solves (minimise time subject to exact risk <= budget), after the
        weighted sums: each is warm-started from the fastest known solution meeting its
        budget (one per way round the zones, up to ``max_classes``) and from the one nearest
        above it, so it is never slower than a weighted-sum point meeting the same budget; a
        cold multi-start (with those solutions as extra seeds) runs when no warm solve meets
        the budget, or always with ``warm_start=False``.  ``"auto"`` puts ``n_budgets``
        (default ``max(2, n // 4)``) budgets in the largest risk gaps of the weighted-sum
        front; ``None`` skips them.
    n_budgets : int, optional
        Number of automatic budgets.
    model : {"quadrotor", "pointmass"}
        The NLP's vehicle model (default ``"quadrotor"``: the full rigid body, whose
        trajectories a quadrotor can fly).  ``"pointmass"`` is a fast explorer: its
        trajectories hold a thrust acceleration and no attitude, every front row says
        ``model="point-mass"``, and :func:`~riskopt.io.export` writes them to a flyable format
        only lifted to the quadrotor and verified (``lift=True``).
    nodes : int, optional
        Shooting nodes (the Planner's default otherwise).
    per : {"distance", "time"}, optional
        Default: the problem's objective.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
    workers : int, optional
        Make a process pool of this size (ignored when ``executor`` is given).
    warm_start : bool
        Warm-start each solve from the previous one in its chunk.
    progress : callable (done, total), optional
        Called after every solve (sequential) or every finished chunk (executor), budget
        solves included; ``total`` shrinks to the budgets actually used when ``"auto"``
        finds fewer risk gaps than ``n_budgets``.
    time_weight, energy_weight : float
        The other weights of the objective.
    planner_options : dict, optional
        Passed to :class:`~riskopt.plan.Planner`.
    max_classes : int
        Warm starts per point: one from each of the best ``max_classes`` homotopy classes
        (ways round the zones) found so far, so the sweep can leave a class as weights change.

    Returns
    -------
    ParetoFront
        Failed solves stay in ``all`` but never reach ``points``; every risk is the exact
        risk of its trajectory, and every row of :meth:`~riskopt.pareto.ParetoFront.rows`
        names the model that produced it.

    Examples
    --------
    A 10 m hop past a zone 0.2 m off the straight line (a Crazyflie): three weighted sums and
    one risk budget.  The example asks for the fast point-mass model (``model="pointmass"``;
    the default is the quadrotor), and the front says so:

    >>> from riskopt import CircleZone, Problem
    >>> hop = Problem("hop", [CircleZone([5, 0.2], 1.5)], start=[0, 0], goal=[10, 0],
    ...               altitude=5, vehicle="crazyflie")
    >>> front = sweep(hop, risk_weights=[0.0, 0.1, 10.0], risk_budgets=[1.0], nodes=12,
    ...               model="pointmass")
    >>> [(round(p.time, 2), round(p.risk, 2)) for p in front.points]   # s, exact risk
    [(2.02, 2.12), (2.04, 1.0), (2.09, 0.12), (2.11, 0.0)]
    >>> {row["model"] for row in front.rows()}
    {'point-mass'}
    >>> at_budget = front.all[-1]
    >>> front.budgets[-1], at_budget.status.value, bool(at_budget.risk <= 1.0)
    (1.0, 'optimal', True)

    The budget point (2.04 s at risk 1.0) lies between two weighted-sum points, where no
    weight of this grid lands.  ``workers=2`` (a process pool) or ``executor=client`` (Dask)
    run the same sweep in parallel.
    """
    t_start = time.perf_counter()
    n = _count(n, "n", 1)
    if workers is not None:
        workers = _count(workers, "workers", 1)
    if n_budgets is None:
        n_budgets = max(2, n // 4)
    n_budgets = _count(n_budgets, "n_budgets", 0)
    weights = list(default_risk_weights(problem, n) if risk_weights is None else risk_weights)
    if not weights:
        raise ValidationError("risk_weights", "must not be empty", weights)
    if any((not math.isfinite(w)) or w < 0 for w in weights):
        raise ValidationError("risk_weights", "must be finite and >= 0", weights)
    weights = sorted(weights)
    objectives = [_objective(problem, w, time_weight, energy_weight, per) for w in weights]
    if progress is not None and not callable(progress):
        raise RiskoptTypeError(f"progress must be a callable (done, total) -> None, or None; "
                               f"got {progress!r} ({type(progress).__name__})")
    data = problem.to_dict()
    opts = dict(planner_options or {})
    own_pool = None
    if executor is None and workers:
        own_pool = executor = ProcessPoolExecutor(max_workers=int(workers),
                                                  initializer=worker_initializer)
    try:
        results: list = []
        total = len(weights) + (n_budgets if risk_budgets == "auto" else
                                len(risk_budgets or []))
        done = 0

        def tick(k: int = 1) -> None:
            nonlocal done
            done += k
            if progress:
                progress(done, total)

        planner = None
        if executor is None:
            planner = _make_planner(data, model, nodes, opts)
            results = _run(planner, objectives, [], None, warm_start, max_classes, tick)
        else:
            if not hasattr(executor, "submit"):
                raise RiskoptTypeError("executor must have a submit() method (a "
                                       "concurrent.futures.Executor or a dask Client), got "
                                       f"{type(executor).__name__}")
            k = _executor_width(executor)
            futures = [executor.submit(_solve_chunk, data, model, nodes, chunk, [], None,
                                       warm_start, opts, max_classes)
                       for chunk in _chunks(objectives, k)]
            for fut in futures:
                part = fut.result()
                results.extend(part)
                tick(len(part))
        if risk_budgets == "auto":
            budgets = _auto_budgets(results, n_budgets)
        else:
            budgets = [float(b) for b in (risk_budgets or [])]
            if any((not math.isfinite(b)) or b < 0 for b in budgets):
                raise ValidationError("risk_budgets", "must be finite and >= 0", budgets)
        if total != len(weights) + len(budgets):
            # fewer automatic budgets than asked for (a front with few risk gaps)
            total = len(weights) + len(budgets)
            if progress and not budgets:
                progress(done, total)
        budget_results: list = []
        if budgets:
            budget_objective = _objective(problem, 0.0, time_weight, energy_weight, per)
            if executor is None:
                budget_results = _run(planner, [], budgets, budget_objective, warm_start,
                                      max_classes, tick, known=results)
            else:
                known = [_shippable(r, light=True) for r in results]
                futures = [executor.submit(_solve_chunk, data, model, nodes, [], chunk,
                                           budget_objective, warm_start, opts, max_classes,
                                           known)
                           for chunk in _chunks(budgets, _executor_width(executor))]
                for fut in futures:
                    part = fut.result()
                    budget_results.extend(part)
                    tick(len(part))
    except BaseException:            # a signal or an error: no waiting for the queued chunks
        if own_pool is not None:
            stop(own_pool)
            own_pool = None
        raise
    finally:
        if own_pool is not None:
            own_pool.shutdown()
    every = results + budget_results
    w_all = tuple(float(w) for w in weights) + (math.nan,) * len(budget_results)
    b_all = (math.nan,) * len(results) + tuple(float(b) for b in budgets)
    stats = {"solves": len(every), "seconds": time.perf_counter() - t_start,
             "executor": type(executor).__name__ if executor is not None else None}
    front = ParetoFront.from_results(every, weights=w_all, budgets=b_all, problem=problem.name,
                                     stats=stats)
    stats["front_points"] = len(front.points)
    return front


def _executor_width(executor: Any) -> int:
    for attr in ("_max_workers", "max_workers"):
        v = getattr(executor, attr, None)
        if isinstance(v, int) and v > 0:
            return v
    ncores = getattr(executor, "ncores", None)  # dask Client
    if callable(ncores):
        try:
            return max(1, len(ncores()))
        except Exception:
            pass
    return 2
