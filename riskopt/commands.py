"""The ``riskopt`` commands that plan: ``solve``, ``sweep``, ``demo`` and ``study``.

Registered into :mod:`riskopt.cli` on import.  Output files are never silently overwritten:
an existing file stops the command with exit code 2 unless ``--force`` is given.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from .cli import EXIT_FALLBACK, EXIT_OK, _out, command
from .errors import ValidationError

STRATEGIES = ("nlp", "paper", "boundary", "safest", "rectilinear", "straight")
EXPORTS = ("csv", "json", "plan", "wpl", "geojson", "crazyflie", "px4")
_EXT = {"csv": ".csv", "json": ".json", "plan": ".plan", "wpl": ".waypoints",
        "geojson": ".geojson", "crazyflie": ".crazyflie.csv", "px4": ".px4.csv"}


class Progress:
    """A one-line progress bar on stderr, silent when stderr is not a terminal."""

    def __init__(self, label: str, *, enabled: bool | None = None):
        self.label = label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.t0 = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        width = 30
        frac = done / max(total, 1)
        bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
        sys.stderr.write(f"\r{self.label} [{bar}] {done}/{total} "
                         f"{time.perf_counter() - self.t0:.0f}s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _add_parallel_args(p: argparse.ArgumentParser) -> None:
    """--workers / --scheduler, --force and --json, shared by the long-running commands."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, default=None, help="process pool size")
    group.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="a Dask scheduler address (needs riskopt[dask])")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")


@contextlib.contextmanager
def _executor(args: argparse.Namespace, *, pool: bool = True):
    """A Dask Client for --scheduler, a process pool for --workers (if ``pool``), else None."""
    if args.scheduler:
        try:
            from dask.distributed import Client
        except ImportError as exc:
            from .errors import MissingDependencyError

            raise MissingDependencyError("dask[distributed]", "--scheduler", "dask") from exc
        with Client(args.scheduler) as client:
            yield client
    elif pool and args.workers:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=args.workers) as ex:
            yield ex
    else:
        yield None


def _check_outputs(paths: list[Path], force: bool) -> None:
    existing = [str(p) for p in paths if p.exists()]
    if existing and not force:
        raise ValidationError("--out", "would overwrite existing files (pass --force to "
                              "replace them)", existing)


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.{digits - 1}e}"
        return f"{v:.{digits}g}"
    return str(v)


def print_table(rows: list[dict[str, Any]], columns: list[tuple[str, str]]) -> None:
    """Print rows as an aligned text table; ``columns`` are (key, header) pairs."""
    cells = [[h for _, h in columns]] + [[_fmt(r.get(k)) for k, _ in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    for j, row in enumerate(cells):
        _out("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in
                       enumerate(zip(row, widths))))
        if j == 0:
            _out("  ".join("-" * w for w in widths))


SUMMARY_COLUMNS = [("strategy", "strategy"), ("risk", "risk (exact)"), ("time", "time s"),
                   ("length", "length m"), ("energy", "energy J"),
                   ("battery_used", "battery %"), ("counter_risk", "companion risk"),
                   ("verified", "verified"), ("status", "status")]


def _bad_status(status: str, verified: bool) -> bool:
    s = status.lower()
    return (not verified) or "fallback" in s or "failed" in s


# ----------------------------------------------------------------------------- solve


def _solve_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", metavar="PROBLEM", help="a problem file")
    p.add_argument("--strategy", choices=STRATEGIES, default="nlp",
                   help="nlp (default): the CasADi NLP; paper: Algorithm 2; boundary: zero-risk "
                        "boundary following; safest: shortest zero-risk path; rectilinear: "
                        "Theorem 4 / Corollary 3; straight: the line ST")
    p.add_argument("--model", choices=("quadrotor", "pointmass"), default="quadrotor",
                   help="vehicle model of the NLP (geometric strategies are smoothed for the "
                        "problem's vehicle)")
    p.add_argument("--cruise-speed", type=float, default=None, metavar="M/S",
                   help="speed bound when flying a geometric path (default: the vehicle's)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="folder for exports and figures")
    p.add_argument("--export", default="", metavar="FORMATS",
                   help="comma-separated: " + ",".join(EXPORTS))
    p.add_argument("--origin", default=None, metavar="LAT,LON,ALT",
                   help="geo-reference of the local frame for plan, wpl and geojson (default: "
                        "the problem's origin)")
    p.add_argument("--plot", action="store_true", help="write figures (PNG) into --out")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")


def _parse_origin(text: str | None) -> Any:
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) not in (2, 3):
        raise ValidationError("--origin", "must be LAT,LON or LAT,LON,ALT (degrees, metres)",
                              text)
    from .problem import Origin

    return Origin(*vals)


@command("solve", "plan one problem with one strategy, print its exact metrics, export and "
         "plot it")(_solve_args)
def _solve(args: argparse.Namespace) -> int:
    from .problem import load_problem
    from .strategies import run_strategy

    prob = load_problem(args.problem)
    origin = _parse_origin(args.origin)
    if origin is not None:
        prob = prob.replace(origin=origin)
    formats = [f.strip() for f in args.export.split(",") if f.strip()]
    for f in formats:
        if f not in EXPORTS:
            raise ValidationError("--export", "must list formats among " + ", ".join(EXPORTS), f)
    if (formats or args.plot) and args.out is None:
        raise ValidationError("--out", "is required with --export or --plot", None)
    stem = f"{prob.name}-{args.strategy}"
    outputs = [args.out / f"{stem}{_EXT[f]}" for f in formats]
    if args.plot:
        outputs += [args.out / f"{stem}-{k}.png" for k in ("terrain", "risk", "controls")]
    _check_outputs(outputs, args.force)
    res = run_strategy(prob, args.strategy, model=args.model, cruise_speed=args.cruise_speed)
    written = _write_outputs(res, prob, args.out, stem, formats, args.plot)
    summary = {"problem": prob.name, **res.summary(), "files": [str(p) for p in written]}
    if args.json:
        _out(json.dumps(summary, indent=2))
    else:
        print_table([summary], SUMMARY_COLUMNS)
        for p in written:
            _out(f"wrote {p}")
    return EXIT_FALLBACK if _bad_status(res.status, res.verified) else EXIT_OK


def _write_outputs(res: Any, prob: Any, out: Path | None, stem: str, formats: list[str],
                   plot: bool) -> list[Path]:
    from .exports import export

    written: list[Path] = []
    target = res.trajectory if res.trajectory is not None else res.path
    for f in formats:
        obj = res.smoothing if (f == "crazyflie" and res.smoothing is not None) else target
        rep = export(obj, out / f"{stem}{_EXT[f]}", format=f, problem=prob)
        written.append(rep.path)
    if plot:
        from .plot import plot_controls, plot_risk, plot_terrain

        out.mkdir(parents=True, exist_ok=True)
        figs = {"terrain": plot_terrain(prob, {res.strategy.value: target})}
        if res.trajectory is not None:
            figs["risk"] = plot_risk({res.strategy.value: res.trajectory}, prob.zones,
                                     per=prob.objective.per.value)
            figs["controls"] = plot_controls(res.trajectory)
        for k, fig in figs.items():
            p = out / f"{stem}-{k}.png"
            fig.savefig(p, dpi=110)
            written.append(p)
    return written


# ----------------------------------------------------------------------------- sweep


def _sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", metavar="PROBLEM", help="a problem file")
    p.add_argument("--n", type=int, default=20, help="number of risk weights (default 20)")
    p.add_argument("--budgets", type=int, default=None,
                   help="number of epsilon-constraint budgets in the front's largest gaps")
    p.add_argument("--model", choices=("quadrotor", "pointmass"), default="pointmass")
    p.add_argument("--nodes", type=int, default=None, help="shooting nodes of the NLP")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for front.csv, front.json and front.png")
    _add_parallel_args(p)


@command("sweep", "Pareto front of exact risk against flight time (weighted sums and risk "
         "budgets)")(_sweep_args)
def _sweep(args: argparse.Namespace) -> int:
    from .problem import load_problem
    from .sweep import sweep

    prob = load_problem(args.problem)
    outputs = [args.out / n for n in ("front.csv", "front.json", "front.png")]
    _check_outputs(outputs, args.force)
    with _executor(args, pool=False) as executor:
        front = sweep(prob, n=args.n, model=args.model, nodes=args.nodes, executor=executor,
                      workers=args.workers, n_budgets=args.budgets,
                      progress=Progress(f"sweep {prob.name}"))
    args.out.mkdir(parents=True, exist_ok=True)
    front.to_csv(outputs[0])
    front.to_json(outputs[1])
    front.plot().savefig(outputs[2], dpi=110)
    knee = front.knee()
    rows = [{"time": p.time, "risk": p.risk, "energy": p.energy,
             "knee": "<- knee" if p is knee else ""} for p in front.points]
    if args.json:
        _out(json.dumps({"problem": prob.name, "front": rows, "files": [str(o) for o in outputs],
                         "stats": front.stats}, indent=2, default=str))
    else:
        _out(f"{prob.name}: {len(front.points)} points on the front "
             f"({front.stats['solves']} solves, {front.stats['seconds']:.1f} s)")
        print_table(rows, [("time", "time s"), ("risk", "risk (exact)"),
                           ("energy", "energy J"), ("knee", "")])
        for o in outputs:
            _out(f"wrote {o}")
    bad = [p for p in front.all if _bad_status(getattr(p.status, "value", str(p.status)), True)]
    return EXIT_FALLBACK if not front.points or len(bad) == len(front.all) else EXIT_OK


# ----------------------------------------------------------------------------- demo


def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("riskopt-demo"), metavar="DIR",
                   help="output folder (default ./riskopt-demo)")
    p.add_argument("--problem", default=None, metavar="PROBLEM",
                   help="problem file (default: the paper's Fig. 10 overlap problem)")
    p.add_argument("--quick", action="store_true", help="fewer sweep points")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")


@command("demo", "every strategy and a short sweep on the paper's Fig. 10 problem, with "
         "figures and exports in ./riskopt-demo")(_demo_args)
def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    summary = run_demo(args.out, problem=args.problem, quick=args.quick, force=args.force,
                       progress=Progress("demo"))
    if args.json:
        _out(json.dumps(summary, indent=2, default=str))
    else:
        _out(f"{summary['problem']}: every strategy flown by {summary['vehicle']} "
             f"(exact risk: linear density per {summary['per']})")
        print_table(summary["strategies"], SUMMARY_COLUMNS)
        if summary.get("front"):
            _out(f"\nPareto front ({len(summary['front'])} points, point-mass NLP):")
            print_table(summary["front"], [("time", "time s"), ("risk", "risk (exact)"),
                                           ("energy", "energy J"), ("knee", "")])
        for f in summary["files"]:
            _out(f"wrote {f}")
        _out(f"done in {summary['seconds']:.1f} s")
    return EXIT_OK if all(r["verified"] for r in summary["strategies"]) else EXIT_FALLBACK


# ----------------------------------------------------------------------------- study


def _study_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a small run (minutes)")
    p.add_argument("--seeds", type=int, default=None, help="seeds per configuration (default 50)")
    p.add_argument("--out", type=Path, default=Path("riskopt-study"), metavar="DIR")
    _add_parallel_args(p)


@command("study", "the paper's Section VI study: strategies compared on risk, time and "
         "battery over the companion code's configurations")(_study_args)
def _study(args: argparse.Namespace) -> int:
    from . import study

    cfg = study.StudyConfig.quick() if args.quick else study.StudyConfig()
    if args.seeds is not None:
        cfg = cfg.replace(seeds=args.seeds)
    outputs = [args.out / n for n in ("runs.csv", "summary.md", "fig11.png", "paper.md")]
    _check_outputs(outputs, args.force)
    with _executor(args) as executor:
        res = study.run(cfg, executor=executor, progress=Progress("study"))
    files = res.write(args.out, overwrite=True)
    if args.json:
        _out(json.dumps({"files": [str(f) for f in files], "runs": len(res.rows)}, indent=2))
    else:
        _out(res.summary_markdown())
        for f in files:
            _out(f"wrote {f}")
    return EXIT_OK


__all__ = ["print_table", "Progress", "STRATEGIES", "EXPORTS"]
