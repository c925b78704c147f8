"""The exact-risk check and the refinement loop of an NLP solution.

After each solve the NLP's smoothed risk estimate is compared with the exact risk of the
trajectory (:func:`mismatch`), the risk samples' spacing is checked (:func:`spacing`) and the
trajectory verified; :func:`refine` re-solves (halving ``kappa`` for the smooth densities,
doubling the samples ``M`` for the step ones, :func:`mismatch_causes`; more back-off or RK4
sub-steps after a failed verification; a tighter NLP budget when the exact risk breaks it)
until they hold, at most ``max_refinements`` times.  The rules are in
:mod:`riskopt.trajopt.ocp` ("Quadrature that cannot step over a zone").
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import profiles
from ...dynamics import FeasibilityReport, ModelKind, Trajectory
from ...problem import Objective
from . import zones3d
from .classes import label
from .homotopy import track, way_round
from .result import Candidate
from .transcription import _P_KAPPA, _Raw, _Spec, _traj_from

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .planner import Planner

__all__ = ["refine", "mismatch", "rank", "crossing_scales", "part_ratios"]

logger = logging.getLogger(__name__)


@dataclass
class _Attempt:
    """A solved candidate with its exact evaluation (internal)."""

    seed: str
    stage: str
    spec: _Spec
    raw: _Raw | None
    p: np.ndarray
    kappa: float
    trajectory: Trajectory
    risk: float
    time: float
    energy: float
    objective: float
    way: tuple
    estimate_parts: tuple = (math.nan, math.nan)   # the NLP's risk: (step, smooth) zones
    report: FeasibilityReport | None = None
    iterations: int = 0
    solve_time: float = 0.0
    refinements: int = 0
    backoff: float | None = None
    budget_nlp: float | None = None    # the budget given to the NLP (tightened by refinement)
    rotation: float | None = None      # rotation per interval allowed (tightened by refinement)
    risk_parts: tuple | None = None    # the exact risk, (step, smooth) zones (when needed)

    @property
    def estimate(self) -> float:
        """The NLP's smoothed estimate of the whole risk."""
        return float(sum(self.estimate_parts))


@functools.lru_cache(maxsize=32)
def _crossing_scales(circles: tuple, polygons: tuple) -> tuple[float, float, float]:
    step, smooth = [0.0], [0.0]
    by_name: dict = {}
    for _cx, _cy, r, w, name, params in circles:
        by_name.setdefault((name, tuple(k for k, _ in params)), []).append((r, w, params))
    for (name, keys), rows in by_name.items():
        prof = profiles.get(name)
        r = np.array([row[0] for row in rows])
        w = np.array([row[1] for row in rows])
        kw = {k: np.array([dict(row[2])[k] for row in rows]) for k in keys}
        full = np.atleast_1d(prof.line_integral(r, 0.0, None, None, w, **kw))
        (step if prof.is_step else smooth).append(float(np.max(full)))
    # a polygon piece is uniform: a crossing through it is about twice its size 2 A / P
    step.extend(2.0 * w * size for w, size, _ in polygons)
    s, m = max(step), max(smooth)
    return (max(s, m) if (s > 0 or m > 0) else 1.0), s, m


def crossing_scales(planner: Planner) -> tuple[float, float, float]:
    """The risk scale of the mismatch check's absolute slack: the largest full crossing of a
    zone, ``w * profile.line_integral(r, 0)`` (a straight line through the centre: ``w r²``
    for ``linear``, ``2 w r`` for ``uniform``, ``w sigma sqrt(2 pi) erf(...)`` for
    ``gaussian``; a polygon piece: ``2 w size``), over all zones, the step ones and the
    smooth ones: ``(all, step, smooth)`` (``all`` is 1 without zones).

    The NLP's smoothed estimate is checked against this, not against ``w r²`` of the largest
    zone, which is far above a crossing of a uniform or gaussian zone (whose density is the
    bare weight): ``1e-3 w r²`` let the estimate of a plume crossing be off by 10 %.
    """
    return _crossing_scales(planner._circles, planner._polygons)


def rank(planner: Planner, a: Any, budget: float | None, slack: float = 0.0) -> tuple:
    """Sort key of a solution (an attempt or a :class:`Candidate`): its objective, or for a
    budget solve, the objective when the exact risk meets the budget (beyond ``slack``, in
    units of risk, it ranks after every admissible one, by its excess)."""
    if budget is None:
        return (0, a.objective)
    over = planner.budget_excess(a.risk, budget)
    return (0, a.objective) if over <= slack else (1, over)


def rank_explore(planner: Planner, a: _Attempt, budget: float | None) -> tuple:
    """:func:`rank` with a budget broken by at most 2 % (plus ``1e-3`` of the largest zone
    crossing, :func:`crossing_scales`) as met: the refinement of a polished solution tightens
    the NLP's budget by such gaps."""
    if budget is None:
        return (0, a.objective)
    opts = planner.options
    return rank(planner, a, budget,
                opts.mismatch_rel * budget + opts.mismatch_abs * crossing_scales(planner)[0])


def candidate(a: _Attempt, stage: str, problem: Any = None) -> Candidate:
    """The public record of an attempt (with its class when ``problem`` is given)."""
    return Candidate(a.seed, a.way, a.trajectory.model.kind.value, stage,
                     a.raw.status if a.raw is not None else "seed",
                     bool(a.raw.success) if a.raw is not None else True, a.objective, a.risk,
                     a.time, a.energy, a.iterations, a.solve_time,
                     None if a.report is None else bool(a.report.ok), a.trajectory,
                     "" if problem is None else label(a.trajectory, problem))


def mismatch(planner: Planner, a: _Attempt, w: Objective, budget: float | None) -> bool:
    """The NLP's risk estimate differs from the exact risk by more than 2 % ... and matters.

    A difference matters when it moves the objective by more than 0.1 % (weights), or when
    the exact risk breaks the budget or differs from it by more than 2 % of it (budget).
    Below 0.1 % of the largest zone's central crossing (``1e-3 w line_integral(r, 0)``,
    :func:`crossing_scales`; ``1e-3 w r²`` for ``linear``) it never matters (zero-risk paths,
    whose estimate is the smoothing's tail near the zones).  With both kinds of zone (step
    and smooth densities), each part must also be within its own tolerance
    (:func:`part_ratios`), so that a plume's slack is not a large linear zone's.  The exact
    risk is exact to ``1e-12`` relative (:meth:`Trajectory.exposure
    <riskopt.dynamics.trajectory.Trajectory.exposure>`), so the whole tolerance is the NLP's.
    """
    opts = planner.options
    d = abs(a.estimate - a.risk)
    if not math.isfinite(d):
        return True
    if budget is not None and planner.budget_excess(a.risk, budget) > 0:
        # the NLP met its (smoothed) budget but the exact risk breaks it, even by less
        # than the 2 % tolerance: it matters (the solution is not admissible), so refine
        # (halve kappa, tighten the NLP's budget by the gap)
        return True
    if d <= opts.mismatch_rel * a.risk + opts.mismatch_abs * crossing_scales(planner)[0]:
        ratios = part_ratios(planner, a, w)
        if ratios is None or max(ratios) <= 1:
            return False
    if budget is not None:
        return d > opts.mismatch_rel * max(budget, a.risk)
    return w.risk * d > opts.resolution * max(a.objective, 1e-12)


def mismatch_causes(planner: Planner, a: _Attempt, w: Objective) -> tuple[bool, bool]:
    """Which zones' part of a mismatching risk estimate is off: ``(step, smooth)``.

    The NLP's estimate and the exact risk are split alike (step densities: circles whose
    profile ``is_step``, uniform or gaussian, and polygons; smooth ones: linear and quadratic
    circles).  A part is off when it differs by more than its share of the :func:`mismatch`
    tolerance (2 % of the part's exact risk plus ``1e-3`` of its largest zone's central
    crossing, :func:`crossing_scales`); when
    neither is (the whole differs, or the exact risk breaks the budget, within the parts'
    tolerances), the part farther out of its tolerance is blamed.  A problem with one kind blames that kind.
    """
    has = (bool(np.any(planner._step_zones)), bool(np.any(~planner._step_zones)))
    ratios = part_ratios(planner, a, w)
    if ratios is None:
        return has if any(has) else (False, True)
    off = (ratios[0] > 1, ratios[1] > 1)
    if any(off):
        return off
    return (ratios[0] >= ratios[1], ratios[1] > ratios[0])


def part_ratios(planner: Planner, a: _Attempt, w: Objective) -> tuple[float, float] | None:
    """Each part's (step, smooth) mismatch over its tolerance (2 % of the part's exact risk
    plus ``1e-3`` of its largest zone's central crossing); None unless the problem has both
    kinds of zone.  The exact parts are computed once per attempt."""
    if planner._3d or not (np.any(planner._step_zones) and np.any(~planner._step_zones)):
        return None
    opts = planner.options
    if a.risk_parts is None:
        per_zone = a.trajectory.exposure(planner.problem.zones, "profile",
                                         w.per.value).per_zone
        a.risk_parts = (float(math.fsum(per_zone[planner._step_zones])),
                        float(math.fsum(per_zone[~planner._step_zones])))
    ratios = []
    for est, exact, scale in zip(a.estimate_parts, a.risk_parts, crossing_scales(planner)[1:]):
        d = abs(est - exact)
        ratios.append(d / (opts.mismatch_rel * exact + opts.mismatch_abs * scale)
                      if math.isfinite(d) else math.inf)
    return ratios[0], ratios[1]


def refine(planner: Planner, a: _Attempt, w: Objective, budget: float | None,
           stats: dict) -> _Attempt:
    """Re-solve until verified, the 2 % risk check and the sample spacing hold."""
    opts = planner.options
    is_budget = budget is not None
    n_zones = max(1, len(planner._circles) + len(planner._polygons))
    for _ in range(opts.max_refinements + 1):
        if a.report is None:
            a.report = planner._verify(a.trajectory)
        if a.raw is None or not a.raw.success:
            return a                   # nothing to refine: the fallback logic decides
        off = mismatch(planner, a, w, budget)
        sparse = spacing(planner, a)
        dyn_bad = any(v.limit.startswith(("dynamics.", "integration"))
                      for v in a.report.violations)
        hard_bad = any(v.limit.startswith("hard_zone") for v in a.report.violations)
        lim_bad = (not a.report.ok) and not dyn_bad and not hard_bad
        if not (off or sparse or not a.report.ok) or a.refinements >= opts.max_refinements:
            if off:
                logger.info("risk estimate %.6g differs from the exact %.6g after %d "
                            "refinements", a.estimate, a.risk, a.refinements)
            return a
        spec = a.spec
        kappa = a.kappa
        backoff = a.backoff
        m_cap = max(spec.subsamples, opts.sample_budget // (spec.nodes * n_zones))
        steps_off, smooth_off = mismatch_causes(planner, a, w) if off else (False, False)
        if steps_off and spec.subsamples < m_cap:
            # the step densities' part (uniform/gaussian circles, polygons): the midpoint rule's
            # error is about a sample spacing per boundary crossing, far above the
            # smoothing's; a sharper step would only alias between the samples, so
            # sample more instead
            sparse = True
        elif steps_off:
            smooth_off = True          # as many samples as allowed: sharpen the steps
        if smooth_off:
            # the smooth densities' part (linear, quadratic): the smoothing's error
            kappa = kappa / 2
        if sparse:
            spec = replace(spec, subsamples=min(2 * spec.subsamples, m_cap))
        rotation = a.rotation if a.rotation is not None else opts.max_rotation
        if dyn_bad:
            # RK4 error: for the quadrotor first turn the attitude less per interval (no
            # rebuild), then use more sub-steps (the point mass has no attitude)
            if spec.kind == ModelKind.QUADROTOR.value and rotation > opts.max_rotation / 3:
                rotation = rotation / 2
            else:
                spec = replace(spec, steps=min(2 * spec.steps, opts.max_rk4_steps))
        if hard_bad:        # dipped into a hard zone between check points: check more often
            spec = zones3d.more_checks(spec)
        if lim_bad:
            if backoff is None:
                backoff = opts.backoff_quadrotor if a.spec.kind == ModelKind.QUADROTOR.value \
                    else opts.backoff
            backoff = min(backoff * opts.backoff_growth, opts.max_backoff)
        logger.info("refining (%s%s%s%s): M=%d, steps=%d, kappa=%.3g, backoff=%s",
                    "step-zone risk " if steps_off else "",
                    "smooth-zone risk " if smooth_off else "", "spacing " if sparse else "",
                    "verify: " + "; ".join(str(v) for v in a.report.violations[:2])
                    if not a.report.ok else "", spec.subsamples, spec.steps, kappa, backoff)
        stats["refinements"] += 1
        new = planner._nlp(spec, stats)
        p = a.p.copy()
        p[_P_KAPPA] = kappa
        bud = a.budget_nlp if a.budget_nlp is not None else budget
        if budget is not None and planner.budget_excess(a.risk, budget) > 0:
            # the smoothed risk underestimates here: tighten the NLP's budget by the gap
            bud = max(bud - opts.budget_tightening * (a.risk - budget), 0.0)
        bounds = new.bounds(planner._bc(new.model, backoff=backoff, risk_budget=bud,
                                     rotation=rotation))
        raw = new.solve(a.raw.w, p, bounds, lam_x=a.raw.lam_x, lam_g=a.raw.lam_g)
        planner._record(stats, raw)
        if not raw.success:
            raw2 = new.solve(a.raw.w, p, bounds)
            planner._record(stats, raw2)
            raw = raw2 if raw2.success or not raw.success else raw
        traj = planner._trajectory(spec, raw.w)
        risk, T, E, obj = planner._evaluate(traj, w, is_budget)
        a = _Attempt(a.seed, a.stage, spec, raw, p, kappa, traj, risk, T, E, obj,
                     way_round(track(traj, planner.r_min), planner.problem),
                     new.estimate(raw.w, p),
                     None, a.iterations + raw.iterations, a.solve_time + raw.time,
                     a.refinements + 1, backoff, bud, rotation)
    return a  # pragma: no cover - loop always returns


def spacing(planner: Planner, a: _Attempt) -> bool:
    """Whether risk samples of some interval are more than half the smallest zone apart."""
    opts = planner.options
    if not math.isfinite(planner.r_min):
        return False
    tr = _traj_from(a.spec, a.raw.w) if a.raw is not None else a.trajectory
    step = np.linalg.norm(np.diff(tr.positions[:, 0:2], axis=0), axis=1)
    speed_bound = 0.5 * (np.linalg.norm(tr.velocities[:-1, 0:2], axis=1)
                         + np.linalg.norm(tr.velocities[1:, 0:2], axis=1)) * np.diff(tr.t)
    dist = np.maximum(step, speed_bound)
    return bool(np.max(dist) / a.spec.subsamples > opts.spacing_ratio * planner.r_min)
