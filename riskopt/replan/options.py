"""The replanner's tuning: :class:`ReplanOptions` (keyword-only, frozen, documented).

Examples
--------
>>> opts = ReplanOptions(horizon=2.5, nodes=10)
>>> opts.horizon, opts.nodes, round(opts.interval, 3)
(2.5, 10, 0.25)
>>> ReplanOptions(nodes=1)
Traceback (most recent call last):
...
riskopt.errors.ValidationError: nodes must be an integer >= 2, got 1
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import Choice, nonnegative, positive
from ..errors import RiskoptTypeError, ValidationError

__all__ = ["ReplanOptions", "ReplanSolver"]


class ReplanSolver(Choice):
    """The NLP solver of each replan (see :mod:`riskopt.replan.horizon`)."""

    SQP = "sqp"
    IPOPT = "ipopt"


def _integer(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValidationError(name, f"must be an integer >= {minimum}", value)
    return int(value)


@dataclass(frozen=True, kw_only=True)
class ReplanOptions:
    """Tuning of :class:`~riskopt.replan.Replanner` (the defaults are the tuned method).

    Attributes
    ----------
    horizon : float
        Length of each replan, s.  Default 3.
    nodes : int
        Intervals of the short-horizon NLP (``interval = horizon / nodes``).  Default 15.
    period : float
        Replanning period of the closed loop (:func:`~riskopt.replan.fly`), s.  Default 0.1
        (10 Hz).
    budget : float
        Wall-time budget of one :meth:`~riskopt.replan.Replanner.step`, s: a step that has
        not converged by ``nlp_share * budget`` after its start stops IPOPT (at the end of that
        iteration) and returns the best feasible trajectory it has (see the statuses).
        Default 0.08.
    nlp_share : float
        Share of ``budget``, counted from the start of the step, by which the NLP must stop
        (the rest is for building the plan and the checks).  Default 0.75.
    solver : ReplanSolver or {"sqp", "ipopt"}
        ``"sqp"`` (CasADi's SQP method, regularised exact Hessian, the ``qrqp`` active-set QP
        solver; primal warm start) or ``"ipopt"`` (interior point, MUMPS; primal-dual warm
        start).  Default ``"sqp"`` (see :mod:`riskopt.replan.horizon`).
    max_iter : int
        Iteration limit of one NLP solve.  Default 60.
    cruise_fraction : float
        Reference speed along the guidance path as a fraction of the vehicle's top speed.
        Default 0.6.
    accel_fraction : float
        Reference acceleration and braking of the speed profile along the guidance path, as a
        fraction of the vehicle's largest horizontal thrust acceleration.  Default 0.25.
    clearance : float
        The NLP's keep-out margin around every zone, m: it must cover the tracking error of
        the flight.  Default 1.
    guidance_margin : float
        The guidance path keeps ``clearance + guidance_margin`` from the zones, so its
        reference runs outside the keep-out margin (the penalty stays inactive and the NLP
        converges in a few iterations), m.  Default 0.5.
    zone_slots : int
        Zones the NLP holds (parameters; the nearest ones to the drone when there are more).
        Default 8.
    position_weight, velocity_weight : float
        Weights of the squared distance to the reference position (1/m²) and velocity
        (s²/m²) at each node.  Defaults 1 and 0.1.
    terminal_weight : float
        Factor on both at the last node (the cost-to-go to the guidance path).  Default 10.
    jerk_weight : float
        Weight of the squared input rate ``|Δf / h|²`` (s⁶/m²), which keeps the commanded
        attitude smooth.  Default 1e-3.
    keepout_weight : float
        Weight of the squared depth inside a zone inflated by ``clearance`` (1/m²), at every
        node and interval midpoint.  Default 1e4.
    backoff : float
        Relative back-off of the speed and thrust limits.  Default 0.02.
    goal_tolerance : float
        Distance to the goal (m) at which the flight counts as arrived (and below which
        ``fly`` stops once the speed is below ``goal_tolerance`` m/s).  Default 0.5.
    """

    horizon: float = 3.0
    nodes: int = 15
    period: float = 0.1
    budget: float = 0.08
    nlp_share: float = 0.75
    solver: ReplanSolver = ReplanSolver.SQP
    max_iter: int = 60
    cruise_fraction: float = 0.6
    accel_fraction: float = 0.25
    clearance: float = 1.0
    guidance_margin: float = 0.5
    zone_slots: int = 8
    position_weight: float = 1.0
    velocity_weight: float = 0.1
    terminal_weight: float = 10.0
    jerk_weight: float = 1e-3
    keepout_weight: float = 1e4
    backoff: float = 0.02
    goal_tolerance: float = 0.5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("horizon", "period", "budget", "nlp_share", "cruise_fraction", "accel_fraction",
                     "goal_tolerance"):
            set_(self, name, positive(getattr(self, name), name))
        for name in ("clearance", "guidance_margin", "position_weight", "velocity_weight", "terminal_weight",
                     "jerk_weight", "keepout_weight", "backoff"):
            set_(self, name, nonnegative(getattr(self, name), name))
        set_(self, "nodes", _integer(self.nodes, "nodes", 2))
        set_(self, "max_iter", _integer(self.max_iter, "max_iter", 1))
        set_(self, "solver", ReplanSolver.coerce(self.solver, "solver"))
        set_(self, "zone_slots", _integer(self.zone_slots, "zone_slots", 1))
        if self.nlp_share > 1:
            raise ValidationError("nlp_share", "must be <= 1 (a share of budget)",
                                  self.nlp_share)
        if self.cruise_fraction > 1:
            raise ValidationError("cruise_fraction", "must be <= 1 (a fraction of the top "
                                  "speed)", self.cruise_fraction)
        if self.backoff >= 0.5:
            raise ValidationError("backoff", "must be < 0.5", self.backoff)
        if self.period > self.horizon:
            raise ValidationError("period", f"must be <= horizon ({self.horizon:g} s)",
                                  self.period)

    @property
    def interval(self) -> float:
        """``horizon / nodes``, s."""
        return self.horizon / self.nodes


def coerce_options(value: Any) -> ReplanOptions:
    """``None`` -> the defaults; a :class:`ReplanOptions` as is; anything else refused."""
    if value is None:
        return ReplanOptions()
    if not isinstance(value, ReplanOptions):
        raise RiskoptTypeError(f"options must be ReplanOptions, got {type(value).__name__}")
    return value
