"""Shared test configuration.

Hypothesis runs derandomized by default, so that CI on a clean clone explores the same examples
every time (a red run is then a real regression, reproducible anywhere).  Set
``HYPOTHESIS_PROFILE=explore`` to search with fresh random examples and more of them.

The suite runs on pytest-xdist workers (``-n auto --dist loadfile`` in pyproject.toml's addopts):
one per core, at most ``MAX_WORKERS`` (or ``RISKOPT_TEST_WORKERS``), each file on one worker so
its module-scoped fixtures are built once.  Each worker is one process on one core, so the
numerical libraries' thread pools are limited to one thread (set here, before numpy is imported,
and inherited by the workers and any subprocess; an explicit setting in the environment wins).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from hypothesis import settings  # noqa: E402  (after the thread limits, before numpy loads)

#: the most xdist workers ``-n auto`` starts (more mostly adds start-up cost for this suite)
MAX_WORKERS = 4

settings.register_profile("default", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", derandomize=False, deadline=None, max_examples=2000,
                          print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


def pytest_xdist_auto_num_workers(config) -> int:
    """``-n auto``: ``RISKOPT_TEST_WORKERS`` if set, else one worker per core up to MAX_WORKERS."""
    wanted = os.environ.get("RISKOPT_TEST_WORKERS")
    if wanted:
        return int(wanted)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(MAX_WORKERS, cores or 1))
