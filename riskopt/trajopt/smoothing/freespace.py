"""Free space for the corridor: the hard zones (plus margin) carved out of each piece's polygon.

Each Bézier piece's control points are kept in a convex polygon inside the tube about the path
(:mod:`~riskopt.trajopt.smoothing.corridor`); the curve stays in the convex hull of its control
points, hence in the polygon.  :func:`carve` adds to the polygon of every piece whose tube
reaches a hard zone one face that separates it from the zone grown by the margin:

- a circle ``(c, r)``: the half-plane ``n . (x - c) >= r + margin`` with ``n`` pointing from
  ``c`` to the nearest point of the piece's stretch of path (it misses the disk entirely);
- a polygon: the half-plane through the point of its convex hull (grown by the margin, round
  joins) nearest to the stretch, normal towards the stretch (the hull, hence the polygon,
  lies entirely on the other side).

So the smoothed curve cannot cut a hard zone's corner, whatever the corridor width, as long as
the path itself keeps out (a stretch that enters a zone still gets the face: the QP then either
finds a curve outside it or reports that none meets the corridor).  Zones are taken in plan
view (the caller passes the blocking ones: bands and windows already resolved).
"""

from __future__ import annotations

import logging

import numpy as np

from ...zones import CircleZone
from .corridor import _parts, _Prim, _Seg

__all__ = ["carve"]

logger = logging.getLogger("riskopt.trajopt.smoothing")

_SAMPLES = 33


def _stretch(prims: list[_Prim], cum: np.ndarray, sg: _Seg) -> np.ndarray:
    pts = [prims[k].point(np.linspace(s0, s1, _SAMPLES)) for k, s0, s1 in
           _parts(prims, cum, sg.s0, sg.s1)]
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def carve(segs: list[_Seg], prims: list[_Prim], zones, margin: float, width: float,
          qp_margin: float) -> int:
    """Add the separating faces (kind 0, a face bounding the free space) to ``segs`` in place.

    Parameters
    ----------
    segs, prims : the pieces' polygons and the path's primitives
    zones : iterable of CircleZone or PolygonZone
        The hard zones to keep out of (plan view).
    margin : float, m
        Kept from each zone.
    width : float, m
        The corridor (zones farther than this from a stretch cannot be reached).
    qp_margin : float, m
        The corridor's own pull-in of its faces.

    Returns
    -------
    int
        Number of faces added.
    """
    import shapely

    zs = list(zones)
    if not zs or not segs:
        return 0
    cum = np.concatenate([[0.0], np.cumsum([p.length for p in prims])])
    hulls = {}
    added = 0
    for sg in segs:
        pts = _stretch(prims, cum, sg)
        if not len(pts):
            continue
        line = shapely.LineString(pts) if len(pts) > 1 else shapely.Point(pts[0])
        for i, z in enumerate(zs):
            if isinstance(z, CircleZone):
                R = z.radius + margin
                d = np.hypot(pts[:, 0] - z.center[0], pts[:, 1] - z.center[1])
                if d.min() > R + width * (1 + 1e-9) + 1e-9:
                    continue
                j = int(np.argmin(d))
                if d[j] <= 0:
                    continue
                n = (pts[j] - z.center) / d[j]
                if float(np.min((pts - z.center) @ n)) < R:
                    logger.debug("smooth: the path's stretch %.3g..%.3g m enters hard zone %d",
                                 sg.s0, sg.s1, i)
                sg.normals.append(-n)
                sg.offsets.append(float(-(n @ z.center)) - R - qp_margin)
            else:
                if i not in hulls:
                    hulls[i] = z.polygon.buffer(margin, 16).convex_hull
                hull = hulls[i]
                if hull.distance(line) > width * (1 + 1e-9) + 1e-9:
                    continue
                if hull.intersects(line):
                    logger.debug("smooth: the path's stretch %.3g..%.3g m enters the hull of "
                                 "hard zone %d: no separating face", sg.s0, sg.s1, i)
                    continue
                ph, ps = (np.asarray(g.coords[0]) for g in shapely.ops.nearest_points(hull, line))
                gap = float(np.hypot(*(ps - ph)))
                n = (ps - ph) / gap
                sg.normals.append(-n)
                sg.offsets.append(float(-(n @ ph)) - qp_margin)
            sg.kinds.append(0)
            added += 1
    return added
