""":class:`ZoneSet`: zones as arrays for vectorized queries, plus the one spatial index."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from functools import cached_property
from typing import Any

import numpy as np

from .. import profiles as _profiles
from .._validation import as_points, nonnegative
from ..errors import RiskoptTypeError, ValidationError
from ._attrs import Profile
from .circle import CircleZone
from .polygon import PolygonZone

__all__ = ["Zone", "ZoneSet", "as_zoneset"]

Zone = CircleZone | PolygonZone
_ORDER = tuple(Profile)        # ZoneSet keeps each circle's place in it; groups come in this order
_PARAM_FIELDS = {"sigma": "sigmas"}          # profile parameter -> ZoneSet array



def _nan_none(value: Any) -> Any:
    """None entries of a per-zone list as NaN (the unbounded default)."""
    if isinstance(value, (list, tuple)):
        return [np.nan if v is None else v for v in value]
    return value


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
    floors, ceilings : ndarray, shape (k,), metres
        Each zone's band (``-inf`` / ``inf`` when unbounded), in zone order.
    hard : ndarray of bool, shape (k,)
        Which zones are obstacles.
    velocities : ndarray, shape (kc, 2), m/s
    growths : ndarray, shape (kc,), m/s
        Drift and radius growth of each circle zone.
    import_report : ImportReport or None
        What :func:`riskopt.load_zones` read and dropped, for a set it returned (None
        otherwise; derived sets such as ``at(t)`` or ``subset`` do not carry it).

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

    #: set by :func:`riskopt.load_zones` on the set it returns (an ImportReport)
    import_report: Any = None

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
        self.velocities = np.array([z.velocity for z in cz], dtype=float).reshape(-1, 2)
        self.growths = np.array([z.growth for z in cz], dtype=float)
        self.floors = np.array([z.floor for z in items], dtype=float)
        self.ceilings = np.array([z.ceiling for z in items], dtype=float)
        self.hard = np.array([z.hard for z in items], dtype=bool)
        self._any_active = any(z.active is not None for z in items)
        for arr in (self.circle_ids, self.polygon_ids, self.centers, self.radii, self.weights,
                    self.sigmas, self._order, self.velocities, self.growths, self.floors,
                    self.ceilings, self.hard):
            arr.setflags(write=False)

    @classmethod
    def from_circles(cls, centers: Any, radii: Any, weights: Any = None,
                     profile: Profile | str = "linear", sigmas: Any = None, *,
                     floors: Any = None, ceilings: Any = None, velocities: Any = None,
                     growths: Any = None, hard: Any = False) -> ZoneSet:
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
        floors, ceilings : array_like, shape (k,) or scalar, metres, keyword-only, optional
            Bands (None or NaN: unbounded).
        velocities : array_like, shape (k, 2) or (2,), m/s, keyword-only, optional
        growths : array_like, shape (k,) or scalar, m/s, keyword-only, optional
        hard : bool or array_like of bool, shape (k,), keyword-only, default False

        Examples
        --------
        >>> ZoneSet.from_circles([[0, 0]], [-1.0])
        Traceback (most recent call last):
        ...
        riskopt.errors.ValidationError: zones[0].radius must be > 0, got -1.0
        >>> ZoneSet.from_circles([[0, 0]], [3.0], profile="gaussian").sigmas.tolist()
        [1.0]
        >>> ZoneSet.from_circles([[0, 0], [9, 0]], 2.0, ceilings=[60, None]).ceilings.tolist()
        [60.0, inf]
        >>> ZoneSet.from_circles([[0, 0]], 2.0, floors=50, ceilings=40)
        Traceback (most recent call last):
        ...
        riskopt.errors.ValidationError: zones[0].ceiling must be above floor (50 m), got 40.0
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
        fl = _per_zone(np.nan if floors is None else _nan_none(floors), k, "floors")
        ce = _per_zone(np.nan if ceilings is None else _nan_none(ceilings), k, "ceilings")
        fl = np.where(np.isnan(fl), -math.inf, fl)
        ce = np.where(np.isnan(ce), math.inf, ce)
        bad = np.flatnonzero(~(ce > fl))
        if bad.size:
            i = int(bad[0])
            raise ValidationError(f"zones[{i}].ceiling", f"must be above floor ({fl[i]:g} m)",
                                  float(ce[i]))
        vel = np.zeros((k, 2)) if velocities is None else np.asarray(velocities, dtype=float)
        try:
            vel = np.broadcast_to(vel, (k, 2)).copy()
        except ValueError:
            raise ValidationError("velocities", f"must have shape (2,) or ({k}, 2)",
                                  f"shape {vel.shape}") from None
        gr = _per_zone(0.0 if growths is None else growths, k, "growths").copy()
        for name, arr in (("velocity", vel), ("growth", gr)):
            bad = np.flatnonzero(~np.isfinite(arr).reshape(k, -1).all(axis=1))
            if bad.size:
                raise ValidationError(f"zones[{int(bad[0])}].{name}", "must be finite",
                                      arr[int(bad[0])].tolist())
        hd = np.broadcast_to(np.asarray(hard), (k,))
        if hd.dtype != bool:
            raise RiskoptTypeError(f"hard must be true/false or {k} of them, got {hard!r}")
        out = cls.__new__(cls)
        out._zones = None  # built lazily
        out._lazy = (c, r.copy(), w.copy(), profs, given, fl, ce, vel, gr, hd.copy())
        out.circle_ids = np.arange(k)
        out.polygon_ids = np.zeros(0, dtype=int)
        out.centers = c
        out.radii = r.copy()
        out.weights = w.copy()
        out.sigmas = np.where(np.isnan(given), r / 3.0, given)
        out._order = np.array([_ORDER.index(p) for p in profs], dtype=int)
        out.velocities, out.growths = vel, gr
        out.floors, out.ceilings, out.hard = fl, ce, hd.copy()
        out._any_active = False
        for arr in (out.circle_ids, out.polygon_ids, out.radii, out.weights, out.sigmas,
                    out._order, out.velocities, out.growths, out.floors, out.ceilings,
                    out.hard):
            arr.setflags(write=False)
        return out

    @property
    def zones(self) -> tuple[Zone, ...]:
        """The zone objects, in order."""
        if self._zones is None:
            c, r, w, profs, sig, fl, ce, vel, gr, hd = self._lazy
            self._zones = tuple(CircleZone(c[i], r[i], w[i], profs[i],
                                           None if np.isnan(sig[i]) else float(sig[i]),
                                           floor=fl[i], ceiling=ce[i], velocity=vel[i],
                                           growth=gr[i], hard=bool(hd[i]))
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
        return ZoneSet([z.inflated(c) for z in self.zones])

    # ------------------------------------------------------------ bands, time, hardness
    @property
    def is_static(self) -> bool:
        """True when no zone moves, grows or has activity windows."""
        return (not self._any_active and not self.velocities.any()
                and not self.growths.any())

    @property
    def has_bands(self) -> bool:
        """True when some zone has a finite floor or ceiling."""
        return bool(np.isfinite(self.floors).any() or np.isfinite(self.ceilings).any())

    @property
    def any_hard(self) -> bool:
        """True when some zone is hard (an obstacle)."""
        return bool(self.hard.any())

    @property
    def hard_ids(self) -> np.ndarray:
        """Indices of the hard zones."""
        return np.flatnonzero(self.hard)

    @property
    def soft_ids(self) -> np.ndarray:
        """Indices of the soft (risk-weighted) zones."""
        return np.flatnonzero(~self.hard)

    def in_band(self, low: float, high: float) -> np.ndarray:
        """Indices of the zones whose band overlaps the altitude band ``(low, high)`` (m).

        Examples
        --------
        >>> zs = ZoneSet.from_circles([[0, 0], [9, 0]], 2.0, ceilings=[60, None])
        >>> zs.in_band(80, 120).tolist(), zs.in_band(20, 120).tolist()
        ([1], [0, 1])
        """
        return np.flatnonzero((self.floors < high) & (self.ceilings > low))

    def at(self, t: float) -> ZoneSet:
        """The static zones as they are at time ``t`` (s): moved, grown, inactive ones dropped.

        The result's zones are in the same order minus the dropped ones; their original indices
        are ``self.active_ids(t)``.
        """
        if self.is_static:
            return self
        return ZoneSet([z2 for z in self.zones if (z2 := z.at(t)) is not None])

    def active_ids(self, t: float) -> np.ndarray:
        """Indices of the zones that exist (active, not vanished) at time ``t`` (s)."""
        if self.is_static:
            return np.arange(len(self))
        return np.array([i for i, z in enumerate(self.zones) if z.at(t) is not None],
                        dtype=int)

    def density_at(self, points: Any, t: Any = 0.0) -> np.ndarray:
        """Total density at 3-D points (n, 3) — or planar (n, 2), ignoring the bands — at times
        ``t`` (scalar or (n,)), accounting for bands, motion and windows (a direct sum over the
        zones, for checks; planners use the specialised kernels).

        Examples
        --------
        >>> zs = ZoneSet.from_circles([[0, 0]], 2.0, ceilings=60)
        >>> zs.density_at([[0, 0, 30], [0, 0, 90]]).tolist()
        [2.0, 0.0]
        """
        p = np.asarray(points, dtype=float)
        single = p.ndim == 1
        p = p.reshape(-1, p.shape[-1])
        out = np.zeros(len(p))
        for z in self.zones:
            out += z.density_at(p, t)
        return out[0] if single else out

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
