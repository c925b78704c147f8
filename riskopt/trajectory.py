"""Kept for users' imports: this module is :mod:`riskopt.dynamics.trajectory` (same module object)."""

import sys

from .dynamics import trajectory as _m

sys.modules[__name__] = _m
