"""The riskopt exception hierarchy.

Every error riskopt raises for bad input derives from :class:`RiskoptError`, and also from the
built-in exception a Python user would expect (``ValueError``, ``TypeError``, ``ImportError``,
``KeyError``), so ``except ValueError`` keeps working.  Messages name the field, the value
received and what was expected, with a hint where one helps.

Solver failures are *not* exceptions: solvers return a result whose ``status`` says what
happened, together with the best answer they have.

Examples
--------
>>> from riskopt.errors import ValidationError
>>> err = ValidationError("radius", "must be > 0", -2.0)
>>> print(err)
radius must be > 0, got -2.0
>>> print(err.prefixed("zones[3]"))
zones[3].radius must be > 0, got -2.0
>>> isinstance(err, ValueError)
True
"""

from __future__ import annotations

import difflib
import reprlib
from collections.abc import Iterable
from typing import Any

__all__ = [
    "RiskoptError",
    "ValidationError",
    "RiskoptTypeError",
    "UnknownNameError",
    "GeometryError",
    "MetricError",
    "FileError",
    "ProblemFileError",
    "InfeasibleProblemError",
    "MissingDependencyError",
    "ExportError",
    "suggest",
]

_MISSING = object()

#: longest message any :class:`RiskoptError` carries (characters); longer ones lose their middle
MAX_MESSAGE = 1000
#: longest echo of a string value in a message (characters)
MAX_VALUE = 200

_REPR = reprlib.Repr()
_REPR.maxlevel = 10
_REPR.maxstring = MAX_VALUE
_REPR.maxother = MAX_VALUE
_REPR.maxlong = MAX_VALUE
for _attr in ("maxlist", "maxtuple", "maxdict", "maxset", "maxfrozenset", "maxdeque", "maxarray"):
    setattr(_REPR, _attr, 40)


def bounded_repr(value: Any, limit: int = MAX_VALUE) -> str:
    """``repr(value)`` cut to at most ``limit`` characters, without building the full repr.

    A huge or deeply nested value (a YAML list of a billion items, a 16 MB string) costs no more
    than its first few dozen items.

    Examples
    --------
    >>> bounded_repr("x" * 10_000, 20)
    "'xxxxxxx...xxxxxxxx'"
    >>> bounded_repr([[1, 2]] * 1000, 30)
    '[[1, 2], [1, 2], [1, 2], [1...'
    """
    text = _REPR.repr(value)
    if len(text) <= limit:
        return text
    if isinstance(value, str):
        half = (limit - 3) // 2
        return text[:half] + "..." + text[len(text) - (limit - 3 - half):]
    return text[:limit - 3] + "..."


def _cap(message: str, limit: int = MAX_MESSAGE) -> str:
    """``message`` with its middle replaced by ``' ... '`` when longer than ``limit``."""
    if len(message) <= limit:
        return message
    head = (limit - 5) * 3 // 4
    return message[:head] + " ... " + message[len(message) - (limit - 5 - head):]


def suggest(name: str, valid: Iterable[str]) -> str:
    """Return ``' (did you mean 'x'?)'`` for the closest valid name, or ``''``.

    Examples
    --------
    >>> suggest("radus", ["radius", "weight"])
    " (did you mean 'radius'?)"
    >>> suggest("zzz", ["radius"])
    ''
    """
    close = difflib.get_close_matches(str(name), list(valid), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _has_prefix(field: str, prefix: str) -> bool:
    """Whether ``field`` already names ``prefix`` (``vehicle``, ``vehicle.mass``,
    ``vehicle[0]``, ``vehicle key``)."""
    return field == prefix or field.startswith((prefix + ".", prefix + "[", prefix + " "))


def _fmt(value: Any) -> str:
    return bounded_repr(value, MAX_VALUE if isinstance(value, str) else 80)


class RiskoptError(Exception):
    """Base class of every error riskopt raises on purpose.

    A message longer than :data:`MAX_MESSAGE` characters keeps its start and end, so no error
    prints an unbounded value.
    """

    def __init__(self, *args: Any):
        super().__init__(*(_cap(a) if isinstance(a, str) else a for a in args))


class ValidationError(RiskoptError, ValueError):
    """A value is out of its allowed range or has the wrong shape.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"zones[3].radius"`` (may be empty).
    expected : str
        What was expected, phrased to follow the field name (``"must be > 0"``).
    value : object, optional
        The value received; shown as ``", got <value>"``.
    hint : str, optional
        Appended verbatim (e.g. ``" (did you mean 'radius'?)"``).
    """

    def __init__(self, field: str, expected: str, value: Any = _MISSING, hint: str = ""):
        self.field = field
        self.expected = expected
        self.value = value
        self.hint = hint
        super().__init__(self._message())

    def _message(self) -> str:
        got = "" if self.value is _MISSING else f", got {_fmt(self.value)}"
        head = f"{self.field} " if self.field else ""
        return f"{head}{self.expected}{got}{self.hint}"

    def prefixed(self, prefix: str) -> ValidationError:
        """Return a copy whose field is ``prefix.field`` (or ``prefix[...]`` for indices).

        A field that already starts with ``prefix`` (``vehicle.mass`` under ``vehicle``) is
        left as it is.
        """
        if not prefix or _has_prefix(self.field, prefix):
            return self
        if not self.field:
            field = prefix
        elif self.field.startswith("["):
            field = prefix + self.field
        else:
            field = f"{prefix}.{self.field}"
        new = type(self).__new__(type(self))
        ValidationError.__init__(new, field, self.expected, self.value, self.hint)
        for key, val in self.__dict__.items():
            if key not in ("field", "expected", "value", "hint", "args"):
                setattr(new, key, val)
        return new


class RiskoptTypeError(RiskoptError, TypeError):
    """An argument has the wrong type (e.g. a string where a point was expected).

    Its message starts with the field's name, like a :class:`ValidationError`'s.

    Examples
    --------
    >>> print(RiskoptTypeError("radius must be a number, got '1'").prefixed("zones[3]"))
    zones[3].radius must be a number, got '1'
    """

    def prefixed(self, prefix: str) -> RiskoptTypeError:
        """Return a copy whose message starts with ``prefix.`` (or ``prefix`` before ``[``)."""
        text = str(self)
        if not prefix or _has_prefix(text, prefix):
            return self
        return type(self)(prefix + text if text.startswith("[") else f"{prefix}.{text}")


class UnknownNameError(ValidationError, KeyError):
    """A name (profile, metric, preset, strategy, key) is not one riskopt knows.

    The message lists the valid names and suggests the closest one.
    """

    def __init__(self, field: str, value: str, valid: Iterable[str]):
        valid = list(valid)
        self.valid = valid
        super().__init__(
            field,
            "must be one of " + ", ".join(repr(v) for v in valid),
            value,
            suggest(str(value), valid),
        )

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return _cap(self._message())


class GeometryError(ValidationError):
    """Geometry that cannot be used: a discontinuous path, an invalid polygon, ..."""


class MetricError(ValidationError):
    """A metric asked of a piece or zone it is not defined for (e.g. ``segment`` on an arc)."""


class FileError(ValidationError):
    """A file that cannot be read: the message starts with the file's path, then the
    :class:`ValidationError` (or the text) saying why.

    Examples
    --------
    >>> print(FileError("p.yaml", ValidationError("zones[0].radius", "must be > 0", -2.0)))
    p.yaml: zones[0].radius must be > 0, got -2.0
    """

    def __init__(self, path: Any, error: ValidationError | str):
        self.path = str(path)
        if isinstance(error, ValidationError):
            super().__init__(error.field, error.expected, error.value, error.hint)
        else:
            super().__init__("", str(error))

    def _message(self) -> str:
        return f"{getattr(self, 'path', '?')}: {super()._message()}"


class ProblemFileError(FileError):
    """A problem file is unreadable or invalid; the message starts with the file's path."""


class InfeasibleProblemError(ValidationError):
    """A problem that no solver can solve (goal outside the terrain, a vehicle that cannot hover)."""


class MissingDependencyError(RiskoptError, ImportError):
    """An optional dependency is needed for this feature and is not installed."""

    def __init__(self, package: str, feature: str, extra: str | None = None):
        how = f"pip install 'riskopt[{extra}]'" if extra else f"pip install {package}"
        super().__init__(f"{feature} needs the package '{package}', which is not installed ({how})")


class ExportError(RiskoptError, ValueError):
    """A trajectory or path cannot be written in the requested format."""
