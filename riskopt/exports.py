"""Old home of the exports: :mod:`riskopt.io` under its former name, for users who import it.

``riskopt.exports`` *is* the package :mod:`riskopt.io` (the same module object), so
``riskopt.exports.export``, ``ExportFormat``, ``ExportReport``, the readers
(``read_csv``, ``read_json``, ``read_plan``, ``read_wpl``, ``read_crazyflie``, ``read_px4``),
``CRAZYFLIE_MAX_PIECES`` and the helpers it had (``_cumulative_risk``, ``_risk_units``,
``_yaw_of``, ``_eval_pieces``) keep working, and patching one patches the other.  New code
imports from :mod:`riskopt.io`.
"""

import sys

from . import io as _io_package

sys.modules[__name__] = _io_package
