"""What the commands of :mod:`riskopt.cli` share: exit codes, the :class:`Command` record,
output, the progress bar, argument types, the parallel options and the result tables."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._io import check_outputs
from .._pool import process_pool
from ..errors import MissingDependencyError, ValidationError

EXIT_OK, EXIT_FALLBACK, EXIT_BAD_INPUT = 0, 1, 2

#: seconds ``--scheduler`` waits for the Dask scheduler to answer before giving up
SCHEDULER_TIMEOUT = 5.0


@dataclass(frozen=True)
class Command:
    """One ``riskopt`` command.

    Attributes
    ----------
    name : str
        The word on the command line (``riskopt NAME``).
    help : str
        One line, shown by ``riskopt --help`` and as the command's description.
    add_arguments : callable
        ``add_arguments(parser)`` declares the options (and sets the epilog).
    run : callable
        ``run(args) -> exit code``.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _out(text: str = "") -> None:
    sys.stdout.write(text + "\n")


class Progress:
    """A one-line progress bar on stderr, silent when stderr is not a terminal."""

    def __init__(self, label: str, *, enabled: bool | None = None):
        self.label = label
        if enabled is None:
            isatty = getattr(sys.stderr, "isatty", None)
            enabled = bool(isatty()) if callable(isatty) else False
        self.enabled = enabled
        self.t0 = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        width = 30
        frac = done / max(total, 1)
        bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
        sys.stderr.write(f"\r{self.label} [{bar}] {done}/{total} "
                         f"{time.perf_counter() - self.t0:.0f}s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _int_at_least(lo: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}, got {v}")
        return v

    parse.__name__ = "int"
    return parse


_POSITIVE = _int_at_least(1)
_NONNEGATIVE = _int_at_least(0)

_MODEL_HELP = ("vehicle model of the NLP: quadrotor (full rigid body, rotor thrusts; what a "
               "drone can fly) or pointmass (translational dynamics with a thrust box; a "
               "fast explorer, labelled point-mass in every table and file, exported to a "
               "flyable format only lifted and verified)")
_MAX_ITER_HELP = ("IPOPT iteration limit per NLP solve (default 1000); a low limit answers "
                  "sooner, and a solve that stops before it beats its best seed returns that "
                  "seed with status FALLBACK (exit code 1)")


def _add_parallel_args(p: argparse.ArgumentParser) -> None:
    """--workers / --scheduler, --force and --json, shared by the long-running commands."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=_POSITIVE, default=None, metavar="N",
                       help="run on a local pool of N processes")
    group.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on a Dask cluster, e.g. tcp://10.0.0.5:8786 (needs "
                            "riskopt[dask])")
    _add_force_json(p)


#: the Crazyflie firmware's piece limit (riskopt.io.CRAZYFLIE_MAX_PIECES, repeated so that the
#: argument helpers need not import the exporters)
_FIRMWARE_PIECES = 31


def _add_fit_args(p: argparse.ArgumentParser, where: str) -> None:
    """``--max-pieces`` and ``--fit-tolerance``: the Crazyflie fit of ``where``."""
    p.add_argument("--max-pieces", type=_POSITIVE, default=None, metavar="N",
                   help=f"crazyflie ({where}): most polynomial pieces of the fit (default "
                        f"{_FIRMWARE_PIECES}, what the firmware holds)")
    p.add_argument("--fit-tolerance", type=float, default=None, metavar="M",
                   help=f"crazyflie ({where}): largest allowed fit error in metres "
                        "(default 0.05)")


def _fit_args(args: argparse.Namespace) -> dict[str, Any]:
    """export() keywords of ``--max-pieces`` / ``--fit-tolerance`` (``max_pieces``,
    ``tolerance``), checked; empty when neither is given."""
    fit: dict[str, Any] = {}
    if getattr(args, "max_pieces", None) is not None:
        fit["max_pieces"] = args.max_pieces
    tol = getattr(args, "fit_tolerance", None)
    if tol is not None:
        if not tol > 0 or tol == float("inf"):
            raise ValidationError("--fit-tolerance", "must be a finite number > 0 (metres)", tol)
        fit["tolerance"] = tol
    return fit


def _add_force_json(p: argparse.ArgumentParser) -> None:
    """--force (replace existing output files) and --json (a machine-readable summary)."""
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary")


@contextlib.contextmanager
def _executor(args: argparse.Namespace, *, pool: bool = True) -> Iterator[Any]:
    """A Dask Client for --scheduler, a process pool for --workers (if ``pool``), else None."""
    if args.scheduler:
        try:
            from dask.distributed import Client
        except ImportError as exc:
            raise MissingDependencyError("dask[distributed]", "--scheduler", "dask") from exc
        try:
            client = Client(args.scheduler, timeout=f"{SCHEDULER_TIMEOUT}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValidationError("--scheduler", f"found no Dask scheduler answering within "
                                  f"{SCHEDULER_TIMEOUT:g} s ({type(exc).__name__}: "
                                  f"{str(exc).splitlines()[0] if str(exc) else 'no detail'})",
                                  args.scheduler) from None
        with client:
            yield client
    elif pool and args.workers:
        with process_pool(args.workers) as ex:      # torn down at once on a signal
            yield ex
    else:
        yield None


def _check_outputs(paths: list[Path], force: bool) -> None:
    """Before any work: --out must be a folder (or not exist yet), and existing files are
    replaced only with --force."""
    check_outputs(paths, overwrite=force, field="--out")


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.{digits - 1}e}"
        return f"{v:.{digits}g}"
    return str(v)


def print_table(rows: list[dict[str, Any]], columns: list[tuple[str, str]]) -> None:
    """Print rows as an aligned text table; ``columns`` are (key, header) pairs (an empty
    header shows the key: no column goes unnamed)."""
    cells = [[h or k for k, h in columns]] + [[_fmt(r.get(k)) for k, _ in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    for j, row in enumerate(cells):
        _out("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in
                       enumerate(zip(row, widths))))
        if j == 0:
            _out("  ".join("-" * w for w in widths))


SUMMARY_COLUMNS = [("strategy", "strategy"), ("model", "model"), ("risk", "risk (exact)"),
                   ("time", "time s"), ("cruise_speed", "cruise m/s"),
                   ("length", "length m"), ("energy", "energy J"),
                   ("battery_used", "battery %"), ("counter_risk", "companion risk"),
                   ("verified", "verified"), ("reaches_goal", "reaches goal"),
                   ("status", "status")]


def _bad_status(fallback_or_worse: bool, verified: bool) -> bool:
    """FALLBACK or worse (a status that fell back to its seed or has no solution, or a
    flight that does not reach the goal: see ``StrategyResult.fallback_or_worse``), or not
    verified: the exit code 1 rule of solve, sweep and demo."""
    return bool(fallback_or_worse) or not verified
