"""The import report: what :func:`~riskopt.airspace.load_zones` read, kept and dropped, and why.

It is kept on the result as ``ZoneSet.import_report``.  ``zones[i]`` describes zone ``i`` of
the set; ``dropped`` lists every feature or volume that did not become a zone with its reason
(not a zone shape, the policy, inactive at ``at``, outside the altitude band); ``inclusions``
are the inclusion fences of a QGroundControl plan, which are not zones (see
:mod:`riskopt.airspace.qgc`); ``notes`` say what was assumed (flat ground, standard atmosphere,
repeated vertices removed...).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["ImportedZone", "DroppedZone", "ImportReport"]


@dataclass(frozen=True)
class ImportedZone:
    """One zone of the set, as read.

    Attributes
    ----------
    index : int
        Its index in the :class:`~riskopt.zones.ZoneSet`.
    source : str
        The feature it came from (``features[2] ('EDR12').geometry[1]``).
    identifier, name : str or None
    kind : {"circle", "polygon"}
    floor, ceiling : float, metres above the origin's ground (``-inf`` / ``inf``: unbounded)
    restriction : str or None
    hard : bool
    weight : float
    schedule : str
        ``permanent``, or the published applicability.
    active : str
        ``yes``, ``no`` or ``partly`` at ``at`` (``not evaluated`` without ``at``).
    """

    index: int
    source: str
    identifier: str | None
    name: str | None
    kind: str
    floor: float
    ceiling: float
    restriction: str | None
    hard: bool
    weight: float
    schedule: str = "permanent"
    active: str = "not evaluated"

    @property
    def band(self) -> str:
        """``"50-120 m"``, ``"ground-120 m"``, ``"any height"``."""
        lo = "-inf" if self.floor == -math.inf else f"{self.floor:g}"
        hi = "inf" if self.ceiling == math.inf else f"{self.ceiling:g}"
        return "any height" if lo == "-inf" and hi == "inf" else f"{lo} to {hi} m"


@dataclass(frozen=True)
class DroppedZone:
    """A feature or volume that is not in the set, and why."""

    source: str
    reason: str
    identifier: str | None = None
    name: str | None = None


@dataclass(frozen=True)
class ImportReport:
    """What a zone file gave.

    Attributes
    ----------
    file : str
    format : str
    origin : tuple (lat, lon, ground altitude AMSL)
    at : tuple of two ISO 8601 texts, or None
        The instant (twice) or window the schedules were evaluated for.
    band : tuple (low, high) metres, or None
    features : int
        Features (or fences, placemarks) in the file.
    zones : tuple of ImportedZone
    dropped : tuple of DroppedZone
    inclusions : tuple of dict
        Inclusion fences (QGroundControl), each ``{"source", "kind", "points" or "center" and
        "radius"}`` in local metres.
    notes : tuple of str
    """

    file: str
    format: str
    origin: tuple[float, float, float]
    at: tuple[str, str] | None
    band: tuple[float, float] | None
    features: int
    zones: tuple[ImportedZone, ...] = ()
    dropped: tuple[DroppedZone, ...] = ()
    inclusions: tuple[dict, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready; infinite bands as None)."""
        out = asdict(self)
        for z in out["zones"]:
            for k in ("floor", "ceiling"):
                if not math.isfinite(z[k]):
                    z[k] = None
        return out

    def lines(self) -> list[str]:
        """A human-readable summary, one line each."""
        out = [f"{self.file}: {self.format}, {self.features} feature(s) read, "
               f"{len(self.zones)} zone(s) kept, {len(self.dropped)} dropped"]
        for d in self.dropped:
            out.append(f"  dropped {d.source}: {d.reason}")
        for inc in self.inclusions:
            out.append(f"  inclusion fence {inc['source']} ({inc['kind']}): not a zone, kept "
                       "in the report")
        out += [f"  note: {n}" for n in self.notes]
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())
