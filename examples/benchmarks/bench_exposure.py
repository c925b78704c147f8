"""Benchmark: exposure of a 10^4-vertex polyline against 10^4 zones (seeded sparse family).

Ours: ``riskopt.path_exposure`` (STRtree candidate pairs + vectorized closed forms).
Baseline, in the same run: a naive double loop over every (segment, zone) pair in pure Python
with the scalar closed form.  The naive loop runs on a subset of the segments and is scaled up
linearly to the full polyline (stated in the output); on that subset both give the same value.

Target: the full case in <= 0.5 s, timed both with the zone set's STRtree already built and cold
(zone set and index built inside the timing).  Run: ``python examples/benchmarks/bench_exposure.py``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import format_table, median_time, row

from riskopt import ZoneSet, path_exposure
from riskopt.scenarios import sparse_family


def naive_linear(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> float:
    """Every segment against every zone, scalar closed form of ∫ (r - d) ds."""
    total = 0.0
    for i in range(len(points) - 1):
        ax, ay = points[i]
        bx, by = points[i + 1]
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        ux, uy = dx / length, dy / length
        for (cx, cy), r in zip(centers, radii):
            rx, ry = cx - ax, cy - ay
            foot = rx * ux + ry * uy
            h = abs(rx * uy - ry * ux)
            if h >= r:
                continue
            a = math.sqrt((r - h) * (r + h))
            s0, s1 = max(-foot, -a), min(length - foot, a)
            if s1 <= s0:
                continue

            def anti(s, r=r, h=h):
                root = math.hypot(h, s)
                return r * s - 0.5 * (s * root + (h * h * math.asinh(s / h) if h > 0 else 0.0))

            total += anti(s1) - anti(s0)
    return total


def make_case(k: int = 10_000, n: int = 10_000, seed: int = 0):
    zones = sparse_family(k, seed=seed)
    side = math.sqrt(k) * 10.0
    t = np.linspace(0.0, 1.0, n)
    pts = np.column_stack([side * t, side * (0.5 + 0.35 * np.sin(6 * math.pi * t))])
    return zones, pts


def run(quick: bool = False) -> list[dict]:
    k = n = 2_000 if quick else 10_000
    zones, pts = make_case(k, n)
    repeats = 3 if quick else 5
    # cold: the zone set (and its STRtree, built on first use) made anew each time
    cold_s, cold = median_time(lambda: path_exposure(
        pts, ZoneSet.from_circles(zones.centers, zones.radii)), repeats=repeats)
    ours_s, rep = median_time(lambda: path_exposure(pts, zones), repeats=repeats)
    subset = 20 if quick else 100
    t0 = time.perf_counter()
    naive_sub = naive_linear(pts[: subset + 1], zones.centers, zones.radii)
    naive_s = (time.perf_counter() - t0) * (n - 1) / subset
    ours_sub = path_exposure(pts[: subset + 1], zones).total
    agree = bool(abs(naive_sub - ours_sub) <= 1e-9 * max(1.0, abs(ours_sub)))
    note = f"naive on {subset} segments, scaled x{(n - 1) / subset:.0f}"
    size = f"{n} vertices x {k} zones"
    return [row("exposure polyline x zones, zone index built", size, ours_s, naive_s, 0.5,
                agree=agree, total=rep.total, note=note),
            row("exposure polyline x zones, cold (zone set and index built in the timing)", size,
                cold_s, naive_s, 0.5, agree=agree and bool(cold.total == rep.total), total=cold.total,
                note=note)]


if __name__ == "__main__":
    print(format_table(run(quick="--quick" in sys.argv)))
