"""MAVLink ``QGC WPL 110`` waypoint files (``.waypoints``): the home position, then the same
mission items as the ``.plan``, with the same parameters (an unset one, such as the yaw of a
waypoint, is ``nan`` as the ``.plan``'s ``null``); and their reader.
"""

from __future__ import annotations

from pathlib import Path as FsPath
from typing import Any

from ..errors import ValidationError
from ._common import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MissionItem,
    _mission_of,
)
from ._registry import ExportRequest, Writer, Written, register_writer

__all__ = ["WplWriter", "read_wpl"]


def _num(v: Any) -> str:
    """A field: an unset parameter (``None``, the ``.plan``'s ``null``) is ``nan`` -- for the
    waypoint's yaw (param 4) "keep the heading mode", as the ``.plan`` says, not 0 (north)."""
    if v is None:
        return "nan"
    f = float(v)
    return str(int(f)) if f.is_integer() else repr(round(f, 9))


def _wpl_text(items: list[MissionItem], origin: Any) -> str:
    lines = ["QGC WPL 110",
             "\t".join(["0", "1", str(MAV_FRAME_GLOBAL), str(MAV_CMD_NAV_WAYPOINT), "0", "0", "0",
                        "0", f"{origin.lat:.9f}", f"{origin.lon:.9f}", _num(origin.alt), "1"])]
    for seq, (cmd, frame, p, lat, lon, alt) in enumerate(items, start=1):
        if cmd == MAV_CMD_DO_CHANGE_SPEED:
            lat_s, lon_s, alt_s = "0", "0", "0"
        else:
            lat_s, lon_s, alt_s = f"{lat:.9f}", f"{lon:.9f}", _num(alt)
        lines.append("\t".join([str(seq), "0", str(frame), str(cmd), _num(p[0]), _num(p[1]),
                                _num(p[2]), _num(p[3]), lat_s, lon_s, alt_s, "1"]))
    return "\n".join(lines) + "\n"


class WplWriter(Writer):
    """``wpl``: ``QGC WPL 110``, tab-separated, item 0 the home position (absolute altitude)."""

    name = "wpl"
    suffixes = (".waypoints", ".wpl")
    geographic = True
    flyable = True

    def write(self, obj: Any, request: ExportRequest) -> Written:
        mission, _cruise, deviation, notes = _mission_of(obj, request)
        return Written(_wpl_text(mission, request.origin), len(mission), deviation, tuple(notes))


def read_wpl(file: str | FsPath) -> list[dict[str, Any]]:
    """Read a ``QGC WPL 110`` file: one dict per item (index, current, frame, command, params,
    lat, lon, alt, autocontinue).

    The first item (index 0) is the home position; a line without 12 tab-separated fields
    raises :class:`~riskopt.errors.ValidationError`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.geometry import Straight
    >>> from riskopt.io import export
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> items = read_wpl(export(Straight([0, 0], [100, 0]), d / "m.waypoints",
    ...                         origin=(45.0, -75.0, 70.0)).path)
    >>> [(it["index"], it["command"]) for it in items]
    [(0, 16), (1, 22), (2, 16), (3, 21)]
    >>> items[0]["lat"], items[0]["alt"]
    (45.0, 70.0)
    """
    lines = FsPath(file).read_text(encoding="utf-8").splitlines()
    if not lines or lines[0].strip() != "QGC WPL 110":
        raise ValidationError("file", "must start with 'QGC WPL 110'", lines[:1])
    out = []
    for k, line in enumerate(lines[1:], start=2):
        parts = line.split("\t")
        if len(parts) != 12:
            raise ValidationError(f"line {k}", "must have 12 tab-separated fields", len(parts))
        out.append({"index": int(parts[0]), "current": int(parts[1]), "frame": int(parts[2]),
                    "command": int(parts[3]), "params": [float(v) for v in parts[4:8]],
                    "lat": float(parts[8]), "lon": float(parts[9]), "alt": float(parts[10]),
                    "autocontinue": int(parts[11])})
    return out


register_writer(WplWriter())
