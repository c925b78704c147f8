"""How a published restriction level becomes a riskopt zone: hard (an obstacle), a weighted
risk, or nothing.

The default table (:class:`RestrictionPolicy`):

=====================  ============  ===================================================
restriction            default       why
=====================  ============  ===================================================
``PROHIBITED``         ``"hard"``    no flight without an exemption: an obstacle
``REQ_AUTHORISATION``  weight 1.0    flyable with a permission: a risk to keep short
``CONDITIONAL``        weight 0.5    flyable under conditions (e.g. class, height)
``NO_RESTRICTION``     weight 0.1    published for information (e.g. a notice)
none given             weight 1.0    plain GeoJSON, KML, OpenAIP airspace without a level
=====================  ============  ===================================================

Each entry may be ``"hard"``, a positive weight, or ``None`` (the zone is not imported: the
import report lists it as dropped by the policy).  Imported zones have the ``uniform`` profile:
the published zone is a step (inside or not), as polygons are.  A file that states ``hard`` or
``weight`` itself (riskopt's own GeoJSON export) keeps what it states.

Examples
--------
>>> from riskopt.zones import Restriction
>>> RestrictionPolicy().decide(Restriction.PROHIBITED), RestrictionPolicy().decide(None)
(('hard', 1.0), ('soft', 1.0))
>>> strict = RestrictionPolicy(req_authorisation="hard", no_restriction=None)
>>> strict.decide("REQ_AUTHORISATION"), strict.decide("NO_RESTRICTION")
(('hard', 1.0), ('drop', None))
>>> RestrictionPolicy(conditional=-1)
Traceback (most recent call last):
...
riskopt.errors.ValidationError: policy.conditional must be 'hard', a weight > 0, or None (not imported), got -1
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

from ..errors import ValidationError
from ..zones import Profile, Restriction

__all__ = ["RestrictionPolicy", "DEFAULT_POLICY"]

Entry = Any  # "hard" | float > 0 | None


@dataclass(frozen=True)
class RestrictionPolicy:
    """The table from restriction level to hard / weight / not imported (see the module).

    Parameters
    ----------
    prohibited, req_authorisation, conditional, no_restriction, unspecified : "hard", float > 0 or None
        Keyword-only.  ``unspecified`` is for zones published without a level.
    profile : Profile or str, default ``"uniform"``
        Profile of the imported circle zones (polygons are always uniform).
    """

    prohibited: Entry = field(default="hard", kw_only=True)
    req_authorisation: Entry = field(default=1.0, kw_only=True)
    conditional: Entry = field(default=0.5, kw_only=True)
    no_restriction: Entry = field(default=0.1, kw_only=True)
    unspecified: Entry = field(default=1.0, kw_only=True)
    profile: Profile = field(default=Profile.UNIFORM, kw_only=True)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "profile":
                continue
            v = getattr(self, f.name)
            ok = v is None or (isinstance(v, str) and v.lower() == "hard") or (
                isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                and v != float("inf"))
            if not ok:
                raise ValidationError(f"policy.{f.name}", "must be 'hard', a weight > 0, or "
                                      "None (not imported)", v)
            if isinstance(v, str):
                object.__setattr__(self, f.name, "hard")
            elif v is not None:
                object.__setattr__(self, f.name, float(v))
        object.__setattr__(self, "profile", Profile.coerce(self.profile, "policy.profile"))

    def entry(self, restriction: Restriction | str | None) -> Entry:
        """The table's entry for a restriction level (None: ``unspecified``)."""
        if restriction is None:
            return self.unspecified
        r = Restriction.coerce(restriction, "restriction")
        return getattr(self, r.name.lower())

    def decide(self, restriction: Restriction | str | None) -> tuple[str, float | None]:
        """``("hard", 1.0)``, ``("soft", weight)`` or ``("drop", None)``."""
        e = self.entry(restriction)
        if e is None:
            return "drop", None
        if e == "hard":
            return "hard", 1.0
        return "soft", float(e)

    def to_dict(self) -> dict[str, Any]:
        """The table as a mapping (problem-file form)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["profile"] = self.profile.value
        return out


DEFAULT_POLICY = RestrictionPolicy()
