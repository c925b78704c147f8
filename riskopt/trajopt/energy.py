"""Kept for users' imports: this module is :mod:`riskopt.dynamics.energy` (same module object)."""

import sys

from ..dynamics import energy as _m

sys.modules[__name__] = _m
