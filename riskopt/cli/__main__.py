"""``python -m riskopt.cli``: the ``riskopt`` command line, as ``python -m riskopt``."""

from __future__ import annotations

import sys

from . import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
