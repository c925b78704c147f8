"""Replanning in flight: a storm cell pops up across the route, grows and drifts.

An rpg-quad flies 55 m east at 10 m altitude past a zone it knows from the start.  At
t = 1.5 s a storm cell (radius 6 m) appears across its route; at t = 3 s it has grown to 7 m
and from then on drifts south-east at 0.5 m/s towards the drone (a moving zone, its drift
known).  :class:`riskopt.Replanner` re-plans every
0.1 s of simulated time from the flown state, and the SE(3) tracking controller flies each plan
(in a steady 3 m/s wind, 5 % heavier than its controller believes).  The figure shows the flown
path, every replan's predicted path (faded), the risk over time (against the route that ignores
the storm) and each replan's wall time.

Run: ``python examples/replanning.py [--out DIR]`` (writes ``replanning.png`` and
``replanning.json`` in ``examples/replanning/`` by default).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
from pathlib import Path

import numpy as np

import riskopt
from riskopt.replan import fly

KNOWN = ((15.0, -12.0), 4.0)
GOAL = (55.0, 0.0)
APPEAR, GROW = 1.5, 3.0                        # s
DRIFT = np.array([0.35, -0.35])                # m/s, from GROW on


def storm(t: float) -> riskopt.CircleZone | None:
    """The storm cell as it is at time t (None before it appears)."""
    if t < APPEAR:
        return None
    if t < GROW:
        return riskopt.CircleZone([32.0, 0.5], 6.0)
    return riskopt.CircleZone(np.array([32.0, 0.5]) + DRIFT * (t - GROW), 7.0)


def zones_at(t: float) -> list:
    """What the drone is told at time t: the known zone, and from t = 1.5 s the storm cell;
    from t = 3 s on the storm is a moving zone (its drift known, ``velocity``), so the
    replanner predicts where it will be."""
    known = [riskopt.CircleZone(*KNOWN)]
    if t < APPEAR:
        return known
    if t < GROW:
        return known + [storm(t)]
    moving = riskopt.CircleZone(np.array([32.0, 0.5]) - DRIFT * GROW, 7.0,
                                velocity=tuple(DRIFT))
    return known + [moving]


def problem() -> riskopt.Problem:
    return riskopt.Problem("storm-cell", [riskopt.CircleZone(*KNOWN)], start=[0, 0],
                           goal=list(GOAL), altitude=10, vehicle="rpg-quad")


def unreplanned_risk(flight, replanner) -> tuple[np.ndarray, np.ndarray]:
    """Risk over time of the route planned at t = 0 (the straight line, blind to the storm)
    flown at the same speed profile: the exposure the drone would have taken without
    replanning."""
    g = riskopt.replan.guidance.Guidance.plan(zones_at(0.0), replanner.start, replanner.goal,
                                              clearance=replanner.options.clearance)
    dt = 0.02
    n = int(flight.times[-1] / dt) + 1
    p, _ = g.reference(0.0, 0.0, nodes=n - 1, interval=dt, cruise=replanner.cruise,
                       accel=replanner.accel, altitude=replanner.altitude)
    times = dt * np.arange(n)
    risk = np.zeros(n)
    for k in range(1, n):
        zs = riskopt.ZoneSet(zones_at(times[k - 1])).at(times[k - 1])
        risk[k] = riskopt.path_exposure(p[k - 1:k + 1, :2], zs, metric="profile").total
    return times, np.cumsum(risk)


def draw(flight, replanner, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    fig = plt.figure(figsize=(11, 7.5))
    ax = fig.add_subplot(2, 1, 1)
    for plan in flight.plans:
        q = plan.sample(np.linspace(plan.t[0], plan.t[-1], 60))
        ax.plot(q[:, 0], q[:, 1], color="tab:blue", alpha=0.12, lw=0.8)
    ax.plot([], [], color="tab:blue", alpha=0.4, lw=0.8, label="each replan's predicted path")
    end = flight.times[-1]
    for t, style in ((APPEAR, ":"), (GROW, "--")):
        z = storm(t)
        ax.add_patch(Circle(z.center, z.radius, fc="none", ec="tab:red", ls=style, alpha=0.8))
        ax.plot([], [], color="tab:red", ls=style, label=f"storm cell at t = {t:.1f} s")
    z = storm(end)
    ax.add_patch(Circle(z.center, z.radius, fc="tab:red", ec="tab:red", alpha=0.25))
    ax.fill([], [], color="tab:red", alpha=0.25, label=f"storm cell at t = {end:.1f} s "
            f"(drifting {np.hypot(*DRIFT):.2g} m/s)")
    ax.add_patch(Circle(KNOWN[0], KNOWN[1], fc="tab:orange", alpha=0.3, ec="tab:orange"))
    ax.fill([], [], color="tab:orange", alpha=0.3, label="zone known from the start")
    p = flight.positions
    k = int(np.searchsorted(flight.times, APPEAR))
    ax.plot(p[:, 0], p[:, 1], color="k", lw=1.8, label="flown (SE(3) tracking, 3 m/s wind)")
    ax.plot(*p[k, :2], "v", color="tab:red", label=f"storm appears (t = {APPEAR} s)")
    ax.plot(*replanner.start, "go", label="start")
    ax.plot(*replanner.goal, "k*", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Replanning at 10 Hz: {len(flight.plans)} replans, flown risk "
                 f"{flight.risk:.3g}, arrived at the goal: {flight.arrived}")
    ax.legend(fontsize=7, loc="lower left", ncols=2)
    ax.set_ylim(-26, 6)
    ax2 = fig.add_subplot(2, 2, 3)
    t, r = flight.risk_over_time()
    tb, rb = unreplanned_risk(flight, replanner)
    ax2.plot(tb, rb, color="tab:red", ls="--", label="route planned at t = 0, not replanned")
    ax2.plot(t, r, color="k", lw=1.8, label="flown with replanning")
    ax2.axvline(APPEAR, color="tab:red", lw=0.6)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("cumulative risk (linear profile, per m)")
    ax2.legend(fontsize=7)
    ax3 = fig.add_subplot(2, 2, 4)
    st = flight.steps
    wall = np.array([s.wall_time for s in st]) * 1e3
    colors = {"locally-optimal": "tab:green", "suboptimal": "tab:orange",
              "fallback": "tab:red", "braking": "k"}
    for name, c in colors.items():
        sel = [i for i, s in enumerate(st) if s.status.value == name]
        if sel:
            ax3.plot([st[i].time for i in sel], wall[sel], "o", ms=3, color=c, label=name)
    ax3.axhline(replanner.options.budget * 1e3, color="gray", ls=":", label="budget")
    ax3.set_xlabel("time (s)")
    ax3.set_ylabel("replan wall time (ms)")
    ax3.set_title(f"median {np.median(wall):.1f} ms, max {wall.max():.1f} ms "
                  f"(load {os.getloadavg()[0]:.2f})", fontsize=9)
    ax3.legend(fontsize=7)
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)
    plt.close(fig)


def main(out: Path, *, draw_figure: bool = True) -> dict:
    rp = riskopt.Replanner(problem(), horizon=3.0)
    flight = fly(rp, zones=zones_at)
    p = flight.positions[:, :2]
    clearance = min(float(np.min(np.hypot(*(p[k] - storm(t).center)) - storm(t).radius))
                    for k, t in enumerate(flight.times) if storm(t) is not None)
    wall = np.array([s.wall_time for s in flight.steps])
    blind = float(unreplanned_risk(flight, rp)[1][-1])
    summary = {"arrived": flight.arrived, "goal_error_m": flight.goal_error,
               "flight_time_s": float(flight.times[-1]), "replans": len(flight.steps),
               "risk": flight.risk, "min_storm_clearance_m": clearance,
               "risk_without_replanning": blind,
               "statuses": sorted({s.status.value for s in flight.steps}),
               "step_ms": {"median": float(np.median(wall) * 1e3),
                           "p90": float(np.percentile(wall, 90) * 1e3),
                           "max": float(wall.max() * 1e3)},
               "load": os.getloadavg()[0]}
    out.mkdir(parents=True, exist_ok=True)
    if draw_figure:
        draw(flight, rp, out / "replanning.png")
    tmp = out / "replanning.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(tmp, out / "replanning.json")
    logging.getLogger(__name__).info("%s", summary)
    print(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "replanning")
    a = ap.parse_args()
    main(a.out)
