"""``riskopt sweep``: the Pareto front of exact risk against flight time (weighted sums and
risk budgets)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .._io import staged
from ..errors import ValidationError
from ..pareto import _model_of
from ..plot import save_figure
from ..problem import load_problem
from ..report import ReportOptions, report
from ..results import status_name
from ..strategies import goal_reached
from ..sweep import sweep as _loaded  # noqa: F401  (loads the module riskopt.sweep)
from ._common import (
    _MAX_ITER_HELP,
    _MODEL_HELP,
    _NONNEGATIVE,
    _POSITIVE,
    EXIT_FALLBACK,
    EXIT_OK,
    Command,
    Progress,
    _add_fit_args,
    _add_parallel_args,
    _bad_status,
    _check_outputs,
    _executor,
    _fit_args,
    _out,
    print_table,
)

__all__ = ["COMMAND"]


def _sweep_function() -> Callable[..., Any]:
    """The module riskopt.sweep's ``sweep``, looked up on each call: the attribute
    ``riskopt.sweep`` is the function itself, and the module's may be replaced (tests do)."""
    return sys.modules["riskopt.sweep"].sweep


def _sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("problem", metavar="PROBLEM", help="a problem file")
    p.add_argument("--n", type=_POSITIVE, default=20, metavar="N",
                   help="number of risk weights, log-spaced (default 20)")
    p.add_argument("--budgets", type=_NONNEGATIVE, default=None, metavar="K",
                   help="epsilon-constraint solves (minimise time subject to risk <= budget) "
                        "in the K largest risk gaps of the weighted-sum front; they find the "
                        "points a weighted sum misses on a non-convex front (default: the "
                        "sweep's, 0 for none)")
    p.add_argument("--model", choices=("quadrotor", "pointmass"), default="quadrotor",
                   help=_MODEL_HELP + " (default quadrotor)")
    p.add_argument("--nodes", type=_POSITIVE, default=None, metavar="N",
                   help="shooting intervals of the NLP (default: from the smallest zone)")
    p.add_argument("--max-iter", type=_NONNEGATIVE, default=None, metavar="N",
                   help=_MAX_ITER_HELP)
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for front.csv (every solve), front.json and front.png")
    p.add_argument("--report", type=Path, default=None, metavar="FILE",
                   help="also write an interactive HTML flight report of the front (one "
                        "self-contained file; see 'riskopt report --help')")
    _add_fit_args(p, "the --report's embedded export")
    _add_parallel_args(p)
    p.epilog = (
        "examples:\n"
        "  riskopt sweep problems/paper-fig10-overlap.yaml --out front/\n"
        "  riskopt sweep problems/paper-fig8-detour.yaml --n 8 --budgets 2 --out front/ "
        "--json\n"
        "  riskopt sweep problems/paper-fig10-overlap.yaml --n 40 --workers 4 --out front/\n"
        "  riskopt sweep mission.yaml --scheduler tcp://10.0.0.5:8786 --out front/\n\n"
        "Weighted sums (time weight 1, risk weights log-spaced) solved with warm starts, then "
        "the\nrisk budgets, on the quadrotor unless --model pointmass (the table, front.csv "
        "and front.json\nname each point's model); a non-dominated filter gives the front "
        "(risk against time, exact).\nThe table marks the knee, the point farthest from the "
        "chord between the fastest and the\nsafest point.  With --workers or --scheduler the weights are split "
        "into chunks, each\nwarm-started along its own run (the same front within solver "
        "tolerance).\n\n"
        "exit codes: 0 front found; 1 the front is empty or holds a point with a FALLBACK or "
        "worse\nstatus (failed solves off the front are only counted in the output); 2 bad "
        "input.")


def _sweep(args: argparse.Namespace) -> int:
    prob = load_problem(args.problem)
    names = ("front.csv", "front.json", "front.png")
    outputs = [args.out / n for n in names]
    _check_outputs(outputs + ([args.report] if args.report is not None else []), args.force)
    fit = _fit_args(args)
    if fit and args.report is None:
        raise ValidationError("--max-pieces/--fit-tolerance", "apply to the --report's "
                              "Crazyflie export only", "no --report")
    options = ({"solver_options": {"max_iter": args.max_iter}}
               if args.max_iter is not None else None)
    with _executor(args, pool=False) as executor:
        front = _sweep_function()(prob, n=args.n, model=args.model, nodes=args.nodes,
                                  executor=executor, workers=args.workers,
                                  n_budgets=args.budgets, progress=Progress(f"sweep {prob.name}"),
                                  planner_options=options)
    with staged(args.out) as stage:
        front.to_csv(stage / names[0])
        front.to_json(stage / names[1])
        save_figure(front.plot(), stage / names[2])
    if args.report is not None and front.points:      # an empty front has nothing to draw
        report(prob, front=front, out=args.report, problem_file=args.problem,
               options=ReportOptions(max_pieces=args.max_pieces,
                                     fit_tolerance=args.fit_tolerance))
        outputs.append(args.report)
    knee = front.knee()
    rows = [{"model": _model_of(p), "time": p.time, "risk": p.risk, "energy": p.energy,
             "reaches_goal": _reaches_goal(prob, p), "status": status_name(p),
             "class": str(getattr(p, "homotopy", "") or ""),
             "knee": "<- knee" if p is knee else ""}
            for p in front.points]
    bad_front = [p for p in front.points if _bad_point(p)]
    bad_all = sum(1 for p in front.all if _bad_point(p))
    missed = [r for r in rows if r["reaches_goal"] is False]
    code = EXIT_FALLBACK if not front.points or bad_front or missed else EXIT_OK
    if args.json:
        _out(json.dumps({"problem": prob.name, "front": rows, "files": [str(o) for o in outputs],
                         "fallback_solves": bad_all, "exit_code": code, "stats": front.stats},
                        indent=2, default=str))
    else:
        n = len(front.points)
        _out(f"{prob.name}: {n} point{'' if n == 1 else 's'} on the front "
             f"({front.stats['solves']} solves, {front.stats['seconds']:.1f} s)")
        print_table(rows, [("model", "model"), ("time", "time s"), ("risk", "risk (exact)"),
                           ("energy", "energy J"), ("reaches_goal", "reaches goal"),
                           ("status", "status"), ("class", "class"), ("knee", "knee")])
        if bad_all:
            _out(f"{bad_all} of {len(front.all)} solves ended FALLBACK or worse"
                 + (f", {len(bad_front)} of them on the front: exit code 1" if bad_front
                    else " (none on the front)")
                 + ".\nA FALLBACK sweep point returns its warm start or seed: IPOPT failed, "
                   "or its point was worse in the exact objective by more than the smoothed "
                   "risk's 0.1 % resolution.")
        if missed:
            _out(f"{len(missed)} point(s) of the front do NOT reach the goal: exit code 1")
        for o in outputs:
            _out(f"wrote {o}")
    return code


def _reaches_goal(prob: Any, point: Any) -> bool | None:
    """Whether a front point's trajectory ends at the goal (None: no trajectory to measure)."""
    traj = getattr(point, "trajectory", None)
    if traj is None:
        return None
    return goal_reached(prob, traj.sample(np.array([traj.t[-1]]))[0, :2])[0]


def _bad_point(res: Any) -> bool:
    """A sweep solution with a FALLBACK or worse status, or one that failed verification."""
    report = getattr(res, "report", None)
    st = res.status
    return _bad_status(st.is_fallback or not st.has_solution, bool(getattr(report, "ok", True)))


COMMAND = Command("sweep", "Pareto front of exact risk against flight time (weighted sums and "
                  "risk budgets)", _sweep_args, _sweep)
