"""EUROCAE ED-269 UAS geographical zones (JSON): ``{title, description, features[]}``.

Each feature has ``identifier``, ``name``, ``restriction`` (PROHIBITED, REQ_AUTHORISATION,
CONDITIONAL, NO_RESTRICTION), ``applicability[]`` and ``geometry[]``: a list of volumes
``{uomDimensions M|FT, lowerLimit, lowerVerticalReference AGL|AMSL, upperLimit,
upperVerticalReference, horizontalProjection}``, the projection ``{type: Circle, center: [lon,
lat], radius}`` or ``{type: Polygon, coordinates: [[[lon, lat], ...]]}``.

* One zone per volume.  A feature with several volumes (a "wedding cake": a small circle from
  the ground, wider ones from higher floors) gives zones sharing its identifier with a suffix:
  ``EDRA1#1``, ``EDRA1#2``...  (a single volume keeps the plain identifier).
* The radius is in ``uomDimensions`` like the limits.  A missing ``lowerLimit`` is the ground
  (or below), a missing ``upperLimit`` unlimited.
* Repeated vertices (real files have them) are removed and counted in the report's notes; a
  ring with fewer than 3 distinct vertices is an error.
* ``uSpaceClass`` may be a string or a list (both seen in published files); it is informative
  and not used.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import ValidationError
from ._common import (
    Draft,
    Parsed,
    label,
    local_height,
    noted_ring,
    number,
    part_id,
    restriction_of,
    unit_factor,
)
from .schedule import Applicability, Period, Slot, parse_datetime

__all__ = ["parse", "applicability_of"]


def applicability_of(items: Any, field: str) -> Applicability:
    """ED-269 ``applicability[]`` as an :class:`~riskopt.airspace.schedule.Applicability`."""
    if items is None:
        return Applicability()
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        raise ValidationError(field, "must be a list of applicability records", items)
    periods = []
    for i, a in enumerate(items):
        where = f"{field}[{i}]"
        if not isinstance(a, dict):
            raise ValidationError(where, "must be a mapping (permanent, startDateTime, "
                                  "endDateTime, schedule)", a)
        perm = str(a.get("permanent", "NO")).strip().upper()
        if perm not in ("YES", "NO", "TRUE", "FALSE"):
            raise ValidationError(f"{where}.permanent", "must be YES or NO", a.get("permanent"))
        if perm in ("YES", "TRUE"):
            return Applicability()
        start = None if a.get("startDateTime") is None else parse_datetime(
            a["startDateTime"], f"{where}.startDateTime")
        end = None if a.get("endDateTime") is None else parse_datetime(
            a["endDateTime"], f"{where}.endDateTime")
        if start is not None and end is not None and not start < end:
            raise ValidationError(f"{where}.endDateTime", "must be after startDateTime",
                                  a["endDateTime"])
        slots = []
        sched = a.get("schedule") or []
        if not isinstance(sched, list):
            raise ValidationError(f"{where}.schedule", "must be a list", sched)
        for j, s in enumerate(sched):
            sw = f"{where}.schedule[{j}]"
            if not isinstance(s, dict):
                raise ValidationError(sw, "must be a mapping (day, startTime, endTime)", s)
            event = "startEvent" in s or "endEvent" in s
            slots.append(Slot.parse(s.get("day"), s.get("startTime"), s.get("endTime"),
                                    field=sw, event=event))
        periods.append(Period(start, end, tuple(slots)))
    return Applicability(tuple(periods))


def _limit(vol: dict, key: str, ref_key: str, factor: float, ground: float, where: str,
           default: float) -> float:
    if vol.get(key) is None:
        return default
    value = number(vol[key], f"{where}.{key}") * factor
    return local_height(value, vol.get(ref_key, "AGL"), ground, f"{where}.{ref_key}")


def volume_draft(vol: Any, where: str, base: Draft, ground: float, notes: list[str]) -> Draft:
    """One ED-269 volume as a :class:`Draft` (the feature's attributes from ``base``)."""
    if not isinstance(vol, dict):
        raise ValidationError(where, "must be a volume mapping (uomDimensions, lowerLimit, "
                              "upperLimit, horizontalProjection...)", vol)
    factor = unit_factor(vol.get("uomDimensions", "M"), f"{where}.uomDimensions")
    floor = _limit(vol, "lowerLimit", "lowerVerticalReference", factor, ground, where, -math.inf)
    ceiling = _limit(vol, "upperLimit", "upperVerticalReference", factor, ground, where,
                     math.inf)
    if not ceiling > floor:
        raise ValidationError(f"{where}.upperLimit", f"must be above lowerLimit ({floor:g} m "
                              "local)", vol.get("upperLimit"))
    proj = vol.get("horizontalProjection")
    pw = f"{where}.horizontalProjection"
    if not isinstance(proj, dict):
        raise ValidationError(pw, "must be a Circle or Polygon mapping", proj)
    kind = str(proj.get("type", "")).strip().lower()
    d = Draft(where, base.identifier, base.name, base.restriction, floor=floor, ceiling=ceiling,
              applicability=base.applicability)
    if kind == "circle":
        c = proj.get("center")
        if not isinstance(c, (list, tuple)) or len(c) < 2:
            raise ValidationError(f"{pw}.center", "must be [longitude, latitude]", c)
        r = number(proj.get("radius"), f"{pw}.radius") * factor
        if r <= 0:
            raise ValidationError(f"{pw}.radius", "must be > 0", proj.get("radius"))
        d.circle = (number(c[0], f"{pw}.center[0]"), number(c[1], f"{pw}.center[1]"), r)
    elif kind == "polygon":
        coords = proj.get("coordinates")
        if not isinstance(coords, list) or not coords:
            raise ValidationError(f"{pw}.coordinates", "must be [[[lon, lat], ...]]", coords)
        if len(coords) > 1:
            notes.append(f"{where}: holes of the polygon ignored (the outer ring is the zone)")
        d.ring = noted_ring(coords[0], f"{pw}.coordinates[0]", where, notes)
    else:
        raise ValidationError(f"{pw}.type", "must be Circle or Polygon", proj.get("type"))
    return d


def parse(data: Any, *, ground: float) -> Parsed:
    """Drafts of every volume of every feature (see the module)."""
    out = Parsed()
    feats = data.get("features") if isinstance(data, dict) else None
    if not isinstance(feats, list):
        raise ValidationError("features", "must be a list of ED-269 zones", type(data).__name__)
    out.read = len(feats)
    for i, f in enumerate(feats):
        if not isinstance(f, dict):
            raise ValidationError(f"features[{i}]", "must be a mapping", f)
        ident = f.get("identifier")
        where = label(i, ident)
        base = Draft(where, None if ident is None else str(ident),
                     None if f.get("name") is None else str(f["name"]),
                     restriction_of(f.get("restriction"), f"{where}.restriction"))
        base.applicability = applicability_of(f.get("applicability"), f"{where}.applicability")
        vols = f.get("geometry")
        if isinstance(vols, dict):
            vols = [vols]
        if not isinstance(vols, list) or not vols:
            raise ValidationError(f"{where}.geometry", "must be a list of volumes", vols)
        for k, vol in enumerate(vols):
            d = volume_draft(vol, f"{where}.geometry[{k}]", base, ground, out.notes)
            d.identifier = part_id(d.identifier, k, len(vols))
            out.drafts.append(d)
    return out
