"""Run a Pareto sweep on a Dask cluster (here a LocalCluster with 2 worker processes).

The same ``executor=`` argument takes any ``concurrent.futures.Executor`` or a
``dask.distributed.Client`` connected to a real cluster (``Client("tcp://scheduler:8786")``);
the weights are split into chunks that each warm-start along their own run, then the risk
budgets (epsilon-constraint solves in the front's largest risk gaps), whose chunks start from
the weighted-sum solutions.

Run: ``python examples/dask_sweep.py [--quick]`` (needs ``pip install 'riskopt[dask]'``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import riskopt


def main(out: Path, *, quick: bool = False) -> dict:
    from dask.distributed import Client, LocalCluster

    prob = riskopt.load_problem(Path(__file__).resolve().parents[1] / "problems"
                                / "paper-fig8-detour.yaml")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        front = riskopt.sweep(prob, n=4 if quick else 10, model="pointmass", executor=client,
                              n_budgets=1 if quick else 3, nodes=30 if quick else None,
                              progress=lambda done, total: print(f"  {done}/{total} solves"))
    out.mkdir(parents=True, exist_ok=True)
    front.to_csv(out / "dask-front.csv")
    print(f"{len(front.points)} point-mass points on the front (model='pointmass', the fast "
          f"explorer; the default is the quadrotor) from {front.stats['solves']} solves "
          f"on {front.stats['executor']}")
    for p, b in zip(front.all, front.budgets):
        if b == b:       # a budget solve (NaN for weighted sums)
            print(f"budget {b:10.4g}: time {p.time:7.2f} s, risk {p.risk:10.4g} ({p.status.value})")
    return {"points": len(front.points), "front": [(p.time, p.risk) for p in front.points],
            "budgets": [(b, p.risk, p.status.value) for p, b in zip(front.all, front.budgets)
                        if b == b]}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("dask-out"))
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    main(a.out, quick=a.quick)
