"""Kept for users' imports: this module is :mod:`riskopt.dynamics.flatness` (same module object)."""

import sys

from ..dynamics import flatness as _m

sys.modules[__name__] = _m
