"""What a plan returns: :class:`PlanResult` with its :class:`PlanStatus`, the :class:`Candidate`
solutions it considered and its :class:`SolverStats`; and the :class:`Transcription` choice.

Examples
--------
>>> PlanStatus.FALLBACK.is_fallback, PlanStatus.LOCALLY_OPTIMAL.is_optimal
(True, True)
>>> PlanStatus.FAILED.has_solution, PlanStatus.OPTIMAL.name
(False, 'optimal')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..._validation import Choice
from ...dynamics import FeasibilityReport, Trajectory
from ...problem import Objective
from ...results import Status

__all__ = ["Transcription", "PlanStatus", "SolverStats", "Candidate", "PlanResult"]


class Transcription(Choice):
    """How the optimal-control problem becomes an NLP.

    ``multiple-shooting``: RK4 multiple shooting (the only one implemented so far).
    """

    MULTIPLE_SHOOTING = "multiple-shooting"


class PlanStatus(Status):
    """Outcome of :meth:`Planner.solve` (see :mod:`riskopt.trajopt.ocp`).

    A :class:`~riskopt.results.Status`: ``has_solution`` (all but ``failed``), ``is_optimal``
    (``optimal``, ``locally-optimal``), ``is_fallback`` (``fallback``).
    """

    OPTIMAL = "optimal"
    LOCALLY_OPTIMAL = "locally-optimal"
    SUBOPTIMAL = "suboptimal"
    BUDGET_EXCEEDED = "budget-exceeded"
    FALLBACK = "fallback"
    FAILED = "failed"


@dataclass(frozen=True)
class SolverStats:
    """Solver statistics of a plan.

    Attributes
    ----------
    iterations : int
        IPOPT iterations over every solve of the plan (seeds, continuation, refinement).
    solve_time : float
        Wall time inside IPOPT, s.
    build_time : float
        Wall time building NLPs (symbolic expansion, derivatives), s; 0 when every NLP came
        from the planner's cache.
    seed_time : float
        Wall time making and evaluating the seeds, s.
    wall_time : float
        Wall time of the whole call, s.
    solves : int
        Number of IPOPT calls.
    return_status : str
        IPOPT's return status of the winning trajectory's last solve (``"seed"`` for a
        fallback).
    refinements : int
        Re-solves forced by the 2 % risk check, the sample spacing or verification.
    solver : str
        The NLP solver that produced the winning trajectory's last solve: ``"ipopt"``,
        ``"fatrop"``, ``"ipopt (after fatrop: <its status>)"`` when FATROP failed and IPOPT
        re-solved (:attr:`PlannerOptions.solver`), or ``"seed"`` for a fallback.
    """

    iterations: int = 0
    solve_time: float = 0.0
    build_time: float = 0.0
    seed_time: float = 0.0
    wall_time: float = 0.0
    solves: int = 0
    return_status: str = ""
    refinements: int = 0
    solver: str = ""


@dataclass(frozen=True, eq=False)
class Candidate:
    """One local solution (or seed) considered by a plan.

    Attributes
    ----------
    seed : str
        The seed it started from.
    way_round : tuple of (int, int)
        ``(zone index, winding number)`` for every zone the trajectory winds round relative to
        the reference line (:func:`way_round`); ``()`` for the reference line's class.
    model : str
        ``"quadrotor"`` or ``"point-mass"`` (exploration solutions of a quadrotor plan are
        point-mass trajectories).
    stage : str
        ``"seed"``, ``"explore"`` or ``"final"``.
    ipopt_status : str
        IPOPT's return status (``"seed"`` for a seed).
    success : bool
        IPOPT converged (True for a seed).
    objective, risk, time, energy : float
        Exact values of the trajectory (risk from
        :meth:`~riskopt.dynamics.Trajectory.exposure`), under the plan's weights.
    iterations : int
    solve_time : float, s
    feasible : bool or None
        Whether :func:`~riskopt.dynamics.verify` passed (None: not checked).
    trajectory : Trajectory
    homotopy : str
        How it passes the zones in its way (:func:`~riskopt.trajopt.ocp.classes.label`:
        ``"round-left"``, ``"over"``, ``"wait"``, ...).
    """

    seed: str
    way_round: tuple
    model: str
    stage: str
    ipopt_status: str
    success: bool
    objective: float
    risk: float
    time: float
    energy: float
    iterations: int = 0
    solve_time: float = 0.0
    feasible: bool | None = None
    trajectory: Trajectory | None = field(default=None, repr=False)
    homotopy: str = ""


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Result of :meth:`Planner.solve` / :func:`plan`.

    Attributes
    ----------
    trajectory : Trajectory
        The winning trajectory (verified, unless ``status`` is ``failed``).
    status : PlanStatus
    risk : float
        EXACT integrated risk of ``trajectory`` (metric ``profile``: each zone's own density,
        ``per`` distance (m² for linear zones) or time).
    time : float
        Flight time, s.
    energy : float
        Electrical energy, J.
    length : float
        Ground-track length, m.
    objective : float
        ``w_risk risk + w_time time + w_energy energy`` (exact; for a ``risk_budget`` solve,
        ``w_time time + w_energy energy``).
    weights : Objective
        The weights used (with ``per``).
    seed : str
        Name of the seed the winner came from.
    way_round : tuple
        The winner's homotopy class (:func:`way_round`).
    candidates : tuple of Candidate
        Every seed and local solution considered.
    stats : SolverStats
    report : FeasibilityReport
        :func:`~riskopt.dynamics.verify` of ``trajectory`` (terrain and altitude band
        included; per-interval re-simulation for the quadrotor).
    risk_estimate : float
        The NLP's smoothed estimate of the risk (NaN for a fallback).
    risk_budget : float or None
    budget_met : bool or None
        Whether the exact risk meets ``risk_budget`` (within :meth:`Planner.budget_excess`'s
        tolerance).
    nodes : int
    message : str
    homotopy : str
        How the trajectory passes the zones in its way, in altitude and time as well as
        round them (:func:`~riskopt.trajopt.ocp.classes.label`): ``"round-left"``,
        ``"round-right"``, ``"over"``, ``"under"``, ``"wait"``, ``"ahead"``, ``"cross"``, joined
        by ``+`` for several zones; ``"direct"`` when no zone is in the way.

    Examples
    --------
    >>> from riskopt.plan import Planner
    >>> from riskopt.problem import Problem
    >>> p = Problem("hop", [], start=[0, 0], goal=[5, 0], altitude=5)
    >>> res = Planner(p, model="point-mass", nodes=10).solve()
    >>> res.iterations == res.stats.iterations, res.trajectory.duration == res.time
    (True, True)
    """

    trajectory: Trajectory
    status: PlanStatus
    risk: float
    time: float
    energy: float
    length: float
    objective: float
    weights: Objective
    seed: str
    way_round: tuple
    candidates: tuple
    stats: SolverStats
    report: FeasibilityReport
    risk_estimate: float = math.nan
    risk_budget: float | None = None
    budget_met: bool | None = None
    nodes: int = 0
    message: str = ""
    _warm: dict[str, Any] | None = field(default=None, repr=False, compare=False)
    homotopy: str = ""

    @property
    def iterations(self) -> int:
        """IPOPT iterations of the whole plan (``stats.iterations``)."""
        return self.stats.iterations

    @property
    def solve_time(self) -> float:
        """Wall time inside IPOPT, s (``stats.solve_time``)."""
        return self.stats.solve_time

    @property
    def build_time(self) -> float:
        """Wall time building NLPs, s (``stats.build_time``)."""
        return self.stats.build_time

    def __repr__(self) -> str:
        return (f"PlanResult(status='{self.status.value}', risk={self.risk:.6g}, "
                f"time={self.time:.6g} s, energy={self.energy:.6g} J, "
                f"objective={self.objective:.6g}, seed={self.seed!r})")
