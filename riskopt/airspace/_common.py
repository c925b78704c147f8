"""What the zone readers share: the error naming file, feature and field; the :class:`Draft`
a reader makes of each published volume; vertical limits in local metres; positions in the
local frame (with the lat/lon swap check); polygon rings cleaned of repeated vertices.

Vertical limits (``z`` is height above the origin's ground, flat ground assumed: the terrain
under every zone is taken at the origin's ground elevation ``origin.alt``, metres AMSL):

* ``AGL`` / ``GND``: the value itself;
* ``AMSL`` / ``MSL``: the value minus ``origin.alt``;
* ``WGS84`` (ED-318, ellipsoid height): read as AMSL (riskopt does not model the geoid, whose
  undulation is tens of metres: a stated approximation);
* flight levels (``FL n``, ``STD``): ``n x 100 ft`` of pressure altitude, read as AMSL on the
  standard atmosphere (QNH 1013.25 hPa; the day's pressure is not known here), minus ``origin.alt``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import FileError, ValidationError
from ..geo import geodetic_to_enu
from ..zones import Restriction
from .report import DroppedZone
from .schedule import Applicability

__all__ = ["FT", "ZoneFileError", "Draft", "Skipped", "Parsed", "local_height", "to_local",
           "clean_ring", "restriction_of", "number", "feature_list", "features", "outer_ring",
           "noted_ring", "polygons", "part_id"]

#: metres per foot
FT = 0.3048
#: an ED-318 ``upper`` of this value (or more) means unlimited
UNLIMITED = 99999.0


class ZoneFileError(FileError):
    """A zone file that cannot be read: the message starts with the file, then the feature and
    the field, e.g. ``zones.json: features[2] ('EDR12').geometry[0].uomDimensions must be ...``."""


@dataclass
class Draft:
    """One published volume, as read, before the policy, the filters and the local frame.

    ``circle`` is ``(lon, lat, radius_m)``; ``ring`` a list of ``(lon, lat)``; ``floor`` and
    ``ceiling`` are already local metres.  ``hard``/``weight``/``active`` are set only when the
    file itself says so (riskopt's own exports); otherwise the policy decides.
    """

    where: str
    identifier: str | None = None
    name: str | None = None
    restriction: Restriction | None = None
    circle: tuple[float, float, float] | None = None
    ring: list[tuple[float, float]] | None = None
    floor: float = -math.inf
    ceiling: float = math.inf
    applicability: Applicability = field(default_factory=Applicability)
    hard: bool | None = None
    weight: float | None = None
    active: Any = None
    profile: Any = None

    @property
    def kind(self) -> str:
        return "circle" if self.circle is not None else "polygon"


#: a feature a reader did not turn into a zone, and why: the import report's entry itself
#: (``Skipped(where, reason, identifier, name)``)
Skipped = DroppedZone


@dataclass
class Parsed:
    """What a reader gives back: drafts, skipped features, notes and inclusion fences."""

    drafts: list[Draft] = field(default_factory=list)
    skipped: list[Skipped] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    inclusions: list[Draft] = field(default_factory=list)
    read: int = 0


def number(value: Any, field_name: str) -> float:
    """A finite number (an int, a float or numeric text such as ``"120"``)."""
    if isinstance(value, bool):
        raise ValidationError(field_name, "must be a number", value)
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValidationError(field_name, "must be a number", value) from None
    if not math.isfinite(out):
        raise ValidationError(field_name, "must be finite", value)
    return out


_AGL = ("AGL", "GND", "SFC")
_AMSL = ("AMSL", "MSL", "WGS84", "STD")


def local_height(value: float, reference: str, ground: float, field_name: str) -> float:
    """A limit in metres (already converted from feet / FL) with its reference, as local ``z``.

    Examples
    --------
    >>> local_height(120.0, "AGL", 450.0, "upperLimit"), local_height(600.0, "AMSL", 450.0, "x")
    (120.0, 150.0)
    """
    ref = str(reference).strip().upper()
    if ref in _AGL:
        return value
    if ref in _AMSL:
        return value - ground
    raise ValidationError(field_name, "must be AGL or AMSL (ED-318 also WGS84)", reference)


def unit_factor(uom: Any, field_name: str) -> float:
    """Metres per unit for ``M``/``m``/``FT``/``ft`` (case-insensitive)."""
    key = str(uom).strip().upper() if isinstance(uom, str) else uom
    if key in ("M", "METRE", "METER", "METRES", "METERS"):
        return 1.0
    if key in ("FT", "FEET", "FOOT"):
        return FT
    raise ValidationError(field_name, "must be M or FT (metres or feet)", uom)


def restriction_of(value: Any, field_name: str) -> Restriction | None:
    """ED-269 restriction names (ED-318's ``REQ_AUTHORIZATION`` spelling too); None stays None."""
    if value is None:
        return None
    if isinstance(value, str) and value.strip().upper() == "REQ_AUTHORIZATION":
        return Restriction.REQ_AUTHORISATION
    return Restriction.coerce(value, field_name)


def _enu(lat: np.ndarray, lon: np.ndarray, origin: Any) -> np.ndarray:
    lla = np.column_stack([lat, lon, np.full(len(lat), float(origin.alt))])
    return geodetic_to_enu(lla, origin)[:, :2]


def to_local(lonlat: Any, origin: Any, field_name: str, max_distance: float) -> np.ndarray:
    """``(lon, lat)`` positions (n, 2) as local ``(x east, y north)`` metres (n, 2).

    A latitude outside [-90, 90], a longitude outside [-180, 180], or a point farther than
    ``max_distance`` metres from the origin raises :class:`ValidationError`; it says "latitude
    and longitude may be swapped" when the swapped pair would be within range.

    Examples
    --------
    >>> from riskopt.airspace import GeoOrigin
    >>> o = GeoOrigin(47.0, 8.0, 400.0)
    >>> to_local([[8.0, 47.0]], o, "center", 5e5).round(6).tolist()
    [[0.0, 0.0]]
    >>> to_local([[47.0, 8.01]], o, "center", 5e5)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: center is 4960 km from the origin (47, 8) (at most 500 km, max_distance=), got [47.0, 8.01] (latitude and longitude may be swapped: ...)
    """
    p = np.asarray(lonlat, dtype=float).reshape(-1, 2)
    lon, lat = p[:, 0], p[:, 1]

    def far(la: np.ndarray, lo: np.ndarray) -> np.ndarray:
        if np.any(np.abs(la) > 90) or np.any(np.abs(lo) > 180):
            return np.array([math.inf])
        return np.hypot(*_enu(la, lo, origin).T)

    d = far(lat, lon)
    if np.all(d <= max_distance):
        return _enu(lat, lon, origin)
    swapped = bool(np.all(far(lon, lat) <= max_distance))
    hint = (" (latitude and longitude may be swapped: positions here are [longitude, "
            "latitude]; swapped, the point lies near the origin)") if swapped else ""
    k = int(np.argmax(d))
    shown = [float(lon[k]), float(lat[k])]
    if not math.isfinite(float(np.max(d))):
        raise ValidationError(field_name, "must be [longitude, latitude] with latitude in "
                              "[-90, 90] and longitude in [-180, 180]", shown, hint)
    raise ValidationError(field_name, f"is {float(d[k]) / 1000:.0f} km from the origin "
                          f"({origin.lat:g}, {origin.lon:g}) (at most {max_distance / 1000:g} "
                          "km, max_distance=)", shown, hint)


def clean_ring(coords: Any, field_name: str) -> tuple[list[tuple[float, float]], int]:
    """A ring of ``(lon, lat)`` without the closing point and repeated vertices, and the number
    of vertices removed; fewer than 3 distinct vertices raises :class:`ValidationError`.

    Examples
    --------
    >>> clean_ring([[0, 0], [1, 0], [1, 0], [1, 1], [0, 0]], "polygon")
    ([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], 1)
    >>> clean_ring([[0, 0], [1, 0], [1, 0], [0, 0]], "polygon")
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: polygon is not a polygon after removing repeated vertices (2 distinct), got [[0.0, 0.0], [1.0, 0.0]]
    """
    if not isinstance(coords, (list, tuple)):
        raise ValidationError(field_name, "must be a list of [longitude, latitude] positions",
                              coords)
    pts: list[tuple[float, float]] = []
    for j, c in enumerate(coords):
        if not isinstance(c, (list, tuple)) or len(c) < 2:
            raise ValidationError(f"{field_name}[{j}]", "must be a position [longitude, "
                                  "latitude(, altitude)]", c)
        pts.append((number(c[0], f"{field_name}[{j}][0]"), number(c[1], f"{field_name}[{j}][1]")))
    out: list[tuple[float, float]] = []
    for q in pts:
        if not out or q != out[-1]:
            out.append(q)
    while len(out) > 1 and out[-1] == out[0]:
        out.pop()
    removed = len(pts) - len(out) - (1 if pts and pts[0] == pts[-1] and len(pts) > 1 else 0)
    if len(out) < 3:
        raise ValidationError(field_name, "is not a polygon after removing repeated vertices "
                              f"({len(out)} distinct)", [list(q) for q in out])
    return out, max(removed, 0)


def label(index: int, identifier: Any, kind: str = "features") -> str:
    """``features[3] ('EDR12')``: how errors and the report name a feature."""
    return f"{kind}[{index}]" + (f" ({str(identifier)!r})" if identifier else "")


def feature_list(data: Any) -> list[Any]:
    """The ``features`` list of a GeoJSON FeatureCollection (anything else raises)."""
    feats = data.get("features") if isinstance(data, dict) else None
    if not isinstance(feats, list):
        raise ValidationError("features", "must be a list (a GeoJSON FeatureCollection)",
                              type(data).__name__)
    return feats


def features(feats: list[Any]) -> Iterator[tuple[int, dict, dict]]:
    """``(index, feature, properties)`` of each GeoJSON Feature; one that is not a mapping
    raises :class:`ValidationError` (``properties`` absent or null: ``{}``)."""
    for i, f in enumerate(feats):
        if not isinstance(f, dict):
            raise ValidationError(f"features[{i}]", "must be a GeoJSON Feature", f)
        yield i, f, f.get("properties") or {}


def noted_ring(coords: Any, field_name: str, where: str,
               notes: list[str]) -> list[tuple[float, float]]:
    """:func:`clean_ring`, the vertices it removed noted in ``notes`` as ``where``'s."""
    ring, removed = clean_ring(coords, field_name)
    if removed:
        notes.append(f"{where}: {removed} repeated vertex(es) removed")
    return ring


def outer_ring(coords: Any, where: str, notes: list[str]) -> list[tuple[float, float]]:
    """The outer ring of a GeoJSON Polygon's ``coordinates`` at ``where`` (:func:`noted_ring`).

    Examples
    --------
    >>> notes = []
    >>> outer_ring([[[0, 0], [1, 0], [1, 0], [1, 1], [0, 0]]], "features[0].geometry", notes)
    [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]
    >>> notes
    ['features[0].geometry: 1 repeated vertex(es) removed']
    """
    if not isinstance(coords, list) or not coords:
        raise ValidationError(f"{where}.coordinates", "must be [[[lon, lat], ...]]", coords)
    return noted_ring(coords[0], f"{where}.coordinates[0]", where, notes)


def polygons(geom: dict, kind: str, where: str) -> list[tuple[str, Any]]:
    """``(where, coordinates)`` of each polygon of a ``Polygon`` or ``MultiPolygon`` (``kind``)
    geometry: a MultiPolygon's ``k``-th is at ``where.geometry.coordinates[k]``."""
    if kind == "Polygon":
        return [(f"{where}.geometry", geom.get("coordinates"))]
    return [(f"{where}.geometry.coordinates[{k}]", poly)
            for k, poly in enumerate(geom.get("coordinates") or [])]


def part_id(identifier: Any, k: int, parts: int) -> str | None:
    """The identifier of part ``k`` of ``parts`` of a feature: ``EDRA1#2`` when there are several
    (``k`` from 0), the plain identifier when there is one; None stays None.

    Examples
    --------
    >>> part_id("EDRA1", 1, 3), part_id("EDRA1", 0, 1), part_id(None, 0, 2)
    ('EDRA1#2', 'EDRA1', None)
    """
    if identifier is None:
        return None
    return f"{identifier}#{k + 1}" if parts > 1 else str(identifier)
