""":func:`load_zones`: a published zone file as a :class:`~riskopt.zones.ZoneSet` in the local
frame, with its :class:`~riskopt.airspace.report.ImportReport`."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import fields
from datetime import datetime
from pathlib import Path
from typing import Any, NamedTuple

from .._validation import as_float
from ..errors import RiskoptTypeError, ValidationError, suggest
from ..zones import CircleZone, PolygonZone, ZoneSet
from . import ed269, ed318, geojson, kml, openaip, qgc
from ._common import Draft, Parsed, ZoneFileError, to_local
from .detect import FORMATS, detect_format
from .policy import DEFAULT_POLICY, RestrictionPolicy
from .report import DroppedZone, ImportedZone, ImportReport
from .schedule import as_when

__all__ = ["load_zones", "GeoOrigin", "MAX_BYTES"]

#: largest zone file read (bytes)
MAX_BYTES = 64 * 1024 * 1024
_READERS = {"ed269": ed269.parse, "ed318": ed318.parse, "openaip": openaip.parse,
            "qgc": qgc.parse, "kml": kml.parse, "geojson": geojson.parse}


class GeoOrigin(NamedTuple):
    """The local frame's origin: latitude, longitude (degrees) and ground elevation (m AMSL)."""

    lat: float
    lon: float
    alt: float


def _origin(origin: Any) -> GeoOrigin:
    if origin is None:
        raise ValidationError("origin", "is required: the local frame's (lat, lon, ground "
                              "elevation AMSL) that zone positions and AMSL limits refer to")
    if isinstance(origin, Mapping):
        vals = [origin.get("lat"), origin.get("lon"), origin.get("alt", 0.0)]
    elif hasattr(origin, "lat"):
        vals = [origin.lat, origin.lon, getattr(origin, "alt", 0.0)]
    elif isinstance(origin, (list, tuple)) and len(origin) in (2, 3):
        vals = list(origin) + ([0.0] if len(origin) == 2 else [])
    else:
        raise RiskoptTypeError(f"origin must be (lat, lon[, ground_amsl]), an Origin or a "
                               f"mapping, got {origin!r}")
    lat, lon, alt = (as_float(v, f"origin.{k}") for v, k in zip(vals, ("lat", "lon", "alt")))
    if not -90 <= lat <= 90:
        raise ValidationError("origin.lat", "must be in [-90, 90]", lat)
    if not -180 <= lon <= 180:
        raise ValidationError("origin.lon", "must be in [-180, 180]", lon)
    return GeoOrigin(lat, lon, alt)


def _policy(policy: Any) -> RestrictionPolicy:
    if policy is None:
        return DEFAULT_POLICY
    if isinstance(policy, RestrictionPolicy):
        return policy
    if isinstance(policy, Mapping):
        valid = [f.name for f in fields(RestrictionPolicy)]
        for key in policy:
            if key not in valid:
                raise ValidationError(f"policy.{key}", "is not a valid key; valid keys: "
                                      + ", ".join(valid), hint=suggest(str(key), valid))
        return RestrictionPolicy(**policy)
    raise RiskoptTypeError(f"policy must be a RestrictionPolicy or a mapping, got {policy!r}")


def _band(band: Any) -> tuple[float, float] | None:
    if band is None:
        return None
    try:
        lo, hi = band
    except (TypeError, ValueError):
        raise ValidationError("band", "must be (low, high) metres above the origin's ground",
                              band) from None
    lo, hi = as_float(lo, "band[0]", finite=False), as_float(hi, "band[1]", finite=False)
    if math.isnan(lo) or math.isnan(hi) or hi < lo:
        raise ValidationError("band", "must be (low, high) with low <= high", (lo, hi))
    return lo, hi


def _read(path: Path, fmt: str | None) -> tuple[Any, str]:
    if not path.is_file():
        raise ValidationError("path", "does not exist or is not a file", str(path))
    if path.stat().st_size > MAX_BYTES:
        raise ValidationError("path", f"is larger than {MAX_BYTES // 2**20} MiB", str(path))
    raw = path.read_bytes()
    key = None
    if fmt is not None:
        key = str(fmt).strip().lower().replace("-", "").replace("_", "")
        key = {"plan": "qgc", "ed318geojson": "ed318", "json": "geojson"}.get(key, key)
        if key not in FORMATS:
            raise ValidationError("format", "must be one of " + ", ".join(FORMATS), fmt,
                                  suggest(str(fmt), FORMATS))
        if key == "kml":
            return raw, key
    elif raw.lstrip(b"\xef\xbb\xbf \t\r\n")[:1] == b"<":
        return raw, detect_format(raw.lstrip(b"\xef\xbb\xbf \t\r\n"), path.suffix)
    try:
        data = json.loads(raw.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValidationError("content", f"is not JSON ({exc})") from None
    return data, key if key is not None else detect_format(data, path.suffix)


def _when_text(when: tuple[datetime, datetime] | None) -> tuple[str, str] | None:
    if when is None:
        return None
    return tuple(t.isoformat().replace("+00:00", "Z") for t in when)  # type: ignore[return-value]


def _timing(d: Draft, when: tuple[datetime, datetime] | None) -> tuple[Any, str, str | None]:
    """(active windows in seconds, active text, drop reason or None)."""
    appl = d.applicability
    if when is None:
        return d.active, ("yes" if appl.permanent else "not evaluated"), None
    t0, t1 = when
    if appl.permanent:
        return d.active, "yes", None
    if t0 == t1:
        if appl.active_at(t0):
            return None, "yes", None
        return None, "no", f"not active at {_when_text(when)[0]} ({appl.describe()})"
    ivs = appl.intervals(t0, t1)
    if not ivs:
        a, b = _when_text(when)
        return None, "no", f"not active between {a} and {b} ({appl.describe()})"
    if len(ivs) == 1 and ivs[0] == (t0, t1):
        return None, "yes", None
    return [[(a - t0).total_seconds(), (b - t0).total_seconds()] for a, b in ivs], "partly", None


def _zone(d: Draft, origin: GeoOrigin, max_distance: float, **attrs: Any):
    if d.circle is not None:
        lon, lat, r = d.circle
        c = to_local([[lon, lat]], origin, f"{d.where}.center", max_distance)[0]
        return CircleZone(c, r, **attrs)
    pts = to_local(d.ring, origin, f"{d.where}.coordinates", max_distance)
    try:
        return PolygonZone(pts, **attrs)
    except ValidationError as err:
        raise err.prefixed(d.where) from None


def _build(parsed: Parsed, origin: GeoOrigin, when: Any, band: Any, policy: RestrictionPolicy,
           max_distance: float) -> tuple[list, list[ImportedZone], list[DroppedZone]]:
    zones: list = []
    kept: list[ImportedZone] = []
    dropped = list(parsed.skipped)                   # the readers' DroppedZone entries
    for d in parsed.drafts:
        decision, weight = policy.decide(d.restriction)
        hard = decision == "hard" if d.hard is None else d.hard
        if d.weight is not None:
            weight = d.weight
        if decision == "drop" and d.hard is None and d.weight is None:
            _zone(d, origin, max_distance)               # still checked: positions, ring
            level = d.restriction.value if d.restriction is not None else "no level"
            dropped.append(DroppedZone(d.where, f"the policy does not import {level} zones",
                                       d.identifier, d.name))
            continue
        active, active_text, why = _timing(d, when)
        try:
            zone = _zone(d, origin, max_distance, weight=weight or 1.0, floor=d.floor,
                         ceiling=d.ceiling, hard=hard, active=active, identifier=d.identifier,
                         name=d.name, restriction=d.restriction,
                         **({"profile": d.profile or policy.profile}
                            if d.circle is not None else {}))
        except ValidationError as err:
            raise err.prefixed(d.where) from None
        except RiskoptTypeError as err:
            raise err.prefixed(d.where) from None
        if why is None and band is not None and not (d.floor < band[1] and d.ceiling > band[0]):
            why = (f"its band ({_band_text(d.floor, d.ceiling)}) is outside the flight's band "
                   f"[{band[0]:g}, {band[1]:g}] m")
        if why is not None:
            dropped.append(DroppedZone(d.where, why, d.identifier, d.name))
            continue
        kept.append(ImportedZone(len(zones), d.where, d.identifier, d.name, d.kind, d.floor,
                                 d.ceiling, None if d.restriction is None else d.restriction.value,
                                 zone.hard, zone.weight, d.applicability.describe(), active_text))
        zones.append(zone)
    return zones, kept, dropped


def _band_text(lo: float, hi: float) -> str:
    a = "-inf" if lo == -math.inf else f"{lo:g}"
    b = "inf" if hi == math.inf else f"{hi:g}"
    return f"{a} to {b} m"


def _inclusions(parsed: Parsed, origin: GeoOrigin, max_distance: float) -> list[dict]:
    out = []
    for d in parsed.inclusions:
        if d.circle is not None:
            c = to_local([d.circle[:2]], origin, f"{d.where}.center", max_distance)[0]
            out.append({"source": d.where, "kind": "circle", "center": c.tolist(),
                        "radius": d.circle[2]})
        else:
            pts = to_local(d.ring, origin, f"{d.where}.polygon", max_distance)
            out.append({"source": d.where, "kind": "polygon", "points": pts.tolist()})
    return out


_NOTES = {
    "openaip": "flight levels (unit 6, datum STD) are pressure altitudes, read as AMSL on the "
               "standard atmosphere (QNH 1013.25 hPa)",
    "ed318": "WGS84 (ellipsoid) heights are read as AMSL (the geoid is not modelled)",
}


def load_zones(path: str | os.PathLike, *, format: str | None = None, origin: Any = None,
               at: Any = None, band: Any = None, policy: Any = None,
               max_distance: float = 500e3) -> ZoneSet:
    """Read a published zone file into a :class:`~riskopt.zones.ZoneSet` in the local frame.

    Parameters
    ----------
    path : path-like
    format : {"ed269", "ed318", "openaip", "qgc", "kml", "geojson"}, optional
        Guessed from the content when None (:func:`~riskopt.airspace.detect.detect_format`).
    origin : (lat, lon, ground_amsl), Origin or mapping, required
        The local frame (exact ellipsoidal tangent plane, :mod:`riskopt.geo`) and the ground
        elevation, metres AMSL: local ``z`` is height above it, flat ground assumed (AGL limits
        map directly, AMSL limits subtract it, flight levels use the standard atmosphere).
    at : datetime, ISO 8601 text, or (start, end) of them, optional
        Evaluate the schedules (in UTC): at an instant, inactive zones are dropped; over a
        window, zones never active in it are dropped and the others get ``active`` windows in
        seconds from ``start``.  None: no zone is dropped for its schedule.  Times need a zone.
    band : (low, high), metres above the origin's ground, optional
        Drop zones whose band does not overlap it (the flight's altitude band).
    policy : RestrictionPolicy or mapping, optional
        Restriction level -> hard / weight / not imported (default
        :data:`~riskopt.airspace.policy.DEFAULT_POLICY`: PROHIBITED is hard).
    max_distance : float, metres, default 500 km
        A position farther from the origin is an error (a lat/lon swap is named).

    Returns
    -------
    ZoneSet
        Circles stay :class:`~riskopt.zones.CircleZone` (exact), polygons
        :class:`~riskopt.zones.PolygonZone`; each zone keeps identifier, name, restriction,
        hard, floor and ceiling.  ``import_report`` is the
        :class:`~riskopt.airspace.report.ImportReport`.

    Raises
    ------
    ZoneFileError
        Naming the file, the feature and the field: an unknown restriction or unit, a ring that
        is not a polygon once repeated vertices are removed, a position far from the origin
        (lat/lon swapped?), a date-time without a time zone.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "zones.json"
    >>> _ = f.write_text(json.dumps({"features": [{"identifier": "P1", "restriction":
    ...     "PROHIBITED", "geometry": [{"uomDimensions": "FT", "lowerLimit": 0,
    ...     "lowerVerticalReference": "AGL", "upperLimit": 400, "upperVerticalReference": "AGL",
    ...     "horizontalProjection": {"type": "Circle", "center": [8.001, 47.0],
    ...     "radius": 500}}]}]}))
    >>> zs = load_zones(f, origin=(47.0, 8.0, 400.0))
    >>> z = zs.zones[0]
    >>> z.identifier, z.hard, round(z.radius, 2), round(z.ceiling, 2), zs.import_report.format
    ('P1', True, 152.4, 121.92, 'ed269')
    """
    if not isinstance(path, (str, os.PathLike)):
        raise RiskoptTypeError(f"path must be a zone file's path, got {type(path).__name__}")
    file = Path(path)
    org = _origin(origin)
    pol = _policy(policy)
    when = as_when(at)
    flight = _band(band)
    dist = as_float(max_distance, "max_distance")
    try:
        data, fmt = _read(file, format)
        parsed = _READERS[fmt](data, ground=org.alt)
        zones, kept, dropped = _build(parsed, org, when, flight, pol, dist)
        inclusions = _inclusions(parsed, org, dist)
    except ValidationError as err:
        raise ZoneFileError(file, err) from None
    except RiskoptTypeError as err:
        raise ZoneFileError(file, str(err)) from None
    notes = [f"heights are metres above the origin's ground ({org.alt:g} m AMSL), flat ground "
             f"assumed: AGL limits as published, AMSL limits minus {org.alt:g} m"]
    if fmt in _NOTES:
        notes.append(_NOTES[fmt])
    if when is None and any(not d.applicability.permanent for d in parsed.drafts):
        notes.append("schedules not evaluated (no at=): time-limited zones are kept as always "
                     "active")
    notes += parsed.notes
    report = ImportReport(str(file), fmt, tuple(org), _when_text(when), flight, parsed.read,
                          tuple(kept), tuple(dropped), tuple(inclusions), tuple(notes))
    out = ZoneSet(zones)
    out.import_report = report
    return out
