"""Benchmark: the rectilinear strategies on the "strip" family.

Family "strip": the terrain x in [0, 100], y in [0, 1]; k zones with centres x ~ U(0, 100),
y ~ U(-0.1, 1.1), radii ~ U(0.005, 0.05), weight 1, seed 0 (zones straddle the long sides).

- ``best_offset`` (Algorithm 1, certified to tol 1e-9) for k = 10^3, 10^4, 10^5 against the naive
  baseline, run in the same process: the exposure of 10^4 evenly spaced offsets, each evaluated
  against *all* k zones with the vectorized closed form (no culling, no certificate).  At
  k = 10^5 the naive grid runs on a subset of the offsets and is scaled up linearly (stated).
  The "naive - ours" column is the naive grid's best exposure minus the certified one (>= 0).
- ``best_ray`` (Theorem 4, start (0, 0.5)) on the same sizes, with the same kind of baseline over
  10^4 exit heights; target: within 2x of ``best_offset``, the two timed interleaved (run by
  run) so that their ratio sees the same load.
- ``best_crossing`` certified (tol 1e-6) for k = 100 and 1000; baseline: a naive 100 x 100 grid
  of (y_in, y_out) over all zones.
- ``best_crossing(n_directions=n)``, n = 4, 16, 64, 256, at k = 1000: the paper's scheme, with
  its gap to the certified optimum next to the paper's claimed bound A / n (A = 100).

Targets (2-core machine): best_offset <= 0.05 s, 0.5 s, 5 s for k = 10^3, 10^4, 10^5 and at
k = 10^4 at least 20x faster than the naive grid; best_ray within 2x of best_offset; certified
best_crossing <= 2 s (k = 100) and <= 20 s (k = 1000).

Every row carries the ``tol`` it was certified to; ``gap <= tol * max(1, exposure)`` with status
``optimal`` is the exactness check (tests/test_rectilinear.py runs the quick mode and asserts it).

Run: ``python examples/benchmarks/bench_rectilinear.py [--quick] [--metrics m1,m2,...]``.
``--quick``: k = 10^3, 10^4, segment only, 3 repeats, the naive grids capped at 10^7 line-zone
evaluations (fewer lines, time scaled, stated) and the crossing section at k = 100 only.
``--metrics``: run these metrics at every size of the one-dimensional section (default: segment,
and at k = 10^4 segment, linear and chord).  The module's ``run(quick, repeats=None,
metrics=None)`` returns the rows for ``run_all.py``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import format_table, median_time, row

from riskopt.exposure import crossing
from riskopt.geometry import Rectangle
from riskopt.planners import best_crossing, best_offset, best_ray
from riskopt.scenarios import strip_family
from riskopt.zones import ZoneSet

TERRAIN = Rectangle(0.0, 100.0, 0.0, 1.0)
OFFSET_TARGETS = {1_000: 0.05, 10_000: 0.5, 100_000: 5.0}
CROSSING_TARGETS = {100: 2.0, 1_000: 20.0}
TOL_1D, TOL_2D = 1e-9, 1e-6     # the functions' default tolerances, passed explicitly
METRICS = ("segment", "linear", "chord")


def strip(k: int, seed: int = 0) -> ZoneSet:
    """The "strip" family (:func:`riskopt.scenarios.strip_family`; its terrain is TERRAIN)."""
    return strip_family(k, seed=seed)[0]


def naive_lines(zones: ZoneSet, a: np.ndarray, b: np.ndarray, metric: str) -> np.ndarray:
    """Exposure of each segment a[i] -> b[i] against every zone (no culling), chunked."""
    c, r = zones.centers, zones.radii
    out = np.empty(len(a))
    chunk = max(1, 2_000_000 // max(len(r), 1))
    for i in range(0, len(a), chunk):
        aa, bb = a[i:i + chunk, None, :], b[i:i + chunk, None, :]
        d = bb - aa
        length = np.hypot(d[..., 0], d[..., 1])
        ux, uy = d[..., 0] / length, d[..., 1] / length
        rx, ry = c[None, :, 0] - aa[..., 0], c[None, :, 1] - aa[..., 1]
        foot = rx * ux + ry * uy
        h = np.abs(rx * uy - ry * ux)
        val = crossing(metric, np.broadcast_to(r, h.shape), h, -foot, length - foot)
        out[i:i + chunk] = np.sum(val, axis=1)
    return out


def naive_offsets(zones: ZoneSet, n: int, metric: str) -> np.ndarray:
    y = np.linspace(TERRAIN.y_min, TERRAIN.y_max, n)
    return naive_lines(zones, np.column_stack([np.zeros(n), y]),
                       np.column_stack([np.full(n, 100.0), y]), metric)


def naive_ray(zones: ZoneSet, start, n: int, metric: str) -> np.ndarray:
    y = np.linspace(TERRAIN.y_min, TERRAIN.y_max, n)
    return naive_lines(zones, np.tile(start, (n, 1)), np.column_stack([np.full(n, 100.0), y]),
                       metric)


def naive_crossings(zones: ZoneSet, n: int, metric: str) -> np.ndarray:
    g = np.linspace(TERRAIN.y_min, TERRAIN.y_max, n)
    ya, yb = (v.ravel() for v in np.meshgrid(g, g, indexing="ij"))
    return naive_lines(zones, np.column_stack([np.zeros(len(ya)), ya]),
                       np.column_stack([np.full(len(yb), 100.0), yb]), metric)


def _timed_naive(fn, n_full: int, n_sub: int):
    """Time of ``fn(n_sub)`` scaled to ``n_full`` (linear in the number of lines), its minimum."""
    t0 = time.perf_counter()
    vals = fn(n_sub)
    return (time.perf_counter() - t0) * n_full / n_sub, float(vals.min())


def _interleaved(fns, repeats: int):
    """Median wall times of each of ``fns`` and their results, the runs interleaved (one warm-up
    each, then ``f_1, f_2, ...`` ``repeats`` times), so a ratio between them sees the same load
    on a shared machine."""
    results = [f() for f in fns]
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for j, f in enumerate(fns):
            t0 = time.perf_counter()
            results[j] = f()
            times[j].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times], results


def run(quick: bool = False, *, repeats: int | None = None,
        metrics: list[str] | None = None) -> list[dict]:
    """The benchmark rows.  ``repeats`` overrides the number of timed runs per row (after one
    warm-up); ``metrics`` the metrics of the one-dimensional section (at every size)."""
    rows: list[dict] = []
    sizes = [1_000, 10_000] if quick else [1_000, 10_000, 100_000]
    start = np.array([0.0, 0.5])
    n_grid = 10_000
    budget = 10 ** 7 if quick else 10 ** 8      # line-zone evaluations of a naive grid
    for k in sizes:
        zones = strip(k)
        reps = repeats or (3 if (quick or k >= 100_000) else 7)
        if metrics is not None:
            mets = list(metrics)
        else:
            mets = ["segment"] if (quick or k != 10_000) else list(METRICS)
        for metric in mets:
            # --- Algorithm 1 and Theorem 4, timed interleaved (the target is their ratio)
            (t_off, t_ray), (res, rr) = _interleaved(
                [lambda z=zones, m=metric: best_offset(z, TERRAIN, metric=m, tol=TOL_1D),
                 lambda z=zones, m=metric: best_ray(z, TERRAIN, start, metric=m, tol=TOL_1D)],
                reps)
            n_sub = n_grid if k * n_grid <= budget else max(200, budget // k // (1 if quick
                                                                                 else 2))
            naive_s, naive_min = _timed_naive(lambda n, z=zones, m=metric: naive_offsets(z, n, m),
                                              n_grid, n_sub)
            rows.append(row("best_offset", k, t_off, naive_s, OFFSET_TARGETS[k], metric=metric,
                            gap=res.gap, tol=TOL_1D, exposure=res.exposure,
                            status=res.status.value,
                            **{"naive - ours": naive_min - res.exposure},
                            note=_naive_note(n_sub, n_grid, "offsets")))
            if k == 10_000 and metric == "segment":
                rows[-1]["met"] = bool(rows[-1]["met"] and rows[-1]["ratio"] >= 20)
                rows[-1]["note"] += "; target also: ratio >= 20"
            naive_s, naive_min = _timed_naive(
                lambda n, z=zones, m=metric: naive_ray(z, start, n, m), n_grid, n_sub)
            rows.append(row("best_ray", k, t_ray, naive_s, 2 * t_off, metric=metric, gap=rr.gap,
                            tol=TOL_1D, exposure=rr.exposure, status=rr.status.value,
                            **{"naive - ours": naive_min - rr.exposure},
                            note=f"target: 2 x best_offset; start (0, 0.5); "
                                 f"{_naive_note(n_sub, n_grid, 'exit heights')}"))
    # --- Corollary 3, certified, and the paper's scheme
    for k in ([100] if quick else [100, 1_000]):
        zones = strip(k)
        t_cr, opt = median_time(lambda z=zones: best_crossing(z, TERRAIN, tol=TOL_2D),
                                repeats=repeats or (3 if quick else 5))
        n_side = 100
        naive_s, naive_min = _timed_naive(lambda n, z=zones: naive_crossings(z, n, "segment"),
                                          n_side, n_side)
        rows.append(row("best_crossing certified", k, t_cr, naive_s, CROSSING_TARGETS[k],
                        metric="segment", gap=opt.gap, tol=TOL_2D, exposure=opt.exposure,
                        status=opt.status.value, **{"naive - ours": naive_min - opt.exposure},
                        note=f"naive: {n_side} x {n_side} grid of (y_in, y_out); "
                             f"evaluations {opt.evaluations}; horizontal optimum "
                             f"{best_offset(zones, TERRAIN).exposure:.6g}"))
        if k == (100 if quick else 1_000):
            area = TERRAIN.area
            for n in (4, 16, 64, 256):
                t_n, res = median_time(lambda z=zones, n=n: best_crossing(z, TERRAIN,
                                                                          n_directions=n,
                                                                          tol=TOL_2D),
                                       repeats=repeats or (1 if n >= 64 else 3), warmup=0)
                gap_opt = res.exposure - opt.exposure
                rows.append(row(f"best_crossing n_directions={n}", k, t_n, None, None,
                                metric="segment", gap=res.gap, tol=TOL_2D,
                                exposure=res.exposure,
                                status=res.status.value,
                                **{"V_n - V_opt": gap_opt, "A/n": area / n,
                                   "bound holds": bool(res.exposure - opt.lower_bound
                                                       <= area / n)}))
    return rows


def _naive_note(n_sub: int, n_full: int, what: str) -> str:
    if n_sub >= n_full:
        return f"naive: {n_full} {what} x all zones"
    return (f"naive: {n_sub} of {n_full} {what} x all zones, time scaled x{n_full / n_sub:.0f}"
            f" (its minimum is over the subset)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (a smoke run)")
    ap.add_argument("--metrics", default=None,
                    help=f"comma-separated, from {', '.join(METRICS)}: run these at every size")
    args = ap.parse_args(argv)
    metrics = None
    if args.metrics:
        metrics = [m.strip() for m in args.metrics.split(",") if m.strip()]
        bad = sorted(set(metrics) - set(METRICS))
        if bad:
            ap.error(f"unknown metric(s) {', '.join(bad)}; choose from {', '.join(METRICS)}")
    print(format_table(run(quick=args.quick, metrics=metrics)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
