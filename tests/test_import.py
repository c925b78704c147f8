"""`import riskopt` stays light, and the public names are importable."""

from __future__ import annotations

import subprocess
import sys

import riskopt


def test_import_is_light():
    code = ("import sys, riskopt; heavy = [m for m in ('casadi', 'matplotlib', 'cvxpy', 'osqp', "
            "'dask') if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_all_names_exist():
    for name in riskopt.__all__:
        assert hasattr(riskopt, name), name
