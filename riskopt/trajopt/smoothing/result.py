"""What :func:`~riskopt.trajopt.smoothing.smooth` returns: its result, status and objective."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..._validation import Choice
from ...dynamics.trajectory import Trajectory
from ...results import Status
from ..bezier import PiecewisePolynomial
from .corridor import Corridor

__all__ = ["SmoothResult", "SmoothStatus", "SmoothObjective"]


class SmoothStatus(Status):
    """Outcome of :func:`~riskopt.trajopt.smoothing.smooth` (see :mod:`riskopt.trajopt.smoothing`,
    *Statuses*).

    A :class:`~riskopt.results.Status`: ``has_solution`` is False only for ``infeasible``
    (whose curve is the relaxed QP's, outside the corridor or the bounds), ``is_optimal``
    only for ``optimal``.

    Examples
    --------
    >>> SmoothStatus.LIMITS_VIOLATED.name, SmoothStatus.LIMITS_VIOLATED.has_solution
    ('limits-violated', True)
    >>> SmoothStatus.OPTIMAL.is_optimal, SmoothStatus.INFEASIBLE.has_solution
    (True, False)
    """

    OPTIMAL = "optimal"
    LIMITS_VIOLATED = "limits-violated"
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"


# how good a result of each status is, when :func:`smooth` picks among its rounds: the QP
# guarantees hold for ``limits-violated`` (the vehicle limits do not), an ``inaccurate`` curve
# misses its constraints, an ``infeasible`` one is relaxed
_STATUS_RANK = {SmoothStatus.OPTIMAL: 3, SmoothStatus.LIMITS_VIOLATED: 2,
                SmoothStatus.INACCURATE: 1, SmoothStatus.INFEASIBLE: 0}


class SmoothObjective(Choice):
    """The derivative whose squared integral is minimised."""

    JERK = "jerk"
    SNAP = "snap"

    @property
    def order(self) -> int:
        """3 for jerk, 4 for snap."""
        return 3 if self is SmoothObjective.JERK else 4


@dataclass(frozen=True, eq=False)
class SmoothResult:
    """Result of :func:`smooth`.

    Attributes
    ----------
    trajectory : Trajectory
        Full states and inputs of the model from differential flatness at the nodes
        (``"cubic"`` input interpolation), ``z = altitude``, constant yaw.
    status : SmoothStatus
    max_deviation : float
        Largest distance from the smoothed curve to the input path, m (exact distances at 32
        samples per piece; the corridor bounds it for the continuous curve when the status is
        ``optimal`` or ``limits-violated``).
    iterations : int
        QP solves used, all of them (the budget ``max_iterations``): one per allocation tried
        and one per certifying re-solve (module docstring, *Budget*).
    solve_time : float
        Wall time of the whole call, s.
    polynomial : PiecewisePolynomial
        The pieces: ``durations (m,)``, ``coefficients (m, 8, 4)`` in ascending powers of local
        time for ``x, y, z, yaw``.
    control_points : ndarray, shape (m, 8, 2)
        Bézier control points of ``x, y`` per piece, m.
    corridor : Corridor
        The polygons the control points were constrained to.
    objective : float
        ``∫ |p⁽ᵏ⁾|² dt`` of the result (m²/s⁷ for snap, m²/s⁵ for jerk).
    qp_iterations : int
        Total OSQP iterations.
    limit_ratio : float
        Worst sampled value/limit over the vehicle limits (<= 1 when met; the limits carry a
        3 % margin, so 1 is 97 % of the vehicle's limit).
    limit_ratios : dict
        The same per limit (``speed``, ``thrust_max``, ``thrust_min``, ``tilt``,
        ``body_rate_xy``, ``body_rate_z``).
    message : str
        What happened, in words.
    report : FeasibilityReport or None
        With ``verify=True``, the :func:`~riskopt.trajectory.verify` report.
    certified : bool
        The final QP's optimum was certified: the active-set finisher's exact solution is
        feasible to 1e-9 and its duality-gap bound is within 1e-4 of the objective's scale
        (otherwise the message says what was returned: the exact active-set solution with its
        gap bound, or OSQP's solution to its tolerance).
    v_max, a_max : float or None
        The speed and acceleration bounds the QP imposed (m/s, m/s²), None for none.
    regularization : float
        Weight ``eps`` (s^-2k) of the tie-breaker: the QP minimises ``objective + eps ∫|p -
        r|² dt``, ``r`` the Bézier curve of ``corridor.reference``.  It is tiny (``1e-9`` of the
        largest snap-Hessian entry in normalised time) and makes the minimiser unique to
        working precision: without it the long-wavelength directions are flat to 1e-13.
    objective_kind : SmoothObjective
    budget_exhausted : bool
        The budget of QP solves stopped the loop before it was done: the limits were not met
        (``limits-violated``), or the compression or descent was cut short, or a certification
        or a retry after a failed verify was skipped (the message says which).

    Examples
    --------
    >>> from riskopt.trajopt.smoothing import smooth
    >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=0.5)
    >>> res.status is SmoothStatus.OPTIMAL, res.iterations >= 1
    (True, True)
    >>> round(res.duration, 3) == round(res.polynomial.duration, 3)
    True
    """

    trajectory: Trajectory
    status: SmoothStatus
    max_deviation: float
    iterations: int
    solve_time: float
    polynomial: PiecewisePolynomial
    control_points: np.ndarray
    corridor: Corridor
    objective: float
    qp_iterations: int
    limit_ratio: float
    limit_ratios: dict = field(default_factory=dict)
    message: str = ""
    report: Any = None
    certified: bool = False
    v_max: float | None = None
    a_max: float | None = None
    regularization: float = 0.0
    objective_kind: SmoothObjective = SmoothObjective.SNAP
    budget_exhausted: bool = False

    @property
    def duration(self) -> float:
        """Flight time, s."""
        return self.polynomial.duration

    @property
    def durations(self) -> np.ndarray:
        """Piece durations (m,), s."""
        return self.polynomial.durations

    @property
    def ok(self) -> bool:
        """``status.is_optimal`` (``status is SmoothStatus.OPTIMAL``)."""
        return self.status.is_optimal
