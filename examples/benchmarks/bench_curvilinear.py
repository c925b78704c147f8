"""Benchmark of the curvilinear planners (``bug_path``, ``safest_path``) on seeded disk families.

Families (seeded, the same density at every size: a square of side ``1000 sqrt(k / 10^4)`` m):

* ``sparse``  -- pairwise disjoint disks, one per cell of a jittered grid (radius 15-35 % of the
  cell);
* ``overlap`` -- uniform random centres, radii 2-6 m (about 40 % of the square covered, in
  clusters).

S is on the left side, T on the right side; zones that contain S or T are dropped.

Each row times a planner (median of repeated runs, exposure included) against a baseline run
in the same process and checks that both give the same path length:

* ``bug_path[paper]``: a naive Algorithm 2 that tests every zone at every step;
* ``bug_path[boundary]``: the same boundary walk with no spatial index (every disk tested for
  each circle visited);
* ``safest_path``: the same A* with no STRtree and no upper-bound pruning (every disk tested
  against every tangent segment of every circle reached).

``ratio`` is ``baseline_s / median_s`` (the speed-up).  Targets: ``bug_path`` with k = 10^4 in
<= 1 s; ``safest_path`` with k = 200 in <= 1 s and k = 1000 in <= 15 s.

The ``huge`` row is issue 19's case: 10^4 zones (radii 20-60 m, uniform centres) on a 10 km
terrain, ``plan_path(problem, "safest")`` with the default clearance (one run: it is the
exact zero-risk graph until :data:`~riskopt.planners.graph.ZERO_RISK_SEGMENTS` segment tests,
then the local graph, which the row's ``degraded`` column says).  Its baseline, in the same
process, is ``plan_path(problem, "boundary")`` on the same problem (boundary following, the
cheap zero-risk planner; ``same_path`` is False, the row's ``length_vs_baseline`` is the
safest path's length over the boundary path's).  Target 60 s (it took minutes before the
segment pieces, and crashed before the clearance cap).

Exactness columns: ``same_path`` (the planner and its baseline give the same length, to 1e-9
relative), ``exposure`` (exact linear exposure of the planner's path) and ``zero_risk``
(``exposure <= 1e-12``; expected everywhere but Algorithm 2 on overlapping disks, whose arcs may
cross other zones).

Run ``python examples/benchmarks/bench_curvilinear.py [--quick]``; ``run(quick)`` returns the rows
(keys ``benchmark, size, median_s, baseline_s, ratio, target_s, met, same_path, exposure,
zero_risk``) for ``run_all.py``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from riskopt.exposure import path_exposure
from riskopt.geometry import Arc, Path, Straight
from riskopt.planners import curvilinear as cv
from riskopt.zones import ZoneSet


def family(kind: str, k: int, seed: int = 0):
    """Centres (k', 2), radii (k',), S, T, side of a seeded family (k' <= k: zones holding S or T
    are dropped)."""
    rng = np.random.default_rng(seed)
    side = 1000.0 * math.sqrt(k / 1e4)
    if kind == "sparse":
        m = math.ceil(math.sqrt(k))
        sp = side / m
        grid = (np.stack(np.meshgrid(np.arange(m), np.arange(m)), -1).reshape(-1, 2)[:k] + 0.5) * sp
        r = rng.uniform(0.15, 0.35, k) * sp
        c = grid + (0.5 * sp - r)[:, None] * rng.uniform(-1, 1, (k, 2))
    elif kind == "overlap":
        c = rng.uniform(0, side, (k, 2))
        r = rng.uniform(2.0, 6.0, k)
    else:
        raise ValueError(f"family must be 'sparse' or 'overlap', got {kind!r}")
    S = np.array([0.0, side * rng.uniform(0.3, 0.7)])
    T = np.array([side, side * rng.uniform(0.3, 0.7)])
    keep = (np.hypot(*(c - S).T) > r + 1e-6) & (np.hypot(*(c - T).T) > r + 1e-6)
    return c[keep], r[keep], S, T, side


def naive_paper(zs: ZoneSet, S: np.ndarray, T: np.ndarray) -> float:
    """Algorithm 2, testing every zone at every step (no index); returns the path length."""
    C, R = zs.centers, zs.radii
    L = float(np.hypot(*(T - S)))
    u = (T - S) / L
    eps = 1e-12 * max(1.0, float(np.abs(C).max() + R.max()))
    done = np.zeros(len(R), dtype=bool)
    pieces: list = []
    s_cur = 0.0
    cur = S
    while True:
        P = S + s_cur * u
        rel = C - P
        foot = rel @ u
        h = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
        half = np.sqrt(np.clip((R - h) * (R + h), 0.0, None))
        s_in, s_out = foot - half, foot + half
        ahead = ~done & (h < R - eps) & (s_in >= -10 * eps) & (s_in < L - s_cur)
        if not ahead.any():
            break
        j = int(np.flatnonzero(ahead)[np.argmin(s_in[ahead])])
        done[j] = True
        if s_out[j] > L - s_cur + 10 * eps:          # contains T: keep straight
            s_cur += max(float(s_in[j]), 0.0)
            continue
        A = P + s_in[j] * u
        hs = float(u[0] * rel[j, 1] - u[1] * rel[j, 0])
        psi = math.atan2(half[j], h[j])
        sweep = 2 * psi if hs > 0 else (-2 * psi if hs < 0 else math.pi)   # the shorter arc
        theta = math.atan2(A[1] - C[j, 1], A[0] - C[j, 0])
        if np.hypot(*(A - cur)) > 10 * eps:
            pieces.append(Straight(cur, A))
        pieces.append(Arc(C[j], float(R[j]), theta, sweep))
        s_cur += float(s_out[j])
        cur = S + s_cur * u
    pieces.append(Straight(pieces[-1].end if pieces else S, T))
    path = Path(pieces)
    path_exposure(path, zs)
    return path.length


def _median_time(fn: Callable[[], Any], repeats: int, *, warm: bool = True
                 ) -> tuple[float, Any]:
    """Median wall time of ``fn`` over ``repeats`` runs (after one untimed run) and its value."""
    times, value = [], math.nan
    if warm:
        fn()
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), value


def run(quick: bool = False, *, repeats: int | None = None) -> list[dict]:
    """Run the benchmark; return one row per (family, size, function).

    Parameters
    ----------
    quick : bool
        Small sizes (bug_path k = 10^3, safest_path k = 100) and one repeat: a smoke test.
    repeats : int, optional
        Repeats per timing (default 5, or 1 when quick); baselines use at most 3.
    """
    reps = repeats if repeats is not None else (1 if quick else 5)
    bug_k = 1000 if quick else 10_000
    safe_ks = (100,) if quick else (200, 1000)
    rows: list[dict] = []
    for kind in ("sparse", "overlap"):
        c, r, S, T, _ = family(kind, bug_k)
        zs = ZoneSet.from_circles(c, r)
        pb = cv._prepare(zs, S, T, 0.0, None)
        for mode in (cv.BugMode.PAPER, cv.BugMode.BOUNDARY):
            med, res = _median_time(partial(_bug, pb, mode, True), reps)
            if mode is cv.BugMode.PAPER:
                base, b_len = _median_time(partial(naive_paper, zs, S, T), min(reps, 3))
            else:
                base, b_res = _median_time(partial(_bug, pb, mode, False), min(reps, 3))
                b_len = b_res.length
            rows.append(_row(kind, f"bug_path[{mode.value}]", bug_k, med, base, 1.0,
                             res, b_len))
        for k in safe_ks:
            c, r, S, T, _ = family(kind, k)
            zs = ZoneSet.from_circles(c, r)
            pb = cv._prepare(zs, S, T, 0.0, None)
            med, res = _median_time(partial(_safe, pb, True),
                                    reps if k <= 200 else max(1, min(reps, 3)))
            base, b_res = _median_time(partial(_safe, pb, False),
                                       1 if k > 200 else min(reps, 3), warm=k <= 200)
            rows.append(_row(kind, "safest_path", k, med, base, 1.0 if k <= 200 else 15.0,
                             res, b_res.length))
    if not quick:
        rows.append(huge_row())
    return rows


def huge_problem(k: int = 10_000, seed: int = 0):
    """Issue 19's huge problem: ``k`` zones, radii 20-60 m, on a 10 km square terrain."""
    from riskopt import Problem
    from riskopt.geometry import Rectangle

    rng = np.random.default_rng(seed)
    side = 10_000.0
    c = rng.uniform(0, side, (k, 2))
    r = rng.uniform(20, 60, k)
    S, T = np.array([50.0, 5000.0]), np.array([9950.0, 5000.0])
    keep = (np.hypot(*(c - S).T) > r + 20) & (np.hypot(*(c - T).T) > r + 20)
    return Problem("huge", ZoneSet.from_circles(c[keep], r[keep]), start=S, goal=T,
                   terrain=Rectangle(0, side, 0, side), altitude=30)


def huge_row() -> dict:
    """One run each of the safest path and of boundary following on :func:`huge_problem`."""
    from riskopt.planners.dispatch import plan_path

    prob = huge_problem()
    t0 = time.perf_counter()
    path, raw, status = plan_path(prob, "safest")
    med = time.perf_counter() - t0
    t0 = time.perf_counter()
    b_path, _, _ = plan_path(prob, "boundary")
    base = time.perf_counter() - t0
    exposure = float(path_exposure(path, prob.zones).total)
    return {"benchmark": "curvilinear/huge/safest_path", "family": "huge",
            "function": "safest_path", "size": len(prob.zones), "median_s": med,
            "baseline_s": base, "ratio": base / med if med > 0 else math.inf, "target_s": 60.0,
            "met": bool(med <= 60.0), "same_path": False, "exposure": exposure,
            "zero_risk": bool(exposure <= 1e-12), "status": status,
            "degraded": "degraded" in raw.stats,
            "length_vs_baseline": path.length / b_path.length,
            "segments_tested": raw.stats.get("segments_tested")}


def _bug(pb, mode, index: bool) -> cv.CurvilinearResult:
    return cv._bug(pb, mode, cv.Turn.SHORTER, index=index)


def _safe(pb, fast: bool) -> cv.CurvilinearResult:
    return cv._safest(pb, None, index=fast, prune=fast)


def _row(kind: str, fn: str, k: int, med: float, base: float, target: float,
         res: cv.CurvilinearResult, b_len: float) -> dict:
    return {"benchmark": f"curvilinear/{kind}/{fn}", "family": kind, "function": fn, "size": k,
            "median_s": med, "baseline_s": base, "ratio": base / med if med > 0 else math.inf,
            "target_s": target, "met": bool(med <= target),
            "same_path": bool(math.isclose(res.length, b_len, rel_tol=1e-9)),
            "exposure": float(res.exposure), "zero_risk": bool(res.exposure <= 1e-12)}


def format_table(rows: list[dict]) -> str:
    """The rows as a text table."""
    head = (f"{'family':8s} {'k':>6s} {'function':20s} {'median s':>9s} {'baseline s':>10s} "
            f"{'ratio':>7s} {'target s':>8s} {'met':>4s} {'same':>5s} {'exposure':>9s}")
    lines = [head, "-" * len(head)]
    for row in rows:
        lines.append(f"{row['family']:8s} {row['size']:6d} {row['function']:20s} "
                     f"{row['median_s']:9.4f} {row['baseline_s']:10.4f} {row['ratio']:7.2f} "
                     f"{row['target_s']:8.1f} {'yes' if row['met'] else 'NO':>4s} "
                     f"{'yes' if row['same_path'] else 'NO':>5s} {row['exposure']:9.3g}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, one repeat")
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--huge", action="store_true", help="only the 10^4-zone safest row")
    args = parser.parse_args()
    rows = [huge_row()] if args.huge else run(args.quick, repeats=args.repeats)
    print(format_table(rows))


if __name__ == "__main__":
    main()
