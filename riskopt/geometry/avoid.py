"""Zone-aware sampling of arcs: circumscribed polylines that enter no circle the arc avoids.

:meth:`Path.sample(d, avoid=zones) <riskopt.geometry.Path.sample>` and :meth:`Arc.sample` use
:func:`avoid_zones` to read the zones and :func:`sample_arc_avoiding` for each arc (the algorithm
is described in :meth:`~riskopt.geometry.Path.sample`).

Geometry sits below the zones, so the zones are duck-typed here: anything with circle arrays
``centers`` (k, 2) and ``radii`` (k,) -- a :class:`~riskopt.zones.ZoneSet`, whose STRtree
``query_boxes`` finds the circles near an arc and whose ``polygon_ids`` are refused -- or a
single circle zone or an iterable of them (each with ``center`` and ``radius``).

Examples
--------
>>> from types import SimpleNamespace as Zone
>>> zs = avoid_zones([Zone(center=[0, 0], radius=1.0), Zone(center=[3, 0], radius=0.5)], "outside")
>>> zs.centers.tolist(), zs.radii.tolist()
([[0.0, 0.0], [3.0, 0.0]], [1.0, 0.5])
>>> avoid_zones([Zone(vertices=[[0, 0], [1, 0], [0, 1]])], "outside")
Traceback (most recent call last):
...
riskopt.errors.ValidationError: avoid must contain only circle zones, got '1 polygon zone(s)'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import RiskoptTypeError, ValidationError
from .circles import TWO_PI

__all__ = ["AvoidOptions", "AVOID", "avoid_zones", "sample_arc_avoiding"]


@dataclass(frozen=True, kw_only=True)
class AvoidOptions:
    """Tolerances of zone-aware sampling (:func:`sample_arc_avoiding`).

    Attributes
    ----------
    tol : float
        A sub-arc entering a zone deeper than ``tol`` times the scale is a crossing (not
        refined), and a zone inside the arc's disk grown by it is ignored.  Default 1e-12.
    min_deviation : float
        Sub-arcs are not bisected below this deviation times the scale.  Default 1e-13.
    max_bisections : int
        Most bisections per arc (a safety stop).  Default 20000.
    """

    tol: float = 1e-12
    min_deviation: float = 1e-13
    max_bisections: int = 20_000


#: the defaults
AVOID = AvoidOptions()


@dataclass(frozen=True)
class _Circles:
    """Circle arrays to keep out of (from an iterable of circle zones)."""

    centers: np.ndarray
    radii: np.ndarray


def avoid_zones(avoid: Any, side: str) -> Any:
    """The circles of ``avoid`` for zone-aware sampling (see the module docstring).

    Parameters
    ----------
    avoid : ZoneSet, circle zone or iterable of circle zones
        Anything with ``centers`` and ``radii`` arrays is used as it is.
    side : str
        Must be ``"outside"`` (inscribed chords cut into the zone each arc goes round).

    Returns
    -------
    object with ``centers`` (k, 2) and ``radii`` (k,)

    Raises
    ------
    ValidationError
        ``side`` not ``"outside"``, or polygon zones in ``avoid``.
    RiskoptTypeError
        ``avoid`` neither circle arrays nor zones.
    """
    if side != "outside":
        raise ValidationError("side", "must be 'outside' with avoid (inscribed chords cut into "
                              "the zone each arc goes round)", side)
    if hasattr(avoid, "centers") and hasattr(avoid, "radii"):
        n_poly = len(getattr(avoid, "polygon_ids", ()))
        if n_poly:
            raise ValidationError("avoid", "must contain only circle zones",
                                  f"{n_poly} polygon zone(s)")
        return avoid
    if hasattr(avoid, "radius") or hasattr(avoid, "vertices"):
        items = [avoid]
    else:
        try:
            items = list(avoid)
        except TypeError as exc:
            raise RiskoptTypeError(f"zones must be a ZoneSet or a sequence of zones, got "
                                   f"{avoid!r}") from exc
    n_poly = sum(not hasattr(z, "radius") for z in items)
    if n_poly:
        raise ValidationError("avoid", "must contain only circle zones",
                              f"{n_poly} polygon zone(s)")
    centers = np.array([np.asarray(z.center, dtype=float) for z in items]).reshape(-1, 2)
    return _Circles(centers, np.array([float(z.radius) for z in items]))


def _near_circles(zs: Any, box: tuple[float, float, float, float]) -> np.ndarray:
    """Rows of the circles of ``zs`` whose bounding boxes overlap ``box`` (x0, y0, x1, y1):
    through the zone set's STRtree when it has one, else by comparing the boxes."""
    query = getattr(zs, "query_boxes", None)
    if query is not None:
        _, ti = query(np.array([box]))
        return ti[ti < len(zs.circle_ids)]
    c, r = zs.centers, zs.radii
    hit = ((c[:, 0] + r >= box[0]) & (c[:, 0] - r <= box[2])
           & (c[:, 1] + r >= box[1]) & (c[:, 1] - r <= box[3]))
    return np.flatnonzero(hit)


def _seg_dist(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from each point ``p[i]`` to the segment ``a[i] -> b[i]``, shape (n,)."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[:, None] * d
    return np.hypot(p[:, 0] - q[:, 0], p[:, 1] - q[:, 1])


def sample_arc_avoiding(arc: Any, dev: float, zs: Any, *,
                    options: AvoidOptions = AVOID) -> np.ndarray:
    """An arc's circumscribed polyline refined so that it enters no circle of ``zs`` that the
    arc does not enter (the algorithm of :meth:`~riskopt.geometry.Path.sample`).

    Parameters
    ----------
    arc : Arc
    dev : float, m, > 0
        Largest deviation of the polyline from the arc.
    zs : circle arrays
        What :func:`avoid_zones` returns.
    options : AvoidOptions, keyword-only

    Returns
    -------
    ndarray, shape (m, 2)
    """
    r, c = arc.radius, arc.center
    total = abs(arc.sweep)
    sgn = 1.0 if arc.sweep >= 0 else -1.0
    x0, y0, x1, y1 = arc.bounds()
    ti = _near_circles(zs, (x0 - dev, y0 - dev, x1 + dev, y1 + dev))
    if total == 0 or ti.size == 0:
        return arc.sample(dev)
    cc, rc = zs.centers[ti], zs.radii[ti]
    scale = max(1.0, abs(x0), abs(y0), abs(x1), abs(y1),
                float(np.max(np.abs(cc) + rc[:, None])))
    tol = options.tol * scale
    rho = np.hypot(cc[:, 0] - c[0], cc[:, 1] - c[1])
    # a zone inside the arc's disk (grown by tol) cannot be entered by a circumscribed polyline
    far = rho + rc > r + tol
    cc, rc, rho = cc[far], rc[far], rho[far]
    if rc.size == 0:
        return arc.sample(dev)
    phi = np.mod((np.arctan2(cc[:, 1] - c[1], cc[:, 0] - c[0]) - arc.start_angle) * sgn,
                 TWO_PI)                                   # closest angle, from the start
    # split at the closest point of each nearby zone outside the disk: the polyline then lies
    # in the half-plane bounded by the tangent there, which such a zone does not enter
    gap = rho - r - rc
    split = (gap >= -tol) & (gap <= dev) & (phi > 0) & (phi < total)
    h_max = min(max(math.acos(min(1.0, 1.0 / (1.0 + dev / r))), 1e-6), math.pi / 4)
    knots = np.unique(np.concatenate([[0.0, total], phi[split]]))
    parts = [np.linspace(a, b, max(1, math.ceil((b - a) / (2 * h_max))) + 1)[:-1]
             for a, b in zip(knots[:-1], knots[1:])]
    lo = np.concatenate(parts)
    hi = np.append(lo[1:], total)
    keep_pt = np.isin(hi, knots)                          # tent ends kept as vertices
    dev_min = options.min_deviation * scale
    done_lo, done_hi, done_keep = [], [], []
    budget = options.max_bisections
    while lo.size:
        pa, v, pb = _tent_points(arc, lo, hi)
        half = 0.5 * (hi - lo)
        tent_dev = r * (1.0 / np.cos(half) - 1.0)
        ii, jj = np.meshgrid(np.arange(lo.size), np.arange(rc.size), indexing="ij")
        ii, jj = ii.ravel(), jj.ravel()
        d_tent = np.minimum(_seg_dist(pa[ii], v[ii], cc[jj]), _seg_dist(v[ii], pb[ii], cc[jj]))
        bad = d_tent < rc[jj]
        ii, jj = ii[bad], jj[bad]
        # the exact sub-arc's distance to the zone: refine only where the arc stays out
        inside = (phi[jj] >= lo[ii]) & (phi[jj] <= hi[ii])
        d_arc = np.where(inside, np.abs(rho[jj] - r),
                         np.minimum(np.hypot(*(pa[ii] - cc[jj]).T),
                                    np.hypot(*(pb[ii] - cc[jj]).T)))
        ok = (d_arc - rc[jj] >= -tol) & (tent_dev[ii] > dev_min)
        refine = np.zeros(lo.size, dtype=bool)
        refine[ii[ok]] = True
        n_ref = int(refine.sum())
        if n_ref > budget:                               # safety stop (never reached in tests)
            refine[np.flatnonzero(refine)[budget:]] = False
            n_ref = budget
        budget -= n_ref
        done_lo.append(lo[~refine])
        done_hi.append(hi[~refine])
        done_keep.append(keep_pt[~refine])
        mid = 0.5 * (lo[refine] + hi[refine])
        lo = np.concatenate([lo[refine], mid])
        hi = np.concatenate([mid, hi[refine]])
        keep_pt = np.concatenate([np.zeros(n_ref, dtype=bool), keep_pt[refine]])
    lo, hi = np.concatenate(done_lo), np.concatenate(done_hi)
    keep_pt = np.concatenate(done_keep)
    order = np.argsort(lo, kind="stable")
    lo, hi, keep_pt = lo[order], hi[order], keep_pt[order]
    _, v, pb = _tent_points(arc, lo, hi)
    pts = np.empty((2 * lo.size, 2))
    pts[0::2] = v
    pts[1::2] = pb
    mask = np.ones(2 * lo.size, dtype=bool)
    mask[1::2] = keep_pt
    out = np.vstack([arc.start[None, :], pts[mask]])
    out[-1] = arc.end
    return out

def _tent_points(arc: Any, lo: np.ndarray, hi: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start point, outer vertex and end point of the circumscribed tent over each
    sub-arc ``[lo, hi]`` (angles travelled from the start)."""
    r, c = arc.radius, arc.center
    sgn = 1.0 if arc.sweep >= 0 else -1.0
    a0 = arc.start_angle + sgn * lo
    a1 = arc.start_angle + sgn * hi
    am = arc.start_angle + sgn * 0.5 * (lo + hi)
    rr = r / np.cos(0.5 * (hi - lo))
    pa = c + r * np.stack([np.cos(a0), np.sin(a0)], axis=1)
    pb = c + r * np.stack([np.cos(a1), np.sin(a1)], axis=1)
    v = c + rr[:, None] * np.stack([np.cos(am), np.sin(am)], axis=1)
    return pa, v, pb
