"""QGroundControl ``.plan`` missions (JSON): takeoff, waypoints kept as safe as the input,
speed changes where the trajectory's speed changes, land, and the ``geoFence`` (the hard zones
as exclusion circles and polygons, the terrain as inclusion polygon: :mod:`riskopt.io.fence`);
and their reader.
"""

from __future__ import annotations

import json
from pathlib import Path as FsPath
from typing import Any

from ..errors import ValidationError
from ._common import MAV_CMD_DO_CHANGE_SPEED, MissionItem, _mission_of
from ._registry import ExportRequest, Writer, Written, register_writer
from .fence import fence_of, geofence_json

__all__ = ["PlanWriter", "read_plan"]


def _plan_item(seq: int, command: int, frame: int, params: list, alt: float) -> dict[str, Any]:
    return {"type": "SimpleItem", "autoContinue": True, "command": command, "doJumpId": seq,
            "frame": frame, "params": params, "AMSLAltAboveTerrain": None, "Altitude": alt,
            "AltitudeMode": 1}


def _plan_text(items: list[MissionItem], origin: Any, cruise: float,
               geofence: dict[str, Any] | None = None) -> str:
    out = []
    for seq, (cmd, frame, p, lat, lon, alt) in enumerate(items, start=1):
        if cmd == MAV_CMD_DO_CHANGE_SPEED:
            params = [p[0], p[1], p[2], 0, 0, 0, 0]
            out.append(_plan_item(seq, cmd, frame, params, 0))
        else:
            params = [p[0], p[1], p[2], p[3], round(lat, 9), round(lon, 9), round(alt, 3)]
            out.append(_plan_item(seq, cmd, frame, params, round(alt, 3)))
    plan = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2,
                        "cruiseSpeed": round(float(cruise), 3), "hoverSpeed": 5,
                        "globalPlanAltitudeMode": 1,
                        "plannedHomePosition": [origin.lat, origin.lon, origin.alt],
                        "items": out},
            "geoFence": geofence or {"version": 2, "circles": [], "polygons": []},
            "rallyPoints": {"version": 2, "points": []}}
    return json.dumps(plan, indent=4) + "\n"


class PlanWriter(Writer):
    """``plan``: a QGroundControl mission; altitudes relative to the origin's (home) altitude."""

    name = "plan"
    suffixes = (".plan",)
    geographic = True
    flyable = True

    def write(self, obj: Any, request: ExportRequest) -> Written:
        mission, cruise, deviation, notes = _mission_of(obj, request)
        fence = fence_of(request)
        return Written(_plan_text(mission, request.origin, cruise, geofence_json(fence)),
                       len(mission), deviation, tuple(notes) + fence.notes)


def read_plan(file: str | FsPath) -> dict[str, Any]:
    """Read a QGroundControl ``.plan`` (JSON) and check its top-level layout.

    Raises :class:`~riskopt.errors.ValidationError` naming a missing top-level key.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> from riskopt.io import export
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> plan = read_plan(export(Straight([0, 0], [100, 0]), d / "m.plan",
    ...                         origin=(45.0, -75.0, 70.0)).path)
    >>> plan["mission"]["plannedHomePosition"], len(plan["mission"]["items"])
    ([45.0, -75.0, 70.0], 3)
    """
    data = json.loads(FsPath(file).read_text(encoding="utf-8"))
    for key in ("fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"):
        if key not in data:
            raise ValidationError(f"plan.{key}", "is missing", str(file))
    return data


register_writer(PlanWriter())
