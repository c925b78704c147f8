"""A zone from its problem-file mapping (the inverse of ``zone.to_dict()``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import RiskoptTypeError, ValidationError, suggest
from .circle import CircleZone
from .polygon import PolygonZone

__all__ = ["zone_from_dict", "CIRCLE_KEYS", "POLYGON_KEYS"]

_COMMON = ("weight", "profile", "floor", "ceiling", "hard", "active", "identifier", "name",
           "restriction")
CIRCLE_KEYS = ("center", "radius", "sigma", "velocity", "growth") + _COMMON
POLYGON_KEYS = ("polygon",) + _COMMON


def zone_from_dict(data: Any, where: str = "zone") -> CircleZone | PolygonZone:
    """Build a zone from a mapping; errors name ``where`` and the field.

    Examples
    --------
    >>> zone_from_dict({"center": [0, 0], "radius": 5, "ceiling": 60}).ceiling
    60.0
    >>> zone_from_dict({"center": [0, 0], "radius": 5, "ceilling": 60}, "zones[3]")
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: zones[3].ceilling is not a valid key; valid keys: center, radius, sigma, velocity, growth, weight, profile, floor, ceiling, hard, active, identifier, name, restriction (did you mean 'ceiling'?)
    """
    if not isinstance(data, Mapping):
        raise ValidationError(where, "must be a mapping with 'center' and 'radius', or "
                              "'polygon'", data)
    if "polygon" in data:
        valid, ctor, required = POLYGON_KEYS, PolygonZone, ()
    else:
        valid, ctor, required = CIRCLE_KEYS, CircleZone, ("center", "radius")
    for key in data:
        if key not in valid:
            raise ValidationError(f"{where}.{key}", "is not a valid key; valid keys: "
                                  + ", ".join(valid), hint=suggest(str(key), valid))
    for req in required:
        if req not in data:
            raise ValidationError(f"{where}.{req}", "is required for a circle zone")
    try:
        return ctor(**data)
    except (ValidationError, RiskoptTypeError) as err:
        raise err.prefixed(where) from None
