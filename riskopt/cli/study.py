"""``riskopt study``: the paper's Section VI study, strategies compared on risk, time and
battery over the companion code's configurations."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .. import study
from ._common import (
    _POSITIVE,
    EXIT_OK,
    Command,
    Progress,
    _add_parallel_args,
    _check_outputs,
    _executor,
    _out,
)

__all__ = ["COMMAND"]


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
        "fig11.png, paper.md (the\ncomparison with the paper's Section VI) and report.html.  The full "
        "study is hundreds of configurations:\nspread it with --workers or --scheduler.\n\n"
        "exit codes: 0 done; 2 bad input (e.g. existing files in --out without --force).")


def _study(args: argparse.Namespace) -> int:
    cfg = study.StudyConfig.quick() if args.quick else study.StudyConfig()
    if args.seeds is not None:
        cfg = cfg.replace(seeds=args.seeds)
    names = ["runs.csv", "summary.md", "fig11.png", "paper.md", "report.html"]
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


COMMAND = Command("study", "the paper's Section VI study: strategies compared on risk, time and "
                  "battery over the companion code's configurations", _study_args, _study)
