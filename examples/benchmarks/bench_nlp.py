"""Benchmark: the CasADi NLP planner on the Fig. 10 overlap problem and the companion scenario.

Both problems are flown by the rpg-quad (the companion scenario's swarmlab-quad is replaced),
with N = 100 intervals (N = 40 with ``--quick``).

Ours
    ``plan`` cold: a fresh :class:`~riskopt.plan.Planner` (NLP builds included), all the
    automatic seeds smoothed and evaluated, point-mass exploration with continuation, the
    quadrotor polish and its verification.  Then a warm re-solve with new weights
    (``Planner.solve(weights, warm_start=previous)``: primal-dual warm start, no rebuild).
Baseline, in the same run
    What rpg_time_optimal does: one IPOPT solve of the same NLP from a straight-line
    interpolation (positions linear from S to T over ``T0 = |ST| / (0.5 v_max)``, constant
    velocity, hover attitude and thrust), no seeds, no continuation -- cold (build included) for
    the cold row, and with the NLP already built for the warm row.

The derivative kernels are compiled once per machine and vehicle (cached on disk); one
extra row times the very first plan on an empty cache, compile included.

Targets: cold plan <= 10 s, warm re-solve <= 0.5 s (medians).  The iterations, flight time,
exact risk and objective of both are reported.

Point-mass rows (the same vehicle's point-mass model, same N) are printed for reference.

Run: ``python examples/benchmarks/bench_nlp.py [--quick]``.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import format_table, median_time, row

from riskopt.dynamics import Trajectory
from riskopt.plan import Planner
from riskopt.scenarios import builtin_problems

CASES = ("paper-fig10-overlap", "companion-14-fixed")
NEW_WEIGHTS = ({"risk": 2.0}, {"risk": 0.5}, {"risk": 1.0, "energy": 1e-3})


def straight_guess(planner: Planner, nodes: int) -> Trajectory:
    """rpg_time_optimal's initial guess: straight-line interpolation at hover (not flyable)."""
    p = planner.problem
    model = planner.model
    S, G = p.endpoints()
    L = float(np.hypot(*(G - S)))
    T0 = L / (0.5 * planner.vehicle.max_speed)
    t = np.linspace(0.0, T0, nodes + 1)
    s = t / T0
    x = np.tile(model.hover_state([0.0, 0.0, p.altitude]), (nodes + 1, 1))
    x[:, 0:2] = S + s[:, None] * (G - S)
    x[1:-1, 3:5] = (G - S) / T0
    u = np.tile(model.hover_input(), (nodes, 1))
    return Trajectory(t, x, u, model)


def problem(name: str):
    return builtin_problems()[name].replace(vehicle="rpg-quad")


def bench_case(name: str, model: str, nodes: int, repeats: int) -> list[dict]:
    """Cold plan and warm re-solves of one problem, against straight-line starts."""
    prob = problem(name)
    state: dict = {}

    def ours():
        planner = Planner(prob, model=model, nodes=nodes)
        res = planner.solve()
        state["planner"], state["res"] = planner, res
        return res

    def baseline():
        planner = Planner(prob, model=model, nodes=nodes)
        out = planner.solve(warm_start=straight_guess(planner, nodes))
        state["base_planner"] = planner
        return out

    t_ours, res = median_time(ours, repeats=repeats, warmup=0)
    t_base, base = median_time(baseline, repeats=repeats, warmup=0)
    rows = [row(f"plan cold, {model} ({name})", f"N={nodes}, k={len(prob.zones)}", t_ours, t_base,
                10.0, iterations=f"{res.iterations} vs {base.iterations}",
                objective=f"{res.objective:.2f} vs {base.objective:.2f}",
                flight_time=f"{res.time:.2f} vs {base.time:.2f} s",
                risk=f"{res.risk:.3g} vs {base.risk:.3g}",
                status=f"{res.status.value} vs {base.status.value}",
                build_s=f"{res.build_time:.2f} vs {base.build_time:.2f}")]
    # warm re-solves with new weights (no rebuild) against straight-line starts (NLP built)
    planner, first = state["planner"], state["res"]
    bp = state["base_planner"]
    guess = straight_guess(bp, nodes)
    ours_t, ours_it, ours_obj, base_t, base_it, base_obj = [], [], [], [], [], []
    for w in NEW_WEIGHTS:
        t0 = time.perf_counter()
        r = planner.solve(w, warm_start=first)
        ours_t.append(time.perf_counter() - t0)
        ours_it.append(r.iterations)
        ours_obj.append(r.objective)
        t0 = time.perf_counter()
        b = bp.solve(w, warm_start=guess)
        base_t.append(time.perf_counter() - t0)
        base_it.append(b.iterations)
        base_obj.append(b.objective)
    rows.append(row(f"warm re-solve, {model} ({name})", f"N={nodes}, 3 weights",
                    float(np.median(ours_t)), float(np.median(base_t)), 0.5,
                    iterations=f"{int(np.median(ours_it))} vs {int(np.median(base_it))}",
                    objective=" / ".join(f"{a:.2f} vs {b:.2f}"
                                         for a, b in zip(ours_obj, base_obj))))
    return rows


def fresh_cache_row(name: str, nodes: int) -> dict:
    """The very first quadrotor plan on a machine: the per-interval kernels are compiled."""
    import os
    import tempfile

    from riskopt.trajopt.ocp import _structured

    prob = problem(name)
    old = os.environ.get("RISKOPT_CACHE_DIR")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["RISKOPT_CACHE_DIR"] = tmp
        _structured._LOADED.clear()
        try:
            t0 = time.perf_counter()
            res = Planner(prob, model="quadrotor", nodes=nodes).solve()
            elapsed = time.perf_counter() - t0
        finally:
            if old is None:
                os.environ.pop("RISKOPT_CACHE_DIR", None)
            else:
                os.environ["RISKOPT_CACHE_DIR"] = old
            _structured._LOADED.clear()
    return row(f"plan cold on a fresh kernel cache, quadrotor ({name})",
               f"N={nodes}, k={len(prob.zones)}", elapsed, None, None,
               build_s=f"{res.build_time:.2f} (C compile of the kernels included)",
               status=res.status.value)


def run(quick: bool = False) -> list[dict]:
    """Benchmark rows (see ``_common.row``); ``quick`` uses N = 40 and single runs.

    The quadrotor rows are the benchmark; the point-mass rows (same vehicle, same N) are for
    reference.
    """
    nodes = 40 if quick else 100
    repeats = 1 if quick else 3
    rows: list[dict] = [fresh_cache_row(CASES[0], nodes)]
    for name in CASES:
        for model in ("quadrotor", "point-mass"):
            rows.extend(bench_case(name, model, nodes, repeats))
    return rows


def main() -> None:
    logging.basicConfig(level=logging.WARNING)
    quick = "--quick" in sys.argv
    rows = run(quick=quick)
    print(format_table(rows))


if __name__ == "__main__":
    main()
