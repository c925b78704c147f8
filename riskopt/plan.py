"""Planning under vehicle dynamics: the public home of :func:`plan` and :class:`Planner`.

``plan(problem)`` trades the integrated risk of the zones against flight time and energy with
a CasADi/IPOPT nonlinear program over the quadrotor (or point-mass) dynamics, multi-started
from the paper's strategies; :class:`Planner` builds the program once and re-solves it for new
weights, risk budgets or warm starts (Pareto sweeps).  The method, its smoothing and its
guarantees are described in :mod:`riskopt.trajopt.ocp`; its tuning is a
:class:`PlannerOptions` (``options=``).

This module does not import CasADi: it loads with the first solve.

Examples
--------
>>> from riskopt.problem import Problem
>>> from riskopt.zones import CircleZone
>>> p = Problem("pass", [CircleZone([10, 0], 3.0)], start=[0, 0], goal=[20, 0], altitude=5)
>>> res = plan(p, model="point-mass", nodes=20, weights={"risk": 10.0})
>>> res.report.ok, res.status in (PlanStatus.OPTIMAL, PlanStatus.LOCALLY_OPTIMAL)
(True, True)
>>> bool(res.risk < 0.01 * 3.0 ** 2)               # goes round the zone
True
"""

from __future__ import annotations

from .trajopt.ocp import (
    SEED_NAMES,
    Candidate,
    Planner,
    PlannerOptions,
    PlanResult,
    PlanStatus,
    SolverStats,
    Transcription,
    WarmStartPool,
    minimum_time_bound,
    plan,
    start_objective,
    way_round,
)

__all__ = [
    "plan",
    "Planner",
    "PlanResult",
    "PlanStatus",
    "PlannerOptions",
    "Candidate",
    "SolverStats",
    "Transcription",
    "way_round",
    "minimum_time_bound",
    "SEED_NAMES",
    "WarmStartPool",
    "start_objective",
]
