"""What every zone carries besides its shape: the altitude band, hardness, activity windows and
the identity an authority gave it.

A zone is a vertical prism: it counts only for heights ``floor < z < ceiling`` (metres in the
local frame, ``z`` being height above the origin's ground; ``-inf`` / ``inf`` when unbounded).
A *hard* zone is an obstacle (never flown through), a soft one a weighted risk.  ``active`` lists
the windows ``[t0, t1)`` (seconds from departure) in which the zone exists; ``None`` means always.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import Choice, as_float
from ..errors import RiskoptTypeError, ValidationError

__all__ = ["Profile", "Restriction", "ZoneAttrs", "windows"]


class Profile(Choice):
    """Risk density profile of a zone (accepts the string names)."""

    LINEAR = "linear"
    UNIFORM = "uniform"
    QUADRATIC = "quadratic"
    GAUSSIAN = "gaussian"


class Restriction(Choice):
    """Restriction level of a published UAS geographical zone (EUROCAE ED-269 names)."""

    PROHIBITED = "PROHIBITED"
    REQ_AUTHORISATION = "REQ_AUTHORISATION"
    CONDITIONAL = "CONDITIONAL"
    NO_RESTRICTION = "NO_RESTRICTION"


def windows(value: Any, field_name: str = "active") -> tuple[tuple[float, float], ...] | None:
    """Activity windows as sorted, merged ``((t0, t1), ...)`` seconds (None: always active).

    Examples
    --------
    >>> windows([[10, 20], [0, 5], [4, 8]])
    ((0.0, 8.0), (10.0, 20.0))
    >>> windows([[5, 1]])
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: active[0] must be a window [t0, t1] with t0 < t1 (seconds from departure), got [5.0, 1.0]
    """
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise RiskoptTypeError(f"{field_name} must be a list of [t0, t1] windows (seconds from "
                               f"departure), got {value!r}")
    out = []
    for i, w in enumerate(value):
        where = f"{field_name}[{i}]"
        try:
            t0, t1 = w
        except (TypeError, ValueError):
            raise ValidationError(where, "must be a window [t0, t1] (two numbers, seconds from "
                                  "departure)", w) from None
        t0 = as_float(t0, f"{where}[0]", finite=False)
        t1 = as_float(t1, f"{where}[1]", finite=False)
        if math.isnan(t0) or math.isnan(t1) or not t0 < t1:
            raise ValidationError(where, "must be a window [t0, t1] with t0 < t1 (seconds from "
                                  "departure)", [t0, t1])
        out.append((t0, t1))
    out.sort()
    merged: list[tuple[float, float]] = []
    for t0, t1 in out:
        if merged and t0 <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], t1))
        else:
            merged.append((t0, t1))
    return tuple(merged)


def _bound(value: Any, field_name: str, default: float) -> float:
    if value is None:
        return default
    out = as_float(value, field_name, finite=False)
    if math.isnan(out):
        raise ValidationError(field_name, "must be a number of metres (or None: unbounded)", out)
    return out


@dataclass(frozen=True, eq=False)
class ZoneAttrs:
    """Keyword-only attributes shared by every zone kind.

    Parameters
    ----------
    floor, ceiling : float, metres in the local frame, optional
        The zone counts only for heights ``floor < z < ceiling`` (None: unbounded, stored as
        ``-inf`` / ``inf``).  ``ceiling`` must exceed ``floor``.
    hard : bool, default False
        An obstacle (a no-fly zone) rather than a weighted risk.
    active : list of [t0, t1], seconds from departure, optional
        Windows in which the zone exists (None: always).
    identifier, name : str, optional
        As the publishing authority gave them.
    restriction : Restriction or str, optional
        ``PROHIBITED``, ``REQ_AUTHORISATION``, ``CONDITIONAL`` or ``NO_RESTRICTION``.
    """

    floor: float = field(default=-math.inf, kw_only=True)
    ceiling: float = field(default=math.inf, kw_only=True)
    hard: bool = field(default=False, kw_only=True)
    active: tuple[tuple[float, float], ...] | None = field(default=None, kw_only=True)
    identifier: str | None = field(default=None, kw_only=True)
    name: str | None = field(default=None, kw_only=True)
    restriction: Restriction | None = field(default=None, kw_only=True)

    def _check_attrs(self) -> None:
        set_ = object.__setattr__
        set_(self, "floor", _bound(self.floor, "floor", -math.inf))
        set_(self, "ceiling", _bound(self.ceiling, "ceiling", math.inf))
        if not self.ceiling > self.floor:
            raise ValidationError("ceiling", f"must be above floor ({self.floor:g} m)",
                                  self.ceiling)
        if not isinstance(self.hard, (bool, np.bool_)):
            raise RiskoptTypeError(f"hard must be true or false, got {self.hard!r}")
        set_(self, "hard", bool(self.hard))
        set_(self, "active", windows(self.active))
        for key in ("identifier", "name"):
            v = getattr(self, key)
            if v is not None and not isinstance(v, str):
                raise RiskoptTypeError(f"{key} must be a string, got {v!r}")
        if self.restriction is not None:
            set_(self, "restriction", Restriction.coerce(self.restriction, "restriction"))

    # ------------------------------------------------------------------ queries
    @property
    def has_band(self) -> bool:
        """True when the zone has a finite floor or ceiling."""
        return math.isfinite(self.floor) or math.isfinite(self.ceiling)

    def in_band(self, z: Any) -> np.ndarray:
        """Whether heights ``z`` (metres, any shape) lie strictly between floor and ceiling."""
        z = np.asarray(z, dtype=float)
        return (z > self.floor) & (z < self.ceiling)

    def active_at(self, t: Any) -> np.ndarray:
        """Whether the zone exists at times ``t`` (seconds from departure, any shape).

        Examples
        --------
        >>> from riskopt import CircleZone
        >>> CircleZone([0, 0], 1.0, active=[[0, 40]]).active_at([0, 39.9, 40]).tolist()
        [True, True, False]
        """
        t = np.asarray(t, dtype=float)
        if self.active is None:
            return np.ones(t.shape, dtype=bool)
        out = np.zeros(t.shape, dtype=bool)
        for t0, t1 in self.active:
            out |= (t >= t0) & (t < t1)
        return out

    def _attr_key(self) -> tuple:
        return (self.floor, self.ceiling, self.hard, self.active, self.identifier, self.name,
                self.restriction)

    def _attr_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if math.isfinite(self.floor):
            out["floor"] = self.floor
        if math.isfinite(self.ceiling):
            out["ceiling"] = self.ceiling
        if self.hard:
            out["hard"] = True
        if self.active is not None:
            out["active"] = [list(w) for w in self.active]
        for key in ("identifier", "name"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.restriction is not None:
            out["restriction"] = self.restriction.value
        return out

    def _attr_repr(self) -> str:
        d = self._attr_dict()
        return "".join(f", {k}={v!r}" for k, v in d.items())
