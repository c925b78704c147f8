"""Choosing the answer of a solve: the best verified solution, never worse than the best seed.

:func:`finish` verifies the attempts, ranks them (:func:`~riskopt.trajopt.ocp.refine.rank`),
falls back to the best eligible seed when it is better (or every solve failed), keeps a warm
start IPOPT only returned to (within the smoothed risk's resolution), decides the
:class:`~riskopt.trajopt.ocp.result.PlanStatus` and assembles the
:class:`~riskopt.trajopt.ocp.result.PlanResult` (with what the next warm start needs).
"""

from __future__ import annotations

import logging
import math
import time as _time
from typing import TYPE_CHECKING

from ...problem import Objective
from .classes import label
from .refine import mismatch, rank
from .result import PlanResult, PlanStatus, SolverStats
from .seeds import seed_candidate, seed_eligible

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .planner import Planner

__all__ = ["finish"]

logger = logging.getLogger(__name__)


def finish(planner: Planner, attempts: list, seed_list: list, complete: bool, w: Objective,
           budget: float | None, stats: dict, candidates: list, t_start: float) -> PlanResult:
    """The :class:`PlanResult` of a solve from its attempts and seeds (see the module)."""
    opts = planner.options
    is_budget = budget is not None
    verified = []
    for a in attempts:
        if a.report is None:
            a.report = planner._verify(a.trajectory)
        if a.report.ok:
            verified.append(a)
    verified.sort(key=lambda a: rank(planner, a, budget))
    best = verified[0] if verified else None
    # the guarantee: never worse than the best seed
    seed_cands = [(seed_candidate(planner, s, w, is_budget), s) for s in seed_list]
    seed_cands.sort(key=lambda cs: rank(planner, cs[0], budget))
    fallback = None
    for c, s in seed_cands:
        if best is not None and rank(planner, c, budget) >= rank(planner, best, budget):
            break
        if seed_eligible(planner, s):
            fallback = (c, s)
            break
    message = ""
    kept = None
    if (fallback is not None and best is not None and best.raw.success
            and fallback[1].is_warm_start and budget is None
            and best.objective <= fallback[0].objective * (1 + opts.resolution) + 1e-12):
        # IPOPT converged to its warm start, or to a point worse than it by less than the
        # smoothed risk's resolution (the smoothing's tail outside the zones costs a little
        # time for no exact risk): the warm start's own trajectory is returned (never
        # worse), with IPOPT's multipliers for the next warm start
        kept, fallback = fallback, None
    if fallback is not None:
        c, s = fallback
        status = PlanStatus.FALLBACK
        traj, report = s.trajectory, s._report
        risk, T, E, obj = c.risk, c.time, c.energy, c.objective
        seed, way, est = s.name, s.way, math.nan
        ret = "seed"
        solver = "seed"
        message = ("no verified NLP solution" if best is None else
                   f"the seed {s.name!r} beats every NLP solution") + "; returning the seed"
        warm = None
    elif best is not None:
        traj, report = best.trajectory, best.report
        risk, T, E, obj = best.risk, best.time, best.energy, best.objective
        seed, way, est = best.seed, best.way, best.estimate
        ret = best.raw.status
        solver = best.raw.solver
        off = mismatch(planner, best, w, budget)
        if not best.raw.success:
            status = PlanStatus.SUBOPTIMAL
        elif complete and not off and all(
                a.raw is not None and a.raw.success for a in attempts):
            status = PlanStatus.OPTIMAL
        else:
            status = PlanStatus.LOCALLY_OPTIMAL
        if best.raw.success:       # ready for warm re-solves (sweeps): build it now
            nlp_best = planner._nlp(best.spec, stats)
            if nlp_best._warm_solver is None:
                tb = _time.perf_counter()
                nlp_best.warm_solver()
                stats["build_time"] += _time.perf_counter() - tb
        if kept is not None:
            c, s = kept
            traj, report = s.trajectory, s._report or planner._verify(s.trajectory)
            risk, T, E, obj = c.risk, c.time, c.energy, c.objective
            rel = best.objective / max(c.objective, 1e-300) - 1
            if rel <= opts.same_point:
                message = ("IPOPT converged to the warm start (objective within "
                           f"{opts.same_point:g}); returning the warm start's trajectory")
            else:
                if status is PlanStatus.OPTIMAL:
                    status = PlanStatus.LOCALLY_OPTIMAL
                message = (f"IPOPT's converged point is {100 * rel:.2g} % worse than its "
                           "warm start in the exact objective, within the smoothed risk's "
                           f"{100 * opts.resolution:g} % resolution; returning the warm "
                           "start's trajectory")
        warm = {"planner": planner, "spec": best.spec, "w": best.raw.w, "lam_x": best.raw.lam_x,
                "lam_g": best.raw.lam_g, "kappa": best.kappa, "backoff": best.backoff,
                "rotation": best.rotation,
                "p": best.p,
                "budget": budget}
    else:
        # nothing verified, no eligible seed: the least-bad attempt
        pool = attempts or []
        a = min(pool, key=lambda a: rank(planner, a, budget)) if pool else None
        status = PlanStatus.FAILED
        if a is not None:
            traj, report = a.trajectory, a.report
            risk, T, E, obj = a.risk, a.time, a.energy, a.objective
            seed, way, est, ret = a.seed, a.way, a.estimate, a.raw.status
            solver = a.raw.solver
        else:  # pragma: no cover - attempts always exist
            s = seed_list[0]
            c = seed_candidate(planner, s, w, is_budget)
            traj, report = s.trajectory, planner._verify(s.trajectory)
            risk, T, E, obj = c.risk, c.time, c.energy, c.objective
            seed, way, est, ret = s.name, s.way, math.nan, "seed"
            solver = "seed"
        message = "no trajectory passed verify: " + "; ".join(str(v) for v in
                                                               report.violations[:3])
        warm = None
    met = None
    if is_budget:
        met = planner.budget_excess(risk, budget) <= 0
        if not met and not status.is_fallback and status.has_solution:
            status = PlanStatus.BUDGET_EXCEEDED
    st = SolverStats(stats["iterations"], stats["solve_time"], stats["build_time"],
                     stats["seed_time"], _time.perf_counter() - t_start, stats["solves"], ret,
                     stats["refinements"], solver)
    res = PlanResult(traj, status, risk, T, E, float(traj.length), obj, w, seed, way,
                     tuple(candidates), st, report, est, budget, met, planner.nodes, message,
                     warm, label(traj, planner.problem))
    logger.info("plan %s: %r", planner.problem.name, res)
    return res
