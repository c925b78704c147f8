r"""The closed loop in simulation: the replanner re-plans while the drone flies its plans.

:func:`fly` runs, every ``period`` seconds of simulated time: :meth:`Replanner.step` from the
flown state with the zones known then, then the independent simulator flies the first
``period`` of the plan with the geometric SE(3) tracking controller
(:func:`~riskopt.dynamics.tracking.track`, the full rigid body, in its wind and with its mass
error), from the flown state.  It stops once the drone has arrived
(:meth:`Replanner.arrived`) or at ``max_time``.  The :class:`Flight` holds the flown states
(500 Hz), every plan, the zones in force over time and the replanner's history; its risk is
the exact exposure of the flown polyline to the zones in force when each piece was flown.

Examples
--------
>>> from riskopt.problem import Problem
>>> from riskopt.replan import Replanner
>>> p = Problem("hop", [], start=[0, 0], goal=[12, 0], altitude=10, vehicle="rpg-quad")
>>> f = fly(Replanner(p, horizon=2.0), wind=(0, 0, 0), mass_error=0.0)
>>> f.arrived, bool(f.goal_error < 0.5), f.risk
(True, True, 0.0)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dynamics import Trajectory
from ..dynamics.tracking import DEFAULT_MASS_ERROR, DEFAULT_WIND, track
from ..errors import RiskoptTypeError
from ..exposure import path_exposure
from ..zones import ZoneSet
from .motion import window
from .replanner import Replanner
from .result import ReplanStep

__all__ = ["Flight", "fly"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Flight:
    """A closed-loop flight of :func:`fly`.

    Attributes
    ----------
    times : ndarray, shape (m,)
        Simulation times, s.
    states : ndarray, shape (m, 13)
        The flown rigid-body states ``[p, v, q, Ω]``.
    plans : tuple of Trajectory
        Every replan's plan, in order.
    steps : tuple of ReplanStep
        The replanner's history over the flight.
    zones : tuple of (float, ZoneSet)
        The zone set in force from each time on (the first at time 0).
    arrived : bool
        The flight ended at the goal (:meth:`Replanner.arrived`).
    goal_error : float
        Horizontal distance from the last flown position to the goal, m.
    """

    times: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    plans: tuple = field(repr=False)
    steps: tuple = field(repr=False)
    zones: tuple = field(repr=False)
    arrived: bool = False
    goal_error: float = math.nan

    @property
    def positions(self) -> np.ndarray:
        """Flown positions (m, 3), m."""
        return self.states[:, 0:3]

    def zones_at(self, t: float) -> ZoneSet:
        """The zone set in force at time ``t``."""
        current = self.zones[0][1]
        for since, zs in self.zones:
            if since <= t + 1e-12:
                current = zs
        return current

    def risk_over_time(self) -> tuple[np.ndarray, np.ndarray]:
        """``(times, cumulative risk)``: the exact exposure (each zone's own profile, per
        distance) of the flown polyline, each piece between two simulation samples (2 ms)
        counted against the zones in force when it was flown (moving zones where they were at
        its start)."""
        p = self.states[:, 0:2]
        seg = np.zeros(max(len(self.times) - 1, 0))
        for j in range(len(seg)):
            zs = self.zones_at(float(self.times[j]))
            if not zs.is_static:                       # moving zones: where they are then
                zs = zs.at(float(self.times[j]))
            if len(zs) and _near(zs, p[j], p[j + 1]):
                seg[j] = path_exposure(p[j:j + 2], zs, metric="profile").total
        return self.times.copy(), np.concatenate([[0.0], np.cumsum(seg)])

    @property
    def risk(self) -> float:
        """The flown path's total risk (see :meth:`risk_over_time`)."""
        return float(self.risk_over_time()[1][-1])


def _near(zs: ZoneSet, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the segment ab comes within a zone (a circle test on its closest point)."""
    if len(zs.radii) == 0:
        return False
    d = b - a
    l2 = max(float(d @ d), 1e-18)
    tau = np.clip(((zs.centers - a) @ d) / l2, 0.0, 1.0)
    dist = np.hypot(*(a + tau[:, None] * d - zs.centers).T)
    return bool(np.any(dist < zs.radii))


def fly(replanner: Replanner, *, zones: Callable[[float], Any] | None = None,
        max_time: float | None = None, wind: Any = DEFAULT_WIND,
        mass_error: float = DEFAULT_MASS_ERROR, dt: float = 0.002,
        start: Any = None) -> Flight:
    """Fly the problem closed loop, re-planning every ``replanner.options.period`` s.

    Parameters
    ----------
    replanner : Replanner
        A fresh replanner (its history is extended).
    zones : callable ``t -> zones or None``, optional, keyword-only
        The zones known at simulated time ``t`` (None: unchanged); default the problem's
        throughout.
    max_time : float, optional, keyword-only
        Longest simulated flight, s (default ``10 + 4 |ST| / cruise speed``).
    wind, mass_error : keyword-only
        The disturbance of :func:`~riskopt.dynamics.tracking.track` (default 3 m/s along +x,
        5 % heavier).
    dt : float, keyword-only
        Control period of the tracking controller, s (500 Hz).
    start : array_like (13,), optional, keyword-only
        Initial rigid-body state (default the hover at the start, :meth:`Replanner.initial_state`).

    Returns
    -------
    Flight
    """
    if not isinstance(replanner, Replanner):
        raise RiskoptTypeError(f"replanner must be a Replanner, got {type(replanner).__name__}")
    if zones is not None and not callable(zones):
        raise RiskoptTypeError(f"zones must be a callable t -> zones or None, got "
                               f"{type(zones).__name__}")
    rp = replanner
    period = rp.options.period
    if max_time is None:
        max_time = 10.0 + 4.0 * float(np.hypot(*(rp.goal - rp.start))) / rp.cruise
    x = rp.initial_state() if start is None else np.array(start, dtype=float)
    first = len(rp.history)
    times, states = [np.array([0.0])], [x[None, :]]
    plans: list[Trajectory] = []
    zone_log: list[tuple[float, ZoneSet]] = [(0.0, rp.zones)]
    t = 0.0
    arrived = False
    while t < max_time - 1e-9:
        new = zones(t) if zones is not None else None
        plan = rp.step(t, x, zones=new)
        if rp.zones != zone_log[-1][1]:
            zone_log.append((t, rp.zones))
        plans.append(plan)
        seg = window(plan, t, t + period)
        rep = track(seg, start=x, wind=wind, mass_error=mass_error, dt=dt)
        x = rep.states[-1].copy()
        times.append(rep.times[1:])
        states.append(rep.states[1:])
        t = float(rep.times[-1])
        if rp.arrived(x):
            arrived = True
            break
    tt, xx = np.concatenate(times), np.concatenate(states)
    err = float(np.hypot(*(xx[-1, 0:2] - rp.goal)))
    steps: tuple[ReplanStep, ...] = tuple(rp.history[first:])
    logger.info("fly: %d replans, %.3g s, arrived %s", len(plans), t, arrived)
    return Flight(tt, xx, tuple(plans), steps, tuple(zone_log), arrived, err)
