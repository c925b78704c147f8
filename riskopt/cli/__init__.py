"""The ``riskopt`` command line.

Exit codes: 0 success (:data:`EXIT_OK`); 1 solved, but with a FALLBACK or worse status
(:data:`EXIT_FALLBACK`); 2 bad input (:data:`EXIT_BAD_INPUT`); 128 + N stopped by signal N
(130 for Ctrl-C / SIGINT, 143 SIGTERM, 129 SIGHUP), with a one-line message and no partial
output (the staging folder of :func:`riskopt._io.staged` is removed).

One module per command (:mod:`~riskopt.cli.validate`, :mod:`~riskopt.cli.exposure`,
:mod:`~riskopt.cli.solve`, :mod:`~riskopt.cli.sweep`, :mod:`~riskopt.cli.demo`,
:mod:`~riskopt.cli.study`, :mod:`~riskopt.cli.report`, :mod:`~riskopt.cli.zones`, :mod:`~riskopt.cli.airspace_demo`), each with a :class:`Command` named
``COMMAND``; :data:`COMMANDS` lists them explicitly, in the order of ``riskopt --help``.  A further command is added with
:func:`register_command` (or the :func:`command` decorator) before :func:`main` runs.

Examples
--------
>>> list(COMMANDS)
['validate', 'exposure', 'solve', 'sweep', 'demo', 'study', 'report', 'zones', 'airspace-demo']
>>> COMMANDS["solve"].help
'plan one problem with one strategy, print its exact metrics, export and plot it'
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence

from .._version import __version__
from ..errors import RiskoptError
from . import airspace_demo, demo, exposure, report, solve, study, sweep, validate, zones
from ._common import EXIT_BAD_INPUT, EXIT_FALLBACK, EXIT_OK, Command

__all__ = ["main", "build_parser", "COMMANDS", "Command", "register_command", "command",
           "EXIT_OK", "EXIT_FALLBACK", "EXIT_BAD_INPUT"]

#: the commands, by name, in the order ``riskopt --help`` lists them
COMMANDS: dict[str, Command] = {c.name: c for c in (
    validate.COMMAND, exposure.COMMAND, solve.COMMAND, sweep.COMMAND, demo.COMMAND,
    study.COMMAND, report.COMMAND, zones.COMMAND, airspace_demo.COMMAND)}


def register_command(cmd: Command) -> Command:
    """Add (or replace) a command of :func:`main`; returns it."""
    COMMANDS[cmd.name] = cmd
    return cmd


def command(name: str, help_text: str):
    """Register ``run(args) -> exit code`` with an ``add_arguments(parser)`` companion:
    ``@command(name, help)(add_arguments)`` decorating ``run``."""

    def deco(add_arguments: Callable[[argparse.ArgumentParser], None]):
        def wrap(run: Callable[[argparse.Namespace], int]):
            register_command(Command(name, help_text, add_arguments, run))
            return run

        return wrap

    return deco


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered command."""
    parser = argparse.ArgumentParser(
        prog="riskopt",
        description="Plan drone trajectories through risky zones (Barbeau, Garcia-Alfaro, "
                    "Kranakis, CCECE 2021, and the trade-offs the paper leaves open).",
        epilog="Run 'riskopt COMMAND --help' for the options and examples of a command (also "
               "'python -m riskopt COMMAND'). Exit codes: 0 ok, 1 solved with a FALLBACK or "
               "worse status (or a flight that misses the goal, or a failed export), 2 bad input, "
               "128+N stopped by signal N (130 Ctrl-C; no files written).")
    parser.add_argument("--version", action="version", version=f"riskopt {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for cmd in COMMANDS.values():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        cmd.add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``riskopt`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2),
                        format="%(levelname)s %(name)s: %(message)s")
    if not args.command:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        with _signals_raise():
            code = COMMANDS[args.command].run(args)
            sys.stdout.flush()      # a closed pipe shows here, not at interpreter exit
            return code
    except RiskoptError as err:
        sys.stderr.write(f"riskopt {args.command}: error: {err}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write(f"riskopt {args.command}: interrupted (SIGINT), no files written\n")
        return 128 + signal.SIGINT
    except Signalled as sig:
        sys.stderr.write(f"riskopt {args.command}: stopped by {sig.name}, no files written\n")
        return 128 + sig.signum
    except BrokenPipeError:
        # the reader of stdout went away (``| head -1``): no traceback, and no second error
        # when Python flushes stdout at exit
        with contextlib.suppress(OSError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return EXIT_FALLBACK


class Signalled(BaseException):
    """Raised by :func:`main` in the main thread on SIGTERM or SIGHUP, so that every ``with``
    block (the staging folder of a write, a worker pool) unwinds as on Ctrl-C.

    Attributes
    ----------
    signum : int
        The signal number.
    name : str
        Its name, e.g. ``SIGTERM``.
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)
        self.name = signal.Signals(signum).name


def _raise_signalled(signum: int, frame: object) -> None:
    # a second signal while unwinding must not interrupt the clean-up
    for s in _CATCH:
        signal.signal(s, signal.SIG_IGN)
    raise Signalled(signum)


_CATCH = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))


@contextlib.contextmanager
def _signals_raise():
    """SIGTERM and SIGHUP raise :class:`Signalled` while the command runs (main thread only;
    the previous handlers are restored after)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _raise_signalled) for s in _CATCH}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
