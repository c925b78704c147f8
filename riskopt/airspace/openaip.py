"""OpenAIP airspace as GeoJSON: Polygon features whose properties carry ``upperLimit`` and
``lowerLimit`` ``{value, unit, referenceDatum}``.

``unit``: 0 metres, 1 feet, 6 flight level (``FL n`` = ``n x 100 ft``); ``referenceDatum``: 0
ground (GND), 1 mean sea level (MSL), 2 standard pressure (STD; a flight level on the standard
atmosphere, read as AMSL, see :mod:`riskopt.airspace._common`).  Any other code is an error.

The restriction level: a ``restriction`` property if present (ED-269 names), else the OpenAIP
airspace ``type`` code 3 (prohibited) as PROHIBITED, 1 (restricted) as REQ_AUTHORISATION and
2 (danger) as CONDITIONAL (the text names ``PROHIBITED``, ``RESTRICTED``, ``DANGER`` too); any
other type has no level (the policy's ``unspecified``).
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import ValidationError
from ..zones import Restriction
from ._common import (
    FT,
    Draft,
    Parsed,
    Skipped,
    feature_list,
    features,
    label,
    local_height,
    number,
    outer_ring,
    part_id,
    polygons,
)
from ._common import restriction_of as _restriction_of

__all__ = ["parse", "UNITS", "DATUMS"]

#: OpenAIP unit codes -> metres per unit
UNITS = {0: 1.0, 1: FT, 6: 100 * FT}
#: OpenAIP reference datum codes -> riskopt's reference names
DATUMS = {0: "AGL", 1: "AMSL", 2: "STD"}
_TYPES = {3: Restriction.PROHIBITED, 1: Restriction.REQ_AUTHORISATION,
          2: Restriction.CONDITIONAL, "PROHIBITED": Restriction.PROHIBITED,
          "RESTRICTED": Restriction.REQ_AUTHORISATION, "DANGER": Restriction.CONDITIONAL}


def _code(value: Any, table: dict, where: str, what: str) -> Any:
    try:
        key = int(value)
    except (TypeError, ValueError):
        key = None
    if key not in table or isinstance(value, bool):
        raise ValidationError(where, f"must be an OpenAIP {what} code", value)
    return table[key]


def _limit(lim: Any, where: str, ground: float, default: float) -> float:
    if lim is None:
        return default
    if not isinstance(lim, dict):
        raise ValidationError(where, "must be {value, unit, referenceDatum}", lim)
    factor = _code(lim.get("unit"), UNITS, f"{where}.unit", "unit (0 m, 1 ft, 6 FL)")
    datum = _code(lim.get("referenceDatum"), DATUMS, f"{where}.referenceDatum",
                  "reference datum (0 GND, 1 MSL, 2 STD)")
    if factor == 100 * FT and datum != "STD":
        datum = "STD"
    value = number(lim.get("value"), f"{where}.value") * factor
    return local_height(value, datum, ground, f"{where}.referenceDatum")


def _restriction(props: dict, where: str) -> Restriction | None:
    if props.get("restriction") is not None:
        return _restriction_of(props["restriction"], f"{where}.properties.restriction")
    t = props.get("type")
    key = t.strip().upper() if isinstance(t, str) else t
    return _TYPES.get(key) if not isinstance(key, bool) else None


def parse(data: Any, *, ground: float) -> Parsed:
    """Drafts of every (Multi)Polygon airspace feature."""
    out = Parsed()
    feats = feature_list(data)
    out.read = len(feats)
    for i, f, props in features(feats):
        ident = props.get("_id", props.get("id", f.get("id")))
        where = label(i, ident)
        name = None if props.get("name") is None else str(props["name"])
        floor = _limit(props.get("lowerLimit"), f"{where}.properties.lowerLimit", ground,
                       -math.inf)
        ceiling = _limit(props.get("upperLimit"), f"{where}.properties.upperLimit", ground,
                         math.inf)
        if not ceiling > floor:
            raise ValidationError(f"{where}.properties.upperLimit", "must be above lowerLimit "
                                  f"({floor:g} m local)", props.get("upperLimit"))
        geom = f.get("geometry") or {}
        t = geom.get("type") if isinstance(geom, dict) else None
        if t not in ("Polygon", "MultiPolygon"):
            out.skipped.append(Skipped(where, f"geometry type {t!r} is not an airspace polygon",
                                       None if ident is None else str(ident), name))
            continue
        polys = polygons(geom, t, where)
        for k, (gw, poly) in enumerate(polys):
            ring = outer_ring(poly, gw, out.notes)
            out.drafts.append(Draft(gw, part_id(ident, k, len(polys)), name,
                                    _restriction(props, where), ring=ring, floor=floor,
                                    ceiling=ceiling))
    return out
