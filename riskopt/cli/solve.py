"""``riskopt solve``: plan one problem with one strategy, print its exact metrics, export and
plot it.

The export formats are the registered writers of :mod:`riskopt.io` (:func:`~riskopt.io.formats`):
``--export`` and ``--help`` list them, a writer's first suffix names its file and its
``geographic`` flag decides whether ``--origin`` is needed.
"""

from __future__ import annotations

import argparse
import json
import textwrap
from pathlib import Path
from typing import Any

from .. import io as rio
from .. import strategies
from .._io import staged
from ..dynamics.vehicles import vehicle as make_vehicle
from ..errors import RiskoptError, ValidationError
from ..plot import plot_controls, plot_risk, plot_terrain, save_figure
from ..problem import Origin, load_problem
from ..report import ReportOptions, report
from ._common import (
    _MAX_ITER_HELP,
    _MODEL_HELP,
    _NONNEGATIVE,
    _POSITIVE,
    EXIT_FALLBACK,
    EXIT_OK,
    SUMMARY_COLUMNS,
    Command,
    Progress,
    _add_fit_args,
    _add_force_json,
    _bad_status,
    _check_outputs,
    _fit_args,
    _fmt,
    _out,
    print_table,
)

__all__ = ["COMMAND", "STRATEGIES"]

STRATEGIES = ("nlp", "paper", "boundary", "safest", "rectilinear", "straight")


def _geo_formats() -> tuple[str, ...]:
    """The registered formats that need a geo-reference (--origin or the problem's origin)."""
    return tuple(w.name for w in rio.writers() if w.geographic)


def _and(names: tuple[str, ...]) -> str:
    """'a, b and c'."""
    return " and ".join([", ".join(names[:-1]), names[-1]] if len(names) > 1 else names)


def _suffix(fmt: str) -> str:
    """The file suffix of a format's export (its writer's first suffix)."""
    return rio.writer(fmt).suffix


def _files_paragraph() -> str:
    suffixes = " ".join(w.suffix for w in rio.writers())
    text = (f"Files are named PROBLEM-STRATEGY with the suffixes {suffixes} and "
            "-terrain/-risk/-controls.png.  Formats, the origin that "
            f"{'/'.join(_geo_formats())} need and existing files are checked before solving; "
            "the files are written all or nothing.  The metrics printed are exact (risk: each "
            "zone's own density (w (r - d) for the paper's linear zones) integrated along the "
            "flown ground track, per the problem's objective.per).")
    return textwrap.fill(text, 87, break_on_hyphens=False, break_long_words=False)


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
                   help="comma-separated: " + ",".join(rio.formats()))
    p.add_argument("--origin", default=None, metavar="LAT,LON[,ALT]",
                   help="geo-reference of the local frame (degrees, metres AMSL) for "
                        + _and(_geo_formats()) + " (default: the problem's origin)")
    _add_fit_args(p, "--export crazyflie and the --report's export")
    p.add_argument("--allow-hard-zones", action="store_true",
                   help="write the exports even if the flight touches a hard (no-fly) zone "
                        "(every export is checked first and refused otherwise)")
    p.add_argument("--plot", action="store_true",
                   help="write figures into --out: terrain with the path, risk and controls "
                        "over time (PNG)")
    p.add_argument("--report", type=Path, default=None, metavar="FILE",
                   help="also write an interactive HTML flight report of the solve (one "
                        "self-contained file; see 'riskopt report --help')")
    _add_force_json(p)
    p.epilog = (
        "examples:\n"
        "  riskopt solve problems/paper-fig10-overlap.yaml\n"
        "  riskopt solve problems/paper-fig10-overlap.yaml --model pointmass --json\n"
        "  riskopt solve problems/paper-fig8-detour.yaml --strategy safest --out out/ \\\n"
        "      --export plan,wpl,crazyflie --origin 47.3769,8.5417,408 --plot\n\n"
        + _files_paragraph() + "\n\n"
        "exit codes: 0 solved; 1 solved with a FALLBACK or worse status (e.g. IPOPT stopped "
        "at\n--max-iter before beating the best seed), not verified, a flight that does not "
        "reach\nthe goal, infeasible (hard zones block every route found: they are named), or "
        "an\nexport that failed or was refused (a flight touching a hard zone; the other files "
        "are\nwritten); 2 bad input;"
        "\n130 interrupted (Ctrl-C), 143 SIGTERM, 129 SIGHUP (no files written).")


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
    return Origin(*vals)


def _parse_formats(text: str) -> list[str]:
    known = rio.formats()
    formats = [f.strip().lower() for f in text.split(",") if f.strip()]
    for f in formats:
        if f not in known:
            raise ValidationError("--export", "must list formats among " + ", ".join(known), f)
    return list(dict.fromkeys(formats))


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


def _solve(args: argparse.Namespace) -> int:
    prob = load_problem(args.problem)
    origin = _parse_origin(args.origin)
    if origin is not None:
        prob = prob.replace(origin=origin)
    # everything that can be wrong with the input is checked before the (long) solve
    formats = _parse_formats(args.export)
    if (formats or args.plot) and args.out is None:
        raise ValidationError("--out", "is required with --export or --plot")
    geo = [f for f in formats if f in _geo_formats()]
    if geo and getattr(prob, "origin", None) is None:
        raise ValidationError("--origin", f"is required by the geographic format"
                              f"{'s' if len(geo) > 1 else ''} {', '.join(geo)} (the problem "
                              "has no origin): pass --origin LAT,LON[,ALT] or add an 'origin' "
                              "to the problem file")
    fit = _fit_options(args, formats)
    if args.strategy != "nlp":
        for flag, value in (("--nodes", args.nodes), ("--max-iter", args.max_iter)):
            if value is not None:
                raise ValidationError(flag, "applies to --strategy nlp only", args.strategy)
    stem = f"{prob.name}-{args.strategy}"
    outputs = [args.out / f"{stem}{_suffix(f)}" for f in formats]
    if args.plot:
        outputs += [args.out / f"{stem}-{k}.png" for k in ("terrain", "risk", "controls")]
    if args.report is not None:
        outputs.append(args.report)
    _check_outputs(outputs, args.force)

    plan_options: dict = {"progress": Progress(f"solve {prob.name} (multi-start)")}
    if args.max_iter is not None:
        plan_options["solver_options"] = {"max_iter": args.max_iter}
    res = strategies.run_strategy(prob, args.strategy, model=args.model,
                                  cruise_speed=args.cruise_speed, nodes=args.nodes,
                                  plan_options=plan_options)
    if args.allow_hard_zones:
        fit = {**fit, "allow_hard_zones": True}
    written, failed = _write_outputs(res, prob, args.out, stem, formats, args.plot, fit)
    if args.report is not None:
        report(prob, {args.strategy: res}, out=args.report, problem_file=args.problem,
               options=ReportOptions(max_pieces=args.max_pieces,
                                     fit_tolerance=args.fit_tolerance))
        written.append({"file": str(args.report), "format": "html"})
    bad = _bad_status(res.fallback_or_worse, res.verified) or bool(failed)
    summary = {"problem": prob.name, **res.summary(),
               "exit_code": EXIT_FALLBACK if bad else EXIT_OK,
               "files": [w["file"] for w in written],
               "exports": [w for w in written if w["format"] not in ("png", "html")],
               "failed_exports": failed}
    if args.json:
        _out(json.dumps(summary, indent=2))
    else:
        print_table([summary], SUMMARY_COLUMNS)
        if args.strategy != "nlp":
            _out(_speed_note(res, prob, args.cruise_speed))
        for w in written:
            _out(f"wrote {w['file']}{_describe(w)}")
        for f in failed:
            _out(f"export {f['format']} FAILED, {f['file']} not written: {f['error']}")
        if failed:
            _out(f"{len(failed)} export{'s' if len(failed) > 1 else ''} failed: exit code 1 "
                 "(the solve and the other files are kept)")
        elif bad:
            _out(f"status {res.status}{'' if res.verified else ', not verified'}: exit code 1 "
                 "(see 'riskopt solve --help')")
        if not res.reaches_goal:
            _out(f"this flight does NOT reach the goal (ends {_fmt(res.goal_miss, 3)} m from "
                 "it): its risk and time are not comparable with flights that do")
    return EXIT_FALLBACK if bad else EXIT_OK


def _speed_note(res: Any, prob: Any, asked: float | None) -> str:
    """The speed a geometric path was flown at, and whether --cruise-speed was reachable."""
    vmax = make_vehicle(prob.vehicle).max_speed
    if asked is None:
        return f"flown at cruise speed {_fmt(res.cruise_speed)} m/s (the vehicle's max speed)"
    if asked > vmax:
        peak = getattr(res.trajectory, "max_speed", None)
        return (f"--cruise-speed {_fmt(asked)} m/s is above the vehicle's max speed "
                f"{_fmt(vmax)} m/s: capped by the vehicle's limits (peak speed flown "
                f"{_fmt(peak)} m/s)")
    return f"flown at cruise speed {_fmt(asked)} m/s (--cruise-speed)"


def _fit_options(args: argparse.Namespace, formats: list[str]) -> dict[str, Any]:
    """export() keywords of --max-pieces / --fit-tolerance (crazyflie only), checked."""
    fit = _fit_args(args)
    if fit and "crazyflie" not in formats and args.report is None:
        raise ValidationError("--max-pieces/--fit-tolerance", "apply to --export crazyflie "
                              "only (and to the Crazyflie export of --report)",
                              ",".join(formats) or "no --export")
    return fit


def _write_outputs(res: Any, prob: Any, out: Path | None, stem: str, formats: list[str],
                   plot: bool, fit: dict[str, Any] | None = None
                   ) -> tuple[list[dict[str, Any]], list[dict[str, str]]]:
    """Exports and figures, renamed into ``out`` together (an interruption leaves none); one
    entry (file, format, ExportReport fields) each.  An export that fails (e.g. a Crazyflie
    fit beyond its tolerance) does not cost the solve: the other files are still written and
    the failure is returned (file, format, error) for the command to report."""
    if out is None or not (formats or plot):
        return [], []
    written: list[dict[str, Any]] = []
    failed: list[dict[str, str]] = []
    target = res.trajectory if res.trajectory is not None else res.path
    with staged(out) as stage:
        for f in formats:
            obj = res.smoothing if (f == "crazyflie" and res.smoothing is not None) else target
            name = f"{stem}{_suffix(f)}"
            try:
                extra = {k: v for k, v in (fit or {}).items()
                         if f == "crazyflie" or k == "allow_hard_zones"}
                rep = rio.export(obj, stage / name, format=f, problem=prob, **extra)
            except (RiskoptError, OSError) as exc:
                hint = (" (on the command line: --max-pieces N, --fit-tolerance M)"
                        if f == "crazyflie" and "max_pieces" in str(exc) else "")
                failed.append({"file": str(out / name), "format": f, "error": f"{exc}{hint}"})
                continue
            written.append({"file": str(out / name), "format": f, "items": rep.items,
                            "max_deviation": rep.max_deviation, "notes": list(rep.notes)})
        if plot:
            figs = {"terrain": plot_terrain(prob, {res.strategy.value: target})}
            if res.trajectory is not None:
                figs["risk"] = plot_risk({res.strategy.value: res.trajectory}, prob.zones,
                                         per=prob.objective.per.value)
                figs["controls"] = plot_controls(res.trajectory)
            for k, fig in figs.items():
                name = f"{stem}-{k}.png"
                save_figure(fig, stage / name)
                written.append({"file": str(out / name), "format": "png"})
    return written, failed


COMMAND = Command("solve", "plan one problem with one strategy, print its exact metrics, "
                  "export and plot it", _solve_args, _solve)
