"""Kept for users' imports: this module is :mod:`riskopt.dynamics.models` (same module object)."""

import sys

from ..dynamics import models as _m

sys.modules[__name__] = _m
