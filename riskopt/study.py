"""The paper's Section VI study, reproducible: strategies compared on risk, time and battery.

The paper validates its strategies with SwarmLab Monte Carlo runs (its companion code, a
MATLAB GUI) and reports that curvilinear trajectories lower the risk at the cost of battery.
:func:`run` turns that into a quantified, deterministic study over the companion code's
configurations (REFERENCE §1):

* terrain 300 m square; 1, 3, 8 or 14 zones on its layout; radii fixed, random with overlaps,
  or random without overlaps; ``seeds`` random draws each (one for fixed radii, which have no
  randomness);
* routes: the companion runs' start and 40° heading (568 m), and corner to corner;
* strategies: straight (the companion's "rectilinear" run), best rectilinear (Theorem 4),
  Algorithm 2 (paper mode), boundary following, the safest path, and the NLP at three risk
  weights (point-mass model); geometric strategies are flown by the same vehicle, smoothed at
  the same cruise speed (8 m/s as in the companion runs);
* metrics per run: exact exposure (each zone's profile, linear in the study; Lemma 1's area
  for straight paths), the companion code's risk counter, flight time, length, energy
  (momentum theory), battery used (SwarmLab's model), detour factor, planning time, verified
  feasibility.

The vehicle is SwarmLab's quadcopter (``swarmlab-quad``) with its speed limit raised to
8.5 m/s: the companion runs flew at 8 m/s, above SwarmLab's own 5 m/s bound, because SwarmLab
never applied its velocity bounds (a defect its users report, REFERENCE §2).
"""

from __future__ import annotations

import csv
import io
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ._io import atomic_write
from .plot import plot_fig11, save_figure
from .report import report as flight_report
from .scenarios import companion_problem
from .strategies import run_strategy
from .sweep import default_risk_weights, sweep

__all__ = ["StudyConfig", "StudyResult", "run", "run_configuration", "PAPER_FIG11"]

log = logging.getLogger(__name__)

#: the companion code's plotted results (paper Fig. 11, REFERENCE §1)
PAPER_FIG11 = {"rectilinear": {"time": 71.0, "counter_risk": 255.0, "min_boundary": -48.0},
               "curvilinear": {"time": 129.0, "counter_risk": 222.0, "min_boundary": -16.0}}

STUDY_VEHICLE = {"preset": "swarmlab-quad", "max_speed": 8.5}


@dataclass(frozen=True)
class StudyConfig:
    """What the study runs.

    Attributes
    ----------
    blocks : tuple of int
        Companion sparsity settings: 1, 2, 3, 4 blocks give 1, 3, 8, 14 zones.
    radii : tuple of str
        ``fixed``, ``overlap``, ``no-overlap``.
    routes : tuple of str
        ``companion`` (its start and heading) and ``corner`` (corner to corner).
    seeds : int
        Random draws per random-radius configuration (fixed radii run once).
    base_seed : int
    strategies : tuple of str
        Geometric strategies (see :mod:`riskopt.strategies`).
    nlp_weights : tuple of float
        Risk weights of the NLP runs, as multiples of the break-even weight
        (:func:`riskopt.sweep.default_risk_weights`); empty to skip the NLP.
    nlp_model : str
    nlp_nodes : int or None
    cruise_speed : float
        m/s.
    sweep_configurations : int
        How many configurations (the first ones) also get a Pareto sweep.
    sweep_points : int
    """

    blocks: tuple[int, ...] = (1, 2, 3, 4)
    radii: tuple[str, ...] = ("fixed", "overlap", "no-overlap")
    routes: tuple[str, ...] = ("companion", "corner")
    seeds: int = 50
    base_seed: int = 2021
    strategies: tuple[str, ...] = ("straight", "rectilinear", "paper", "boundary", "safest")
    nlp_weights: tuple[float, ...] = (0.1, 1.0, 10.0)
    nlp_model: str = "pointmass"
    nlp_nodes: int | None = None
    cruise_speed: float = 8.0
    sweep_configurations: int = 1
    sweep_points: int = 8

    @classmethod
    def quick(cls) -> StudyConfig:
        """A small run (a few minutes): 3 and 14 zones, 2 seeds, the companion route."""
        return cls(blocks=(2, 4), radii=("fixed", "overlap"), routes=("companion",), seeds=2,
                   nlp_weights=(1.0,), sweep_configurations=0)

    def replace(self, **changes: Any) -> StudyConfig:
        return replace(self, **changes)

    def configurations(self) -> list[dict[str, Any]]:
        """Every (blocks, radii, route, seed) to run, in a fixed order."""
        out = []
        for b in self.blocks:
            for rmode in self.radii:
                n_seeds = 1 if rmode == "fixed" else self.seeds
                for route in self.routes:
                    for s in range(n_seeds):
                        out.append({"blocks": b, "radii": rmode, "route": route,
                                    "seed": self.base_seed + s})
        return out


def _true(v: Any) -> bool:
    """A boolean cell of a row, from the run itself or read back from runs.csv."""
    return v is True or (isinstance(v, str) and v.strip().lower() == "true")


def _reaches(row: dict[str, Any]) -> bool:
    """Whether a run reached the goal (``reaches_goal``; a row without it, an error row, did
    not)."""
    return _true(row.get("reaches_goal"))


def _problem(cfg: dict[str, Any]):
    return companion_problem(cfg["blocks"], cfg["radii"], seed=cfg["seed"], route=cfg["route"],
                             vehicle=STUDY_VEHICLE)


def run_configuration(cfg: dict[str, Any], study: StudyConfig) -> list[dict[str, Any]]:
    """Run every strategy on one configuration; one row per (configuration, strategy)."""
    prob = _problem(cfg)
    s, g = prob.endpoints()
    st_len = float(np.hypot(*(g - s)))
    rows = []
    runs: list[tuple[str, dict[str, Any]]] = [(name, {}) for name in study.strategies]
    if study.nlp_weights:
        w0 = float(default_risk_weights(prob, 3, span=1.0)[1])
        for k in study.nlp_weights:
            runs.append((f"nlp-w{k:g}", {"weights": {"risk": k * w0, "time": 1.0,
                                                     "energy": 0.0}}))
    for label, kw in runs:
        strategy = "nlp" if label.startswith("nlp") else label
        try:
            res = run_strategy(prob, strategy, cruise_speed=study.cruise_speed,
                               model=study.nlp_model, nodes=study.nlp_nodes, **kw)
            row = res.summary()
            row["strategy"] = label
            row["detour_factor"] = (res.length / st_len) if st_len > 0 else math.nan
        except Exception as exc:  # one failed run must not stop the study
            log.warning("study: %s on %s failed: %s", label, prob.name, exc)
            row = {"strategy": label, "status": f"error: {exc}", "verified": False}
        rows.append({"n_zones": len(prob.zones), **cfg, "problem": prob.name, **row})
    return rows


@dataclass(frozen=True)
class StudyResult:
    """All runs of a study, with the summary, the side-by-side with the paper, a figure and
    the flight report (HTML) of the Fig. 11 scenario (with the sweep's front when it was
    swept on that scenario)."""

    config: StudyConfig
    rows: list[dict[str, Any]]
    fig11: Any = field(default=None, repr=False)
    front: Any = field(default=None, repr=False)
    report: str | None = field(default=None, repr=False)

    _METRICS = ("risk", "counter_risk", "time", "battery_used", "length", "detour_factor",
                "planning_time")

    def to_csv(self) -> str:
        keys: list[str] = []
        for r in self.rows:
            for k in r:
                if k not in keys:
                    keys.append(k)
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        for r in self.rows:
            w.writerow({k: r.get(k) for k in keys})
        return buf.getvalue()

    def groups(self) -> dict[tuple, dict[str, list[dict[str, Any]]]]:
        out: dict[tuple, dict[str, list[dict[str, Any]]]] = {}
        for r in self.rows:
            key = (r["n_zones"], r["radii"], r["route"])
            out.setdefault(key, {}).setdefault(r["strategy"], []).append(r)
        return out

    def summary_markdown(self) -> str:
        """Median [interquartile range] per strategy and configuration, with how many runs
        reach the goal and each strategy's rank in its configuration (:meth:`ranking`)."""
        lines = ["| zones | radii | route | strategy | runs | risk (exact) | companion risk | "
                 "time s | battery % | detour | verified | reaches goal | rank |",
                 "|" + "---|" * 13]

        def stat(vals: list[float]) -> str:
            v = np.array([x for x in vals if x is not None and math.isfinite(x)], dtype=float)
            if not len(v):
                return "-"
            q1, med, q3 = np.percentile(v, [25, 50, 75])
            return f"{med:.4g} [{q1:.3g}, {q3:.3g}]" if len(v) > 1 else f"{med:.4g}"

        for key, by in self.groups().items():
            ranks = self.ranking(key)
            for strat, rs in by.items():
                ver = sum(bool(r.get("verified")) for r in rs)
                reach = sum(_reaches(r) for r in rs)
                rank = ranks.get(strat)
                lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {strat} | {len(rs)} | "
                             f"{stat([r.get('risk') for r in rs])} | "
                             f"{stat([r.get('counter_risk') for r in rs])} | "
                             f"{stat([r.get('time') for r in rs])} | "
                             f"{stat([r.get('battery_used') for r in rs])} | "
                             f"{stat([r.get('detour_factor') for r in rs])} | {ver}/{len(rs)} | "
                             f"{reach}/{len(rs)} | "
                             f"{rank if rank is not None else '- (misses the goal)'} |")
        return "\n".join(lines) + "\n"

    def ranking(self, key: tuple) -> dict[str, int]:
        """Strategy -> rank (1 = best) in the configuration ``key`` (``(n_zones, radii,
        route)``, as :meth:`groups`): by median exact risk, then median flight time, among the
        strategies whose every run reaches the goal and is verified.  A strategy with a run
        that misses the goal (e.g. the best rectilinear ray, which ends where it leaves the
        terrain) or fails verification is not ranked: its risk and time are not those of the
        flight asked for."""
        by = self.groups().get(key, {})

        def med(rs: list[dict[str, Any]], k: str) -> float:
            v = [float(r[k]) for r in rs if r.get(k) is not None and math.isfinite(float(r[k]))]
            return float(np.median(v)) if v else math.inf

        ok = [(med(rs, "risk"), med(rs, "time"), name) for name, rs in by.items()
              if rs and all(_reaches(r) and _true(r.get("verified")) for r in rs)]
        return {name: i + 1 for i, (_, _, name) in enumerate(sorted(ok))}

    def paper_markdown(self) -> str:
        """Side by side with the paper's Fig. 11 on the companion's 14-zone scenario."""
        rs = [r for r in self.rows if r["n_zones"] == 14 and r["radii"] == "fixed"
              and r["route"] == "companion"]
        if not rs:
            return "(the companion's 14-zone fixed scenario was not part of this run)\n"
        by = {r["strategy"]: r for r in rs}
        lines = ["| run | time s | companion risk | deepest inside zone, m | exact risk | "
                 "battery % | reaches goal |", "|---|---|---|---|---|---|---|"]
        for name, ref in PAPER_FIG11.items():
            lines.append(f"| paper's {name} (companion code, Fig. 11) | ~{ref['time']:g} | "
                         f"~{ref['counter_risk']:g} | ~{-ref['min_boundary']:g} | - | - | - |")
        label = {"straight": "riskopt straight (= the companion's rectilinear run)",
                 "rectilinear": "riskopt best rectilinear (Theorem 4)",
                 "paper": "riskopt Algorithm 2 (paper mode)",
                 "boundary": "riskopt boundary following", "safest": "riskopt safest path"}
        for name, r in by.items():
            depth = r.get("min_boundary_distance")
            depth_s = f"{max(0.0, -depth):.3g}" if depth is not None and math.isfinite(
                depth) else "-"

            def f(k: str, r: dict = r) -> str:
                v = r.get(k)
                return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"

            lines.append(f"| {label.get(name, 'riskopt ' + name)} | {f('time')} | "
                         f"{f('counter_risk')} | {depth_s} | {f('risk')} | {f('battery_used')} | "
                         f"{'yes' if _reaches(r) else 'NO'} |")
        return "\n".join(lines) + "\n"

    def write(self, folder: str | FsPath, *, overwrite: bool = False) -> list[FsPath]:
        """Write runs.csv, summary.md, paper.md, fig11.png, report.html (and the sweep front) to
        folder."""
        d = FsPath(folder)
        files = [atomic_write(d / "runs.csv", self.to_csv(), overwrite=overwrite),
                 atomic_write(d / "summary.md", self.summary_markdown(), overwrite=overwrite),
                 atomic_write(d / "paper.md", self.paper_markdown(), overwrite=overwrite)]
        if self.fig11 is not None:
            files.append(save_figure(self.fig11, d / "fig11.png", overwrite=overwrite))
        if self.report is not None:
            files.append(atomic_write(d / "report.html", self.report, overwrite=overwrite))
        if self.front is not None:
            files.append(self.front.to_csv(d / "front.csv", overwrite=overwrite))
            files.append(save_figure(self.front.plot(), d / "front.png", overwrite=overwrite))
        return files


def run(config: StudyConfig | None = None, *, executor: Any = None,
        progress: Callable[[int, int], None] | None = None) -> StudyResult:
    """Run the study (deterministic for a given configuration).

    Parameters
    ----------
    config : StudyConfig, optional
        Default: the full study (50 seeds).
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Configurations run in parallel, one task each.
    progress : callable (done, total), optional

    Returns
    -------
    StudyResult
    """
    study = config or StudyConfig()
    cfgs = study.configurations()
    rows: list[dict[str, Any]] = []
    if executor is None:
        for i, c in enumerate(cfgs):
            rows.extend(run_configuration(c, study))
            if progress:
                progress(i + 1, len(cfgs))
    else:
        futures = [executor.submit(run_configuration, c, study) for c in cfgs]
        for i, fut in enumerate(futures):
            rows.extend(fut.result())
            if progress:
                progress(i + 1, len(cfgs))
    fig, prob11, runs11 = _fig11(study)
    front = None
    if study.sweep_configurations and study.sweep_points:
        front = sweep(_problem(cfgs[0]) if cfgs else None, n=study.sweep_points,
                      model=study.nlp_model, nodes=study.nlp_nodes)
    # the front goes on the report's map only when it was swept on the same scenario
    same = front is not None and front.points and front.problem == prob11.name
    page = flight_report(prob11, runs11, front=front if same else None,
                         title=f"riskopt study: the Fig. 11 scenario ({prob11.name})")
    return StudyResult(study, rows, fig, front, page)


def _fig11(study: StudyConfig) -> tuple[Any, Any, dict[str, Any]]:
    """Fig. 11-like panels on the companion's 14-zone scenario: straight against Algorithm 2
    (the figure, the scenario, and the two runs)."""
    prob = _problem({"blocks": 4, "radii": "fixed", "route": "companion", "seed": 0})
    # verified, since the report's table shows it (the figure itself does not need it)
    a = run_strategy(prob, "straight", cruise_speed=study.cruise_speed)
    b = run_strategy(prob, "paper", cruise_speed=study.cruise_speed)
    return plot_fig11(a, b, prob.zones, labels=("straight (companion 'rectilinear')",
                                                "Algorithm 2 (paper mode)")), prob, {
        "straight": a, "paper": b}
