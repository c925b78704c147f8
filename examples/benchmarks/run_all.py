"""Run every benchmark and write their Markdown tables (``examples/benchmarks/RESULTS.md``).

Each benchmark times riskopt against a baseline run in the same process (medians of repeats),
so the ratios are meaningful on a noisy machine; the absolute seconds are this machine's.
Nothing here is a timed test.

Run: ``python examples/benchmarks/run_all.py [--quick] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import format_table  # noqa: E402

BENCHMARKS = ("bench_exposure", "bench_exposure3d", "bench_rectilinear", "bench_curvilinear",
              "bench_smoothing", "bench_nlp", "bench_replan")


def machine() -> str:
    import numpy as np

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {np.__version__}, {platform.system()} {platform.release()}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (a smoke run)")
    ap.add_argument("--out", type=Path, default=HERE / "RESULTS.md")
    ap.add_argument("--only", nargs="*", default=None, help="benchmark module names")
    args = ap.parse_args(argv)
    sections: dict[str, list[dict]] = {}       # one table per benchmark script, own columns
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")

    def write() -> str:
        tables = "\n\n".join(f"## {name}\n\n{format_table(rs)}" for name, rs in sections.items())
        text = (f"# Benchmarks\n\nMachine: {machine()}; load average {load0:.2f} at the "
                f"start.\n\n"
                f"Command: `python examples/benchmarks/run_all.py{' --quick' if args.quick else ''}`"
                f" ({time.perf_counter() - t0:.0f} s). Seconds are medians; ratio = baseline / "
                f"riskopt, both measured in the same run.\n\n{tables}\n")
        tmp = args.out.with_suffix(".tmp")
        tmp.write_text(text)
        os.replace(tmp, args.out)         # a killed run keeps the benchmarks done so far
        return text

    for name in args.only or BENCHMARKS:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            print(f"skipping {name}: {exc}", file=sys.stderr)
            sections[name] = [{"benchmark": name, "size": "-", "median_s": float("nan"),
                         "baseline_s": None, "ratio": None, "target_s": None, "met": None,
                         "note": f"not available: {exc}"}]
            continue
        print(f"running {name} ...", file=sys.stderr)
        sections[name] = mod.run(quick=args.quick)
        write()
    print(write())
    missed = [r for rs in sections.values() for r in rs if r.get("met") is False]
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
