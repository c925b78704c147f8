"""Kept for users' imports: this module is :mod:`riskopt.dynamics.vehicles` (same module object)."""

import sys

from ..dynamics import vehicles as _m

sys.modules[__name__] = _m
