"""Quickstart: load a problem, compare the paper's strategies, fly the safest one, export it.

Run: ``python examples/quickstart.py [--out DIR]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import riskopt


def main(out: Path) -> dict:
    prob = riskopt.load_problem(Path(__file__).resolve().parents[1] / "problems"
                                / "paper-fig10-overlap.yaml")
    s, g = prob.endpoints()

    # the straight line: Lemma 1's area (eq. 5) and the line integral of the linear density
    line = riskopt.Straight(s, g)
    area = riskopt.path_exposure(line, prob.zones, metric="segment").total
    linear = riskopt.path_exposure(line, prob.zones, metric="linear").total
    print(f"straight line: segment area {area:.1f} m², linear integral {linear:.1f} m²")

    # Theorem 4: the best straight exit from S on the side x = x_max, certified
    ray = riskopt.best_ray(prob.zones, prob.terrain, s)
    print(f"best ray exits at {ray.exit.round(2).tolist()} with exposure {ray.exposure:.3g} "
          f"(gap {ray.gap:.1e})")

    # Algorithm 2 and the shortest zero-risk path (clearance 3 m)
    paper = riskopt.bug_path(prob.zones, s, g, mode="paper", clearance=3.0)
    safest = riskopt.safest_path(prob.zones, s, g, clearance=3.0)
    for name, res in (("Algorithm 2", paper), ("safest", safest)):
        print(f"{name}: length {res.length:.1f} m, exposure {res.exposure:.1f} ({res.status})")

    # fly the safest path: smooth within its clearance, verify, measure exactly
    flown = riskopt.smooth(safest.path, prob.vehicle, corridor=3.0, v_max=8.0,
                           altitude=prob.altitude)
    traj = flown.trajectory
    report = traj.verify(reset=True)
    risk = traj.exposure(prob.zones).total
    print(f"flown: {traj.duration:.1f} s, exact risk {risk:g}, energy {traj.energy():.0f} J, "
          f"verified {report.ok}")

    out.mkdir(parents=True, exist_ok=True)
    plan = riskopt.export(traj, out / "safest.plan", problem=prob, origin=(45.42, -75.69, 70))
    cf = riskopt.export(flown, out / "safest.crazyflie.csv", format="crazyflie")
    print(f"wrote {plan.path} ({plan.items} items) and {cf.path} ({cf.items} pieces, "
          f"fit error {cf.max_deviation:.1e} m)")

    # a figure: the zones shaded by density, the paths planned and the trajectory flown
    fig = riskopt.plot.plot_terrain(prob, {"Algorithm 2": paper.path, "safest": safest.path,
                                           "flown": traj})
    png = riskopt.plot.save_figure(fig, out / "terrain.png")
    print(f"wrote {png}")
    return {"area": area, "linear": linear, "ray": ray.exposure, "safest_risk": risk,
            "verified": report.ok, "fit_error": cf.max_deviation,
            "files": [plan.path, cf.path, png]}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("quickstart-out"))
    main(ap.parse_args().out)
