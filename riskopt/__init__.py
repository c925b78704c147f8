"""riskopt: risk-aware drone trajectory planning through risky zones.

Implements "Risky Zone Avoidance Strategies for Drones" (Barbeau, Garcia-Alfaro, Kranakis,
IEEE CCECE 2021) exactly, and the risk / time / energy trade-off the paper leaves open.

``import riskopt`` is light: CasADi, cvxpy, OSQP and matplotlib load only when a feature that
needs them is used.
"""

from __future__ import annotations

import logging as _logging

__version__ = "0.1.0"

from .errors import (
    ExportError,
    GeometryError,
    InfeasibleProblemError,
    MetricError,
    MissingDependencyError,
    ProblemFileError,
    RiskoptError,
    RiskoptTypeError,
    UnknownNameError,
    ValidationError,
)
from .exports import ExportFormat, ExportReport, export
from .exposure import (
    ExposureReport,
    Metric,
    Per,
    chord_length,
    linear_integral,
    path_exposure,
    quadratic_integral,
    segment_area,
)
from .geometry import Arc, Path, Rectangle, Straight
from .plan import Planner, PlanResult, PlanStatus, plan
from .planners import (
    CurvilinearResult,
    CurvilinearStatus,
    RectilinearResult,
    RectilinearStatus,
    best_crossing,
    best_offset,
    best_ray,
    bug_path,
    safest_path,
    safest_tradeoff,
)
from .problem import FreeSide, Objective, Origin, Problem, load_problem
from .sweep import ParetoFront, sweep
from .trajectory import (
    FeasibilityReport,
    Interpolation,
    Trajectory,
    Violation,
    simulate,
    verify,
)
from .trajopt import (
    Battery,
    FlatState,
    PointMass,
    Quadrotor,
    Vehicle,
    flat_state,
    flat_trajectory,
    make_model,
    preset_names,
    vehicle,
)
from .trajopt.smoothing import PiecewisePolynomial, SmoothResult, SmoothStatus, smooth
from .zones import CircleZone, PolygonZone, Profile, ZoneSet

_logging.getLogger(__name__).addHandler(_logging.NullHandler())

#: submodules reachable as attributes (``riskopt.plot.plot_pareto(...)``), imported on first use
#: so that ``import riskopt`` stays light (matplotlib, Dask and the study load only when used).
#: ``riskopt.plan`` and ``riskopt.sweep`` are the functions of those names, not the modules.
_LAZY_SUBMODULES = frozenset({
    "cli", "commands", "demo", "errors", "exports", "exposure", "geo", "geometry", "planners",
    "plot", "problem", "scenarios", "strategies", "study", "trajectory", "trajopt", "zones",
})


def __getattr__(name: str):
    if name in _LAZY_SUBMODULES:
        import importlib

        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | _LAZY_SUBMODULES)

__all__ = [
    "__version__",
    # errors
    "RiskoptError", "ValidationError", "RiskoptTypeError", "UnknownNameError", "GeometryError",
    "MetricError", "ProblemFileError", "InfeasibleProblemError", "MissingDependencyError",
    "ExportError",
    # geometry and zones
    "Straight", "Arc", "Path", "Rectangle", "CircleZone", "PolygonZone", "Profile", "ZoneSet",
    # exposure
    "Metric", "Per", "ExposureReport", "segment_area", "linear_integral", "chord_length",
    "quadratic_integral", "path_exposure",
    # problems
    "Problem", "FreeSide", "Objective", "Origin", "load_problem",
    # planners
    "best_offset", "best_crossing", "best_ray", "RectilinearResult", "RectilinearStatus",
    "bug_path", "safest_path", "safest_tradeoff", "CurvilinearResult", "CurvilinearStatus",
    # vehicles, models, trajectories
    "Vehicle", "vehicle", "preset_names", "Quadrotor", "PointMass", "make_model", "Battery",
    "FlatState", "flat_state", "flat_trajectory", "Trajectory", "Interpolation", "verify",
    "simulate", "FeasibilityReport", "Violation",
    # the NLP and sweeps
    "plan", "Planner", "PlanResult", "PlanStatus", "sweep", "ParetoFront",
    # smoothing
    "smooth", "SmoothResult", "SmoothStatus", "PiecewisePolynomial",
    # exports
    "export", "ExportFormat", "ExportReport",
]
