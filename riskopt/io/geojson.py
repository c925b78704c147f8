"""GeoJSON: the route as a LineString (longitude, latitude, altitude) with the metadata, and
each zone as a Polygon (a circle as its circumscribed 64-gon, which contains the disk, with its
exact ``center`` and ``radius_m``) carrying its band and attributes: ``floor``/``ceiling``
(metres above the origin's ground, absent when unbounded), ``hard``, ``identifier``, ``name``,
``restriction``, ``active`` (windows, seconds from departure).  :func:`riskopt.load_zones`
reads such a file back to the same zones.

The route's ``frame`` property names the coordinates' frame (WGS84); ``local_frame`` and
``origin`` say where the metres of the metrics come from (ENU about the origin).

Examples
--------
>>> import tempfile, pathlib, json
>>> from riskopt.geometry import Straight
>>> from riskopt.io import export
>>> from riskopt.zones import ZoneSet
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> rep = export(Straight([0, 0], [100, 0]), d / "r.geojson", origin=(45.0, -75.0, 70.0),
...              zones=ZoneSet.from_circles([[50, 20]], [5.0]))
>>> data = json.loads(rep.path.read_text())
>>> [f["geometry"]["type"] for f in data["features"]], rep.items
(['LineString', 'Polygon'], 2)
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..dynamics import Trajectory
from ..geo import enu_to_geodetic
from ..zones import CircleZone
from ._common import _douglas_peucker, _metadata, _path_points, _trajectory_points
from ._registry import ExportRequest, Writer, Written, register_writer

__all__ = ["GeoJsonWriter"]

#: the zone attributes written as properties (those a zone's to_dict() has when set)
_ATTRS = ("floor", "ceiling", "hard", "active", "identifier", "name", "restriction")

#: what the coordinates are (RFC 7946: WGS84 longitude, latitude, height)
_FRAME = ("WGS84 (longitude, latitude in degrees; altitude in metres: the origin's altitude "
          "plus the local up coordinate)")


def _geojson_text(points: np.ndarray, origin: Any, zones: Any, meta: dict[str, Any]) -> str:
    def lonlat(pts: np.ndarray) -> list[list[float]]:
        lla = enu_to_geodetic(pts, origin)
        return [[round(float(b), 9), round(float(a), 9), round(float(c), 3)] for a, b, c in lla]

    props = {"kind": "route", **{k: v for k, v in meta.items() if not isinstance(v, dict)},
             **meta.get("metrics", {})}
    # the coordinates are geographic, not the local frame the metadata describes
    props["frame"] = _FRAME
    props["local_frame"] = meta["frame"]
    props["origin"] = [float(origin.lat), float(origin.lon), float(origin.alt)]
    feats = [{"type": "Feature", "geometry": {"type": "LineString", "coordinates": lonlat(points)},
              "properties": props}]
    for i, z in enumerate(zones if zones is not None else []):
        if isinstance(z, CircleZone):
            n = 64
            rr = z.radius / math.cos(math.pi / n)      # circumscribed: contains the disk
            ang = 2 * math.pi * np.arange(n + 1) / n
            ring = z.center + rr * np.column_stack([np.cos(ang), np.sin(ang)])
            props = {"kind": "zone", "index": i, "shape": "circle", "radius_m": z.radius,
                     "center": lonlat(np.array([[*z.center, 0.0]]))[0][:2],
                     "weight": z.weight, "profile": z.profile.value,
                     "approximation": f"circumscribed {n}-gon"}
        else:
            ring = np.vstack([z.vertices, z.vertices[:1]])
            x, y = ring[:, 0], ring[:, 1]
            if 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) < 0:
                ring = ring[::-1]
            props = {"kind": "zone", "index": i, "shape": "polygon", "weight": z.weight,
                     "profile": z.profile.value}
        props.update({k: v for k, v in z.to_dict().items() if k in _ATTRS})
        coords = lonlat(np.column_stack([ring, np.zeros(len(ring))]))
        coords = [c[:2] for c in coords]
        coords[-1] = coords[0]
        feats.append({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [coords]},
                      "properties": props})
    return json.dumps({"type": "FeatureCollection", "features": feats}, indent=1) + "\n"


class GeoJsonWriter(Writer):
    """``geojson``: the route within ``min(max_deviation, 0.1)`` m (twice that for a
    trajectory: sampled, then simplified) and the zones."""

    name = "geojson"
    suffixes = (".geojson",)
    geographic = True

    def write(self, obj: Any, request: ExportRequest) -> Written:
        is_traj = isinstance(obj, Trajectory)
        tol = min(request.max_deviation, 0.1)
        if is_traj:
            _, pts = _trajectory_points(obj, tol)
            pts = pts[_douglas_peucker(pts, tol)]
        else:
            pts = _path_points(obj, request.altitude, tol, request.zones)
        zones = request.zones
        text = _geojson_text(pts, request.origin, zones,
                             _metadata(obj, request.problem, zones, request.per))
        return Written(text, 1 + (len(zones) if zones is not None else 0),
                       tol * (2 if is_traj else 1))


register_writer(GeoJsonWriter())
