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

Issue 15's rows (levers for real-time planning, each measured whether kept or not):

- the cold plan's breakdown (seeds, NLP builds, IPOPT time, ms per IPOPT iteration);
- the smoothing time of every automatic seed (the multi-start's seed cost);
- warm re-solves for the weights ``{"risk": w, "time": 1, "energy": 0}``, w = 0.5, 2, 5
  (target 50 ms) and a 20-point weighted-sum sweep warm-started in turn after the first plan
  (target 5 s);
- IPOPT+MUMPS against FATROP (``PlannerOptions(solver="fatrop")``, the stage-wise NLP of
  :mod:`riskopt.trajopt.ocp.stagewise`) on every shipped problem with its own vehicle: one
  quadrotor NLP (N = 20) from the straight-line start, iterations, ms per iteration, status.

Run: ``python examples/benchmarks/bench_nlp.py [--quick] [--out FILE]`` (``--out`` writes
the table with the date, load and commit, atomically).
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import format_table, median_time, row

from riskopt._io import atomic_write
from riskopt.dynamics import Trajectory
from riskopt.plan import Planner
from riskopt.problem import load_problem
from riskopt.scenarios import builtin_problems
from riskopt.trajopt.ocp import PlannerOptions, seeds
from riskopt.trajopt.ocp.guesses import _resample

SHIPPED = Path(__file__).resolve().parents[2] / "problems"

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
                build_s=f"{res.build_time:.2f} vs {base.build_time:.2f}",
                seeds_s=f"{res.stats.seed_time:.2f}",
                ipopt_s=f"{res.stats.solve_time:.2f} vs {base.stats.solve_time:.2f}",
                ms_per_iteration=f"{1e3 * res.stats.solve_time / max(res.iterations, 1):.1f} vs "
                                 f"{1e3 * base.stats.solve_time / max(base.iterations, 1):.1f}",
                solver=res.stats.solver)]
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
    if model == "quadrotor":
        rows.extend(realtime_rows(name, nodes, planner, first))
    return rows


def realtime_rows(name: str, nodes: int, planner: Planner, first) -> list[dict]:
    """Issue 15: warm re-solves for other weights, a 20-point sweep, the seeds' cost."""
    rows = []
    ts, its, sts = [], [], []
    for w in (0.5, 2.0, 5.0):
        t0 = time.perf_counter()
        r = planner.solve({"risk": w, "time": 1.0, "energy": 0.0}, warm_start=first)
        ts.append(time.perf_counter() - t0)
        its.append(r.iterations)
        sts.append(r.status.value)
    rows.append(row(f"warm re-solve for other weights, quadrotor ({name})",
                    f"N={nodes}, risk weight 0.5 / 2 / 5, time 1, energy 0",
                    float(np.median(ts)), None, 0.05,
                    each_s=" / ".join(f"{t:.2f}" for t in ts),
                    iterations=" / ".join(str(i) for i in its), status=" / ".join(sts)))
    # a weighted-sum sweep after the first plan: each point warm-started from the previous
    weights = np.geomspace(0.05, 20.0, 20)
    prev, n_ok = first, 0
    t0 = time.perf_counter()
    for w in weights:
        prev = planner.solve({"risk": float(w), "time": 1.0, "energy": 0.0}, warm_start=prev)
        n_ok += int(prev.status.is_optimal)
    rows.append(row(f"20-point sweep after the first plan, quadrotor ({name})",
                    f"N={nodes}, risk weight 0.05..20 (geometric), warm chain",
                    time.perf_counter() - t0, None, 5.0,
                    optimal_or_locally=f"{n_ok}/20"))
    # the seeds: each automatic seed's geometric path and its smoothing
    prob = planner.problem
    parts = []
    for seed_name in seeds.SEED_NAMES:
        t0 = time.perf_counter()
        found = seeds._seed_paths(prob, [seed_name], planner.clearance)
        t1 = time.perf_counter()
        if not found:
            continue
        seeds._smooth_seed(found[0][1], planner.model, prob, planner.clearance,
                           max_length=planner.options.smooth_max_length * planner.ref_length,
                           node_spacing=planner.options.seed_node_spacing)
        parts.append(f"{seed_name} {t1 - t0:.2f}+{time.perf_counter() - t1:.2f}")
    explore = [c for c in first.candidates if c.stage == "explore"]
    final = [c for c in first.candidates if c.stage == "final"]
    rows.append(row(f"seeds and multi-start of the cold plan, quadrotor ({name})",
                    f"N={nodes}", first.stats.seed_time, None, None,
                    seed_path_plus_smoothing_s=", ".join(parts),
                    explore_s=" / ".join(f"{c.seed} {c.solve_time:.2f} ({c.iterations} it)"
                                         for c in explore),
                    final_s=" / ".join(f"{c.seed} {c.solve_time:.2f} ({c.iterations} it)"
                                       for c in final)))
    return rows


def _one_solve(path: str, solver: str, nodes: int, queue) -> None:
    """Child process: one quadrotor NLP solve of a shipped problem from the straight-line
    start (the same bounds and parameters for both solvers); puts its figures on ``queue``."""
    prob = load_problem(path)
    planner = Planner(prob, model="quadrotor", nodes=nodes,
                      options=PlannerOptions(solver=solver))
    guess = straight_guess(planner, nodes)
    spec = planner._spec(planner.model.kind, nodes, prob.objective.per.value, guess.duration)
    stats = {"build_time": 0.0}
    nlp = planner._nlp(spec, stats)
    X, U = _resample(guess, planner.model, nodes)
    w0 = nlp.pack(X, U, guess.duration)
    p = planner._params(prob.objective, False, guess.duration, 0.005)
    bounds = nlp.bounds(planner._bc(planner.model))
    raw = nlp.solve_fatrop(w0, p, bounds) if solver == "fatrop" else nlp.solve(w0, p, bounds)
    queue.put((raw.status, raw.iterations, raw.time, float(raw.w[nlp.i_T]), stats["build_time"]))


def solver_rows(nodes: int = 20, limit: float = 30.0) -> list[dict]:
    """IPOPT+MUMPS against FATROP: one quadrotor NLP per shipped problem (own vehicle) from
    the straight-line start, each solve in a child process stopped after ``limit`` s (FATROP
    1.1.8 as shipped with casadi can stall inside one iteration, beyond its ``max_iter``)."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    rows = []
    for path in sorted(SHIPPED.glob("*.yaml")):
        out = {}
        for solver in ("ipopt", "fatrop"):
            queue = ctx.Queue()
            proc = ctx.Process(target=_one_solve, args=(str(path), solver, nodes, queue))
            t0 = time.perf_counter()
            proc.start()
            proc.join(limit)
            if proc.is_alive():
                proc.kill()
                proc.join()
                out[solver] = (f"stalled (killed after {limit:.0f} s)", None, None, None, None)
            else:
                out[solver] = queue.get() if not queue.empty() else \
                    (f"crashed (exit {proc.exitcode})", None, None, None, None)
            out[solver] += (time.perf_counter() - t0,)

        def fig(v, fmt):
            return "-" if v is None else format(v, fmt)

        (si, ii, ti, Ti, bi, wi), (sf, jf, tf, Tf, bf, wf) = out["ipopt"], out["fatrop"]
        rows.append(row(f"NLP solver FATROP vs IPOPT, quadrotor ({path.stem})",
                        f"N={nodes}, own vehicle, straight-line start",
                        tf if tf is not None else wf, ti if ti is not None else wi, None,
                        iterations=f"{fig(jf, 'd')} vs {fig(ii, 'd')}",
                        ms_per_iteration=(f"{1e3 * tf / max(jf, 1):.1f}" if jf else "-")
                        + " vs " + (f"{1e3 * ti / max(ii, 1):.1f}" if ii else "-"),
                        status=f"{sf} vs {si}",
                        flight_time=f"{fig(Tf, '.2f')} vs {fig(Ti, '.2f')} s",
                        build_s=f"{fig(bf, '.2f')} vs {fig(bi, '.2f')}"))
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
    rows.extend(solver_rows(10 if quick else 20))
    return rows


def main() -> None:
    import os
    import platform
    import subprocess

    logging.basicConfig(level=logging.WARNING)
    quick = "--quick" in sys.argv
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    rows = run(quick=quick)
    table = format_table(rows)
    print(table)
    if "--out" in sys.argv:
        out = Path(sys.argv[sys.argv.index("--out") + 1])
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=Path(__file__).parent).stdout.strip()
        head = (f"# bench_nlp.py{' --quick' if quick else ''}\n\n"
                f"Written by `python examples/benchmarks/bench_nlp.py"
                f"{' --quick' if quick else ''} --out {out.name}` at commit {commit} "
                f"({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}), {os.cpu_count()} "
                f"cores, Python {platform.python_version()}; load average "
                f"{load0[0]:.2f} at the start, {os.getloadavg()[0]:.2f} at the end; "
                f"{time.perf_counter() - t0:.0f} s.\n\n")
        atomic_write(out, head + table + "\n")


if __name__ == "__main__":
    main()
