"""``python -m riskopt``: the ``riskopt`` command line (see :mod:`riskopt.cli`)."""

from __future__ import annotations

import sys

from .cli import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
