"""Pareto sweep: exact risk against flight time on the paper's Fig. 10 overlap problem.

Weighted sums over a log-spaced grid of risk weights, then risk budgets (epsilon-constraint)
in the largest gaps; the front goes to CSV, JSON and PNG, and its knee is printed.  It asks
for the fast point-mass model (``model="pointmass"``; ``riskopt.sweep``'s default is the
quadrotor), and every printed line and file row says ``point-mass``.

Run: ``python examples/pareto_sweep.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import riskopt


def main(out: Path, *, quick: bool = False) -> dict:
    prob = riskopt.load_problem(Path(__file__).resolve().parents[1] / "problems"
                                / "paper-fig10-overlap.yaml")
    front = riskopt.sweep(prob, n=4 if quick else 12, model="pointmass",
                          n_budgets=1 if quick else 3, nodes=30 if quick else None)
    out.mkdir(parents=True, exist_ok=True)
    front.to_csv(out / "front.csv")
    front.to_json(out / "front.json")
    front.plot().savefig(out / "front.png", dpi=110)
    knee = front.knee()
    budget_of = {id(p): b for p, b in zip(front.all, front.budgets) if b == b}   # NaN: a weight
    for p in front.points:
        how = f"budget {budget_of[id(p)]:.4g}" if id(p) in budget_of else "weighted sum"
        mark = "  <- knee" if p is knee else ""
        print(f"{p.trajectory.model.kind.value}: time {p.time:7.2f} s   risk {p.risk:10.4g}   "
              f"energy {p.energy:8.0f} J   ({how}){mark}")
    return {"points": len(front.points), "knee": (knee.time, knee.risk),
            "budget_statuses": [p.status.value for p, b in zip(front.all, front.budgets)
                                if b == b]}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("sweep-out"))
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    main(a.out, quick=a.quick)
