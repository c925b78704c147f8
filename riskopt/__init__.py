"""riskopt: risk-aware drone trajectory planning through risky zones.

Implements "Risky Zone Avoidance Strategies for Drones" (Barbeau, Garcia-Alfaro, Kranakis,
IEEE CCECE 2021) exactly, and the risk / time / energy trade-off the paper leaves open.
``import riskopt`` is light: CasADi, cvxpy, OSQP and matplotlib load only when used.
The layers and where each concept lives: ``ARCHITECTURE.md``.
"""

from __future__ import annotations

import importlib as _importlib
import logging as _logging

from ._version import __version__
from .errors import (ExportError, GeometryError, InfeasibleProblemError, MetricError,
                     MissingDependencyError, ProblemFileError, RiskoptError, RiskoptTypeError,
                     UnknownNameError, ValidationError)
from .geometry import Arc, Path, Rectangle, Straight
from .zones import CircleZone, PolygonZone, Profile, Restriction, ZoneSet
from .exposure import (ExposureReport, Metric, Per, chord_length, linear_integral, path_exposure,
                       quadratic_integral, segment_area)
from .dynamics import (Battery, FeasibilityReport, FlatState, HardZoneCheck, Interpolation,
                       PointMass, Quadrotor, Trajectory, Vehicle, Violation, flat_state,
                       flat_trajectory, hard_zone_check, make_model, path_hard_zone_check,
                       preset_names, simulate, vehicle, verify)
from .problem import AltitudeBand, FreeSide, Objective, Origin, Problem, load_problem
from .planners import (CurvilinearResult, CurvilinearStatus, RectilinearResult,
                       RectilinearStatus, best_crossing, best_offset, best_ray, bug_path,
                       safest_path, safest_tradeoff)
from .trajopt.smoothing import (PiecewisePolynomial, SmoothOptions, SmoothResult, SmoothStatus,
                                smooth)
from .plan import Planner, PlannerOptions, PlanResult, PlanStatus, plan
from .pareto import ParetoFront
from .sweep import sweep
from .io import ExportFormat, ExportReport, export
from .report import report

_logging.getLogger(__name__).addHandler(_logging.NullHandler())

#: submodules reachable as attributes (``riskopt.plot.plot_pareto``), imported on first use so
#: ``import riskopt`` stays light; ``riskopt.plan`` and ``riskopt.sweep`` are the functions.
_LAZY_SUBMODULES = frozenset({
    "airspace", "cli", "commands", "demo", "dynamics", "errors", "exports", "exposure", "geo", "geometry",
    "io", "pareto", "planners", "plot", "problem", "profiles", "replan", "results", "scenarios",
    "strategies", "study", "trajectory", "trajopt", "zones",
})

#: public names loaded from their subpackage on first use (``riskopt.Replanner``)
_LAZY_NAMES = {"Replanner": "replan", "ReplanOptions": "replan", "ReplanStatus": "replan",
               "ReplanStep": "replan", "load_zones": "airspace", "RestrictionPolicy": "airspace",
               "ImportReport": "airspace"}


def __getattr__(name: str):
    if name in _LAZY_SUBMODULES:
        module = _importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    if name in _LAZY_NAMES:
        value = getattr(_importlib.import_module(f"{__name__}.{_LAZY_NAMES[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | _LAZY_SUBMODULES | set(_LAZY_NAMES))


__all__ = [
    "__version__",
    # errors
    "RiskoptError", "ValidationError", "RiskoptTypeError", "UnknownNameError", "GeometryError",
    "MetricError", "ProblemFileError", "InfeasibleProblemError", "MissingDependencyError",
    "ExportError",
    # geometry, zones, exposure
    "Straight", "Arc", "Path", "Rectangle", "CircleZone", "PolygonZone", "Profile", "Restriction", "ZoneSet",
    "Metric", "Per", "ExposureReport", "segment_area", "linear_integral", "chord_length",
    "quadratic_integral", "path_exposure",
    # vehicles, models, trajectories
    "Vehicle", "vehicle", "preset_names", "Quadrotor", "PointMass", "make_model", "Battery",
    "FlatState", "flat_state", "flat_trajectory", "Trajectory", "Interpolation", "verify",
    "simulate", "FeasibilityReport", "Violation", "hard_zone_check", "path_hard_zone_check",
    "HardZoneCheck",
    # problems and planners
    "Problem", "FreeSide", "Objective", "Origin", "AltitudeBand", "load_problem",
    "best_offset", "best_crossing", "best_ray", "RectilinearResult", "RectilinearStatus",
    "bug_path", "safest_path", "safest_tradeoff", "CurvilinearResult", "CurvilinearStatus",
    # smoothing, the NLP, sweeps
    "smooth", "SmoothOptions", "SmoothResult", "SmoothStatus", "PiecewisePolynomial",
    "plan", "Planner", "PlannerOptions", "PlanResult", "PlanStatus", "sweep", "ParetoFront",
    # replanning in flight (loaded on first use)
    "Replanner", "ReplanOptions", "ReplanStatus", "ReplanStep",
    # published airspace (loaded on first use)
    "load_zones", "RestrictionPolicy", "ImportReport",
    # exports and the flight report
    "export", "ExportFormat", "ExportReport", "report",
]
