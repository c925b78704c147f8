r"""Exact exposure metrics: closed forms for straight crossings, exact arcs, paths and polylines.

Three metrics of a straight crossing of a circular zone (centre ``p``, radius ``r``) at distance
``h`` from ``p`` (``0 <= h < r``), with half-chord ``a = sqrt(r² - h²)``:

==============  ===========================================  ==================================
metric          full crossing                                what it is
==============  ===========================================  ==================================
``segment``     ``arccos(h/r) r² - h a``                     Lemma 1, eq. (1): the AREA of the
                                                             circular segment cut off by the line
``linear``      ``a r - h² ln((r + a)/h)``                   line integral of the linear density
                                                             ``r - d`` along the chord
``chord``       ``2 a``                                      line integral of the uniform density
``quadratic``   ``4 a³ / (3 r)``                             line integral of ``(r² - d²)/r``
==============  ===========================================  ==================================

**Lemma 1's area is not the line integral of its own density.**  Through the centre (``h = 0``)
the segment's area is ``pi r² / 2`` while the line integral of ``r - d`` is ``r²``:

>>> import math
>>> float(segment_area(1.0, 0.0)) == math.pi / 2, float(linear_integral(1.0, 0.0))
(True, 1.0)

riskopt uses ``segment`` where the paper does (rectilinear crossings: Algorithm 1, Corollary 3,
Theorem 4, eq. 5).  It is defined for straight pieces only.  Curved paths and trajectories use a
line integral of a density (``linear`` by default); ``path_exposure(..., metric="segment")`` of
an arc raises :class:`~riskopt.errors.MetricError`.

**Partial crossings.**  With ``s`` measured along the line from the foot of the perpendicular
from ``p``, the optional ``s0, s1`` restrict the integral to ``[s0, s1] ∩ [-a, a]`` (zero when
empty).  For ``segment`` this is the part of the segment's area over the traversed piece,
``∫ (sqrt(r² - s²) - h) ds``; it equals eq. (1) for a full crossing.

**Accuracy.**  Each closed form is evaluated as a difference of antiderivatives.  Where that
difference would lose more than three digits to cancellation (near-tangent lines, very short
pieces, pieces ending near the chord's end), the same integral is evaluated by composite
Gauss-Legendre quadrature of an algebraically stable integrand (``(a² - s²)/(r + sqrt(h² + s²))``
for ``linear``; ``r² cos φ (cos φ - cos θ)`` after ``s = r sin φ`` for ``segment``), which is
analytic on the interval, so the result is accurate to about 1e-13 relative everywhere.
``quadratic`` uses two-point Gauss-Legendre, exact for its quadratic integrand.

**Scaling.**  Scaling all lengths by ``λ`` scales ``segment``, ``linear`` and ``quadratic`` by
``λ²`` and ``chord`` by ``λ``; weights multiply.  With ``per="time"`` the distance integral of
each piece is divided by its (constant) speed, giving ``∫ ρ dt``.

**Arcs.**  The parts of an arc inside a circle are found exactly (circle-circle intersection
angles).  ``chord`` and ``quadratic`` have closed forms on arcs; ``linear`` on an arc is an
elliptic integral, evaluated by adaptive Gauss-Legendre quadrature (15- against 30-point rules,
split at the point nearest the zone's centre) to a relative error below 1e-12.  Polygon zones
(uniform density) use the exact length of the piece inside the open polygon.

**Profiles.**  The closed forms live in :mod:`riskopt.profiles` (one file per profile); with
``metric="profile"`` each circle zone uses its own profile's ``line_integral`` and
``arc_integral``, so a ``gaussian`` zone is exact on straights (erf) and on arcs to 1e-12.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import profiles
from ._validation import Choice, as_points
from .errors import MetricError, RiskoptTypeError, ValidationError
from .geometry import Arc, Path, Straight
from .profiles._numerics import COND, composite_gl, finish, half_chord_sq_minus, prepare_chord
from .zones import ZoneSet, as_zoneset

__all__ = [
    "Metric",
    "Per",
    "segment_area",
    "linear_integral",
    "chord_length",
    "quadratic_integral",
    "crossing",
    "METRIC_PROFILES",
    "ExposureReport",
    "path_exposure",
]


class Metric(Choice):
    """Exposure metric (accepts the string names).

    ``linear``, ``chord`` and ``quadratic`` apply that density to every circle zone; ``profile``
    uses each zone's own profile; ``segment`` is Lemma 1's area (straight pieces only).  Polygon
    zones always contribute their uniform density (``segment`` rejects them).

    Examples
    --------
    >>> Metric.coerce("Chord") is Metric.CHORD, Metric("segment").value
    (True, 'segment')
    >>> Metric.coerce("area")
    Traceback (most recent call last):
    ...
    riskopt.errors.UnknownNameError: metric must be one of 'linear', 'chord', 'quadratic', 'segment', 'profile', got 'area'
    """

    LINEAR = "linear"
    CHORD = "chord"
    QUADRATIC = "quadratic"
    SEGMENT = "segment"
    PROFILE = "profile"


class Per(Choice):
    """Integrate risk per distance (``∫ ρ ds``, the paper's) or per time (``∫ ρ dt``, a dose)."""

    DISTANCE = "distance"
    TIME = "time"


# ----------------------------------------------------------------------------- closed forms

def _x_minus_sin(x: np.ndarray) -> np.ndarray:
    """x - sin(x), accurate for small x."""
    out = x - np.sin(x)
    small = x < 0.5
    if np.any(small):
        xs = x[small]
        x2 = xs * xs
        term = xs * x2 / 6.0
        acc = term.copy()
        for k in range(2, 8):
            term = -term * x2 / ((2 * k) * (2 * k + 1))
            acc += term
        out[small] = acc
    return out


def segment_area(r: Any, h: Any, s0: Any = None, s1: Any = None) -> Any:
    r"""Lemma 1's exposure: the area of the circular segment (or of its part over ``[s0, s1]``).

    Parameters
    ----------
    r : array_like, metres, > 0
        Sensitivity distance (zone radius).
    h : array_like, metres
        Distance from the zone's centre to the line (its sign is ignored).
    s0, s1 : array_like, metres, optional
        Restrict to the piece ``s0 <= s <= s1`` of the line, ``s`` measured from the foot of the
        perpendicular.  ``None`` means unbounded on that side (a full crossing by default).

    Returns
    -------
    ndarray or float, m²
        Broadcast shape of the inputs; scalars give a float.  Zero where ``h >= r`` (a tangent
        line does not cross) or the piece misses the chord.

    Examples
    --------
    >>> import math
    >>> float(segment_area(1.0, 0.0)) == math.pi / 2      # half the disk
    True
    >>> float(segment_area(1.0, 1.0))                       # tangent line
    0.0
    >>> round(float(segment_area(1.0, 0.0, 0.0, None)), 12) == round(math.pi / 4, 12)
    True
    >>> segment_area([1.0, 2.0], 0.5).round(6).tolist()
    [0.614185, 4.304218]
    """
    r, h, a, lo, hi, active, full = prepare_chord(r, h, s0, s1)
    out = np.zeros(r.shape)
    if not np.any(active):
        return finish(out)
    # full crossings: r² (2θ - sin 2θ) / 2 with θ = atan2(a, h), stable for thin segments
    if np.any(full):
        theta = np.arctan2(a[full], h[full])
        out[full] = 0.5 * r[full] ** 2 * _x_minus_sin(2 * theta)
    part = active & ~full
    if np.any(part):
        rr, hh, aa, l, u = r[part], h[part], a[part], lo[part], hi[part]

        def height(s: np.ndarray) -> np.ndarray:
            # sqrt(r² - s²) without cancellation; exactly h at the chord's ends
            return np.where(np.abs(s) >= aa, hh, np.sqrt(np.clip((rr - s) * (rr + s), 0, None)))

        hu, hl = height(u), height(l)
        asu, asl = np.arctan2(u, hu), np.arctan2(l, hl)  # asin(s/r), well conditioned
        val = 0.5 * (u * hu - l * hl + rr * rr * (asu - asl)) - hh * (u - l)
        mag = (0.5 * (np.abs(u) * hu + np.abs(l) * hl + rr * rr * (np.abs(asu) + np.abs(asl)))
               + hh * (np.abs(u) + np.abs(l)))
        bad = ~(mag <= COND * np.abs(val))
        if np.any(bad):
            # short pieces well away from s = ±r: stable integrand in s;
            # otherwise s = r sin(phi), whose integrand is entire in phi
            bl, bu, br, bh, ba = l[bad], u[bad], rr[bad], hh[bad], aa[bad]
            in_s = (br - np.maximum(np.abs(bl), np.abs(bu))) >= (bu - bl)
            res = np.empty(bl.shape)
            if np.any(in_s):

                def g(s, rad, hd, half):
                    return (half_chord_sq_minus(rad, hd, s)
                            / (np.sqrt((rad - s) * (rad + s)) + hd))

                res[in_s] = composite_gl(g, bl[in_s], bu[in_s], br[in_s], bh[in_s], ba[in_s])
            ph = ~in_s
            if np.any(ph):
                theta = np.arctan2(ba[ph], bh[ph])
                phi0 = np.where(bl[ph] <= -ba[ph], -theta, asl[bad][ph])
                phi1 = np.where(bu[ph] >= ba[ph], theta, asu[bad][ph])

                def f(phi, rad, th):
                    return (rad * rad * np.cos(phi) * 2.0 * np.sin(0.5 * (th + phi))
                            * np.sin(0.5 * (th - phi)))

                res[ph] = composite_gl(f, phi0, phi1, br[ph], theta)
            val[bad] = res
        out[part] = np.maximum(val, 0.0)
    return finish(out)


def linear_integral(r: Any, h: Any, s0: Any = None, s1: Any = None) -> Any:
    r"""Line integral of the linear density ``r - d`` along the chord (or its part ``[s0, s1]``).

    Full crossing: ``a r - h² ln((r + a)/h)``, ``a = sqrt(r² - h²)`` (``r²`` at ``h = 0``).

    Parameters
    ----------
    r, h, s0, s1 : array_like
        As in :func:`segment_area`.

    Returns
    -------
    ndarray or float, m²

    Examples
    --------
    >>> float(linear_integral(2.0, 0.0))
    4.0
    >>> float(linear_integral(2.0, 2.0)), float(linear_integral(2.0, 0.0, 1.0, 1.0))
    (0.0, 0.0)
    >>> round(float(linear_integral(1.0, 0.0, 0.0, 0.5)), 12)   # ∫_0^0.5 (1 - s) ds
    0.375
    """
    return profiles.LINEAR.line_integral(r, h, s0, s1)


def chord_length(r: Any, h: Any, s0: Any = None, s1: Any = None) -> Any:
    """Length of the line inside the open disk (the line integral of the uniform density).

    Parameters
    ----------
    r, h, s0, s1 : array_like
        As in :func:`segment_area`.

    Returns
    -------
    ndarray or float, metres: ``2 sqrt(r² - h²)`` for a full crossing.

    Examples
    --------
    >>> float(chord_length(5.0, 3.0)), float(chord_length(5.0, 3.0, 0.0, 10.0))
    (8.0, 4.0)
    >>> float(chord_length(5.0, 5.0))
    0.0
    """
    return profiles.UNIFORM.line_integral(r, h, s0, s1)


def quadratic_integral(r: Any, h: Any, s0: Any = None, s1: Any = None) -> Any:
    """Line integral of the quadratic density ``(r² - d²)/r`` (full crossing ``4 a³ / (3 r)``).

    Parameters
    ----------
    r, h, s0, s1 : array_like
        As in :func:`segment_area`.

    Returns
    -------
    ndarray or float, m²

    Examples
    --------
    >>> round(float(quadratic_integral(3.0, 0.0)), 12)
    12.0
    >>> float(quadratic_integral(3.0, 4.0))
    0.0
    """
    return profiles.QUADRATIC.line_integral(r, h, s0, s1)


#: the risk profile each fixed metric applies to every circle zone (``segment`` is Lemma 1's
#: area, not a density; ``profile`` uses each zone's own)
METRIC_PROFILES = {Metric.LINEAR: profiles.LINEAR, Metric.CHORD: profiles.UNIFORM,
                   Metric.QUADRATIC: profiles.QUADRATIC}


def crossing(metric: Metric | str, r: Any, h: Any, s0: Any = None, s1: Any = None) -> Any:
    """Dispatch to the closed form of ``metric`` (``segment``, ``linear``, ``chord``, ``quadratic``).

    Examples
    --------
    >>> float(crossing("chord", 1.0, 0.0))
    2.0
    """
    m = Metric.coerce(metric, "metric")
    if m is Metric.SEGMENT:
        return segment_area(r, h, s0, s1)
    if m is Metric.PROFILE:
        raise MetricError("metric", "must name one closed form here (segment, linear, chord, "
                          "quadratic); 'profile' depends on each zone", "profile")
    return METRIC_PROFILES[m].line_integral(r, h, s0, s1)


# ----------------------------------------------------------------------------- reports


@dataclass(frozen=True)
class ExposureReport:
    """Exposure of a path to a zone set.

    Attributes
    ----------
    total : float
        Sum over zones (m² for ``linear``/``segment``/``quadratic`` per distance; m for
        ``chord``; divide by speed for ``per="time"``, giving m·s or s).
    per_zone : ndarray, shape (k,)
        Contribution of each zone, in the zone set's order.
    per_piece : ndarray, shape (n_pieces,)
        Contribution of each piece (straight, arc, or polyline segment).
    metric : Metric
    per : Per

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> rep = path_exposure([[0, 0], [5, 0], [10, 0]], ZoneSet.from_circles([[5, 0]], [1.0]))
    >>> rep.total, rep.per_zone.tolist(), rep.per_piece.tolist(), float(rep)
    (1.0, [1.0], [0.5, 0.5], 1.0)
    """

    total: float
    per_zone: np.ndarray
    per_piece: np.ndarray
    metric: Metric
    per: Per

    def __float__(self) -> float:
        return self.total


def _groups(metric: Metric, zones: ZoneSet, rows: np.ndarray):
    """``(profile, where, params)`` per profile the metric applies to the circle ``rows`` (see
    :meth:`ZoneSet.profile_groups`); ``profile`` is None for ``segment``."""
    if metric is Metric.PROFILE:
        yield from zones.profile_groups(rows)
    else:
        yield METRIC_PROFILES.get(metric), np.arange(len(rows)), {}


def _straight_batch(a: np.ndarray, b: np.ndarray, zones: ZoneSet, metric: Metric):
    """Per-(segment, zone) exposure of straight segments a[i] -> b[i]: (seg_idx, zone_idx, val)."""
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    seg_idx, tree_idx = zones.query_boxes(np.column_stack([lo, hi]))
    kc = len(zones.circle_ids)
    out_s, out_z, out_v = [], [], []
    circ = tree_idx < kc
    si, ci = seg_idx[circ], tree_idx[circ]
    if si.size:
        d = b[si] - a[si]
        length = np.hypot(d[:, 0], d[:, 1])
        nz = length > 0
        si, ci, d, length = si[nz], ci[nz], d[nz], length[nz]
        u = d / length[:, None]
        rel = zones.centers[ci] - a[si]
        foot = rel[:, 0] * u[:, 0] + rel[:, 1] * u[:, 1]
        h = np.abs(rel[:, 0] * u[:, 1] - rel[:, 1] * u[:, 0])
        r = zones.radii[ci]
        s0, s1 = -foot, length - foot
        val = np.zeros(len(si))
        for prof, m, params in _groups(metric, zones, ci):
            if prof is None:
                val[m] = segment_area(r[m], h[m], s0[m], s1[m])
            else:
                val[m] = prof.line_integral(r[m], h[m], s0[m], s1[m], **params)
        val *= zones.weights[ci]
        keep = val > 0
        out_s.append(si[keep])
        out_z.append(zones.circle_ids[ci[keep]])
        out_v.append(val[keep])
    poly = ~circ
    if np.any(poly):                       # (path_exposure refused 'segment' with polygons)
        import shapely

        si, pi_ = seg_idx[poly], tree_idx[poly] - kc
        lines = shapely.linestrings(np.stack([a[si], b[si]], axis=1))
        polys = np.array([zones.polygons[j].polygon for j in pi_], dtype=object)
        rings = np.array([p.exterior for p in polys], dtype=object)
        inside = (shapely.length(shapely.intersection(lines, polys))
                  - shapely.length(shapely.intersection(lines, rings)))
        pid = zones.polygon_ids[pi_]
        val = np.maximum(inside, 0.0) * np.array([zones.zones[j].weight for j in pid])
        out_s.append(si)
        out_z.append(pid)
        out_v.append(val)
    if not out_s:
        z = np.zeros(0, dtype=int)
        return z, z, np.zeros(0)
    return np.concatenate(out_s), np.concatenate(out_z), np.concatenate(out_v)


def _arc_polygon_length(arc: Arc, poly) -> float:
    """Length of the arc inside an open polygon (exact: circle-edge intersection angles)."""
    verts = np.asarray(poly.exterior.coords)
    c, rad = arc.center, arc.radius
    angs = [0.0, abs(arc.sweep)]
    p, q = verts[:-1], verts[1:]
    d = q - p
    f = p - c
    aa = np.einsum("ij,ij->i", d, d)
    bb = 2 * np.einsum("ij,ij->i", f, d)
    cc = np.einsum("ij,ij->i", f, f) - rad * rad
    disc = bb * bb - 4 * aa * cc
    for i in np.flatnonzero(disc >= 0):
        sq = math.sqrt(disc[i])
        for t in ((-bb[i] - sq) / (2 * aa[i]), (-bb[i] + sq) / (2 * aa[i])):
            if 0 <= t <= 1:
                pt = p[i] + t * d[i]
                rel = float(arc.relative_angle(math.atan2(pt[1] - c[1], pt[0] - c[0])))
                if rel <= abs(arc.sweep):
                    angs.append(rel)
    angs = np.unique(np.array(angs))
    mids = 0.5 * (angs[:-1] + angs[1:])
    if mids.size == 0:
        return 0.0
    pts = arc.point_at(mids * rad)
    from shapely import contains_xy

    inside = contains_xy(poly, pts[:, 0], pts[:, 1])
    return float(rad * np.sum((angs[1:] - angs[:-1])[inside]))


def _arc_contributions(arc: Arc, zones: ZoneSet, metric: Metric) -> np.ndarray:
    per_zone = np.zeros(len(zones))
    if len(zones) == 0:
        return per_zone
    _, tree_idx = zones.query_boxes(np.array([arc.bounds()]))
    kc = len(zones.circle_ids)
    rows = tree_idx[tree_idx < kc]
    for prof, where, params in _groups(metric, zones, rows):   # ('segment' refused for arcs)
        for i, j in enumerate(rows[where]):
            # psi: angle at the arc's centre from the direction to the zone's centre
            dv = zones.centers[j] - arc.center
            psi0 = arc.start_angle - math.atan2(dv[1], dv[0])
            kw = {name: float(v[i]) for name, v in params.items()}
            per_zone[zones.circle_ids[j]] += prof.arc_integral(
                float(zones.radii[j]), math.hypot(*dv), arc.radius, psi0, psi0 + arc.sweep,
                float(zones.weights[j]), **kw)
    for j in tree_idx[tree_idx >= kc]:
        pz = zones.polygons[j - kc]
        per_zone[zones.polygon_ids[j - kc]] += pz.weight * _arc_polygon_length(arc, pz.polygon)
    return per_zone


def _speeds(speed: Any, n: int, per: Per) -> np.ndarray | None:
    if per is Per.DISTANCE:
        return None
    if speed is None:
        raise ValidationError("speed", "is required with per='time' (m/s, a scalar or one "
                              "value per piece)", None)
    v = np.asarray(speed, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise ValidationError("speed", f"must be a scalar or have shape ({n},)",
                              f"shape {v.shape}")
    if not np.all(np.isfinite(v) & (v > 0)):
        raise ValidationError("speed", "must be finite and > 0", v.tolist()[:5])
    return v


def path_exposure(path: Any, zones: Any, *, metric: Metric | str = "linear",
                  per: Per | str = "distance", speed: Any = None,
                  altitude: float | None = None) -> ExposureReport:
    """Exact exposure of a planar path to a set of static zones.

    Parameters
    ----------
    path : Path, Straight, Arc, or array_like of shape (n, 2)
        A polyline array is a sequence of straight segments (n >= 2).
    zones : ZoneSet or sequence of zones
    metric : Metric or str, keyword-only, default ``"linear"``
        ``linear``, ``chord``, ``quadratic``, ``profile`` (each zone's own), or ``segment``
        (straight pieces and circle zones only).
    per : {"distance", "time"}, keyword-only
        ``"time"`` divides each piece's distance integral by its speed.
    speed : float or array_like of shape (n_pieces,), m/s, keyword-only
        Required with ``per="time"``.
    altitude : float, m, keyword-only, optional
        The height the path is flown at: only zones whose band contains it count.  None: the
        plan view, every zone counts at every height (an upper bound).  3-D and timed legs:
        :func:`riskopt.exposure3d.legs_exposure`.

    Raises
    ------
    ValidationError
        ``zones[i]`` when a zone moves, grows or has activity windows: a path has no time
        (give the times, :func:`riskopt.exposure3d.legs_exposure`, or a trajectory,
        :meth:`~riskopt.dynamics.Trajectory.exposure`).

    Returns
    -------
    ExposureReport
        ``total``, ``per_zone`` (k,), ``per_piece`` (n_pieces,).

    Notes
    -----
    Straights use the closed forms (vectorized over all candidate (piece, zone) pairs found with
    the zone set's STRtree); arcs use exact in/out angles with closed forms or adaptive
    Gauss-Legendre quadrature (see the module docstring).  Cost: O((n + k) log k + p) for ``p``
    candidate pairs.

    Examples
    --------
    >>> from riskopt.zones import ZoneSet
    >>> zs = ZoneSet.from_circles([[5, 0]], [1.0])
    >>> path_exposure([[0, 0], [10, 0]], zs).total       # through the centre: r²
    1.0
    >>> round(path_exposure([[0, 0], [10, 0]], zs, metric="segment").total, 12)
    1.570796326795
    >>> path_exposure([[0, 1], [10, 1]], zs).total       # tangent: no crossing
    0.0
    >>> path_exposure([[0, 0], [10, 0]], ZoneSet([])).total
    0.0
    """
    zs = as_zoneset(zones)
    m = Metric.coerce(metric, "metric")
    pr = Per.coerce(per, "per")
    if not zs.is_static:                 # never the t = 0 snapshot, silently
        j = next(i for i, z in enumerate(zs.zones) if not z.is_static)
        raise ValidationError(f"zones[{j}]", "moves, grows or has active windows, so the exposure "
                              "depends on when each point is flown: give times or a speed "
                              "(riskopt.exposure3d.legs_exposure) or a trajectory "
                              "(Trajectory.exposure)", zs.zones[j])
    if altitude is not None and zs.has_bands:     # only the zones whose band holds it count
        keep = np.flatnonzero((zs.floors < altitude) & (zs.ceilings > altitude))
        rep = path_exposure(path, zs.subset(keep), metric=m, per=pr, speed=speed)
        per_zone = np.zeros(len(zs))
        per_zone[keep] = rep.per_zone
        return ExposureReport(rep.total, per_zone, rep.per_piece, m, pr)
    k = len(zs)
    if m is Metric.SEGMENT and len(zs.polygon_ids):   # checked before any work: never a silent 0
        raise MetricError("metric", "'segment' (Lemma 1's area) is defined for circle zones "
                          "only; use 'chord' or 'profile' with polygon zones", "segment")
    if isinstance(path, (Straight, Arc)):
        pieces: tuple = (path,)
    elif isinstance(path, Path):
        pieces = path.pieces
    elif isinstance(path, (list, tuple, np.ndarray)):
        pts = as_points(path, "path", min_count=2)
        a, b = pts[:-1], pts[1:]
        per_piece = np.zeros(len(a))
        per_zone = np.zeros(k)
        if k:
            si, zi, val = _straight_batch(a, b, zs, m)
            v = _speeds(speed, len(a), pr)
            if v is not None:
                val = val / v[si]
            per_piece = np.bincount(si, weights=val, minlength=len(a)).astype(float)
            per_zone = np.bincount(zi, weights=val, minlength=k).astype(float)
        else:
            _speeds(speed, len(a), pr)
        return ExposureReport(float(math.fsum(per_zone)), per_zone, per_piece, m, pr)
    else:
        raise RiskoptTypeError(f"path must be a Path, Straight, Arc or an (n, 2) array, "
                               f"got {type(path).__name__}")
    if m is Metric.SEGMENT and any(isinstance(p, Arc) for p in pieces):
        raise MetricError("metric", "'segment' (Lemma 1's area) is defined for straight pieces "
                          "only; use 'linear' (the default), 'chord' or 'quadratic' for arcs",
                          "segment")
    n = len(pieces)
    v = _speeds(speed, n, pr)
    per_piece = np.zeros(n)
    per_zone = np.zeros(k)
    if k == 0:
        return ExposureReport(0.0, per_zone, per_piece, m, pr)
    straight_ids = [i for i, p in enumerate(pieces) if isinstance(p, Straight)]
    if straight_ids:
        a = np.array([pieces[i].a for i in straight_ids])
        b = np.array([pieces[i].b for i in straight_ids])
        si, zi, val = _straight_batch(a, b, zs, m)
        ids = np.asarray(straight_ids)[si]
        if v is not None:
            val = val / v[ids]
        np.add.at(per_piece, ids, val)
        np.add.at(per_zone, zi, val)
    for i, piece in enumerate(pieces):
        if isinstance(piece, Arc):
            contrib = _arc_contributions(piece, zs, m)
            if v is not None:
                contrib = contrib / v[i]
            per_piece[i] += contrib.sum()
            per_zone += contrib
    return ExposureReport(float(math.fsum(per_zone)), per_zone, per_piece, m, pr)
