"""The airspace demo: one problem built on a published zone file, planned at two departure times.

``problems/airspace-riverside.json`` names ``problems/zones/riverside.json`` (ED-269 layout,
illustrative zones): an airfield wedding cake north of the route, a festival ground on the route
that is PROHIBITED (hard) on weekend evenings, and a marsh reserve south of it that needs
authorisation (a weighted risk).  :func:`run_airspace_demo` reads the problem once per departure
time (the zone schedules are evaluated at it, :func:`riskopt.load_zones`), plans it with the
``safest`` strategy (hard zones are obstacles, :mod:`riskopt.planners.hard`) and measures the
result exactly against the zones read.

The geometric planners take circle zones only: a polygon zone enters the *planner* as its
smallest enclosing circle (conservative: the planned path avoids more than the polygon, never
less), and the result is then measured -- exposure and the hard-zone check -- against the real
polygon.  Each row says so.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from .dynamics.hardzones import path_hard_zone_check
from .exposure import path_exposure
from .problem import Problem, problem_from_dict
from .strategies import run_strategy
from .zones import CircleZone, PolygonZone, ZoneSet

__all__ = ["AIRSPACE_PROBLEM", "DEMO_TIMES", "planning_circles", "run_airspace_demo"]

log = logging.getLogger(__name__)

#: the shipped problem whose zones come from a published-style zone file
AIRSPACE_PROBLEM = Path(__file__).resolve().parents[1] / "problems" / "airspace-riverside.json"
#: the two departures of the demo: a Saturday afternoon (festival ground open) and evening
DEMO_TIMES = ("2026-06-20T14:00Z", "2026-06-20T19:00Z")


def planning_circles(zones: ZoneSet) -> tuple[ZoneSet, list[str]]:
    """The zones with each polygon replaced by its smallest enclosing circle (same attributes,
    uniform profile) for the circle-only planners, and the identifiers replaced."""
    import shapely

    out, replaced = [], []
    for z in zones.zones:
        if isinstance(z, PolygonZone):
            c = shapely.minimum_bounding_circle(z.polygon).centroid
            r = float(shapely.minimum_bounding_radius(z.polygon)) * (1 + 1e-9) + 1e-6
            out.append(CircleZone([c.x, c.y], r, z.weight, "uniform", floor=z.floor,
                                  ceiling=z.ceiling, hard=z.hard, active=z.active,
                                  identifier=z.identifier, name=z.name,
                                  restriction=z.restriction))
            replaced.append(z.identifier or z.name or "polygon")
        else:
            out.append(z)
    return ZoneSet(out), replaced


def _problem_at(path: Path, departure: str) -> Problem:
    data = json.loads(path.read_text(encoding="utf-8"))
    data["departure"] = departure
    return problem_from_dict(data, base=path.parent)


def run_airspace_demo(problem: str | Path | None = None, *, times: Any = DEMO_TIMES,
                      fly: bool = True, strategy: str = "safest") -> dict[str, Any]:
    """Plan the airspace problem at each departure time; one row per time.

    Parameters
    ----------
    problem : path, optional
        A JSON problem file naming zone files (default :data:`AIRSPACE_PROBLEM`).
    times : sequence of ISO 8601 date-times with a time zone
    fly : bool
        Smooth the path into a flown, verified trajectory (about 45 s per time on one core);
        False measures the geometric path only.
    strategy : str
        A geometric strategy (default ``safest``).

    Returns
    -------
    dict
        ``problem``, ``rows`` (departure, zones read and the hard ones, status, the path's
        length, the flight time, the path's exact risk over the real soft zones in the flight's
        band -- each zone's profile per distance --, whether it clears every hard zone, the
        zones it enters) and ``notes``.
    """
    path = Path(problem) if problem is not None else AIRSPACE_PROBLEM
    rows, notes = [], []
    for when in times:
        prob = _problem_at(path, when)
        circles, replaced = planning_circles(prob.zones)
        if replaced:
            note = (f"polygon zone(s) {', '.join(replaced)} planned as their enclosing circle "
                    "(the geometric planners take circles); measured as polygons")
            if note not in notes:
                notes.append(note)
        res = run_strategy(prob.replace(zones=circles), strategy, fly_path=fly)
        s = res.summary()
        pts = res.path.sample(1.0)
        band = prob.band
        soft = prob.zones.subset([i for i in prob.zones.soft_ids
                                  if prob.zones.floors[i] < band.max
                                  and prob.zones.ceilings[i] > band.min])
        check = path_hard_zone_check(res.path, prob.zones, altitude=prob.altitude)
        entered = sorted({prob.zones.zones[j].identifier or str(j)
                          for j in in_band_ids(prob.zones, band, pts)})
        rows.append({"departure": when, "zones": len(prob.zones),
                     "hard": [z.identifier for z in prob.zones.zones if z.hard],
                     "strategy": strategy, "status": s.get("status"),
                     "length": float(res.path.length), "time": s.get("time"),
                     "risk": float(path_exposure(pts, soft, metric="profile").total),
                     "hard_zones_clear": bool(check.ok), "enters": entered,
                     "verified": s.get("verified")})
        log.info("airspace demo %s: %s", when, rows[-1])
    return {"problem": str(path), "rows": rows, "notes": notes}


def in_band_ids(zones: ZoneSet, band: Any, points: Any) -> list[int]:
    """Indices of the zones whose band holds the flight and whose interior a point enters."""
    inside = zones.contains(points).any(axis=0)
    return [i for i, z in enumerate(zones.zones)
            if inside[i] and z.floor < band.max and z.ceiling > band.min]
