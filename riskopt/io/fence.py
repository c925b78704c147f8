"""Geofences from the zones: what the QGroundControl ``.plan`` carries as its ``geoFence`` and
what the ``mavlink-fence`` writer (:mod:`riskopt.io.mavfence`) puts in a MAVLink fence file.

Which zones become fences: the **hard** zones (obstacles) whose band overlaps the flight's
altitudes (the problem's altitude band, else the export's altitude).  A fence has no altitude,
so a hard zone that the flight passes over or under is left out (the autopilot would otherwise
refuse a legal route), and so is every soft zone (a weighted risk, not a stay-out area); the
export's notes count both.  A hard zone with activity windows is written as a static fence (the
autopilot has no schedule), which is the safe side; a moving circle at its departure position.
The problem's terrain, when it has one, is the inclusion polygon.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..geo import enu_to_geodetic
from ..zones import CircleZone
from ._registry import ExportRequest

__all__ = ["Fence", "fence_of", "geofence_json", "latlon"]


@dataclass(frozen=True)
class Fence:
    """Fences in latitude/longitude: ``circles`` ``(lat, lon, radius_m)``, ``polygons`` lists
    of ``(lat, lon)`` (exclusions), ``inclusion`` the terrain's ring (or None), ``zone_ids`` the
    zone index of each exclusion (circles first), and ``notes``."""

    circles: tuple[tuple[float, float, float], ...]
    polygons: tuple[tuple[tuple[float, float], ...], ...]
    inclusion: tuple[tuple[float, float], ...] | None
    zone_ids: tuple[int, ...]
    notes: tuple[str, ...]


def _flight_band(request: ExportRequest) -> tuple[float, float]:
    band = getattr(request.problem, "band", None)
    if band is not None:
        return float(band.min), float(band.max)
    return float(request.altitude), float(request.altitude)


def latlon(origin: Any, xy: np.ndarray) -> list[tuple[float, float]]:
    lla = enu_to_geodetic(np.column_stack([xy, np.zeros(len(xy))]), origin)
    return [(round(float(a), 9), round(float(b), 9)) for a, b, _ in lla]


def fence_of(request: ExportRequest) -> Fence:
    """The fences of an export's zones and terrain (see the module)."""
    zones = request.zones
    origin = request.origin
    lo, hi = _flight_band(request)
    circles, polygons, ids, notes = [], [], [], []
    soft = clear = timed = 0
    for i, z in enumerate(zones if zones is not None else []):
        if not z.hard:
            soft += 1
            continue
        if not (z.floor < hi and z.ceiling > lo):
            clear += 1
            continue
        timed += z.active is not None
        if isinstance(z, CircleZone):
            (lat, lon), = latlon(origin, np.asarray([z.center]))
            circles.append((lat, lon, round(float(z.radius), 3)))
        else:
            polygons.append(tuple(latlon(origin, z.vertices)))
        ids.append(i)
    ids = [i for i in ids if isinstance(zones.zones[i], CircleZone)] + [
        i for i in ids if not isinstance(zones.zones[i], CircleZone)]
    if soft:
        notes.append(f"{soft} soft zone(s) not fenced (weighted risks, not stay-out areas)")
    if clear:
        notes.append(f"{clear} hard zone(s) not fenced: their band misses the flight's "
                     f"altitudes [{lo:g}, {hi:g}] m (a fence has no altitude)")
    if timed:
        notes.append(f"{timed} time-limited hard zone(s) fenced for the whole flight (fences "
                     "have no schedule)")
    terrain = getattr(request.problem, "terrain", None)
    inclusion = None
    if terrain is not None:
        ring = np.array([[terrain.x_min, terrain.y_min], [terrain.x_max, terrain.y_min],
                         [terrain.x_max, terrain.y_max], [terrain.x_min, terrain.y_max]])
        inclusion = tuple(latlon(origin, ring))
    return Fence(tuple(circles), tuple(polygons), inclusion, tuple(ids), tuple(notes))


def geofence_json(fence: Fence) -> dict[str, Any]:
    """The ``.plan`` ``geoFence`` mapping (``[lat, lon]`` order, QGroundControl's)."""
    polys = [{"inclusion": False, "polygon": [list(p) for p in ring], "version": 1}
             for ring in fence.polygons]
    if fence.inclusion is not None:
        polys.insert(0, {"inclusion": True, "polygon": [list(p) for p in fence.inclusion],
                         "version": 1})
    circles = [{"circle": {"center": [lat, lon], "radius": r}, "inclusion": False, "version": 1}
               for lat, lon, r in fence.circles]
    return {"version": 2, "circles": circles, "polygons": polys}
