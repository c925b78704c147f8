"""The ``mavlink-fence`` writer: the zones' fence (:mod:`riskopt.io.fence`) as MAVLink fence
mission items, written beside the mission.

MAVLink fence file (``QGC WPL 110`` text, as MAVProxy and Mission Planner read fence files):
item 0 is MAV_CMD_NAV_FENCE_RETURN_POINT (5000) at the route's first point and the flight's
altitude (AMSL: origin altitude + local z); then the inclusion polygon's vertices
(MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, 5001, param1 = vertex count), each exclusion
polygon's (5002), and each exclusion circle (MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 5004, param1 =
radius in metres).  Frame 0 (global).  ArduPilot takes at most 70 vertices per polygon: a
longer polygon is written and named in the notes.

Examples
--------
>>> import tempfile, pathlib
>>> from riskopt.geometry import Straight
>>> from riskopt.io import export
>>> from riskopt.zones import CircleZone
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> rep = export(Straight([0, 0], [300, 0]), d / "m.fence.waypoints", origin=(47.0, 8.0, 400.0),
...              zones=[CircleZone([150, 80], 30.0, hard=True), CircleZone([150, -80], 30.0)])
>>> lines = rep.path.read_text().splitlines()
>>> lines[0], [ln.split("\\t")[3] for ln in lines[1:]], rep.items
('QGC WPL 110', ['5000', '5004'], 1)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..dynamics import Trajectory
from ._common import _path_points
from ._registry import ExportRequest, Writer, Written, register_writer
from .fence import fence_of, latlon

__all__ = ["MavlinkFenceWriter", "ARDUPILOT_MAX_VERTICES"]

MAV_CMD_NAV_FENCE_RETURN_POINT = 5000
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION = 5003
MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION = 5004
#: most vertices ArduPilot accepts in one fence polygon
ARDUPILOT_MAX_VERTICES = 70


def _item(seq: int, cmd: int, p1: float, lat: float, lon: float, alt: float) -> str:
    def num(v: float) -> str:
        return str(int(v)) if float(v).is_integer() else repr(round(float(v), 9))

    return "\t".join([str(seq), "0", "0", str(cmd), num(p1), "0", "0", "0", f"{lat:.9f}",
                      f"{lon:.9f}", num(alt), "1"])


class MavlinkFenceWriter(Writer):
    """``mavlink-fence``: the fence of the zones as MAVLink FENCE mission items (see the
    module); written beside the mission (``export(..., "flight.fence.waypoints")``)."""

    name = "mavlink-fence"
    suffixes = (".fence.waypoints", ".fence")
    geographic = True

    def write(self, obj: Any, request: ExportRequest) -> Written:
        fence = fence_of(request)
        if isinstance(obj, Trajectory):
            first = obj.positions[0]
        else:
            first = _path_points(obj, request.altitude, 1.0)[0]
        origin = request.origin
        (rlat, rlon), = latlon(origin, np.asarray([first[:2]]))
        lines = ["QGC WPL 110",
                 _item(0, MAV_CMD_NAV_FENCE_RETURN_POINT, 0, rlat, rlon,
                       round(float(origin.alt) + float(first[2]), 3))]
        notes = list(fence.notes)
        rings = ([(MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, fence.inclusion)]
                 if fence.inclusion is not None else [])
        rings += [(MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, r) for r in fence.polygons]
        for cmd, ring in rings:
            if len(ring) > ARDUPILOT_MAX_VERTICES:
                notes.append(f"a fence polygon has {len(ring)} vertices (ArduPilot takes at "
                             f"most {ARDUPILOT_MAX_VERTICES})")
            for lat, lon in ring:
                lines.append(_item(len(lines) - 1, cmd, len(ring), lat, lon, 0))
        for lat, lon, r in fence.circles:
            lines.append(_item(len(lines) - 1, MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, r, lat, lon, 0))
        items = len(fence.circles) + len(fence.polygons) + (fence.inclusion is not None)
        return Written("\n".join(lines) + "\n", items, 0.0, tuple(notes))


register_writer(MavlinkFenceWriter())
