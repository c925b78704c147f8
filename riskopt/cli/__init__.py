"""The ``riskopt`` command line.

Exit codes: 0 success (:data:`EXIT_OK`); 1 solved, but with a FALLBACK or worse status
(:data:`EXIT_FALLBACK`); 2 bad input (:data:`EXIT_BAD_INPUT`).

One module per command (:mod:`~riskopt.cli.validate`, :mod:`~riskopt.cli.exposure`,
:mod:`~riskopt.cli.solve`, :mod:`~riskopt.cli.sweep`, :mod:`~riskopt.cli.demo`,
:mod:`~riskopt.cli.study`, :mod:`~riskopt.cli.report`), each with a :class:`Command` named
``COMMAND``; :data:`COMMANDS` lists them explicitly, in the order of ``riskopt --help``.  A further command is added with
:func:`register_command` (or the :func:`command` decorator) before :func:`main` runs.

Examples
--------
>>> list(COMMANDS)
['validate', 'exposure', 'solve', 'sweep', 'demo', 'study', 'report']
>>> COMMANDS["solve"].help
'plan one problem with one strategy, print its exact metrics, export and plot it'
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable, Sequence

from .._version import __version__
from ..errors import RiskoptError
from . import demo, exposure, report, solve, study, sweep, validate
from ._common import EXIT_BAD_INPUT, EXIT_FALLBACK, EXIT_OK, Command

__all__ = ["main", "build_parser", "COMMANDS", "Command", "register_command", "command",
           "EXIT_OK", "EXIT_FALLBACK", "EXIT_BAD_INPUT"]

#: the commands, by name, in the order ``riskopt --help`` lists them
COMMANDS: dict[str, Command] = {c.name: c for c in (
    validate.COMMAND, exposure.COMMAND, solve.COMMAND, sweep.COMMAND, demo.COMMAND,
    study.COMMAND, report.COMMAND)}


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
               "worse status, 2 bad input.")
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
        return COMMANDS[args.command].run(args)
    except RiskoptError as err:
        sys.stderr.write(f"riskopt {args.command}: error: {err}\n")
        return EXIT_BAD_INPUT
