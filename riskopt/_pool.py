"""A process pool that stops when its parent is signalled or interrupted.

``concurrent.futures.ProcessPoolExecutor`` leaves two traps for a command-line tool: forked
workers inherit the parent's SIGTERM handler (riskopt's raises an exception the worker reports
and survives, then ignores the signal), and leaving its ``with`` block on an exception waits for
every queued task.  :func:`process_pool` gives workers the default SIGTERM/SIGHUP (they die) and
ignores SIGINT in them (Ctrl-C is the parent's), and on any exception cancels the queued tasks
and terminates the workers before re-raising.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor

__all__ = ["process_pool", "stop", "worker_initializer"]


def worker_initializer() -> None:
    """A pool worker's signals: SIGTERM/SIGHUP kill it, SIGINT is left to the parent."""
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def process_pool(max_workers: int) -> Iterator[ProcessPoolExecutor]:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` of ``max_workers`` processes that is
    torn down at once (queued tasks cancelled, workers terminated) when the block raises.

    Examples
    --------
    >>> with process_pool(1) as ex:
    ...     ex.submit(abs, -3).result()
    3
    """
    ex = ProcessPoolExecutor(max_workers=max_workers, initializer=worker_initializer)
    try:
        yield ex
    except BaseException:
        stop(ex)
        raise
    ex.shutdown(wait=True)


def stop(ex: ProcessPoolExecutor) -> None:
    """Cancel ``ex``'s queued tasks and terminate its workers (no wait for running tasks)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=5)
