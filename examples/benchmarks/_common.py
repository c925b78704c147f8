"""Shared helpers of the benchmark scripts: median timing and the result table.

Every benchmark compares against a baseline run in the same process (these machines are noisy)
and reports medians.  A row is a dict with keys: benchmark, size, median_s, baseline_s, ratio
(baseline / ours), target_s, met, and optional notes.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any


def median_time(fn: Callable[[], Any], *, repeats: int = 5, warmup: int = 1) -> tuple[float, Any]:
    """Median wall time of ``fn()`` over ``repeats`` runs (after ``warmup`` runs) and its result."""
    result = None
    for _ in range(warmup):
        result = fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def row(benchmark: str, size: Any, median_s: float, baseline_s: float | None, target_s: float | None,
        **notes: Any) -> dict[str, Any]:
    ratio = baseline_s / median_s if baseline_s and median_s > 0 else None
    met = None if target_s is None else bool(median_s <= target_s)
    return {"benchmark": benchmark, "size": size, "median_s": median_s, "baseline_s": baseline_s,
            "ratio": ratio, "target_s": target_s, "met": met, **notes}


def format_table(rows: list[dict[str, Any]]) -> str:
    """A Markdown table of benchmark rows."""
    extra = sorted({k for r in rows for k in r} - {"benchmark", "size", "median_s", "baseline_s",
                                                    "ratio", "target_s", "met"})
    head = ["benchmark", "size", "median s", "baseline s", "ratio", "target s", "met", *extra]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def f(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, bool):
            return "yes" if v else "NO"
        if isinstance(v, float):
            return f"{v:.3g}"
        return str(v)

    for r in rows:
        cells = [r["benchmark"], r["size"], r["median_s"], r["baseline_s"], r["ratio"],
                 r["target_s"], r["met"], *[r.get(k) for k in extra]]
        lines.append("| " + " | ".join(f(c) for c in cells) + " |")
    return "\n".join(lines)
