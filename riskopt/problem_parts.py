"""The small value types of a :class:`~riskopt.Problem`: free sides, the objective, the
geographic origin, the altitude band and the departure time."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Any

from ._validation import Choice, as_float, nonnegative, positive
from .errors import RiskoptTypeError, ValidationError
from .exposure import Per

__all__ = ["Side", "FreeSide", "Objective", "Origin", "AltitudeBand", "as_band",
           "as_departure"]


class Side(Choice):
    """A side of the terrain for free entry or exit."""

    X_MIN = "x_min"
    X_MAX = "x_max"


@dataclass(frozen=True)
class FreeSide:
    """Free entry (start) or exit (goal) anywhere on a side of the terrain (the paper's traversal).

    Examples
    --------
    >>> FreeSide("x_max").side
    <Side.X_MAX: 'x_max'>
    """

    side: Side

    def __post_init__(self) -> None:
        object.__setattr__(self, "side", Side.coerce(self.side, "side"))

    def to_dict(self) -> dict[str, str]:
        return {"x": self.side.value}


@dataclass(frozen=True)
class Objective:
    """Weights of ``w_risk R + w_time T + w_energy E`` and whether R is per distance or time.

    Examples
    --------
    >>> Objective(risk=2.0).time
    1.0
    """

    risk: float = 1.0
    time: float = 1.0
    energy: float = 0.0
    per: Per = Per.DISTANCE

    def __post_init__(self) -> None:
        for name in ("risk", "time", "energy"):
            object.__setattr__(self, name, nonnegative(getattr(self, name), name))
        object.__setattr__(self, "per", Per.coerce(self.per, "per"))
        if self.risk == self.time == self.energy == 0:
            raise ValidationError("objective", "must have at least one positive weight",
                                  self.to_dict())

    def to_dict(self) -> dict[str, Any]:
        return {"risk": self.risk, "time": self.time, "energy": self.energy,
                "per": self.per.value}


@dataclass(frozen=True)
class Origin:
    """Geographic position (WGS84 degrees, metres) of the local frame's origin.

    The local frame is East-North-Up: ``x`` east, ``y`` north, in metres.

    Examples
    --------
    >>> Origin(lat=95, lon=0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: lat must be in [-90, 90], got 95.0
    """

    lat: float
    lon: float
    alt: float = 0.0

    def __post_init__(self) -> None:
        lat = as_float(self.lat, "lat")
        lon = as_float(self.lon, "lon")
        if not -90 <= lat <= 90:
            raise ValidationError("lat", "must be in [-90, 90]", lat)
        if not -180 <= lon <= 180:
            raise ValidationError("lon", "must be in [-180, 180]", lon)
        object.__setattr__(self, "lat", lat)
        object.__setattr__(self, "lon", lon)
        object.__setattr__(self, "alt", as_float(self.alt, "alt"))

    def to_dict(self) -> dict[str, float]:
        return {"lat": self.lat, "lon": self.lon, "alt": self.alt}


@dataclass(frozen=True)
class AltitudeBand:
    """The heights a flight may use (metres above the origin's ground, local ``z``).

    Parameters
    ----------
    min, max : float, metres, 0 < min <= max
    start : float, metres, optional
        Altitude at departure and arrival (default ``min``); must lie in the band.

    Examples
    --------
    >>> AltitudeBand(20, 120).start
    20.0
    >>> AltitudeBand(20, 120, start=150)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: altitude.start must lie in the band [20, 120] m, got 150.0
    """

    min: float
    max: float
    start: float | None = None

    def __post_init__(self) -> None:
        lo = positive(self.min, "altitude.min")
        hi = positive(self.max, "altitude.max")
        if hi < lo:
            raise ValidationError("altitude.max", f"must be >= altitude.min ({lo:g} m)", hi)
        s = lo if self.start is None else positive(self.start, "altitude.start")
        if not lo <= s <= hi:
            raise ValidationError("altitude.start", f"must lie in the band [{lo:g}, {hi:g}] m",
                                  s)
        object.__setattr__(self, "min", lo)
        object.__setattr__(self, "max", hi)
        object.__setattr__(self, "start", s)

    @property
    def is_level(self) -> bool:
        """True for a single flight altitude (``min == max``)."""
        return self.min == self.max

    def to_dict(self) -> float | dict[str, float]:
        """A number for a level flight, else ``{min, max}`` (and ``start`` when not ``min``)."""
        if self.is_level:
            return self.min
        out = {"min": self.min, "max": self.max}
        if self.start != self.min:
            out["start"] = self.start
        return out


def as_band(value: Any) -> AltitudeBand:
    """``altitude`` as given (a number, a mapping ``{min, max[, start]}`` or a band).

    Examples
    --------
    >>> as_band(30), as_band({"min": 20, "max": 120}).max
    (AltitudeBand(min=30.0, max=30.0, start=30.0), 120.0)
    """
    if isinstance(value, AltitudeBand):
        return value
    if isinstance(value, Mapping):
        bad = sorted(set(value) - {"min", "max", "start"})
        if bad:
            raise ValidationError(f"altitude.{bad[0]}", "is not a valid key; valid keys: min, "
                                  "max, start")
        for key in ("min", "max"):
            if key not in value:
                raise ValidationError(f"altitude.{key}", "is required for an altitude band")
        return AltitudeBand(value["min"], value["max"], value.get("start"))
    a = positive(value, "altitude")
    return AltitudeBand(a, a)


def as_departure(value: Any) -> datetime | None:
    """The departure time as an aware datetime (ISO 8601 text or a datetime; None: unset).

    Examples
    --------
    >>> as_departure("2026-06-20T18:00Z").isoformat()
    '2026-06-20T18:00:00+00:00'
    >>> as_departure("2026-06-20T18:00")
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: departure must be a date-time with a time zone (e.g. 2026-06-20T18:00Z), got '2026-06-20T18:00'
    """
    if value is None:
        return None
    if isinstance(value, str):
        try:
            out = datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
        except ValueError:
            raise ValidationError("departure", "must be an ISO 8601 date-time with a time zone "
                                  "(e.g. 2026-06-20T18:00Z)", value) from None
    elif isinstance(value, datetime):
        out = value
    else:
        raise RiskoptTypeError(f"departure must be an ISO 8601 date-time text or a datetime, "
                               f"got {value!r}")
    if out.tzinfo is None or out.utcoffset() is None:
        raise ValidationError("departure", "must be a date-time with a time zone "
                              "(e.g. 2026-06-20T18:00Z)", value)
    return out.astimezone(timezone.utc)
