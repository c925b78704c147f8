"""EUROCAE ED-318 geographical zones: a GeoJSON FeatureCollection in "LayeredGeoJSON".

Each geometry (a ``Polygon``, a ``Point`` with ``extent {subType: Circle, radius}``, or a
``GeometryCollection`` of them, one zone each) carries ``layer {upper, upperReference
AGL|AMSL|WGS84, lower, lowerReference, uom m|ft}``; ``upper: 99999`` (or more) means unlimited.
Properties: ``identifier``, ``name`` (text, or ``[{text, lang}]``: the first is used),
``type`` (the restriction: PROHIBITED, REQ_AUTHORIZATION, CONDITIONAL, NO_RESTRICTION; USPACE is
read as CONDITIONAL) and ``limitedApplicability[{startDateTime, endDateTime, schedule[{day,
startTime | startEvent, endTime | endEvent}]}]`` (none: permanent).  ``WGS84`` heights are read
as AMSL (see :mod:`riskopt.airspace._common`).
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import ValidationError
from ..zones import Restriction
from ._common import (
    UNLIMITED,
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
    restriction_of,
    unit_factor,
)
from .ed269 import applicability_of

__all__ = ["parse"]


def _name(value: Any) -> str | None:
    if value is None:
        return None
    if isinstance(value, list):
        texts = [v.get("text") for v in value if isinstance(v, dict) and v.get("text")]
        return str(texts[0]) if texts else None
    return str(value)


def _layer(geom: dict, where: str, ground: float) -> tuple[float, float]:
    layer = geom.get("layer")
    if layer is None:
        return -math.inf, math.inf
    if not isinstance(layer, dict):
        raise ValidationError(f"{where}.layer", "must be a mapping (upper, lower, uom...)", layer)
    factor = unit_factor(layer.get("uom", "m"), f"{where}.layer.uom")
    lo, hi = -math.inf, math.inf
    if layer.get("lower") is not None:
        lo = local_height(number(layer["lower"], f"{where}.layer.lower") * factor,
                          layer.get("lowerReference", "AGL"), ground,
                          f"{where}.layer.lowerReference")
    if layer.get("upper") is not None:
        up = number(layer["upper"], f"{where}.layer.upper")
        if up < UNLIMITED:
            hi = local_height(up * factor, layer.get("upperReference", "AGL"), ground,
                              f"{where}.layer.upperReference")
    if not hi > lo:
        raise ValidationError(f"{where}.layer.upper", f"must be above lower ({lo:g} m local)",
                              layer.get("upper"))
    return lo, hi


def _geometries(geom: Any, where: str) -> list[tuple[dict, str]]:
    if not isinstance(geom, dict):
        raise ValidationError(where, "must be a GeoJSON geometry", geom)
    if geom.get("type") == "GeometryCollection":
        parts = geom.get("geometries")
        if not isinstance(parts, list):
            raise ValidationError(f"{where}.geometries", "must be a list", parts)
        return [(g, f"{where}.geometries[{k}]") for k, g in enumerate(parts)]
    return [(geom, where)]


def parse(data: Any, *, ground: float) -> Parsed:
    """Drafts of every layered geometry of every feature."""
    out = Parsed()
    feats = feature_list(data)
    out.read = len(feats)
    for i, f, props in features(feats):
        ident = props.get("identifier", f.get("id"))
        where = label(i, ident)
        kind = props.get("type")
        if isinstance(kind, str) and kind.strip().upper() == "USPACE":
            restriction = Restriction.CONDITIONAL
        else:
            restriction = restriction_of(kind, f"{where}.properties.type")
        appl = applicability_of(props.get("limitedApplicability"),
                                f"{where}.properties.limitedApplicability")
        parts = _geometries(f.get("geometry"), f"{where}.geometry")
        for k, (g, gw) in enumerate(parts):
            lo, hi = _layer(g, gw, ground)
            d = Draft(gw, part_id(ident, k, len(parts)), _name(props.get("name")),
                      restriction, floor=lo, ceiling=hi, applicability=appl)
            t = g.get("type")
            if t == "Point":
                ext = g.get("extent") or {}
                c = g.get("coordinates")
                if not isinstance(ext, dict) or str(ext.get("subType", "")).lower() != "circle":
                    out.skipped.append(Skipped(gw, "a Point without extent {subType: Circle, "
                                               "radius} is not a zone", d.identifier, d.name))
                    continue
                if not isinstance(c, list) or len(c) < 2:
                    raise ValidationError(f"{gw}.coordinates", "must be [longitude, latitude]", c)
                factor = unit_factor((g.get("layer") or {}).get("uom", "m"), f"{gw}.layer.uom")
                r = number(ext.get("radius"), f"{gw}.extent.radius") * factor
                if r <= 0:
                    raise ValidationError(f"{gw}.extent.radius", "must be > 0", ext.get("radius"))
                d.circle = (number(c[0], f"{gw}.coordinates[0]"),
                            number(c[1], f"{gw}.coordinates[1]"), r)
            elif t == "Polygon":
                d.ring = outer_ring(g.get("coordinates"), gw, out.notes)
            else:
                out.skipped.append(Skipped(gw, f"geometry type {t!r} is not a zone (Polygon or "
                                           "Point with a Circle extent)", d.identifier, d.name))
                continue
            out.drafts.append(d)
    if any(d.applicability.uses_events for d in out.drafts):
        out.notes.append("sunrise/sunset schedule events are not computed: such a slot counts "
                         "as the whole day (the zone is kept)")
    return out
