"""``riskopt report``: fly the strategies on a problem (and sweep a short Pareto front), then
write one self-contained, interactive HTML page (:func:`riskopt.report.report`).

PROBLEM is a problem file, not a results JSON: the JSON that ``solve --json`` prints and the
``front.json`` that ``sweep`` writes hold metrics, not the trajectories the page draws.  To
report on the solves of ``solve`` or ``sweep`` themselves, pass them ``--report FILE``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .. import strategies
from ..errors import ValidationError
from ..problem import load_problem
from ..report import ReportOptions, report
from ..sweep import sweep as _loaded  # noqa: F401  (loads the module riskopt.sweep)
from ._common import (
    _MODEL_HELP,
    _NONNEGATIVE,
    _POSITIVE,
    EXIT_OK,
    Command,
    Progress,
    _add_fit_args,
    _add_force_json,
    _check_outputs,
    _fit_args,
    _out,
)
from .solve import STRATEGIES, _parse_origin

__all__ = ["COMMAND"]


def _parse_strategies(text: str) -> list[str]:
    names = [s.strip().lower() for s in text.split(",") if s.strip()]
    for s in names:
        if s not in STRATEGIES:
            raise ValidationError("--strategies", "must list strategies among "
                                  + ", ".join(STRATEGIES), s)
    if not names:
        raise ValidationError("--strategies", "must name at least one strategy", text)
    return list(dict.fromkeys(names))


def _report_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", metavar="PROBLEM", help="a problem file (YAML, JSON or TOML)")
    p.add_argument("--out", type=Path, default=Path("report.html"), metavar="FILE",
                   help="the HTML file to write (default ./report.html)")
    p.add_argument("--strategies", default=",".join(STRATEGIES), metavar="LIST",
                   help="comma-separated strategies to fly (default: all, "
                        + ",".join(STRATEGIES) + ")")
    p.add_argument("--model", choices=("quadrotor", "pointmass"), default="quadrotor",
                   help=_MODEL_HELP + " (default quadrotor; for nlp and the sweep)")
    p.add_argument("--nodes", type=_POSITIVE, default=None, metavar="N",
                   help="shooting intervals of the NLP and the sweep (default: from the "
                        "smallest zone)")
    p.add_argument("--sweep", type=_NONNEGATIVE, default=5, metavar="N",
                   help="weighted sums of the Pareto sweep (default 5; 0: no front)")
    p.add_argument("--cruise-speed", type=float, default=None, metavar="M/S",
                   help="speed bound when flying a geometric path (default: the vehicle's)")
    p.add_argument("--origin", default=None, metavar="LAT,LON[,ALT]",
                   help="geo-reference of the local frame (default: the problem's): "
                        "latitude and longitude in the hover text, and every export")
    _add_fit_args(p, "the report's embedded export")
    _add_force_json(p)
    p.epilog = (
        "examples:\n"
        "  riskopt report problems/paper-fig10-overlap.yaml --out report.html\n"
        "  riskopt report problems/paper-fig8-detour.yaml --strategies safest,nlp --sweep 8 \\\n"
        "      --origin 47.3769,8.5417,408 --out detour.html\n"
        "  riskopt solve problems/paper-fig10-overlap.yaml --report solve.html\n"
        "  riskopt sweep problems/paper-fig10-overlap.yaml --out front/ --report front.html\n\n"
        "The page works offline (plotly's bundle is embedded): the terrain and zones shaded by\n"
        "density with every strategy's path (toggle them in the legend), the Pareto front\n"
        "(click a point: its trajectory on the map and its risk rate, cumulative risk, speed,\n"
        "altitude, thrust and battery over time), the comparison table, the provenance (file,\n"
        "sha256, riskopt version, command line, date) and download links for the exports of\n"
        "the trajectory it opens with (the front's knee, else the NLP's).  PROBLEM is a problem\n"
        "file: results JSON files hold metrics, not trajectories.\n\n"
        "exit codes: 0 written; 2 bad input (e.g. an existing --out without --force).")


def _report(args: argparse.Namespace) -> int:
    prob = load_problem(args.problem)
    origin = _parse_origin(args.origin)
    names = _parse_strategies(args.strategies)
    _check_outputs([args.out], args.force)
    _fit_args(args)                         # checked before flying anything
    progress = Progress(f"report {prob.name}")
    total = len(names) + (1 if args.sweep else 0)
    results = {}
    for i, name in enumerate(names):
        kw = ({"model": args.model, "nodes": args.nodes} if name == "nlp"
              else {"cruise_speed": args.cruise_speed})
        results[name] = strategies.run_strategy(prob, name, **kw)
        progress(i + 1, total)
    front = None
    if args.sweep:
        front = sys.modules["riskopt.sweep"].sweep(prob, n=args.sweep, model=args.model,
                                                   nodes=args.nodes, n_budgets=0)
        progress(total, total)
    page = report(prob, results, front=front, out=args.out, problem_file=args.problem,
                  origin=origin, options=ReportOptions(max_pieces=args.max_pieces,
                                                       fit_tolerance=args.fit_tolerance))
    size = len(page.encode("utf-8"))
    if args.json:
        _out(json.dumps({"problem": prob.name, "file": str(args.out), "bytes": size,
                         "strategies": [r.summary() for r in results.values()],
                         "front_points": len(front.points) if front is not None else 0},
                        indent=2))
    else:
        _out(f"wrote {args.out} ({size / 1e6:.1f} MB)")
    return EXIT_OK


COMMAND = Command("report", "fly the strategies on a problem and write an interactive HTML "
                  "flight report (one self-contained file)", _report_args, _report)
