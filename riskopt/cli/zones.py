"""``riskopt zones``: read a published zone file and list what was read (identifier, kind, band,
restriction, hard, active?) and what was dropped, and why."""

from __future__ import annotations

import argparse
import json
import math

from ..airspace import FORMATS, load_zones
from ._common import EXIT_OK, Command, _out, print_table

__all__ = ["COMMAND"]


def _origin(text: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be LAT,LON[,ALT] in degrees and metres AMSL, "
                                         f"got {text!r}") from None
    if len(vals) not in (2, 3):
        raise argparse.ArgumentTypeError(f"must be LAT,LON[,ALT], got {text!r}")
    return vals


def _band(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be LOW,HIGH in metres above the origin's "
                                         f"ground, got {text!r}") from None
    return lo, hi


def _zones_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="a zone file: " + ", ".join(FORMATS))
    p.add_argument("--origin", type=_origin, required=True, metavar="LAT,LON[,ALT]",
                   help="the local frame's origin; ALT is the ground elevation in metres AMSL "
                        "(default 0): AMSL limits are made heights above it (flat ground)")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="the file's format (default: guessed from its content)")
    p.add_argument("--at", default=None, metavar="TIME[/TIME]",
                   help="evaluate the schedules at this UTC instant or window, ISO 8601 with a "
                        "time zone, e.g. 2026-06-20T18:00Z or 2026-06-20T16:00Z/2026-06-20T20:00Z "
                        "(default: not evaluated, every zone kept)")
    p.add_argument("--band", type=_band, default=None, metavar="LOW,HIGH",
                   help="drop zones whose band misses this altitude band (metres above ground)")
    p.add_argument("--json", action="store_true", help="print the import report as JSON")
    p.epilog = ("examples:\n"
                "  riskopt zones problems/zones/riverside.json --origin 46.95,7.45,540\n"
                "  riskopt zones fence.plan --origin 47.0,8.0 --at 2026-06-20T18:00Z --json\n\n"
                "Heights are metres above the origin's ground (flat ground): AGL limits as "
                "published,\nAMSL limits minus ALT, flight levels on the standard atmosphere. "
                "Exit code 2 names the\nfile, the feature and the field of bad input.")


def _height(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:g}"


def _zones(args: argparse.Namespace) -> int:
    at = args.at
    if at is not None and "/" in at:
        at = tuple(at.split("/", 1))
    zs = load_zones(args.file, format=args.format, origin=args.origin, at=at, band=args.band)
    rep = zs.import_report
    if args.json:
        _out(json.dumps(rep.to_dict(), indent=2))
        return EXIT_OK
    rows = [{"i": z.index, "id": z.identifier or "-", "name": z.name or "-", "kind": z.kind,
             "floor": _height(z.floor), "ceiling": _height(z.ceiling),
             "restriction": z.restriction or "-", "hard": "yes" if z.hard else "no",
             "weight": "-" if z.hard else z.weight, "active": z.active,
             "schedule": z.schedule} for z in rep.zones]
    when = "" if rep.at is None else (f" at {rep.at[0]}" if rep.at[0] == rep.at[1]
                                      else f" from {rep.at[0]} to {rep.at[1]}")
    _out(f"{rep.file} ({rep.format}): {len(rep.zones)} zone(s) from {rep.features} "
         f"feature(s){when}, origin {rep.origin[0]:g}, {rep.origin[1]:g}, ground "
         f"{rep.origin[2]:g} m AMSL")
    if rows:
        print_table(rows, [("i", "#"), ("id", "identifier"), ("name", "name"), ("kind", "kind"),
                           ("floor", "floor m"), ("ceiling", "ceiling m"),
                           ("restriction", "restriction"), ("hard", "hard"),
                           ("weight", "weight"), ("active", "active?"),
                           ("schedule", "schedule")])
    for line in rep.lines()[1:]:
        _out(line.strip())
    return EXIT_OK


COMMAND = Command("zones", "read a published zone file (ED-269, ED-318, OpenAIP, QGC, KML, "
                  "GeoJSON) and list its zones and what was dropped", _zones_args, _zones)
