"""Figures of the issue-17 problems: altitude profile and space-time plot of two solutions each.

Run from the repository root (writes PNGs next to each problem's committed front)::

    OMP_NUM_THREADS=1 python examples/nlp3d/figures.py

For each problem the point-mass NLP (20 intervals, as the committed sweeps) is solved at risk
weight 0 (fastest) and at the largest weight of its sweep (``front.csv``); the classes of the
two solutions are logged, drawn, and written to ``figures.json`` (problem, risk weight,
class, status, time, risk, energy of each solve).
"""

from __future__ import annotations

import csv
import json
import logging
from pathlib import Path

import riskopt
from riskopt._io import atomic_write
from riskopt.plot import plot_altitude, plot_space_time, save_figure
from riskopt.trajopt.ocp import Planner

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
NAMES = ("storm-cell-drift", "bird-colony-ceiling", "prohibited-first-40s")
log = logging.getLogger("nlp3d.figures")


def main() -> None:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    rows = []
    for name in NAMES:
        prob = riskopt.load_problem(ROOT / "problems" / f"{name}.yaml")
        with open(HERE / name / "front.csv") as fh:
            w_max = max(float(r["risk_weight"]) for r in csv.DictReader(fh)
                        if r["risk_weight"] not in ("", "nan"))
        planner = Planner(prob, model="point-mass", nodes=20)
        fast = planner.solve(weights={"risk": 0.0})
        safe = planner.solve(weights={"risk": w_max})
        items = {"risk weight 0": fast, f"risk weight {w_max:.3g}": safe}   # + class
        for wr, res in ((0.0, fast), (w_max, safe)):
            log.info("%s: %s %s verify=%s", name, res.homotopy, res, res.report.ok)
            rows.append({"problem": name, "risk_weight": wr, "class": res.homotopy,
                         "status": res.status.value, "time": res.time, "risk": res.risk,
                         "energy": res.energy, "seed": res.seed, "verified": res.report.ok})
        save_figure(plot_altitude(items, prob), HERE / name / "altitude.png")
        save_figure(plot_space_time(items, prob), HERE / name / "space-time.png")
    atomic_write(HERE / "figures.json", json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
