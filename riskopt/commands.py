"""The ``riskopt`` commands that plan: ``solve``, ``sweep``, ``demo`` and ``study``.

Registered into :mod:`riskopt.cli` on import.  Output files are never silently overwritten:
an existing file stops the command with exit code 2 unless ``--force`` is given.  Every input
(export formats, the origin the geographic formats need, the output files) is checked before
any solving, and each command writes its files all or nothing (a staging folder renamed into
place), so a failure leaves no partial output set.

Exit codes: 0 success; 1 solved, but with a FALLBACK or worse status (``solve``: the result;
``sweep``: a point on the front, or an empty front; ``demo``: any strategy); 2 bad input.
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
#: the formats that need a geo-reference (--origin or the problem's origin)
GEO_EXPORTS = ("plan", "wpl", "geojson")
_EXT = {"csv": ".csv", "json": ".json", "plan": ".plan", "wpl": ".waypoints",
        "geojson": ".geojson", "crazyflie": ".crazyflie.csv", "px4": ".px4.csv"}


class Progress:
    """A one-line progress bar on stderr, silent when stderr is not a terminal."""

    def __init__(self, label: str, *, enabled: bool | None = None):
        self.label = label
        if enabled is None:
            isatty = getattr(sys.stderr, "isatty", None)
            enabled = bool(isatty()) if callable(isatty) else False
        self.enabled = enabled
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


def _int_at_least(lo: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}, got {v}")
        return v

    parse.__name__ = "int"
    return parse


_POSITIVE = _int_at_least(1)
_NONNEGATIVE = _int_at_least(0)

_MODEL_HELP = ("vehicle model of the NLP: quadrotor (full rigid body, rotor thrusts; slower) or "
               "pointmass (translational dynamics with a thrust box; fast)")
_MAX_ITER_HELP = ("IPOPT iteration limit per NLP solve (default 1000); a low limit answers "
                  "sooner, and a solve that stops before it beats its best seed returns that "
                  "seed with status FALLBACK (exit code 1)")


def _add_parallel_args(p: argparse.ArgumentParser) -> None:
    """--workers / --scheduler, --force and --json, shared by the long-running commands."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=_POSITIVE, default=None, metavar="N",
                       help="run on a local pool of N processes")
    group.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on a Dask cluster, e.g. tcp://10.0.0.5:8786 (needs "
                            "riskopt[dask])")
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
    """Before any work: --out must be a folder (or not exist yet), and existing files are
    replaced only with --force."""
    from ._io import check_outputs

    check_outputs(paths, overwrite=force, field="--out")


def _describe(entry: dict[str, Any]) -> str:
    """'wrote FILE (...)' detail of an export: pieces and fit error, items and deviation."""
    f, n, dev = entry.get("format"), entry.get("items"), entry.get("max_deviation")
    if f == "crazyflie":
        return f" ({n} piece{'s' if n != 1 else ''}, fit error {_fmt(dev, 2)} m)"
    if f in ("plan", "wpl"):
        return f" ({n} items, waypoint polyline within {_fmt(dev, 3)} m)"
    if f in ("csv", "json", "px4"):
        return f" ({n} rows)"
    return ""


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
                   help=_MODEL_HELP + " (default quadrotor; the geometric strategies are "
                        "smoothed for the problem's vehicle)")
    p.add_argument("--nodes", type=_POSITIVE, default=None, metavar="N",
                   help="shooting intervals of the NLP (default: from the smallest zone, "
                        "30 to 100; nlp only)")
    p.add_argument("--max-iter", type=_NONNEGATIVE, default=None, metavar="N",
                   help=_MAX_ITER_HELP + " (nlp only)")
    p.add_argument("--cruise-speed", type=float, default=None, metavar="M/S",
                   help="speed bound when flying a geometric path (default: the vehicle's)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="folder for exports and figures")
    p.add_argument("--export", default="", metavar="FORMATS",
                   help="comma-separated: " + ",".join(EXPORTS))
    p.add_argument("--origin", default=None, metavar="LAT,LON[,ALT]",
                   help="geo-reference of the local frame (degrees, metres AMSL) for plan, wpl "
                        "and geojson (default: the problem's origin)")
    p.add_argument("--plot", action="store_true",
                   help="write figures into --out: terrain with the path, risk and controls "
                        "over time (PNG)")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.epilog = (
        "examples:\n"
        "  riskopt solve problems/paper-fig10-overlap.yaml\n"
        "  riskopt solve problems/paper-fig10-overlap.yaml --model pointmass --json\n"
        "  riskopt solve problems/paper-fig8-detour.yaml --strategy safest --out out/ \\\n"
        "      --export plan,wpl,crazyflie --origin 47.3769,8.5417,408 --plot\n\n"
        "Files are named PROBLEM-STRATEGY with the suffixes .csv .json .plan .waypoints "
        ".geojson\n.crazyflie.csv .px4.csv and -terrain/-risk/-controls.png.  Formats, the "
        "origin that\nplan/wpl/geojson need and existing files are checked before solving; "
        "the files are\nwritten all or nothing.  The metrics printed are exact (risk: each zone's "
        "own density\n(w (r - d) for the paper's linear zones) integrated along the flown "
        "ground track, per\nthe problem's objective.per).\n\n"
        "exit codes: 0 solved; 1 solved with a FALLBACK or worse status (e.g. IPOPT stopped "
        "at\n--max-iter before beating the best seed), or not verified; 2 bad input.")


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


def _parse_formats(text: str) -> list[str]:
    formats = [f.strip().lower() for f in text.split(",") if f.strip()]
    for f in formats:
        if f not in EXPORTS:
            raise ValidationError("--export", "must list formats among " + ", ".join(EXPORTS), f)
    return list(dict.fromkeys(formats))


@command("solve", "plan one problem with one strategy, print its exact metrics, export and "
         "plot it")(_solve_args)
def _solve(args: argparse.Namespace) -> int:
    from .problem import load_problem

    prob = load_problem(args.problem)
    origin = _parse_origin(args.origin)
    if origin is not None:
        prob = prob.replace(origin=origin)
    # everything that can be wrong with the input is checked before the (long) solve
    formats = _parse_formats(args.export)
    if (formats or args.plot) and args.out is None:
        raise ValidationError("--out", "is required with --export or --plot")
    geo = [f for f in formats if f in GEO_EXPORTS]
    if geo and getattr(prob, "origin", None) is None:
        raise ValidationError("--origin", f"is required by the geographic format"
                              f"{'s' if len(geo) > 1 else ''} {', '.join(geo)} (the problem "
                              "has no origin): pass --origin LAT,LON[,ALT] or add an 'origin' "
                              "to the problem file")
    if args.strategy != "nlp":
        for flag, value in (("--nodes", args.nodes), ("--max-iter", args.max_iter)):
            if value is not None:
                raise ValidationError(flag, "applies to --strategy nlp only", args.strategy)
    stem = f"{prob.name}-{args.strategy}"
    outputs = [args.out / f"{stem}{_EXT[f]}" for f in formats]
    if args.plot:
        outputs += [args.out / f"{stem}-{k}.png" for k in ("terrain", "risk", "controls")]
    _check_outputs(outputs, args.force)

    from .strategies import run_strategy

    plan_options: dict = {"progress": Progress(f"solve {prob.name} (multi-start)")}
    if args.max_iter is not None:
        plan_options["solver_options"] = {"max_iter": args.max_iter}
    res = run_strategy(prob, args.strategy, model=args.model, cruise_speed=args.cruise_speed,
                       nodes=args.nodes, plan_options=plan_options)
    written = _write_outputs(res, prob, args.out, stem, formats, args.plot)
    bad = _bad_status(res.status, res.verified)
    summary = {"problem": prob.name, **res.summary(),
               "exit_code": EXIT_FALLBACK if bad else EXIT_OK,
               "files": [w["file"] for w in written],
               "exports": [w for w in written if w["format"] != "png"]}
    if args.json:
        _out(json.dumps(summary, indent=2))
    else:
        print_table([summary], SUMMARY_COLUMNS)
        for w in written:
            _out(f"wrote {w['file']}{_describe(w)}")
        if bad:
            _out(f"status {res.status}{'' if res.verified else ', not verified'}: exit code 1 "
                 "(see 'riskopt solve --help')")
    return EXIT_FALLBACK if bad else EXIT_OK


def _write_outputs(res: Any, prob: Any, out: Path | None, stem: str, formats: list[str],
                   plot: bool) -> list[dict[str, Any]]:
    """Exports and figures, all or nothing; one entry (file, format, ExportReport fields) each."""
    if out is None or not (formats or plot):
        return []
    from ._io import staged
    from .exports import export

    written: list[dict[str, Any]] = []
    target = res.trajectory if res.trajectory is not None else res.path
    with staged(out) as stage:
        for f in formats:
            obj = res.smoothing if (f == "crazyflie" and res.smoothing is not None) else target
            name = f"{stem}{_EXT[f]}"
            rep = export(obj, stage / name, format=f, problem=prob)
            written.append({"file": str(out / name), "format": f, "items": rep.items,
                            "max_deviation": rep.max_deviation, "notes": list(rep.notes)})
        if plot:
            from .plot import plot_controls, plot_risk, plot_terrain, save_figure

            figs = {"terrain": plot_terrain(prob, {res.strategy.value: target})}
            if res.trajectory is not None:
                figs["risk"] = plot_risk({res.strategy.value: res.trajectory}, prob.zones,
                                         per=prob.objective.per.value)
                figs["controls"] = plot_controls(res.trajectory)
            for k, fig in figs.items():
                name = f"{stem}-{k}.png"
                save_figure(fig, stage / name)
                written.append({"file": str(out / name), "format": "png"})
    return written


# ----------------------------------------------------------------------------- sweep


def _sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", metavar="PROBLEM", help="a problem file")
    p.add_argument("--n", type=_POSITIVE, default=20, metavar="N",
                   help="number of risk weights, log-spaced (default 20)")
    p.add_argument("--budgets", type=_NONNEGATIVE, default=None, metavar="K",
                   help="epsilon-constraint solves (minimise time subject to risk <= budget) "
                        "in the K largest risk gaps of the weighted-sum front; they find the "
                        "points a weighted sum misses on a non-convex front (default: the "
                        "sweep's, 0 for none)")
    p.add_argument("--model", choices=("quadrotor", "pointmass"), default="pointmass",
                   help=_MODEL_HELP + " (default pointmass)")
    p.add_argument("--nodes", type=_POSITIVE, default=None, metavar="N",
                   help="shooting intervals of the NLP (default: from the smallest zone)")
    p.add_argument("--max-iter", type=_NONNEGATIVE, default=None, metavar="N",
                   help=_MAX_ITER_HELP)
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for front.csv (every solve), front.json and front.png")
    _add_parallel_args(p)
    p.epilog = (
        "examples:\n"
        "  riskopt sweep problems/paper-fig10-overlap.yaml --out front/\n"
        "  riskopt sweep problems/paper-fig8-detour.yaml --n 8 --budgets 2 --out front/ "
        "--json\n"
        "  riskopt sweep problems/paper-fig10-overlap.yaml --n 40 --workers 4 --out front/\n"
        "  riskopt sweep mission.yaml --scheduler tcp://10.0.0.5:8786 --out front/\n\n"
        "Weighted sums (time weight 1, risk weights log-spaced) solved with warm starts, then "
        "the\nrisk budgets; a non-dominated filter gives the front (risk against time, "
        "exact).  The\ntable marks the knee, the point farthest from the chord between the "
        "fastest and the\nsafest point.  With --workers or --scheduler the weights are split "
        "into chunks, each\nwarm-started along its own run (the same front within solver "
        "tolerance).\n\n"
        "exit codes: 0 front found; 1 the front is empty or holds a point with a FALLBACK or "
        "worse\nstatus (failed solves off the front are only counted in the output); 2 bad "
        "input.")


@command("sweep", "Pareto front of exact risk against flight time (weighted sums and risk "
         "budgets)")(_sweep_args)
def _sweep(args: argparse.Namespace) -> int:
    from ._io import staged
    from .plot import save_figure
    from .problem import load_problem
    from .sweep import sweep

    prob = load_problem(args.problem)
    names = ("front.csv", "front.json", "front.png")
    outputs = [args.out / n for n in names]
    _check_outputs(outputs, args.force)
    options = ({"solver_options": {"max_iter": args.max_iter}}
               if args.max_iter is not None else None)
    with _executor(args, pool=False) as executor:
        front = sweep(prob, n=args.n, model=args.model, nodes=args.nodes, executor=executor,
                      workers=args.workers, n_budgets=args.budgets,
                      progress=Progress(f"sweep {prob.name}"), planner_options=options)
    with staged(args.out) as stage:
        front.to_csv(stage / names[0])
        front.to_json(stage / names[1])
        save_figure(front.plot(), stage / names[2])
    knee = front.knee()
    rows = [{"time": p.time, "risk": p.risk, "energy": p.energy, "status": _status(p),
             "knee": "<- knee" if p is knee else ""} for p in front.points]
    bad_front = [p for p in front.points if _bad_point(p)]
    bad_all = sum(1 for p in front.all if _bad_point(p))
    code = EXIT_FALLBACK if not front.points or bad_front else EXIT_OK
    if args.json:
        _out(json.dumps({"problem": prob.name, "front": rows, "files": [str(o) for o in outputs],
                         "fallback_solves": bad_all, "exit_code": code, "stats": front.stats},
                        indent=2, default=str))
    else:
        n = len(front.points)
        _out(f"{prob.name}: {n} point{'' if n == 1 else 's'} on the front "
             f"({front.stats['solves']} solves, {front.stats['seconds']:.1f} s)")
        print_table(rows, [("time", "time s"), ("risk", "risk (exact)"),
                           ("energy", "energy J"), ("status", "status"), ("knee", "")])
        if bad_all:
            _out(f"{bad_all} of {len(front.all)} solves ended FALLBACK or worse"
                 + (f", {len(bad_front)} of them on the front: exit code 1" if bad_front
                    else " (none on the front)")
                 + ".\nA FALLBACK sweep point returns its warm start or seed: IPOPT failed, "
                   "or its point was worse in the exact objective by more than the smoothed "
                   "risk's 0.1 % resolution.")
        for o in outputs:
            _out(f"wrote {o}")
    return code


def _status(res: Any) -> str:
    from .sweep import _status_name

    return _status_name(res)


def _bad_point(res: Any) -> bool:
    """A sweep solution with a FALLBACK or worse status, or one that failed verification."""
    report = getattr(res, "report", None)
    return _bad_status(_status(res), bool(getattr(report, "ok", True)))


# ----------------------------------------------------------------------------- demo


def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("riskopt-demo"), metavar="DIR",
                   help="output folder (default ./riskopt-demo)")
    p.add_argument("--problem", default=None, metavar="PROBLEM",
                   help="problem file (default: the paper's Fig. 10 overlap problem)")
    p.add_argument("--quick", action="store_true",
                   help="a short run: the NLP on the point mass with 30 intervals and a "
                        "3-point sweep without risk budgets")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.epilog = (
        "examples:\n"
        "  riskopt demo                         # about 30 s; files in ./riskopt-demo\n"
        "  riskopt demo --quick --out /tmp/demo\n"
        "  riskopt demo --problem problems/paper-fig8-detour.yaml --out detour-demo --json\n\n"
        "Flies every strategy (straight, rectilinear, Algorithm 2, boundary following, "
        "safest,\nthe NLP) with the problem's vehicle, measures each exactly, sweeps a short "
        "Pareto front\n(point mass) and writes: summary.json, terrain.png, fig11.png "
        "(Algorithm 2 against\nboundary following), pareto.png, nlp-controls.png, front.csv "
        "and the NLP's trajectory\nin every export format (geo-referenced at an illustrative "
        "origin when the problem has\nnone).\n\n"
        "exit codes: 0 every strategy verified; 1 one ended FALLBACK or worse, or failed "
        "verification;\n2 bad input (e.g. demo files already in --out without --force).")


@command("demo", "every strategy and a short sweep on the paper's Fig. 10 problem, with "
         "figures and exports in ./riskopt-demo")(_demo_args)
def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    summary = run_demo(args.out, problem=args.problem, quick=args.quick, force=args.force,
                       progress=Progress("demo"))
    bad = [r["strategy"] for r in summary["strategies"]
           if _bad_status(str(r["status"]), bool(r["verified"]))]
    code = EXIT_FALLBACK if bad else EXIT_OK
    if args.json:
        _out(json.dumps({**summary, "exit_code": code}, indent=2, default=str))
    else:
        _out(f"{summary['problem']}: every strategy flown by {summary['vehicle']} "
             f"(exact risk: each zone's profile per {summary['per']}; NLP on the "
             f"{summary['nlp_model']})")
        print_table(summary["strategies"], SUMMARY_COLUMNS)
        if summary.get("front"):
            _out(f"\nPareto front ({len(summary['front'])} points, point-mass NLP):")
            print_table(summary["front"], [("time", "time s"), ("risk", "risk (exact)"),
                                           ("energy", "energy J"), ("knee", "")])
        for f in summary["files"]:
            _out(f"wrote {f}")
        if bad:
            _out(f"FALLBACK or worse, or not verified: {', '.join(bad)} (exit code 1)")
        _out(f"done in {summary['seconds']:.1f} s")
    return code


# ----------------------------------------------------------------------------- study


def _study_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a small run (minutes)")
    p.add_argument("--seeds", type=_POSITIVE, default=None, metavar="N",
                   help="random zone layouts per configuration (default 50)")
    p.add_argument("--out", type=Path, default=Path("riskopt-study"), metavar="DIR",
                   help="output folder (default ./riskopt-study)")
    _add_parallel_args(p)
    p.epilog = (
        "examples:\n"
        "  riskopt study --quick --out study-quick/\n"
        "  riskopt study --workers 8 --out study/\n"
        "  riskopt study --seeds 200 --scheduler tcp://10.0.0.5:8786 --out study/ --json\n\n"
        "Flies the strategies over the companion code's configurations (1, 3, 8 or 14 "
        "zones; fixed,\noverlapping or disjoint random radii, --seeds layouts each; two "
        "routes) and writes\nruns.csv (one row per run), summary.md (per strategy), "
        "fig11.png and paper.md (the\ncomparison with the paper's Section VI).  The full "
        "study is hundreds of configurations:\nspread it with --workers or --scheduler.\n\n"
        "exit codes: 0 done; 2 bad input (e.g. existing files in --out without --force).")


@command("study", "the paper's Section VI study: strategies compared on risk, time and "
         "battery over the companion code's configurations")(_study_args)
def _study(args: argparse.Namespace) -> int:
    from . import study

    cfg = study.StudyConfig.quick() if args.quick else study.StudyConfig()
    if args.seeds is not None:
        cfg = cfg.replace(seeds=args.seeds)
    names = ["runs.csv", "summary.md", "fig11.png", "paper.md"]
    if cfg.sweep_configurations and cfg.sweep_points:
        names += ["front.csv", "front.png"]         # StudyResult.write adds the sweep's front
    outputs = [args.out / n for n in names]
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


__all__ = ["print_table", "Progress", "STRATEGIES", "EXPORTS", "GEO_EXPORTS"]
