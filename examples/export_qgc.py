"""Export a planned trajectory to QGroundControl (.plan and QGC WPL 110) and check the files.

The delivery corridor problem carries its own geo-reference (``origin``); the waypoint
polyline stays within the stated deviation of the trajectory and keeps its zero risk.

Run: ``python examples/export_qgc.py [--out DIR]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import riskopt
from riskopt.exports import read_plan, read_wpl
from riskopt.geo import geodetic_to_enu


def main(out: Path) -> dict:
    prob = riskopt.load_problem(Path(__file__).resolve().parents[1] / "problems"
                                / "paper-fig8-detour.yaml")
    prob = prob.replace(origin=riskopt.Origin(47.3769, 8.5417, 408.0))   # Zurich, illustrative
    s, g = prob.endpoints()
    safest = riskopt.safest_path(prob.zones, s, g, clearance=2.0)
    traj = riskopt.smooth(safest.path, prob.vehicle, corridor=2.0, v_max=8.0,
                          altitude=prob.altitude).trajectory
    out.mkdir(parents=True, exist_ok=True)
    plan = riskopt.export(traj, out / "detour.plan", problem=prob, max_deviation=0.5)
    wpl = riskopt.export(traj, out / "detour.waypoints", problem=prob, max_deviation=0.5)
    # read_plan checks the layout QGroundControl expects (fileType, mission, geoFence, ...)
    mission = read_plan(plan.path)["mission"]
    commands = [it["command"] for it in mission["items"]]     # 22 takeoff, 16 waypoint,
    items = read_wpl(wpl.path)                                 # 178 change speed, 21 land
    nav = [it for it in items[1:] if it["command"] == 16]
    enu = geodetic_to_enu([[it["lat"], it["lon"], prob.origin.alt] for it in nav], prob.origin)
    risk = riskopt.path_exposure(enu[:, :2], prob.zones).total
    print(f"{plan.path}: {len(mission['items'])} items (commands {sorted(set(commands))}), "
          f"polyline within {plan.max_deviation} m, home {mission['plannedHomePosition']}")
    print(f"{wpl.path}: {len(items)} lines of 12 fields; waypoint polyline risk {risk:g}")
    return {"plan_items": len(mission["items"]), "wpl_items": len(items), "risk": risk,
            "commands": commands, "home": mission["plannedHomePosition"],
            "deviation": plan.max_deviation}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("qgc-out"))
    main(ap.parse_args().out)
