"""``riskopt demo``: every strategy and a short Pareto sweep on the paper's Fig. 10 problem.

The NLP and the sweep run on the quadrotor (``--quick``: on the point mass, and it says so).

Writes into one folder: the comparison table (``summary.json``), figures (terrain with every
strategy, the paper's Fig. 11 panels for Algorithm 2 against boundary following, the Pareto
front, the NLP's controls), exports of the NLP's trajectory in every format, and the
interactive flight report (``report.html``, :func:`riskopt.report.report`).
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any

from ._io import atomic_write, check_outputs, staged
from .errors import ExportError
from .io import export
from .pareto import _model_of
from .plot import plot_controls, plot_fig11, plot_pareto, plot_terrain, save_figure
from .problem import Problem, load_problem
from .report import report as flight_report
from .scenarios import builtin_problems
from .strategies import run_strategy
from .sweep import sweep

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
             sweep_points: int | None = None, model: str | None = None,
             sweep_model: str | None = None, nodes: int | None = None,
             report: bool = True) -> dict[str, Any]:
    """Run the demo and return its summary (also written to ``out/summary.json``).

    The files are written all or nothing (a staging folder renamed into place): a failure
    leaves ``out`` as it was.

    Parameters
    ----------
    out : path-like
        Output folder; existing demo files raise unless ``force``.
    problem : Problem or path-like, optional
        Default: the paper's Fig. 10 overlap problem (built in, no file needed).
    quick : bool
        A short run on the **point-mass** model (the fast explorer; not quadrotor-flyable):
        the NLP with 30 intervals and a 3-point sweep without risk budgets.  Every table and
        file says ``point-mass``; the flyable exports are the trajectory's quadrotor lift when
        it passes verify, else not written (``not_written``).
    force : bool
        Replace existing files.
    progress : callable (done, total), optional
    strategies : tuple of str
    sweep_points : int, optional
        Weighted-sum points of the sweep (default 8, quick 3; 0 skips the sweep).
    model : {"quadrotor", "pointmass"}, optional
        Model of the ``nlp`` strategy (default quadrotor, quick pointmass).
    sweep_model : {"quadrotor", "pointmass"}, optional
        Model of the sweep.  Default ``pointmass``, labelled as such in the table, the front's
        files and the report: an 8-point quadrotor sweep of the demo problem takes minutes on
        two cores today (issue 14 tracks making it fast), and the demo is meant to finish in
        well under a minute.  ``riskopt.sweep`` itself defaults to the quadrotor.
    nodes : int, optional
        NLP intervals of the ``nlp`` strategy and the sweep (default: the planner's, quick 30).
    report : bool
        Also write ``report.html``, the interactive flight report (every strategy, the front,
        the NLP's exports geo-referenced at the exports' origin).

    Returns
    -------
    dict
        ``problem``, ``vehicle``, ``per``, ``nlp_model`` and ``sweep_model`` (the models of
        the ``nlp`` strategy and the sweep, ``"quadrotor"`` or ``"pointmass"``),
        ``strategies`` (one :meth:`~riskopt.strategies.StrategyResult.summary` each, with its
        ``model``), ``front`` (model, time, risk, energy, knee), ``files``, ``not_written``
        (file -> reason: a point-mass NLP's flyable exports whose quadrotor lift fails
        verify), ``seconds``.
    """
    t0 = time.perf_counter()
    folder = FsPath(out)
    check_outputs([folder / f for f in _FILES + (("report.html",) if report else ())],
                  overwrite=force, field="out")
    if problem is None:
        prob = builtin_problems()["paper-fig10-overlap"]
    elif isinstance(problem, Problem):
        prob = problem
    else:
        prob = load_problem(problem)
    nlp_model = model or ("pointmass" if quick else "quadrotor")
    nlp_nodes = nodes if nodes is not None else (30 if quick else None)
    n_sweep = (3 if quick else 8) if sweep_points is None else int(sweep_points)
    n_budgets = 0 if quick else max(1, n_sweep // 4)
    total = len(strategies) + (1 if n_sweep else 0) + 1
    done = 0
    results = {}
    for name in strategies:
        log.info("demo: %s", name)
        kw: dict[str, Any] = ({"model": nlp_model, "nodes": nlp_nodes} if name == "nlp"
                              else {"cruise_speed": 8.0})
        results[name] = run_strategy(prob, name, **kw)
        done += 1
        if progress:
            progress(done, total)
    front = None
    sweep_model = sweep_model or "pointmass"
    if n_sweep:
        front = sweep(prob, n=n_sweep, model=sweep_model,
                      nodes=nlp_nodes if nlp_model == sweep_model else None, n_budgets=n_budgets)
        done += 1
        if progress:
            progress(done, total)
    origin = prob.origin if getattr(prob, "origin", None) is not None else DEMO_ORIGIN
    names: list[str] = []
    skipped: dict[str, str] = {}
    with staged(folder) as stage:

        def save(fig: Any, name: str) -> None:
            save_figure(fig, stage / name)
            names.append(name)

        save(plot_terrain(prob, {k: (r.trajectory if r.trajectory is not None else r.path)
                                 for k, r in results.items()}), "terrain.png")
        if "paper" in results and "boundary" in results:
            save(plot_fig11(results["paper"], results["boundary"], prob.zones,
                            labels=("Algorithm 2 (paper)", "boundary following"),
                            per=prob.objective.per.value), "fig11.png")
        if front is not None and front.points:
            save(plot_pareto(front), "pareto.png")
            names.append(front.to_csv(stage / "front.csv").name)
        nlp = results.get("nlp")
        if nlp is not None and nlp.trajectory is not None:
            save(plot_controls(nlp.trajectory), "nlp-controls.png")
            for ext, fmt in ((".csv", "csv"), (".json", "json"), (".plan", "plan"),
                             (".waypoints", "wpl"), (".geojson", "geojson"),
                             (".crazyflie.csv", "crazyflie"), (".px4.csv", "px4")):
                try:       # a point-mass NLP reaches the flyable formats lifted and verified
                    rep = export(nlp.trajectory, stage / f"nlp{ext}", format=fmt,
                                 problem=prob, origin=origin, lift=True)
                except ExportError as exc:
                    log.info("demo: nlp%s not written: %s", ext, exc)   # in not_written
                    skipped[f"nlp{ext}"] = str(exc)
                    continue
                names.append(rep.path.name)
        safest = results.get("safest")
        if safest is not None and safest.smoothing is not None:
            names.append(export(safest.smoothing, stage / "safest.crazyflie.csv",
                                format="crazyflie").path.name)
        knee = front.knee() if front is not None else None
        summary = {
            "problem": prob.name,
            "vehicle": str(prob.vehicle),
            "per": prob.objective.per.value,
            "nlp_model": nlp_model,
            "sweep_model": sweep_model if front is not None else None,
            "strategies": [r.summary() for r in results.values()],
            "front": [{"model": _model_of(p), "time": p.time, "risk": p.risk,
                       "energy": p.energy, "knee": "<- knee" if p is knee else ""}
                      for p in front.points]
            if front is not None else [],
            "origin_for_exports": list(origin) if not hasattr(origin, "lat")
            else [origin.lat, origin.lon, origin.alt],
        }
        if report:
            flight_report(prob, results, front=front, out=stage / "report.html", origin=origin,
                          problem_file=None if isinstance(problem, (Problem, type(None)))
                          else problem)
            names.append("report.html")
        summary["not_written"] = skipped
        summary["seconds"] = time.perf_counter() - t0
        summary["files"] = [str(folder / n) for n in names] + [str(folder / "summary.json")]
        atomic_write(stage / "summary.json", json.dumps(summary, indent=2, default=str) + "\n")
    if progress:
        progress(total, total)
    return summary
