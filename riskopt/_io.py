"""Atomic file writing (private): a temporary file in the target's folder, then a rename."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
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


def check_outputs(paths: Iterable[str | os.PathLike], *, overwrite: bool, field: str = "out"
                  ) -> None:
    """Before any work: each folder of ``paths`` must be a folder (or not exist yet), and files
    that exist already are replaced only with ``overwrite``.

    Raises
    ------
    ValidationError
        Naming ``field`` (the option that chose the folder) and the offending paths.
    """
    paths = [Path(p) for p in paths]
    for folder in sorted({p.parent for p in paths}):
        if folder.exists() and not folder.is_dir():
            raise ValidationError(field, "must be a folder, not a file", str(folder))
        _check_writable(folder, field)
    existing = [str(p) for p in paths if p.exists()]
    if existing and not overwrite:
        raise ValidationError(field, "would overwrite existing files (pass --force or "
                              "force=True to replace them)", existing)


def _check_writable(folder: Path, field: str) -> None:
    """``folder`` (or, if it does not exist yet, its nearest existing ancestor) must be a
    folder this process can create files in: tried with a hidden probe folder, removed at once
    (``os.access`` says yes under ``/proc`` and ``/sys`` for root)."""
    base = folder if str(folder) else Path(".")
    while not base.exists():
        if base.is_symlink() or base.parent == base:
            break
        base = base.parent
    if base.exists() and not base.is_dir():
        raise ValidationError(field, f"cannot be created: {base} is a file, not a folder",
                              str(folder))
    try:
        probe = tempfile.mkdtemp(prefix=".riskopt-probe-", dir=base)
    except OSError as exc:
        raise ValidationError(field, f"is not writable ({exc.strerror or exc})",
                              str(folder)) from None
    with contextlib.suppress(OSError):
        os.rmdir(probe)


@contextlib.contextmanager
def staged(folder: str | os.PathLike) -> Iterator[Path]:
    """Write a set of files all or nothing: yield a hidden temporary folder inside ``folder``.

    On success the files written into it are renamed into ``folder`` (replacing files of the
    same names); on any exception the temporary folder is removed (and ``folder`` too, if this
    call created it and it is empty), so a failing command leaves no partial output set.
    """
    target = Path(folder)
    created = not target.exists()
    target.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".riskopt-staging-", dir=target))
    try:
        yield stage
        for f in sorted(stage.iterdir()):
            os.replace(f, target / f.name)
        stage.rmdir()
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                target.rmdir()
        raise
