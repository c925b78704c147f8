"""Plain GeoJSON zones (RFC 7946, positions ``[lon, lat(, alt)]``): a FeatureCollection, a
Feature or a bare geometry.

* ``Polygon`` (its outer ring) and ``MultiPolygon`` (one zone per polygon) are polygon zones.
* A ``Point`` with a ``radius`` (or ``radius_m``) property, metres, is a circle zone.
* A Polygon whose properties say ``shape: circle`` with ``center [lon, lat]`` and ``radius_m``
  (how riskopt's GeoJSON export writes a circle: its circumscribed 64-gon for viewers) is read
  back as the exact circle.
* Properties read when present: ``identifier`` (or ``id``), ``name``, ``restriction``,
  ``floor``/``ceiling`` (metres above the origin's ground, riskopt's local ``z``; absent or null:
  unbounded), ``hard``, ``weight``, ``active`` (``[[t0, t1], ...]`` seconds from departure),
  and for circles ``profile``.  ``hard``, ``weight`` and ``profile`` override the policy.
* Other geometries, and features with ``kind: route`` (the route of an export), are skipped
  and listed in the report.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import ValidationError
from ._common import (
    Draft,
    Parsed,
    Skipped,
    features,
    label,
    number,
    outer_ring,
    part_id,
    polygons,
    restriction_of,
)

__all__ = ["parse"]


def _features(data: Any) -> list[Any]:
    if not isinstance(data, dict):
        raise ValidationError("geojson", "must be a FeatureCollection, a Feature or a geometry",
                              type(data).__name__)
    t = data.get("type")
    if t == "FeatureCollection":
        feats = data.get("features")
        if not isinstance(feats, list):
            raise ValidationError("features", "must be a list", feats)
        return feats
    if t == "Feature":
        return [data]
    return [{"type": "Feature", "geometry": data, "properties": {}}]


def _attrs(d: Draft, props: dict, where: str) -> None:
    for key in ("floor", "ceiling"):
        if props.get(key) is not None:
            setattr(d, key, number(props[key], f"{where}.properties.{key}"))
    if not d.ceiling > d.floor:
        raise ValidationError(f"{where}.properties.ceiling", f"must be above floor "
                              f"({d.floor:g} m)", props.get("ceiling"))
    if props.get("hard") is not None:
        if not isinstance(props["hard"], bool):
            raise ValidationError(f"{where}.properties.hard", "must be true or false",
                                  props["hard"])
        d.hard = props["hard"]
    if props.get("weight") is not None:
        d.weight = number(props["weight"], f"{where}.properties.weight")
    if props.get("active") is not None:
        d.active = props["active"]
    if d.circle is not None and props.get("profile") is not None:
        d.profile = props["profile"]


def parse(data: Any, *, ground: float) -> Parsed:
    """Drafts of the polygon and circle features (``ground`` unused: heights are local)."""
    out = Parsed()
    feats = _features(data)
    out.read = len(feats)
    for i, f, props in features(feats):
        ident = props.get("identifier", props.get("id", f.get("id")))
        where = label(i, ident)
        ident = None if ident is None else str(ident)
        name = None if props.get("name") is None else str(props["name"])
        if props.get("kind") == "route":
            out.skipped.append(Skipped(where, "the route of an export, not a zone", ident, name))
            continue
        restriction = restriction_of(props.get("restriction"), f"{where}.properties.restriction")
        geom = f.get("geometry") or {}
        t = geom.get("type") if isinstance(geom, dict) else None
        base = dict(identifier=ident, name=name, restriction=restriction)
        if t == "Polygon" and props.get("shape") == "circle" and props.get("radius_m"):
            c = props.get("center")
            if not isinstance(c, list) or len(c) < 2:
                raise ValidationError(f"{where}.properties.center", "must be [lon, lat]", c)
            d = Draft(where, circle=(number(c[0], f"{where}.properties.center[0]"),
                                     number(c[1], f"{where}.properties.center[1]"),
                                     number(props["radius_m"], f"{where}.properties.radius_m")),
                      **base)
            drafts = [d]
        elif t in ("Polygon", "MultiPolygon"):
            polys = polygons(geom, t, where)
            drafts = [Draft(gw, ring=outer_ring(poly, gw, out.notes),
                            **{**base, "identifier": part_id(ident, k, len(polys))})
                      for k, (gw, poly) in enumerate(polys)]
        elif t == "Point" and (props.get("radius") is not None
                               or props.get("radius_m") is not None):
            key = "radius" if props.get("radius") is not None else "radius_m"
            c = geom.get("coordinates")
            if not isinstance(c, list) or len(c) < 2:
                raise ValidationError(f"{where}.geometry.coordinates", "must be [lon, lat]", c)
            r = number(props[key], f"{where}.properties.{key}")
            if not r > 0 or math.isinf(r):
                raise ValidationError(f"{where}.properties.{key}", "must be > 0 (metres)", r)
            drafts = [Draft(where, circle=(number(c[0], f"{where}.geometry.coordinates[0]"),
                                           number(c[1], f"{where}.geometry.coordinates[1]"), r),
                            **base)]
        else:
            why = ("a Point without a radius property" if t == "Point"
                   else f"geometry type {t!r}")
            out.skipped.append(Skipped(where, f"{why} is not a zone", ident, name))
            continue
        for d in drafts:
            _attrs(d, props, where)
            out.drafts.append(d)
    return out
