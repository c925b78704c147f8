"""``riskopt validate``: check problem files; exit 0 when all are valid, 2 otherwise.

Beyond reading each file, it asks :func:`riskopt.planners.dispatch.unsupported_zones` which
strategies cannot plan around the file's zones (the curvilinear ones refuse polygon zones) and
says so: a note when no ``--strategy`` is given, an error (exit 2) for a ``--strategy`` that
cannot handle them.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import RiskoptError
from ..planners.dispatch import Strategy, unsupported_zones
from ..problem import PROBLEM_SUFFIXES, load_problem
from ._common import EXIT_BAD_INPUT, EXIT_OK, Command, _out

__all__ = ["COMMAND"]


def _validate_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="problem files (.yaml, .yml, .json, .toml); other files given, such as "
                        "a README matched by a glob, are listed as skipped")
    p.add_argument("--strategy", action="append", default=None, metavar="NAME",
                   choices=[st.value for st in Strategy],
                   help="also check that this strategy can plan around the file's zones (the "
                        "curvilinear ones, paper, boundary and safest, refuse polygon zones); "
                        "a file it cannot handle is INVALID. Repeatable. Without it, the "
                        "strategies that cannot handle the zones are listed as a note")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")
    p.epilog = ("examples:\n  riskopt validate problems/*\n"
                "  riskopt validate mission.yaml --json\n"
                "  riskopt validate mission.yaml --strategy safest\n\n"
                "Every error names the file and the field, e.g. "
                "'bad.yaml: zones[3].radius must be > 0, got -2.0'.")


def _unsupported(prob, asked: list[str] | None) -> dict[str, str]:
    """Strategy name -> why it cannot plan around ``prob``'s zones (the ``asked`` ones, else
    every strategy)."""
    names = asked if asked else [st.value for st in Strategy]
    out = {}
    for name in dict.fromkeys(names):
        why = unsupported_zones(name, prob.zones)
        if why is not None:
            out[name] = why
    return out


def _validate(args: argparse.Namespace) -> int:
    results = []
    asked = args.strategy
    for f in args.files:
        if Path(f).suffix.lower() not in PROBLEM_SUFFIXES:
            results.append({"file": f, "ok": None, "skipped": "not a problem file (suffix "
                            f"{Path(f).suffix or 'none'}; expected {', '.join(PROBLEM_SUFFIXES)})"})
            continue
        try:
            prob = load_problem(f)
            bad = _unsupported(prob, asked)
            row = {"file": f, "ok": True, "name": prob.name, "zones": len(prob.zones),
                   "unsupported": bad}
            if asked and bad:
                name = next(iter(bad))
                row = {"file": f, "ok": False, "unsupported": bad,
                       "error": f"{f}: {bad[name]} (--strategy {name})"}
            results.append(row)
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
                if r["unsupported"]:
                    names = ", ".join(r["unsupported"])
                    first, why = next(iter(r["unsupported"].items()))
                    why = why.replace(f"for the {first} strategy", "for these strategies")
                    _out(f"note    {r['file']}: strategies {names} cannot plan around its zones: {why}")
            elif r["ok"] is None:
                _out(f"skipped {r['file']}: {r['skipped']}")
            else:
                _out(f"INVALID {r['error']}")
        if not checked:
            _out("no problem file among the files given")
    return EXIT_OK if checked and all(r["ok"] for r in checked) else EXIT_BAD_INPUT


COMMAND = Command("validate", "check problem files; exit 0 when all are valid, 2 otherwise",
                  _validate_args, _validate)
