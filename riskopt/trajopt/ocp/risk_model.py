r"""The smoothed risk model of the NLP: the zones' densities made smooth for IPOPT.

The NLP does not know the risk formulas: :func:`smoothed_density` sums, per profile, the
registered profile's :meth:`~riskopt.profiles.RiskProfile.smoothed_density` over its circle
zones (with their profile parameters, e.g. a ``gaussian`` zone's ``sigma``) and adds the polygon
zones' smoothed indicator, split into the step densities (profiles with
:attr:`~riskopt.profiles.RiskProfile.is_step`, polygons) and the smooth ones.  It also reads the
problem's zone data (:func:`circle_data`, :func:`polygon_data`), the kind of each zone
(:func:`step_zones`) and their risk scales (:func:`max_wr2`, :func:`wr2_parts`).  The smoothing is
described in :mod:`riskopt.trajopt.ocp` ("Smoothed risk").

Examples
--------
>>> from riskopt.problem import Problem
>>> from riskopt.zones import CircleZone
>>> p = Problem("p", [CircleZone([5, 0], 2.0), CircleZone([9, 0], 1.0, profile="uniform"),
...                   CircleZone([14, 0], 3.0, profile="gaussian", sigma=1.5)],
...             start=[0, 0], goal=[20, 0])
>>> step_zones(p).tolist(), max_wr2(p), wr2_parts(p)
([False, True, True], 9.0, (9.0, 4.0))
>>> circle_data(p)[2]
(14.0, 0.0, 3.0, 1.0, 'gaussian', (('sigma', 1.5),))
"""

from __future__ import annotations

import numpy as np
from shapely.ops import triangulate

from ... import profiles
from ...problem import Problem
from ...zones import ZoneSet

__all__ = ["smoothed_density", "circle_data", "polygon_data", "zone_sizes", "max_wr2",
           "step_zones", "wr2_parts"]


def smoothed_density(ca, circles: tuple, polygons: tuple, px, py, kappa) -> tuple:
    """Smoothed risk density at (px, py) (SX scalars), split by zone kind:
    ``(step, smooth)`` -- the step densities (circles whose profile
    :attr:`~riskopt.profiles.RiskProfile.is_step`, e.g. ``uniform`` and ``gaussian``, and
    polygons) and the smooth ones (``linear``, ``quadratic``), whose estimates are refined
    differently (see :func:`riskopt.trajopt.ocp.refine.refine`).

    Each profile's circles (in the registry's order, zones in their order) contribute
    ``dot(w, rho~)`` with ``rho~`` the profile's unweighted smoothed density.

    Parameters
    ----------
    ca : module
        CasADi.
    circles : tuple of (cx, cy, r, w, profile name, ((param, value), ...))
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
    for name in profiles.names():
        rows = [c for c in circles if c[4] == name]
        if not rows:
            continue
        prof = profiles.get(name)
        cx, cy, r, w = (ca.DM([c[j] for c in rows]) for j in range(4))
        params = {k: ca.DM([dict(c[5])[k] for c in rows]) for k in prof.params}
        d2 = (px - cx) ** 2 + (py - cy) ** 2
        val = ca.dot(w, prof.smoothed_density(ca, d2, r, 1.0, kappa, **params))
        if prof.is_step:
            step = step + val
        else:
            smooth = smooth + val
    for w, size, edges in polygons:
        e = np.array(edges, dtype=float)
        delta = kappa * size
        s = (ca.DM(e[:, 2]) - (ca.DM(e[:, 0]) * px + ca.DM(e[:, 1]) * py)) / delta
        # product of logistic steps = exp(-sum softplus(-s))
        soft = ca.fmax(-s, 0) + ca.log1p(ca.exp(-ca.fabs(s)))
        step = step + w * ca.exp(-ca.sum1(soft))
    return step, smooth


def _circle_steps(zs: ZoneSet) -> np.ndarray:
    """Per circle zone: whether its profile is a step density."""
    out = np.zeros(len(zs.radii), dtype=bool)
    for prof, where, _params in zs.profile_groups():
        out[where] = prof.is_step
    return out


def step_zones(problem: Problem) -> np.ndarray:
    """Per zone (in zone order): whether its density is a step at its boundary (circles whose
    profile :attr:`~riskopt.profiles.RiskProfile.is_step`, and polygons) rather than
    continuous (``linear`` and ``quadratic`` circles)."""
    zs = problem.zones
    out = np.zeros(len(zs), dtype=bool)
    out[zs.circle_ids[_circle_steps(zs)]] = True
    out[zs.polygon_ids] = True
    return out


def wr2_parts(problem: Problem) -> tuple[float, float]:
    """The ``w r²`` scale of each kind, ``(step, smooth)``: its largest zone's (polygon
    pieces: weight times size squared, as :func:`max_wr2`)."""
    zs = problem.zones
    circle_wr2 = zs.weights * zs.radii ** 2
    step_circle = _circle_steps(zs)
    return (float(max([*circle_wr2[step_circle],
                       *(w * size ** 2 for w, size, _ in polygon_data(problem))], default=0.0)),
            float(max(circle_wr2[~step_circle], default=0.0)))


def circle_data(problem: Problem) -> tuple:
    """``((cx, cy, r, w, profile name, ((param, value), ...)), ...)`` of the circle zones, in
    zone order (hashable, for the spec); the parameters are the profile's
    :attr:`~riskopt.profiles.RiskProfile.params` (a ``gaussian`` zone's resolved ``sigma``)."""
    zs = problem.zones
    names: list = [None] * len(zs.radii)
    params: list = [()] * len(zs.radii)
    for prof, where, kw in zs.profile_groups():
        for j, i in enumerate(where):
            names[i] = prof.name
            params[i] = tuple((k, float(v[j])) for k, v in kw.items())
    return tuple((float(c[0]), float(c[1]), float(r), float(w), name, par)
                 for c, r, w, name, par in zip(zs.centers, zs.radii, zs.weights, names, params))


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
