r"""The smoothed risk model of the NLP: the zones' densities made smooth for IPOPT.

The one place the NLP knows the risk profiles: :func:`smoothed_density` (the CasADi
expression of every zone's smoothed density, split into step and smooth kinds) and the
problem's zone data it reads (:func:`circle_data`, :func:`polygon_data`), the kind of each zone
(:func:`step_zones`) and their risk scales (:func:`max_wr2`, :func:`wr2_parts`).  The formulas
are in :mod:`riskopt.trajopt.ocp` ("Smoothed risk").

Examples
--------
>>> from riskopt.problem import Problem
>>> from riskopt.zones import CircleZone
>>> p = Problem("p", [CircleZone([5, 0], 2.0), CircleZone([9, 0], 1.0, profile="uniform")],
...             start=[0, 0], goal=[10, 0])
>>> step_zones(p).tolist(), max_wr2(p), wr2_parts(p)
([False, True], 4.0, (1.0, 4.0))
"""

from __future__ import annotations

import numpy as np
from shapely.ops import triangulate

from ...problem import Problem
from ...zones import PROFILE_CODES, Profile

__all__ = ["smoothed_density", "circle_data", "polygon_data", "zone_sizes", "max_wr2",
           "step_zones", "wr2_parts"]


_LINEAR = PROFILE_CODES[Profile.LINEAR]
_UNIFORM = PROFILE_CODES[Profile.UNIFORM]      # a step at the boundary, like polygon zones
_QUADRATIC = PROFILE_CODES[Profile.QUADRATIC]


def smoothed_density(ca, circles: tuple, polygons: tuple, px, py, kappa) -> tuple:
    """Smoothed risk density at (px, py) (SX scalars), split by zone kind:
    ``(step, smooth)`` -- the step densities (uniform circles, polygons) and the smooth ones
    (linear and quadratic circles), whose estimates are refined differently (see
    :func:`riskopt.trajopt.ocp.refine.refine`).

    Parameters
    ----------
    ca : module
        CasADi.
    circles : tuple of (cx, cy, r, w, code)
        :func:`circle_data`.
    polygons : tuple of (w, size, ((nx, ny, b), ...))
        :func:`polygon_data` (convex pieces).
    px, py : casadi.SX
        The point, m.
    kappa : casadi.SX
        The smoothing (``delta = kappa r``).

    Returns
    -------
    (step, smooth) : casadi.SX
    """
    step, smooth = 0, 0
    if circles:
        arr = np.array(circles, dtype=float)
        for code in (_LINEAR, _UNIFORM, _QUADRATIC):
            sel = arr[arr[:, 4] == code]
            if not len(sel):
                continue
            cx, cy, r, w = (ca.DM(sel[:, j]) for j in range(4))
            delta = kappa * r
            d = ca.sqrt((px - cx) ** 2 + (py - cy) ** 2 + delta ** 2)
            z = r - d
            if code == _UNIFORM:
                step = step + ca.dot(w, 0.5 * (1 + ca.tanh(z / (2 * delta))))
                continue
            val = ca.fmax(z, 0) + delta * ca.log1p(ca.exp(-ca.fabs(z) / delta))
            if code == _QUADRATIC:
                val = val * (r + d) / r
            smooth = smooth + ca.dot(w, val)
    for w, size, edges in polygons:
        e = np.array(edges, dtype=float)
        delta = kappa * size
        s = (ca.DM(e[:, 2]) - (ca.DM(e[:, 0]) * px + ca.DM(e[:, 1]) * py)) / delta
        # product of logistic steps = exp(-sum softplus(-s))
        soft = ca.fmax(-s, 0) + ca.log1p(ca.exp(-ca.fabs(s)))
        step = step + w * ca.exp(-ca.sum1(soft))
    return step, smooth


def step_zones(problem: Problem) -> np.ndarray:
    """Per zone (in zone order): whether its density is a step at its boundary (uniform
    circles and polygons) rather than continuous (linear and quadratic circles)."""
    zs = problem.zones
    out = np.zeros(len(zs), dtype=bool)
    out[zs.circle_ids[zs.profile_codes == _UNIFORM]] = True
    out[zs.polygon_ids] = True
    return out


def wr2_parts(problem: Problem) -> tuple[float, float]:
    """The ``w r²`` scale of each kind, ``(step, smooth)``: its largest zone's (polygon
    pieces: weight times size squared, as :func:`max_wr2`)."""
    zs = problem.zones
    circle_wr2 = zs.weights * zs.radii ** 2
    step_circle = zs.profile_codes == _UNIFORM
    return (float(max([*circle_wr2[step_circle],
                       *(w * size ** 2 for w, size, _ in polygon_data(problem))], default=0.0)),
            float(max(circle_wr2[~step_circle], default=0.0)))


def circle_data(problem: Problem) -> tuple:
    """``((cx, cy, r, w, profile code), ...)`` of the circle zones (hashable, for the spec)."""
    zs = problem.zones
    return tuple((float(c[0]), float(c[1]), float(r), float(w), int(code))
                 for c, r, w, code in zip(zs.centers, zs.radii, zs.weights, zs.profile_codes))


def polygon_data(problem: Problem) -> tuple:
    """``((w, size, ((nx, ny, b), ...)), ...)`` of the polygon zones' convex pieces: outward
    edge normals with ``n . x <= b`` inside, and the size ``2 area / perimeter``, m."""
    zs = problem.zones
    out = []
    for i in zs.polygon_ids:
        zone = zs[int(i)]
        poly = zone.polygon
        pieces = [poly] if abs(poly.convex_hull.area - poly.area) <= 1e-9 * poly.area else \
            _convex_pieces(poly)
        for piece in pieces:
            ring = np.asarray(piece.exterior.coords)[:-1]
            if _signed_area(ring) < 0:
                ring = ring[::-1]
            edges = []
            for a, b in zip(ring, np.roll(ring, -1, axis=0)):
                d = b - a
                length = float(np.hypot(*d))
                if length <= 0:
                    continue
                n = np.array([d[1], -d[0]]) / length       # outward for a ccw ring
                edges.append((float(n[0]), float(n[1]), float(n @ a)))
            size = 2.0 * piece.area / max(piece.length, 1e-12)
            out.append((float(zone.weight), float(size), tuple(edges)))
    return tuple(out)


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _convex_pieces(poly) -> list:
    """Triangles of a non-convex polygon (Delaunay of its vertices, kept when inside)."""
    tris = [t for t in triangulate(poly) if poly.contains(t.representative_point())]
    return tris or [poly.convex_hull]


def zone_sizes(problem: Problem) -> np.ndarray:
    """Every zone's size, m: circle radii, then polygon pieces' ``2 area / perimeter``."""
    zs = problem.zones
    sizes = list(zs.radii)
    for _w, size, _ in polygon_data(problem):
        sizes.append(size)
    return np.asarray(sizes, dtype=float)


def max_wr2(problem: Problem) -> float:
    """The risk scale of the problem: the largest ``w r²`` (polygon pieces: ``w size²``);
    1 without zones."""
    zs = problem.zones
    vals = list(zs.weights * zs.radii ** 2) if len(zs.radii) else []
    for w, size, _ in polygon_data(problem):
        vals.append(w * size * size)
    return float(max(vals)) if vals else 1.0
