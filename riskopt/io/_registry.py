"""The writer registry of :mod:`riskopt.io`: :class:`Writer`, what it is given
(:class:`ExportRequest`) and gives back (:class:`Written`), and the lookups by name and file
suffix that :func:`~riskopt.io.export` and the command line use.

Examples
--------
>>> from riskopt.io import formats, writer, writer_for_file, writers
>>> formats()
('csv', 'json', 'plan', 'wpl', 'geojson', 'crazyflie', 'px4', 'mavlink-fence')
>>> writer("PX4").needs_trajectory, writer_for_file("m.waypoints").name
(True, 'wpl')
>>> [w.name for w in writers() if w.flyable]
['plan', 'wpl', 'crazyflie', 'px4']
>>> writer_for_file("f.crazyflie.csv").suffix
'.crazyflie.csv'
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any, ClassVar

from .._validation import Choice
from ..errors import RiskoptTypeError, UnknownNameError, ValidationError

__all__ = ["ExportFormat", "ExportReport", "ExportRequest", "Written", "Writer",
           "register_writer", "unregister_writer", "writers", "formats", "writer",
           "writer_for_file"]


class ExportFormat(Choice):
    """The built-in file formats of :func:`~riskopt.io.export` (accepts the string names).

    A format registered later (:func:`register_writer`) has no member here: its reports carry
    the writer's name as a plain string, which compares the same way.
    """

    CSV = "csv"
    JSON = "json"
    PLAN = "plan"
    WPL = "wpl"
    GEOJSON = "geojson"
    CRAZYFLIE = "crazyflie"
    PX4 = "px4"
    MAVLINK_FENCE = "mavlink-fence"


@dataclass(frozen=True)
class ExportReport:
    """What :func:`~riskopt.io.export` wrote.

    Attributes
    ----------
    path : pathlib.Path
    format : ExportFormat or str
        The member for a built-in format, else the registered writer's name.
    items : int
        Rows, waypoints, features or polynomial pieces written.
    max_deviation : float or None
        Metres: largest distance between what was written and the input (waypoint polyline
        or polynomial fit); 0 for exact formats, None where not applicable.
    notes : tuple of str
    """

    path: FsPath
    format: ExportFormat | str
    items: int
    max_deviation: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class ExportRequest:
    """Everything :func:`~riskopt.io.export` resolved before it calls a writer.

    Options a format does not use are ignored by its writer; the per-format checks
    (``dt > 0``, ``tolerance > 0``...) are the writer's.

    Attributes
    ----------
    original : object
        What the caller passed (a result object keeps its polynomial pieces, for instance).
    problem : Problem or None
    zones : ZoneSet or None
        The zones (the problem's unless given), as a ZoneSet.
    altitude : float
        Metres: the altitude of a 2-D path.
    per : {"distance", "time"}
    origin : Origin or None
        The geo-reference; never None for a :attr:`Writer.geographic` writer.
    max_deviation : float
        Metres, > 0.
    dt : float or None
    takeoff, land : bool
    speed_tolerance : float
    cruise_speed : float or None
    max_pieces : int
    tolerance : float
    """

    original: Any = None
    problem: Any = None
    zones: Any = None
    altitude: float = 30.0
    per: str = "distance"
    origin: Any = None
    max_deviation: float = 1.0
    dt: float | None = None
    takeoff: bool = True
    land: bool = True
    speed_tolerance: float = 0.5
    cruise_speed: float | None = None
    max_pieces: int = 31
    tolerance: float = 0.05


@dataclass(frozen=True)
class Written:
    """What a writer gives back: the file's text and the report's figures.

    Attributes
    ----------
    text : str
        The whole file; :func:`~riskopt.io.export` writes it atomically.
    items : int
        Rows, waypoints, features or pieces.
    max_deviation : float or None
        Metres (see :class:`ExportReport`).
    notes : tuple of str
    """

    text: str
    items: int
    max_deviation: float | None = 0.0
    notes: tuple[str, ...] = ()


class Writer:
    """One file format: its name, its suffixes, what it needs, and :meth:`write`.

    Subclasses set the class attributes and implement :meth:`write`; an instance is passed to
    :func:`register_writer`.

    Attributes
    ----------
    name : str
        The format's name (``format=`` of :func:`~riskopt.io.export`, ``--export`` of the
        command line).
    suffixes : tuple of str
        File suffixes, lower case with the dot; the first names the command line's files.  A
        suffix with two dots (``".px4.csv"``) is matched before a plain one (``".csv"``).
    needs_trajectory : bool
        A time-based format: a path (without a time law) is refused.
    flyable : bool
        A file an autopilot flies (a mission or setpoints): :func:`~riskopt.io.export`
        writes a point-mass trajectory to it only lifted to the quadrotor (``lift=True``)
        and verified (:mod:`riskopt.io.lift`).  Paths are unaffected.
    geographic : bool
        Positions are written in latitude and longitude: an origin is required.
    """

    name: ClassVar[str] = ""
    suffixes: ClassVar[tuple[str, ...]] = ()
    needs_trajectory: ClassVar[bool] = False
    flyable: ClassVar[bool] = False
    geographic: ClassVar[bool] = False

    @property
    def suffix(self) -> str:
        """The first suffix (``""`` for none)."""
        return self.suffixes[0] if self.suffixes else ""

    def write(self, obj: Any, request: ExportRequest) -> Written:
        """The file for ``obj``: a Trajectory, a Path or an (n, 2|3) polyline."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} {' '.join(self.suffixes)}>"


_WRITERS: dict[str, Writer] = {}


def register_writer(w: Writer) -> Writer:
    """Add a writer (replacing one of the same name) and return it.

    Raises
    ------
    RiskoptTypeError
        Not a :class:`Writer`.
    ValidationError
        No name, or a suffix without its leading dot.
    """
    if not isinstance(w, Writer):
        raise RiskoptTypeError(f"register_writer needs a Writer instance, got {type(w).__name__}")
    if not w.name:
        raise ValidationError("writer.name", "must be a non-empty string", w.name)
    for s in w.suffixes:
        if not s.startswith(".") or s != s.lower():
            raise ValidationError("writer.suffixes", "must be lower case and start with '.'", s)
    _WRITERS[w.name] = w
    return w


def unregister_writer(name: str) -> Writer:
    """Remove the writer of that name and return it."""
    w = writer(name)
    del _WRITERS[w.name]
    return w


def writers() -> tuple[Writer, ...]:
    """The registered writers, in the order they were registered."""
    return tuple(_WRITERS.values())


def formats() -> tuple[str, ...]:
    """The registered format names, in the order they were registered."""
    return tuple(_WRITERS)


def _norm(text: str) -> str:
    return text.strip().lower().replace("_", "").replace("-", "").replace(" ", "")


def writer(name: Any, field_name: str = "format") -> Writer:
    """The writer of a format name (case-insensitive; ``-`` and ``_`` ignored).

    Raises
    ------
    UnknownNameError
        Listing the registered names (with a "did you mean").
    """
    if isinstance(name, Writer):
        return name
    if isinstance(name, str):
        key = _norm(name)
        for w in _WRITERS.values():
            if _norm(w.name) == key:
                return w
    raise UnknownNameError(field_name, name, list(_WRITERS))


def writer_for_file(file: str | FsPath) -> Writer:
    """The writer a file name asks for: its two-dot suffix, else its last suffix.

    Raises
    ------
    ValidationError
        No registered writer has the suffix.
    """
    target = FsPath(file)
    name = target.name.lower()
    compound = sorted(((s, w) for w in _WRITERS.values() for s in w.suffixes
                       if s.count(".") > 1), key=lambda sw: -len(sw[0]))
    for s, w in compound:
        if name.endswith(s):
            return w
    simple = {s: w for w in reversed(_WRITERS.values()) for s in w.suffixes if s.count(".") == 1}
    if target.suffix.lower() in simple:
        return simple[target.suffix.lower()]
    raise ValidationError("format", "must be given for this file name (suffixes: "
                          + ", ".join(sorted(simple)) + ")", target.name)


def report_format(w: Writer) -> ExportFormat | str:
    """The report's ``format``: the :class:`ExportFormat` member of a built-in, else the name."""
    try:
        return ExportFormat(w.name)
    except ValueError:
        return w.name
