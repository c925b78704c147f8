"""Benchmark: the time of each receding-horizon replan, in closed loop (issue 15).

Scenarios (simulated flights, the replanner at 10 Hz, the SE(3) tracking controller in a 3 m/s
wind, the vehicle 5 % heavier than its controller believes):

``storm``
    ``examples/replanning.py``: a storm cell pops up across the route at t = 1.5 s, grows at
    t = 3 s and then drifts towards the drone (a moving zone whose drift the replanner knows
    and predicts).
``pop-up``
    ``tests/test_replan.py``'s scenario: a storm cell pops up across the route at t = 1.5 s
    and stays.

Each flight is flown ``repeats`` times; the distribution of :attr:`ReplanStep.wall_time`
(the whole :meth:`Replanner.step`: guidance path, NLP, fallbacks, the plan) is reported with
its median, 90th percentile and maximum, and the machine's load average (``os.getloadavg``)
before and after.  Targets: every step <= 100 ms, median <= 30 ms.  The storm flights are
flown with both NLP solvers (the default SQP method, and IPOPT); there is no baseline run of
another replanner.  The levers section re-solves the default's NLP calls of one storm flight
from the same warm starts with IPOPT and with FATROP (the same NLP written stage by stage).

Run: ``python examples/benchmarks/bench_replan.py [--quick]`` (writes
``examples/benchmarks/bench_replan.md``; ``--quick`` flies each scenario once and prints only).
"""

from __future__ import annotations

import logging
import math
import os
import platform
import runpy
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import format_table, row  # noqa: E402

import riskopt  # noqa: E402
from riskopt.replan import ReplanOptions, fly, horizon  # noqa: E402

EXAMPLE = runpy.run_path(str(HERE.parent / "replanning.py"), run_name="bench_replan_example")
POPUP = riskopt.CircleZone([32.0, 0.5], 6.0)


def popup_zones(t: float) -> list:
    known = [riskopt.CircleZone(*EXAMPLE["KNOWN"])]
    return known + [POPUP] if t >= 1.5 else known


SCENARIOS = {"storm": EXAMPLE["zones_at"], "pop-up": popup_zones}


def flights(name: str, repeats: int, solver: str = "sqp") -> list:
    """``repeats`` closed-loop flights of a scenario, each with a fresh replanner."""
    out = []
    for _ in range(repeats):
        rp = riskopt.Replanner(EXAMPLE["problem"](), horizon=3.0,
                               options=ReplanOptions(solver=solver))
        out.append((rp, fly(rp, zones=SCENARIOS[name])))
    return out


def distribution_rows(name: str, runs: list, load: tuple[float, float],
                      solver: str = "sqp") -> list[dict]:
    steps = [s for _, f in runs for s in f.steps]
    wall = np.array([s.wall_time for s in steps])
    changed = np.array([s.wall_time for s in steps if s.zones_changed])
    budget = runs[0][0].options.budget
    statuses = {}
    for s in steps:
        statuses[s.status.value] = statuses.get(s.status.value, 0) + 1
    flown = runs[0][1]
    notes = {"p90_s": float(np.percentile(wall, 90)), "max_s": float(wall.max()),
             "steps": len(wall), "over_budget": int(np.sum(wall > budget)),
             "statuses": ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())),
             "arrived": all(f.arrived for _, f in runs),
             "flown_risk": max(f.risk for _, f in runs),
             "load": f"{load[0]:.2f} -> {load[1]:.2f}"}
    name = f"{name}, {solver}"
    rows = [row(f"replan step, {name} (all steps)", f"{len(runs)} flights of "
                f"{flown.times[-1]:.1f} s", float(np.median(wall)), None, 0.030, **notes)]
    if len(changed):
        rows.append(row(f"replan step, {name} (steps whose zones changed)", f"{len(changed)} steps",
                        float(np.median(changed)), None, None,
                        p90_s=float(np.percentile(changed, 90)), max_s=float(changed.max()),
                        load=notes["load"]))
    rows.append(row(f"replan step, {name}: the maximum", "every step", float(wall.max()), None,
                    0.100, load=notes["load"]))
    return rows


# ----------------------------------------------------------------------------- levers

def recorded_solves() -> tuple[list, object]:
    """The NLP calls of one storm flight (their arguments and IPOPT's solution)."""
    calls = []
    orig = horizon.HorizonNLP.solve

    def rec(self, *args, **kw):
        out = orig(self, *args, **kw)
        calls.append((args, out))
        return out

    horizon.HorizonNLP.solve = rec
    try:
        rp = riskopt.Replanner(EXAMPLE["problem"](), horizon=3.0)
        fly(rp, zones=EXAMPLE["zones_at"])
    finally:
        horizon.HorizonNLP.solve = orig
    return calls, rp


def stagewise(rp):
    """The same NLP written stage by stage for FATROP: the state is ``[p, v, f]``, the control
    ``f'`` (the input is linear between nodes as in :mod:`riskopt.replan.horizon`), the first
    state fixed by an equality of stage 0.  Returns ``(nlp dict, lbg, ubg, pack)``."""
    import casadi as ca

    opts, veh = rp.options, rp.model.vehicle
    N, K, h = opts.nodes, opts.zone_slots, opts.interval
    gvec = ca.DM([0, 0, veh.gravity])
    cd = veh.drag_coefficient

    def fdyn(x, u):
        return ca.vertcat(x[3:6], u - gvec - cd * x[3:6])

    xs, c = ca.SX.sym("x", 9), ca.SX.sym("c", 3)
    fa = xs[6:9]
    fb = fa + h * c
    fm, pv = 0.5 * (fa + fb), xs[:6]
    k1 = fdyn(pv, fa)
    k2 = fdyn(pv + 0.5 * h * k1, fm)
    k3 = fdyn(pv + 0.5 * h * k2, fm)
    k4 = fdyn(pv + h * k3, fb)
    F = ca.Function("F", [xs, c], [ca.vertcat(pv + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), fb)])
    X = [ca.SX.sym(f"x{k}", 9) for k in range(N + 1)]
    U = [ca.SX.sym(f"u{k}", 3) for k in range(N)]
    pref, vref = ca.SX.sym("pref", 3, N + 1), ca.SX.sym("vref", 3, N + 1)
    zp, x0p = ca.SX.sym("z", horizon.ZONE_PARAMS, K), ca.SX.sym("x0p", 9)
    back = 1 - opts.backoff
    tan2 = math.tan(min(veh.max_tilt * back, math.pi / 2 - 1e-6)) ** 2

    def keepout(px, py, tau):
        cx, cy = zp[0, :] + tau * zp[4, :], zp[1, :] + tau * zp[5, :]
        r = ca.fmax(zp[2, :] + tau * zp[6, :], 0)
        d = ca.sqrt((px - cx) ** 2 + (py - cy) ** 2 + 1e-6)
        return ca.dot(zp[3, :], ca.fmax(r + opts.clearance - d, 0) ** 2)

    cost, g, lbg, ubg, w = 0, [], [], [], []
    for k in range(N + 1):
        q = opts.position_weight * (opts.terminal_weight if k == N else 1)
        cost += q * (ca.sumsqr(X[k][0:3] - pref[:, k])
                     + opts.velocity_weight * ca.sumsqr(X[k][3:6] - vref[:, k]))
        if k >= 1:
            cost += opts.keepout_weight * keepout(X[k][0], X[k][1], k * h)
        w.append(X[k])
        if k < N:
            w.append(U[k])
            cost += opts.jerk_weight * h * ca.sumsqr(U[k])
            pm = 0.5 * (X[k][0:3] + X[k + 1][0:3]) + h / 8 * (X[k][3:6] - X[k + 1][3:6])
            cost += opts.keepout_weight * keepout(pm[0], pm[1], (k + 0.5) * h)
            g.append(X[k + 1] - F(X[k], U[k]))
            lbg, ubg = lbg + [0] * 9, ubg + [0] * 9
        if k == 0:
            g.append(X[0] - x0p)
            lbg, ubg = lbg + [0] * 9, ubg + [0] * 9
        else:
            v, u = X[k][3:6], X[k][6:9]
            g += [ca.sumsqr(v), ca.sumsqr(u), tan2 * u[2] ** 2 - u[0] ** 2 - u[1] ** 2]
            lbg += [-ca.inf, (veh.thrust_accel_min / back) ** 2, 0]
            ubg += [(veh.max_speed * back) ** 2, (veh.thrust_accel_max * back) ** 2, ca.inf]
    par = ca.vertcat(ca.vec(pref), ca.vec(vref), ca.vec(zp), x0p)

    def pack(args):
        x0, u0, gx, gu, params = args
        st = np.hstack([gx, gu])
        cc = np.diff(gu, axis=0) / h
        wv = np.concatenate([np.concatenate([st[k], cc[k]]) if k < N else st[k]
                             for k in range(N + 1)])
        return wv, np.concatenate([params, x0, u0])

    return ({"x": ca.vertcat(*w), "p": par, "f": cost, "g": ca.vertcat(*g)},
            np.array(lbg, float), np.array(ubg, float), pack)


def lever_rows(quick: bool) -> list[dict]:
    """The default (SQP) solves of one storm flight, re-solved from the same warm starts by
    IPOPT (without the previous multipliers, which these calls do not carry) and by FATROP."""
    import casadi as ca

    calls, rp = recorded_solves()
    if quick:
        calls = calls[::4]
    base_t = np.array([out.solve_time for _, out in calls])
    base_it = np.array([out.iterations for _, out in calls])
    rows = [row("NLP solve, SQP + qrqp warm (the default, in flight)", f"{len(calls)} solves",
                float(np.median(base_t)), None, None, p90_s=float(np.percentile(base_t, 90)),
                iterations=float(np.median(base_it)), load=f"{os.getloadavg()[0]:.2f}",
                kept="yes")]
    ip = horizon.HorizonNLP(rp.model.vehicle, replace(rp.options, solver="ipopt"), rp._box)
    times, iters, ok = [], [], 0
    for args, _ in calls:
        out = ip.solve(*args)
        times.append(out.solve_time)
        iters.append(out.iterations)
        ok += out.converged
    rows.append(_lever("IPOPT, same warm starts (primal only)", calls, times, iters, ok, base_t))
    nlp, lbg, ubg, pack = stagewise(rp)
    solver = ca.nlpsol("lever", "fatrop", nlp, {
        "print_time": False, "error_on_fail": False, "expand": True,
        "structure_detection": "auto", "equality": [bool(a == b) for a, b in zip(lbg, ubg)],
        "fatrop": {"print_level": 0, "max_iter": rp.options.max_iter, "tol": 1e-6,
                   "mu_init": 1e-3}})
    vm = rp.model.vehicle.max_speed
    times, iters, ok = [], [], 0
    for args, _ in calls:
        wv, p = pack(args)
        lbx, ubx = np.full(len(wv), -np.inf), np.full(len(wv), np.inf)
        for k in range(rp.options.nodes + 1):
            lbx[12 * k + 3:12 * k + 6], ubx[12 * k + 3:12 * k + 6] = -vm, vm
        t0 = time.perf_counter()
        solver(x0=wv, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        times.append(time.perf_counter() - t0)
        st = solver.stats()
        iters.append(st.get("iter_count", 0))
        ok += bool(st.get("success", False))
    rows.append(_lever("FATROP, stage-wise NLP (no warm start in CasADi's interface)", calls,
                       times, iters, ok, base_t))
    return rows


def _lever(name, calls, times, iters, ok, base_t) -> dict:
    t = np.array(times)
    return row(f"NLP solve, {name}", f"{len(calls)} solves", float(np.median(t)),
               float(np.median(base_t)), None, p90_s=float(np.percentile(t, 90)),
               iterations=float(np.median(iters)), converged=f"{ok}/{len(calls)}",
               load=f"{os.getloadavg()[0]:.2f}", kept="no")


def run(quick: bool = False) -> list[dict]:
    """Benchmark rows (see ``_common.row``)."""
    repeats = 1 if quick else 3
    rows: list[dict] = []
    for name, solver in (("storm", "sqp"), ("storm", "ipopt"), ("pop-up", "sqp")):
        before = os.getloadavg()[0]
        runs = flights(name, repeats, solver)
        rows.extend(distribution_rows(name, runs, (before, os.getloadavg()[0]), solver))
    rows.extend(lever_rows(quick))
    return rows


def main() -> None:
    logging.basicConfig(level=logging.WARNING)
    quick = "--quick" in sys.argv
    rows = run(quick=quick)
    table = format_table(rows)
    print(table)
    if not quick:
        text = (f"# bench_replan\n\nWritten by `python examples/benchmarks/bench_replan.py` on "
                f"{time.strftime('%Y-%m-%d %H:%M')}, {platform.python_version()}, "
                f"{os.cpu_count()} cores, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', '-')}"
                f"; the load average (1 min) is in each row: the machine is shared, and the "
                f"times scale with it.\n\nSeconds; `median s` of each replan step (or NLP "
                f"solve); targets: median <= 0.030 s, every step <= 0.100 s.\n\n{table}\n")
        out = HERE / "bench_replan.md"
        tmp = out.with_suffix(".md.tmp")
        tmp.write_text(text)
        os.replace(tmp, out)


if __name__ == "__main__":
    main()
