"""KML zones, read with ``fastkml``: every ``Placemark`` (in any Document or Folder) whose
geometry is a ``Polygon`` (or a ``MultiGeometry`` of them; one zone each).

Coordinates are ``lon,lat[,alt]``.  KML has no circle primitive and no floor, so the band
comes from ``altitudeMode`` and the altitudes:

* ``clampToGround`` (the default) or every altitude 0: a zone at every height;
* ``relativeToGround``: from the ground up to the highest vertex altitude (AGL);
* ``absolute``: from the ground up to the highest vertex altitude minus the origin's ground
  elevation (AMSL, flat ground).

A ``TimeSpan`` ``begin``/``end`` (with a time zone) is the zone's applicability.  Placemarks
without a polygon (points, lines) are skipped and listed in the report.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from typing import Any

from ..errors import MissingDependencyError, ValidationError
from ._common import Draft, Parsed, Skipped, label, local_height, noted_ring, part_id
from .schedule import Applicability, Period, parse_datetime

__all__ = ["parse"]


def _placemarks(feature: Any) -> list[Any]:
    out = []
    for f in getattr(feature, "features", None) or []:
        if type(f).__name__ == "Placemark":
            out.append(f)
        else:
            out.extend(_placemarks(f))
    return out


_ZONED = re.compile(r"(Z|[+-]\d{2}:?\d{2})$")


def _raw_times(text: bytes) -> list[dict[str, str]]:
    """Each Placemark's TimeSpan ``begin``/``end`` as written (fastkml reads a date-time
    without a zone as UTC; riskopt refuses it, as for the other formats)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return []
    out = []
    for pm in root.iter():
        if pm.tag.rsplit("}", 1)[-1] != "Placemark":
            continue
        found = {}
        for el in pm.iter():
            tag = el.tag.rsplit("}", 1)[-1]
            if tag in ("begin", "end") and el.text:
                found[tag] = el.text.strip()
        out.append(found)
    return out


def _time(value: Any, raw: str | None, where: str) -> Any:
    dt = getattr(value, "dt", None)
    if dt is None:
        return None
    if raw is not None and "T" in raw and not _ZONED.search(raw):
        return parse_datetime(raw, where)              # raises: no time zone
    return parse_datetime(dt, where)


def _polygons(geom: Any) -> list[Any]:
    name = type(geom).__name__
    if name == "Polygon":
        return [geom]
    if name == "MultiGeometry":
        return [g for sub in (geom.kml_geometries or []) for g in _polygons(sub)]
    return []


def _band(poly: Any, coords: list, ground: float, where: str) -> tuple[float, float]:
    mode = getattr(getattr(poly, "altitude_mode", None), "value", None) or "clampToGround"
    alts = [c[2] for c in coords if len(c) > 2]
    top = max(alts) if alts else 0.0
    if mode == "clampToGround" or top == 0.0:
        return -math.inf, math.inf
    if mode in ("relativeToGround", "relativeToSeaFloor"):
        return -math.inf, local_height(top, "AGL", ground, f"{where}.altitudeMode")
    if mode == "absolute":
        ceiling = local_height(top, "AMSL", ground, f"{where}.altitudeMode")
        if ceiling <= 0:
            raise ValidationError(f"{where}.coordinates", "has an absolute altitude at or below "
                                  f"the origin's ground ({ground:g} m AMSL)", top)
        return -math.inf, ceiling
    raise ValidationError(f"{where}.altitudeMode", "must be clampToGround, relativeToGround or "
                          "absolute", mode)


def parse(data: Any, *, ground: float) -> Parsed:
    """Drafts of the polygon placemarks of KML text (bytes or str)."""
    try:
        from fastkml import kml
    except ImportError as exc:  # pragma: no cover - a dependency of riskopt
        raise MissingDependencyError("fastkml", "reading KML zones") from exc
    text = data.encode("utf-8") if isinstance(data, str) else data
    try:
        doc = kml.KML.from_string(text)
    except Exception as exc:  # lxml / fastkml raise many kinds for malformed XML
        raise ValidationError("kml", f"is not readable KML ({type(exc).__name__}: "
                              f"{str(exc)[:200]})") from None
    out = Parsed()
    marks = _placemarks(doc)
    raw = _raw_times(text)
    raw = raw if len(raw) == len(marks) else [{} for _ in marks]
    out.read = len(marks)
    for i, pm in enumerate(marks):
        ident = pm.id or None
        name = pm.name or None
        where = label(i, ident or name, "placemarks")
        polys = _polygons(pm.kml_geometry) if pm.kml_geometry is not None else []
        if not polys:
            what = type(pm.kml_geometry).__name__ if pm.kml_geometry is not None else "nothing"
            out.skipped.append(Skipped(where, f"a {what} placemark is not a zone (Polygon)",
                                       ident, name))
            continue
        periods = ()
        span = pm.times
        if span is not None and type(span).__name__ == "TimeSpan":
            a = _time(span.begin, raw[i].get("begin"), f"{where}.TimeSpan.begin")
            b = _time(span.end, raw[i].get("end"), f"{where}.TimeSpan.end")
            if a is not None and b is not None and not a < b:
                raise ValidationError(f"{where}.TimeSpan.end", "must be after begin", str(b))
            periods = (Period(a, b),)
        for k, poly in enumerate(polys):
            gw = f"{where}.Polygon" + (f"[{k}]" if len(polys) > 1 else "")
            coords = [tuple(c) for c in poly.geometry.exterior.coords]
            ring = noted_ring([list(c) for c in coords], f"{gw}.coordinates", gw, out.notes)
            lo, hi = _band(poly, coords, ground, gw)
            out.drafts.append(Draft(gw, part_id(ident, k, len(polys)), name, ring=ring,
                                    floor=lo, ceiling=hi,
                                    applicability=Applicability(periods)))
    return out
