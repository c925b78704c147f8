"""Writers (and readers) for the files users fly with: CSV, JSON, QGroundControl ``.plan``,
MAVLink ``QGC WPL 110``, GeoJSON, Crazyflie polynomial trajectories, PX4 setpoints and MAVLink
fence files.

:func:`export` takes a :class:`~riskopt.dynamics.Trajectory`, a :class:`~riskopt.geometry.Path`
(or a piece or an (n, 2|3) polyline), or any result object with a ``trajectory`` or ``path``
attribute (plans, smoothing, planners), and hands it to the :class:`Writer` of the format.

* Geometric formats (``csv``, ``json``, ``plan``, ``wpl``, ``geojson``) accept paths and
  trajectories.  Time-based formats (``crazyflie``, ``px4``; :attr:`Writer.needs_trajectory`)
  need a trajectory: smooth a path first (:func:`riskopt.smooth`), since a path with corners
  has no kinematically consistent time law.
* Flyable formats (``plan``, ``wpl``, ``crazyflie``, ``px4``; :attr:`Writer.flyable`) are
  what an autopilot flies: a point-mass trajectory (``model="pointmass"``) is written to them
  only when lifted to the quadrotor by differential flatness (``lift=True``,
  :func:`~riskopt.io.lift.lift_to_quadrotor`) and the lift passes the quadrotor
  :func:`~riskopt.dynamics.verify`; otherwise :class:`~riskopt.errors.ExportError` says which
  of the two is missing.  Quadrotor trajectories and paths are written as they are.
* Geographic formats (``plan``, ``wpl``, ``geojson``; :attr:`Writer.geographic`) need an
  ``origin`` (lat, lon, alt of the local frame's origin), given directly or by the problem;
  positions are converted exactly (:mod:`riskopt.geo`).
* Every file is written atomically (a temporary file, then a rename): a failure leaves no
  partial file and an existing file untouched.

Frames: riskopt's local frame is East-North-Up (``x`` east, ``y`` north, ``z`` altitude above
the origin).  PX4 setpoints are written in NED (``x`` north, ``y`` east, ``z`` down).

One module per format: :mod:`~riskopt.io.csv_json`, :mod:`~riskopt.io.qgc` (``.plan``),
:mod:`~riskopt.io.wpl`, :mod:`~riskopt.io.geojson`, :mod:`~riskopt.io.crazyflie`,
:mod:`~riskopt.io.px4`, :mod:`~riskopt.io.mavfence` (MAVLink fence files; the fence itself,
hard zones as exclusions and the terrain as inclusion, is :mod:`~riskopt.io.fence`, also the
``.plan``'s geoFence); what they share is in ``_common``, the registry in ``_registry``.

Adding a format
---------------
A format is one module: a :class:`Writer` subclass (its ``name``, ``suffixes``, whether it
``needs_trajectory`` or is ``geographic``, and ``write(obj, request)`` returning the file's
text as :class:`Written`) and a :func:`register_writer` call at the bottom.  :func:`export`,
its suffix lookup and ``riskopt solve --export`` (its ``--help`` lists :func:`formats`) take it
from the registry.  A built-in format's module is imported below; a user's own module
registers its writer when it is imported.

>>> import tempfile, pathlib
>>> from riskopt.geometry import Straight
>>> class LengthWriter(Writer):      # a toy format: the route's length, in metres
...     name = "length"
...     suffixes = (".len.txt",)
...     def write(self, obj, request):
...         return Written(f"{obj.length:g} m", items=1)
>>> _ = register_writer(LengthWriter())
>>> "length" in formats()
True
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> rep = export(Straight([0, 0], [3, 4]), d / "route.len.txt")
>>> rep.format, rep.items, rep.path.read_text()
('length', 1, '5 m')
>>> unregister_writer("length").name, "length" in formats()
('length', False)
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import Any

from .._io import atomic_write
from .._validation import positive
from ..dynamics import ModelKind, Trajectory, verify
from ..errors import ExportError, RiskoptError, ValidationError
from ..problem import Origin
from ..zones import as_zoneset

# isort: off
# the built-in formats: importing a module registers its writer, in the order of formats()
from . import csv_json  # noqa: F401
from . import qgc  # noqa: F401
from . import wpl  # noqa: F401
from . import geojson  # noqa: F401
from . import crazyflie  # noqa: F401
from . import px4  # noqa: F401
from . import mavfence  # noqa: F401
# isort: on
from ._common import (
    _as_path,
    _cumulative_risk,
    _hard_zone_guard,
    _origin,
    _risk_units,
    _unwrap,
    _yaw_of,
)
from ._registry import (
    ExportFormat,
    ExportReport,
    ExportRequest,
    Writer,
    Written,
    formats,
    register_writer,
    report_format,
    unregister_writer,
    writer,
    writer_for_file,
    writers,
)
from .crazyflie import CRAZYFLIE_MAX_PIECES, _eval_pieces, read_crazyflie
from .csv_json import read_csv, read_json
from .lift import lift_to_quadrotor
from .px4 import read_px4
from .qgc import read_plan
from .wpl import read_wpl

__all__ = ["export", "ExportFormat", "ExportReport", "ExportRequest", "Writer", "Written",
           "register_writer", "unregister_writer", "writers", "formats", "writer",
           "writer_for_file", "read_csv", "read_json", "read_plan", "read_wpl",
           "read_crazyflie", "read_px4", "CRAZYFLIE_MAX_PIECES", "lift_to_quadrotor"]

#: private helpers that ``riskopt.exports`` (this package, under its old name) offered
_LEGACY = (_cumulative_risk, _risk_units, _yaw_of, _eval_pieces)


def export(trajectory_or_path: Any, file: str | FsPath, *, format: ExportFormat | str | None = None,
           origin: Any = None, problem: Any = None, zones: Any = None, altitude: float | None = None,
           per: str = "distance", overwrite: bool = False, max_deviation: float = 1.0,
           dt: float | None = None, takeoff: bool = True, land: bool = True,
           speed_tolerance: float = 0.5, cruise_speed: float | None = None,
           max_pieces: int = CRAZYFLIE_MAX_PIECES, tolerance: float = 0.05,
           lift: bool = False, allow_hard_zones: bool = False,
           hard_margin: float | None = None) -> ExportReport:
    """Write a trajectory or a path to a file that users fly with.

    Parameters
    ----------
    trajectory_or_path : Trajectory, Path, Straight, Arc, ndarray (n, 2|3), or a result object
        Results with a ``trajectory`` (plans, smoothing) or ``path`` (planners) attribute are
        unwrapped; a smoothing result's polynomial pieces are written as they are to Crazyflie.
    file : path-like
    format : ExportFormat or str, keyword-only, optional
        Any registered format (:func:`formats`).  Default from the file name's suffix
        (:func:`writer_for_file`): ``.csv``, ``.json``, ``.plan``, ``.waypoints``/``.wpl``,
        ``.geojson``, ``.crazyflie.csv`` and ``.px4.csv``.
    origin : Origin, (lat, lon, alt) or mapping, optional
        Geo-reference of the local frame (required by plan, wpl, geojson unless ``problem`` has
        one).  ``alt`` is the home altitude (AMSL); waypoint altitudes are relative to it.
    problem : Problem, optional
        Supplies the name, zones, altitude and origin.
    zones : ZoneSet, optional
        Adds risk rate and cumulative risk columns (CSV/JSON), keeps waypoints as safe as the
        input (plan/wpl), and writes the zones (GeoJSON).
    altitude : float, m, optional
        Altitude of a 2-D path (default: the problem's, else 30 m).
    per : {"distance", "time"}
        How the risk columns integrate.
    overwrite : bool
        Replace an existing file.  Default ``False``, as the command line (without
        ``--force``): an existing file raises :class:`~riskopt.errors.ValidationError`.
    max_deviation : float, m
        Plan/WPL: the polyline through the waypoints stays within this distance of the input.
    dt : float, s, optional
        CSV/JSON of a trajectory: sample every ``dt`` (default: the node times); PX4: setpoint
        period (default 0.02 s).
    takeoff, land : bool
        Plan/WPL: start with a takeoff item at the first point, end with a land item.
    speed_tolerance : float, m/s
        Plan/WPL: a DO_CHANGE_SPEED item is written where the speed changes by more than this.
    cruise_speed : float, m/s, optional
        Plan: the mission's cruise speed (default: the trajectory's median speed, else 5).
    max_pieces : int
        Crazyflie: most polynomial pieces (the firmware holds 31).
    tolerance : float, m
        Crazyflie: largest allowed fit error.
    lift : bool
        A point-mass trajectory to a flyable format (plan, wpl, crazyflie, px4): lift it to
        the quadrotor (:func:`~riskopt.io.lift.lift_to_quadrotor`: quintic flat output through
        its nodes, constant yaw 0) and write the lift if it passes
        :func:`~riskopt.dynamics.verify`.  Without it such an export is refused.  Ignored for
        quadrotor trajectories, paths and the csv, json and geojson formats.
    allow_hard_zones : bool
        Every format is checked before it is written: the whole continuous trajectory (or the
        path, at ``altitude``) against every hard zone of ``zones`` plus ``hard_margin``
        (:mod:`riskopt.dynamics.hardzones`: legs, not only waypoints; bands and windows
        honoured).  A flight that touches one is refused (:class:`ExportError` naming the
        zone and the time) unless this is True (then a note says so).
    hard_margin : float, m, optional
        Default: the problem's :func:`~riskopt.planners.hard.hard_margin` (the vehicle's half
        span), else 0.

    Returns
    -------
    ExportReport

    Raises
    ------
    ExportError
        A path given to a time-based format (crazyflie, px4), a fit beyond its tolerance, a
        point-mass trajectory given to a flyable format without ``lift=True`` or whose lift
        fails the quadrotor ``verify``, or a flight that touches a hard zone (without
        ``allow_hard_zones=True``).
    ValidationError, UnknownNameError
        A bad option (an origin that is not ``(lat, lon[, alt])`` or a mapping of them), an
        unknown format, a missing origin for a geographic format, ``file`` a folder, or an
        existing ``file`` without ``overwrite=True``.

    Notes
    -----
    CSV/JSON columns of a trajectory: ``t``; ``x, y, z`` (m); ``vx, vy, vz`` (m/s);
    ``ax, ay, az`` (m/s², from the dynamics); ``qw, qx, qy, qz`` (attitude; for the point mass,
    the thrust direction with zero yaw); ``wx, wy, wz`` (body rates, rad/s; NaN for the point
    mass); the inputs (``T0..T3`` in N, or ``fx, fy, fz`` in m/s²); with zones ``risk_rate``
    (dR/dt: the zones' density times the ground speed per distance, the density per time) and
    ``cumulative_risk`` (exact exposure of the dense ground track up to t, each zone's own
    profile); ``power`` (W) and ``cumulative_energy`` (J).  A path gives ``s, x, y, z``.

    The density is ``weight x metres`` inside linear and quadratic circle zones and the bare
    weight inside uniform circles and polygons, so with linear zones ``risk_rate`` is in m²/s
    and ``cumulative_risk`` in m² per distance (m and m·s per time); the JSON ``units`` state
    them (``density*m`` and the like when the profiles are mixed).

    Crazyflie: a smoothing result's pieces (``x, y, z, yaw``) are copied as they are; otherwise
    degree-7 pieces are fitted to the trajectory.  The yaw written is the heading the
    Crazyflie's controller takes (Mellinger's: ``x_c = (cos yaw, sin yaw, 0)``, body ``y``
    perpendicular to it), PX4's yaw is the Z-Y-X Euler yaw its setpoints take; the two differ
    while the vehicle is tilted.  ``max_deviation`` of the report is the fit's position error.

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> from riskopt.geometry import Path, Straight
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> rep = export(Path([Straight([0, 0], [100, 0])]), d / "line.plan",
    ...              origin=(45.0, -75.0, 70.0))
    >>> plan = json.loads((d / "line.plan").read_text())
    >>> plan["fileType"], [it["command"] for it in plan["mission"]["items"]]
    ('Plan', [22, 16, 21])
    """
    target = FsPath(file)
    if target.is_dir():
        raise ValidationError("file", "is a folder: give the name of the file to write, e.g. "
                              f"{target / ('flight' + (writer(format).suffix if format else '.csv'))}",
                              str(target))
    if not overwrite and target.exists():
        raise ValidationError("file", "already exists (pass overwrite=True to replace it)",
                              str(target))
    origin = _as_origin(origin)
    inner, original = _unwrap(trajectory_or_path)
    obj = inner if isinstance(inner, Trajectory) else _as_path(inner)
    w = writer_for_file(target) if format is None else writer(format)
    if zones is None and problem is not None:
        zones = problem.zones
    if zones is not None:
        zones = as_zoneset(zones)
    alt = float(altitude) if altitude is not None else float(getattr(problem, "altitude", 30.0))
    max_dev = positive(max_deviation, "max_deviation")
    org = _origin(origin, problem, w.geographic, w.name)
    if w.needs_trajectory and not isinstance(obj, Trajectory):
        raise ExportError(f"the '{w.name}' format needs a time-parameterised trajectory, got "
                          "a path; smooth it first: riskopt.smooth(path, vehicle)")
    notes: tuple[str, ...] = ()
    if w.flyable and isinstance(obj, Trajectory) and obj.model.kind is not ModelKind.QUADROTOR:
        notes = (f"{obj.model.kind.value} trajectory lifted to the quadrotor (flatness, yaw 0)"
                 " and verified",)
        obj = original = _lifted(obj, w.name, lift)
    notes += _hard_zone_guard(obj, zones, problem, alt, hard_margin, allow_hard_zones, target)
    request = ExportRequest(original=original, problem=problem, zones=zones, altitude=alt,
                            per=per, origin=org, max_deviation=max_dev, dt=dt, takeoff=takeoff,
                            land=land, speed_tolerance=speed_tolerance,
                            cruise_speed=cruise_speed, max_pieces=max_pieces,
                            tolerance=tolerance)
    out = w.write(obj, request)
    path = atomic_write(target, out.text, overwrite=overwrite)
    return ExportReport(path, report_format(w), int(out.items), out.max_deviation,
                        notes + tuple(out.notes))


def _as_origin(origin: Any) -> Any:
    """``origin`` as an :class:`~riskopt.problem.Origin` (or None): a
    :class:`~riskopt.errors.ValidationError` naming ``origin`` for anything else."""
    if origin is None or isinstance(origin, Origin):
        return origin
    try:
        if isinstance(origin, Mapping):
            return Origin(**origin)
        if isinstance(origin, (str, bytes)):
            raise TypeError
        return Origin(*[float(v) for v in origin])
    except RiskoptError:
        raise
    except (TypeError, ValueError):
        raise ValidationError("origin", "must be an Origin, (lat, lon[, alt]) in degrees and "
                              "metres, or a mapping with lat, lon[, alt]",
                              origin) from None


def _lifted(traj: Trajectory, fmt: str, lift: bool) -> Trajectory:
    """The quadrotor lift of a point-mass trajectory for the flyable format ``fmt``, verified;
    an :class:`ExportError` naming what is missing (the lift, or a lift that verifies)."""
    kind = traj.model.kind.value
    if not lift:
        raise ExportError(f"the '{fmt}' format is flown by an autopilot and this is a {kind} "
                          "trajectory (no attitude: a quadrotor may not follow it); pass "
                          "lift=True to lift it to the quadrotor by differential flatness "
                          "and write it if it passes verify, or plan with model='quadrotor'")
    quad = lift_to_quadrotor(traj)
    check = verify(quad)
    if not check.ok:
        broken = ", ".join(dict.fromkeys(v.limit for v in check.violations)) or "not feasible"
        first = f"; {check.violations[0]}" if check.violations else ""
        raise ExportError(f"the '{fmt}' format is flown by an autopilot: this {kind} "
                          "trajectory was lifted to the quadrotor (lift=True) but the lift "
                          f"fails verify ({broken}{first}); plan with model='quadrotor' "
                          "(riskopt.plan(problem, model='quadrotor'))")
    return quad
