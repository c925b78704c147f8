"""The polygon zone: uniform density inside a simple polygon (a prism when it has a band)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._validation import as_points, positive
from ..errors import GeometryError, ValidationError
from ._attrs import Profile, ZoneAttrs

__all__ = ["PolygonZone"]


@dataclass(frozen=True, eq=False)
class PolygonZone(ZoneAttrs):
    """A polygonal risky zone with uniform density ``weight`` inside.

    Parameters
    ----------
    polygon : shapely.Polygon or array_like, shape (n, 2)
        A valid simple polygon (a ring of at least 3 points; closing the ring is optional).
    weight : float, > 0, default 1
    profile : Profile or str, default ``"uniform"``
        Only ``"uniform"`` is supported for polygons.
    floor, ceiling, hard, active, identifier, name, restriction
        Keyword-only, see :class:`~riskopt.zones.ZoneAttrs`.

    Examples
    --------
    >>> z = PolygonZone([[0, 0], [2, 0], [2, 2], [0, 2]], weight=0.5)
    >>> z.density([[1, 1], [3, 3]]).tolist()
    [0.5, 0.0]
    >>> PolygonZone([[0, 0], [2, 2], [2, 0], [0, 2]])
    Traceback (most recent call last):
    ...
    riskopt.errors.GeometryError: polygon must be a valid simple polygon (Self-intersection[1 1]), ...
    """

    polygon: Any
    weight: float = 1.0
    profile: Profile = Profile.UNIFORM

    def __post_init__(self) -> None:
        import shapely
        from shapely.validation import explain_validity

        poly = self.polygon
        if not isinstance(poly, shapely.Polygon):
            ring = as_points(poly, "polygon", min_count=3)
            if np.array_equal(ring[0], ring[-1]):
                ring = ring[:-1]
            if len(ring) < 3:
                raise GeometryError("polygon", "must have at least 3 distinct vertices",
                                    ring.tolist())
            poly = shapely.Polygon(ring)
            shown = ring.tolist()
        else:
            shown = [list(c) for c in poly.exterior.coords]
        if poly.is_empty or not poly.is_valid or poly.area <= 0:
            why = explain_validity(poly) if not poly.is_empty else "empty"
            if why == "Valid Geometry":
                why = "zero area"
            raise GeometryError("polygon", f"must be a valid simple polygon ({why})", shown)
        poly = shapely.orient_polygons(poly) if hasattr(shapely, "orient_polygons") else poly
        shapely.prepare(poly)
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "weight", positive(self.weight, "weight"))
        prof = Profile.coerce(self.profile, "profile")
        if prof is not Profile.UNIFORM:
            raise ValidationError("profile", "must be 'uniform' for a polygon zone "
                                  "(depth profiles are defined for circles only)", prof.value)
        object.__setattr__(self, "profile", prof)
        self._check_attrs()

    @property
    def vertices(self) -> np.ndarray:
        """Exterior ring without the closing point, shape (n, 2)."""
        return np.asarray(self.polygon.exterior.coords)[:-1]

    def density(self, points: Any) -> np.ndarray:
        """Risk density at ``points`` (shape (n, 2) -> (n,))."""
        out = self.weight * self.contains(points).astype(float)
        return out[()] if out.ndim == 0 else out

    @property
    def is_static(self) -> bool:
        """True when the zone has no activity windows (polygons do not move)."""
        return self.active is None

    moves = False

    def at(self, t: float) -> PolygonZone | None:
        """The zone as it is at time ``t`` (None when inactive then)."""
        return replace(self, active=None) if bool(self.active_at(t)) else None

    def density_at(self, points: Any, t: Any = 0.0) -> np.ndarray:
        """Density at 3-D ``points`` (n, 3) — or planar (n, 2), ignoring the band — at times
        ``t`` (s), accounting for the band and ``active``."""
        p = np.asarray(points, dtype=float)
        t = np.broadcast_to(np.asarray(t, dtype=float), p.shape[:-1])
        ok = self.active_at(t)
        if p.shape[-1] == 3:
            ok = ok & self.in_band(p[..., 2])
        out = np.where(ok, self.weight * self.contains(p[..., :2]), 0.0)
        return out[()] if out.ndim == 0 else out

    def inflated(self, clearance: float) -> PolygonZone:
        """The polygon buffered by ``clearance`` metres (mitred corners), attributes kept."""
        if clearance == 0:
            return self
        return replace(self, polygon=self.polygon.buffer(clearance, join_style="mitre"))

    def contains(self, points: Any) -> np.ndarray:
        """Whether points lie in the open polygon (the boundary is outside)."""
        import shapely

        p = np.asarray(points, dtype=float)
        inside = shapely.contains_xy(self.polygon, p[..., 0], p[..., 1])
        on_edge = shapely.intersects_xy(self.polygon.exterior, p[..., 0], p[..., 1])
        return np.asarray(inside & ~on_edge)

    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max)."""
        return tuple(float(v) for v in self.polygon.bounds)  # type: ignore[return-value]

    def to_dict(self) -> dict[str, Any]:
        """A plain mapping, as in problem files."""
        out = {"polygon": self.vertices.tolist(), "weight": self.weight,
               "profile": self.profile.value}
        out.update(self._attr_dict())
        return out

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, PolygonZone) and self.weight == other.weight
                and np.array_equal(self.vertices, other.vertices)
                and self._attr_key() == other._attr_key())

    def __hash__(self) -> int:
        return hash((self.vertices.tobytes(), self.weight) + self._attr_key())

    def __repr__(self) -> str:
        return (f"PolygonZone({len(self.vertices)} vertices, weight={self.weight!r}"
                f"{self._attr_repr()})")
