"""The outer search of :func:`~riskopt.trajopt.smoothing.smooth` as a class with explicit state.

:class:`_Search` runs the rounds (stretching and compression or the time-weight descent,
certification, verification) on one :class:`~riskopt.trajopt.smoothing.qp._QP`, counting
every QP solve against the budget; :func:`_relaxed` is the fallback when no QP is solvable.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ...dynamics.models import Model
from ...geometry import Path
from .active_set import _QPSolution
from .allocation import _capped, _Compression, _end_caps, _end_speeds, _pieces, _ramp_bounds, _spread
from .corridor import _corridor_of
from .curve import _constraint_check, _objective_value, _piece_objectives, _polynomial, _trajectory
from .freespace import carve
from .limits import _limit_ratios, _polygon_ratios, _velocity_polygon_ratio, _violation_ratio
from .options import SmoothOptions
from .qp import _QP, _relaxed
from .result import _STATUS_RANK, SmoothObjective, SmoothStatus

logger = logging.getLogger("riskopt.trajopt.smoothing")


@dataclass
class _Entry:
    """One solved allocation of the time-allocation loop."""

    w: float                     # worst sampled limit ratio (<= 1: the limits are met)
    dur: np.ndarray
    cps: np.ndarray
    summary: dict
    per: dict                    # limit ratios per piece
    certified: bool
    feasible: bool
    exact: bool
    state: tuple | None          # the QP's warm-start state after this solve
    qp_status: str
    cost: float                  # what the loop minimises: the duration, or J + rho T


@dataclass(frozen=True)
class _Inputs:
    """The validated arguments of :func:`~riskopt.trajopt.smoothing.smooth`."""

    geo: Path
    model: Model
    corridor: float              # m
    obj: SmoothObjective
    rho: float | None            # time weight, or None: as fast as the limits allow
    vmax: float                  # speed bound, m/s (inf: none)
    amax: float | None           # acceleration bound, m/s² (None: none)
    vs: np.ndarray               # boundary velocities (2,), m/s
    ve: np.ndarray
    iters: int                   # budget of QP solves
    alt: float                   # m
    psi: float                   # yaw, rad
    spacing: float               # node spacing, s
    verify: bool
    opts: SmoothOptions
    keep_out: tuple = ()         # hard zones kept out of the corridor (plan view)
    keep_out_margin: float = 0.0  # m


class _Search:
    """The outer loop of :func:`~riskopt.trajopt.smoothing.smooth`: time allocation, QP solves,
    certification and verification (:mod:`riskopt.trajopt.smoothing`, *Time allocation*,
    *Budget*, *Verification*), from the validated inputs ``inp``.

    Fixed for the call: the inputs (``model``, ``obj``, ``rho``, ``v_bar``, ``amax``, ``vs``,
    ``ve``, ``iters``, ``alt``, ``psi``, ``spacing``, ``verify``, ``opts``), the pieces
    (``prims``, ``segs``, ``corridor_obj``, ``start``, ``end``, ``caps``), the QP ``qp``, and
    ``compress`` / ``infeasible_boundary``.  Mutable, shared by the stages: the counters ``it``
    (QP solves, the budget), ``qp_iters`` (OSQP iterations), ``n_infeasible`` and
    ``budget_hit``, the duration ``floors`` (raised where verify failed) and ``dur_start``
    (where the next search round starts).
    """

    def __init__(self, inp: _Inputs):
        self.model, self.veh, self.obj, self.rho = inp.model, inp.model.vehicle, inp.obj, inp.rho
        self.c, self.amax, self.vs, self.ve = inp.corridor, inp.amax, inp.vs, inp.ve
        self.iters, self.alt, self.psi = inp.iters, inp.alt, inp.psi
        self.spacing, self.verify, self.opts = inp.spacing, inp.verify, inp.opts
        opts, c = inp.opts, inp.corridor
        self.v_bar = v_bar = None if math.isinf(inp.vmax) else inp.vmax
        prims, segs, dur0 = _pieces(inp.geo, inp.model, c, inp.vmax, inp.amax, inp.vs, inp.ve,
                                    inp.alt, inp.psi, opts)
        self.prims, self.segs = prims, segs
        self.margin = 1e-6 * c
        self.carved = carve(segs, prims, inp.keep_out, inp.keep_out_margin, c, self.margin)
        v0n, v1n = _end_speeds(inp.vs, inp.ve)
        self.corridor_obj = _corridor_of(segs, c, self.margin)
        self.start = prims[0].point(0.0)
        self.end = prims[-1].point(prims[-1].length)
        self.caps = _end_caps(segs, inp.vs, inp.ve)
        lower = _ramp_bounds(segs, prims, v0n, v1n, v_bar, opts)
        self.dur_start = _capped(np.maximum(dur0, lower), self.caps)
        self.qp = _QP(segs, inp.obj.order, self.start, self.end, inp.vs, inp.ve, v_bar,
                      inp.amax, width=c, regularization=opts.regularization, options=opts)
        logger.debug("smooth: %d primitives, %d pieces, %d variables, %d rows", len(prims),
                     len(segs), self.qp.nv, self.qp.n_rows)
        self.qp_iters = 0
        self.it = 0                   # QP solves, every one of them (the budget: max_iterations)
        self.n_infeasible = 0
        self.budget_hit = False       # the budget stopped the loop before it was done
        self.floors = lower.copy()    # shortest durations; raised where verify failed
        self.compress = inp.rho is None   # no time weight: compress once the limits are met
        self.infeasible_boundary = v_bar is not None and max(
            _velocity_polygon_ratio(inp.vs, segs[0].heading, opts),
            _velocity_polygon_ratio(inp.ve, segs[-1].heading, opts)) > v_bar * (1 + 1e-12)

    def _cost_of(self, cps: np.ndarray, d: np.ndarray) -> float:
        """What the search minimises: the duration, or ``J + rho T`` with a time weight."""
        if self.rho is None:
            return float(d.sum())
        return _objective_value(cps, d, self.obj.order) + self.rho * float(d.sum())


    def _limits(self, cps: np.ndarray, dur: np.ndarray) -> tuple:
        """The sampled limit ratios of the curve (:func:`_limit_ratios`)."""
        return _limit_ratios(self.model, cps, dur, self.alt, self.psi, self.opts)

    def _entry_of(self, sol: _QPSolution, d: np.ndarray, limits: tuple) -> _Entry:
        """The entry of a solve ``sol`` for durations ``d`` with its ``limits``."""
        worst, _, summary, per = limits
        return _Entry(float(worst.max()), d.copy(), sol.control_points.copy(), summary, per,
                      sol.certified, sol.feasible, sol.exact, self.qp.state(), sol.status,
                      self._cost_of(sol.control_points, d))


    def _search(self, dur: np.ndarray, scale: bool) -> tuple:
        """The stretching / compression loop from ``dur`` (module docstring): ``(best,
        entries meeting the limits, duration when they were first met, or nan)``."""
        best: _Entry | None = None
        feasible: list[_Entry] = []
        comp: _Compression | None = None
        n_full = 0
        first_feasible = math.nan
        scaled = not scale
        local_left = max(1, (self.iters - self.it) // 3)
        while not self.infeasible_boundary:
            # a compression trial is exact but not certified: keep one solve to certify
            if self.it >= self.iters - (1 if comp is not None else 0):
                self.budget_hit = True
                break
            self.it += 1
            sol = None
            if comp is not None:
                # a compression trial: on the best allocation's active set; where that changed
                # too much, the full solve for the first trial of a line search (at most
                # opts.compress_finishes times), else the trial counts as failed
                self.qp.restore(best.state)
                sol = self.qp.solve_active(dur)
                if sol is None and comp.first and n_full < self.opts.compress_finishes:
                    n_full += 1
                    sol = self.qp.solve(dur, finish=False, eps=self.opts.admm_eps)
                    self.qp_iters += sol.iterations
                    sol = self.qp.finish(sol) if sol.ok else None
                    sol = sol if sol is not None and sol.exact else None
                if sol is None:
                    logger.debug("smooth: QP solve %d: duration %.4g s, the active set changed",
                                 self.it, dur.sum())
                    dur = comp.next(False, best.dur, best.cps, best.per)
                    if dur is None:
                        break
                    continue
            if sol is None:
                sol = self.qp.solve(dur, finish=False, eps=self.opts.admm_eps if self.compress else 1e-3)
                self.qp_iters += sol.iterations
                converged = sol.ok and sol.status.startswith("solved")
                if not sol.ok or (self.compress and not sol.certified):
                    # ADMM ran out of iterations: try to finish its point; without a time
                    # weight always: the limit ratios of the ADMM curve can be far off (its
                    # higher derivatives are not converged), the allocation is decided on the
                    # optimum
                    sol = self.qp.finish(sol)
                if self.compress and converged and not sol.exact and self.opts.admm_eps > 1e-3:
                    # the loose ADMM point was too far for the finisher: OSQP to 1e-3 first
                    sol = self.qp.solve(dur, finish=False)
                    self.qp_iters += sol.iterations
                    sol = self.qp.finish(sol)
                if self.compress and sol.ok and not (sol.exact or sol.feasible) and \
                        sol.status.startswith("solved inaccurate"):
                    # OSQP did not converge and the finisher failed: as good as infeasible
                    # (an allocation too aggressive for the QP's bounds, usually)
                    sol.ok = False
            if not sol.ok:
                self.n_infeasible += 1
                logger.debug("smooth: QP solve %d: %s", self.it, sol.status)
                if comp is not None:
                    self.qp.restore(best.state)
                    dur = comp.next(False, best.dur, best.cps, best.per)
                    if dur is None:
                        break
                else:
                    dur = _capped(dur * 1.5, self.caps)
                continue
            if not scaled:
                scaled = True
                sol = self.qp.finish(sol)
                jv = _objective_value(sol.control_points, dur, self.obj.order)
                k2 = 2 * self.obj.order
                lam = ((k2 - 1) * jv / (self.rho * dur.sum())) ** (1.0 / k2) if self.rho > 0 else 10.0
                # keep the QP's speed / acceleration bounds feasible for the scaled curve
                _, vr, ar = _constraint_check(self.corridor_obj, sol.control_points, dur, self.v_bar,
                                              self.amax)
                lam_min = max(vr, math.sqrt(ar), 1e-3)
                lam = float(min(max(lam, lam_min), 10.0))
                logger.debug("smooth: time weight %g: global time scale %.4g", self.rho, lam)
                if abs(lam - 1.0) > 1e-3:
                    dur = _capped(np.maximum(dur * lam, self.floors), self.caps)
                    continue
            limits = self._limits(sol.control_points, dur)
            if not sol.certified and not sol.exact and float(limits[0].max()) <= self.opts.finish_below:
                # close to the limits: the exact optimum decides
                sol = self.qp.finish(sol)
                if sol.exact:
                    limits = self._limits(sol.control_points, dur)
            entry = self._entry_of(sol, dur, limits)
            w, stretch = entry.w, limits[1]
            # a compression trial counts only on the exact optimum
            trusted = comp is None or sol.exact
            improved = (w <= 1.0 and trusted and (best is None or best.w > 1.0 or
                                                  entry.cost < best.cost)) or \
                (w > 1.0 and (best is None or (best.w > 1.0 and w < best.w - 1e-12)))
            if improved:
                best = entry
            if w <= 1.0 and trusted:
                feasible.append(entry)
            logger.debug("smooth: QP solve %d: duration %.4g s, worst limit ratio %.4g%s", self.it,
                         dur.sum(), w, "" if sol.exact else " (ADMM solution)")
            if w <= 1.0 and not self.compress:
                break
            if self.compress and best.w <= 1.0:
                if comp is None:
                    first_feasible = float(dur.sum())
                    comp = _Compression(self.caps, self.floors.copy(),
                                        self.corridor_obj.headings, self.v_bar, self.amax,
                                        self.opts)
                    # a trial whose optimum is far from the last one is not worth a long
                    # finish
                    self.qp.finish_budget = self.opts.trial_finish_steps
                dur = comp.next(improved, best.dur, best.cps, best.per)
                if dur is None:
                    break
                continue
            if local_left > 0:
                # redistribute: stretch the offending pieces, spill over to two neighbours
                local_left -= 1
                f = np.where(stretch > 1.0, stretch * self.opts.stretch_extra, 1.0)
                dur = _capped(dur * np.exp(_spread(np.log(f))), self.caps)
            else:
                # uniform stretch: every limit ratio decays at least like 1/lambda, so this
                # meets them unless the re-solved QP moves the curve
                dur = _capped(dur * (w * 1.01), self.caps)
        return best, feasible, first_feasible


    def _descend(self, best: _Entry, feasible: list[_Entry], start: str) -> tuple[_Entry, str]:
        """With a time weight: L-BFGS steps on the log durations that lower ``J + rho T``
        (the gradient from :meth:`_QP.duration_gradient`), each trial a warm-started QP
        solve accepted when it meets the limits and the Armijo condition."""
        if self.qp.m < 2 or not best.exact or best.w > 1.0:
            return best, ""
        k2 = 2 * self.obj.order - 1
        start_cost = best.cost
        self.qp.restore(best.state)
        grad = self.qp.duration_gradient(best.dur) + self.rho * best.dur
        pairs: list[tuple[np.ndarray, np.ndarray]] = []
        steps = 0
        converged = False
        stop = "the budget ran out"
        while True:
            d = best.dur
            # diagonal Newton scaling: each piece alone, J_j T_j^(1-2k) + rho T_j
            h = k2 * k2 * _piece_objectives(best.cps, d, self.obj.order) + self.rho * d
            p = -grad / np.maximum(h, 1e-300)
            if pairs:
                qv = grad.copy()
                alphas = []
                for s_, y_ in reversed(pairs):
                    r_ = 1.0 / float(y_ @ s_)
                    a_ = r_ * float(s_ @ qv)
                    qv -= a_ * y_
                    alphas.append((a_, r_, s_, y_))
                s_, y_ = pairs[-1]
                zv = float(s_ @ y_) / float(y_ @ y_) * qv
                for a_, r_, s_, y_ in reversed(alphas):
                    zv += s_ * (a_ - r_ * float(y_ @ zv))
                if float(grad @ zv) > 0:
                    p = -zv
            # pieces at their limits (and their neighbours) are not shortened, nor any piece
            # past the fill of its speed and acceleration polygons (the QP's bounds: a trial
            # beyond them is infeasible, and OSQP takes its whole budget to say so)
            tight = np.max(np.stack(list(best.per.values())), axis=0) >= self.opts.compress_target
            tight = _spread(tight.astype(float)) > 0
            p = np.where(tight & (p < 0), 0.0, p)
            qv, qa = _polygon_ratios(best.cps, d, self.corridor_obj.headings, self.v_bar,
                                     self.amax, self.opts)
            room = np.maximum(np.log(np.maximum(qv, 1e-12) / self.opts.compress_target_qp),
                              0.5 * np.log(np.maximum(qa, 1e-12) / self.opts.compress_target_qp))
            p = np.where(p < 0, np.maximum(p, np.minimum(room, 0.0)), p)
            big = float(np.max(np.abs(p), initial=0.0))
            if big <= 1e-12:
                converged = True
                break
            p *= min(1.0, self.opts.descent_step / big)
            beta = 1.0
            accepted = None
            while beta >= self.opts.descent_min_beta:
                if self.it >= self.iters:
                    self.budget_hit = True
                    break
                trial = _capped(np.maximum(d * np.exp(beta * p), self.floors), self.caps)
                s = np.log(trial / d)
                self.it += 1
                self.qp.restore(best.state)
                self.qp.finish_budget = self.opts.trial_finish_steps
                sol = self.qp.solve(trial, max_iter=self.opts.descent_admm_iterations)
                self.qp_iters += sol.iterations
                if sol.ok and sol.exact:
                    e = self._entry_of(sol, trial, self._limits(sol.control_points, trial))
                    if e.w <= 1.0 and e.cost <= best.cost + 1e-4 * float(grad @ s):
                        accepted = e
                        break
                beta *= 0.5
            if accepted is None:
                if not self.budget_hit:
                    stop = "no step met the limits and lowered J + rho T"
                break
            steps += 1
            g_new = self.qp.duration_gradient(accepted.dur) + self.rho * accepted.dur
            yv = g_new - grad
            if float(s @ yv) > 1e-12 * float(np.linalg.norm(s) * np.linalg.norm(yv)):
                pairs = (pairs + [(s, yv)])[-self.opts.descent_memory:]
            gain = (best.cost - accepted.cost) / max(abs(best.cost), 1e-300)
            best, grad = accepted, g_new
            feasible.append(best)
            logger.debug("smooth: descent step %d: J + rho T %.6g (duration %.4g s)", steps,
                         best.cost, best.dur.sum())
            if gain < self.opts.descent_gain:
                converged = True
                break
        note = (f"; time allocation: {steps} descent step(s) on the piece durations, J + rho T "
                f"{100.0 * (1.0 - best.cost / start_cost):.1f} % below {start}"
                f"{'' if converged else f' (stopped: {stop})'}")
        return best, note


    def _certify(self, entry: _Entry) -> _Entry:
        """The entry's QP again, warm from its own solution: the exact finisher; else OSQP
        tightly (feasible within the tightening), else its projection onto the equality
        constraints.  One QP solve (its stages chained)."""
        cps, certified, feasible, exact, qp_status = entry.cps, entry.certified, \
            entry.feasible, entry.exact, entry.qp_status
        dur = entry.dur
        self.qp.finish_budget = 1000
        runs = ((1e-3, 4000, False), (1e-6, 20000, True))
        if entry.qp_status.startswith("solved (exact on the active set"):
            # its own active set first: certified directly, else the finisher from its exact
            # solution
            runs = (("active", 0, False), ("exact", 0, False)) + runs
        sol = None
        for eps_, iters_, polish_ in runs:
            self.qp.restore(entry.state)
            if eps_ == "active":
                sol = self.qp.certify_active(dur)
                if sol is None:
                    continue
            elif eps_ == "exact":
                sol = self.qp.finish_exact(dur)
            else:
                sol = self.qp.solve(dur, eps=eps_, max_iter=iters_, polish=polish_)
            self.qp_iters += sol.iterations
            if sol.certified or (sol.feasible and not feasible) or \
                    (sol.feasible and sol.status.startswith("solved (active set")):
                cps, certified, feasible, exact = sol.control_points, sol.certified, True, \
                    sol.exact
                qp_status = sol.status
            if certified:
                break
        if not feasible and sol is not None and sol.x is not None:
            cps_p = self.qp.project_equalities(dur, sol.x)
            excess = _constraint_check(self.corridor_obj, cps_p, dur, self.v_bar, self.amax)[0]
            if excess <= 0.5 * self.margin:
                cps, feasible, exact = cps_p, True, False
        worst, _, summary, per = self._limits(cps, dur)
        # exact: the returned points are a finisher's working-set solution (the entry's own
        # if no stage replaced them), not an OSQP point or its projection
        return _Entry(float(worst.max()), dur, cps, summary, per, certified, feasible, exact,
                      self.qp.state(), qp_status, self._cost_of(cps, dur))


    def _finalize(self, best: _Entry | None, feasible: list[_Entry], first_feasible: float,
                 note: str) -> tuple[_Entry, SmoothStatus, str]:
        """Certify the result (the best entries, shortest or cheapest first, until one's
        certified optimum meets the limits; each a counted QP solve) and decide its status."""
        if best is None:
            # no QP solve succeeded: relax the speed/acceleration bounds, then the corridor
            cps_r, dur_r, relaxed_note, extra, n_solves = _relaxed(
                self.segs, self.obj.order, self.start, self.end, self.vs, self.ve, self.dur_start,
                self.c, self.opts)
            self.it += n_solves
            self.qp_iters += extra
            worst, _, summary, per = self._limits(cps_r, dur_r)
            why = ("the boundary velocity exceeds the speed bound" if self.infeasible_boundary else
                   f"the QP was infeasible for {self.n_infeasible} allocation(s)")
            return (_Entry(float(worst.max()), dur_r, cps_r, summary, per, False, True, False,
                           None, "relaxed", self._cost_of(cps_r, dur_r)),
                    SmoothStatus.INFEASIBLE,
                    f"no curve meets the corridor, bounds and boundary conditions ({why}); "
                    f"returned {relaxed_note}")
        out = best
        if not best.certified:
            cands = [best] + ([e for e in sorted(feasible, key=lambda e: e.cost)
                               if e is not best][:2] if best.w <= 1.0 else [])
            first = None
            for cand in cands:
                if cand.certified:
                    out = cand
                    break
                if self.it >= self.iters:
                    self.budget_hit = True
                    continue
                self.it += 1
                got = self._certify(cand)
                first = first or got
                if got.w <= 1.0 and got.certified:
                    out = got
                    break
            else:
                out = first or best   # none certified and met the limits: the best's
        corr_ex, v_ratio, a_ratio = _constraint_check(self.corridor_obj, out.cps, out.dur, self.v_bar,
                                                      self.amax)
        if corr_ex > 0.5 * self.margin + 1e-9 or v_ratio > 1 + 1e-6 or a_ratio > 1 + 1e-6:
            return out, SmoothStatus.INACCURATE, (
                f"the QP solution misses its constraints (corridor by {corr_ex:.3g} m, "
                f"speed ratio {v_ratio:.6g}, acceleration ratio {a_ratio:.6g})")
        if out.w > 1.0:
            worst_name = max(out.summary, key=out.summary.get)
            return out, SmoothStatus.LIMITS_VIOLATED, (
                f"the vehicle limits were not met within max_iterations={self.iters} "
                f"(worst: {worst_name} at {out.summary[worst_name]:.4g} of its limit "
                f"with a {self.opts.limit_margin:.0%} margin); returned the least violating result")
        if not out.certified:
            note += ("; QP: exact active-set solution, " +
                     out.qp_status.split("(", 1)[1].rstrip(")")
                     if out.qp_status.startswith("solved (active set") else
                     "; QP optimum to OSQP's tolerance (not certified)")
        if first_feasible > out.dur.sum():
            note = f" (compressed from {first_feasible:.4g} s)" + note
        return out, SmoothStatus.OPTIMAL, f"duration {out.dur.sum():.4g} s{note}"


    def _flown(self, entry: _Entry) -> tuple:
        """The polynomial and trajectory of the entry, with ``verify``: its report (nodes
        made denser, up to twice, while only re-simulation errors fail)."""
        poly_ = _polynomial(entry.cps, entry.dur, self.alt, self.psi)
        sp = self.spacing
        traj_ = _trajectory(self.model, poly_, entry.cps, entry.dur, self.alt, self.psi, sp,
                            entry.per, opts=self.opts)
        report_ = None
        if self.verify:
            report_ = traj_.verify(reset=True)
            for _ in range(2):
                if report_.ok or not all(v.limit.startswith("dynamics.")
                                         for v in report_.violations):
                    break
                sp /= 2
                traj_ = _trajectory(self.model, poly_, entry.cps, entry.dur, self.alt, self.psi,
                                    sp, entry.per, opts=self.opts)
                report_ = traj_.verify(reset=True)
        return poly_, traj_, report_

    def run(self) -> tuple:
        """Search rounds until one's certified result passes (or needs no) verify, then pick
        among the rounds (module docstring of :mod:`riskopt.trajopt.smoothing`, *Verification*):
        ``(entry, status, message, polynomial, trajectory, report)``."""
        # rounds: search, certify, verify; a verify failure raises the floors of the pieces
        # where it failed (and their neighbours) and searches again from there
        rounds: list[tuple] = []      # (entry, status, message, poly, traj, report)
        firsts: list[tuple] = []      # (round, its first entry meeting the sampled limits)
        verify_failures: list[str] = []
        lost_round = False            # a search after a verify failure solved no allocation
        while True:
            self.qp.finish_budget = 400
            first_round = not rounds
            best, feasible, first_feasible = self._search(self.dur_start, scale=self.rho is not None and
                                                    first_round)
            if best is None and not first_round:
                # no QP of this round was solvable (or the budget left none to try): the
                # relaxed fallback would leave the corridor or the bounds, so this round adds
                # nothing to the earlier rounds' results
                lost_round = True
                break
            if feasible:
                firsts.append((len(rounds) + 1, feasible[0]))
            note = ""
            if self.rho is not None and self.rho > 0 and best is not None and best.w <= 1.0:
                best, note = self._descend(best, feasible, "the global time scale's" if first_round
                                     else "the allocation stretched where verify failed")
            entry, status, message = self._finalize(best, feasible, first_feasible, note)
            poly, traj, report = self._flown(entry)
            rounds.append((entry, status, message, poly, traj, report))
            if report is None or report.ok or status is not SmoothStatus.OPTIMAL:
                break
            verify_failures.append(str(report.violations[0]) if report.violations else
                                   str(report))
            if self.it >= self.iters:
                self.budget_hit = True
                break
            # stretch where verify failed: each violation's piece by at least opts.verify_stretch
            # (more for a larger excess), two neighbours on each side less
            b = poly.breakpoints
            lf = np.zeros(len(entry.dur))
            for v in report.violations:
                ratio = _violation_ratio(v, self.veh)
                if math.isfinite(v.time):
                    j = int(np.clip(np.searchsorted(b, v.time, side="right") - 1, 0,
                                    len(entry.dur) - 1))
                    lf[j] = max(lf[j], math.log(self.opts.verify_stretch * max(1.0, ratio) ** 0.5))
                else:
                    lf[:] = np.maximum(lf, math.log(self.opts.verify_stretch))
            spread = _spread(lf)
            self.floors = np.where(spread > 0, np.maximum(self.floors, entry.dur * np.exp(spread)),
                                   self.floors)
            self.dur_start = _capped(np.maximum(entry.dur, self.floors), self.caps)
            logger.debug("smooth: verify failed (%s); %d piece(s) stretched, searching again",
                         verify_failures[-1], int(np.count_nonzero(spread)))

        n_rounds = len(rounds)
        resorts: dict[int, int] = {}  # last-resort results (index in rounds: their search round)

        def standing(i: int) -> tuple:
            return _standing(rounds[i], i < n_rounds, i)


        pick = max(range(len(rounds)), key=standing)
        if self.verify and standing(pick)[0] < _STATUS_RANK[SmoothStatus.OPTIMAL]:
            # no round's result passed verify (the budget ran out, or the last search failed):
            # fly the first allocations that met the sampled limits -- the last round's and the
            # first round's, the cheaper first --, which a smaller budget would have settled on
            tried = [r[0].dur for r in rounds]
            for k, cand in sorted({id(f[1]): f for f in (firsts[:1] + firsts[-1:])}.values(),
                                  key=lambda f: f[1].cost):
                if any(np.array_equal(cand.dur, d) for d in tried):
                    continue
                tried.append(cand.dur)
                out_, status_, message_ = self._finalize(cand, [cand], math.nan, "")
                resorts[len(rounds)] = k
                rounds.append((out_, status_, message_) + self._flown(out_))
                pick = max(range(len(rounds)), key=standing)
                if standing(pick)[0] == _STATUS_RANK[SmoothStatus.OPTIMAL]:
                    break
        entry, status, message, poly, traj, report = rounds[pick]
        if report is not None and not report.ok and status is SmoothStatus.OPTIMAL:
            status = SmoothStatus.LIMITS_VIOLATED
            message = f"verify failed: {report}; {message}"
        if verify_failures:
            message += (f"; verify failed for {len(verify_failures)} allocation(s) (first: "
                        f"{verify_failures[0]}), stretched there and solved again")
        if lost_round:
            message += "; the search after the last verify failure found no solvable QP"
        if pick in resorts:
            message += (f"; no round's allocation passed verify: returned, as a last resort, the "
                        f"first allocation of search round {resorts[pick]} to meet the sampled "
                        f"limits" + ("" if report.ok else
                                     " (it fails verify too, with fewer violated limits)"))
        if self.budget_hit:
            message += f"; the budget of max_iterations={self.iters} QP solves ran out"
        if status is SmoothStatus.OPTIMAL:
            message = f"solved in {self.it} QP solve(s); " + message
        return entry, status, message, poly, traj, report


def _standing(round_: tuple, searched: bool, i: int) -> tuple:
    """How good result ``i`` (``round_``: ``(entry, status, message, polynomial, trajectory,
    report)``) is: its honest status first (``optimal`` only when verify passed too), then a
    passed verify, fewer violated limits, the lower cost among optimal ones, the later round
    among equals (a last resort's, ``searched`` False, below them)."""
    entry_, status_, _, _, _, report_ = round_
    passed = report_ is None or report_.ok
    if status_ is SmoothStatus.OPTIMAL and not passed:
        status_ = SmoothStatus.LIMITS_VIOLATED
    return (_STATUS_RANK[status_], passed,
            -(len(report_.violations) if report_ is not None else 0),
            -entry_.cost if status_.is_optimal else 0.0, searched, i)
