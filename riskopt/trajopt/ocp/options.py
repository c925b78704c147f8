"""The NLP planner's tuning: :class:`PlannerOptions`, and IPOPT/CasADi's solver options.

Every number the planner decides by (continuation, back-offs, tolerances of the risk check,
multi-start pruning, IPOPT's barrier starts) is a field of :class:`PlannerOptions`, with the
defaults the method was tuned with; :class:`~riskopt.plan.Planner` and :func:`~riskopt.plan.plan`
take one as ``options=``.  The options IPOPT itself receives (``solver_options=``) are turned
into CasADi's ``nlpsol`` dictionary by :func:`solver_options`.

Examples
--------
>>> opts = PlannerOptions(max_refinements=1)
>>> opts.max_refinements, opts.final_kappa
(1, 0.005)
>>> solver_options({"max_iter": 50})["ipopt.max_iter"]
50
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..._validation import Choice
from ...errors import RiskoptTypeError

__all__ = ["NLPSolver", "PlannerOptions", "DEFAULT_OPTIONS", "solver_options", "options_key"]


class NLPSolver(Choice):
    """The solver of the quadrotor NLP (:attr:`PlannerOptions.solver`).

    ``ipopt``: IPOPT with MUMPS on the multiple-shooting NLP (the default).
    ``fatrop``: FATROP (shipped with casadi) on the same NLP written stage by stage
    (:mod:`riskopt.trajopt.ocp.stagewise`); any FATROP failure re-solves with IPOPT, and
    :attr:`SolverStats.solver <riskopt.trajopt.ocp.result.SolverStats.solver>` says which
    solver produced the answer.  The point mass is always solved by IPOPT (its exploration
    NLP carries an input-rate term that couples neighbouring stages).
    """

    IPOPT = "ipopt"
    FATROP = "fatrop"


@dataclass(frozen=True, kw_only=True)
class PlannerOptions:
    """Tuning of the NLP planner (keyword-only, frozen; the defaults are the tuned method).

    Attributes
    ----------
    explore_kappas : tuple of float
        Smoothing continuation of the exploration stage (``delta = kappa r``), dimensionless;
        each solve warm starts the next.  Default ``(0.1, 0.025)``.
    final_kappa : float
        Smoothing of the final (and every warm) solve, dimensionless.  Default 0.005.
    explore_max_nodes : int
        Most intervals of the exploration NLP (``explore_nodes`` default ``min(N, this)``).
        Default 40.
    explore_max_subsamples : int
        Most risk samples per interval in the exploration NLP (unless ``subsamples`` is given).
        Default 8.
    max_subsamples : int
        Most risk samples per interval chosen by the spacing rule.  Default 32.
    samples_per_size : float
        Risk samples per smallest zone size at top speed over the expected interval (the rule
        ``M = ceil(samples_per_size v_max h / r_min)``).  Default 4.
    spacing_ratio : float
        Largest allowed sample spacing after a solve, in units of the smallest zone size;
        beyond it ``M`` doubles.  Default 0.5.
    sample_budget : int
        Cap of the refinement's ``M``: ``sample_budget / (N zones)`` samples per interval.
        Default 40000.
    yaw_regularization : float
        Weight of the mean squared yaw rate (over its limit) in the quadrotor NLP,
        dimensionless.  Default 1e-5.
    lift_regularization : float
        Input-rate regulariser ``rho`` of the point-mass exploration of a quadrotor plan,
        dimensionless.  Default 0.1.
    speed_epsilon : float
        Smoothing of ``|v|`` in per-distance risk, m/s.  Default 0.01.
    max_rotation : float
        Largest attitude rotation per interval of the quadrotor NLP (``|omega| h``), rad.
        Default 0.3.
    backoff : float
        Relative back-off of the point mass's speed, tilt, body-rate and thrust limits.
        Default 1e-3.
    backoff_quadrotor : float
        The same for the quadrotor (its states move more between nodes).  Default 5e-3.
    backoff_growth : float
        Factor of the back-off when verification finds a limit broken between nodes.
        Default 5.
    max_backoff : float
        Largest relative back-off of the refinement.  Default 0.05.
    max_rk4_steps : int
        Most RK4 sub-steps per interval of the refinement.  Default 8.
    margin : float
        Margin of the Hermite control points on the terrain and the altitude band, m.
        Default 1e-6.
    mismatch_rel : float
        Relative tolerance of the NLP's risk estimate against the exact risk.  Default 0.02.
    mismatch_abs : float
        Absolute tolerance of the same check, times the largest zone's central-crossing line
        integral (``w r²`` for linear zones, ``2 w r`` for uniform ones), per kind of zone
        (zero-risk solutions: the softplus tail).  Default 1e-3.
    max_refinements : int
        Most re-solves of one solution by the risk check, the sample spacing or verification.
        Default 3.
    budget_tightening : float
        A refined budget solve lowers the NLP's budget by this times the exact risk's excess.
        Default 1.2.
    budget_rtol : float
        Relative tolerance of every risk-budget decision (:meth:`Planner.budget_excess`).
        Default 1e-6.
    budget_atol : float
        Absolute tolerance of the same, times the largest zone's ``w r²``.  Default 1e-9.
    keep_ratio : float
        Exploration solutions within this ratio of the best objective are polished.
        Default 1.02.
    keep_max : int
        Most exploration solutions polished.  Default 2.
    seed_prune : float
        Automatic seeds whose cheap estimate exceeds this times the best are dropped.
        Default 2.5.
    seed_keep : int
        ... but this many best seeds are always kept.  Default 3.
    seed_speed : float
        Fraction of the top speed the cheap seed estimate flies at.  Default 0.7.
    smooth_max_length : float
        Seed paths longer than this times ``|ST|`` get the fast flat seed instead of
        :func:`~riskopt.trajopt.smoothing.smooth`.  Default 2.
    seed_node_spacing : float
        Node spacing of the smoothed seeds, m.  Default 0.1.
    same_point : float
        Relative objective gap under which a warm re-solve returned to its warm start.
        Default 1e-6.
    resolution : float
        Relative objective error the smoothed risk may leave (a warm re-solve worse than its
        start by less returns the start as locally optimal).  Default 1e-3.
    polish_mu : float
        IPOPT's initial barrier parameter for the polish of a lifted guess.  Default 1e-3.
    warm_mu : float
        IPOPT's initial barrier parameter of a primal-dual warm start.  Default 1e-6.
    warm_bound_push : float
        IPOPT's ``warm_start_*bound_push`` of a primal-dual warm start.  Default 1e-6.
    hard_margin : float
        Clearance the NLP keeps from hard zones, m: in plan view, above a ceiling and below a
        floor (:mod:`~riskopt.trajopt.ocp.zones3d`); the returned trajectory is checked on the
        continuous curve against half of it
        (:func:`~riskopt.dynamics.hardzones.hard_zone_check`).  Default 1.
    hard_time_margin : float
        Seconds the NLP keeps from the ends of a hard zone's activity windows.  Default 0.25.
    explore_max_iter_3d : int
        IPOPT iteration cap of each exploration solve when zones have bands, motion, windows
        or are hard (a slow seed creeping along a time window should not eat the budget; the
        polish continues from where it stopped).  Default 300.
    solver : NLPSolver or str
        Solver of the quadrotor NLP, ``"ipopt"`` (default) or ``"fatrop"`` (IPOPT stays the
        fallback); see :class:`NLPSolver`.  ``examples/benchmarks/bench_nlp.py`` compares them.
    fatrop_max_iter : int
        FATROP's iteration limit before the IPOPT fallback takes over.  Default 200.

    Examples
    --------
    >>> PlannerOptions().explore_kappas
    (0.1, 0.025)
    >>> PlannerOptions(keep_max=3).keep_max
    3
    """

    explore_kappas: tuple = (0.1, 0.025)
    final_kappa: float = 0.005
    explore_max_nodes: int = 40
    explore_max_subsamples: int = 8
    max_subsamples: int = 32
    samples_per_size: float = 4.0
    spacing_ratio: float = 0.5
    sample_budget: int = 40000
    yaw_regularization: float = 1e-5
    lift_regularization: float = 1e-1
    speed_epsilon: float = 0.01
    max_rotation: float = 0.3
    backoff: float = 1e-3
    backoff_quadrotor: float = 5e-3
    backoff_growth: float = 5.0
    max_backoff: float = 0.05
    max_rk4_steps: int = 8
    margin: float = 1e-6
    mismatch_rel: float = 0.02
    mismatch_abs: float = 1e-3
    max_refinements: int = 3
    budget_tightening: float = 1.2
    budget_rtol: float = 1e-6
    budget_atol: float = 1e-9
    keep_ratio: float = 1.02
    keep_max: int = 2
    seed_prune: float = 2.5
    seed_keep: int = 3
    seed_speed: float = 0.7
    smooth_max_length: float = 2.0
    seed_node_spacing: float = 0.1
    same_point: float = 1e-6
    resolution: float = 1e-3
    polish_mu: float = 1e-3
    warm_mu: float = 1e-6       # 24/22/30 iterations on companion-14 against 47/31/29 at 1e-5
    warm_bound_push: float = 1e-6
    hard_margin: float = 1.0
    hard_time_margin: float = 0.25
    explore_max_iter_3d: int = 300
    solver: NLPSolver = NLPSolver.IPOPT
    fatrop_max_iter: int = 200

    def __post_init__(self) -> None:
        object.__setattr__(self, "solver", NLPSolver.coerce(self.solver, "PlannerOptions.solver"))
        object.__setattr__(self, "explore_kappas", tuple(float(k) for k in self.explore_kappas))
        if not self.explore_kappas:
            raise RiskoptTypeError("PlannerOptions.explore_kappas must hold at least one kappa")


DEFAULT_OPTIONS = PlannerOptions()
"""The tuned defaults."""


def coerce_options(options: Any) -> PlannerOptions:
    """``options`` as a :class:`PlannerOptions` (None: the defaults)."""
    if options is None:
        return DEFAULT_OPTIONS
    if not isinstance(options, PlannerOptions):
        raise RiskoptTypeError(f"options must be a PlannerOptions or None, got "
                               f"{type(options).__name__}")
    return options


_CASADI_KEYS = {"expand", "print_time", "jit", "compiler", "jit_options", "error_on_fail",
                "verbose", "record_time", "bound_consistency", "calc_lam_x", "calc_lam_p",
                "calc_f", "calc_g", "calc_multipliers", "iteration_callback",
                "iteration_callback_step", "warn_initial_bounds", "eval_errors_fatal"}


def solver_options(user: Mapping[str, Any] | None) -> dict[str, Any]:
    """CasADi's ``nlpsol`` options: riskopt's IPOPT defaults updated by ``user``.

    Keys without a dot that are not CasADi options are IPOPT's (``"max_iter"`` means
    ``"ipopt.max_iter"``); ``"riskopt.structured": False`` uses CasADi's own derivatives;
    ``"fatrop.<name>"`` keys go to FATROP (with ``PlannerOptions(solver="fatrop")``).

    Parameters
    ----------
    user : mapping or None

    Returns
    -------
    dict
    """
    opts: dict[str, Any] = {
        "expand": True, "print_time": False, "error_on_fail": False, "calc_lam_p": False,
        "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": 1000,
        "ipopt.tol": 1e-6, "ipopt.constr_viol_tol": 1e-6,
        "ipopt.linear_solver": "mumps",
    }
    if user is None:
        return opts
    if not isinstance(user, Mapping):
        raise RiskoptTypeError(f"solver_options must be a mapping of IPOPT/CasADi options, got "
                               f"{type(user).__name__}")
    for key, val in user.items():
        if not isinstance(key, str):
            raise RiskoptTypeError(f"solver_options keys must be strings, got {key!r}")
        name = key if ("." in key or key in _CASADI_KEYS) else f"ipopt.{key}"
        opts[name] = val
    return opts


def options_key(opts: Mapping[str, Any]) -> tuple:
    """A hashable key of a solver-options dictionary (one built NLP per key)."""
    return tuple(sorted((k, repr(v)) for k, v in opts.items()))
