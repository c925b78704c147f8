"""``riskopt validate``: check problem files; exit 0 when all are valid, 2 otherwise."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import RiskoptError
from ..problem import PROBLEM_SUFFIXES, load_problem
from ._common import EXIT_BAD_INPUT, EXIT_OK, Command, _out

__all__ = ["COMMAND"]


def _validate_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="problem files (.yaml, .yml, .json, .toml); other files given, such as "
                        "a README matched by a glob, are listed as skipped")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.epilog = ("examples:\n  riskopt validate problems/*\n"
                "  riskopt validate mission.yaml --json\n\n"
                "Every error names the file and the field, e.g. "
                "'bad.yaml: zones[3].radius must be > 0, got -2.0'.")





def _validate(args: argparse.Namespace) -> int:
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


COMMAND = Command("validate", "check problem files; exit 0 when all are valid, 2 otherwise",
                  _validate_args, _validate)
