"""The one status vocabulary every result of riskopt speaks.

Each planner keeps its own status Enum (:class:`~riskopt.PlanStatus`,
:class:`~riskopt.SmoothStatus`, :class:`~riskopt.CurvilinearStatus`,
:class:`~riskopt.RectilinearStatus`), with its own members, but all of them derive from
:class:`Status`, so callers ask the same three questions of any of them instead of comparing
strings:

- ``status.has_solution``: the result carries a path or trajectory that can be used (it may still
  be worse than optimal, or miss a budget);
- ``status.is_optimal``: the planner proved (or, for a local solver, converged to) an optimum of
  the problem it solved;
- ``status.name``: the one-word name, the same as the string the member compares equal to
  (``"optimal"``, ``"locally-optimal"``, ``"fallback"``); the Python identifier of the member is
  ``status._name_``.

Field names mean one thing each across the results:

- ``risk``: the integral along the returned path or trajectory of each zone's *own* risk profile
  (``PlanResult.risk``, ``StrategyResult.risk``, front points, ``CurvilinearResult.risk``);
- ``exposure``: the value of a *named* metric (``segment``, ``linear``, ``chord``, ...) that
  the result says it used (``RectilinearResult.exposure`` with its ``metric``,
  ``ExposureReport.total``); ``CurvilinearResult.exposure`` is its ``risk`` (metric
  ``profile``), kept under its old name.

Examples
--------
>>> from riskopt.results import Status
>>> class Toy(Status):
...     OPTIMAL = "optimal"
...     FAILED = "failed"
>>> Toy.OPTIMAL.name, Toy.OPTIMAL.is_optimal, Toy.FAILED.has_solution
('optimal', True, False)
>>> Toy.coerce("Optimal") is Toy.OPTIMAL and Toy.OPTIMAL == "optimal"
True
>>> status_name("locally-optimal"), status_name(None)
('locally-optimal', '')
"""

from __future__ import annotations

from typing import Any

from ._validation import Choice

__all__ = ["Status", "status_name", "OPTIMAL_NAMES", "NO_SOLUTION_NAMES"]

#: status names that mean "an optimum of the problem solved" (proven, or a local solver's
#: converged point; a zero-risk path is optimal in the risk it was asked to minimise)
OPTIMAL_NAMES = frozenset({"optimal", "locally-optimal", "zero-risk"})

#: status names whose result carries nothing usable
NO_SOLUTION_NAMES = frozenset({"failed", "infeasible"})


class Status(Choice):
    """Base of every result status: a :class:`~riskopt._validation.Choice` (members compare
    equal to their names and :meth:`coerce` accepts them) with the shared questions.

    Subclasses declare members only; they may override :attr:`has_solution` or
    :attr:`is_optimal` where their vocabulary needs it.
    """

    @property
    def name(self) -> str:  # type: ignore[override]
        """The one-word name (``"optimal"``), the member's value."""
        return self.value

    @property
    def has_solution(self) -> bool:
        """True when the result carries a usable path or trajectory."""
        return self.value not in NO_SOLUTION_NAMES

    @property
    def is_optimal(self) -> bool:
        """True for an optimum (proven, or a local solver's converged point)."""
        return self.value in OPTIMAL_NAMES

    @property
    def is_fallback(self) -> bool:
        """True when the answer is a warm start or seed returned because the solver failed."""
        return self.value == "fallback"


def status_name(status: Any) -> str:
    """The one-word name of a status, a result (its ``.status``), a plain string, or ``''``.

    Parameters
    ----------
    status : Status, str, result with a ``status`` attribute, or None

    Returns
    -------
    str
    """
    st = getattr(status, "status", status)
    if st is None:
        return ""
    return str(getattr(st, "value", st))
