"""``riskopt airspace-demo``: the published-zones problem planned at two departure times (a
Saturday afternoon and evening, UTC), with different results: the festival ground is a hard
no-fly zone only on weekend evenings."""

from __future__ import annotations

import argparse
import json

from ..airspace_demo import DEMO_TIMES, run_airspace_demo
from ._common import EXIT_FALLBACK, EXIT_OK, Command, _out, print_table

__all__ = ["COMMAND"]


def _args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problem", default=None, metavar="FILE",
                   help="a JSON problem file naming zone files (default: "
                        "problems/airspace-riverside.json)")
    p.add_argument("--at", nargs="+", default=list(DEMO_TIMES), metavar="TIME",
                   help="departure times, ISO 8601 with a time zone (default: "
                        + " ".join(DEMO_TIMES) + ")")
    p.add_argument("--no-fly", dest="fly", action="store_false",
                   help="plan and measure the paths only (no smoothing into trajectories)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.epilog = ("examples:\n  riskopt airspace-demo                 # about 90 s (two flights)\n"
                "  riskopt airspace-demo --no-fly --at 2026-06-20T14:00Z 2026-06-21T20:00Z\n\n"
                "Each departure reads the zone file again with its schedules evaluated then (UTC),"
                "\nplans with the safest strategy (hard zones are obstacles) and measures the "
                "path\nexactly against the zones read.  Exit code 1 when a path touches a hard "
                "zone.")


def _run(args: argparse.Namespace) -> int:
    out = run_airspace_demo(args.problem, times=args.at, fly=args.fly)
    code = EXIT_OK if all(r["hard_zones_clear"] for r in out["rows"]) else EXIT_FALLBACK
    if args.json:
        _out(json.dumps({**out, "exit_code": code}, indent=2, default=str))
        return code
    _out(f"{out['problem']}: planned at {len(out['rows'])} departure time(s)")
    rows = [{**r, "hard": ",".join(r["hard"]) or "-", "enters": ",".join(r["enters"]) or "-"}
            for r in out["rows"]]
    print_table(rows, [("departure", "departure (UTC)"), ("zones", "zones"),
                       ("hard", "hard zones"), ("status", "status"), ("length", "length m"),
                       ("time", "time s"), ("risk", "risk (exact)"),
                       ("hard_zones_clear", "clear of hard"), ("enters", "enters")])
    for n in out["notes"]:
        _out(f"note: {n}")
    return code


COMMAND = Command("airspace-demo", "plan the published-zones problem (problems/airspace-"
                  "riverside.json) at two departure times, with different results", _args, _run)
