"""``riskopt exposure``: the exposure of the straight start-to-goal line, per zone and in
total, in every metric."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..errors import MetricError
from ..exposure import path_exposure
from ..geometry import Straight
from ..problem import load_problem
from ._common import EXIT_OK, Command, _out

__all__ = ["COMMAND"]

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


def _exposure(args: argparse.Namespace) -> int:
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


COMMAND = Command("exposure", "exposure of the straight start-to-goal line, per zone and in "
                  "total, in every metric", _exposure_args, _exposure)
