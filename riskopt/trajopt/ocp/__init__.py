r"""The CasADi NLP: trading integrated risk against flight time and energy under vehicle dynamics.

:class:`Planner` transcribes a :class:`~riskopt.problem.Problem` into one nonlinear program per
``(model, nodes, sub-samples, RK4 steps, per)`` and solves it with IPOPT (MUMPS; or, as an
experimental option, FATROP on the same NLP written stage by stage, :mod:`.stagewise`,
``PlannerOptions(solver="fatrop")``, with IPOPT re-solving whenever FATROP fails); weights,
smoothing, scaling and every boundary value are *call-time* data (CasADi parameters and variable
bounds), so sweeps over weights or warm starts never rebuild.  :func:`plan`
(:mod:`riskopt.plan`) is a thin wrapper.  The tuning of the method (continuation, back-offs,
tolerances, multi-start pruning) is a :class:`PlannerOptions` (``options=``).

The package, one concept per module: :mod:`.options` (:class:`PlannerOptions`),
:mod:`.result` (:class:`PlanResult`, :class:`PlanStatus`), :mod:`.transcription` (the RK4
multiple-shooting NLP), :mod:`.risk_model` (the smoothed densities), :mod:`.limits` (time
bound, boundary conditions), :mod:`.seeds`, :mod:`.guesses` (trajectories to NLP grids and
back), :mod:`.homotopy` (:func:`way_round`), :mod:`.multistart` (cold and warm starts, the
:class:`WarmStartPool`), :mod:`.refine` (the exact-risk check), :mod:`.selection` (the answer
and its status) and :mod:`.planner` (:class:`Planner`, :func:`plan`); in altitude and time (zones with
floors and ceilings, moving and growing, with activity windows, hard zones as constraints):
:mod:`.zones3d` (the NLP's terms; the result is checked by the shared
:func:`~riskopt.dynamics.hardzones.hard_zone_check`), :mod:`.classes`
(``PlanResult.homotopy``: round-left / round-right / over / under / wait / ahead / cross),
:mod:`.seeds3d` (over, under, wait and space-time seeds) and :mod:`.risk3d` (the exact risk).

The NLP
-------
Decision variables: states ``x_0 .. x_N`` (``nx`` each), inputs ``u_0 .. u_{N-1}`` held over
each interval (zero-order hold), and the free final time ``T`` (interval ``h = T / N``).

**Dynamics** (multiple shooting): ``x_{k+1} = Phi(x_k, u_k, h)``, ``Phi`` = ``s`` classical RK4
sub-steps of the model (:meth:`~riskopt.dynamics.models.Model.rk4`); for the quadrotor the
quaternion is renormalised after the step (RK4 does not keep ``|q| = 1``; the true flow does,
so this only removes the integrator's norm error).  The whole program is expanded to ``SX``.

**Limits**: input bounds (rotor thrusts, or the point mass's thrust box), the model's path
constraints at every node and at the RK4 sub-step states inside every interval (speed, tilt,
thrust magnitude), body rates as state bounds, the terrain rectangle (``x, y``) and the
altitude band (``z``) on the whole cubic Hermite position curve (:meth:`~riskopt.trajectory.
Trajectory.sample`) through its Bézier control points ``p_k + h v_k / 3`` and ``p_{k+1} - h
v_{k+1} / 3`` (the convex hull holds the curve; sampled points would become linearly dependent
on the node bounds along a side of the box and stall the interior point method).  For the
quadrotor the attitude may turn at most ``0.3`` rad per interval (``|omega| h <= 0.3``): this
keeps two RK4 sub-steps accurate to the :func:`~riskopt.dynamics.verify` tolerance on any
grid, at the price of slower attitude changes on coarse grids (more nodes relax it).  Speed, tilt, body-rate and thrust limits are
backed off by a relative ``1e-3`` (tightened automatically when verification finds an
inter-node violation), the Hermite samples' terrain and band constraints by 1 µm.

**Boundary conditions**: a fixed start (hover, level, yaw 0; or a given velocity with the
attitude free), a fixed goal (hover: zero velocity and body rates, level, yaw free), or a free
exit on the side ``x = x_max`` (position on the side, velocity and attitude free -- the paper's
traversal); a free entry likewise on ``x = x_min``.

**Objective**: ``s (w_risk R + w_time T + w_energy E) + rho sum |Delta u / u_max|²`` with ``s``
the inverse of the starting guess's exact objective (so IPOPT sees values near 1) and ``rho`` a
small input-rate regulariser used only by the point-mass exploration stage of a quadrotor plan
(it keeps the point-mass solution smooth enough to lift; the reported objective never includes
it).  ``E = sum_k P(u_k) h`` (momentum-theory power, :mod:`riskopt.dynamics.energy`).

**Smoothed risk.**  ``R`` integrates the zones' risk density (each zone's own profile) along the
ground track, per distance (``rho |v| dt``) or per time (``rho dt``).  The density is made
smooth for the solver with one continuation parameter ``kappa``: for a zone of radius ``r``,
``delta = kappa r``, each profile's
:meth:`~riskopt.profiles.RiskProfile.smoothed_density` (:mod:`.risk_model` holds no formula):

- ``d~ = sqrt(|x - p|² + delta²)`` replaces the distance (smooth at the centre),
- ``linear``: ``w softplus_delta(r - d~)`` with ``softplus_delta(z) = delta log(1 + e^{z/delta})``
  replaces ``w max(0, r - d)``;
- ``uniform``: ``w sigma((r - d~) / delta)`` (a logistic step);
- ``quadratic``: ``w softplus_delta(r - d~) (r + d~) / r``;
- ``gaussian``: ``w exp(-d~² / (2 sigma²))`` times the logistic step at ``r``;
- polygon zones (uniform): the product of logistic steps across the edges of each convex piece
  (``delta = kappa`` times twice the area over the perimeter).

Every smoothed density converges to the exact one as ``kappa -> 0``.  Continuation solves with
``kappa = 0.1, 0.025`` (exploration) and ``0.005`` (final), each warm started from the previous;
``per="distance"`` uses ``sqrt(|v|² + (1 cm/s)²)`` for the speed.

**Quadrature that cannot step over a zone.**  ``R`` is the midpoint rule on ``M`` points of the
Hermite position curve per interval.  ``M`` is chosen so that consecutive samples are at most a
quarter of the smallest zone size apart at the vehicle's top speed over the expected interval
(``M = ceil(4 v_max T_est / (N r_min))``); after each solve the samples' actual spacing is
checked against half the smallest size, and the NLP's estimate of ``R`` is compared with the
exact risk of the trajectory (:meth:`~riskopt.dynamics.Trajectory.exposure`, closed forms on a
1 cm polyline of the same Hermite curve).  If they differ by more than 2 % (and by more than
``1e-3 w r²`` of the largest zone -- for zero-risk paths the estimate is the softplus tail --
and enough to move the objective by 0.1 %, or the budget by 2 %), the NLP is refined; if the
samples' spacing is violated, ``M`` is doubled (a rebuild).  The estimate and the exact risk
are both split by zone kind, and each part that differs is refined its own way:

- the smooth densities' (``linear``, ``quadratic`` circles): ``kappa`` is halved and the NLP
  re-solved warm (no rebuild);
- the step densities' (``uniform`` and ``gaussian`` circles, polygon zones): ``M`` is doubled instead (up to a
  cap, then ``kappa`` is halved).  There the midpoint rule errs by up to a sample spacing at
  each boundary crossing, much more than the smoothing (``delta = 0.005 r``), and a sharper
  step only lets the solver place samples between the zone's boundary and the true crossing
  (a budget solve on a uniform zone then flew 3.63 s where 3.29 s meets the budget);

both when both differ (when only the whole does, the part farther out of its tolerance).
A ``risk_budget`` solve whose exact risk breaks the budget is always refined, even
when the estimate is within those tolerances, with the NLP's budget tightened by 1.2 times the
gap (the smoothed risk met its bound, the exact one did not: the solution is not admissible).
A verification failure re-solves with a larger back-off (limits between nodes) or twice the
RK4 sub-steps (dynamics).  At most three refinements; the reported risk is always the exact
one, and ``budget_met`` is decided on it (relative tolerance ``1e-6`` plus ``1e-9 w r²``,
:meth:`Planner.budget_excess`).

Seeds and multi-start
---------------------
``seeds="auto"``: the straight line; the best rectilinear line (Theorem 4's ``best_ray`` for a
free exit, Corollary 3's ``best_crossing`` for free entry and exit); Algorithm 2
(``bug_path``) both ways round in both modes (paper arcs, boundary following); and the safest
path.  Seeds whose cheap estimate (length at 70 % of top speed, exact exposure of the path)
is more than 2.5 times the best are dropped before smoothing (the best three, the straight
line and the rectilinear line are always kept: long boundary-following detours are dominated by
the safest path, while the NLP often slides a straight seed into the gaps between zones).  Each is smoothed into a
trajectory of the vehicle (:func:`~riskopt.trajopt.smoothing.smooth`, corridor = the seeds'
clearance from the zones; paths longer than twice ``|ST|``, or a failing smoother, get a fast
rest-to-rest flat seed instead), which is feasible by itself: its exact objective is evaluated,
and seeds that go round the zones the same way are merged (the way round is the winding number
about every zone centre of the seed closed by the reference line, :func:`way_round`).  The distinct seeds are solved (in parallel with an ``executor``); for a
quadrotor the exploration runs on the point mass of the same vehicle with at most 40 nodes
(cheap, and the homotopy class is what matters), and the best exploration solutions are lifted
to the quadrotor by differential flatness and polished at the full ``N``.

The best *verified* solution wins; it is never worse than the best seed, because a seed that
is better (or every solve failing) makes the seed itself the answer (status ``FALLBACK``).

Statuses (:class:`PlanStatus`)
------------------------------
=====================  ==============================================================================
``optimal``            IPOPT converged, the trajectory is verified, the NLP's risk estimate matches
                       the exact risk, and it is the best of a multi-start in which every distinct
                       seed converged (the best local optimum found; not a global certificate)
``locally-optimal``    IPOPT converged and the trajectory is verified (single start, or some seeds
                       failed, or the estimate still differs after refinement)
``suboptimal``         IPOPT stopped early (acceptable level, iteration limit) at a verified
                       trajectory that beats every seed
``budget-exceeded``    ``risk_budget`` solve whose exact risk is above the budget
``fallback``           the best seed is returned (IPOPT failed everywhere, or nothing beat it;
                       a warm re-solve that converges back to its warm start within a relative
                       ``1e-6`` keeps IPOPT's status and returns the warm start's trajectory; one
                       whose converged point is worse than its warm start by less than the
                       smoothed risk's resolution, a relative ``1e-3`` of the objective, returns
                       the warm start as ``locally-optimal`` and says so in its message)
``failed``             no verified trajectory at all (even the seeds fail :func:`verify`); the
                       result holds the best attempt and its report says why
=====================  ==============================================================================

Cost and limitations
--------------------
- Derivatives are structured (:mod:`riskopt.trajopt.ocp._structured`): the Lagrangian Hessian and
  constraint Jacobian are assembled from per-interval kernels, compiled to C with the system's
  compiler on first use and cached on disk (``RISKOPT_CACHE_DIR``; the first quadrotor plan
  with a new vehicle compiles for about 6 s, later ones load in milliseconds).  A quadrotor
  NLP with ``N = 100`` then builds in about a second and costs about 13 ms per IPOPT
  iteration on one core, most of it MUMPS; without a compiler (``RISKOPT_COMPILE=0``) the same
  kernels run on CasADi's virtual machine at about 25 ms per iteration.
- The polish of a lifted exploration solution starts IPOPT at ``mu = 1e-3`` (the guess is
  near the optimum), falling back to the default barrier if that fails: 100-300 iterations.
  ``examples/benchmarks/bench_nlp.py`` measures both models.
- The attitude may turn at most 0.3 rad per interval, which on coarse grids is below the
  vehicle's body-rate limits (slower attitude changes than it could fly; more nodes relax it).
- Only multiple shooting is implemented (no direct collocation yet).
- FATROP (``PlannerOptions(solver="fatrop")``) is not faster here: its casadi interface
  differentiates the stage-wise program itself (about 0.25 s per Hessian at ``N = 100`` on
  CasADi's virtual machine, against the compiled structured kernels' few milliseconds), and
  FATROP 1.1.8 as shipped with casadi 3.8 stalled inside its second iteration on
  ``paper-fig1-single`` (N = 10) and ``paper-fig10-overlap`` (N = 100) and ran 926 iterations
  without converging on a one-zone hop (N = 12) that IPOPT solves in 192 (``bench_nlp.py``
  stops each FATROP solve after 30 s); IPOPT stays the default.
  ``SolverStats.solver`` names the solver that produced an answer.
- Polygon zones enter the smoothed risk as products of logistic steps over convex pieces
  (Delaunay triangles for non-convex polygons); the reported risk is exact as always.

Examples
--------
>>> from riskopt.problem import Problem
>>> p = Problem("hop", [], start=[0, 0], goal=[10, 0], vehicle="rpg-quad", altitude=5)
>>> res = Planner(p, model="point-mass", nodes=10).solve()
>>> res.status.value, res.report.ok, round(res.risk, 6)
('optimal', True, 0.0)
>>> bool(res.time < 2.0)
True
"""

from __future__ import annotations

from .homotopy import way_round
from .limits import minimum_time_bound
from .multistart import WarmStartPool, start_objective
from .options import PlannerOptions
from .planner import Planner, plan
from .result import Candidate, PlanResult, PlanStatus, SolverStats, Transcription
from .seeds import SEED_NAMES

__all__ = [
    "Transcription",
    "PlanStatus",
    "SolverStats",
    "Candidate",
    "PlanResult",
    "PlannerOptions",
    "Planner",
    "plan",
    "way_round",
    "minimum_time_bound",
    "SEED_NAMES",
    "WarmStartPool",
    "start_objective",
]
