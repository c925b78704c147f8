"""Atomic file writing (private): a temporary file in the target's folder, then a rename."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import ValidationError


def atomic_write(path: str | os.PathLike, data: str | bytes, *, overwrite: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically.

    The data goes to a temporary file beside ``path``, is flushed and fsync'ed, and is then
    renamed over ``path``; a failure at any point leaves the old file (if any) untouched and no
    partial file behind.

    Parameters
    ----------
    path : path-like
    data : str or bytes
        Text is written as UTF-8.
    overwrite : bool, keyword-only
        With ``False``, an existing ``path`` raises :class:`~riskopt.errors.ValidationError`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> atomic_write(d / "a.txt", "hello").read_text()
    'hello'
    """
    target = Path(path)
    if not overwrite and target.exists():
        raise ValidationError("path", "already exists (pass overwrite/--force to replace it)",
                              str(target))
    folder = target.parent if str(target.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        # mkstemp makes the file private (0600): give it the mode a plain open() would (or
        # keep the mode of the file it replaces)
        try:
            mode = target.stat().st_mode & 0o7777
        except OSError:
            mode = 0o666 & ~_UMASK
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _umask()   # read once, at import (setting it is process-wide, so not per write)
