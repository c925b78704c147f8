"""The ``geoFence`` of a QGroundControl ``.plan``: ``circles[]`` of ``{circle: {center: [lat,
lon], radius}, inclusion}`` and ``polygons[]`` of ``{polygon: [[lat, lon], ...], inclusion}``
(latitude first, the reverse of GeoJSON; no altitude: every fence is a zone at every height).

* An **exclusion** fence is a stay-out area: a hard zone (whatever the policy), without a
  restriction level or an identifier (a fence has neither; the identifier is
  ``fence:circles[i]`` / ``fence:polygons[i]``).
* An **inclusion** fence is where the vehicle must stay, not a zone: it is not turned into one
  (nor into the terrain, which a problem states itself).  It is kept, in local metres, in the
  import report's ``inclusions``, so that a caller can set the terrain from it.
"""

from __future__ import annotations

from typing import Any

from ..errors import ValidationError
from ._common import Draft, Parsed, noted_ring, number

__all__ = ["parse"]


def _latlon(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise ValidationError(where, "must be [latitude, longitude]", value)
    return number(value[0], f"{where}[0]"), number(value[1], f"{where}[1]")


def parse(data: Any, *, ground: float) -> Parsed:
    """Exclusion fences as hard drafts; inclusion fences as ``Parsed.inclusions``."""
    out = Parsed()
    fence = data.get("geoFence") if isinstance(data, dict) else None
    if not isinstance(fence, dict):
        raise ValidationError("geoFence", "must be a mapping with circles and polygons",
                              type(fence).__name__)
    circles = fence.get("circles") or []
    polygons = fence.get("polygons") or []
    for key, items in (("circles", circles), ("polygons", polygons)):
        if not isinstance(items, list):
            raise ValidationError(f"geoFence.{key}", "must be a list", items)
    out.read = len(circles) + len(polygons)
    for i, c in enumerate(circles):
        where = f"geoFence.circles[{i}]"
        if not isinstance(c, dict) or not isinstance(c.get("circle"), dict):
            raise ValidationError(where, "must be {circle: {center, radius}, inclusion}", c)
        lat, lon = _latlon(c["circle"].get("center"), f"{where}.circle.center")
        r = number(c["circle"].get("radius"), f"{where}.circle.radius")
        if r <= 0:
            raise ValidationError(f"{where}.circle.radius", "must be > 0", r)
        d = Draft(where, f"fence:circles[{i}]", circle=(lon, lat, r), hard=True)
        (out.inclusions if c.get("inclusion") else out.drafts).append(d)
    for i, p in enumerate(polygons):
        where = f"geoFence.polygons[{i}]"
        if not isinstance(p, dict) or not isinstance(p.get("polygon"), list):
            raise ValidationError(where, "must be {polygon: [[lat, lon], ...], inclusion}", p)
        pts = [_latlon(v, f"{where}.polygon[{j}]") for j, v in enumerate(p["polygon"])]
        ring = noted_ring([[lon, lat] for lat, lon in pts], f"{where}.polygon", where, out.notes)
        d = Draft(where, f"fence:polygons[{i}]", ring=ring, hard=True)
        (out.inclusions if p.get("inclusion") else out.drafts).append(d)
    out.notes.append("QGroundControl fences have no altitude: each exclusion is a hard zone at "
                     "every height")
    return out
