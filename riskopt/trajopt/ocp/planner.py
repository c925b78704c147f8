"""The planner: build the NLP of a problem once, solve it for many weights, budgets and starts.

:class:`Planner` holds the problem's data and the built NLPs and delegates each stage: seeds
(:mod:`.seeds`), the multi-start and warm starts (:mod:`.multistart`), refinement
(:mod:`.refine`), the choice of the answer (:mod:`.selection`); :func:`plan` is the one-call
form.
"""

from __future__ import annotations

import logging
import math
import time as _time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from ..._validation import nonnegative, positive
from ...dynamics import FeasibilityReport, Model, ModelKind, Trajectory, make_model, verify
from ...dynamics import vehicle as _vehicle
from ...errors import InfeasibleProblemError, RiskoptTypeError, UnknownNameError, ValidationError
from ...exposure import Per
from ...problem import Objective, Problem
from . import (  # noqa: F401 (stagewise registers the FATROP solver)
    classes,
    limits,
    multistart,
    risk3d,
    risk_model,
    stagewise,
    zones3d,
)
from . import options as _options
from .guesses import densify
from .options import PlannerOptions, coerce_options, options_key
from .result import Candidate, PlanResult, Transcription
from .selection import finish
from .transcription import (
    _NP,
    _P_EPSV,
    _P_JS,
    _P_KAPPA,
    _P_REG,
    _P_WE,
    _P_WR,
    _P_WT,
    _P_YAW,
    MultipleShooting,
    _get_nlp,
    _Raw,
    _Spec,
    _traj_from,
)

__all__ = ["Planner", "plan"]

logger = logging.getLogger(__name__)


def _no_progress(done: int, total: int) -> None:
    """The default ``progress`` of :meth:`Planner.solve`: report nothing."""


class Planner:
    """Build the NLP of a problem once and solve it for many weights, budgets and warm starts.

    Parameters
    ----------
    problem : Problem
    model : {"quadrotor", "point-mass"} or Model, keyword-only
        The vehicle model (its vehicle is the problem's unless a Model is given).
    nodes : int, optional, keyword-only
        ``N`` intervals.  Default: ``clip(ceil(2.6 |ST| / r_min), 30, 100)`` (two intervals per
        smallest zone size along a path 30 % longer than ST).
    transcription : {"multiple-shooting"}, keyword-only
    rk4_steps : int, optional, keyword-only
        RK4 sub-steps per interval.  Default: 1 for the point mass; for the quadrotor enough
        that the attitude turns at most 2 rad per sub-step at the body-rate limit over the
        expected interval (at most 4); doubled automatically when verification finds the
        re-simulation differs.
    subsamples : int, optional, keyword-only
        ``M`` risk quadrature points per interval (default: the rule in the module docstring).
    explore_model : {"auto", "point-mass", "model"}, keyword-only
        Model of the multi-start exploration: ``"auto"`` is the point mass for a quadrotor plan
        (and the model itself otherwise).
    explore_nodes : int, optional, keyword-only
        Intervals of the exploration NLP (default ``min(N, 40)``).
    clearance : float, optional, keyword-only
        Clearance (m) of the geometric seeds from the zones, also the smoothing corridor
        (default ``min(0.05 r_min, 2 m)``).
    start_velocity : array_like (2,) or (3,), optional, keyword-only
        Velocity at the start, m/s (default: hover).  Seeds start at rest, so with a moving
        start they are only warm starts (not fallbacks).
    altitude_band : (float, float), optional, keyword-only
        Allowed altitude ``(z_min, z_max)``, m (default ``altitude ± max(1, 0.1 altitude)``).
    max_time : float, optional, keyword-only
        Upper bound on the flight time, s.
    solver_options : mapping, optional, keyword-only
        IPOPT options (``"max_iter"`` or ``"ipopt.max_iter"``) and CasADi nlpsol options.
    options : PlannerOptions, optional, keyword-only
        The planner's tuning (continuation, back-offs, tolerances, multi-start pruning);
        default :class:`~riskopt.trajopt.ocp.options.PlannerOptions` ``()``.

    Attributes
    ----------
    options : PlannerOptions
        The tuning in use.
    solver_options : dict
        CasADi ``nlpsol`` options (IPOPT's prefixed ``ipopt.``).

    Raises
    ------
    InfeasibleProblemError
        Before any solve, for a problem no solver can solve (goal outside the terrain, a
        vehicle that cannot hover, ``max_time`` below :func:`minimum_time_bound`, a start
        speed above the vehicle's, an altitude outside the band).

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> from riskopt.zones import CircleZone
    >>> p = Problem("one", [CircleZone([10, 0.5], 2.0)], start=[0, 0], goal=[20, 0],
    ...             altitude=5, vehicle="crazyflie")
    >>> planner = Planner(p, model="point-mass", nodes=20)
    >>> slow = planner.solve(weights={"risk": 0.0, "time": 1.0})
    >>> safe = planner.solve(weights={"risk": 100.0, "time": 1.0}, warm_start=slow)
    >>> bool(safe.risk <= slow.risk), bool(safe.time >= slow.time - 1e-6)
    (True, True)
    >>> Planner(p, max_time=0.5)
    Traceback (most recent call last):
    ...
    riskopt.errors.InfeasibleProblemError: max_time must be >= the minimum flight time ...
    """

    def __init__(self, problem: Problem, *, model: Any = "quadrotor", nodes: int | None = None,
                 transcription: Transcription | str = "multiple-shooting",
                 rk4_steps: int | None = None, subsamples: int | None = None,
                 explore_model: str = "auto", explore_nodes: int | None = None,
                 clearance: float | None = None, start_velocity: Any = None,
                 altitude_band: Any = None, max_time: float | None = None,
                 solver_options: Mapping[str, Any] | None = None,
                 options: PlannerOptions | None = None):
        if not isinstance(problem, Problem):
            raise RiskoptTypeError(f"problem must be a Problem, got {type(problem).__name__}")
        self.problem = problem
        self.options = opts = coerce_options(options)
        self.transcription = Transcription.coerce(transcription, "transcription")
        if isinstance(model, Model):
            self.model = model
        else:
            kind = ModelKind.coerce(model, "model")
            try:
                veh = _vehicle(problem.vehicle)
            except InfeasibleProblemError as exc:
                raise exc.prefixed("vehicle") from None
            self.model = make_model(kind, veh)
        veh = self.model.vehicle
        self.vehicle = veh
        limits.check_geometry(problem)
        self.start_velocity = limits.start_velocity(start_velocity, veh, opts.backoff)
        if altitude_band is None and not problem.band.is_level:     # the problem's band
            self.altitude_band = (problem.band.min, problem.band.max)
        else:
            self.altitude_band = limits.altitude_band(altitude_band, problem.altitude,
                                                      opts.margin)
        self._3d = zones3d.needs_zones3d(problem)      # bands, motion, windows, hard zones
        self.t_lower = limits.minimum_time_bound(problem, veh, start_velocity=self.start_velocity)
        if max_time is not None:
            mt = positive(max_time, "max_time")
            if mt < self.t_lower:
                raise InfeasibleProblemError(
                    "max_time", f"must be >= the minimum flight time {self.t_lower:.6g} s "
                    f"(a proven lower bound for {veh.name}: top speed {veh.max_speed:g} m/s, "
                    "thrust and tilt limits)", mt)
            self.max_time = mt
        else:
            self.max_time = math.inf
        sizes = risk_model.zone_sizes(problem)
        self.r_min = float(sizes.min()) if len(sizes) else math.inf
        S, G = problem.endpoints()
        self.ref_length = float(np.hypot(*(G - S)))
        if nodes is None:
            if math.isfinite(self.r_min):
                n = int(math.ceil(2.6 * self.ref_length / self.r_min))
            else:
                n = 30
            nodes = int(np.clip(n, 30, 100))
        self.nodes = self._int(nodes, "nodes", 2)
        self.rk4_steps = None if rk4_steps is None else self._int(rk4_steps, "rk4_steps", 1)
        self.subsamples = None if subsamples is None else self._int(subsamples, "subsamples", 1)
        if explore_model not in ("auto", "point-mass", "model"):
            raise UnknownNameError("explore_model", explore_model,
                                   ["auto", "point-mass", "model"])
        self.explore_kind = (ModelKind.POINT_MASS if explore_model in ("auto", "point-mass")
                             else self.model.kind)
        self.explore_nodes = min(self.nodes, opts.explore_max_nodes) if explore_nodes is None \
            else self._int(explore_nodes, "explore_nodes", 2)
        if clearance is None:
            clearance = min(0.05 * self.r_min, 2.0) if math.isfinite(self.r_min) else 1.0
        self.clearance = nonnegative(clearance, "clearance")
        self.solver_options = _options.solver_options(solver_options)
        self._cache: dict = {}
        self._seeds: dict = {}
        self._paths: dict = {}
        self._circles = risk_model.circle_data(problem)
        self._polygons = risk_model.polygon_data(problem)
        self._terrain = problem.terrain.as_tuple() if problem.terrain is not None else None
        self._wr2 = risk_model.max_wr2(problem)
        # step profiles (uniform, gaussian) and polygons jump at their boundary, the others are
        # continuous: each kind's part of the risk estimate is refined its own way (refine)
        self._step_zones = risk_model.step_zones(problem)      # per zone, in zone order
        self._wr2_parts = risk_model.wr2_parts(problem)

    # -- validation --------------------------------------------------------------------
    @staticmethod
    def _int(value: Any, name: str, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
            raise ValidationError(name, f"must be an integer >= {minimum}", value)
        return int(value)

    # -- weights -------------------------------------------------------------------------
    def _weights(self, weights: Any, per: Any) -> Objective:
        base = self.problem.objective
        if weights is None:
            obj = base
        elif isinstance(weights, Objective):
            obj = weights
        elif isinstance(weights, Mapping):
            valid = ("risk", "time", "energy", "per")
            for key in weights:
                if key not in valid:
                    raise UnknownNameError("weights key", key, valid)
            data = base.to_dict()
            data.update(dict(weights))
            try:
                obj = Objective(**data)
            except ValidationError as exc:
                raise exc.prefixed("weights") from None
        else:
            raise RiskoptTypeError(f"weights must be None, a mapping (risk, time, energy) or "
                                   f"an Objective, got {type(weights).__name__}")
        if per is not None:
            obj = Objective(obj.risk, obj.time, obj.energy, Per.coerce(per, "per"))
        return obj

    # -- specs and bounds ----------------------------------------------------------------
    def _spec(self, kind: ModelKind, N: int, per: str, T_est: float, *, steps: int | None = None,
              subsamples: int | None = None) -> _Spec:
        veh = self.vehicle
        h_est = max(T_est, 1e-3) / N
        if steps is None:
            if kind is ModelKind.QUADROTOR:
                steps = self.rk4_steps or 2
            else:
                steps = self.rk4_steps or 1
        if subsamples is None:
            if self.subsamples is not None:
                subsamples = self.subsamples
            elif math.isfinite(self.r_min) and (self._circles or self._polygons):
                subsamples = int(np.clip(math.ceil(self.options.samples_per_size * veh.max_speed
                                                     * h_est / self.r_min),
                                           1, self.options.max_subsamples))
            else:
                subsamples = 1
        extras = zones3d.planner_extras(self, N, h_est) if self._3d else None
        return _Spec(kind.value, veh, int(N), int(steps), int(subsamples), self._circles,
                     self._polygons, self._terrain, per,
                     bool(self.start_velocity is not None), extras)

    def _classed(self, spec: _Spec, traj: Any) -> _Spec:
        """``spec`` with the hard-zone modes of ``traj``'s class (:func:`classes.modes`)."""
        if spec.extras is None or not len(self.problem.zones.hard_ids):
            return spec
        return replace(spec, extras=zones3d.with_modes(spec.extras,
                                                       classes.modes(traj, self.problem)))

    def _reuse(self, spec: _Spec) -> _Spec:
        """An already built spec that differs from ``spec`` only by at least as many risk
        sub-samples (and RK4 steps), so that a warm start never rebuilds needlessly."""
        rest = (options_key(self.solver_options), self.options, self.transcription)
        built = [key[0] for key in self._cache if key[1:] == rest]
        if spec in built:
            return spec
        fits = [c for c in built
                if replace(c, subsamples=spec.subsamples, steps=spec.steps) == spec
                and c.subsamples >= spec.subsamples and c.steps >= spec.steps]
        best = min(fits, key=lambda c: (c.subsamples, c.steps), default=None)
        return spec if best is None else best

    def _nlp(self, spec: _Spec, stats: dict) -> MultipleShooting:
        nlp = _get_nlp(spec, self.solver_options, self._cache, self.options, self.transcription)
        if getattr(nlp, "_fresh", False):
            stats["build_time"] += nlp.build_time
            nlp._fresh = False  # type: ignore[attr-defined]
        return nlp

    def _params(self, w: Objective, budget: bool, j_ref: float, kappa: float,
                reg: float = 0.0) -> np.ndarray:
        p = np.zeros(_NP)
        p[_P_WR] = 0.0 if budget else w.risk
        p[_P_WT] = w.time
        p[_P_WE] = w.energy
        p[_P_JS] = 1.0 / max(j_ref, 1e-9)
        p[_P_KAPPA] = kappa
        p[_P_REG] = reg
        p[_P_EPSV] = self.options.speed_epsilon
        p[_P_YAW] = self.options.yaw_regularization
        return p

    # -- evaluation -----------------------------------------------------------------------
    def _objective(self, w: Objective, budget: bool, risk: float, T: float, E: float) -> float:
        return (0.0 if budget else w.risk * risk) + w.time * T + w.energy * E

    def _trajectory(self, spec: _Spec, wv: np.ndarray) -> Trajectory:
        return densify(_traj_from(spec, wv), *limits.box(self.problem, self.altitude_band))

    def _bc(self, model: Model, **kw: Any):
        return limits.boundary_conditions(self, model, **kw)


    def _evaluate(self, traj: Any, w: Objective, budget: bool) -> tuple[float, float, float, float]:
        risk = self._risk(traj, w.per.value)
        T = traj.duration
        E = float(traj.energy())
        return risk, T, E, self._objective(w, budget, risk, T, E)

    def _risk(self, traj: Any, per: str) -> float:
        """The exact risk of a trajectory (soft zones only when zones are 3-D, timed or
        hard: :func:`risk3d.exact_risk`)."""
        if not len(self.problem.zones):
            return 0.0
        if self._3d:
            return risk3d.exact_risk(traj, self.problem.zones, per)
        return float(traj.exposure(self.problem.zones, "profile", per).total)

    def _verify(self, traj: Trajectory) -> FeasibilityReport:
        # the continuous curve against the hard zones: the shared exact check (dynamics.hardzones)
        hard = self.problem.zones if self.problem.zones.any_hard else None
        return verify(traj, terrain=self.problem.terrain, altitude=self.altitude_band,
                      reset=traj.model.kind is ModelKind.QUADROTOR, rtol=1e-9, atol=1e-9,
                      zones=hard, margin=self.options.hard_margin / 2)

    # -- solving -----------------------------------------------------------------------------
    def solve(self, weights: Any = None, *, per: Any = None, warm_start: Any = None,
              risk_budget: float | None = None, seeds: Any = "auto",
              executor: Any = None, progress: Any = None) -> PlanResult:
        """Solve the NLP for some weights (or a risk budget), cold (multi-start) or warm.

        Parameters
        ----------
        weights : mapping, Objective or None
            ``{"risk": ..., "time": ..., "energy": ...}`` overriding the problem's objective
            (missing keys keep the problem's values), or an :class:`~riskopt.problem.Objective`.
        per : {"distance", "time"}, optional, keyword-only
            Risk per distance or per time (default: the weights', else the problem's).
        warm_start : PlanResult or Trajectory, optional, keyword-only
            Start from this solution instead of the seeds (a single solve at the final
            smoothing, primal-dual warm start when it came from this planner).  The result is
            never worse than the warm start itself under the new weights.
        risk_budget : float, optional, keyword-only
            Epsilon-constraint solve: minimise ``w_time T + w_energy E`` subject to smoothed
            risk ``<= risk_budget`` (the risk weight is ignored).  ``budget_met`` says whether
            the exact risk meets it.
        seeds : "auto", a seed name, or a sequence, keyword-only
            Seed names from :data:`SEED_NAMES`, Paths / polylines (smoothed here) or
            Trajectories; ignored with ``warm_start``.
        executor : concurrent.futures.Executor, optional, keyword-only
            Solve the distinct seeds in parallel (each worker builds its own NLPs once).
        progress : callable ``(done, total) -> None``, optional, keyword-only
            Called as the multi-start's solves finish (exploration of each distinct seed,
            then the final polish of each kept one; ``total`` grows once the kept ones are
            known); a warm solve reports ``(1, 1)`` at its end.

        Returns
        -------
        PlanResult

        Raises
        ------
        RiskoptTypeError
            ``progress`` or ``warm_start`` of the wrong type (before any solve).

        Examples
        --------
        >>> from riskopt.problem import Problem
        >>> p = Problem("hop", [], start=[0, 0], goal=[10, 0], altitude=5)
        >>> planner = Planner(p, model="point-mass", nodes=10)
        >>> fast = planner.solve(weights={"time": 1.0, "energy": 0.0})
        >>> frugal = planner.solve(weights={"time": 1.0, "energy": 0.01}, warm_start=fast)
        >>> bool(frugal.energy <= fast.energy + 1e-6), bool(frugal.time >= fast.time - 1e-6)
        (True, True)
        """
        t_start = _time.perf_counter()
        if progress is None:
            tick = _no_progress
        elif callable(progress):
            tick = progress
        else:
            raise RiskoptTypeError(f"progress must be a callable (done, total) -> None, or None; "
                                   f"got {progress!r} ({type(progress).__name__})")
        w = self._weights(weights, per)
        budget = None if risk_budget is None else nonnegative(risk_budget, "risk_budget")
        is_budget = budget is not None
        if is_budget and w.time == 0 and w.energy == 0:
            raise ValidationError("weights", "must have a positive time or energy weight with "
                                  "risk_budget (the risk weight is ignored)", w.to_dict())
        stats = {"iterations": 0, "solve_time": 0.0, "build_time": 0.0, "seed_time": 0.0,
                 "solves": 0, "refinements": 0}
        candidates: list[Candidate] = []
        if warm_start is not None:
            attempts, seed_list, complete = multistart.warm(self, warm_start, w, budget, stats,
                                                            candidates)
            tick(1, 1)
        else:
            attempts, seed_list, complete = multistart.cold(self, seeds, w, budget, stats,
                                                            candidates, executor, tick)
        return finish(self, attempts, seed_list, complete, w, budget, stats, candidates, t_start)

    def budget_excess(self, risk: float, budget: float) -> float:
        """How far an exact risk breaks a risk budget beyond the tolerance; 0 when it meets it.

        The one tolerance of every budget decision (``budget_met``, the ranking of budget
        solves, :func:`~riskopt.sweep.sweep` counting a point as meeting a budget): relative
        ``1e-6`` plus ``1e-9 w r²`` of the problem's largest zone (its risk scale).

        Parameters
        ----------
        risk : float
            An exact risk (as in :attr:`PlanResult.risk`).
        budget : float
            The risk budget.

        Returns
        -------
        float
            ``max(0, risk - budget (1 + 1e-6) - 1e-9 w r²)``, in units of risk.

        Examples
        --------
        >>> from riskopt.problem import Problem
        >>> from riskopt.zones import CircleZone
        >>> p = Problem("one", [CircleZone([10, 0.5], 2.0)], start=[0, 0], goal=[20, 0])
        >>> planner = Planner(p, model="point-mass", nodes=10)       # no solve
        >>> planner.budget_excess(1.0, 1.0), planner.budget_excess(1.0 + 1e-7, 1.0)
        (0.0, 0.0)
        >>> round(planner.budget_excess(1.5, 1.0), 6)
        0.499999
        """
        opts = self.options
        return max(0.0, float(risk) - float(budget) * (1 + opts.budget_rtol)
                   - opts.budget_atol * self._wr2)

    def _record(self, stats: dict, raw: _Raw) -> None:
        stats["build_time"] += raw.build_time
        stats["iterations"] += raw.iterations
        stats["solve_time"] += raw.time
        stats["solves"] += 1


def plan(problem: Problem, *, model: Any = "quadrotor", weights: Any = None, per: Any = None,
         nodes: int | None = None, seeds: Any = "auto",
         solver_options: Mapping[str, Any] | None = None, executor: Any = None,
         progress: Any = None, options: PlannerOptions | None = None,
         **planner_kw: Any) -> PlanResult:
    """Plan a trajectory: ``Planner(problem, ...).solve(weights, ...)`` (see :class:`Planner`).

    Parameters
    ----------
    problem : Problem
    model : {"quadrotor", "point-mass"} or Model, keyword-only
    weights : mapping or Objective, optional, keyword-only
        Overrides of the problem's ``risk``, ``time``, ``energy`` weights.
    per : {"distance", "time"}, optional, keyword-only
    nodes : int, optional, keyword-only
    seeds : "auto", a name or a sequence, keyword-only
    solver_options : mapping, optional, keyword-only
    executor : concurrent.futures.Executor, optional, keyword-only
    progress : callable ``(done, total) -> None``, optional, keyword-only
        Progress of the multi-start (see :meth:`Planner.solve`).
    options : PlannerOptions, optional, keyword-only
        The planner's tuning.
    **planner_kw
        Further :class:`Planner` keywords (``max_time``, ``start_velocity``,
        ``altitude_band``, ``clearance``, ...).

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> res = plan(Problem("hop", [], start=[0, 0], goal=[8, 0], altitude=5),
    ...            model="point-mass", nodes=10)
    >>> res.report.ok, res.status.value
    (True, 'optimal')
    """
    return Planner(problem, model=model, nodes=nodes, solver_options=solver_options,
                   options=options, **planner_kw).solve(weights, per=per, seeds=seeds, executor=executor,
                                    progress=progress)
