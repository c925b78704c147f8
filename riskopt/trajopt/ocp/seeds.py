"""Seeds of the multi-start: geometric paths made into trajectories of the vehicle.

The automatic seeds (:data:`SEED_NAMES`) are the paper's strategies run through the one
strategy dispatch (:func:`riskopt.planners.dispatch.plan_path`) on the problem's circle zones;
each is smoothed into a trajectory (:func:`~riskopt.trajopt.smoothing.smooth`, or the fast flat
seed :func:`_flat_seed`), which is feasible by itself.  :func:`make_seeds` does it for a
planner (pruning seeds far worse than the best by a cheap estimate, caching them), and
:func:`seed_eligible` says whether a seed may be returned as the answer.
"""

from __future__ import annotations

import logging
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.interpolate import make_lsq_spline

from ...dynamics import FeasibilityReport, Model, Trajectory, flat_trajectory, hover_power
from ...errors import RiskoptTypeError, UnknownNameError
from ...exposure import Per, path_exposure
from ...geometry import Arc, Path, Straight
from ...planners.dispatch import plan_path
from ...problem import Objective, Problem
from ...zones import CircleZone, ZoneSet
from ..smoothing import smooth
from .classes import label
from .homotopy import track, way_round
from .result import Candidate
from .seeds3d import class_seeds, within_limits

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .planner import Planner

__all__ = ["SEED_NAMES", "make_seeds", "seed_eligible", "seed_candidate"]

logger = logging.getLogger(__name__)


SEED_NAMES = ("straight", "rectilinear", "bug-paper-cw", "bug-paper-ccw", "bug-boundary-cw",
              "bug-boundary-ccw", "safest")
"""Names of the automatic seeds, in the order they are generated."""


WARM_START = "warm-start"
"""The seed name of a warm start."""


@dataclass
class _Seed:
    name: str
    trajectory: Any                 # Trajectory of the target model, or None
    path: Any = None
    message: str = ""
    way: tuple = ()
    _exposure: dict = field(default_factory=dict)
    _report: FeasibilityReport | None = None

    @property
    def is_warm_start(self) -> bool:
        """This seed is a warm start (not a planner's path)."""
        return self.name == WARM_START

    def exposure(self, planner: Planner, per: str) -> float:
        if per not in self._exposure:
            self._exposure[per] = planner._risk(self.trajectory, per)
        return self._exposure[per]


def _circle_problem(problem: Problem) -> Problem:
    """The problem with its circle zones only (the seeds' planners ignore polygons); soft
    zones that move, grow or have windows as they are at departure (the geometric planners
    have no time; hard zones are left to them, :mod:`riskopt.planners.hard`)."""
    zs = problem.zones
    if zs.all_circles and zs.is_static:
        return problem
    return problem.replace(zones=_at_departure([z for z in zs.zones
                                                if isinstance(z, CircleZone)]))


def _at_departure(zones: Any) -> ZoneSet:
    """Hard zones as they are, soft ones that move, grow or have windows at t = 0 (dropped
    when inactive then)."""
    out = [z if z.hard or z.is_static else z.at(0.0) for z in zones]
    return ZoneSet([z for z in out if z is not None])


def _seed_paths(problem: Problem, names: Sequence[str], clearance: float) -> list[tuple]:
    """``(name, path)`` for the requested automatic seeds (skipping any a planner cannot give).

    Every planner runs through :func:`~riskopt.planners.dispatch.plan_path` on the circle
    zones: the rectilinear line by the paper's linear metric (Corollary 3's ``best_crossing``
    for a free entry and exit, tolerance ``1e-4``; Theorem 4's ``best_ray`` for a free exit,
    ``1e-6``), ``bug-<mode>-<turn>`` as strategy ``<mode>`` turning ``<turn>``.
    """
    S, G = problem.endpoints()
    out: list[tuple] = []
    circles = None
    for name in names:
        try:
            if name == "straight":
                out.append((name, np.array([S, G])))
                continue
            if name not in SEED_NAMES:
                raise UnknownNameError("seeds", name, SEED_NAMES)
            if circles is None:
                circles = _circle_problem(problem)
            if name == "rectilinear":
                if not problem.has_free_goal:
                    continue            # S to T: the straight line
                tol = 1e-4 if problem.has_free_start else 1e-6
                path, _, _ = plan_path(circles, "rectilinear", metric="linear", tol=tol)
            else:
                if len(circles.zones) == 0:
                    continue
                strategy, turn = "safest", "shorter"
                if name != "safest":
                    _, strategy, turn = name.split("-")
                path, _, _ = plan_path(circles, strategy, clearance=clearance, turn=turn)
            out.append((name, path))
        except UnknownNameError:
            raise
        except Exception as exc:  # a planner that cannot give this seed: skip it, say why
            logger.warning("seed %r skipped: %s: %s", name, type(exc).__name__, exc)
    return out


def _smooth_seed(path: Any, model: Model, problem: Problem, corridor: float, *,
                 max_length: float = math.inf, node_spacing: float = 0.1):
    """A trajectory of ``model`` along ``path``: :func:`~riskopt.trajopt.smoothing.smooth`,
    or the fast flat seed for paths longer than ``max_length`` (m) or when smoothing fails."""
    if isinstance(path, Path):
        length = path.length
    else:
        pts = np.asarray(path, dtype=float)
        length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    if length <= max_length:
        try:
            res = smooth(path, model, corridor=max(corridor, 1e-3), altitude=problem.altitude,
                         node_spacing=node_spacing)
            return res.trajectory, res.status.value
        except Exception as exc:  # smoothing failed on this path: the simple flat seed instead
            logger.warning("smooth() failed (%s: %s); using a flat seed", type(exc).__name__,
                           exc)
    return _flat_seed(path, model, problem.altitude), "flat"


def _flat_seed(path: Any, model: Model, altitude: float):
    """Fallback seed: a C4 spline through the path, flown rest to rest slow enough."""
    if isinstance(path, Path):
        pts = path.sample(max(path.length * 1e-3, 1e-3))
    else:
        pts = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-12])
    pts = pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    L = float(s[-1])
    k = 5
    dense = np.linspace(0, L, max(50, 8 * len(pts)))
    xy = np.column_stack([np.interp(dense, s, pts[:, 0]), np.interp(dense, s, pts[:, 1])])
    n_int = max(1, min(len(pts) * 2, 40))
    inner = np.linspace(0, L, n_int + 1)[1:-1]
    knots = np.r_[[0.0] * (k + 1), inner, [L] * (k + 1)]
    curve = make_lsq_spline(dense, xy, knots, k=k)
    veh = model.vehicle
    T = max(2.5 * L / veh.max_speed, 2.0)

    def sig(x, nu):
        # degree-9 smoothstep and its derivatives (zero derivatives 1..4 at both ends)
        c = np.array([126.0, -420.0, 540.0, -315.0, 70.0])
        powers = np.arange(5, 10)
        out = np.zeros_like(x)
        for ci, p in zip(c, powers):
            if p - nu >= 0:
                out += ci * math.perm(p, nu) * x ** (p - nu)
        return out

    for _ in range(12):
        def pos(t, nu, T=T):
            t = np.clip(np.asarray(t, dtype=float), 0, T)
            x = t / T
            sd = [L * sig(x, j) / T ** j for j in range(nu + 1)]
            c = [curve(sd[0], j) for j in range(nu + 1)]
            if nu == 0:
                v = c[0]
            elif nu == 1:
                v = c[1] * sd[1][:, None]
            elif nu == 2:
                v = c[2] * sd[1][:, None] ** 2 + c[1] * sd[2][:, None]
            elif nu == 3:
                v = (c[3] * sd[1][:, None] ** 3 + 3 * c[2] * (sd[1] * sd[2])[:, None]
                     + c[1] * sd[3][:, None])
            else:
                s1, s2, s3, s4 = (sd[j][:, None] for j in range(1, 5))
                v = (c[4] * s1 ** 4 + 6 * c[3] * s1 ** 2 * s2 + c[2] * (3 * s2 ** 2 + 4 * s1 * s3)
                     + c[1] * s4)
            z = np.full((len(t), 1), altitude if nu == 0 else 0.0)
            return np.hstack([v, z])

        n = max(20, int(T / 0.1))
        tr = flat_trajectory(model, pos, np.linspace(0, T, n + 1), interpolation="cubic")
        if within_limits(tr, model, 0.97):
            return tr
        T *= 1.4
    return tr


def geometric_cost(planner: Planner, path: Any, w: Objective) -> float:
    """Objective estimate of a geometric path flown at ``seed_speed`` (70 %) of top speed, for
    the seeds' pruning (hover power for the energy)."""
    if isinstance(path, Path):
        L = path.length
    else:
        pts = np.asarray(path, dtype=float)
        L = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    v = planner.options.seed_speed * planner.vehicle.max_speed
    T = L / v
    R = 0.0
    if len(planner.problem.zones) and w.risk > 0:
        zs = planner.problem.zones       # an estimate: soft zones only, as at departure
        if not zs.is_static or zs.any_hard:
            zs = _at_departure([z for z in zs.zones if not z.hard])
        R = float(path_exposure(path, zs, metric="profile").total) if len(zs) else 0.0
        if w.per is Per.TIME:
            R /= v
    return w.risk * R + w.time * T + w.energy * hover_power(planner.vehicle) * T


def make_seeds(planner: Planner, seeds: Any, stats: dict, w: Objective | None = None,
               budget: bool = False) -> list[_Seed]:
    """The seeds of a cold solve: names, paths or trajectories (see :meth:`Planner.solve`),
    smoothed into trajectories of the planner's model (cached on the planner by name)."""
    opts = planner.options
    t0 = _time.perf_counter()
    out: list[_Seed] = []
    names: list[str] = []
    user: list[tuple] = []
    auto = isinstance(seeds, str) and seeds == "auto"
    if isinstance(seeds, str):
        if not auto and seeds not in SEED_NAMES:
            raise UnknownNameError("seeds", seeds, ("auto",) + SEED_NAMES)
        names = list(SEED_NAMES) if auto else [seeds]
    elif isinstance(seeds, Sequence):
        for i, s in enumerate(seeds):
            if isinstance(s, str):
                if s not in SEED_NAMES:
                    raise UnknownNameError(f"seeds[{i}]", s, SEED_NAMES)
                names.append(s)
            elif isinstance(s, (Path, Straight, Arc, np.ndarray, list, tuple, Trajectory)):
                user.append((f"user-{i}", s))
            else:
                raise RiskoptTypeError(f"seeds[{i}] must be a seed name, a Path, a polyline "
                                       f"or a Trajectory, got {type(s).__name__}")
    else:
        raise RiskoptTypeError(f"seeds must be 'auto', a seed name or a sequence, got "
                               f"{type(seeds).__name__}")
    paths = []
    for name in names:
        if name not in planner._paths:
            planner._paths[name] = dict(_seed_paths(planner.problem, [name], planner.clearance)
                                     ).get(name)
        if planner._paths[name] is not None:
            paths.append((name, planner._paths[name]))
    if auto and w is not None and not budget and len(paths) > 1:
        # drop seeds far worse than the best by a cheap estimate (before smoothing them):
        # long boundary-following detours are dominated by the safest path
        costs = [geometric_cost(planner, pth, w) for _, pth in paths]
        best = min(costs)
        rank = np.argsort(costs)
        keep = set(rank[:opts.seed_keep].tolist())
        kept = [(n, pth) for i, ((n, pth), c) in enumerate(zip(paths, costs))
                if c <= opts.seed_prune * best or i in keep or n in ("straight", "rectilinear")]
        if len(kept) < len(paths):
            logger.info("seeds dropped (estimate > %g x best): %s", opts.seed_prune,
                        sorted({n for n, _ in paths} - {n for n, _ in kept}))
        paths = kept
    items = []
    for name, pth in paths:
        if name in planner._seeds:
            out.append(planner._seeds[name])
        else:
            items.append((name, pth))
    items.extend(user)
    if auto and planner._3d:     # over / under / wait / space-time (zones in altitude and time)
        items.extend(class_seeds(planner))
    for name, path in items:
        try:
            if isinstance(path, Trajectory):
                traj, msg = path, "given"
            else:
                traj, msg = _smooth_seed(path, planner.model, planner.problem,
                                         planner.clearance,
                                         max_length=opts.smooth_max_length * max(
                                             planner.ref_length, 1e-9),
                                         node_spacing=opts.seed_node_spacing)
        except Exception as exc:  # a seed that cannot be smoothed is skipped
            logger.warning("seed %r could not be smoothed: %s: %s", name,
                           type(exc).__name__, exc)
            continue
        seed = _Seed(name, traj, path, msg)
        seed.way = way_round(track(traj, planner.r_min), planner.problem)
        if not name.startswith("user-"):
            planner._seeds[name] = seed
        out.append(seed)
    stats["seed_time"] += _time.perf_counter() - t0
    return out


def seed_eligible(planner: Planner, seed: _Seed) -> bool:
    """A seed can be returned: it starts as the problem does and passes verify."""
    if planner.start_velocity is not None:
        return False
    if seed.trajectory.model != planner.model:
        return False
    if seed._report is None:
        seed._report = planner._verify(seed.trajectory)
    return bool(seed._report.ok)


def seed_candidate(planner: Planner, seed: _Seed, w: Objective, budget: bool) -> Candidate:
    """The public record of a seed, evaluated exactly under the weights."""
    risk = seed.exposure(planner, w.per.value)
    T = seed.trajectory.duration
    E = float(seed.trajectory.energy())
    obj = planner._objective(w, budget, risk, T, E)
    return Candidate(seed.name, seed.way, seed.trajectory.model.kind.value, "seed", "seed",
                     True, obj, risk, T, E, 0, 0.0,
                     None if seed._report is None else bool(seed._report.ok),
                     seed.trajectory, label(seed.trajectory, planner.problem))
