"""``riskopt demo``: every strategy and a short sweep on the paper's Fig. 10 problem, with
figures and exports in ./riskopt-demo."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..demo import run_demo
from ._common import (
    EXIT_FALLBACK,
    EXIT_OK,
    SUMMARY_COLUMNS,
    Command,
    Progress,
    _add_force_json,
    _bad_status,
    _out,
    print_table,
)

__all__ = ["COMMAND"]


def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("riskopt-demo"), metavar="DIR",
                   help="output folder (default ./riskopt-demo)")
    p.add_argument("--problem", default=None, metavar="PROBLEM",
                   help="problem file (default: the paper's Fig. 10 overlap problem)")
    p.add_argument("--quick", action="store_true",
                   help="a short run on the point-mass model (a fast explorer, not "
                        "quadrotor-flyable; every table and file says point-mass): the NLP "
                        "with 30 intervals and a 3-point sweep without risk budgets")
    p.add_argument("--report", action=argparse.BooleanOptionalAction, default=True,
                   help="write report.html, the interactive flight report (default; "
                        "--no-report skips it)")
    _add_force_json(p)
    p.epilog = (
        "examples:\n"
        "  riskopt demo                         # about 40 s; files in ./riskopt-demo\n"
        "  riskopt demo --quick --out /tmp/demo\n"
        "  riskopt demo --problem problems/paper-fig8-detour.yaml --out detour-demo --json\n\n"
        "Flies every strategy (straight, rectilinear, Algorithm 2, boundary following, "
        "safest,\nthe NLP) with the problem's vehicle, measures each exactly, sweeps a short "
        "Pareto front\n(the NLP on the quadrotor, the sweep on the point mass, labelled; --quick: "
        "both on the point mass)\nand writes: summary.json, terrain.png, fig11.png "
        "(Algorithm 2 against boundary following),\npareto.png, nlp-controls.png, front.csv, "
        "report.html and the NLP's trajectory in every\nexport format (geo-referenced at an "
        "illustrative origin when the\nproblem has none).\n\n"
        "exit codes: 0 every strategy verified (a flight that ends short of the goal, like the "
        "best ray,\nis named but does not change it); 1 one ended FALLBACK or worse, or failed "
        "verification;\n2 bad input (e.g. demo files already in --out without --force).")


def _demo(args: argparse.Namespace) -> int:
    summary = run_demo(args.out, problem=args.problem, quick=args.quick, force=args.force,
                       progress=Progress("demo"), report=args.report)
    # the demo compares strategies: one that ends short of the goal by its definition (the best
    # ray leaves at the terrain side) is named below, but only a solver that fell back or a flight
    # that fails verify makes the demo's exit code 1
    bad = [r["strategy"] for r in summary["strategies"]
           if _bad_status(r["solver_fallback_or_worse"], bool(r["verified"]))]
    code = EXIT_FALLBACK if bad else EXIT_OK
    if args.json:
        _out(json.dumps({**summary, "exit_code": code}, indent=2, default=str))
    else:
        _out(f"{summary['problem']}: every strategy flown by {summary['vehicle']} "
             f"(exact risk: each zone's profile per {summary['per']}; NLP on the "
             f"{_model_words(summary['nlp_model'])})")
        print_table(summary["strategies"], SUMMARY_COLUMNS)
        if summary.get("front"):
            _out(f"\nPareto front ({len(summary['front'])} points, NLP on the "
                 f"{_model_words(summary['sweep_model'])}):")
            print_table(summary["front"], [("model", "model"), ("time", "time s"),
                                           ("risk", "risk (exact)"), ("energy", "energy J"),
                                           ("knee", "")])
        skipped = summary.get("not_written", {})
        lift = [f for f, why in skipped.items() if "lift fails verify" in why]
        if lift:              # one line for the point-mass lift refusals; reasons in the JSON
            _out(f"not written: {', '.join(lift)} (the point-mass NLP's quadrotor lift fails "
                 "verify; the reasons are in summary.json's not_written; without --quick the "
                 "NLP plans on the quadrotor)")
        for f, why in skipped.items():
            if f not in lift:
                _out(f"not written: {f} ({why})")
        for f in summary["files"]:
            _out(f"wrote {f}")
        missed = [r["strategy"] for r in summary["strategies"] if r.get("reaches_goal") is False]
        if missed:
            _out(f"does NOT reach the goal (not comparable with the flights that do): "
                 f"{', '.join(missed)}")
        if bad:
            _out(f"FALLBACK or worse, or not verified: {', '.join(bad)} "
                 "(exit code 1)")
        _out(f"done in {summary['seconds']:.1f} s")
    return code


def _model_words(model: str | None) -> str:
    """'quadrotor', or the point mass said plainly (it is not what a drone flies)."""
    if model in ("pointmass", "point-mass", "point_mass"):
        return "point-mass model (a fast explorer, not quadrotor-flyable)"
    return str(model)


COMMAND = Command("demo", "every strategy and a short sweep on the paper's Fig. 10 problem, "
                  "with figures and exports in ./riskopt-demo", _demo_args, _demo)
