"""Small input-checking helpers shared by the public constructors (private module)."""

from __future__ import annotations

import enum
import math
from typing import Any, TypeVar

import numpy as np

from .errors import RiskoptTypeError, UnknownNameError, ValidationError, bounded_repr

E = TypeVar("E", bound=enum.Enum)


class Choice(str, enum.Enum):
    """Base for riskopt's option Enums: members compare equal to, and accept, their string names.

    Subclasses get :meth:`coerce`, which turns a member or a (case-insensitive) name into a member
    and raises :class:`~riskopt.errors.UnknownNameError` listing the valid names otherwise.
    """

    def __str__(self) -> str:
        return self.value

    @classmethod
    def coerce(cls: type[E], value: Any, field: str = "") -> E:
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            def norm(text: str) -> str:  # 'point-mass', 'point_mass', 'pointmass' are one name
                return text.strip().lower().replace("_", "").replace("-", "").replace(" ", "")

            key = norm(value)
            for member in cls:  # type: ignore[attr-defined]
                if key in (norm(member.value), norm(member.name)):
                    return member
        raise UnknownNameError(field or cls.__name__.lower(), value, [m.value for m in cls])


def as_float(value: Any, field: str, *, finite: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise RiskoptTypeError(f"{field} must be a number, got {bounded_repr(value)}")
    out = float(value)
    if finite and not math.isfinite(out):
        raise ValidationError(field, "must be finite", out)
    return out


def positive(value: Any, field: str) -> float:
    out = as_float(value, field)
    if out <= 0:
        raise ValidationError(field, "must be > 0", out)
    return out


def nonnegative(value: Any, field: str) -> float:
    out = as_float(value, field)
    if out < 0:
        raise ValidationError(field, "must be >= 0", out)
    return out


def as_points(value: Any, field: str, *, dim: int = 2, min_count: int = 0) -> np.ndarray:
    """A float array of shape (n, dim), finite, read-only."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{field} must be an array of shape (n, {dim}), got {bounded_repr(value)}") from exc
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValidationError(field, f"must have shape (n, {dim})", f"shape {arr.shape}")
    if arr.shape[0] < min_count:
        raise ValidationError(field, f"must have at least {min_count} points", arr.shape[0])
    if not np.all(np.isfinite(arr)):
        raise ValidationError(field, "must contain only finite coordinates (no NaN or inf)",
                              arr.tolist())
    arr.setflags(write=False)
    return arr


def as_point(value: Any, field: str, *, dim: int = 2) -> np.ndarray:
    """A finite float array of shape (dim,), read-only."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{field} must be a point of {dim} numbers, got {bounded_repr(value)}") from exc
    if arr.shape != (dim,):
        raise ValidationError(field, f"must be a point of {dim} numbers", value)
    if not np.all(np.isfinite(arr)):
        raise ValidationError(field, "must contain only finite coordinates (no NaN or inf)",
                              arr.tolist())
    arr.setflags(write=False)
    return arr
