"""The ``riskopt`` command line.

Exit codes: 0 success; 1 solved, but with a FALLBACK or worse status; 2 bad input.
Commands register themselves in :data:`COMMANDS` (name -> (help, add_arguments, run)).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable, Sequence
from typing import Any

from . import __version__
from .errors import RiskoptError

EXIT_OK, EXIT_FALLBACK, EXIT_BAD_INPUT = 0, 1, 2

Command = tuple[str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]
COMMANDS: dict[str, Command] = {}


def command(name: str, help_text: str):
    """Register ``run(args) -> exit code`` with an ``add_arguments(parser)`` companion."""

    def deco(add_arguments: Callable[[argparse.ArgumentParser], None]):
        def wrap(run: Callable[[argparse.Namespace], int]):
            COMMANDS[name] = (help_text, add_arguments, run)
            return run

        return wrap

    return deco


def _out(text: str = "") -> None:
    sys.stdout.write(text + "\n")


# ----------------------------------------------------------------------------- validate


def _validate_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="problem files (.yaml, .yml, .json, .toml); other files given, such as "
                        "a README matched by a glob, are listed as skipped")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.epilog = ("examples:\n  riskopt validate problems/*\n"
                "  riskopt validate mission.yaml --json\n\n"
                "Every error names the file and the field, e.g. "
                "'bad.yaml: zones[3].radius must be > 0, got -2.0'.")


@command("validate", "check problem files; exit 0 when all are valid, 2 otherwise")(_validate_args)
def _validate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .problem import PROBLEM_SUFFIXES, load_problem

    results = []
    for f in args.files:
        if Path(f).suffix.lower() not in PROBLEM_SUFFIXES:
            results.append({"file": f, "ok": None, "skipped": "not a problem file (suffix "
                            f"{Path(f).suffix or 'none'}; expected {', '.join(PROBLEM_SUFFIXES)})"})
            continue
        try:
            prob = load_problem(f)
            results.append({"file": f, "ok": True, "name": prob.name, "zones": len(prob.zones)})
        except RiskoptError as err:
            results.append({"file": f, "ok": False, "error": str(err)})
    checked = [r for r in results if r["ok"] is not None]
    if args.json:
        _out(json.dumps(results, indent=2))
    else:
        for r in results:
            if r["ok"]:
                n = r["zones"]
                _out(f"ok      {r['file']}  ({r['name']}, {n} zone{'' if n == 1 else 's'})")
            elif r["ok"] is None:
                _out(f"skipped {r['file']}: {r['skipped']}")
            else:
                _out(f"INVALID {r['error']}")
        if not checked:
            _out("no problem file among the files given")
    return EXIT_OK if checked and all(r["ok"] for r in checked) else EXIT_BAD_INPUT


# ----------------------------------------------------------------------------- exposure

_ALL_METRICS = ("segment", "linear", "chord", "quadratic", "profile")


def _exposure_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="a problem file")
    p.add_argument("--metric", action="append", choices=_ALL_METRICS,
                   help="metric(s) to report (repeatable; default: all)")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.epilog = ("examples:\n  riskopt exposure problems/paper-fig10-overlap.yaml\n"
                "  riskopt exposure problems/paper-fig8-detour.yaml --metric segment "
                "--metric linear\n"
                "  riskopt exposure mission.yaml --json\n\n"
                "Metrics of the straight line from start to goal, per zone and in total:\n"
                "  segment    Lemma 1: area of the circular segment the line cuts off (m^2; "
                "circle zones)\n"
                "  linear     line integral of the linear density w (r - d) (m^2)\n"
                "  chord      length inside the zones, weighted (m)\n"
                "  quadratic  line integral of w (r^2 - d^2) / r (m^2)\n"
                "  profile    each zone's own density (its 'profile' in the problem file)\n"
                "Zones with zero exposure in every metric are not listed in the table.")


@command("exposure", "exposure of the straight start-to-goal line, per zone and in total, "
         "in every metric")(_exposure_args)
def _exposure(args: argparse.Namespace) -> int:
    from .errors import MetricError
    from .exposure import path_exposure
    from .geometry import Straight
    from .problem import load_problem

    prob = load_problem(args.file)
    s, g = prob.endpoints()
    line = Straight(s, g)
    metrics = args.metric or list(_ALL_METRICS)
    table: dict[str, Any] = {}
    circles = prob.zones.subset(prob.zones.circle_ids)
    for m in metrics:
        try:
            rep = path_exposure(line, prob.zones, metric=m)
            table[m] = {"total": rep.total, "per_zone": rep.per_zone.tolist()}
        except MetricError:
            # Lemma 1's area is defined for circle zones only: report those, mark the others
            rep = path_exposure(line, circles, metric=m)
            per: list[float | None] = [None] * len(prob.zones)
            for j, i in enumerate(prob.zones.circle_ids):
                per[int(i)] = float(rep.per_zone[j])
            table[m] = {"total": rep.total, "per_zone": per,
                        "note": "circle zones only (Lemma 1's area is not defined for polygons)"}
    summary = {"problem": prob.name, "start": s.tolist(), "goal": g.tolist(),
               "length": line.length, "metrics": table}
    if args.json:
        _out(json.dumps(summary, indent=2))
        return EXIT_OK
    _out(f"{prob.name}: straight line {s.tolist()} -> {g.tolist()}, {line.length:.6g} m, "
         f"{len(prob.zones)} zone{'s' if len(prob.zones) != 1 else ''}")
    header = "zone".ljust(6) + "".join(m.rjust(14) for m in metrics)
    _out(header)
    for i in range(len(prob.zones)):
        row = [table[m]["per_zone"][i] for m in metrics]
        if all(v in (None, 0.0) for v in row):
            continue
        _out(str(i).ljust(6) + "".join(("n/a" if v is None else f"{v:.6g}").rjust(14)
                                       for v in row))
    _out("total".ljust(6) + "".join(f"{table[m]['total']:.6g}".rjust(14) for m in metrics))
    for m in metrics:
        if "note" in table[m]:
            _out(f"{m}: {table[m]['note']}")
    _out("(zones with zero exposure in every metric are not listed; 'segment' is Lemma 1's area, "
         "the others are line integrals of a density)")
    return EXIT_OK


# ----------------------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered command."""
    _load_plugins()
    parser = argparse.ArgumentParser(
        prog="riskopt",
        description="Plan drone trajectories through risky zones (Barbeau, Garcia-Alfaro, "
                    "Kranakis, CCECE 2021, and the trade-offs the paper leaves open).",
        epilog="Run 'riskopt COMMAND --help' for the options and examples of a command (also "
               "'python -m riskopt COMMAND'). Exit codes: 0 ok, 1 solved with a FALLBACK or "
               "worse status, 2 bad input.")
    parser.add_argument("--version", action="version", version=f"riskopt {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (help_text, add_arguments, _run) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        add_arguments(p)
    return parser


def _load_plugins() -> None:
    """Import the modules that register further commands (solve, sweep, demo, study)."""
    import importlib

    for mod in ("riskopt.commands",):
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``riskopt`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2),
                        format="%(levelname)s %(name)s: %(message)s")
    if not args.command:
        parser.print_help()
        return EXIT_BAD_INPUT
    _help, _add, run = COMMANDS[args.command]
    try:
        return run(args)
    except RiskoptError as err:
        sys.stderr.write(f"riskopt {args.command}: error: {err}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    # Run as ``python -m riskopt.cli`` this file is the module ``__main__``, a second copy of
    # riskopt.cli: the commands of riskopt.commands register into the real riskopt.cli, so
    # this copy's COMMANDS would lack solve, sweep, demo and study.  Run the real one.
    from riskopt.cli import main as _main

    sys.exit(_main())
