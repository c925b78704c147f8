"""Starts of a solve: the cold multi-start from the seeds, the warm start, and a pool of them.

:func:`cold` merges the seeds by homotopy class, explores each distinct one (continuation in
``kappa``, on the point mass for a quadrotor plan, in parallel with an executor: :class:`_Task`,
:func:`_run_task`), and polishes the best at the full model and grid; :func:`warm` re-solves
from one previous solution (primal-dual when it came from the same planner).  A
:class:`WarmStartPool` keeps one solution per homotopy class and offers them as warm starts
ranked by the full objective of new weights (:func:`start_objective`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ...dynamics import ModelKind, Trajectory, make_model
from ...errors import RiskoptTypeError, ValidationError
from ...problem import Objective
from .classes import crosses_hard
from .guesses import _resample
from .homotopy import distinct, track, way_round
from .options import PlannerOptions
from .refine import _Attempt, candidate, rank_explore, refine
from .result import Candidate, PlanResult
from .seeds import WARM_START, _Seed, make_seeds, seed_candidate
from .transcription import _P_JS, _P_KAPPA, _Bounds, _get_nlp, _Raw, _Spec

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .planner import Planner

__all__ = ["WarmStartPool", "start_objective"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class _Task:
    """A continuation run from one seed (picklable, for executors)."""

    spec: _Spec
    options: dict
    tuning: PlannerOptions
    X: np.ndarray
    U: np.ndarray
    T: float
    bc: _Bounds
    kappas: tuple
    p: np.ndarray


@dataclass(frozen=True)
class _TaskResult:
    raws: tuple
    build_time: float
    estimate: tuple           # (step, smooth), see _NLP.estimate


def _run_task(task: _Task, cache: dict | None = None) -> _TaskResult:
    """Continuation solves of one seed: each ``kappa`` warm started from the previous."""
    nlp = _get_nlp(task.spec, task.options, cache, task.tuning)
    build = nlp.build_time if getattr(nlp, "_fresh", False) else 0.0
    nlp._fresh = False  # type: ignore[attr-defined]
    bounds = nlp.bounds(task.bc)
    w0 = nlp.pack(task.X, task.U, task.T)
    raws: list[_Raw] = []
    lam_x = lam_g = None
    for kappa in task.kappas:
        p = task.p.copy()
        p[_P_KAPPA] = kappa
        raw = nlp.solve(w0, p, bounds, lam_x=lam_x, lam_g=lam_g)
        if not raw.success and lam_x is not None:
            raws.append(raw)
            raw = nlp.solve(w0, p, bounds)
        raws.append(raw)
        if raw.success or lam_x is None:
            w0, lam_x, lam_g = raw.w, raw.lam_x, raw.lam_g
    p = task.p.copy()
    p[_P_KAPPA] = task.kappas[-1]
    return _TaskResult(tuple(raws), build, nlp.estimate(raws[-1].w, p))


def cold(planner: Planner, seeds: Any, w: Objective, budget: float | None, stats: dict,
         candidates: list, executor: Any, tick: Any) -> tuple[list, list, bool]:
    """The multi-start: ``(final attempts, seeds, complete)`` (complete: every distinct seed
    converged)."""
    opts = planner.options
    is_budget = budget is not None
    seed_list = make_seeds(planner, seeds, stats, w, is_budget)
    if not seed_list:
        raise ValidationError("seeds", "gave no usable seed (every planner or smoothing "
                              "failed; see the log)", seeds)
    seed_cands = [seed_candidate(planner, s, w, is_budget) for s in seed_list]
    # merge seeds that go round the zones the same way (and, in altitude and time, that
    # pass them the same way: over / under / wait ...)
    ways = distinct([(c.way_round, c.homotopy if planner._3d else "") for c in seed_cands],
                    [c.objective for c in seed_cands])
    ways = [i for i in ways if not crosses_hard(seed_list[i].trajectory, planner.problem)] \
        or ways                           # through a hard zone: explored only as a last resort
    logger.info("%d seeds, %d distinct ways round", len(seed_list), len(ways))
    candidates.extend(seed_cands)
    # exploration
    explore_model = make_model(planner.explore_kind, planner.vehicle)
    Ne = planner.explore_nodes
    same = explore_model.kind is planner.model.kind and Ne == planner.nodes
    tasks = []
    T_est = float(np.median([seed_list[i].trajectory.duration for i in ways]))
    spec = planner._spec(explore_model.kind, Ne, w.per.value, T_est)
    if planner.subsamples is None and spec.subsamples > opts.explore_max_subsamples:
        spec = replace(spec, subsamples=opts.explore_max_subsamples)
    task_options = planner.solver_options
    if planner._3d:          # zones in altitude and time: cap each exploration solve
        task_options = {**task_options, "ipopt.max_iter": min(
            int(task_options.get("ipopt.max_iter", 1000)), opts.explore_max_iter_3d)}
    for i in ways:
        seed = seed_list[i]
        T_s = seed.trajectory.duration
        X, U = _resample(seed.trajectory, explore_model, Ne)
        j_ref = max(seed_cands[i].objective, 1e-9)
        reg = opts.lift_regularization if (explore_model.kind is ModelKind.POINT_MASS
                            and planner.model.kind is ModelKind.QUADROTOR) else 0.0
        kappas = opts.explore_kappas + ((opts.final_kappa,) if same else ())
        bc = planner._bc(explore_model, risk_budget=budget)
        tasks.append(_Task(planner._classed(spec, seed.trajectory), task_options, opts, X, U,
                           T_s, bc, kappas, planner._params(w, is_budget, j_ref, kappas[0], reg)))
    total = len(tasks) + 1                         # at least one final polish
    tick(0, total)
    results = []
    if executor is not None and len(tasks) > 1:
        futures = [executor.submit(_run_task, t) for t in tasks]
        for f in futures:
            results.append(f.result())
            tick(len(results), total)
    else:
        for t in tasks:
            results.append(_run_task(t, planner._cache))
            tick(len(results), total)
    attempts: list[_Attempt] = []
    classes: dict[int, str] = {}          # attempt -> its class (round / over / wait ...)
    complete = True
    for i, task, res in zip(ways, tasks, results):
        stats["build_time"] += res.build_time
        for raw in res.raws:
            planner._record(stats, raw)
        raw = res.raws[-1]
        traj = planner._trajectory(task.spec, raw.w)
        risk, T, E, obj = planner._evaluate(traj, w, is_budget)
        p_last = task.p.copy()
        p_last[_P_KAPPA] = task.kappas[-1]
        est = res.estimate
        att = _Attempt(seed_list[i].name, "explore", task.spec, raw, p_last, task.kappas[-1],
                       traj, risk, T, E, obj, way_round(track(traj, planner.r_min), planner.problem),
                       est, None, sum(r.iterations for r in res.raws),
                       sum(r.time for r in res.raws))
        if not raw.success:
            complete = False
        attempts.append(att)
        candidates.append(candidate(att, "explore", planner.problem))
        classes[id(att)] = candidates[-1].homotopy if planner._3d else ""
    ok = [a for a in attempts if a.raw is not None and a.raw.success] or attempts
    # choose what to polish (a budget broken by less than the refinement corrects counts
    # as met here: the exploration's smoothed risk is coarser than the final one's)
    ok.sort(key=lambda a: rank_explore(planner, a, budget))
    keep: list[_Attempt] = []
    seen: set = set()
    for a in ok:
        key = (a.way, classes[id(a)])
        if key in seen:
            continue
        first = rank_explore(planner, keep[0], budget) if keep else None
        if first is not None and (rank_explore(planner, a, budget)[0] != first[0] or
                                  rank_explore(planner, a, budget)[1]
                                  > opts.keep_ratio * max(first[1], 1e-12)):
            break
        keep.append(a)
        seen.add(key)
        if len(keep) >= opts.keep_max:
            break
    finals = []
    total = len(tasks) + len(keep)
    for a in keep:
        if same:
            finals.append(refine(planner, a, w, budget, stats))
        else:
            X, U = _resample(a.trajectory, planner.model, planner.nodes)
            spec = planner._classed(planner._spec(planner.model.kind, planner.nodes,
                                                  w.per.value, a.time), a.trajectory)
            nlp = planner._nlp(spec, stats)
            p = planner._params(w, is_budget, max(a.objective, 1e-9), opts.final_kappa)
            bc = planner._bc(planner.model, risk_budget=budget)
            bounds = nlp.bounds(bc)
            w0 = nlp.pack(X, U, a.time)
            raw = nlp.solve(w0, p, bounds, polish=True)
            if not raw.success:
                planner._record(stats, raw)
                raw = nlp.solve(w0, p, bounds)      # from IPOPT's default barrier
            planner._record(stats, raw)
            traj = planner._trajectory(spec, raw.w)
            risk, T, E, obj = planner._evaluate(traj, w, is_budget)
            b = _Attempt(a.seed, "final", spec, raw, p, opts.final_kappa, traj, risk, T, E, obj,
                         way_round(track(traj, planner.r_min), planner.problem),
                         nlp.estimate(raw.w, p), None, raw.iterations, raw.time)
            finals.append(refine(planner, b, w, budget, stats))
        if not finals[-1].raw.success:
            complete = False
        tick(len(tasks) + len(finals), total)
    for f in finals:
        candidates.append(candidate(f, "final", planner.problem))
    return finals, seed_list, complete


def warm(planner: Planner, warm_start: Any, w: Objective, budget: float | None, stats: dict,
         candidates: list) -> tuple[list, list, bool]:
    """One solve from a previous solution: ``([attempt], [its seed], converged)``."""
    is_budget = budget is not None
    raw0 = None
    if isinstance(warm_start, PlanResult):
        traj0 = warm_start.trajectory
        info = warm_start._warm
        if info is not None and info.get("planner") is planner:
            raw0 = info
    elif isinstance(warm_start, Trajectory):
        traj0 = warm_start
    else:
        raise RiskoptTypeError(f"warm_start must be a PlanResult or a Trajectory, got "
                               f"{type(warm_start).__name__}")
    seed = _Seed(WARM_START, traj0)
    seed.way = way_round(track(traj0, planner.r_min), planner.problem)
    if isinstance(warm_start, PlanResult) and warm_start.trajectory is traj0:
        if warm_start.report is not None and warm_start._warm is not None and \
                warm_start._warm.get("planner") is planner:
            seed._report = warm_start.report          # verified with these limits
        seed._exposure[warm_start.weights.per.value] = warm_start.risk
    sc = seed_candidate(planner, seed, w, is_budget)
    candidates.append(sc)
    if raw0 is not None and raw0["spec"].per == w.per.value:
        spec = raw0["spec"]
        kappa = raw0["kappa"]
        backoff = raw0["backoff"]
        rotation = raw0.get("rotation")
        nlp = planner._nlp(spec, stats)
        w0, lam_x, lam_g = raw0["w"], raw0["lam_x"], raw0["lam_g"]
        if (raw0["budget"] is None) != (budget is None):
            lam_x = lam_x.copy()
            lam_x[nlp.budget_index(lam_x)] = 0.0
    else:
        spec = planner._classed(planner._reuse(planner._spec(
            planner.model.kind, planner.nodes, w.per.value, traj0.duration)), traj0)
        kappa, backoff, rotation = planner.options.final_kappa, None, None
        nlp = planner._nlp(spec, stats)
        X, U = _resample(traj0, planner.model, planner.nodes)
        w0, lam_x, lam_g = nlp.pack(X, U, traj0.duration), None, None
    # the previous solve's objective scale keeps its multipliers consistent
    j_ref = 1.0 / raw0["p"][_P_JS] if raw0 is not None else max(sc.objective, 1e-9)
    p = planner._params(w, is_budget, j_ref, kappa)
    bounds = nlp.bounds(planner._bc(planner.model, backoff=backoff, risk_budget=budget,
                                 rotation=rotation))
    raw = nlp.solve(w0, p, bounds, lam_x=lam_x, lam_g=lam_g)
    if not raw.success and lam_x is not None:
        planner._record(stats, raw)
        raw = nlp.solve(w0, p, bounds)          # retry cold
    planner._record(stats, raw)
    traj = planner._trajectory(spec, raw.w)
    risk, T, E, obj = planner._evaluate(traj, w, is_budget)
    a = _Attempt(WARM_START, "final", spec, raw, p, kappa, traj, risk, T, E, obj,
                 way_round(track(traj, planner.r_min), planner.problem), nlp.estimate(raw.w, p),
                 None, raw.iterations, raw.time, backoff=backoff, rotation=rotation)
    a = refine(planner, a, w, budget, stats)
    candidates.append(candidate(a, "final", planner.problem))
    return [a], [seed], bool(a.raw.success)


def start_objective(start: Any, weights: Any) -> float:
    """The full objective of a warm start under new weights: ``w_risk risk + w_time time +
    w_energy energy``.

    Parameters
    ----------
    start : PlanResult, Candidate or Trajectory
        Its ``risk``, ``time`` and ``energy`` when it has them (a bare trajectory: risk 0, its
        duration and :meth:`~riskopt.dynamics.trajectory.Trajectory.energy`).
    weights : Objective or mapping
        ``risk``, ``time`` and ``energy`` weights (missing keys of a mapping count 0).

    Returns
    -------
    float

    Examples
    --------
    >>> from types import SimpleNamespace as S
    >>> from riskopt.problem import Objective
    >>> fast, frugal = S(risk=0.0, time=2.0, energy=60.0), S(risk=0.0, time=2.5, energy=40.0)
    >>> w = Objective(risk=0.0, time=1.0, energy=0.1)
    >>> start_objective(fast, w), start_objective(frugal, w)
    (8.0, 6.5)
    """
    def weight(name: str) -> float:
        if isinstance(weights, Objective):
            return float(getattr(weights, name))
        return float(weights.get(name, 0.0) or 0.0)

    traj = getattr(start, "trajectory", start)
    risk = float(getattr(start, "risk", 0.0) or 0.0)
    T = getattr(start, "time", None)
    T = float(traj.duration if T is None else T)
    we = weight("energy")
    E = 0.0
    if we:
        E = getattr(start, "energy", None)
        E = float(traj.energy() if E is None else E)
    return weight("risk") * risk + weight("time") * T + we * E


class WarmStartPool:
    """Distinct local solutions seen so far, one per way round the zones (homotopy class).

    Warm starts from a single previous solution stay in its homotopy class, so a sweep that
    only followed the previous point would never leave the straight line's class as the risk
    weight grows.  Each new weight is therefore warm-started from every class in the pool (up
    to ``max_classes``, the best under the new weights' full objective first,
    :func:`start_objective`) and the best solution kept.

    Parameters
    ----------
    max_classes : int
        Most warm starts :meth:`starts` offers.

    Examples
    --------
    >>> from types import SimpleNamespace as S
    >>> pool = WarmStartPool(1)
    >>> pool.add(S(way_round=(), trajectory="fast", risk=0.0, time=2.0, energy=60.0))
    >>> pool.add(S(way_round=((0, 1),), trajectory="frugal", risk=0.0, time=2.5, energy=40.0))
    >>> [s.trajectory for s in pool.starts({"time": 1.0})]
    ['fast']
    >>> [s.trajectory for s in pool.starts({"time": 1.0, "energy": 0.1})]
    ['frugal']
    """

    def __init__(self, max_classes: int):
        self.max_classes = max_classes
        self.items: dict[Any, Any] = {}

    def add(self, res: Any) -> None:
        """Add a result's converged, verified final candidates and the result itself."""
        for cand in getattr(res, "candidates", ()) or ():
            if getattr(cand, "stage", "") == "final" and cand.success \
                    and cand.trajectory is not None and cand.feasible is not False:
                self._put(cand.way_round, cand)
        way = getattr(res, "way", getattr(res, "way_round", None))
        if way is not None and getattr(res, "trajectory", None) is not None:
            self._put(tuple(way), res)

    def _put(self, way: Any, start: Any) -> None:
        key = tuple(way) if way is not None else ()
        self.items[key] = start

    def starts(self, weights: Any) -> list[Any]:
        """The warm starts for new weights, best first: results as they are, candidates as
        their trajectories (what :meth:`Planner.solve` takes as ``warm_start``)."""
        ranked = sorted(self.items.values(), key=lambda s: start_objective(s, weights))
        return [s.trajectory if isinstance(s, Candidate) else s
                for s in ranked[: self.max_classes]]
