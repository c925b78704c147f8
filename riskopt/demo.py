"""``riskopt demo``: every strategy and a short Pareto sweep on the paper's Fig. 10 problem.

Writes into one folder: the comparison table (``summary.json``), figures (terrain with every
strategy, the paper's Fig. 11 panels for Algorithm 2 against boundary following, the Pareto
front, the NLP's controls) and exports of the NLP's trajectory in every format.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any

from ._io import atomic_write
from .errors import ValidationError

__all__ = ["run_demo", "DEMO_ORIGIN"]

log = logging.getLogger(__name__)

#: illustrative geo-reference for the demo's exports (the Fig. 10 problem has none)
DEMO_ORIGIN = (45.4215, -75.6972, 70.0)

_FILES = ("summary.json", "terrain.png", "fig11.png", "pareto.png", "nlp-controls.png",
          "front.csv", "nlp.csv", "nlp.json", "nlp.plan", "nlp.waypoints", "nlp.geojson",
          "nlp.crazyflie.csv", "nlp.px4.csv", "safest.crazyflie.csv")


def run_demo(out: str | FsPath = "riskopt-demo", *, problem: Any = None, quick: bool = False,
             force: bool = False, progress: Callable[[int, int], None] | None = None,
             strategies: tuple[str, ...] = ("straight", "rectilinear", "paper", "boundary",
                                            "safest", "nlp"),
             sweep_points: int | None = None) -> dict[str, Any]:
    """Run the demo and return its summary (also written to ``out/summary.json``).

    Parameters
    ----------
    out : path-like
        Output folder; existing demo files raise unless ``force``.
    problem : Problem or path-like, optional
        Default: the paper's Fig. 10 overlap problem (built in, no file needed).
    quick : bool
        A shorter sweep.
    force : bool
        Replace existing files.
    progress : callable (done, total), optional
    strategies : tuple of str
    sweep_points : int, optional
        Weighted-sum points of the sweep (default 8, quick 4; 0 skips the sweep).
    """
    from .exports import export
    from .plot import plot_controls, plot_fig11, plot_pareto, plot_terrain
    from .problem import Problem, load_problem
    from .scenarios import builtin_problems
    from .strategies import run_strategy
    from .sweep import sweep

    t0 = time.perf_counter()
    folder = FsPath(out)
    existing = [str(folder / f) for f in _FILES if (folder / f).exists()]
    if existing and not force:
        raise ValidationError("out", "already holds demo files (pass --force to replace them)",
                              existing)
    if problem is None:
        prob = builtin_problems()["paper-fig10-overlap"]
    elif isinstance(problem, Problem):
        prob = problem
    else:
        prob = load_problem(problem)
    n_sweep = (4 if quick else 8) if sweep_points is None else int(sweep_points)
    total = len(strategies) + (1 if n_sweep else 0) + 1
    done = 0
    results = {}
    for name in strategies:
        log.info("demo: %s", name)
        kw: dict[str, Any] = {"cruise_speed": 8.0} if name != "nlp" else {}
        results[name] = run_strategy(prob, name, **kw)
        done += 1
        if progress:
            progress(done, total)
    front = None
    if n_sweep:
        front = sweep(prob, n=n_sweep, model="pointmass", n_budgets=max(1, n_sweep // 4))
        done += 1
        if progress:
            progress(done, total)
    folder.mkdir(parents=True, exist_ok=True)
    files: list[FsPath] = []

    def save(fig: Any, name: str) -> None:
        p = folder / name
        fig.savefig(p, dpi=110)
        files.append(p)

    save(plot_terrain(prob, {k: (r.trajectory if r.trajectory is not None else r.path)
                             for k, r in results.items()}), "terrain.png")
    if "paper" in results and "boundary" in results:
        save(plot_fig11(results["paper"], results["boundary"], prob.zones,
                        labels=("Algorithm 2 (paper)", "boundary following")), "fig11.png")
    if front is not None and front.points:
        save(plot_pareto(front), "pareto.png")
        files.append(front.to_csv(folder / "front.csv"))
    nlp = results.get("nlp")
    if nlp is not None and nlp.trajectory is not None:
        save(plot_controls(nlp.trajectory), "nlp-controls.png")
        for ext, fmt in ((".csv", "csv"), (".json", "json"), (".plan", "plan"),
                         (".waypoints", "wpl"), (".geojson", "geojson"),
                         (".crazyflie.csv", "crazyflie"), (".px4.csv", "px4")):
            rep = export(nlp.trajectory, folder / f"nlp{ext}", format=fmt, problem=prob,
                         origin=DEMO_ORIGIN)
            files.append(rep.path)
    safest = results.get("safest")
    if safest is not None and safest.smoothing is not None:
        files.append(export(safest.smoothing, folder / "safest.crazyflie.csv",
                            format="crazyflie").path)
    knee = front.knee() if front is not None else None
    summary = {
        "problem": prob.name,
        "vehicle": str(prob.vehicle),
        "per": prob.objective.per.value,
        "strategies": [r.summary() for r in results.values()],
        "front": [{"time": p.time, "risk": p.risk, "energy": p.energy,
                   "knee": "<- knee" if p is knee else ""} for p in front.points]
        if front is not None else [],
        "origin_for_exports": DEMO_ORIGIN,
    }
    summary["seconds"] = time.perf_counter() - t0
    summary["files"] = [str(f) for f in files] + [str(folder / "summary.json")]
    atomic_write(folder / "summary.json", json.dumps(summary, indent=2, default=str) + "\n")
    if progress:
        progress(total, total)
    return summary
