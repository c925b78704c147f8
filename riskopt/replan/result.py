"""What each replan says about itself: :class:`ReplanStatus` and :class:`ReplanStep`.

Examples
--------
>>> ReplanStatus.BRAKING.has_solution, ReplanStatus.BRAKING.is_fallback
(True, True)
>>> ReplanStatus.coerce("locally-optimal").is_optimal
True
"""

from __future__ import annotations

from dataclasses import dataclass

from ..results import Status

__all__ = ["ReplanStatus", "ReplanStep"]


class ReplanStatus(Status):
    """Status of one :meth:`~riskopt.replan.Replanner.step`.

    =====================  =======================================================================
    ``locally-optimal``    the short-horizon NLP converged (a local optimum)
    ``suboptimal``         it stopped early (time budget or iteration limit) at a point that
                           meets the dynamics and limits (constraint violation <= 1e-5)
    ``fallback``           no usable NLP point: the previous plan, shifted to this time
    ``braking``            no usable NLP point and no previous plan covering the next period
                           (or a safer one): brake to a hover and hold it
    =====================  =======================================================================
    """

    LOCALLY_OPTIMAL = "locally-optimal"
    SUBOPTIMAL = "suboptimal"
    FALLBACK = "fallback"
    BRAKING = "braking"

    @property
    def is_fallback(self) -> bool:
        """True for the shifted previous plan and for braking."""
        return self.value in ("fallback", "braking")


@dataclass(frozen=True)
class ReplanStep:
    """The record of one replan (``Replanner.history``).

    Attributes
    ----------
    time : float
        The replan's (simulated or flight) time, s.
    status : ReplanStatus
    wall_time : float
        Wall time of the whole :meth:`~riskopt.replan.Replanner.step`, s.
    solve_time : float
        Wall time of the NLP solver call, s (0 when it did not run).
    guidance_time : float
        Wall time spent planning the guidance path, s (0 when it was reused).
    iterations : int
        NLP iterations.
    violation : float
        Largest constraint violation of the NLP's point.
    zones_changed : bool
        The zone set differed from the previous step's.
    message : str
        The solver's return status, or why a fallback was used.
    """

    time: float
    status: ReplanStatus
    wall_time: float
    solve_time: float
    guidance_time: float
    iterations: int
    violation: float
    zones_changed: bool
    message: str
