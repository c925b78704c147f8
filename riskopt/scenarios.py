"""Seeded scenario generators shared by problem files, tests, benchmarks and the study.

* :func:`companion_zones` / :func:`companion_problem`: the layout of the paper's companion code
  (a modified SwarmLab): a 300 m square with 1, 3, 8 or 14 zones, fixed or random radii.
* :func:`random_disks`: disks in a box, overlapping or pairwise disjoint.
* :func:`strip_family`: the rectilinear benchmark family (a long thin strip).
* :func:`sparse_family`: many small, sparse zones for exposure benchmarks.

Every generator takes a ``seed`` and is deterministic for it (numpy ``default_rng``).
Coordinates: ``x`` is east and ``y`` is north, in metres.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ._validation import Choice, positive
from .errors import ValidationError
from .geometry import Rectangle
from .problem import FreeSide, Objective, Origin, Problem
from .zones import CircleZone, PolygonZone, ZoneSet

__all__ = [
    "RadiusMode",
    "companion_centers",
    "companion_zones",
    "companion_problem",
    "COMPANION_START",
    "COMPANION_HEADING_DEG",
    "random_disks",
    "strip_family",
    "sparse_family",
]

#: start of the companion runs, (east, north) in metres
COMPANION_START = (-32.6, -45.6)
#: heading of the companion runs, degrees east of north
COMPANION_HEADING_DEG = 40.0
#: reference speed of the companion runs (m/s)
COMPANION_SPEED = 8.0


class RadiusMode(Choice):
    """How the companion layout draws radii (REFERENCE §1)."""

    FIXED = "fixed"
    OVERLAP = "overlap"          # R = bw / (1 - 0.25 (ov/4) U), R in [bw, 1.6 bw] for ov = 6
    NO_OVERLAP = "no-overlap"    # R = bw / (1 + 0.5 U), R in [2/3 bw, bw]


def companion_centers(n_blocks: int = 4, *, size: float = 300.0) -> tuple[np.ndarray, float]:
    """Zone centres of the companion layout and its base radius ``bw = size / n / 2``.

    Rows at north ``bw (2 i + 1)``; even rows hold ``n`` zones at east ``bw (2 j + 1)``, odd
    rows ``n - 1`` zones at east ``2 bw (j + 1)``: 1, 3, 8 or 14 zones for n = 1..4.

    Examples
    --------
    >>> c, bw = companion_centers(4)
    >>> len(c), bw
    (14, 37.5)
    >>> sorted({float(v) for v in c[:, 1]})
    [37.5, 112.5, 187.5, 262.5]
    """
    if n_blocks not in (1, 2, 3, 4):
        raise ValidationError("n_blocks", "must be 1, 2, 3 or 4", n_blocks)
    bw = size / n_blocks * 0.5
    pts = []
    for i in range(n_blocks):
        north = bw * (2 * i + 1)
        if i % 2 == 0:
            pts += [(bw * (2 * j + 1), north) for j in range(n_blocks)]
        else:
            pts += [(2 * bw * (j + 1), north) for j in range(n_blocks - 1)]
    return np.array(pts, dtype=float), bw


def companion_zones(n_blocks: int = 4, radii: RadiusMode | str = "fixed", *, seed: int = 0,
                    ov: float = 6.0, profile: str = "linear") -> ZoneSet:
    """The companion code's zones: centres on its layout, radii fixed or random.

    Examples
    --------
    >>> zs = companion_zones(4, "overlap", seed=1)
    >>> len(zs), bool(zs.radii.min() >= 37.5 and zs.radii.max() <= 60.0)
    (14, True)
    """
    centers, bw = companion_centers(n_blocks)
    mode = RadiusMode.coerce(radii, "radii")
    rng = np.random.default_rng(seed)
    u = rng.uniform(0.0, 1.0, len(centers))
    if mode is RadiusMode.FIXED:
        r = np.full(len(centers), bw)
    elif mode is RadiusMode.OVERLAP:
        r = bw / (1.0 - 0.25 * (ov / 4.0) * u)
    else:
        r = bw / (1.0 + 0.5 * u)
    return ZoneSet.from_circles(centers, r, profile=profile)


def companion_problem(n_blocks: int = 4, radii: RadiusMode | str = "fixed", *, seed: int = 0,
                      route: str = "companion", name: str | None = None,
                      vehicle: Any = "swarmlab-quad") -> Problem:
    """A problem on the companion layout.

    ``route="companion"``: from the companion runs' start ``(-32.6, -45.6)`` on the heading 40°
    east of north for 568 m (71 s at 8 m/s, the companion's rectilinear run), in a terrain that
    contains it.  ``route="corner"``: corner to corner of the 300 m square.

    Examples
    --------
    >>> p = companion_problem(4)
    >>> len(p.zones), round(p.straight_length, 1)
    (14, 568.0)
    """
    zones = companion_zones(n_blocks, radii, seed=seed)
    if route == "companion":
        hd = math.radians(COMPANION_HEADING_DEG)
        length = 71.0 * COMPANION_SPEED
        start = np.array(COMPANION_START)
        goal = start + length * np.array([math.sin(hd), math.cos(hd)])
        goal = np.round(goal, 1)
        terrain = Rectangle(-50.0, 350.0, -50.0, 400.0)
    elif route == "corner":
        start, goal = np.array([0.0, 0.0]), np.array([300.0, 300.0])
        terrain = Rectangle(0.0, 300.0, 0.0, 300.0)
    else:
        raise ValidationError("route", "must be 'companion' or 'corner'", route)
    mode = RadiusMode.coerce(radii, "radii")
    nm = name or f"companion-{len(zones)}-{mode.value}-{route}" + (
        f"-s{seed}" if mode is not RadiusMode.FIXED else "")
    return Problem(nm, zones, start, goal, terrain=terrain, altitude=46.0, vehicle=vehicle,
                   description="Layout of the paper's companion SwarmLab code (REFERENCE §1).",
                   objective=Objective(risk=1.0, time=1.0))


def random_disks(k: int, *, box: tuple[float, float, float, float] = (0, 0, 100, 100),
                 radius_range: tuple[float, float] = (2.0, 8.0), overlap: bool = True,
                 seed: int = 0, max_tries: int = 200) -> ZoneSet:
    """``k`` disks with centres uniform in ``box = (x0, y0, x1, y1)`` and radii uniform in range.

    With ``overlap=False`` the disks are pairwise disjoint (rejection sampling on a grid); if the
    box is too crowded, fewer than ``k`` disks are returned (check ``len``).

    Examples
    --------
    >>> zs = random_disks(50, overlap=False, seed=3)
    >>> d = np.hypot(*(zs.centers[:, None] - zs.centers[None]).transpose(2, 0, 1))
    >>> bool(np.all(d + np.eye(len(zs)) * 1e9 > zs.radii[:, None] + zs.radii[None, :]))
    True
    """
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = (float(v) for v in box)
    lo, hi = (positive(v, "radius_range") for v in radius_range)
    if hi < lo:
        raise ValidationError("radius_range", "must be (min, max) with min <= max", radius_range)
    if overlap:
        c = np.column_stack([rng.uniform(x0, x1, k), rng.uniform(y0, y1, k)])
        return ZoneSet.from_circles(c, rng.uniform(lo, hi, k))
    cell = 2 * hi
    grid: dict[tuple[int, int], list[int]] = {}
    cs: list[tuple[float, float]] = []
    rs: list[float] = []
    for _ in range(k):
        for _try in range(max_tries):
            p = (rng.uniform(x0, x1), rng.uniform(y0, y1))
            r = rng.uniform(lo, hi)
            gx, gy = int(p[0] // cell), int(p[1] // cell)
            ok = True
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for j in grid.get((gx + dx, gy + dy), ()):
                        if math.hypot(p[0] - cs[j][0], p[1] - cs[j][1]) <= r + rs[j]:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                grid.setdefault((gx, gy), []).append(len(cs))
                cs.append(p)
                rs.append(r)
                break
    return ZoneSet.from_circles(np.array(cs).reshape(-1, 2), np.array(rs))


def strip_family(k: int, *, seed: int = 0) -> tuple[ZoneSet, Rectangle]:
    """The rectilinear benchmark family "strip".

    Rectangle x in [0, 100], y in [0, 1]; centres x ~ U(0, 100), y ~ U(-0.1, 1.1); radii
    ~ U(0.005, 0.05); weight 1.

    Examples
    --------
    >>> zs, terrain = strip_family(10, seed=0)
    >>> len(zs), terrain.height
    (10, 1.0)
    """
    rng = np.random.default_rng(seed)
    c = np.column_stack([rng.uniform(0, 100, k), rng.uniform(-0.1, 1.1, k)])
    r = rng.uniform(0.005, 0.05, k)
    return ZoneSet.from_circles(c, r), Rectangle(0.0, 100.0, 0.0, 1.0)


def sparse_family(k: int, *, seed: int = 0, mean_gap: float = 10.0,
                  radius_range: tuple[float, float] = (1.0, 4.0)) -> ZoneSet:
    """``k`` small zones at a density of one per ``mean_gap²`` m² in a square (overlaps allowed).

    Examples
    --------
    >>> len(sparse_family(100, seed=1))
    100
    """
    side = math.sqrt(k) * mean_gap
    return random_disks(k, box=(0, 0, side, side), radius_range=radius_range, seed=seed)


def builtin_problems() -> dict[str, Problem]:
    """The problems shipped in ``problems/`` (``python -m riskopt.scenarios DIR`` writes them).

    Examples
    --------
    >>> sorted(builtin_problems())[:3]
    ['bird-colony-ceiling', 'companion-14-fixed', 'companion-14-overlap-s1']
    """
    out: dict[str, Problem] = {}

    def add(p: Problem) -> None:
        out[p.name] = p

    def strip_400() -> dict[str, Any]:
        """The 400 m x 200 m strip flown west to east at 30 m by the rpg-quad."""
        return dict(start=[0, 100], goal=[400, 100], terrain=Rectangle(0, 400, 0, 200),
                    altitude=30, vehicle="rpg-quad")

    add(Problem("paper-fig1-single", [CircleZone([50, 10], 30)], start=[0, 0], goal=[100, 0],
                terrain=Rectangle(0, 100, -50, 50),
                description="Paper Fig. 1: one rectilinear crossing of one circular zone, "
                            "at distance h = 10 m from its source."))
    strip = [([1.2, 0.35], 0.3), ([2.6, 0.8], 0.35), ([4.0, 0.2], 0.25), ([5.1, 0.55], 0.4),
             ([6.7, 0.9], 0.3), ([8.3, 0.4], 0.35), ([9.4, -0.05], 0.2)]
    add(Problem("paper-fig4-strip", [CircleZone(c, r) for c, r in strip],
                start=FreeSide("x_min"), goal=FreeSide("x_max"), terrain=Rectangle(0, 10, 0, 1),
                description="Paper Figs. 3-5: a strip of width 1 between two parallel lines "
                            "with a handful of zones; free entry and exit (Algorithm 1, "
                            "Corollary 3)."))
    add(Problem("paper-fig8-detour", [CircleZone([100, 55], 30)], start=[0, 50], goal=[200, 50],
                terrain=Rectangle(0, 200, 0, 100),
                description="Paper Fig. 8: one zone across the line ST; Algorithm 2 leaves ST "
                            "and follows the perimeter, clockwise or counter-clockwise."))
    overlap = [([75, 112.5], 40), ([110, 85], 35), ([175, 165], 40), ([215, 205], 30),
               ([255, 250], 22)]
    add(Problem("paper-fig10-overlap", [CircleZone(c, r) for c, r in overlap], start=[0, 0],
                goal=[300, 300], terrain=Rectangle(0, 300, 0, 300),
                description="Paper Fig. 10 (top): overlapping zones along the diagonal; "
                            "Algorithm 2's arcs cross other zones."))
    sparse = [([60, 60], 25), ([130, 120], 30), ([200, 210], 28), ([255, 250], 18),
              ([220, 80], 35), ([80, 220], 30)]
    add(Problem("paper-fig10-sparse", [CircleZone(c, r) for c, r in sparse], start=[0, 0],
                goal=[300, 300], terrain=Rectangle(0, 300, 0, 300),
                description="Paper Fig. 10 (bottom): pairwise disjoint zones; Algorithm 2 has "
                            "zero risk (Theorem 5)."))
    add(companion_problem(4, "fixed", name="companion-14-fixed"))
    add(companion_problem(4, "overlap", seed=1, name="companion-14-overlap-s1"))
    zs, terrain = strip_family(100, seed=0)
    add(Problem("strip-100", zs, start=FreeSide("x_min"), goal=FreeSide("x_max"),
                terrain=terrain,
                description="Rectilinear benchmark family 'strip' (k = 100, seed 0): "
                            "riskopt.scenarios.strip_family."))
    add(Problem(
        "delivery-corridor",
        [CircleZone([900, 100], 250, 2.0, "linear"), CircleZone([1500, -150], 300, 2.0, "linear"),
         CircleZone([2600, 50], 350, 2.0, "linear"), CircleZone([2000, 400], 200, 1.0, "quadratic"),
         PolygonZone([[3200, -120], [3500, -200], [3600, 50], [3300, 180]], 0.5)],
        start=[0, 0], goal=[4000, 0], terrain=Rectangle(0, 4000, -600, 600), altitude=60,
        vehicle="rpg-quad", origin=Origin(45.4215, -75.6972, 70),
        description="A 4 km delivery corridor east of Ottawa's centre: three thunderstorm "
                    "cells (linear, weight 2), busy airspace (quadratic) and a bird colony "
                    "(polygon, uniform, weight 0.5)."))
    add(Problem(
        "plume-release",
        [CircleZone([120, 100], 30, 3.0, "gaussian", 10.0),
         CircleZone([175, 110], 45, 2.0, "gaussian", 18.0),
         CircleZone([240, 122], 60, 1.0, "gaussian"), CircleZone([300, 55], 25, 1.0, "linear")],
        **strip_400(),
        description="A chemical release: a plume of three truncated Gaussian zones (profile "
                    "gaussian, density w exp(-d²/(2 sigma²)) inside r) drifting east from the "
                    "source at (120, 100), wider and weaker downwind, and a school (linear "
                    "profile) south of the corridor; the drone flies west to east across the "
                    "plume's path."))
    add(Problem(
        "hard-nofly",
        [CircleZone([150, 100], 40, hard=True, identifier="EVT-1", name="stadium event",
                    restriction="PROHIBITED"),
         CircleZone([260, 95], 30, hard=True, ceiling=20, identifier="HEL-2",
                    name="hospital heliport (up to 20 m)", restriction="PROHIBITED"),
         CircleZone([330, 70], 20, hard=True, active=[[600, 3600]], identifier="CRN-3",
                    name="crane, from 10 min after departure", restriction="PROHIBITED"),
         CircleZone([300, 135], 25, 0.2, "linear", name="residential")],
        **strip_400(),
        description="Hard no-fly zones are obstacles, never penalties: a prohibited event "
                    "area across the line ST (every strategy goes round it or reports "
                    "infeasible, naming EVT-1), a heliport whose ceiling (20 m) is below the "
                    "flight (it does not block), a crane zone active only later (planned as "
                    "always active) and a soft residential zone (the only risk counted)."))
    for p in problems_3d():
        add(p)
    return out


def problems_3d() -> list[Problem]:
    """The problems of issue 17 (zones in altitude and time, hard zones), in ``problems/``.

    The storm cell and the bird colony are soft risk zones (their risk is counted exactly, with
    the cell's motion and the colony's ceiling); the event area is hard (prohibited) for the
    first 40 s.  The storm's motion (12 m/s, about 23 kt) and growth (0.5 m/s of radius) are
    assumptions in the range nowcast cell tracks report for ordinary thunderstorm cells (10 to
    15 m/s), not measured data.

    Examples
    --------
    >>> [p.name for p in problems_3d()]
    ['storm-cell-drift', 'bird-colony-ceiling', 'prohibited-first-40s']
    """
    town = CircleZone([300, -170], 70, 1.0, "linear", name="town")
    return [
        Problem("storm-cell-drift",
                [CircleZone([300, -380], 120, 1.0, "linear", velocity=(0, 12), growth=0.5,
                            name="storm cell"), town],
                start=[0, 0], goal=[600, 0], terrain=Rectangle(0, 600, -450, 450),
                altitude=40, vehicle="rpg-quad",
                description="A thunderstorm cell (a soft risk zone, linear) drifting north at "
                            "12 m/s and growing 0.5 m/s across the route (assumed nowcast-like "
                            "track), and a town south of the route (linear): cross the cell, "
                            "cross ahead of it, wait for it to pass, or go round."),
        Problem("bird-colony-ceiling",
                [CircleZone([300, 0], 110, 1.0, "linear", ceiling=60, name="bird colony"),
                 town,
                 CircleZone([300, 190], 60, 1.0, "linear", name="farm")],
                start=[0, 0], goal=[600, 0], terrain=Rectangle(0, 600, -300, 300),
                altitude={"min": 20, "max": 120}, vehicle="rpg-quad",
                description="A bird colony (a soft risk zone, linear) up to 60 m, on the route "
                            "of a flight allowed between 20 and 120 m (start and goal at 20 m), "
                            "with a town and a farm beside it: cross it, climb over, or go "
                            "round."),
        Problem("prohibited-first-40s",
                [CircleZone([300, 0], 120, hard=True, active=[[0, 40]], name="event area",
                            restriction="PROHIBITED"),
                 CircleZone([300, 175], 60, 1.0, "linear", name="farm"),
                 CircleZone([300, -190], 80, 1.0, "linear", name="town")],
                start=[0, 0], goal=[600, 0], terrain=Rectangle(0, 600, -350, 350),
                altitude=40, vehicle="rpg-quad",
                description="An event area prohibited for the first 40 s of the flight across "
                            "the route, a farm and a town beside it: wait for it to open, or go "
                            "round (past the farm or the town)."),
    ]


if __name__ == "__main__":  # pragma: no cover
    folder = FsPath(sys.argv[1] if len(sys.argv) > 1 else "problems")
    for nm, prob in builtin_problems().items():
        prob.save(folder / f"{nm}.yaml")
        print(folder / f"{nm}.yaml")
