"""Old home of the planning commands (``solve``, ``sweep``, ``demo``, ``study``), for users who
import it: they are now :mod:`riskopt.cli.solve`, :mod:`riskopt.cli.sweep`,
:mod:`riskopt.cli.demo` and :mod:`riskopt.cli.study`, their shared helpers in
``riskopt.cli._common``.  The export format lists come from the registry of :mod:`riskopt.io`.
"""

from __future__ import annotations

from .cli._common import (
    EXIT_FALLBACK,
    EXIT_OK,
    SUMMARY_COLUMNS,
    Progress,
    _add_parallel_args,
    _bad_status,
    _check_outputs,
    _executor,
    _fmt,
    _int_at_least,
    _out,
    print_table,
)
from .cli.solve import STRATEGIES, _describe, _parse_formats, _parse_origin, _write_outputs
from .io import formats, writers

#: the export formats registered when this module was imported (:func:`riskopt.io.formats`)
EXPORTS = formats()
#: the formats that need a geo-reference (--origin or the problem's origin)
GEO_EXPORTS = tuple(w.name for w in writers() if w.geographic)
_EXT = {w.name: w.suffix for w in writers()}

__all__ = ["print_table", "Progress", "STRATEGIES", "EXPORTS", "GEO_EXPORTS"]
_SHIMMED = (EXIT_FALLBACK, EXIT_OK, SUMMARY_COLUMNS, _add_parallel_args, _bad_status,
            _check_outputs, _executor, _fmt, _int_at_least, _out, _describe, _parse_formats,
            _parse_origin, _write_outputs)
