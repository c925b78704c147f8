"""Planning problems: the declarative :class:`Problem`, and problem files (YAML, JSON, TOML).

A problem file is one mapping (DESIGN §5)::

    name: paper-fig10-overlap        # required, a slug
    description: ...                 # optional
    units: m                         # metres (the only unit)
    terrain: {x: [0, 300], y: [0, 300]}      # optional Rectangle
    zones:
      - {center: [75, 112.5], radius: 40, weight: 1.0, profile: linear}
      - {polygon: [[0, 0], [10, 0], [5, 8]], weight: 0.5, profile: uniform}
      - {center: [200, 80], radius: 30, profile: gaussian, sigma: 12}   # sigma: default r/3
      - {file: zones/ed269.json, format: ed269, at: "2026-06-20T18:00Z"}  # published zones
    start: [0, 0]                    # or  start: {x: x_min}  (free entry on that side)
    goal: [300, 300]                 # or  goal: {x: x_max}   (free exit on that side)
    altitude: 30                     # flight altitude (m); zones are vertical cylinders
    vehicle: rpg-quad                # a preset name, or a mapping of parameters
    objective: {risk: 1.0, time: 1.0, energy: 0.0, per: distance}
    origin: {lat: 45.42, lon: -75.69, alt: 70}   # optional geo-reference for exports

YAML is read with a safe loader only (:mod:`riskopt.problem_files`: no aliases, no repeated keys,
bounded size and nesting; ``4e1`` is a number).  Unknown keys are errors that suggest the nearest valid
key, and every error names the file and the field, e.g.
``problems/x.yaml: zones[3].radius must be > 0, got -2.0``.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
import yaml

from ._io import atomic_write
from ._validation import as_float, as_point, positive
from .airspace import load_zones
from .dynamics.vehicles import Vehicle
from .dynamics.vehicles import vehicle as make_vehicle
from .errors import (
    ProblemFileError,
    RiskoptTypeError,
    UnknownNameError,
    ValidationError,
    bounded_repr,
    suggest,
)
from .geometry import Rectangle
from .problem_files import DEFAULT_LIMITS, FileLimits, read_problem_file
from .problem_files import PROBLEM_SUFFIXES as PROBLEM_SUFFIXES  # re-exported (cli.validate)
from .problem_parts import (
    AltitudeBand,
    FreeSide,
    Objective,
    Origin,
    Side,
    as_band,
    as_departure,
)
from .zones import CircleZone, ZoneSet, as_zoneset, zone_from_dict  # noqa: F401 (doctests)

__all__ = ["Side", "FreeSide", "Objective", "Origin", "AltitudeBand", "Problem", "load_problem",
           "problem_from_dict"]

_SLUG = re.compile(r"^[a-z0-9]+(?:[-_][a-z0-9]+)*$")


def _endpoint(value: Any, name: str) -> np.ndarray | FreeSide:
    if isinstance(value, FreeSide):
        return value
    if isinstance(value, Mapping):
        keys = set(value)
        if keys != {"x"}:
            bad = sorted(keys - {"x"})
            raise UnknownNameError(f"{name}.{bad[0]}" if bad else name,
                                   bad[0] if bad else "", ["x"])
        return FreeSide(Side.coerce(value["x"], f"{name}.x"))
    return as_point(value, name)


@dataclass(frozen=True, eq=False)
class Problem:
    """A declarative planning problem: zones, terrain, start, goal, vehicle and objective.

    Methods (planners, transcriptions, smoothers) are passed the problem; the problem itself
    holds no solver state, so the same problem runs under every method.

    Parameters
    ----------
    name : str
        A slug (lower-case letters, digits, ``-`` or ``_``).
    zones : ZoneSet or sequence of zones
    start, goal : array_like shape (2,) (metres), or FreeSide
        ``FreeSide("x_min")`` / ``FreeSide("x_max")``: free entry / exit on that side of the
        terrain (needs ``terrain``).
    terrain : Rectangle, optional
        Fixed start and goal must lie in it.
    description : str
    units : str
        Only ``"m"``.
    altitude : float, metres, > 0, or mapping ``{min, max[, start]}`` or AltitudeBand
        A number: the flight altitude for 3-D vehicle models (today's meaning).  A band: the
        heights the flight may use, departing and arriving at ``start`` (default ``min``); it
        is kept in :attr:`band`, and ``altitude`` becomes that start altitude.
    departure : str or datetime, optional
        Departure time, with a time zone (ISO 8601, e.g. ``"2026-06-20T18:00Z"``): zone
        schedules given as dates resolve against it.
    vehicle : str or mapping
        A preset name (``"rpg-quad"``, ``"crazyflie"``, ``"swarmlab-quad"``) or parameters, as
        written to problem files; resolved and validated once, into :attr:`resolved_vehicle`.
    objective : Objective
    origin : Origin, optional

    Examples
    --------
    >>> p = Problem("demo", [CircleZone([5, 0], 1.0)], start=[0, 0], goal=[10, 0])
    >>> p.straight_length
    10.0
    >>> Problem("Bad Name", [], start=[0, 0], goal=[1, 0])
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: name must be a slug (lower-case letters, ...), got 'Bad Name'
    """

    name: str
    zones: ZoneSet
    start: Any
    goal: Any
    terrain: Rectangle | None = None
    description: str = ""
    units: str = "m"
    altitude: float = 30.0
    vehicle: Any = "rpg-quad"
    objective: Objective = field(default_factory=Objective)
    origin: Origin | None = None
    departure: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _SLUG.match(self.name):
            raise ValidationError("name", "must be a slug (lower-case letters, digits, '-' or '_')",
                                  self.name)
        object.__setattr__(self, "zones", as_zoneset(self.zones))
        if self.terrain is not None and not isinstance(self.terrain, Rectangle):
            raise RiskoptTypeError("terrain must be a Rectangle or None, got "
                                   + bounded_repr(self.terrain))
        for name in ("start", "goal"):
            val = _endpoint(getattr(self, name), name)
            object.__setattr__(self, name, val)
            if isinstance(val, FreeSide):
                if self.terrain is None:
                    raise ValidationError(name, "can be a free side only with a terrain",
                                          val.to_dict())
            elif self.terrain is not None and not bool(self.terrain.contains(val, tol=1e-9)):
                raise ValidationError(name, f"must lie in the terrain {self.terrain.as_tuple()}",
                                      val.tolist())
        if isinstance(self.start, FreeSide) and isinstance(self.goal, FreeSide) \
                and self.start.side == self.goal.side:
            raise ValidationError("goal", "must be on another side than the start",
                                  self.goal.to_dict())
        if not isinstance(self.description, str):
            raise RiskoptTypeError("description must be a string, got "
                                   + bounded_repr(self.description))
        if self.units != "m":
            raise ValidationError("units", "must be 'm' (metres)", self.units)
        band = as_band(self.altitude)
        object.__setattr__(self, "_band", band)
        object.__setattr__(self, "altitude", band.start)
        object.__setattr__(self, "departure", as_departure(self.departure))
        if not isinstance(self.vehicle, (str, Mapping)):
            raise RiskoptTypeError(f"vehicle must be a preset name or a mapping, "
                                   f"got {bounded_repr(self.vehicle)}")
        if isinstance(self.vehicle, Mapping):
            object.__setattr__(self, "vehicle", dict(self.vehicle))
        try:
            resolved = make_vehicle(self.vehicle)
        except (ValidationError, RiskoptTypeError) as err:
            raise err.prefixed("vehicle") from None
        object.__setattr__(self, "_vehicle", resolved)
        if isinstance(self.objective, Mapping):
            object.__setattr__(self, "objective", _build(Objective, self.objective, "objective"))
        if isinstance(self.origin, Mapping):
            object.__setattr__(self, "origin", _build(Origin, self.origin, "origin"))

    @property
    def band(self) -> AltitudeBand:
        """The flight's altitude band (``min == max == altitude`` for a level flight)."""
        return self._band

    @property
    def resolved_vehicle(self) -> Vehicle:
        """The :class:`~riskopt.Vehicle` that :attr:`vehicle` names (resolved once)."""
        return self._vehicle

    @property
    def has_free_start(self) -> bool:
        """True when the start is a free side."""
        return isinstance(self.start, FreeSide)

    @property
    def has_free_goal(self) -> bool:
        """True when the goal is a free side."""
        return isinstance(self.goal, FreeSide)

    @property
    def straight_length(self) -> float:
        """|ST| for fixed start and goal (m); NaN when either is a free side."""
        if self.has_free_start or self.has_free_goal:
            return math.nan
        return float(np.hypot(*(self.goal - self.start)))

    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """Concrete start and goal points, shape (2,) each.

        A free side is replaced by the point of that side level with the other endpoint (or at
        mid-height when both are free): the straight reference line of the problem.

        Examples
        --------
        >>> p = Problem("p", [], start=FreeSide("x_min"), goal=[8, 3],
        ...             terrain=Rectangle(0, 10, 0, 4))
        >>> [e.tolist() for e in p.endpoints()]
        [[0.0, 3.0], [8.0, 3.0]]
        """
        def side_point(side: FreeSide, other: Any) -> np.ndarray:
            t = self.terrain
            assert t is not None  # guaranteed by validation
            y = float(other[1]) if not isinstance(other, FreeSide) else (t.y_min + t.y_max) / 2
            return np.array([t.x_min if side.side is Side.X_MIN else t.x_max, y])

        s = side_point(self.start, self.goal) if self.has_free_start else np.array(self.start)
        g = side_point(self.goal, self.start) if self.has_free_goal else np.array(self.goal)
        return s, g

    def replace(self, **changes: Any) -> Problem:
        """A copy with some fields changed (validated again)."""
        data = {f: getattr(self, f) for f in self.__dataclass_fields__}
        data["altitude"] = self._band
        data.update(changes)
        return Problem(**data)

    def to_dict(self) -> dict[str, Any]:
        """The problem-file mapping (canonical key order)."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        out["units"] = self.units
        if self.terrain is not None:
            t = self.terrain
            out["terrain"] = {"x": [_num(t.x_min), _num(t.x_max)],
                              "y": [_num(t.y_min), _num(t.y_max)]}
        out["zones"] = [{k: _clean(v) for k, v in z.to_dict().items()} for z in self.zones]
        for name in ("start", "goal"):
            val = getattr(self, name)
            out[name] = val.to_dict() if isinstance(val, FreeSide) else [_num(v) for v in val]
        out["altitude"] = _clean(self._band.to_dict())
        out["vehicle"] = _clean(self.vehicle)
        out["objective"] = _clean(self.objective.to_dict())
        if self.origin is not None:
            out["origin"] = _clean(self.origin.to_dict())
        if self.departure is not None:
            out["departure"] = self.departure.isoformat().replace("+00:00", "Z")
        return out

    def save(self, path: str | Path, *, overwrite: bool = True) -> Path:
        """Write the problem to ``path`` (format from the suffix: .yaml/.yml, .json, .toml), atomically.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> p = Problem("demo", [CircleZone([5, 0], 1.0)], start=[0, 0], goal=[10, 0])
        >>> f = pathlib.Path(tempfile.mkdtemp()) / "demo.yaml"
        >>> load_problem(p.save(f)) == p
        True
        """
        path = Path(path)
        data = self.to_dict()
        suffix = path.suffix.lower()
        if suffix in (".yaml", ".yml"):
            text = dump_yaml(data)
        elif suffix == ".json":
            text = json.dumps(data, indent=2) + "\n"
        elif suffix == ".toml":
            text = tomli_w.dumps(data)
        else:
            raise ValidationError("path", "must end in .yaml, .yml, .json or .toml", str(path))
        return atomic_write(path, text, overwrite=overwrite)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Problem) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(json.dumps(self.to_dict(), sort_keys=True))

    def __repr__(self) -> str:
        return (f"Problem(name={self.name!r}, zones={len(self.zones)}, "
                f"start={_endpoint_repr(self.start)}, goal={_endpoint_repr(self.goal)})")


def _endpoint_repr(v: Any) -> str:
    return v.to_dict().__repr__() if isinstance(v, FreeSide) else repr(v.tolist())


def _num(v: float) -> float | int:
    f = float(v)
    return int(f) if f.is_integer() and abs(f) < 2**53 else f


def _clean(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_clean(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return _num(v)
    if isinstance(v, np.integer):
        return int(v)
    return v


def _build(cls: type, data: Any, where: str) -> Any:
    fields = cls.__dataclass_fields__
    valid = list(fields)
    if not isinstance(data, Mapping):
        raise ValidationError(where, "must be a mapping with keys " + ", ".join(valid), data)
    for key in data:
        if key not in valid:
            raise ValidationError(f"{where}.{key}", "is not a valid key; valid keys: "
                                  + ", ".join(valid), hint=suggest(str(key), valid))
    for name, f in fields.items():
        if name not in data and f.default is MISSING and f.default_factory is MISSING:
            raise ValidationError(f"{where}.{name}", "is required")
    try:
        return cls(**data)
    except (ValidationError, RiskoptTypeError) as err:
        raise err.prefixed(where) from None


# ----------------------------------------------------------------------------- files

TOP_KEYS = ("name", "description", "units", "terrain", "zones", "start", "goal", "altitude",
            "vehicle", "objective", "origin", "departure")
REQUIRED = ("name", "zones", "start", "goal")


def _check_keys(data: Mapping[str, Any], valid: tuple[str, ...], where: str) -> None:
    if not isinstance(data, Mapping):
        raise ValidationError(where or "problem", "must be a mapping", data)
    for key in data:
        if key not in valid:
            field_name = f"{where}.{key}" if where else str(key)
            raise ValidationError(field_name, "is not a valid key; valid keys: "
                                  + ", ".join(valid), hint=suggest(str(key), valid))


ZONE_FILE_KEYS = ("file", "format", "at", "window", "band", "policy")
#: Default ``window`` of a zone-file entry (s): zones active at any time in the hour after the
#: departure are kept, with their ``active`` windows in seconds from the departure
ZONE_FILE_WINDOW = 3600.0


def _zone_file(entry: Mapping[str, Any], where: str, base: Path | None,
               data: Mapping[str, Any]) -> list:
    """The zones of a ``{file, format, at, window, band, policy}`` entry
    (:func:`riskopt.load_zones`): the file relative to the problem file's folder, at ``at``
    (an instant or a ``[start, end]`` window; default: the ``window`` seconds, 3600, from the
    problem's departure, so a zone that becomes active during the flight is kept with its
    ``active`` windows in seconds from the departure, never dropped), kept when their band meets
    ``band`` (default: the problem's altitude band), in the frame of the problem's ``origin``
    (required)."""
    _check_keys(entry, ZONE_FILE_KEYS, where)
    if data.get("origin") is None:
        raise ValidationError(f"{where}.file", "needs the problem's origin ({lat, lon, alt}: alt "
                              "the ground elevation AMSL) to place the zones", entry["file"])
    origin = _build(Origin, data["origin"], "origin")
    if not isinstance(entry["file"], str) or not entry["file"]:
        raise ValidationError(f"{where}.file", "must be a path (relative to the problem file)",
                              entry["file"])
    path = Path(entry["file"]) if base is None else Path(base) / entry["file"]
    at = entry.get("at")
    if at is None and data.get("departure") is not None:
        dep = as_departure(data.get("departure"))
        span = positive(entry.get("window", ZONE_FILE_WINDOW), f"{where}.window")
        at = (dep, dep + timedelta(seconds=span))
    elif "window" in entry:
        raise ValidationError(f"{where}.window", "applies only without 'at' (it counts from "
                              "the problem's departure)", entry["window"])
    band = entry.get("band")
    if band is None:
        flight = as_band(data.get("altitude", 30.0))
        band = (flight.min, flight.max)
    try:
        zs = load_zones(path, format=entry.get("format"), origin=origin, at=at, band=band,
                        policy=entry.get("policy"))
    except ValidationError as err:
        head = f"{where} ({entry['file']})" + (f": {err.field}" if err.field else "")
        raise ValidationError(head, err.expected, err.value, err.hint) from None
    except RiskoptTypeError as err:
        raise RiskoptTypeError(f"{where} ({entry['file']}): {err}") from None
    return list(zs.zones)


def problem_from_dict(data: Mapping[str, Any], *, base: str | Path | None = None) -> Problem:
    """Build a :class:`Problem` from a problem-file mapping (validated, with field paths).

    A zone entry ``{file, format, at, band, policy}`` reads a published zone file
    (:func:`riskopt.load_zones`; ``file`` relative to ``base``, the problem file's folder;
    ``at`` defaults to ``departure``, ``band`` to the problem's altitude band; the problem's
    ``origin`` is required).  The zones read
    are inlined: :meth:`Problem.to_dict` writes them as ordinary zones (with their identifier,
    name, restriction, hard, band and windows), so a saved problem no longer needs the file.

    Examples
    --------
    >>> problem_from_dict({"name": "p", "zones": [{"center": [0, 0], "radius": -2.0}],
    ...                    "start": [0, 0], "goal": [1, 0]})
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: zones[0].radius must be > 0, got -2.0
    >>> problem_from_dict({"name": "p", "zone": [], "start": [0, 0], "goal": [1, 0]})
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: zone is not a valid key; valid keys: ... (did you mean 'zones'?)
    """
    _check_keys(data, TOP_KEYS, "")
    for req in REQUIRED:
        if req not in data:
            raise ValidationError(req, "is required")
    zones_raw = data["zones"]
    if zones_raw is None:
        zones_raw = []
    if not isinstance(zones_raw, (list, tuple)):
        raise ValidationError("zones", "must be a list of zones", zones_raw)
    zones = []
    for i, z in enumerate(zones_raw):
        if isinstance(z, Mapping) and "file" in z:
            zones += _zone_file(z, f"zones[{i}]", base, data)
        else:
            zones.append(zone_from_dict(z, f"zones[{i}]"))
    terrain = None
    if data.get("terrain") is not None:
        t = data["terrain"]
        _check_keys(t, ("x", "y"), "terrain")
        try:
            xs, ys = t["x"], t["y"]
        except KeyError as exc:
            raise ValidationError(f"terrain.{exc.args[0]}", "is required ([min, max])") from None
        for nm, v in (("x", xs), ("y", ys)):
            if not isinstance(v, (list, tuple)) or len(v) != 2:
                raise ValidationError(f"terrain.{nm}", "must be [min, max]", v)
            for i, c in enumerate(v):
                as_float(c, f"terrain.{nm}[{i}]")
        try:
            terrain = Rectangle(xs[0], xs[1], ys[0], ys[1])
        except ValidationError as err:
            raise err.prefixed("terrain") from None
    kwargs: dict[str, Any] = {"name": data["name"], "zones": zones, "start": data["start"],
                              "goal": data["goal"], "terrain": terrain}
    for key in ("description", "units", "altitude", "vehicle", "departure"):
        if key in data:
            kwargs[key] = data[key]
    if "objective" in data:
        kwargs["objective"] = _build(Objective, data["objective"] or {}, "objective")
    if data.get("origin") is not None:
        kwargs["origin"] = _build(Origin, data["origin"], "origin")
    return Problem(**kwargs)


def load_problem(path: str | Path, *, limits: FileLimits = DEFAULT_LIMITS) -> Problem:
    """Load and validate a problem file (YAML with a safe loader, JSON or TOML).

    The file is read by :func:`riskopt.problem_files.read_problem_file`: at most
    ``limits.max_bytes`` (8 MiB) and ``limits.max_depth`` (32) levels of nesting, no YAML aliases,
    no repeated keys.

    Raises
    ------
    ProblemFileError
        With the file's path and the offending field, e.g.
        ``bad.yaml: zones[3].radius must be > 0, got -2.0``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "bad.yaml"
    >>> _ = f.write_text("name: bad\\nzones: [{center: [0, 0], radius: -2.0}]\\n"
    ...                  "start: [0, 0]\\ngoal: [1, 0]\\n")
    >>> load_problem(f)
    Traceback (most recent call last):
    ...
    riskopt.errors.ProblemFileError: .../bad.yaml: zones[0].radius must be > 0, got -2.0
    """
    if isinstance(path, Mapping):
        raise RiskoptTypeError("path must be a problem file's path; for a mapping use "
                               "riskopt.problem.problem_from_dict(data)")
    if not isinstance(path, (str, os.PathLike)):
        raise RiskoptTypeError(f"path must be a problem file's path (str or path-like), got "
                               f"{type(path).__name__}")
    path = Path(path)
    if not path.is_file():
        raise ProblemFileError(path, "does not exist or is not a file")
    data = read_problem_file(path, limits)
    try:
        return problem_from_dict(data, base=path.parent)
    except ValidationError as err:
        raise ProblemFileError(path, err) from None
    except RiskoptTypeError as err:
        raise ProblemFileError(path, str(err)) from None


def dump_yaml(data: Mapping[str, Any]) -> str:
    """YAML text for a problem mapping: block style at the top, flow style for zones and points."""
    class _Dumper(yaml.SafeDumper):
        pass

    def rep_list(dumper: yaml.SafeDumper, value: list) -> Any:
        flow = all(not isinstance(v, (dict, list)) for v in value) or all(
            isinstance(v, list) and all(not isinstance(x, (dict, list)) for x in v)
            for v in value)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=flow)

    def rep_dict(dumper: yaml.SafeDumper, value: dict) -> Any:
        flow = all(not isinstance(v, dict) for v in value.values()) and len(value) <= 4 and \
            not any(isinstance(v, str) and len(v) > 40 for v in value.values())
        return dumper.represent_mapping("tag:yaml.org,2002:map", value.items(), flow_style=flow)

    class _Top(dict):
        pass

    _Zone = type("_Zone", (dict,), {})      # one zone per line, however many fields (sigma: 5)

    def rep_top(dumper: yaml.SafeDumper, value: dict) -> Any:
        return dumper.represent_mapping("tag:yaml.org,2002:map", value.items(),
                                        flow_style=isinstance(value, _Zone))

    for kind, rep in ((list, rep_list), (dict, rep_dict), (_Top, rep_top), (_Zone, rep_top)):
        _Dumper.add_representer(kind, rep)

    def dump(mapping: dict) -> str:
        return yaml.dump(_Top(mapping), Dumper=_Dumper, sort_keys=False, width=100,
                         allow_unicode=True) if mapping else ""

    body = dict(data)
    zones = body.pop("zones", [])
    head_keys = [k for k in body if k in ("name", "description", "units", "terrain")]
    text = dump({k: body[k] for k in head_keys})
    if zones:
        text += "zones:\n" + "".join(
            "  - " + yaml.dump(_Zone(z), Dumper=_Dumper, sort_keys=False, width=1000,
                               default_flow_style=True).strip() + "\n" for z in zones)
    else:
        text += "zones: []\n"
    text += dump({k: v for k, v in body.items() if k not in head_keys})
    return text
