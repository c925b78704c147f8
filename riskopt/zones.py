"""Risky zones: circular zones with a risk profile, polygon zones, and :class:`ZoneSet`.

A circular zone (the paper's model) has a source point ``center`` ``p``, a sensitivity distance
``radius`` ``r > 0`` and a weight ``w > 0``.  Its risk *density* at distance ``d = |x - p|`` is

==============  =======================  =====================================================
profile         density for ``d < r``    meaning
==============  =======================  =====================================================
``linear``      ``w (r - d)``            the paper's ``V(r, x) = r - x`` (default)
``uniform``     ``w``                    time (or distance) spent in the zone; chord length
``quadratic``   ``w (r² - d²) / r``      smooth at the centre, same peak ``w r`` as ``linear``
``gaussian``    ``w exp(-d²/(2σ²))``     a plume of width ``sigma`` (default ``r/3``), truncated
==============  =======================  =====================================================

and 0 for ``d >= r`` (the boundary itself carries no risk).  Each profile is an object of
:mod:`riskopt.profiles` (density, integrals, the planners' kernels) found in its registry.  A polygon zone has the ``uniform``
profile: density ``w`` in the open polygon.

:class:`ZoneSet` stores the zones as arrays (``centers (k, 2)``, ``radii (k,)``, ``weights (k,)``)
for vectorized queries, plus a shapely STRtree of the zones' bounding boxes to find quickly which
zones a piece of path can touch.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from . import profiles as _profiles
from ._validation import Choice, as_point, as_points, nonnegative, positive
from .errors import GeometryError, RiskoptTypeError, ValidationError

__all__ = ["Profile", "CircleZone", "PolygonZone", "Zone", "ZoneSet", "as_zoneset"]


class Profile(Choice):
    """Risk density profile of a zone (accepts the string names)."""

    LINEAR = "linear"
    UNIFORM = "uniform"
    QUADRATIC = "quadratic"
    GAUSSIAN = "gaussian"


_ORDER = tuple(Profile)        # ZoneSet keeps each circle's place in it; groups come in this order
_PARAM_FIELDS = {"sigma": "sigmas"}          # profile parameter -> ZoneSet array


@dataclass(frozen=True, eq=False)
class CircleZone:
    """A circular risky zone.

    Parameters
    ----------
    center : array_like, shape (2,), metres
        The source point ``p``.
    radius : float, metres, > 0
        The sensitivity distance ``r``.
    weight : float, > 0, default 1
        Multiplies the density.
    profile : Profile or str, default ``"linear"``
        ``"linear"``, ``"uniform"``, ``"quadratic"`` or ``"gaussian"`` (see the module
        docstring).
    sigma : float, metres, > 0, optional
        Width of a ``gaussian`` zone's plume (None: ``radius / 3``); only for that profile.

    Examples
    --------
    >>> z = CircleZone([0, 0], 2.0)
    >>> z.density([[0, 0], [1, 0], [2, 0]]).tolist()
    [2.0, 1.0, 0.0]
    >>> g = CircleZone([0, 0], 3.0, profile="gaussian")          # sigma = 1
    >>> g.density([[0, 0], [1, 0], [3, 0]]).round(6).tolist()
    [1.0, 0.606531, 0.0]
    >>> CircleZone([0, 0], -2.0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: radius must be > 0, got -2.0
    """

    center: np.ndarray
    radius: float
    weight: float = 1.0
    profile: Profile = Profile.LINEAR
    sigma: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, "center"))
        object.__setattr__(self, "radius", positive(self.radius, "radius"))
        object.__setattr__(self, "weight", positive(self.weight, "weight"))
        object.__setattr__(self, "profile", Profile.coerce(self.profile, "profile"))
        if self.sigma is not None:
            object.__setattr__(self, "sigma", positive(self.sigma, "sigma"))
            if self.profile is not Profile.GAUSSIAN:
                raise ValidationError("sigma", "applies to the 'gaussian' profile only (this "
                                      f"zone is '{self.profile.value}')", self.sigma)

    @property
    def risk_profile(self) -> _profiles.RiskProfile:
        """The :mod:`riskopt.profiles` object of this zone's profile."""
        return _profiles.get(self.profile.value)

    @property
    def profile_params(self) -> dict[str, Any]:
        """This zone's keyword arguments of the profile's methods (e.g. ``sigma``)."""
        return {name: getattr(self, name) for name in self.risk_profile.params}

    def density(self, points: Any) -> np.ndarray:
        """Risk density at ``points`` (shape (n, 2) -> (n,); (2,) -> scalar)."""
        p = np.asarray(points, dtype=float)
        d = np.hypot(p[..., 0] - self.center[0], p[..., 1] - self.center[1])
        out = np.asarray(self.risk_profile.density(d, self.radius, self.weight,
                                                   **self.profile_params))
        return out[()] if out.ndim == 0 else out

    def contains(self, points: Any) -> np.ndarray:
        """Whether points lie in the open disk."""
        p = np.asarray(points, dtype=float)
        return np.hypot(p[..., 0] - self.center[0], p[..., 1] - self.center[1]) < self.radius

    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max)."""
        cx, cy = self.center
        return (cx - self.radius, cy - self.radius, cx + self.radius, cy + self.radius)

    def inflated(self, clearance: float) -> CircleZone:
        """The same zone with ``radius + clearance`` (a gaussian plume keeps its width, so
        only its truncation moves out)."""
        gauss = self.profile is Profile.GAUSSIAN and self.sigma is None
        sigma = self.radius / 3.0 if gauss else self.sigma
        return CircleZone(self.center, self.radius + clearance, self.weight, self.profile, sigma)

    def to_dict(self) -> dict[str, Any]:
        """A plain mapping, as in problem files (``sigma`` only when set)."""
        out = {"center": [float(v) for v in self.center], "radius": self.radius,
               "weight": self.weight, "profile": self.profile.value}
        if self.sigma is not None:
            out["sigma"] = self.sigma
        return out

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, CircleZone) and np.array_equal(self.center, other.center)
                and (self.radius, self.weight, self.profile, self.sigma)
                == (other.radius, other.weight, other.profile, other.sigma))

    def __hash__(self) -> int:
        return hash((tuple(self.center), self.radius, self.weight, self.profile, self.sigma))

    def __repr__(self) -> str:
        sigma = "" if self.sigma is None else f", sigma={self.sigma!r}"
        return (f"CircleZone(center={self.center.tolist()}, radius={self.radius!r}, "
                f"weight={self.weight!r}, profile='{self.profile.value}'{sigma})")


@dataclass(frozen=True, eq=False)
class PolygonZone:
    """A polygonal risky zone with uniform density ``weight`` inside.

    Parameters
    ----------
    polygon : shapely.Polygon or array_like, shape (n, 2)
        A valid simple polygon (a ring of at least 3 points; closing the ring is optional).
    weight : float, > 0, default 1
    profile : Profile or str, default ``"uniform"``
        Only ``"uniform"`` is supported for polygons.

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

    @property
    def vertices(self) -> np.ndarray:
        """Exterior ring without the closing point, shape (n, 2)."""
        return np.asarray(self.polygon.exterior.coords)[:-1]

    def density(self, points: Any) -> np.ndarray:
        """Risk density at ``points`` (shape (n, 2) -> (n,))."""
        out = self.weight * self.contains(points).astype(float)
        return out[()] if out.ndim == 0 else out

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
        return {"polygon": self.vertices.tolist(), "weight": self.weight,
                "profile": self.profile.value}

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, PolygonZone) and self.weight == other.weight
                and np.array_equal(self.vertices, other.vertices))

    def __hash__(self) -> int:
        return hash((self.vertices.tobytes(), self.weight))

    def __repr__(self) -> str:
        return f"PolygonZone({len(self.vertices)} vertices, weight={self.weight!r})"


Zone = CircleZone | PolygonZone


def _per_zone(value: Any, k: int, field: str) -> np.ndarray:
    """``value`` as k floats (a scalar or a length-1 array is repeated)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{field} must be a number or an array of {k} numbers, "
                               f"got {value!r}") from exc
    try:
        return np.broadcast_to(arr, (k,))
    except ValueError:
        raise ValidationError(field, f"must be a scalar or have shape ({k},) like centers",
                              f"shape {arr.shape}") from None


class ZoneSet:
    """An immutable collection of zones with vectorized queries and a spatial index.

    Parameters
    ----------
    zones : iterable of CircleZone or PolygonZone
        In the order that ``per_zone`` results use.  An empty set is valid.

    Attributes
    ----------
    centers : ndarray, shape (kc, 2)
        Centres of the circle zones (``kc`` of them), in zone order.
    radii, weights : ndarray, shape (kc,)
    sigmas : ndarray, shape (kc,)
        Plume width of each circle zone (``radius / 3`` unless set; read by ``gaussian`` only).
    circle_ids : ndarray of int, shape (kc,)
        Index in the whole set of each circle zone.
    polygon_ids : ndarray of int, shape (kp,)
        Index in the whole set of each polygon zone.

    Examples
    --------
    >>> zs = ZoneSet.from_circles([[0, 0], [5, 0]], [1.0, 2.0])
    >>> len(zs), zs.radii.tolist()
    (2, [1.0, 2.0])
    >>> zs.density([[0, 0], [4, 0], [10, 0]]).tolist()
    [1.0, 1.0, 0.0]
    >>> len(ZoneSet([]))
    0
    """

    def __init__(self, zones: Iterable[Zone] = ()):
        if isinstance(zones, ZoneSet):
            zones = zones.zones
        items: list[Zone] = []
        for i, z in enumerate(zones):
            if not isinstance(z, (CircleZone, PolygonZone)):
                raise RiskoptTypeError(f"zones[{i}] must be a CircleZone or PolygonZone, "
                                       f"got {z!r}")
            items.append(z)
        self._zones = tuple(items)
        circ = [i for i, z in enumerate(items) if isinstance(z, CircleZone)]
        self.circle_ids = np.array(circ, dtype=int)
        self.polygon_ids = np.array([i for i, z in enumerate(items)
                                     if isinstance(z, PolygonZone)], dtype=int)
        cz = [items[i] for i in circ]
        self.centers = np.array([z.center for z in cz], dtype=float).reshape(-1, 2)
        self.radii = np.array([z.radius for z in cz], dtype=float)
        self.weights = np.array([z.weight for z in cz], dtype=float)
        self.sigmas = np.array([z.radius / 3.0 if z.sigma is None else z.sigma for z in cz],
                               dtype=float)
        self._order = np.array([_ORDER.index(z.profile) for z in cz], dtype=int)
        for arr in (self.circle_ids, self.polygon_ids, self.centers, self.radii, self.weights,
                    self.sigmas, self._order):
            arr.setflags(write=False)

    @classmethod
    def from_circles(cls, centers: Any, radii: Any, weights: Any = None,
                     profile: Profile | str = "linear", sigmas: Any = None) -> ZoneSet:
        """Build a set of circle zones from arrays (fast path, validated in bulk).

        Parameters
        ----------
        centers : array_like, shape (k, 2), metres
        radii : array_like, shape (k,) or scalar, metres, > 0
        weights : array_like, shape (k,) or scalar, optional (default 1), > 0
        profile : str, or sequence of str of length k
        sigmas : array_like, shape (k,) or scalar, metres, > 0, optional
            Plume widths of the ``gaussian`` zones (NaN or None: ``radius / 3``); ignored for
            the other profiles.

        Examples
        --------
        >>> ZoneSet.from_circles([[0, 0]], [-1.0])
        Traceback (most recent call last):
        ...
        riskopt.errors.ValidationError: zones[0].radius must be > 0, got -1.0
        >>> ZoneSet.from_circles([[0, 0]], [3.0], profile="gaussian").sigmas.tolist()
        [1.0]
        """
        c = as_points(centers, "centers")
        k = len(c)
        r = _per_zone(radii, k, "radii")
        w = _per_zone(1.0 if weights is None else weights, k, "weights")
        given = _per_zone(np.nan if sigmas is None else sigmas, k, "sigmas")
        unset = np.where(np.isnan(given), 1.0, given)        # NaN: the default, valid
        for name, arr in (("radius", r), ("weight", w), ("sigma", unset)):
            bad = np.flatnonzero(~(np.isfinite(arr) & (arr > 0)))
            if bad.size:
                i = int(bad[0])
                raise ValidationError(f"zones[{i}].{name}", "must be > 0"
                                      + ("" if np.isfinite(arr[i]) else " and finite"),
                                      float(arr[i]))
        if isinstance(profile, (str, Profile)):
            profs = [Profile.coerce(profile, "profile")] * k
        else:
            profs = [Profile.coerce(p, f"zones[{i}].profile") for i, p in enumerate(profile)]
        given = np.where([p is Profile.GAUSSIAN for p in profs], given, np.nan)  # others: none
        out = cls.__new__(cls)
        out._zones = None  # built lazily
        out._lazy = (c, r.copy(), w.copy(), profs, given)
        out.circle_ids = np.arange(k)
        out.polygon_ids = np.zeros(0, dtype=int)
        out.centers = c
        out.radii = r.copy()
        out.weights = w.copy()
        out.sigmas = np.where(np.isnan(given), r / 3.0, given)
        out._order = np.array([_ORDER.index(p) for p in profs], dtype=int)
        for arr in (out.circle_ids, out.polygon_ids, out.radii, out.weights, out.sigmas,
                    out._order):
            arr.setflags(write=False)
        return out

    @property
    def zones(self) -> tuple[Zone, ...]:
        """The zone objects, in order."""
        if self._zones is None:
            c, r, w, profs, sig = self._lazy
            self._zones = tuple(CircleZone(c[i], r[i], w[i], profs[i],
                                           None if np.isnan(sig[i]) else float(sig[i]))
                                for i in range(len(c)))
        return self._zones

    def __len__(self) -> int:
        return len(self.circle_ids) + len(self.polygon_ids)

    def __iter__(self) -> Iterator[Zone]:
        return iter(self.zones)

    def __getitem__(self, i: int) -> Zone:
        return self.zones[i]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ZoneSet) and self.zones == other.zones

    def __hash__(self) -> int:
        return hash(self.zones)

    def __repr__(self) -> str:
        return (f"ZoneSet({len(self.circle_ids)} circles, {len(self.polygon_ids)} polygons)")

    @property
    def all_circles(self) -> bool:
        """True when every zone is a circle (what the rectilinear closed forms need)."""
        return len(self.polygon_ids) == 0

    @cached_property
    def polygons(self) -> tuple[PolygonZone, ...]:
        """The polygon zones, in order."""
        return tuple(self.zones[i] for i in self.polygon_ids)  # type: ignore[misc]

    @cached_property
    def profiles(self) -> tuple[Profile, ...]:
        """Profile of each circle zone."""
        return tuple(_ORDER[int(i)] for i in self._order)

    def profile_groups(self, rows: Any = None
                       ) -> Iterator[tuple[_profiles.RiskProfile, np.ndarray, dict[str, Any]]]:
        """``(profile, where, params)`` per profile among the circle ``rows`` (indices into
        :attr:`centers`, repeats allowed; default all): ``where`` the positions in ``rows`` of
        that profile's zones, ``params`` their profile parameters as keyword arguments of the
        :class:`~riskopt.profiles.RiskProfile` methods (e.g. ``{"sigma": array}``).

        Examples
        --------
        >>> zs = ZoneSet.from_circles([[0, 0], [5, 0], [9, 0]], 1.0,
        ...                           profile=["linear", "gaussian", "linear"])
        >>> [(p.name, w.tolist(), sorted(kw)) for p, w, kw in zs.profile_groups()]
        [('linear', [0, 2], []), ('gaussian', [1], ['sigma'])]
        """
        rows = np.arange(len(self.radii)) if rows is None else np.asarray(rows, dtype=int)
        order = self._order[rows]
        for i in np.unique(order):
            prof = _profiles.get(_ORDER[int(i)].value)
            where = np.flatnonzero(order == i)
            params = {name: getattr(self, _PARAM_FIELDS[name])[rows[where]]
                      for name in prof.params}
            yield prof, where, params

    @cached_property
    def tree(self):
        """shapely STRtree over the zones' bounding boxes (circles first, then polygons).

        Tree index ``j`` is zone ``self.tree_ids[j]``.
        """
        import shapely

        boxes = shapely.box(self.centers[:, 0] - self.radii, self.centers[:, 1] - self.radii,
                            self.centers[:, 0] + self.radii, self.centers[:, 1] + self.radii)
        polys = [z.polygon for z in self.polygons]
        geoms = np.concatenate([np.asarray(boxes, dtype=object).reshape(-1),
                                np.array(polys, dtype=object).reshape(-1)])
        return shapely.STRtree(geoms)

    @cached_property
    def tree_ids(self) -> np.ndarray:
        """Zone index of each STRtree entry."""
        return np.concatenate([self.circle_ids, self.polygon_ids]).astype(int)

    def query_boxes(self, bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate (box, zone) pairs whose bounding boxes overlap.

        Parameters
        ----------
        bounds : ndarray, shape (m, 4)
            (x_min, y_min, x_max, y_max) of each query box.

        Returns
        -------
        box_idx, tree_idx : ndarray of int, shape (p,)
            Index of the query box and STRtree index (use :attr:`tree_ids` for the zone index;
            indices below ``len(circle_ids)`` are circle rows).
        """
        import shapely

        if len(self) == 0 or len(bounds) == 0:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        b = np.asarray(bounds, dtype=float).reshape(-1, 4)
        qs = shapely.box(b[:, 0], b[:, 1], b[:, 2], b[:, 3])
        pairs = self.tree.query(qs)
        return pairs[0].astype(int), pairs[1].astype(int)

    def density(self, points: Any) -> np.ndarray:
        """Total risk density at each point: shape (n, 2) -> (n,), a point (2,) -> scalar."""
        p = np.asarray(points, dtype=float)
        single = p.ndim == 1
        p = p.reshape(-1, 2)
        out = np.zeros(len(p))
        if len(self.circle_ids):
            bi, ti = self.query_boxes(np.column_stack([p, p]))
            circ = ti < len(self.circle_ids)
            bi, ti = bi[circ], ti[circ]
            d = np.hypot(p[bi, 0] - self.centers[ti, 0], p[bi, 1] - self.centers[ti, 1])
            val = np.zeros(len(d))
            for prof, m, params in self.profile_groups(ti):
                val[m] = prof.density(d[m], self.radii[ti[m]], self.weights[ti[m]], **params)
            np.add.at(out, bi, val)
        for z in self.polygons:
            out += z.density(p)
        return out[0] if single else out

    def contains(self, points: Any) -> np.ndarray:
        """Which zones contain each point (open sets): bool array (n, k)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        res = np.zeros((len(p), len(self)), dtype=bool)
        if len(self.circle_ids):
            d = np.hypot(p[:, None, 0] - self.centers[None, :, 0],
                         p[:, None, 1] - self.centers[None, :, 1])
            res[:, self.circle_ids] = d < self.radii[None, :]
        for j, z in zip(self.polygon_ids, self.polygons):
            res[:, j] = z.contains(p)
        return res

    def containing(self, point: Any) -> np.ndarray:
        """Indices of the zones whose interior contains ``point`` (shape (2,))."""
        return np.flatnonzero(self.contains(np.asarray(point, dtype=float)[None, :])[0])

    def inflated(self, clearance: float) -> ZoneSet:
        """Circle zones grown by ``clearance`` metres (polygons are buffered, mitred).

        Examples
        --------
        >>> ZoneSet.from_circles([[0, 0]], [1.0]).inflated(0.5).radii.tolist()
        [1.5]
        """
        c = nonnegative(clearance, "clearance")
        if c == 0:
            return self
        zs: list[Zone] = []
        for z in self.zones:
            if isinstance(z, CircleZone):
                zs.append(z.inflated(c))
            else:
                zs.append(PolygonZone(z.polygon.buffer(c, join_style="mitre"), z.weight))
        return ZoneSet(zs)

    def subset(self, indices: Sequence[int]) -> ZoneSet:
        """The zones at ``indices`` (in that order)."""
        return ZoneSet([self.zones[int(i)] for i in indices])

    def bounds(self) -> tuple[float, float, float, float] | None:
        """Bounding box of all zones, or None for an empty set."""
        if len(self) == 0:
            return None
        b = np.array([z.bounds() for z in self.zones])
        return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()),
                float(b[:, 3].max()))

    def to_dicts(self) -> list[dict[str, Any]]:
        """The zones as plain mappings (problem-file form)."""
        return [z.to_dict() for z in self.zones]

    @property
    def min_radius(self) -> float:
        """Smallest circle radius (``inf`` without circles)."""
        return float(self.radii.min()) if len(self.radii) else math.inf


def as_zoneset(zones: Any) -> ZoneSet:
    """Accept a ZoneSet, a single zone, a sequence of zones, or None (no zones).

    Examples
    --------
    >>> len(as_zoneset(CircleZone([0, 0], 1.0))), len(as_zoneset(None))
    (1, 0)
    >>> as_zoneset(3)
    Traceback (most recent call last):
    ...
    riskopt.errors.RiskoptTypeError: zones must be a ZoneSet or a sequence of zones, got 3
    """
    if isinstance(zones, ZoneSet):
        return zones
    if isinstance(zones, (CircleZone, PolygonZone)):
        return ZoneSet([zones])
    if zones is None:
        return ZoneSet([])
    try:
        items = list(zones)
    except TypeError as exc:
        raise RiskoptTypeError(f"zones must be a ZoneSet or a sequence of zones, got {zones!r}"
                               ) from exc
    return ZoneSet(items)
