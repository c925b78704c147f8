"""Which zone format a file is, from its content (the suffix is only a tie-breaker).

======================  ===================================================================
format                  recognised by
======================  ===================================================================
``kml``                 XML whose root element is ``<kml>``
``qgc``                 JSON with ``geoFence`` (a QGroundControl ``.plan``)
``ed269``               JSON ``features[]`` whose entries have a ``geometry`` *list* of volumes
                        (or ``restriction`` / ``applicability`` / ``uSpaceClass``) and no
                        ``"type": "Feature"``
``ed318``               a FeatureCollection with a ``layer`` on some geometry, or
                        ``limitedApplicability`` properties, or ``metadata.validFrom``
``openaip``             a FeatureCollection whose properties have ``upperLimit`` /
                        ``lowerLimit`` mappings
``geojson``             any other GeoJSON
======================  ===================================================================

Examples
--------
>>> detect_format({"geoFence": {"circles": [], "polygons": []}})
'qgc'
>>> detect_format({"features": [{"identifier": "A", "geometry": [{}]}]})
'ed269'
>>> detect_format({"type": "FeatureCollection", "features": [{"type": "Feature",
...   "geometry": {"type": "Point", "coordinates": [8, 47]}, "properties": {"radius": 50}}]})
'geojson'
>>> detect_format(b"<?xml version='1.0'?><kml xmlns='http://www.opengis.net/kml/2.2'/>")
'kml'
"""

from __future__ import annotations

import re
from typing import Any

from ..errors import ValidationError

__all__ = ["FORMATS", "detect_format"]

#: the zone formats :func:`~riskopt.airspace.load_zones` reads
FORMATS = ("ed269", "ed318", "openaip", "qgc", "kml", "geojson")
_KML = re.compile(rb"^\s*(<\?xml[^>]*\?>\s*)?(<!--.*?-->\s*)*<(\w+:)?kml[\s>/]", re.S)


def _geometries(g: Any) -> list[dict]:
    if not isinstance(g, dict):
        return []
    if g.get("type") == "GeometryCollection":
        return [x for x in g.get("geometries") or [] if isinstance(x, dict)]
    return [g]


def detect_format(content: Any, suffix: str = "") -> str:
    """The format name of parsed JSON (a mapping) or raw bytes/text (KML).

    Raises
    ------
    ValidationError
        Neither KML nor one of the JSON layouts above.
    """
    if isinstance(content, (bytes, str)):
        raw = content.encode("utf-8") if isinstance(content, str) else content
        if _KML.match(raw[:4096]):
            return "kml"
        raise ValidationError("format", "could not be guessed: not KML and not JSON (give "
                              "format= one of " + ", ".join(FORMATS) + ")", suffix or None)
    if isinstance(content, dict):
        if "geoFence" in content:
            return "qgc"
        feats = content.get("features")
        if isinstance(feats, list):
            dicts = [f for f in feats if isinstance(f, dict)]
            if dicts and all(f.get("type") != "Feature" for f in dicts) and any(
                    isinstance(f.get("geometry"), list) or "applicability" in f
                    or "uSpaceClass" in f or "restriction" in f for f in dicts):
                return "ed269"
            meta = content.get("metadata")
            if isinstance(meta, dict) and ("validFrom" in meta or "provider" in meta):
                return "ed318"
            for f in dicts:
                props = f.get("properties") or {}
                if "limitedApplicability" in props or any(
                        "layer" in g for g in _geometries(f.get("geometry"))):
                    return "ed318"
            for f in dicts:
                props = f.get("properties") or {}
                if isinstance(props.get("upperLimit"), dict) or isinstance(
                        props.get("lowerLimit"), dict):
                    return "openaip"
            if not feats and suffix.lower() == ".json" and "type" not in content:
                return "ed269"
        if content.get("type") in ("FeatureCollection", "Feature", "Polygon", "MultiPolygon",
                                   "Point", "GeometryCollection"):
            return "geojson"
    raise ValidationError("format", "could not be guessed from the content (give format= one "
                          "of " + ", ".join(FORMATS) + ")", type(content).__name__)
