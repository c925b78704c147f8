r"""Receding-horizon replanning while the drone flies: :class:`Replanner`.

Each :meth:`Replanner.step` re-plans the next ``horizon`` seconds from the measured state and
the zones known now:

1. the **guidance path** (:mod:`.guidance`), the geometric safest path to the goal, is planned
   again when the zone set changed (a zone appeared, grew, moved or went), when the drone is
   more than ``4 clearance`` from it, or when a zone with a known drift or growth
   (:class:`~riskopt.zones.CircleZone` ``velocity``, ``growth``; planned around as the disk
   it sweeps over the horizon) comes onto it within the horizon's reach; otherwise the drone
   is projected onto it.  Zones are taken as they are at the replan time (``ZoneSet.at``),
   those whose band misses the flight's altitude band dropped;
2. its speed profile gives the short-horizon NLP's reference, and its end the cost-to-go;
3. the **short-horizon NLP** (:mod:`.horizon`) is warm started from the previous plan shifted in
   time and the previous multipliers (from the reference itself when the guidance was planned
   again and the shifted plan enters a zone: it may go round the wrong way), and solved
   within the time budget;
4. the answer is **never None**: a converged NLP (``locally-optimal``) or one stopped early at
   a feasible point (``suboptimal``); else the previous plan shifted in time (``fallback``),
   or, when there is none or it enters a zone deeper than braking would, braking to a hover
   (``braking``).  Each step's status and timing go to :attr:`Replanner.history`.

The plan is a point-mass trajectory with linear inputs (the thrust direction is continuous;
:func:`~riskopt.dynamics.tracking.track` lifts it to the quadrotor by flatness), so a quadrotor's
measured state (13) enters through its position, velocity and thrust direction.

Examples
--------
>>> from riskopt.problem import Problem
>>> from riskopt.zones import CircleZone
>>> p = Problem("hop", [], start=[0, 0], goal=[30, 0], altitude=10, vehicle="rpg-quad")
>>> rp = Replanner(p, horizon=2.0)
>>> plan = rp.step(0.0, rp.initial_state())
>>> float(plan.t[0]), round(float(plan.t[-1]), 6), rp.history[-1].status.value
(0.0, 2.0, 'locally-optimal')
>>> later = rp.step(0.1, plan.sample(0.1), zones=[CircleZone([15, 0], 4.0)])
>>> rp.history[-1].zones_changed, float(later.t[0])
(True, 0.1)
"""

from __future__ import annotations

import logging
import math
import time as _time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._validation import as_float, positive
from ..dynamics import PointMass, Quadrotor, Trajectory
from ..errors import RiskoptTypeError, ValidationError
from ..problem import Problem
from ..zones import ZoneSet, as_zoneset
from .guidance import Guidance
from .horizon import ZONE_PARAMS, HorizonNLP
from .motion import braking, resample, shifted
from .options import ReplanOptions, coerce_options
from .result import ReplanStatus, ReplanStep

__all__ = ["Replanner"]

logger = logging.getLogger(__name__)

#: a point of the NLP is usable when no constraint is violated by more than this
FEASIBILITY_TOL = 1e-5


@dataclass(frozen=True)
class _Snapshot:
    """The zones that matter at one replan: active at ``t`` and overlapping the flight's
    altitude band, as they are then (``zones``, static), with their drift and growth (per
    zone, m/s) and their indices in the given set (``ids``)."""

    t: float
    zones: ZoneSet
    ids: np.ndarray
    velocities: np.ndarray
    growths: np.ndarray

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centres (m, k, 2) and radii (m, k) at ``times`` (m,), s."""
        tau = np.asarray(times, dtype=float)[:, None] - self.t
        c = self.zones.centers[None] + tau[..., None] * self.velocities[None]
        return c, np.maximum(self.zones.radii[None] + tau * self.growths[None], 0.0)


def _quat_b3(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


class Replanner:
    """Receding-horizon replanner of a problem (module docstring).

    Parameters
    ----------
    problem : Problem
        Circle zones only, fixed start and goal; its vehicle, altitude and terrain are used.
    horizon : float, optional, keyword-only
        Length of each plan, s (overrides ``options.horizon``).
    options : ReplanOptions, optional, keyword-only

    Attributes
    ----------
    history : list of ReplanStep
        One record per :meth:`step`.
    model : PointMass
        The planning model (the problem's vehicle).
    zones : ZoneSet
        The zones of the last step.
    guidance : Guidance or None
        The current guidance path.
    build_time : float
        Wall time of building the NLP, s.

    Raises
    ------
    ValidationError
        Polygon zones, a free start or goal side, or bad options.
    """

    def __init__(self, problem: Problem, *, horizon: float | None = None,
                 options: ReplanOptions | None = None) -> None:
        if not isinstance(problem, Problem):
            raise RiskoptTypeError(f"problem must be a Problem, got {type(problem).__name__}")
        if problem.has_free_start or problem.has_free_goal:
            raise ValidationError("problem", "must have a fixed start and goal to replan "
                                  "towards (free sides are not supported)", problem.name)
        opts = coerce_options(options)
        if horizon is not None:
            opts = replace(opts, horizon=positive(horizon, "horizon"))
        self.options = opts
        self.problem = problem
        veh = problem.resolved_vehicle
        self.model = PointMass(veh)
        self.altitude = float(problem.altitude)
        band = max(1.0, 0.1 * self.altitude)
        lo = np.array([-np.inf, -np.inf, max(self.altitude - band, 0.0)])
        hi = np.array([np.inf, np.inf, self.altitude + band])
        if problem.terrain is not None:
            tx0, ty0, tx1, ty1 = problem.terrain.as_tuple()
            lo[:2], hi[:2] = (tx0, ty0), (tx1, ty1)
        self._box = (lo, hi)
        self.start, self.goal = (np.asarray(e, dtype=float) for e in problem.endpoints())
        self.zones = self._zoneset(problem.zones)
        self._nlp = HorizonNLP(veh, opts, self._box)
        self.build_time = self._nlp.build_time
        self.cruise = opts.cruise_fraction * veh.max_speed
        self.accel = opts.accel_fraction * veh.thrust_accel_max * math.sin(
            min(veh.max_tilt, math.pi / 2))
        self.history: list[ReplanStep] = []
        self.guidance: Guidance | None = None
        self._crossed: frozenset = frozenset()
        self._s = 0.0
        self._plan: Trajectory | None = None
        self._lam: np.ndarray | None = None
        self._t: float = -math.inf

    # -- inputs ------------------------------------------------------------------------
    @staticmethod
    def _zoneset(zones: Any) -> ZoneSet:
        zs = as_zoneset(zones)
        if not zs.all_circles:
            raise ValidationError("zones", "must be circle zones (the guidance path is the "
                                  "safest path among circles)",
                                  f"{len(zs.polygon_ids)} polygon zone(s)")
        return zs

    def _snapshot(self, t: float) -> _Snapshot:
        """The zones active at ``t`` whose band overlaps the flight's, as they are then."""
        zs = self.zones
        ids = zs.in_band(self._box[0][2], self._box[1][2])
        if zs.is_static:
            now = zs if len(ids) == len(zs) else zs.subset(ids)
        else:
            ids = np.intersect1d(ids, zs.active_ids(t)).astype(int)
            now = ZoneSet([zs.zones[int(i)].at(t) for i in ids])
        return _Snapshot(t, now, ids, zs.velocities[ids].reshape(-1, 2), zs.growths[ids])

    def initial_state(self) -> np.ndarray:
        """The quadrotor hover state ``[p, v, q, Ω]`` (13,) at the start, at the altitude."""
        return Quadrotor(self.model.vehicle).hover_state([*self.start, self.altitude])

    def _state(self, state: Any) -> tuple[np.ndarray, np.ndarray | None]:
        try:
            x = np.array(state, dtype=float).ravel()
        except (TypeError, ValueError):
            raise RiskoptTypeError(f"state must be a numeric array, got "
                                   f"{type(state).__name__}") from None
        if x.shape not in ((6,), (13,)) or not np.all(np.isfinite(x)):
            raise ValidationError("state", "must be 6 finite numbers [p, v] (point mass) or 13 "
                                  "[p, v, q, omega] (quadrotor), SI units", f"shape {x.shape}")
        b3 = _quat_b3(x[6:10]) if len(x) == 13 and np.linalg.norm(x[6:10]) > 0 else None
        return x[:6].copy(), b3

    # -- the step ----------------------------------------------------------------------
    def step(self, t: float, state: Any, zones: Any = None) -> Trajectory:
        """Re-plan the next ``horizon`` seconds from ``state`` at time ``t``.

        Parameters
        ----------
        t : float
            Time of the measured state, s (not before the previous step's).
        state : array_like, shape (6,) or (13,)
            ``[p, v]`` or the quadrotor's ``[p, v, q, Ω]``, SI units.
        zones : ZoneSet, sequence of CircleZone, or None
            The zones known now; None keeps the previous step's (initially the problem's).

        Returns
        -------
        Trajectory
            Point-mass plan on ``[t, t + horizon]`` (linear inputs), never None; see
            :attr:`history` for its status.
        """
        t0 = _time.perf_counter()
        t = as_float(t, "t")
        if t < self._t - 1e-12:
            raise ValidationError("t", f"must not be before the previous step's time "
                                  f"{self._t:g} s", t)
        x0, b3 = self._state(state)
        changed = False
        if zones is not None:
            zs = self._zoneset(zones)
            changed = zs != self.zones
            self.zones = zs
        opts, nlp = self.options, self._nlp
        N, h = opts.nodes, opts.interval
        times = t + h * np.arange(N + 1)
        now = self._snapshot(t)
        # 1. guidance: again when the zones changed, the drone strayed, or a moving zone
        # comes onto the guidance path within the horizon's reach
        g_time = 0.0
        replanned = False
        again = changed or self.guidance is None
        if self.guidance is not None:
            reach = self.cruise * max(t - self._t, 0.0) + 4 * opts.clearance + 1.0
            s, dist = self.guidance.project(x0[:2], self._s - 1.0, self._s + reach)
            again = again or dist > 4 * opts.clearance + 1.0 or (
                not self.zones.is_static and self._blocked(now, s))
        if again:
            tg = _time.perf_counter()
            self.guidance = Guidance.plan(self._swept(now), x0[:2], self.goal,
                                          clearance=opts.clearance + opts.guidance_margin,
                                          terrain=self.problem.terrain)
            self._crossed = frozenset(int(i) for i in now.ids[self.guidance.crossed])
            g_time = _time.perf_counter() - tg
            s, replanned = 0.0, True
        guide = self.guidance
        self._s = s
        _, tan = guide.at([s])
        v_along = float(x0[3:5] @ tan[0])
        pref, vref = guide.reference(s, v_along, nodes=N, interval=h, cruise=self.cruise,
                                     accel=self.accel, altitude=self.altitude)
        # 2. the thrust at t: the previous plan's (continuity), else from the attitude
        prev = self._plan
        if prev is not None and prev.t[0] <= t <= prev.t[-1]:
            u0 = prev.input_at(t)
        elif b3 is not None and b3[2] > 0.1:
            u0 = b3 * (self.model.vehicle.gravity / b3[2])
        else:
            u0 = self.model.hover_input()
        lo, hi = nlp._lbx[0, 6:9], nlp._ubx[0, 6:9]
        u0 = np.clip(u0, lo, hi)
        # 3. warm start: the previous plan shifted in time, unless the guidance was planned
        # again and the shifted plan enters a zone (it may go round the wrong way)
        warm = prev is not None and (not replanned or self._clear(prev, t, now))
        if warm:
            gx, gu = resample(prev, times)
            lam = self._lam
        else:
            gx = np.hstack([pref, vref])
            gu = np.tile(self.model.hover_input(), (N + 1, 1))
            lam = None
        gx[0] = x0
        gu[0] = u0
        params = nlp.parameters(pref, vref, self._slots(x0, now))
        sol = None
        message = ""
        try:
            sol = nlp.solve(x0, u0, gx, gu, params, lam_g=lam,
                            deadline=t0 + opts.nlp_share * opts.budget)
        except Exception as exc:
            message = f"NLP raised {type(exc).__name__}: {exc}"
            logger.warning("replan at t = %g s: %s", t, message)
        plan, status = None, None
        if sol is not None:
            message = sol.message
            if sol.violation <= FEASIBILITY_TOL:
                plan = Trajectory(times, sol.x, sol.u, self.model, interpolation="linear")
                status = (ReplanStatus.LOCALLY_OPTIMAL if sol.converged
                          else ReplanStatus.SUBOPTIMAL)
                self._lam = sol.lam_g
        if plan is None:
            plan, status, why = self._fallback(t, x0, u0, prev, now)
            message = f"{message}; {why}" if message else why
            self._lam = None
        self._plan = plan
        self._t = t
        wall = _time.perf_counter() - t0
        self.history.append(ReplanStep(
            t, status, wall, 0.0 if sol is None else sol.solve_time, g_time,
            0 if sol is None else sol.iterations,
            math.inf if sol is None else sol.violation, changed, message))
        return plan

    # -- helpers -----------------------------------------------------------------------
    def _slots(self, x0: np.ndarray, now: _Snapshot) -> np.ndarray:
        """The zone parameters (K, 7) ``(c_x, c_y, r, w, v_x, v_y, growth)``: the nearest
        zones, ``w = 0`` for the unused slots and for the soft zones the guidance path itself
        crosses (a hard zone is always kept out of)."""
        K = self.options.zone_slots
        out = np.zeros((K, ZONE_PARAMS))
        out[:, 0:2] = x0[:2] + 1e4
        zs = now.zones
        if len(zs.radii) == 0:
            return out
        gap = np.hypot(*(zs.centers - x0[:2]).T) - zs.radii
        hard = np.asarray(zs.hard, dtype=bool)
        for j, i in enumerate(np.argsort(gap)[:K]):
            w = 0.0 if int(now.ids[i]) in self._crossed and not hard[i] else 1.0
            out[j] = (*zs.centers[i], zs.radii[i], w, *now.velocities[i], now.growths[i])
        return out

    def _swept(self, now: _Snapshot) -> ZoneSet:
        """The zones for the guidance path: a zone that moves or grows is replaced by the disk
        that covers it over the horizon (centre at its mid-horizon position, radius its
        largest plus half its travel), so the guidance need not be planned again while it
        moves as predicted."""
        if not (now.velocities.any() or now.growths.any()):
            return now.zones
        H = self.options.horizon
        out = []
        for i, z in enumerate(now.zones):
            v, g = now.velocities[i], now.growths[i]
            if not (v.any() or g):
                out.append(z)
                continue
            out.append(replace(z, center=z.center + 0.5 * H * v,
                               radius=z.radius + max(g, 0.0) * H + 0.5 * H * float(np.hypot(*v))))
        return ZoneSet(out)

    def _blocked(self, now: _Snapshot, s: float) -> bool:
        """Whether the guidance path, over the horizon's reach from arc length ``s``, comes
        within the clearance of a zone where that zone will be when the drone gets there (at
        the cruise speed)."""
        guide = self.guidance
        reach = self.cruise * self.options.horizon
        arc = guide.arc
        sel = (arc >= s) & (arc <= s + reach)
        if not np.any(sel) or len(now.zones) == 0:
            return False
        pts = guide.points[sel]
        c, r = now.at(now.t + (arc[sel] - s) / self.cruise)
        d = np.hypot(pts[:, None, 0] - c[..., 0], pts[:, None, 1] - c[..., 1])
        return bool(np.any(d < r + self.options.clearance))

    def _clear(self, prev: Trajectory, t: float, now: _Snapshot) -> bool:
        """Whether the previous plan, from ``t`` on, keeps out of the zones (inflated by the
        clearance, where they are at each time), at 20 samples per interval."""
        if prev.t[-1] - t < 0.1 or t < prev.t[0]:
            return False
        tq = np.linspace(t, prev.t[-1], 20 * (prev.n - 1) + 1)
        return self._depth_at(prev.sample(tq)[:, :2], tq, now) <= 0.0

    def _depth(self, traj: Trajectory, now: _Snapshot) -> float:
        """Largest depth inside a zone (inflated by the clearance, where it is at each time)
        of a plan's positions at 20 samples per interval, m (0 outside every zone)."""
        tq = np.linspace(traj.t[0], traj.t[-1], 20 * (traj.n - 1) + 1)
        return self._depth_at(traj.sample(tq)[:, :2], tq, now)

    def _depth_at(self, p: np.ndarray, tq: np.ndarray, now: _Snapshot) -> float:
        if len(now.zones) == 0:
            return 0.0
        c, r = now.at(tq)
        d = np.hypot(p[:, None, 0] - c[..., 0], p[:, None, 1] - c[..., 1])
        return float(max(0.0, np.max(r + self.options.clearance - d)))

    def _fallback(self, t: float, x0: np.ndarray, u0: np.ndarray, prev: Trajectory | None,
                  now: _Snapshot) -> tuple[Trajectory, ReplanStatus, str]:
        opts = self.options
        brake = braking(self.model, t, x0, nodes=opts.nodes, interval=opts.interval,
                        decel=2 * self.accel, altitude=self.altitude, u0=u0)
        old = shifted(prev, t) if prev is not None else None
        if old is not None and old.t[-1] >= t + opts.period:
            if self._depth(old, now) <= self._depth(brake, now) + 1e-9:
                return old, ReplanStatus.FALLBACK, "the previous plan, shifted in time"
            return brake, ReplanStatus.BRAKING, ("braking: the shifted previous plan enters a "
                                                 "zone deeper")
        return brake, ReplanStatus.BRAKING, "braking: no previous plan covers the next period"

    @property
    def plan(self) -> Trajectory | None:
        """The last plan returned (None before the first step)."""
        return self._plan

    def arrived(self, state: Any) -> bool:
        """Whether ``state`` is within ``goal_tolerance`` of the goal (horizontally, m) and
        slower than ``goal_tolerance`` m/s."""
        x, _ = self._state(state)
        tol = self.options.goal_tolerance
        return bool(np.hypot(*(x[:2] - self.goal)) <= tol and np.linalg.norm(x[3:6]) <= tol)
