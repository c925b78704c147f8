r"""Homotopy classes in altitude and time: how a trajectory passes each zone in its way.

:func:`zone_classes` names, for every zone *in the way* (the straight ground line from start
to goal meets it within the flight band at some time of the flight, or the trajectory's ground
track does), how the trajectory passes it:

=================  ===============================================================================
``cross``          through it (inside in plan view, between floor and ceiling, while active)
``over``           through its plan-view footprint above its ceiling (while it is there)
``under``          through its footprint below its floor
``wait``           over ground the zone covers at some time of the flight, after it has passed
                   (a moving zone) or after its window ended (a windowed zone)
``ahead``          over ground the zone covers at some time of the flight, before it arrives or
                   before its window opens
``round-left``     round it, keeping it on the right (its centre, in the zone's moving frame, is
                   on the right of the track at the closest approach)
``round-right``    round it, keeping it on the left
=================  ===============================================================================

:func:`label` joins them (``"over"``, ``"round-left+wait"``; ``"direct"`` when no zone is in
the way); it is what a :class:`~riskopt.trajopt.ocp.result.PlanResult` and each sweep point
record as ``homotopy``.  :func:`modes` gives the hard-zone modes of :mod:`.zones3d` (which
banded hard zone the NLP may pass over or under) for a seed's class.

Examples
--------
>>> import numpy as np
>>> from riskopt.dynamics import PointMass, Trajectory
>>> from riskopt.problem import Problem
>>> from riskopt.zones import CircleZone
>>> m = PointMass("rpg-quad")
>>> def flight(z_mid, y_mid=0.0, T=2.0):
...     t = np.linspace(0, T, 3)
...     x = np.zeros((3, 6)); x[:, 0] = [0, 10, 20]; x[:, 1] = [0, y_mid, 0]
...     x[:, 2] = [5, z_mid, 5]
...     return Trajectory(t, x, np.tile(m.hover_input(), (2, 1)), m)
>>> p = Problem("p", [CircleZone([10, 0], 2.0, ceiling=8)], start=[0, 0], goal=[20, 0],
...             altitude={"min": 5, "max": 12})
>>> label(flight(5.0), p), label(flight(10.0), p), label(flight(5.0, y_mid=4.0), p)
('cross', 'over', 'round-left')
>>> w = Problem("w", [CircleZone([10, 0], 2.0, active=[[0, 5]])], start=[0, 0], goal=[20, 0])
>>> label(flight(5.0, T=2.0), w), label(flight(5.0, T=20.0), w)
('cross', 'wait')
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...dynamics import Trajectory
from ...problem import Problem
from ...zones import CircleZone

__all__ = ["CLASSES", "zone_classes", "label", "modes", "in_the_way", "crosses_hard"]

CLASSES = ("cross", "over", "under", "wait", "ahead", "round-left", "round-right", "direct")
"""Every class name :func:`label` uses."""


def _plan_clearance(zone: Any, t: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Signed plan-view distance of the ground points ``pts`` (n, 2) at times ``t`` (n,) from
    ``zone``'s footprint, m (negative inside; ``+inf`` where it is inactive or vanished).  The
    class of a flight, not a safety check (that is
    :func:`~riskopt.dynamics.hardzones.hard_zone_check`)."""
    if isinstance(zone, CircleZone):
        c = zone.center_at(t)
        r = zone.radius + zone.growth * t
        d = np.hypot(pts[:, 0] - c[:, 0], pts[:, 1] - c[:, 1]) - r
        live = r > 0
    else:
        d = np.where(zone.contains(pts[:, 0:2]), -1.0, 1.0)
        live = np.ones(len(t), dtype=bool)
    return np.where(zone.active_at(t) & live, d, np.inf)


def _samples(traj: Trajectory, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(float(traj.t[0]), float(traj.t[-1]), n)
    return t, traj.sample(t)[:, 0:3]


def _covered(zone: Any, pts: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(n, m): whether ground point i lies in the zone's footprint at time j (ignoring the
    band; inactive times excluded)."""
    if isinstance(zone, CircleZone):
        c = zone.center_at(times)                                   # (m, 2)
        r = zone.radius_at(times)
        d = np.hypot(pts[:, None, 0] - c[None, :, 0], pts[:, None, 1] - c[None, :, 1])
        inside = d < r[None, :]
    else:
        inside = np.repeat(zone.contains(pts[:, 0:2])[:, None], len(times), axis=1)
    return inside & zone.active_at(times)[None, :]


def in_the_way(problem: Problem, horizon: float, traj: Trajectory | None = None) -> list[int]:
    """Zones the straight ground line from start to goal meets at some time of
    ``[0, horizon]`` (within the flight band), or that ``traj``'s ground track meets."""
    S, G = problem.endpoints()
    line = np.column_stack([np.linspace(S[0], G[0], 200), np.linspace(S[1], G[1], 200),
                            np.full(200, problem.altitude)])
    times = np.linspace(0.0, max(horizon, 1e-9), 120)
    band = problem.band
    out = []
    track = None if traj is None else _samples(traj, 300)[1]
    for i, zone in enumerate(problem.zones):
        if zone.ceiling <= band.min or zone.floor >= band.max:
            continue
        if np.any(_covered(zone, line, times)) or (
                track is not None and np.any(_covered(zone, track, times))):
            out.append(i)
    return out


def _side(zone: Any, t: np.ndarray, pts: np.ndarray) -> str:
    c = zone.center_at(t) if isinstance(zone, CircleZone) else \
        np.tile(np.asarray(zone.polygon.centroid.coords)[0], (len(t), 1))
    rel = c - pts[:, 0:2]
    k = int(np.argmin(np.hypot(rel[:, 0], rel[:, 1])))
    a, b = max(k - 1, 0), min(k + 1, len(t) - 1)
    vel = (pts[b, 0:2] - pts[a, 0:2]) - (c[b] - c[a])        # in the zone's frame
    cross = vel[0] * rel[k, 1] - vel[1] * rel[k, 0]
    return "round-right" if cross > 0 else "round-left"


def _one(zone: Any, traj: Trajectory, t: np.ndarray, pts: np.ndarray) -> str:
    plan = _plan_clearance(zone, t, pts)
    # plan < 0: inside the footprint at that time while active
    foot = plan < 0
    in_band = zone.in_band(pts[:, 2])
    if np.any(foot & in_band):
        return "cross"
    if np.any(foot):
        above = pts[foot, 2] >= zone.ceiling
        return "over" if np.count_nonzero(above) * 2 >= np.count_nonzero(foot) else "under"
    horizon = np.linspace(0.0, max(float(t[-1]) * 2.0, 1e-9), 240)
    cov = _covered(zone, pts, horizon)
    rows = np.flatnonzero(cov.any(axis=1))
    if len(rows):
        after = sum(1 for i in rows if t[i] >= horizon[cov[i]].max())
        return "wait" if after * 2 >= len(rows) else "ahead"
    return _side(zone, t, pts)


def zone_classes(traj: Trajectory, problem: Problem) -> tuple[tuple[int, str], ...]:
    """``(zone index, class)`` for every zone in the way of ``traj`` (see the module)."""
    t, pts = _samples(traj)
    ids = in_the_way(problem, float(t[-1]), traj)
    return tuple((i, _one(problem.zones[i], traj, t, pts)) for i in ids)


def label(traj: Trajectory, problem: Problem) -> str:
    """The class name of a trajectory: its :func:`zone_classes` joined by ``+`` (zone order),
    ``"direct"`` when no zone is in the way."""
    cls = zone_classes(traj, problem)
    return "+".join(c for _, c in cls) if cls else "direct"


def modes(traj: Trajectory, problem: Problem) -> dict[int, str]:
    """The :mod:`.zones3d` mode of every banded hard zone the trajectory passes over or
    under (the others stay ``"plan"``)."""
    out = {}
    for i, c in zone_classes(traj, problem):
        zone = problem.zones[i]
        if zone.hard and c in ("over", "under"):
            out[i] = c
    return out


def crosses_hard(traj: Trajectory, problem: Problem) -> bool:
    """Whether the trajectory goes through a hard zone (such a seed is infeasible: the
    multi-start explores it only when no other seed is left)."""
    if not problem.zones.any_hard:
        return False
    return any(c == "cross" and problem.zones[i].hard for i, c in zone_classes(traj, problem))
