r"""Does a curve touch a hard (no-fly) zone, with a margin?  The one check every planner,
``verify`` and every exporter share: :func:`hard_zone_check` (a :class:`Trajectory`),
:func:`pieces_hard_zone_check` (polynomial pieces, e.g. an NLP's) and
:func:`path_hard_zone_check` (a geometric :class:`~riskopt.geometry.Path` or polyline flown at
one altitude), each giving a :class:`HardZoneCheck` of :class:`HardZoneHit`.

**The test is exact on the continuous curve** (the legs, not only the waypoints).  A zone
``j`` with margin ``m`` is violated at time ``t`` when the curve point ``p(t)`` is

- within ``r_j(t) + m`` of the circle's centre ``c_j(t)`` (moving and growing circles
  included), or within ``m`` of (or inside) the polygon;
- and ``floor - m < z(t) < ceiling + m`` (the margin applies vertically too; planar curves
  have no ``z`` and are tested in plan view);
- and the zone is active at ``t`` (its windows ``[t0, t1)``, not vanished).

On a polynomial piece every one of these conditions changes only at a root of a polynomial
in the piece's parameter ``u``: ``|p - c|^2 - (r + m)^2`` for a circle (degree ``2K``:
centre and radius are linear in time); for each polygon edge ``a -> b`` the projection
``(p - a) . (b - a) / |b - a|^2`` and ``- 1``, the signed offset ``(p - a) x (b - a) / |b - a|``
and ``± m``, and ``|p - a|^2 - m^2``; ``z - floor + m`` and ``z - ceiling - m``; and the window
edges.  These roots (:func:`~riskopt.dynamics.polypieces.real_roots01`, to about 1e-12 of a
piece) cut each piece into sub-intervals on which membership is constant; each is decided at
its midpoint by a direct distance.  A tangency (the curve touching ``r + m`` exactly) is not a
violation; nor is a penetration of depth at most ``tol``.  The reported ``depth`` is the
largest of 17 evenly spaced interior samples of each violating interval (the detection, not the depth,
is exact).

Arcs of a geometric path are replaced by inscribed chords within ``arc_tolerance`` of them and
checked with the margin grown by that tolerance (conservative by at most ``arc_tolerance``).

Examples
--------
A leg between two waypoints that are both outside a zone still cuts it:

>>> from riskopt.zones import CircleZone, ZoneSet
>>> zs = ZoneSet([CircleZone([5, 0], 1.0, hard=True, name="TFR")])
>>> chk = path_hard_zone_check([[0, 0], [10, 0]], zs, margin=0.5, altitude=30.0)
>>> chk.ok, chk.first.zone, round(chk.first.depth, 6), round(chk.first.s, 6)
(False, 0, 1.5, 3.5)
>>> print(chk.first)
hard zone zones[0] 'TFR' entered at s = 3.5 m along the path, 1.5 m deep (margin 0.5 m)
>>> path_hard_zone_check([[0, 2], [10, 2]], zs, margin=0.5, altitude=30.0).ok
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import nonnegative
from ..errors import RiskoptTypeError, ValidationError
from ..geometry import Arc, Path, Straight
from ..zones import CircleZone, ZoneSet, as_zoneset
from .polypieces import bernstein_boxes, hermite_pieces, horner_rows, multiply, real_roots01

__all__ = ["HardZoneHit", "HardZoneCheck", "hard_zone_check", "pieces_hard_zone_check",
           "path_hard_zone_check", "zone_label", "zone_labels"]

_SAMPLES = 17


def zone_label(zones: ZoneSet, i: int) -> str:
    """How messages name zone ``i``: ``zones[i]`` plus its identifier and name when set.

    Examples
    --------
    >>> from riskopt.zones import CircleZone, ZoneSet
    >>> zone_label(ZoneSet([CircleZone([0, 0], 1.0, identifier="ED-R1", name="Range")]), 0)
    "zones[0] 'ED-R1' (Range)"
    """
    z = zones[int(i)]
    out = f"zones[{int(i)}]"
    if z.identifier:
        out += f" '{z.identifier}'"
        if z.name and z.name != z.identifier:
            out += f" ({z.name})"
    elif z.name:
        out += f" '{z.name}'"
    return out


def zone_labels(zones: ZoneSet, ids: Any, limit: int = 8) -> str:
    """Labels of zones ``ids`` joined by commas, ``and N more`` past ``limit``."""
    ids = [int(i) for i in ids]
    text = ", ".join(zone_label(zones, i) for i in ids[:limit])
    return text + (f" and {len(ids) - limit} more" if len(ids) > limit else "")


@dataclass(frozen=True)
class HardZoneHit:
    """The first violation of one hard zone.

    Attributes
    ----------
    zone : int
        Index in the zone set.
    label : str
        :func:`zone_label` (index, identifier, name).
    time : float
        First time the curve is within the zone plus margin, s (NaN for a path).
    s : float
        Distance along the path there, m (NaN for a trajectory).
    depth : float
        Deepest penetration into the zone plus margin, m (> 0; sampled, see the module).
    point : ndarray, shape (2,) or (3,)
        Where the curve enters, m.
    leg : int
        The piece (trajectory interval, path piece) it enters on.
    margin : float
        The margin checked, m.
    """

    zone: int
    label: str
    time: float
    s: float
    depth: float
    point: np.ndarray = field(compare=False)
    leg: int
    margin: float

    def __str__(self) -> str:
        where = (f"at t = {self.time:.6g} s (leg {self.leg})" if math.isfinite(self.time)
                 else f"at s = {self.s:.6g} m along the path")
        return (f"hard zone {self.label} entered {where}, {self.depth:.3g} m deep "
                f"(margin {self.margin:g} m)")


@dataclass(frozen=True)
class HardZoneCheck:
    """Result of a hard-zone check: ``ok`` (``bool(check)``) when no hard zone is touched.

    Attributes
    ----------
    hits : tuple of HardZoneHit
        One per violated zone (its first entry), by time (or distance along the path).
    margin : float
        m.
    checked : int
        How many hard zones were checked.
    """

    hits: tuple[HardZoneHit, ...]
    margin: float
    checked: int

    @property
    def ok(self) -> bool:
        """True when no hard zone (plus margin) is touched."""
        return not self.hits

    def __bool__(self) -> bool:
        return self.ok

    @property
    def first(self) -> HardZoneHit | None:
        """The earliest violation (None when ok)."""
        return self.hits[0] if self.hits else None

    @property
    def zones(self) -> tuple[int, ...]:
        """Indices of the violated zones."""
        return tuple(h.zone for h in self.hits)

    def __str__(self) -> str:
        if self.ok:
            return (f"clear of the {self.checked} hard zone{'s' if self.checked != 1 else ''}"
                    f" (margin {self.margin:g} m)")
        more = len(self.hits) - 1
        return str(self.first) + (f"; {more} more hard zone{'s' if more > 1 else ''} "
                                  "violated" if more else "")


# ---------------------------------------------------------------------------- the core


def _hard_subset(zones: Any) -> tuple[ZoneSet, np.ndarray]:
    zs = as_zoneset(zones)
    return zs, zs.hard_ids


def pieces_hard_zone_check(coef: Any, h: Any, zones: Any, *, t0: float = 0.0,
                           margin: float = 0.0, tol: float = 1e-6, planar_time: bool = True,
                           piece_margin: Any = None, lengths: Any = None) -> HardZoneCheck:
    """Check polynomial pieces against the hard zones (exact; the module docstring).

    Parameters
    ----------
    coef : array_like, shape (m, K+1, d), d = 2 or 3
        Ascending powers of each piece's ``u in [0, 1]`` (m); ``d = 3`` adds ``z`` (bands).
    h : array_like, shape (m,)
        Durations, s (consecutive, from ``t0``).
    zones : ZoneSet or sequence of zones
        Only the hard ones are checked.
    t0 : float, s
        Time of the first piece's start, seconds from departure (the zones' windows).
    margin : float, m, >= 0
    tol : float, m
        Penetrations up to this depth are not violations.
    planar_time : bool
        False: the pieces carry no time (a path): windows are ignored (always active,
        conservative), moving zones are taken at departure, hits report ``s`` not ``time``.
    piece_margin : array_like, shape (m,), optional
        Extra margin per piece (the arc tolerance of a path), m.
    lengths : array_like, shape (m,), optional
        Each piece's length, for ``s`` (paths: ``h`` is the length).

    Returns
    -------
    HardZoneCheck
    """
    zs, hid = _hard_subset(zones)
    m0 = nonnegative(margin, "margin")
    c = np.asarray(coef, dtype=float)
    if c.ndim != 3 or c.shape[2] not in (2, 3):
        raise ValidationError("coef", "must have shape (m, K+1, 2 or 3)", f"shape {c.shape}")
    hh = np.asarray(h, dtype=float).reshape(-1)
    if len(hid) == 0 or len(c) == 0:
        return HardZoneCheck((), m0, int(len(hid)))
    starts = t0 + np.concatenate([[0.0], np.cumsum(hh)[:-1]])
    pm = m0 + (np.zeros(len(c)) if piece_margin is None else np.asarray(piece_margin, float))
    boxes = bernstein_boxes(c)
    hits: dict[int, HardZoneHit] = {}
    t_lo, t_hi = float(starts[0]), float(starts[-1] + hh[-1])
    for j in hid:
        z = zs[int(j)]
        zb = _zone_box(z, t_lo, t_hi, planar_time)
        grow = pm[:, None]
        over = ((boxes[:, 0] - grow[:, 0] < zb[2]) & (boxes[:, 2] + grow[:, 0] > zb[0])
                & (boxes[:, 1] - grow[:, 0] < zb[3]) & (boxes[:, 3] + grow[:, 0] > zb[1]))
        pieces = np.flatnonzero(over)
        if pieces.size == 0:
            continue
        hit = _zone_hit(c, hh, starts, pieces, z, int(j), zs, pm, tol, planar_time, lengths,
                        m0)
        if hit is not None:
            hits[int(j)] = hit
    key = (lambda x: x.time) if planar_time else (lambda x: x.s)
    return HardZoneCheck(tuple(sorted(hits.values(), key=key)), m0, int(len(hid)))


def _zone_box(z: Any, t_lo: float, t_hi: float, timed: bool) -> tuple[float, ...]:
    if isinstance(z, CircleZone) and z.moves and timed:
        cs = z.center_at(np.array([t_lo, t_hi]))
        r = float(np.max(z.radius_at(np.array([t_lo, t_hi]))))
        return (cs[:, 0].min() - r, cs[:, 1].min() - r, cs[:, 0].max() + r, cs[:, 1].max() + r)
    return z.bounds()


def _pad(rows: list[np.ndarray], width: int) -> np.ndarray:
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def _zone_polys(c: np.ndarray, p: int, z: Any, start: float, hp: float, m: float,
                timed: bool) -> list[np.ndarray]:
    """Coefficient rows whose roots bound the zone's membership on piece ``p``."""
    P = c[p]                                   # (K+1, d)
    x, y = P[:, 0], P[:, 1]
    rows: list[np.ndarray] = []
    if isinstance(z, CircleZone):
        vel = z.velocity if timed else np.zeros(2)
        g = z.growth if timed else 0.0
        t_s = start if timed else 0.0
        dx = x.copy()
        dy = y.copy()
        dx[0] -= z.center[0] + vel[0] * t_s
        dy[0] -= z.center[1] + vel[1] * t_s
        if len(dx) > 1:
            dx[1] -= vel[0] * hp
            dy[1] -= vel[1] * hp
        else:
            dx = np.append(dx, -vel[0] * hp)
            dy = np.append(dy, -vel[1] * hp)
        rr = np.array([z.radius + g * t_s + m, g * hp])
        f = _add(_add(multiply(dx[None], dx[None])[0], multiply(dy[None], dy[None])[0]),
                 -multiply(rr[None], rr[None])[0])
        rows.append(f)
        if timed and z.growth < 0:
            rows.append(np.array([start - z.vanish_time, hp]))
    else:
        verts = z.vertices
        for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
            e = b - a
            L = float(np.hypot(*e))
            if L == 0:
                continue
            ax = x.copy()
            ay = y.copy()
            ax[0] -= a[0]
            ay[0] -= a[1]
            s = (ax * e[0] + ay * e[1]) / (L * L)
            cr = (ax * e[1] - ay * e[0]) / L
            rows += [s, _add(s, np.array([-1.0])), cr, _add(cr, np.array([-m])),
                     _add(cr, np.array([m])),
                     _add(_add(multiply(ax[None], ax[None])[0], multiply(ay[None], ay[None])[0]),
                          np.array([-m * m]))]
    if P.shape[1] == 3:
        zc = P[:, 2]
        if math.isfinite(z.floor):
            rows.append(_add(zc, np.array([-(z.floor - m)])))
        if math.isfinite(z.ceiling):
            rows.append(_add(zc, np.array([-(z.ceiling + m)])))
    if timed and z.active is not None:
        for w in z.active:
            for te in w:
                if math.isfinite(te):
                    rows.append(np.array([start - te, hp]))
    return rows


def _add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = max(len(a), len(b))
    out = np.zeros(n)
    out[:len(a)] += a
    out[:len(b)] += b
    return out


def _depth(z: Any, pts: np.ndarray, t: np.ndarray, m: float, timed: bool) -> np.ndarray:
    """Penetration (m) into the zone plus margin at points (n, d), times (n,); -inf outside
    its band or windows."""
    import shapely

    if isinstance(z, CircleZone):
        if timed:
            cen = z.center_at(t)
            rad = np.where(t < z.vanish_time, z.radius_at(t), -np.inf)
        else:
            cen, rad = np.broadcast_to(z.center, (len(t), 2)), np.full(len(t), z.radius)
        d = rad + m - np.hypot(pts[:, 0] - cen[:, 0], pts[:, 1] - cen[:, 1])
    else:
        inside = shapely.contains_xy(z.polygon, pts[:, 0], pts[:, 1])
        dist = shapely.distance(z.polygon.exterior, shapely.points(pts[:, 0:2]))
        d = m + np.where(inside, dist, -dist)
    ok = np.ones(len(t), dtype=bool)
    if pts.shape[1] == 3:
        ok &= (pts[:, 2] > z.floor - m) & (pts[:, 2] < z.ceiling + m)
    if timed:
        ok &= z.active_at(t)
    return np.where(ok, d, -np.inf)


def _zone_hit(c, hh, starts, pieces, z, j, zs, pm, tol, timed, lengths, margin
              ) -> HardZoneHit | None:
    width = 2 * c.shape[1] - 1
    rows, owner = [], []
    for p in pieces:
        r = _zone_polys(c, int(p), z, float(starts[p]), float(hh[p]), float(pm[p]), timed)
        rows += r
        owner += [int(p)] * len(r)
    mat = _pad(rows, max(width, max(len(r) for r in rows)))
    scale = np.max(np.abs(mat), axis=1, keepdims=True)
    mat = mat / np.where(scale > 0, scale, 1.0)
    row, u, _ = real_roots01(mat)
    owner = np.asarray(owner, dtype=int)
    best: HardZoneHit | None = None
    deepest = -np.inf
    cum = None if lengths is None else np.concatenate([[0.0], np.cumsum(lengths)])
    for p in pieces:
        cuts = np.unique(np.concatenate([[0.0, 1.0], u[owner[row] == p]]))
        a, b = cuts[:-1], cuts[1:]
        keep = b - a > 1e-13
        a, b = a[keep], b[keep]
        if not len(a):
            continue
        frac = (np.arange(_SAMPLES) + 0.5) / _SAMPLES        # interior: membership is constant
        uu = (a[:, None] + (b - a)[:, None] * frac[None, :])        # (q, S)
        pts = np.stack([horner_rows(np.repeat(c[p, :, k][None], uu.size, 0), uu.ravel())
                        for k in range(c.shape[2])], axis=1)
        tt = starts[p] + hh[p] * uu.ravel()
        dep = _depth(z, pts, tt, float(pm[p]), timed).reshape(uu.shape)
        bad = np.flatnonzero(dep.max(axis=1) > tol)
        if not bad.size:
            continue
        deepest = max(deepest, float(dep[bad].max()))
        if best is None:
            k = int(bad[0])
            u_in = float(a[k])
            pt = np.array([horner_rows(c[p, :, kk][None], np.array([u_in]))[0]
                           for kk in range(c.shape[2])])
            t_in = float(starts[p] + hh[p] * u_in) if timed else math.nan
            s_in = float(cum[p] + lengths[p] * u_in) if cum is not None else math.nan
            best = HardZoneHit(j, zone_label(zs, j), t_in, s_in, 0.0, pt, int(p), margin)
    if best is None:
        return None
    return HardZoneHit(best.zone, best.label, best.time, best.s, deepest, best.point, best.leg,
                       margin)


# ---------------------------------------------------------------------------- entry points


def hard_zone_check(trajectory: Any, zones: Any, *, margin: float = 0.0, tol: float = 1e-6,
                    time_offset: float = 0.0) -> HardZoneCheck:
    """Check a :class:`~riskopt.dynamics.trajectory.Trajectory` (its cubic Hermite position
    curve in x, y and z, the curve :meth:`~Trajectory.sample` evaluates) against every hard
    zone plus ``margin`` (m), honouring bands, motion and windows; exact (module docstring).

    ``time_offset`` (s) is added to the trajectory's times to make them seconds from
    departure (the zones' windows), default 0: ``t`` already is.

    Examples
    --------
    >>> import numpy as np
    >>> from riskopt.dynamics import PointMass, Trajectory
    >>> from riskopt.zones import CircleZone
    >>> m = PointMass()
    >>> x = [[0, 0, 30, 2, 0, 0], [10, 0, 30, 2, 0, 0]]
    >>> tr = Trajectory([0.0, 5.0], x, [[0, 0, 9.81]], m)
    >>> chk = hard_zone_check(tr, [CircleZone([5, 0.5], 1.0, hard=True)], margin=0.2)
    >>> chk.ok, round(chk.first.time, 4)
    (False, 1.9)
    >>> hard_zone_check(tr, [CircleZone([5, 0.5], 1.0, hard=True, ceiling=20)]).ok
    True
    >>> hard_zone_check(tr, [CircleZone([5, 0.5], 1.0, hard=True, active=[[3, 9]])]).ok
    True
    """
    if not hasattr(trajectory, "x") or not hasattr(trajectory, "t"):
        raise RiskoptTypeError(f"trajectory must be a Trajectory, got "
                               f"{type(trajectory).__name__}")
    coef, h = hermite_pieces(trajectory.t, trajectory.x[:, 0:3], trajectory.x[:, 3:6])
    return pieces_hard_zone_check(coef, h, zones, t0=float(trajectory.t[0]) + time_offset,
                                  margin=margin, tol=tol)


def path_hard_zone_check(path: Any, zones: Any, *, margin: float = 0.0,
                         altitude: float | None = None, tol: float = 1e-6,
                         arc_tolerance: float = 1e-4) -> HardZoneCheck:
    """Check a geometric path (Path, Straight/Arc pieces, or a polyline (n, 2) or (n, 3))
    against every hard zone plus ``margin`` (m), in plan view at ``altitude`` (m; None: bands
    ignored, every zone blocks), windows treated as always active and moving zones at
    departure (a path has no times: conservative for the windows).  Straights are exact;
    arcs are checked as inscribed chords within ``arc_tolerance`` (m) with the margin grown by
    it.  Hits report ``s``, the distance along the path.
    """
    tol_arc = float(arc_tolerance)
    segs, extra = _path_polyline(path, tol_arc)
    a, b = segs[:, 0, :], segs[:, 1, :]
    d = a.shape[1]
    if d == 2 and altitude is not None:
        a = np.column_stack([a, np.full(len(a), float(altitude))])
        b = np.column_stack([b, np.full(len(b), float(altitude))])
    coef = np.stack([a, b - a], axis=1)
    lengths = np.hypot(*(b - a)[:, 0:2].T)
    return pieces_hard_zone_check(coef, np.maximum(lengths, 1e-300), zones, margin=margin,
                                  tol=tol, planar_time=False, piece_margin=extra,
                                  lengths=lengths)


def _path_polyline(path: Any, tol_arc: float) -> tuple[np.ndarray, np.ndarray]:
    """Segments (n, 2, d) and their extra margins (n,) of a path."""
    if isinstance(path, (Straight, Arc)):
        path = Path([path])
    if isinstance(path, Path):
        segs, extra = [], []
        for pc in path.pieces:
            if isinstance(pc, Straight):
                segs.append(np.stack([pc.a, pc.b])[None])
                extra.append(0.0)
            else:
                pts = pc.sample(tol_arc, side="inside")
                segs.append(np.stack([pts[:-1], pts[1:]], axis=1))
                extra += [tol_arc] * (len(pts) - 1)
        return np.concatenate(segs), np.asarray(extra)
    try:
        pts = np.asarray(path, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError("path must be a Path, a Straight/Arc or a polyline") from exc
    if pts.ndim != 2 or pts.shape[1] not in (2, 3) or len(pts) < 2:
        raise ValidationError("path", "must be a polyline of shape (n, 2) or (n, 3), n >= 2",
                              f"shape {pts.shape}")
    return np.stack([pts[:-1], pts[1:]], axis=1), np.zeros(len(pts) - 1)
