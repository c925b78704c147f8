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
