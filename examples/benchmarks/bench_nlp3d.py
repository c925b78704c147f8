"""Cost of the NLP's new dimensions (altitude band, hard zones, time windows, motion) against
the planar case on the same route.

Run from the repository root::

    OMP_NUM_THREADS=1 python examples/benchmarks/bench_nlp3d.py

writes ``examples/benchmarks/bench_nlp3d.txt``.  One route (600 m, rpg-quad, point-mass NLP
with 20 intervals, seed ``safest``), one 120 m zone across it and two soft zones beside it, in
five variants: planar (all soft, level flight: the structured planar NLP), band (the same
with altitude freedom 20-120 m), hard (the middle zone hard), hard + window (prohibited for
the first 40 s), hard + moving (drifting 12 m/s, growing).  Each variant is built and solved
``REPEATS`` times in this process, interleaved; medians are reported with the ratio to the
planar variant's, and the machine's load (``os.getloadavg``) before and after.
"""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

from riskopt.problem import Problem
from riskopt.trajopt.ocp import Planner
from riskopt.zones import CircleZone

REPEATS = 3
OUT = Path(__file__).with_name("bench_nlp3d.txt")


def variants() -> dict[str, Problem]:
    side = [CircleZone([300, 175], 60, 1.0), CircleZone([300, -190], 80, 1.0)]

    def prob(mid, altitude=40):
        return Problem("bench", [mid, *side], start=[0, 0], goal=[600, 0], altitude=altitude,
                       vehicle="rpg-quad")

    return {
        "planar": prob(CircleZone([300, 0], 120, 1.0)),
        "band 20-120 m": prob(CircleZone([300, 0], 120, 1.0), {"min": 20, "max": 120}),
        "hard": prob(CircleZone([300, 0], 120, hard=True)),
        "hard + window": prob(CircleZone([300, 0], 120, hard=True, active=[[0, 40]])),
        "hard + moving": prob(CircleZone([300, -380], 120, hard=True, velocity=(0, 12),
                                         growth=0.5)),
    }


def one(p: Problem) -> dict:
    t0 = time.perf_counter()
    res = Planner(p, model="point-mass", nodes=20).solve(weights={"risk": 0.05},
                                                         seeds="safest")
    wall = time.perf_counter() - t0
    it = max(res.stats.iterations, 1)
    return {"wall": wall, "build": res.stats.build_time, "iters": res.stats.iterations,
            "ms_iter": 1e3 * res.stats.solve_time / it, "status": res.status.value,
            "class": res.homotopy}


def main() -> None:
    load0 = os.getloadavg()
    vs = variants()
    runs: dict[str, list] = {k: [] for k in vs}
    for _ in range(REPEATS):
        for k, p in vs.items():
            runs[k].append(one(p))
    load1 = os.getloadavg()
    base = {m: statistics.median(r[m] for r in runs["planar"]) for m in ("wall", "ms_iter")}
    lines = [f"bench_nlp3d: {REPEATS} interleaved repeats, medians; load average before "
             f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, after {load1[0]:.2f} {load1[1]:.2f} "
             f"{load1[2]:.2f} (2 cores shared)",
             f"{'variant':16s} {'wall s':>8s} {'x planar':>8s} {'build s':>8s} {'iters':>6s} "
             f"{'ms/iter':>8s} {'x planar':>8s}  status / class"]
    for k, rs in runs.items():
        med = {m: statistics.median(r[m] for r in rs) for m in ("wall", "build", "iters",
                                                                "ms_iter")}
        lines.append(f"{k:16s} {med['wall']:8.2f} {med['wall'] / base['wall']:8.2f} "
                     f"{med['build']:8.2f} {med['iters']:6.0f} {med['ms_iter']:8.2f} "
                     f"{med['ms_iter'] / base['ms_iter']:8.2f}  {rs[-1]['status']} / "
                     f"{rs[-1]['class']}")
    text = "\n".join(lines) + "\n"
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
