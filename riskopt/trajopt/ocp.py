r"""The CasADi NLP: trading integrated risk against flight time and energy under vehicle dynamics.

:class:`Planner` transcribes a :class:`~riskopt.problem.Problem` into one nonlinear program per
``(model, nodes, sub-samples, RK4 steps, per)`` and solves it with IPOPT (MUMPS); weights,
smoothing, scaling and every boundary value are *call-time* data (CasADi parameters and variable
bounds), so sweeps over weights or warm starts never rebuild.  :func:`plan`
(:mod:`riskopt.plan`) is a thin wrapper.

The NLP
-------
Decision variables: states ``x_0 .. x_N`` (``nx`` each), inputs ``u_0 .. u_{N-1}`` held over
each interval (zero-order hold), and the free final time ``T`` (interval ``h = T / N``).

**Dynamics** (multiple shooting): ``x_{k+1} = Phi(x_k, u_k, h)``, ``Phi`` = ``s`` classical RK4
sub-steps of the model (:meth:`~riskopt.trajopt.models.Model.rk4`); for the quadrotor the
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
keeps two RK4 sub-steps accurate to the :func:`~riskopt.trajectory.verify` tolerance on any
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
it).  ``E = sum_k P(u_k) h`` (momentum-theory power, :mod:`riskopt.trajopt.energy`).

**Smoothed risk.**  ``R`` integrates the zones' risk density (each zone's own profile) along the
ground track, per distance (``rho |v| dt``) or per time (``rho dt``).  The density is made
smooth for the solver with one continuation parameter ``kappa``: for a zone of radius ``r``,
``delta = kappa r``,

- ``d~ = sqrt(|x - p|² + delta²)`` replaces the distance (smooth at the centre),
- ``linear``: ``w softplus_delta(r - d~)`` with ``softplus_delta(z) = delta log(1 + e^{z/delta})``
  replaces ``w max(0, r - d)``;
- ``uniform``: ``w sigma((r - d~) / delta)`` (a logistic step);
- ``quadratic``: ``w softplus_delta(r - d~) (r + d~) / r``;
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
exact risk of the trajectory (:meth:`~riskopt.trajectory.Trajectory.exposure`, closed forms on a
1 cm polyline of the same Hermite curve).  If they differ by more than 2 % (and by more than
``1e-3 w r²`` of the largest zone -- for zero-risk paths the estimate is the softplus tail --
and enough to move the objective by 0.1 %, or the budget by 2 %), the NLP is refined; if the
samples' spacing is violated, ``M`` is doubled (a rebuild).  The estimate and the exact risk
are both split by zone kind, and each part that differs is refined its own way:

- the smooth densities' (``linear``, ``quadratic`` circles): ``kappa`` is halved and the NLP
  re-solved warm (no rebuild);
- the step densities' (``uniform`` circles, polygon zones): ``M`` is doubled instead (up to a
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
- Derivatives are structured (:mod:`riskopt.trajopt._structured`): the Lagrangian Hessian and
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

import hashlib
import logging
import math
import threading
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._validation import Choice, as_float, nonnegative, positive
from ..errors import (
    InfeasibleProblemError,
    RiskoptTypeError,
    UnknownNameError,
    ValidationError,
)
from ..exposure import Per
from ..problem import FreeSide, Objective, Problem
from ..zones import PROFILE_CODES, Profile
from .models import Model, ModelKind, make_model
from .vehicles import Vehicle
from .vehicles import vehicle as _vehicle

__all__ = [
    "Transcription",
    "PlanStatus",
    "SolverStats",
    "Candidate",
    "PlanResult",
    "Planner",
    "plan",
    "way_round",
    "minimum_time_bound",
    "SEED_NAMES",
]

logger = logging.getLogger(__name__)

SEED_NAMES = ("straight", "rectilinear", "bug-paper-cw", "bug-paper-ccw", "bug-boundary-cw",
              "bug-boundary-ccw", "safest")
"""Names of the automatic seeds, in the order they are generated."""

# parameter vector layout
_P_WR, _P_WT, _P_WE, _P_JS, _P_KAPPA, _P_REG, _P_EPSV, _P_YAW = range(8)
_NP = 8

_LINEAR = PROFILE_CODES[Profile.LINEAR]
_UNIFORM = PROFILE_CODES[Profile.UNIFORM]      # a step at the boundary, like polygon zones
_QUADRATIC = PROFILE_CODES[Profile.QUADRATIC]

_EXPLORE_KAPPAS = (0.1, 0.025)
_FINAL_KAPPA = 0.005
_EXPLORE_MAX_NODES = 40
_YAW_REG = 1e-5          # weight of the mean squared yaw rate (over its limit) in the quadrotor NLP
_LIFT_REG = 1e-1          # input-rate regulariser of the point-mass exploration of a quadrotor
_EPS_SPEED = 0.01         # m/s, smoothing of |v| in per-distance risk
_ROTATION = 0.3           # rad: largest attitude rotation per interval of the quadrotor NLP
_BACKOFF = 1e-3           # relative back-off of speed, tilt, body-rate and thrust limits
_BACKOFF_QUAD = 5e-3      # the quadrotor's states move more between nodes
_MARGIN = 1e-6            # m, margin of the Hermite samples on the terrain and altitude band
_MISMATCH_REL = 0.02
_MISMATCH_ABS = 1e-3      # times the largest w r² (zero-risk solutions: the softplus tail)
_MAX_REFINEMENTS = 3
_KEEP_RATIO = 1.02        # exploration solutions within 2 % of the best are polished
_KEEP_MAX = 2
_SEED_PRUNE = 2.5         # automatic seeds estimated worse than this times the best are dropped
_SEED_KEEP = 3            # ... but the best three are always kept
_SMOOTH_MAX_LENGTH = 2.0  # paths longer than this times |ST| get the fast flat seed
_EXPLORE_MAX_M = 8
_SAME_POINT = 1e-6        # relative objective gap under which a warm re-solve returned to its start
_RESOLUTION = 1e-3        # relative objective error the smoothed risk may leave (see _mismatch)
_POLISH_MU = 1e-3         # IPOPT's initial barrier parameter for the polish of a lifted guess
_WARM_MU = 1e-6          # ... and of a primal-dual warm start (24/22/30 iterations on companion-14
                          # against 47/31/29 at 1e-5, quadrotor N = 100)

_CASADI_KEYS = {"expand", "print_time", "jit", "compiler", "jit_options", "error_on_fail",
                "verbose", "record_time", "bound_consistency", "calc_lam_x", "calc_lam_p",
                "calc_f", "calc_g", "calc_multipliers", "iteration_callback",
                "iteration_callback_step", "warn_initial_bounds", "eval_errors_fatal"}


class Transcription(Choice):
    """How the optimal-control problem becomes an NLP.

    ``multiple-shooting``: RK4 multiple shooting (the only one implemented so far).
    """

    MULTIPLE_SHOOTING = "multiple-shooting"


class PlanStatus(Choice):
    """Outcome of :meth:`Planner.solve` (see the module docstring)."""

    OPTIMAL = "optimal"
    LOCALLY_OPTIMAL = "locally-optimal"
    SUBOPTIMAL = "suboptimal"
    BUDGET_EXCEEDED = "budget-exceeded"
    FALLBACK = "fallback"
    FAILED = "failed"


def _casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a dependency
        from ..errors import MissingDependencyError

        raise MissingDependencyError("casadi", "the trajectory NLP") from exc
    return casadi


# ================================================================================ results


@dataclass(frozen=True)
class SolverStats:
    """Solver statistics of a plan.

    Attributes
    ----------
    iterations : int
        IPOPT iterations over every solve of the plan (seeds, continuation, refinement).
    solve_time : float
        Wall time inside IPOPT, s.
    build_time : float
        Wall time building NLPs (symbolic expansion, derivatives), s; 0 when every NLP came
        from the planner's cache.
    seed_time : float
        Wall time making and evaluating the seeds, s.
    wall_time : float
        Wall time of the whole call, s.
    solves : int
        Number of IPOPT calls.
    return_status : str
        IPOPT's return status of the winning trajectory's last solve (``"seed"`` for a
        fallback).
    refinements : int
        Re-solves forced by the 2 % risk check, the sample spacing or verification.
    """

    iterations: int = 0
    solve_time: float = 0.0
    build_time: float = 0.0
    seed_time: float = 0.0
    wall_time: float = 0.0
    solves: int = 0
    return_status: str = ""
    refinements: int = 0


@dataclass(frozen=True, eq=False)
class Candidate:
    """One local solution (or seed) considered by a plan.

    Attributes
    ----------
    seed : str
        The seed it started from.
    way_round : tuple of (int, int)
        ``(zone index, winding number)`` for every zone the trajectory winds round relative to
        the reference line (:func:`way_round`); ``()`` for the reference line's class.
    model : str
        ``"quadrotor"`` or ``"point-mass"`` (exploration solutions of a quadrotor plan are
        point-mass trajectories).
    stage : str
        ``"seed"``, ``"explore"`` or ``"final"``.
    ipopt_status : str
        IPOPT's return status (``"seed"`` for a seed).
    success : bool
        IPOPT converged (True for a seed).
    objective, risk, time, energy : float
        Exact values of the trajectory (risk from
        :meth:`~riskopt.trajectory.Trajectory.exposure`), under the plan's weights.
    iterations : int
    solve_time : float, s
    feasible : bool or None
        Whether :func:`~riskopt.trajectory.verify` passed (None: not checked).
    trajectory : Trajectory
    """

    seed: str
    way_round: tuple
    model: str
    stage: str
    ipopt_status: str
    success: bool
    objective: float
    risk: float
    time: float
    energy: float
    iterations: int = 0
    solve_time: float = 0.0
    feasible: bool | None = None
    trajectory: Any = field(default=None, repr=False)


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Result of :meth:`Planner.solve` / :func:`plan`.

    Attributes
    ----------
    trajectory : Trajectory
        The winning trajectory (verified, unless ``status`` is ``failed``).
    status : PlanStatus
    risk : float
        EXACT integrated risk of ``trajectory`` (metric ``profile``: each zone's own density,
        ``per`` distance (m² for linear zones) or time).
    time : float
        Flight time, s.
    energy : float
        Electrical energy, J.
    length : float
        Ground-track length, m.
    objective : float
        ``w_risk risk + w_time time + w_energy energy`` (exact; for a ``risk_budget`` solve,
        ``w_time time + w_energy energy``).
    weights : Objective
        The weights used (with ``per``).
    seed : str
        Name of the seed the winner came from.
    way_round : tuple
        The winner's homotopy class (:func:`way_round`).
    candidates : tuple of Candidate
        Every seed and local solution considered.
    stats : SolverStats
    report : FeasibilityReport
        :func:`~riskopt.trajectory.verify` of ``trajectory`` (terrain and altitude band
        included; per-interval re-simulation for the quadrotor).
    risk_estimate : float
        The NLP's smoothed estimate of the risk (NaN for a fallback).
    risk_budget : float or None
    budget_met : bool or None
        Whether the exact risk meets ``risk_budget`` (within :meth:`Planner.budget_excess`'s
        tolerance).
    nodes : int
    message : str

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> p = Problem("hop", [], start=[0, 0], goal=[5, 0], altitude=5)
    >>> res = Planner(p, model="point-mass", nodes=10).solve()
    >>> res.iterations == res.stats.iterations, res.trajectory.duration == res.time
    (True, True)
    """

    trajectory: Any
    status: PlanStatus
    risk: float
    time: float
    energy: float
    length: float
    objective: float
    weights: Objective
    seed: str
    way_round: tuple
    candidates: tuple
    stats: SolverStats
    report: Any
    risk_estimate: float = math.nan
    risk_budget: float | None = None
    budget_met: bool | None = None
    nodes: int = 0
    message: str = ""
    _warm: Any = field(default=None, repr=False, compare=False)

    @property
    def iterations(self) -> int:
        """IPOPT iterations of the whole plan (``stats.iterations``)."""
        return self.stats.iterations

    @property
    def solve_time(self) -> float:
        """Wall time inside IPOPT, s (``stats.solve_time``)."""
        return self.stats.solve_time

    @property
    def build_time(self) -> float:
        """Wall time building NLPs, s (``stats.build_time``)."""
        return self.stats.build_time

    def __repr__(self) -> str:
        return (f"PlanResult(status='{self.status.value}', risk={self.risk:.6g}, "
                f"time={self.time:.6g} s, energy={self.energy:.6g} J, "
                f"objective={self.objective:.6g}, seed={self.seed!r})")


# ================================================================================ the NLP


@dataclass(frozen=True)
class _Spec:
    """Everything that fixes the NLP's structure (hashable; one compiled NLP per spec)."""

    kind: str
    vehicle: Vehicle
    nodes: int
    steps: int
    subsamples: int
    circles: tuple            # ((cx, cy, r, w, code), ...)
    polygons: tuple           # ((w, size, ((nx, ny, b), ...)), ...) convex pieces
    terrain: tuple | None     # (x_min, x_max, y_min, y_max)
    per: str
    free_q0: bool


@dataclass(frozen=True)
class _Raw:
    """One IPOPT solve."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    status: str
    success: bool
    iterations: int
    time: float
    build_time: float = 0.0      # of the warm-start solver, when this solve created it


def _density(ca, spec: _Spec, px, py, kappa) -> tuple:
    """Smoothed risk density at (px, py) (SX scalars), split by zone kind:
    ``(step, smooth)`` -- the step densities (uniform circles, polygons) and the smooth ones
    (linear and quadratic circles), whose estimates are refined differently (see
    :meth:`Planner._refine`)."""
    step, smooth = 0, 0
    if spec.circles:
        arr = np.array(spec.circles, dtype=float)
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
    for w, size, edges in spec.polygons:
        e = np.array(edges, dtype=float)
        delta = kappa * size
        s = (ca.DM(e[:, 2]) - (ca.DM(e[:, 0]) * px + ca.DM(e[:, 1]) * py)) / delta
        # product of logistic steps = exp(-sum softplus(-s))
        soft = ca.fmax(-s, 0) + ca.log1p(ca.exp(-ca.fabs(s)))
        step = step + w * ca.exp(-ca.sum1(soft))
    return step, smooth


def _hermite_w(tau: float) -> tuple[float, float, float, float]:
    t2, t3 = tau * tau, tau ** 3
    return 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2


class _NLP:
    """A built NLP: IPOPT solver(s), variable and constraint layout, bounds assembly."""

    def __init__(self, spec: _Spec, options: Mapping[str, Any]):
        ca = _casadi()
        t0 = _time.perf_counter()
        self.spec = spec
        self.options = dict(options)
        model = make_model(spec.kind, spec.vehicle)
        self.model = model
        nx, nu, N = model.nx, model.nu, spec.nodes
        self.nx, self.nu, self.N = nx, nu, N
        quad = model.kind is ModelKind.QUADROTOR
        self.quad = quad

        x = ca.SX.sym("x", nx)
        x1 = ca.SX.sym("x1", nx)
        u = ca.SX.sym("u", nu)
        h = ca.SX.sym("h")
        p = ca.SX.sym("p", _NP)
        pcs = model.path_constraints(x1, u)
        self.path_names = tuple(c.name for c in pcs)
        self.path_lower = np.array([c.lower for c in pcs], dtype=float)
        self.path_upper = np.array([c.upper for c in pcs], dtype=float)
        f_path = ca.Function("path", [x1, u], [ca.vertcat(*[c.expr for c in pcs])])
        # state-only path constraints also hold at the RK4 sub-step states inside each interval
        state_only = [i for i, c in enumerate(pcs) if not ca.depends_on(c.expr, u)]
        self.mid_index = tuple(state_only)
        xi = x
        mids = []
        for j in range(spec.steps):
            xi = model.rk4(xi, u, h / spec.steps, steps=1)
            if j < spec.steps - 1 and state_only:
                cm = model.path_constraints(xi, u)
                mids.extend(cm[i].expr for i in state_only)
        xn = xi
        if quad:
            q = xn[6:10]
            xn = ca.vertcat(xn[0:6], q / ca.sqrt(ca.sumsqr(q)), xn[10:13])
        self.n_mid_per = len(mids)
        f_step = ca.Function("step", [x, u, h], [xn, ca.vertcat(*mids) if mids else ca.SX(0, 1)])

        # risk of one interval: midpoint rule on the Hermite curve
        M = spec.subsamples
        p0, v0, pe, ve = x[0:2], x[3:5], x1[0:2], x1[3:5]
        risk_step, risk_smooth = 0, 0
        for j in range(M):
            tau = (j + 0.5) / M
            a00, a10, a01, a11 = _hermite_w(tau)
            pos = a00 * p0 + a10 * h * v0 + a01 * pe + a11 * h * ve
            rho_step, rho_smooth = _density(ca, spec, pos[0], pos[1], p[_P_KAPPA])
            if spec.per == Per.DISTANCE.value:
                d00 = 6 * tau * tau - 6 * tau
                d10 = 3 * tau * tau - 4 * tau + 1
                d11 = 3 * tau * tau - 2 * tau
                hv = d00 * (p0 - pe) + h * (d10 * v0 + d11 * ve)      # h * velocity
                weight = ca.sqrt(ca.sumsqr(hv) + (h * p[_P_EPSV]) ** 2)
            else:
                weight = h
            risk_step = risk_step + rho_step * weight
            risk_smooth = risk_smooth + rho_smooth * weight
        f_risk = ca.Function("risk", [x, x1, h, p], [(risk_step + risk_smooth) / M])
        # the same two parts apart, for the estimate only (the refinement treats them apart)
        f_risk_split = ca.Function("risk_split", [x, x1, h, p],
                                   [ca.vertcat(risk_step, risk_smooth) / M])

        # Hermite interior points for terrain / altitude
        coords = (0, 1, 2) if spec.terrain is not None else (2,)
        self.herm_coords = coords
        # inner Bezier control points of the cubic Hermite curve: inside the box they keep the
        # whole curve inside (convex hull), and unlike samples of the curve they stay linearly
        # independent of the node bounds when the flight runs along a side of the box
        ctrl = (x[0:3] + h * x[3:6] / 3, x1[0:3] - h * x1[3:6] / 3)
        pts = [pc[c] for pc in ctrl for c in coords]
        f_herm = ca.Function("herm", [x, x1, h], [ca.vertcat(*pts)])
        f_power = ca.Function("power", [u], [model.power(u)])

        X = ca.MX.sym("X", nx, N + 1)
        U = ca.MX.sym("U", nu, N)
        T = ca.MX.sym("T")
        P = ca.MX.sym("p", _NP)
        hh = T / N
        Xa, Xb = X[:, 0:N], X[:, 1:N + 1]
        xnext, mid = f_step.map(N)(Xa, U, hh)
        dyn = xnext - Xb
        path = f_path.map(N)(Xb, U)
        herm = f_herm.map(N)(Xa, Xb, hh)
        # the risk accumulates in variables C_k (C_0 = 0, C_{k+1} = C_k + r_k): a dense risk
        # row in the constraints would make every Jacobian column share a row (no colouring)
        C = ca.MX.sym("C", N + 1)
        rows = f_risk.map(N)(Xa, Xb, hh, P)
        R = C[N]
        E = ca.sum2(f_power.map(N)(U)) * hh
        u_scale = np.asarray(model.input_bounds()[1], dtype=float)
        u_scale = np.where(np.abs(u_scale) > 0, np.abs(u_scale), 1.0)
        dU = (U[:, 1:] - U[:, :-1]) / ca.DM(u_scale) if N > 1 else ca.MX.zeros(nu, 1)
        J = P[_P_JS] * (P[_P_WR] * R + P[_P_WT] * T + P[_P_WE] * E) + P[_P_REG] * ca.sumsqr(dU)
        if quad:   # yaw is a free direction of every objective: pick the profile of least rate
            J = J + P[_P_YAW] * ca.sumsqr(X[12, :]) / (N * model.vehicle.max_body_rate_z ** 2)
        g = [ca.vec(dyn), ca.vec(path), ca.vec(mid), ca.vec(herm)]
        if quad:   # rotation per interval |omega| h (resolution of the grid), nodes 1..N
            g.append(ca.vec(X[10:13, 1:N + 1] * T) / N)
        g.append(C[1:N + 1] - C[0:N] - rows.T)
        if spec.free_q0 and quad:
            g.append(ca.sumsqr(X[6:10, 0]))
        wvec = ca.vertcat(ca.vec(X), ca.vec(U), T, C)
        G = ca.vertcat(*g)
        self.n_w = wvec.shape[0]
        self.n_g = G.shape[0]
        self.n_dyn = nx * N
        self.n_path = len(pcs) * N
        self.n_mid = self.n_mid_per * N
        self.n_herm = 2 * len(coords) * N
        self.n_rot = 3 * N if quad else 0
        self.i_T = nx * (N + 1) + nu * N
        self.i_C = self.i_T + 1
        self._nlp = {"x": wvec, "p": P, "f": J, "g": G}
        opts = dict(self.options)
        self.structured = bool(opts.pop("riskopt.structured", True))
        if self.structured:
            # per-interval kernels (compiled when a C compiler is available) instead of
            # CasADi's derivatives of the whole expanded program: same matrices, much cheaper
            from . import _structured

            tag = "ms_" + hashlib.sha256(repr((spec.kind, spec.vehicle, spec.steps,
                                               coords)).encode()).hexdigest()[:12]
            hess, jac = _structured.build_derivatives(
                quad=quad, N=N, nx=nx, nu=nu, steps_fn=f_step, path_fn=f_path,
                herm_fn=f_herm, power_fn=f_power, risk_fn=f_risk, n_path=len(pcs),
                n_mid=self.n_mid_per, n_herm=2 * len(coords), n_w=self.n_w, n_g=self.n_g,
                i_T=self.i_T, i_C=self.i_C, free_q0=bool(spec.free_q0 and quad),
                p_idx={"reg": _P_REG, "yaw": _P_YAW, "js": _P_JS, "we": _P_WE},
                yaw_scale=N * model.vehicle.max_body_rate_z ** 2 if quad else 1.0,
                u_scale=u_scale, n_p=_NP, compile_tag=tag)
            fG = ca.Function("g", [wvec, P], [G])
            Wj = ca.MX.sym("x", self.n_w)
            Pj = ca.MX.sym("p", _NP)
            opts["hess_lag"] = hess
            opts["jac_g"] = ca.Function("nlp_jac_g", [Wj, Pj], [fG(Wj, Pj), jac(Wj, Pj)],
                                        ["x", "p"], ["g", "jac_g_x"])
        self.solver = ca.nlpsol("riskopt_nlp", "ipopt", self._nlp, opts)
        self._warm_solver = None
        self._polish_solver = None
        split = ca.sum2(f_risk_split.map(N)(Xa, Xb, hh, P))
        self.parts = ca.Function("parts", [wvec, P], [split[0], split[1], E, T]).expand()
        self.rows = ca.Function("rows", [wvec, P], [rows]).expand()
        self.build_time = _time.perf_counter() - t0
        logger.debug("built NLP %s (N=%d, steps=%d, M=%d): %d variables, %d constraints, %.2f s",
                     spec.kind, N, spec.steps, M, self.n_w, self.n_g, self.build_time)

    # -- solvers -------------------------------------------------------------------------
    def warm_solver(self):
        """IPOPT with ``warm_start_init_point`` (primal-dual warm start), sharing derivatives."""
        with _CASADI_LOCK:
            if self._warm_solver is None:
                self._warm_solver = self._derived(
                    "riskopt_nlp_warm", {"ipopt.warm_start_init_point": "yes",
                                         "ipopt.mu_init": _WARM_MU,
                                         "ipopt.warm_start_bound_push": 1e-6,
                                         "ipopt.warm_start_slack_bound_push": 1e-6,
                                         "ipopt.warm_start_mult_bound_push": 1e-6})
            return self._warm_solver

    def polish_solver(self):
        """IPOPT started at a small barrier parameter, for a guess already near the optimum
        (the lift of a converged exploration): fewer iterations than from ``mu = 0.1``."""
        with _CASADI_LOCK:
            if self._polish_solver is None:
                self._polish_solver = self._derived("riskopt_nlp_polish",
                                                    {"ipopt.mu_init": _POLISH_MU})
            return self._polish_solver

    def _derived(self, name: str, defaults: Mapping[str, Any]):
        """Another IPOPT instance on the same NLP and derivative functions (no rebuild), with
        ``defaults`` for options the user did not set."""
        ca = _casadi()
        t0 = _time.perf_counter()
        opts = dict(self.options)
        opts.pop("expand", None)
        opts.pop("riskopt.structured", None)
        for key, val in defaults.items():
            opts.setdefault(key, val)
        for key, fname in (("hess_lag", "nlp_hess_l"), ("jac_g", "nlp_jac_g"),
                           ("grad_f", "nlp_grad_f")):
            try:
                opts[key] = self.solver.get_function(fname)
            except RuntimeError:  # pragma: no cover - older casadi
                pass
        solver = ca.nlpsol(name, "ipopt", self.solver.oracle(), opts)
        self.build_time += _time.perf_counter() - t0
        return solver

    # -- layout ----------------------------------------------------------------------------
    def pack(self, X: np.ndarray, U: np.ndarray, T: float) -> np.ndarray:
        """The variable vector (the cumulative risk is filled in by :meth:`solve`)."""
        return np.concatenate([np.asarray(X, float).ravel(), np.asarray(U, float).ravel(),
                               [float(T)], np.zeros(self.N + 1)])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        nx, nu, N = self.nx, self.nu, self.N
        X = w[: nx * (N + 1)].reshape(N + 1, nx)
        U = w[nx * (N + 1): nx * (N + 1) + nu * N].reshape(N, nu)
        return X, U, float(w[self.i_T])

    def bounds(self, bc: _Bounds) -> dict[str, np.ndarray]:
        N = self.N
        model = self.model
        veh = model.vehicle
        b = bc.backoff
        xl, xu = (np.array(a, dtype=float) for a in model.state_bounds())
        xl[3:6] *= 1 - b
        xu[3:6] *= 1 - b
        if self.quad:
            # no box on the quaternion: |q| = 1 holds through the step's normalisation, and a
            # bound at qw = 1 (level flight) would push the interior point off the sphere
            xl[6:10] = -np.inf
            xu[6:10] = np.inf
            xl[10:13] *= 1 - b
            xu[10:13] *= 1 - b
            if bc.rate_cap is not None:
                xl[10:13] = np.maximum(xl[10:13], -bc.rate_cap)
                xu[10:13] = np.minimum(xu[10:13], bc.rate_cap)
        tl, tu = bc.terrain_box
        xl[0:3] = np.maximum(xl[0:3], tl)
        xu[0:3] = np.minimum(xu[0:3], tu)
        XL = np.tile(xl, (N + 1, 1))
        XU = np.tile(xu, (N + 1, 1))
        for k, lo_k, hi_k in ((0, bc.x0_lower, bc.x0_upper), (N, bc.xN_lower, bc.xN_upper)):
            fixed = np.isfinite(lo_k) & (lo_k == hi_k)
            XL[k] = np.where(fixed, lo_k, np.maximum(XL[k], lo_k))
            XU[k] = np.where(fixed, hi_k, np.minimum(XU[k], hi_k))
        ul, uu = (np.array(a, dtype=float) for a in model.input_bounds())
        if self.quad:
            span = uu - ul
            ul = ul + 1e-7 * span
            uu = uu - 1e-7 * span
        UL = np.tile(ul, (N, 1))
        UU = np.tile(uu, (N, 1))
        CL = np.full(N + 1, -np.inf)
        CU = np.full(N + 1, np.inf)
        CL[0] = CU[0] = 0.0
        if bc.risk_budget is not None:
            CU[N] = bc.risk_budget
        lbx = np.concatenate([XL.ravel(), UL.ravel(), [bc.t_lower], CL])
        ubx = np.concatenate([XU.ravel(), UU.ravel(), [bc.t_upper], CU])
        # constraints
        pl = self.path_lower.copy()
        pu = self.path_upper.copy()
        # one-sided where the other side is implied (speed² >= 0, cos tilt <= 1, |f|² >= 0):
        # such a bound is active with a zero gradient at hover, which breaks the constraint
        # qualification and stalls the interior point method
        for i, name in enumerate(self.path_names):
            if name == "speed_squared":
                pu[i] = (veh.max_speed * (1 - b)) ** 2
                pl[i] = -np.inf
            elif name == "cos_tilt":
                # the attitude turns up to _ROTATION rad per interval: between the checked
                # states the tilt can exceed theirs by about (rotation / 2)² / 2
                margin = veh.max_tilt * b + _ROTATION ** 2 / 8
                pl[i] = math.cos(max(veh.max_tilt - margin, 0.0))
                pu[i] = np.inf
            elif name == "thrust_squared":
                pu[i] = (veh.thrust_accel_max * (1 - b)) ** 2
                pl[i] = (veh.thrust_accel_min * (1 + b)) ** 2 if veh.thrust_accel_min > 0 \
                    else -np.inf
        lbg = [np.zeros(self.n_dyn), np.tile(pl, N)]
        ubg = [np.zeros(self.n_dyn), np.tile(pu, N)]
        if self.n_mid:
            idx = list(self.mid_index)
            reps = self.n_mid // len(idx)
            lbg.append(np.tile(pl[idx], reps))
            ubg.append(np.tile(pu[idx], reps))
        hl = np.array([tl[c] for c in self.herm_coords]) + _MARGIN
        hu = np.array([tu[c] for c in self.herm_coords]) - _MARGIN
        reps = 2 * N
        HL = np.tile(hl, (N, 2))
        HU = np.tile(hu, (N, 2))
        # no control-point rows on the first interval from rest and the last one to rest: from
        # hover the horizontal motion grows like t^3 or t^4, so p_1 - h v_1 / 3 <= p_0 and the
        # rows would pin a start on a side of the terrain (degenerate); those two intervals are
        # refined in the returned trajectory instead (see Planner._densify)
        if np.all(bc.x0_lower[3:6] == bc.x0_upper[3:6]) and np.all(bc.x0_lower[3:6] == 0):
            HL[0], HU[0] = -np.inf, np.inf
        if np.all(bc.xN_lower[3:6] == bc.xN_upper[3:6]) and np.all(bc.xN_lower[3:6] == 0):
            HL[N - 1], HU[N - 1] = -np.inf, np.inf
        lbg.append(HL.ravel())
        ubg.append(HU.ravel())
        if self.n_rot:
            rot = np.inf if bc.rotation is None else bc.rotation
            lbg.append(np.full(self.n_rot, -rot))
            ubg.append(np.full(self.n_rot, rot))
        lbg.append(np.zeros(N))
        ubg.append(np.zeros(N))
        if self.spec.free_q0 and self.quad:
            lbg.append([1.0])
            ubg.append([1.0])
        return {"lbx": lbx, "ubx": ubx, "lbg": np.concatenate(lbg), "ubg": np.concatenate(ubg)}

    # -- solve -----------------------------------------------------------------------------
    def solve(self, w0: np.ndarray, p: np.ndarray, bounds: Mapping[str, np.ndarray], *,
              lam_x: np.ndarray | None = None, lam_g: np.ndarray | None = None,
              polish: bool = False) -> _Raw:
        warm = lam_x is not None and lam_g is not None and len(lam_x) == self.n_w \
            and len(lam_g) == self.n_g
        tb = _time.perf_counter()
        if warm:
            fresh = self._warm_solver is None
            solver = self.warm_solver()
        elif polish:
            fresh = self._polish_solver is None
            solver = self.polish_solver()
        else:
            fresh, solver = False, self.solver
        built = _time.perf_counter() - tb if fresh else 0.0
        w0 = np.array(w0, dtype=float)
        with _CASADI_LOCK:
            r = np.array(self.rows(w0, p), dtype=float).ravel()
        w0[self.i_C:] = np.concatenate([[0.0], np.cumsum(r)])
        w0 = np.clip(w0, bounds["lbx"], bounds["ubx"])
        args = dict(x0=w0, p=p, **bounds)
        if warm:
            args["lam_x0"] = lam_x
            args["lam_g0"] = lam_g
        t0 = _time.perf_counter()
        try:
            with _CASADI_LOCK:
                sol = solver(**args)
                st = solver.stats()
            w = np.array(sol["x"], dtype=float).ravel()
            lx = np.array(sol["lam_x"], dtype=float).ravel()
            lg = np.array(sol["lam_g"], dtype=float).ravel()
            status = str(st.get("return_status", "unknown"))
            success = bool(st.get("success", False))
            iters = int(st.get("iter_count", 0))
        except RuntimeError as exc:  # evaluation errors
            logger.warning("IPOPT raised: %s", exc)
            w, lx, lg = w0, np.zeros(self.n_w), np.zeros(self.n_g)
            status, success, iters = "error", False, 0
        if not np.all(np.isfinite(w)):
            w, success, status = w0, False, status + " (non-finite)"
        return _Raw(w, lx, lg, status, success, iters, _time.perf_counter() - t0, built)

    def estimate(self, w: np.ndarray, p: np.ndarray) -> tuple[float, float]:
        """The smoothed risk ``R`` at a solution, split by zone kind: ``(step, smooth)``
        (uniform circles and polygons; linear and quadratic circles)."""
        with _CASADI_LOCK:
            R_step, R_smooth, _E, _T = self.parts(w, p)
        return float(R_step), float(R_smooth)


@dataclass(frozen=True)
class _Bounds:
    x0_lower: np.ndarray
    x0_upper: np.ndarray
    xN_lower: np.ndarray
    xN_upper: np.ndarray
    terrain_box: tuple        # (lower (3,), upper (3,)) on positions
    t_lower: float
    t_upper: float
    backoff: float = _BACKOFF
    risk_budget: float | None = None
    rate_cap: float | None = None
    rotation: float | None = _ROTATION


_thread_cache = threading.local()
# CasADi's symbolic core (SX reference counts) and the sequential MUMPS in IPOPT are not
# thread-safe: builds and solves take this lock, so a thread pool is safe (it overlaps the
# Python work of the tasks); a process pool runs the solves in parallel.
_CASADI_LOCK = threading.RLock()


def _solver_options(user: Mapping[str, Any] | None) -> dict[str, Any]:
    opts: dict[str, Any] = {
        "expand": True, "print_time": False, "error_on_fail": False, "calc_lam_p": False,
        "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": 1000,
        "ipopt.tol": 1e-6, "ipopt.constr_viol_tol": 1e-6,
        "ipopt.linear_solver": "mumps",
    }
    if user is None:
        return opts
    if not isinstance(user, Mapping):
        raise RiskoptTypeError(f"solver_options must be a mapping of IPOPT/CasADi options, got "
                               f"{type(user).__name__}")
    for key, val in user.items():
        if not isinstance(key, str):
            raise RiskoptTypeError(f"solver_options keys must be strings, got {key!r}")
        name = key if ("." in key or key in _CASADI_KEYS) else f"ipopt.{key}"
        opts[name] = val
    return opts


def _options_key(opts: Mapping[str, Any]) -> tuple:
    return tuple(sorted((k, repr(v)) for k, v in opts.items()))


def _get_nlp(spec: _Spec, options: Mapping[str, Any], cache: dict | None = None) -> _NLP:
    key = (spec, _options_key(options))
    if cache is None:
        cache = getattr(_thread_cache, "nlps", None)
        if cache is None:
            cache = _thread_cache.nlps = {}
    nlp = cache.get(key)
    if nlp is None:
        with _CASADI_LOCK:
            nlp = _NLP(spec, options)
        cache[key] = nlp
        nlp._fresh = True  # type: ignore[attr-defined]
    return nlp


# ============================================================================ problem data


def _circle_data(problem: Problem) -> tuple:
    zs = problem.zones
    return tuple((float(c[0]), float(c[1]), float(r), float(w), int(code))
                 for c, r, w, code in zip(zs.centers, zs.radii, zs.weights, zs.profile_codes))


def _polygon_data(problem: Problem) -> tuple:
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
    from shapely.ops import triangulate

    tris = [t for t in triangulate(poly) if poly.contains(t.representative_point())]
    return tris or [poly.convex_hull]


def _zone_sizes(problem: Problem) -> np.ndarray:
    zs = problem.zones
    sizes = list(zs.radii)
    for _w, size, _ in _polygon_data(problem):
        sizes.append(size)
    return np.asarray(sizes, dtype=float)


def _max_wr2(problem: Problem) -> float:
    zs = problem.zones
    vals = list(zs.weights * zs.radii ** 2) if len(zs.radii) else []
    for w, size, _ in _polygon_data(problem):
        vals.append(w * size * size)
    return float(max(vals)) if vals else 1.0


def minimum_time_bound(problem: Problem, vehicle: Any = None, *,
                       start_velocity: Any = None) -> float:
    """A proven lower bound on the flight time of a problem, s.

    The horizontal acceleration is at most ``A = f_max sin(max_tilt) + c_d v_max`` (thrust
    inside the tilt cone, plus drag at top speed) and the speed at most ``V = max_speed``; over
    the straight distance ``D`` a rest-to-rest flight needs ``T >= D / V + V / A`` when
    ``D >= V² / A`` and ``2 sqrt(D / A)`` otherwise; with a free exit (no stop) ``D / V + V /
    (2 A)`` or ``sqrt(2 D / A)``; with a moving start, ``D / V``.

    Parameters
    ----------
    problem : Problem
    vehicle : Vehicle, str or Mapping, optional
        Default: the problem's.
    start_velocity : array_like, optional, keyword-only
        A moving start weakens the bound to ``D / V``.

    Returns
    -------
    float

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> p = Problem("p", [], start=[0, 0], goal=[10, 0])
    >>> round(minimum_time_bound(p), 4)       # rpg-quad: 10/15 + 15/A, A = 32.37 sin(1.05) + 0.3 * 15
    1.1271
    """
    veh = _vehicle(problem.vehicle if vehicle is None else vehicle)
    S, G = problem.endpoints()
    if problem.has_free_start and problem.has_free_goal:
        dist = problem.terrain.width
    elif problem.has_free_goal:
        dist = problem.terrain.x_max - float(S[0])
    elif problem.has_free_start:
        dist = float(G[0]) - problem.terrain.x_min
    else:
        dist = float(np.hypot(*(G - S)))
    if dist <= 0:
        return 0.0
    V = veh.max_speed
    A = veh.thrust_accel_max * math.sin(min(veh.max_tilt, math.pi / 2)) + \
        veh.drag_coefficient * V
    moving = start_velocity is not None and float(np.linalg.norm(start_velocity)) > 0
    if moving:
        return dist / V
    if problem.has_free_goal:
        return dist / V + V / (2 * A) if dist >= V * V / (2 * A) else math.sqrt(2 * dist / A)
    return dist / V + V / A if dist >= V * V / A else 2 * math.sqrt(dist / A)


# ============================================================================ way round


def way_round(points: Any, problem: Problem) -> tuple:
    """The homotopy class of a ground track: its winding number about every zone centre.

    The track (``points``, shape (n, 2), m, dense enough that it never jumps over a centre) is
    closed by the problem's reference line: from its end along the exit side (a free exit) to
    the reference goal, straight back to the reference start (:meth:`Problem.endpoints`), and
    along the entry side to its start.  A centre lying on the reference line is treated as
    lying just to its left.  Tracks with equal results go round the zones the same way.

    Parameters
    ----------
    points : array_like, shape (n, 2)
    problem : Problem

    Returns
    -------
    tuple of (int, int)
        ``(zone index, winding number)`` for the zones with a non-zero winding number: +1 (-1)
        when the track and the reference line, closed into a loop, go counter-clockwise
        (clockwise) round the zone's centre.

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> from riskopt.zones import CircleZone
    >>> p = Problem("p", [CircleZone([5, 0], 1.0)], start=[0, 0], goal=[10, 0])
    >>> way_round([[0, 0], [5, 2], [10, 0]], p)      # over the top: clockwise round (5, 0)
    ((0, -1),)
    >>> way_round([[0, 0], [5, -2], [10, 0]], p)     # below: the reference line's class
    ()
    >>> way_round([[0, 0], [5, -2], [6, 3], [4, 3], [5, -3], [10, 0]], p)   # a loop round it
    ((0, 1),)
    """
    pts = np.asarray(points, dtype=float)[:, 0:2]
    S, G = problem.endpoints()
    loop = np.concatenate([pts, [G], [S], pts[:1]])
    zs = problem.zones
    centers = [tuple(c) for c in zs.centers]
    for i in zs.polygon_ids:
        zone = zs[int(i)]
        centers.append(tuple(np.asarray(zone.polygon.centroid.coords)[0]))
    ids = [int(i) for i in zs.circle_ids] + [int(i) for i in zs.polygon_ids]
    if not centers:
        return ()
    c = np.array(centers, dtype=float)
    L = float(np.hypot(*(G - S)))
    if L > 0:
        u = (G - S) / L
        n = np.array([-u[1], u[0]])
        rel = c - S
        along = rel @ u
        off = rel @ n
        on = (np.abs(off) <= 1e-9 * max(1.0, L)) & (along >= 0) & (along <= L)
        c = c + np.where(on, 1e-7 * max(1.0, L), 0.0)[:, None] * n[None, :]
    ang = np.arctan2(loop[None, :, 1] - c[:, None, 1], loop[None, :, 0] - c[:, None, 0])
    d = np.diff(ang, axis=1)
    d = (d + math.pi) % (2 * math.pi) - math.pi
    wind = np.rint(d.sum(axis=1) / (2 * math.pi)).astype(int)
    order = np.argsort(ids)
    return tuple((ids[k], int(wind[k])) for k in order if wind[k] != 0)


# ============================================================================ seeds


@dataclass
class _Seed:
    name: str
    trajectory: Any                 # Trajectory of the target model, or None
    path: Any = None
    message: str = ""
    way: tuple = ()
    _exposure: dict = field(default_factory=dict)
    _report: Any = None

    def exposure(self, zones, per: str) -> float:
        if per not in self._exposure:
            self._exposure[per] = float(self.trajectory.exposure(zones, "profile", per).total)
        return self._exposure[per]


def _circle_zoneset(problem: Problem):
    from ..zones import ZoneSet

    zs = problem.zones
    return ZoneSet([zs[int(i)] for i in zs.circle_ids])


def _seed_paths(problem: Problem, names: Sequence[str], clearance: float) -> list[tuple]:
    """``(name, path)`` for the requested automatic seeds (skipping any a planner cannot give)."""
    S, G = problem.endpoints()
    out: list[tuple] = []
    circles = None
    for name in names:
        try:
            if name == "straight":
                out.append((name, np.array([S, G])))
            elif name == "rectilinear":
                if not (problem.has_free_goal or problem.has_free_start):
                    continue            # S to T: the straight line
                from ..planners import rectilinear

                zs = _circle_zoneset(problem)
                if problem.has_free_start and problem.has_free_goal:
                    res = rectilinear.best_crossing(zs, problem.terrain, metric="linear",
                                                    tol=1e-4)
                elif problem.has_free_goal:
                    res = rectilinear.best_ray(zs, problem.terrain, S, metric="linear", tol=1e-6)
                else:
                    continue
                out.append((name, res.path))
            elif name.startswith("bug-") or name == "safest":
                from ..planners import curvilinear

                if circles is None:
                    circles = _circle_zoneset(problem)
                if len(circles) == 0:
                    continue
                if name == "safest":
                    res = curvilinear.safest_path(circles, S, G, clearance=clearance,
                                                  terrain=problem.terrain)
                else:
                    _, mode, turn = name.split("-")
                    res = curvilinear.bug_path(circles, S, G, mode=mode, turn=turn,
                                               clearance=clearance, terrain=problem.terrain)
                out.append((name, res.path))
            else:
                raise UnknownNameError("seeds", name, SEED_NAMES)
        except UnknownNameError:
            raise
        except Exception as exc:  # a planner that cannot give this seed: skip it, say why
            logger.warning("seed %r skipped: %s: %s", name, type(exc).__name__, exc)
    return out


def _smooth_seed(path: Any, model: Model, problem: Problem, corridor: float, *,
                 max_length: float = math.inf):
    """A trajectory of ``model`` along ``path``: :func:`~riskopt.trajopt.smoothing.smooth`,
    or the fast flat seed for paths longer than ``max_length`` (m) or when smoothing fails."""
    from ..geometry import Path

    try:
        from .smoothing import smooth
    except ImportError:  # pragma: no cover - smoothing is part of riskopt
        smooth = None
    if isinstance(path, Path):
        length = path.length
    else:
        pts = np.asarray(path, dtype=float)
        length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    if smooth is not None and length <= max_length:
        try:
            res = smooth(path, model, corridor=max(corridor, 1e-3), altitude=problem.altitude,
                         node_spacing=0.1)
            return res.trajectory, res.status.value
        except Exception as exc:  # smoothing failed on this path: the simple flat seed instead
            logger.warning("smooth() failed (%s: %s); using a flat seed", type(exc).__name__,
                           exc)
    return _flat_seed(path, model, problem.altitude), "flat"


def _flat_seed(path: Any, model: Model, altitude: float):
    """Fallback seed: a C4 spline through the path, flown rest to rest slow enough."""
    from scipy.interpolate import make_lsq_spline

    from ..geometry import Path
    from .flatness import flat_trajectory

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
        lo, hi = tr.thrust_range
        ok = (tr.max_speed <= veh.max_speed * 0.97 and tr.max_tilt <= veh.max_tilt * 0.97
              and hi <= veh.thrust_max * 0.97 and lo >= veh.thrust_min)
        if ok and model.kind is ModelKind.QUADROTOR:
            w = np.abs(tr.x[:, 10:13])
            ok = bool(np.all(w[:, :2] <= veh.max_body_rate_xy * 0.97)
                      and np.all(w[:, 2] <= veh.max_body_rate_z * 0.97))
        if ok:
            return tr
        T *= 1.4
    return tr


# ============================================================================ guesses


def _resample(traj: Any, model: Model, N: int, T: float | None = None):
    """States (N+1, nx) and held inputs (N, nu) of ``model`` at N intervals of a trajectory.

    Converts between the models: quadrotor -> point mass uses ``f = R(q) e3 sum(T) / m``;
    point mass -> quadrotor lifts the position curve by differential flatness.
    """
    src = traj.model
    T = traj.duration if T is None else T
    tq = traj.t[0] + np.linspace(0.0, traj.duration, N + 1)
    mid = 0.5 * (tq[:-1] + tq[1:])
    if src.kind is model.kind:
        X = traj.sample(tq)
        U = _mean_input(traj, tq)
        if model.kind is ModelKind.QUADROTOR:
            X[:, 6:10] /= np.linalg.norm(X[:, 6:10], axis=1, keepdims=True)
        return X, U
    if model.kind is ModelKind.POINT_MASS:
        X = traj.sample(tq)[:, 0:6]
        xs = traj.sample(mid)
        us = traj.input_at(mid)
        q = xs[:, 6:10] / np.linalg.norm(xs[:, 6:10], axis=1, keepdims=True)
        w, x, y, z = q.T
        e3 = np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), w * w - x * x - y * y + z * z])
        U = e3 * (us.sum(axis=1) / src.vehicle.mass)[:, None]
        return X, U
    return _lift(traj, model, tq)


def _mean_input(traj: Any, tq: np.ndarray) -> np.ndarray:
    """Mean input over each interval of the grid ``tq`` (3-point Gauss-Legendre)."""
    xg, wg = np.polynomial.legendre.leggauss(3)
    h = np.diff(tq)
    out = 0.0
    for xk, wk in zip(xg, wg):
        out = out + 0.5 * wk * traj.input_at(tq[:-1] + 0.5 * (xk + 1) * h)
    return np.asarray(out)


def _lift(traj: Any, model: Model, tq: np.ndarray):
    """Quadrotor guess from a point-mass trajectory: septic LSQ spline + flatness."""
    from scipy.interpolate import make_lsq_spline

    from .flatness import flat_state

    T0, T1 = float(traj.t[0]), float(traj.t[-1])
    n = len(traj.t) - 1
    fine = np.linspace(T0, T1, 8 * n + 1)
    P = traj.sample(fine)[:, 0:3]
    k = 7
    n_int = max(2, n // 2)
    inner = np.linspace(T0, T1, n_int + 1)[1:-1]
    knots = np.r_[[T0] * (k + 1), inner, [T1] * (k + 1)]
    spl = make_lsq_spline(fine, P, knots, k=k)
    d = np.stack([spl(tq, j) for j in range(5)])
    try:
        fs = flat_state(model, d)
    except ValidationError:
        d[2:] = 0.0
        fs = flat_state(model, d)
    X = fs.x
    mid_u = []
    xg, wg = np.polynomial.legendre.leggauss(3)
    h = np.diff(tq)
    U = 0.0
    for xk, wk in zip(xg, wg):
        tm = tq[:-1] + 0.5 * (xk + 1) * h
        dm = np.stack([spl(tm, j) for j in range(5)])
        try:
            U = U + 0.5 * wk * flat_state(model, dm).u
        except ValidationError:
            U = U + 0.5 * wk * np.tile(model.hover_input(), (len(tm), 1))
    del mid_u
    return X, np.asarray(U)


# ============================================================================ the planner


@dataclass
class _Attempt:
    """A solved candidate with its exact evaluation (internal)."""

    seed: str
    stage: str
    spec: _Spec
    raw: _Raw | None
    p: np.ndarray
    kappa: float
    trajectory: Any
    risk: float
    time: float
    energy: float
    objective: float
    way: tuple
    estimate_parts: tuple = (math.nan, math.nan)   # the NLP's risk: (step, smooth) zones
    report: Any = None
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


class Planner:
    """Build the NLP of a problem once and solve it for many weights, budgets and warm starts.

    Parameters
    ----------
    problem : Problem
    model : {"quadrotor", "point-mass"} or Model, keyword-only
        The vehicle model (its vehicle is the problem's unless a Model is given).
    nodes : int, optional, keyword-only
        ``N`` intervals.  Default: ``clip(ceil(2.6 |ST| / r_min), 30, 100)`` (two intervals per
        smallest zone size along a path 30 % longer than ST).
    transcription : {"multiple-shooting"}, keyword-only
    rk4_steps : int, optional, keyword-only
        RK4 sub-steps per interval.  Default: 1 for the point mass; for the quadrotor enough
        that the attitude turns at most 2 rad per sub-step at the body-rate limit over the
        expected interval (at most 4); doubled automatically when verification finds the
        re-simulation differs.
    subsamples : int, optional, keyword-only
        ``M`` risk quadrature points per interval (default: the rule in the module docstring).
    explore_model : {"auto", "point-mass", "model"}, keyword-only
        Model of the multi-start exploration: ``"auto"`` is the point mass for a quadrotor plan
        (and the model itself otherwise).
    explore_nodes : int, optional, keyword-only
        Intervals of the exploration NLP (default ``min(N, 40)``).
    clearance : float, optional, keyword-only
        Clearance (m) of the geometric seeds from the zones, also the smoothing corridor
        (default ``min(0.05 r_min, 2 m)``).
    start_velocity : array_like (2,) or (3,), optional, keyword-only
        Velocity at the start, m/s (default: hover).  Seeds start at rest, so with a moving
        start they are only warm starts (not fallbacks).
    altitude_band : (float, float), optional, keyword-only
        Allowed altitude ``(z_min, z_max)``, m (default ``altitude ± max(1, 0.1 altitude)``).
    max_time : float, optional, keyword-only
        Upper bound on the flight time, s.
    solver_options : mapping, optional, keyword-only
        IPOPT options (``"max_iter"`` or ``"ipopt.max_iter"``) and CasADi nlpsol options.

    Raises
    ------
    InfeasibleProblemError
        Before any solve, for a problem no solver can solve (goal outside the terrain, a
        vehicle that cannot hover, ``max_time`` below :func:`minimum_time_bound`, a start
        speed above the vehicle's, an altitude outside the band).

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> from riskopt.zones import CircleZone
    >>> p = Problem("one", [CircleZone([10, 0.5], 2.0)], start=[0, 0], goal=[20, 0],
    ...             altitude=5, vehicle="crazyflie")
    >>> planner = Planner(p, model="point-mass", nodes=20)
    >>> slow = planner.solve(weights={"risk": 0.0, "time": 1.0})
    >>> safe = planner.solve(weights={"risk": 100.0, "time": 1.0}, warm_start=slow)
    >>> bool(safe.risk <= slow.risk), bool(safe.time >= slow.time - 1e-6)
    (True, True)
    >>> Planner(p, max_time=0.5)
    Traceback (most recent call last):
    ...
    riskopt.errors.InfeasibleProblemError: max_time must be >= the minimum flight time ...
    """

    def __init__(self, problem: Problem, *, model: Any = "quadrotor", nodes: int | None = None,
                 transcription: Transcription | str = "multiple-shooting",
                 rk4_steps: int | None = None, subsamples: int | None = None,
                 explore_model: str = "auto", explore_nodes: int | None = None,
                 clearance: float | None = None, start_velocity: Any = None,
                 altitude_band: Any = None, max_time: float | None = None,
                 solver_options: Mapping[str, Any] | None = None):
        if not isinstance(problem, Problem):
            raise RiskoptTypeError(f"problem must be a Problem, got {type(problem).__name__}")
        self.problem = problem
        self.transcription = Transcription.coerce(transcription, "transcription")
        if isinstance(model, Model):
            self.model = model
        else:
            kind = ModelKind.coerce(model, "model")
            try:
                veh = _vehicle(problem.vehicle)
            except InfeasibleProblemError as exc:
                raise exc.prefixed("vehicle") from None
            self.model = make_model(kind, veh)
        veh = self.model.vehicle
        self.vehicle = veh
        self._check_geometry()
        self.start_velocity = self._start_velocity(start_velocity)
        self.altitude_band = self._band(altitude_band)
        self.t_lower = minimum_time_bound(problem, veh, start_velocity=self.start_velocity)
        if max_time is not None:
            mt = positive(max_time, "max_time")
            if mt < self.t_lower:
                raise InfeasibleProblemError(
                    "max_time", f"must be >= the minimum flight time {self.t_lower:.6g} s "
                    f"(a proven lower bound for {veh.name}: top speed {veh.max_speed:g} m/s, "
                    "thrust and tilt limits)", mt)
            self.max_time = mt
        else:
            self.max_time = math.inf
        sizes = _zone_sizes(problem)
        self.r_min = float(sizes.min()) if len(sizes) else math.inf
        S, G = problem.endpoints()
        self.ref_length = float(np.hypot(*(G - S)))
        if nodes is None:
            if math.isfinite(self.r_min):
                n = int(math.ceil(2.6 * self.ref_length / self.r_min))
            else:
                n = 30
            nodes = int(np.clip(n, 30, 100))
        self.nodes = self._int(nodes, "nodes", 2)
        self.rk4_steps = None if rk4_steps is None else self._int(rk4_steps, "rk4_steps", 1)
        self.subsamples = None if subsamples is None else self._int(subsamples, "subsamples", 1)
        if explore_model not in ("auto", "point-mass", "model"):
            raise UnknownNameError("explore_model", explore_model,
                                   ["auto", "point-mass", "model"])
        self.explore_kind = (ModelKind.POINT_MASS if explore_model in ("auto", "point-mass")
                             else self.model.kind)
        self.explore_nodes = min(self.nodes, _EXPLORE_MAX_NODES) if explore_nodes is None \
            else self._int(explore_nodes, "explore_nodes", 2)
        if clearance is None:
            clearance = min(0.05 * self.r_min, 2.0) if math.isfinite(self.r_min) else 1.0
        self.clearance = nonnegative(clearance, "clearance")
        self.options = _solver_options(solver_options)
        self._cache: dict = {}
        self._seeds: dict = {}
        self._paths: dict = {}
        self._circles = _circle_data(problem)
        self._polygons = _polygon_data(problem)
        self._terrain = problem.terrain.as_tuple() if problem.terrain is not None else None
        self._wr2 = _max_wr2(problem)
        # uniform circles and polygons have a step at their boundary, the other profiles are
        # continuous: each kind's part of the risk estimate is refined its own way (_refine)
        zs = problem.zones
        self._step_zones = np.zeros(len(zs), dtype=bool)      # per zone, in zone order
        self._step_zones[zs.circle_ids[zs.profile_codes == _UNIFORM]] = True
        self._step_zones[zs.polygon_ids] = True
        circle_wr2 = zs.weights * zs.radii ** 2
        step_circle = zs.profile_codes == _UNIFORM
        # the w r² scale of each kind, (step, smooth): its largest zone's (polygon pieces:
        # weight times size squared, as _max_wr2)
        self._wr2_parts = (
            float(max([*circle_wr2[step_circle], *(w * size ** 2 for w, size, _ in
                                                   self._polygons)], default=0.0)),
            float(max(circle_wr2[~step_circle], default=0.0)))

    # -- validation --------------------------------------------------------------------
    @staticmethod
    def _int(value: Any, name: str, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
            raise ValidationError(name, f"must be an integer >= {minimum}", value)
        return int(value)

    def _check_geometry(self) -> None:
        p = self.problem
        t = p.terrain
        for name in ("start", "goal"):
            val = getattr(p, name)
            if isinstance(val, FreeSide):
                continue
            if t is not None and not bool(t.contains(val, tol=1e-9)):
                raise InfeasibleProblemError(name, f"must lie in the terrain {t.as_tuple()}",
                                             val.tolist())
        if not (p.has_free_start or p.has_free_goal) and \
                float(np.hypot(*(p.goal - p.start))) == 0.0:
            raise InfeasibleProblemError("goal", "must differ from the start",
                                         p.goal.tolist())

    def _start_velocity(self, value: Any) -> np.ndarray | None:
        if value is None:
            return None
        v = np.asarray(value, dtype=float)
        if v.shape == (2,):
            v = np.array([v[0], v[1], 0.0])
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValidationError("start_velocity", "must be 2 or 3 finite numbers, m/s", value)
        if np.linalg.norm(v) > self.vehicle.max_speed * (1 - 2 * _BACKOFF):
            raise InfeasibleProblemError("start_velocity", f"must have a speed below the "
                                         f"vehicle's max_speed {self.vehicle.max_speed:g} m/s",
                                         v.tolist())
        return None if not np.any(v) else v

    def _band(self, value: Any) -> tuple[float, float]:
        alt = self.problem.altitude
        if value is None:
            d = max(1.0, 0.1 * alt)
            return (max(alt - d, 0.0), alt + d)
        try:
            lo, hi = (as_float(v, "altitude_band") for v in value)
        except TypeError as exc:
            raise ValidationError("altitude_band", "must be (z_min, z_max), m", value) from exc
        if not lo < hi:
            raise ValidationError("altitude_band", "must be (z_min, z_max) with z_min < z_max",
                                  value)
        if not lo + _MARGIN <= alt <= hi - _MARGIN:
            raise InfeasibleProblemError("altitude_band", f"must contain the problem's altitude "
                                         f"{alt:g} m (with a {_MARGIN * 1e3:g} mm margin)",
                                         (lo, hi))
        return (lo, hi)

    # -- weights -------------------------------------------------------------------------
    def _weights(self, weights: Any, per: Any) -> Objective:
        base = self.problem.objective
        if weights is None:
            obj = base
        elif isinstance(weights, Objective):
            obj = weights
        elif isinstance(weights, Mapping):
            valid = ("risk", "time", "energy", "per")
            for key in weights:
                if key not in valid:
                    raise UnknownNameError("weights key", key, valid)
            data = base.to_dict()
            data.update(dict(weights))
            try:
                obj = Objective(**data)
            except ValidationError as exc:
                raise exc.prefixed("weights") from None
        else:
            raise RiskoptTypeError(f"weights must be None, a mapping (risk, time, energy) or "
                                   f"an Objective, got {type(weights).__name__}")
        if per is not None:
            obj = Objective(obj.risk, obj.time, obj.energy, Per.coerce(per, "per"))
        return obj

    # -- specs and bounds ----------------------------------------------------------------
    def _spec(self, kind: ModelKind, N: int, per: str, T_est: float, *, steps: int | None = None,
              subsamples: int | None = None) -> _Spec:
        veh = self.vehicle
        h_est = max(T_est, 1e-3) / N
        if steps is None:
            if kind is ModelKind.QUADROTOR:
                steps = self.rk4_steps or 2
            else:
                steps = self.rk4_steps or 1
        if subsamples is None:
            if self.subsamples is not None:
                subsamples = self.subsamples
            elif math.isfinite(self.r_min) and (self._circles or self._polygons):
                subsamples = int(np.clip(math.ceil(4 * veh.max_speed * h_est / self.r_min), 1, 32))
            else:
                subsamples = 1
        return _Spec(kind.value, veh, int(N), int(steps), int(subsamples), self._circles,
                     self._polygons, self._terrain, per,
                     bool(self.start_velocity is not None))

    def _reuse(self, spec: _Spec) -> _Spec:
        """An already built spec that differs from ``spec`` only by at least as many risk
        sub-samples (and RK4 steps), so that a warm start never rebuilds needlessly."""
        okey = _options_key(self.options)
        built = [c for c, k in self._cache if k == okey]
        if spec in built:
            return spec
        fits = [c for c in built
                if replace(c, subsamples=spec.subsamples, steps=spec.steps) == spec
                and c.subsamples >= spec.subsamples and c.steps >= spec.steps]
        best = min(fits, key=lambda c: (c.subsamples, c.steps), default=None)
        return spec if best is None else best

    def _nlp(self, spec: _Spec, stats: dict) -> _NLP:
        nlp = _get_nlp(spec, self.options, self._cache)
        if getattr(nlp, "_fresh", False):
            stats["build_time"] += nlp.build_time
            nlp._fresh = False  # type: ignore[attr-defined]
        return nlp

    def _bc(self, model: Model, *, backoff: float | None = None,
            risk_budget: float | None = None, rotation: float | None = None) -> _Bounds:
        p = self.problem
        nx = model.nx
        quad = model.kind is ModelKind.QUADROTOR
        if backoff is None:
            backoff = _BACKOFF_QUAD if quad else _BACKOFF
        S, G = p.endpoints()
        alt = p.altitude
        inf = np.inf
        lo = np.full(3, -inf)
        hi = np.full(3, inf)
        if p.terrain is not None:
            t = p.terrain
            lo[:2] = [t.x_min, t.y_min]
            hi[:2] = [t.x_max, t.y_max]
        zlo, zhi = self.altitude_band
        lo[2], hi[2] = zlo, zhi
        # start
        x0l = np.full(nx, -inf)
        x0u = np.full(nx, inf)
        if p.has_free_start:
            x0l[0] = x0u[0] = p.terrain.x_min
        else:
            x0l[0:2] = x0u[0:2] = S
        x0l[2] = x0u[2] = alt
        v0 = self.start_velocity
        if v0 is None:
            x0l[3:6] = x0u[3:6] = 0.0
            if quad:
                x0l[6:13] = x0u[6:13] = model.hover_state()[6:13]
        else:
            x0l[3:6] = x0u[3:6] = v0
            if quad:
                x0l[10:13] = x0u[10:13] = 0.0
        # goal
        xNl = np.full(nx, -inf)
        xNu = np.full(nx, inf)
        if p.has_free_goal:
            xNl[0] = xNu[0] = p.terrain.x_max
        else:
            xNl[0:2] = xNu[0:2] = G
            xNl[2] = xNu[2] = alt
            xNl[3:6] = xNu[3:6] = 0.0
            if quad:
                xNl[7:9] = xNu[7:9] = 0.0
                xNl[10:13] = xNu[10:13] = 0.0
        t_hi = self.max_time
        return _Bounds(x0l, x0u, xNl, xNu, (lo, hi), max(self.t_lower * 0.999, 1e-3), t_hi,
                       backoff, risk_budget, None, _ROTATION if rotation is None else rotation)

    def _params(self, w: Objective, budget: bool, j_ref: float, kappa: float,
                reg: float = 0.0) -> np.ndarray:
        p = np.zeros(_NP)
        p[_P_WR] = 0.0 if budget else w.risk
        p[_P_WT] = w.time
        p[_P_WE] = w.energy
        p[_P_JS] = 1.0 / max(j_ref, 1e-9)
        p[_P_KAPPA] = kappa
        p[_P_REG] = reg
        p[_P_EPSV] = _EPS_SPEED
        p[_P_YAW] = _YAW_REG
        return p

    # -- evaluation -----------------------------------------------------------------------
    def _objective(self, w: Objective, budget: bool, risk: float, T: float, E: float) -> float:
        return (0.0 if budget else w.risk * risk) + w.time * T + w.energy * E

    def _trajectory(self, spec: _Spec, wv: np.ndarray):
        return self._densify(_traj_from(spec, wv))

    def _box(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.full(3, -np.inf)
        hi = np.full(3, np.inf)
        t = self.problem.terrain
        if t is not None:
            lo[:2] = [t.x_min, t.y_min]
            hi[:2] = [t.x_max, t.y_max]
        lo[2], hi[2] = self.altitude_band
        return lo, hi

    def _densify(self, traj: Any, pieces: int = 8):
        """Split the first and last intervals, and any whose position curve leaves the box.

        The trajectory's position between nodes is the cubic Hermite curve of the node
        positions and velocities.  From hover the true motion grows like ``t^3`` or ``t^4``,
        which a single cubic follows with a small overshoot backwards (at most ``1/27`` of the
        first interval's displacement); with a start on a side of the terrain that overshoot
        leaves it.  Splitting an interval into ``pieces`` sub-intervals, with the states of an
        accurate integration of the same held input at the new nodes, shrinks the overshoot by
        ``pieces^4`` without changing the flight (inputs, node states, duration).
        """
        from ..trajectory import Trajectory

        lo, hi = self._box()
        t, X, U = traj.t, traj.x, traj.u
        n = len(t) - 1
        frac = np.array([0.2, 0.4, 0.6, 0.8])
        tq = (t[:-1, None] + frac[None, :] * np.diff(t)[:, None]).ravel()
        P = traj.sample(tq)[:, 0:3].reshape(n, len(frac), 3)
        bad = np.any((P < lo - 1e-9) | (P > hi + 1e-9), axis=(1, 2))
        bad[0] = bad[-1] = True
        if not np.any(bad):
            return traj
        model = traj.model
        rhs = model.numeric_rhs()
        quad = model.kind is ModelKind.QUADROTOR
        nt, nxs, nus = [t[:1]], [X[:1]], []
        for k in range(n):
            if not bad[k]:
                nt.append(t[k + 1:k + 2])
                nxs.append(X[k + 1:k + 2])
                nus.append(U[k:k + 1])
                continue
            h = (t[k + 1] - t[k]) / pieces
            xi = X[k].copy()
            sub = []
            for _ in range(pieces - 1):
                for _ in range(16):
                    k1 = rhs(xi, U[k])
                    k2 = rhs(xi + h / 32 * k1, U[k])
                    k3 = rhs(xi + h / 32 * k2, U[k])
                    k4 = rhs(xi + h / 16 * k3, U[k])
                    xi = xi + h / 96 * (k1 + 2 * k2 + 2 * k3 + k4)
                if quad:
                    xi[6:10] /= np.linalg.norm(xi[6:10])
                sub.append(xi.copy())
            nt.append(t[k] + h * np.arange(1, pieces))
            nt.append(t[k + 1:k + 2])
            nxs.append(np.array(sub))
            nxs.append(X[k + 1:k + 2])
            nus.append(np.repeat(U[k:k + 1], pieces, axis=0))
        return Trajectory(np.concatenate(nt), np.concatenate(nxs), np.concatenate(nus), model)

    def _evaluate(self, traj: Any, w: Objective, budget: bool) -> tuple[float, float, float, float]:
        per = w.per.value
        risk = float(traj.exposure(self.problem.zones, "profile", per).total) \
            if len(self.problem.zones) else 0.0
        T = traj.duration
        E = float(traj.energy())
        return risk, T, E, self._objective(w, budget, risk, T, E)

    def _verify(self, traj: Any):
        from ..trajectory import verify

        return verify(traj, terrain=self.problem.terrain, altitude=self.altitude_band,
                      reset=traj.model.kind is ModelKind.QUADROTOR, rtol=1e-9, atol=1e-9)

    def _track(self, traj: Any) -> np.ndarray:
        n = int(min(20000, max(200, math.ceil(traj.length / max(min(self.r_min, 1e9) / 8, 1e-3)))))
        return traj.sample(np.linspace(traj.t[0], traj.t[-1], n))[:, 0:2]

    # -- seeds ---------------------------------------------------------------------------------
    def _geometric_cost(self, path: Any, w: Objective) -> float:
        """Objective estimate of a geometric path flown at 70 % of top speed (seed pruning)."""
        from ..exposure import path_exposure
        from ..geometry import Path

        if isinstance(path, Path):
            L = path.length
        else:
            pts = np.asarray(path, dtype=float)
            L = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        v = 0.7 * self.vehicle.max_speed
        T = L / v
        R = 0.0
        if len(self.problem.zones) and w.risk > 0:
            R = float(path_exposure(path, self.problem.zones, metric="profile").total)
            if w.per is Per.TIME:
                R /= v
        from .energy import hover_power

        return w.risk * R + w.time * T + w.energy * hover_power(self.vehicle) * T

    def _make_seeds(self, seeds: Any, stats: dict, w: Objective | None = None,
                    budget: bool = False) -> list[_Seed]:
        from ..geometry import Arc, Path, Straight
        from ..trajectory import Trajectory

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
            if name not in self._paths:
                self._paths[name] = dict(_seed_paths(self.problem, [name], self.clearance)
                                         ).get(name)
            if self._paths[name] is not None:
                paths.append((name, self._paths[name]))
        if auto and w is not None and not budget and len(paths) > 1:
            # drop seeds far worse than the best by a cheap estimate (before smoothing them):
            # long boundary-following detours are dominated by the safest path
            costs = [self._geometric_cost(pth, w) for _, pth in paths]
            best = min(costs)
            rank = np.argsort(costs)
            keep = set(rank[:_SEED_KEEP].tolist())
            kept = [(n, pth) for i, ((n, pth), c) in enumerate(zip(paths, costs))
                    if c <= _SEED_PRUNE * best or i in keep or n in ("straight", "rectilinear")]
            if len(kept) < len(paths):
                logger.info("seeds dropped (estimate > %g x best): %s", _SEED_PRUNE,
                            sorted({n for n, _ in paths} - {n for n, _ in kept}))
            paths = kept
        items = []
        for name, pth in paths:
            if name in self._seeds:
                out.append(self._seeds[name])
            else:
                items.append((name, pth))
        items.extend(user)
        for name, path in items:
            try:
                if isinstance(path, Trajectory):
                    traj, msg = path, "given"
                else:
                    traj, msg = _smooth_seed(path, self.model, self.problem, self.clearance,
                                             max_length=_SMOOTH_MAX_LENGTH * max(
                                                 self.ref_length, 1e-9))
            except Exception as exc:  # a seed that cannot be smoothed is skipped
                logger.warning("seed %r could not be smoothed: %s: %s", name,
                               type(exc).__name__, exc)
                continue
            seed = _Seed(name, traj, path, msg)
            seed.way = way_round(self._track(traj), self.problem)
            if not name.startswith("user-"):
                self._seeds[name] = seed
            out.append(seed)
        stats["seed_time"] += _time.perf_counter() - t0
        return out

    def _seed_eligible(self, seed: _Seed) -> bool:
        """A seed can be returned: it starts as the problem does and passes verify."""
        if self.start_velocity is not None:
            return False
        if seed.trajectory.model != self.model:
            return False
        if seed._report is None:
            seed._report = self._verify(seed.trajectory)
        return bool(seed._report.ok)

    # -- solving -----------------------------------------------------------------------------
    def solve(self, weights: Any = None, *, per: Any = None, warm_start: Any = None,
              risk_budget: float | None = None, seeds: Any = "auto",
              executor: Any = None, progress: Any = None) -> PlanResult:
        """Solve the NLP for some weights (or a risk budget), cold (multi-start) or warm.

        Parameters
        ----------
        weights : mapping, Objective or None
            ``{"risk": ..., "time": ..., "energy": ...}`` overriding the problem's objective
            (missing keys keep the problem's values), or an :class:`~riskopt.problem.Objective`.
        per : {"distance", "time"}, optional, keyword-only
            Risk per distance or per time (default: the weights', else the problem's).
        warm_start : PlanResult or Trajectory, optional, keyword-only
            Start from this solution instead of the seeds (a single solve at the final
            smoothing, primal-dual warm start when it came from this planner).  The result is
            never worse than the warm start itself under the new weights.
        risk_budget : float, optional, keyword-only
            Epsilon-constraint solve: minimise ``w_time T + w_energy E`` subject to smoothed
            risk ``<= risk_budget`` (the risk weight is ignored).  ``budget_met`` says whether
            the exact risk meets it.
        seeds : "auto", a seed name, or a sequence, keyword-only
            Seed names from :data:`SEED_NAMES`, Paths / polylines (smoothed here) or
            Trajectories; ignored with ``warm_start``.
        executor : concurrent.futures.Executor, optional, keyword-only
            Solve the distinct seeds in parallel (each worker builds its own NLPs once).
        progress : callable ``(done, total) -> None``, optional, keyword-only
            Called as the multi-start's solves finish (exploration of each distinct seed,
            then the final polish of each kept one; ``total`` grows once the kept ones are
            known); a warm solve reports ``(1, 1)`` at its end.

        Returns
        -------
        PlanResult

        Raises
        ------
        RiskoptTypeError
            ``progress`` or ``warm_start`` of the wrong type (before any solve).

        Examples
        --------
        >>> from riskopt.problem import Problem
        >>> p = Problem("hop", [], start=[0, 0], goal=[10, 0], altitude=5)
        >>> planner = Planner(p, model="point-mass", nodes=10)
        >>> fast = planner.solve(weights={"time": 1.0, "energy": 0.0})
        >>> frugal = planner.solve(weights={"time": 1.0, "energy": 0.01}, warm_start=fast)
        >>> bool(frugal.energy <= fast.energy + 1e-6), bool(frugal.time >= fast.time - 1e-6)
        (True, True)
        """
        t_start = _time.perf_counter()
        if progress is None:
            tick = _no_progress
        elif callable(progress):
            tick = progress
        else:
            raise RiskoptTypeError(f"progress must be a callable (done, total) -> None, or None; "
                                   f"got {progress!r} ({type(progress).__name__})")
        w = self._weights(weights, per)
        budget = None if risk_budget is None else nonnegative(risk_budget, "risk_budget")
        is_budget = budget is not None
        if is_budget and w.time == 0 and w.energy == 0:
            raise ValidationError("weights", "must have a positive time or energy weight with "
                                  "risk_budget (the risk weight is ignored)", w.to_dict())
        stats = {"iterations": 0, "solve_time": 0.0, "build_time": 0.0, "seed_time": 0.0,
                 "solves": 0, "refinements": 0}
        candidates: list[Candidate] = []
        if warm_start is not None:
            attempts, seed_list, complete = self._warm(warm_start, w, budget, stats, candidates)
            tick(1, 1)
        else:
            attempts, seed_list, complete = self._cold(seeds, w, budget, stats, candidates,
                                                       executor, tick)
        return self._finish(attempts, seed_list, complete, w, budget, stats, candidates,
                            t_start)

    def budget_excess(self, risk: float, budget: float) -> float:
        """How far an exact risk breaks a risk budget beyond the tolerance; 0 when it meets it.

        The one tolerance of every budget decision (``budget_met``, the ranking of budget
        solves, :func:`~riskopt.sweep.sweep` counting a point as meeting a budget): relative
        ``1e-6`` plus ``1e-9 w r²`` of the problem's largest zone (its risk scale).

        Parameters
        ----------
        risk : float
            An exact risk (as in :attr:`PlanResult.risk`).
        budget : float
            The risk budget.

        Returns
        -------
        float
            ``max(0, risk - budget (1 + 1e-6) - 1e-9 w r²)``, in units of risk.

        Examples
        --------
        >>> from riskopt.problem import Problem
        >>> from riskopt.zones import CircleZone
        >>> p = Problem("one", [CircleZone([10, 0.5], 2.0)], start=[0, 0], goal=[20, 0])
        >>> planner = Planner(p, model="point-mass", nodes=10)       # no solve
        >>> planner.budget_excess(1.0, 1.0), planner.budget_excess(1.0 + 1e-7, 1.0)
        (0.0, 0.0)
        >>> round(planner.budget_excess(1.5, 1.0), 6)
        0.499999
        """
        return max(0.0, float(risk) - float(budget) * (1 + 1e-6) - 1e-9 * self._wr2)

    def _record(self, stats: dict, raw: _Raw) -> None:
        stats["build_time"] += raw.build_time
        stats["iterations"] += raw.iterations
        stats["solve_time"] += raw.time
        stats["solves"] += 1

    def _seed_candidate(self, seed: _Seed, w: Objective, budget: bool) -> Candidate:
        risk = seed.exposure(self.problem.zones, w.per.value) if len(self.problem.zones) else 0.0
        T = seed.trajectory.duration
        E = float(seed.trajectory.energy())
        obj = self._objective(w, budget, risk, T, E)
        return Candidate(seed.name, seed.way, seed.trajectory.model.kind.value, "seed", "seed",
                         True, obj, risk, T, E, 0, 0.0,
                         None if seed._report is None else bool(seed._report.ok),
                         seed.trajectory)

    def _cold(self, seeds: Any, w: Objective, budget: float | None, stats: dict,
              candidates: list, executor: Any, tick: Any):
        is_budget = budget is not None
        seed_list = self._make_seeds(seeds, stats, w, is_budget)
        if not seed_list:
            raise ValidationError("seeds", "gave no usable seed (every planner or smoothing "
                                  "failed; see the log)", seeds)
        seed_cands = [self._seed_candidate(s, w, is_budget) for s in seed_list]
        # merge seeds that go round the zones the same way
        best: dict[tuple, int] = {}
        for i, c in enumerate(seed_cands):
            key = c.way_round
            if key not in best or c.objective < seed_cands[best[key]].objective:
                best[key] = i
        distinct = sorted(best.values(), key=lambda i: seed_cands[i].objective)
        logger.info("%d seeds, %d distinct ways round", len(seed_list), len(distinct))
        candidates.extend(seed_cands)
        # exploration
        explore_model = make_model(self.explore_kind, self.vehicle)
        Ne = self.explore_nodes
        same = explore_model.kind is self.model.kind and Ne == self.nodes
        tasks = []
        T_est = float(np.median([seed_list[i].trajectory.duration for i in distinct]))
        spec = self._spec(explore_model.kind, Ne, w.per.value, T_est)
        if self.subsamples is None and spec.subsamples > _EXPLORE_MAX_M:
            spec = replace(spec, subsamples=_EXPLORE_MAX_M)
        for i in distinct:
            seed = seed_list[i]
            T_s = seed.trajectory.duration
            X, U = _resample(seed.trajectory, explore_model, Ne)
            j_ref = max(seed_cands[i].objective, 1e-9)
            reg = _LIFT_REG if (explore_model.kind is ModelKind.POINT_MASS
                                and self.model.kind is ModelKind.QUADROTOR) else 0.0
            kappas = _EXPLORE_KAPPAS + ((_FINAL_KAPPA,) if same else ())
            bc = self._bc(explore_model, risk_budget=budget)
            tasks.append(_Task(spec, self.options, X, U, T_s, bc, kappas,
                               self._params(w, is_budget, j_ref, kappas[0], reg)))
        total = len(tasks) + 1                         # at least one final polish
        tick(0, total)
        results = []
        if executor is not None and len(tasks) > 1:
            futures = [executor.submit(_run_task, t) for t in tasks]
            for f in futures:
                results.append(f.result())
                tick(len(results), total)
        else:
            for t in tasks:
                results.append(_run_task(t, self._cache))
                tick(len(results), total)
        attempts: list[_Attempt] = []
        complete = True
        for i, task, res in zip(distinct, tasks, results):
            stats["build_time"] += res.build_time
            for raw in res.raws:
                self._record(stats, raw)
            raw = res.raws[-1]
            traj = self._trajectory(task.spec, raw.w)
            risk, T, E, obj = self._evaluate(traj, w, is_budget)
            p_last = task.p.copy()
            p_last[_P_KAPPA] = task.kappas[-1]
            est = res.estimate
            att = _Attempt(seed_list[i].name, "explore", task.spec, raw, p_last, task.kappas[-1],
                           traj, risk, T, E, obj, way_round(self._track(traj), self.problem),
                           est, None, sum(r.iterations for r in res.raws),
                           sum(r.time for r in res.raws))
            if not raw.success:
                complete = False
            attempts.append(att)
            candidates.append(self._candidate(att, "explore"))
        ok = [a for a in attempts if a.raw is not None and a.raw.success] or attempts
        # choose what to polish (a budget broken by less than the refinement corrects counts
        # as met here: the exploration's smoothed risk is coarser than the final one's)
        ok.sort(key=lambda a: self._rank_explore(a, budget))
        keep: list[_Attempt] = []
        seen: set = set()
        for a in ok:
            if a.way in seen:
                continue
            first = self._rank_explore(keep[0], budget) if keep else None
            if first is not None and (self._rank_explore(a, budget)[0] != first[0] or
                                      self._rank_explore(a, budget)[1]
                                      > _KEEP_RATIO * max(first[1], 1e-12)):
                break
            keep.append(a)
            seen.add(a.way)
            if len(keep) >= _KEEP_MAX:
                break
        finals = []
        total = len(tasks) + len(keep)
        for a in keep:
            if same:
                finals.append(self._refine(a, w, budget, stats))
            else:
                X, U = _resample(a.trajectory, self.model, self.nodes)
                spec = self._spec(self.model.kind, self.nodes, w.per.value, a.time)
                nlp = self._nlp(spec, stats)
                p = self._params(w, is_budget, max(a.objective, 1e-9), _FINAL_KAPPA)
                bc = self._bc(self.model, risk_budget=budget)
                bounds = nlp.bounds(bc)
                w0 = nlp.pack(X, U, a.time)
                raw = nlp.solve(w0, p, bounds, polish=True)
                if not raw.success:
                    self._record(stats, raw)
                    raw = nlp.solve(w0, p, bounds)      # from IPOPT's default barrier
                self._record(stats, raw)
                traj = self._trajectory(spec, raw.w)
                risk, T, E, obj = self._evaluate(traj, w, is_budget)
                b = _Attempt(a.seed, "final", spec, raw, p, _FINAL_KAPPA, traj, risk, T, E, obj,
                             way_round(self._track(traj), self.problem),
                             nlp.estimate(raw.w, p), None, raw.iterations, raw.time)
                finals.append(self._refine(b, w, budget, stats))
            if not finals[-1].raw.success:
                complete = False
            tick(len(tasks) + len(finals), total)
        for f in finals:
            candidates.append(self._candidate(f, "final"))
        return finals, seed_list, complete

    def _warm(self, warm_start: Any, w: Objective, budget: float | None, stats: dict,
              candidates: list):
        from ..trajectory import Trajectory

        is_budget = budget is not None
        raw0 = None
        if isinstance(warm_start, PlanResult):
            traj0 = warm_start.trajectory
            info = warm_start._warm
            if info is not None and info.get("planner") is self:
                raw0 = info
        elif isinstance(warm_start, Trajectory):
            traj0 = warm_start
        else:
            raise RiskoptTypeError(f"warm_start must be a PlanResult or a Trajectory, got "
                                   f"{type(warm_start).__name__}")
        seed = _Seed("warm-start", traj0)
        seed.way = way_round(self._track(traj0), self.problem)
        if isinstance(warm_start, PlanResult) and warm_start.trajectory is traj0:
            if warm_start.report is not None and warm_start._warm is not None and \
                    warm_start._warm.get("planner") is self:
                seed._report = warm_start.report          # verified with these limits
            seed._exposure[warm_start.weights.per.value] = warm_start.risk
        sc = self._seed_candidate(seed, w, is_budget)
        candidates.append(sc)
        if raw0 is not None and raw0["spec"].per == w.per.value:
            spec = raw0["spec"]
            kappa = raw0["kappa"]
            backoff = raw0["backoff"]
            rotation = raw0.get("rotation")
            nlp = self._nlp(spec, stats)
            w0, lam_x, lam_g = raw0["w"], raw0["lam_x"], raw0["lam_g"]
            if (raw0["budget"] is None) != (budget is None):
                lam_x = lam_x.copy()
                lam_x[nlp.i_C + nlp.N] = 0.0
        else:
            spec = self._reuse(self._spec(self.model.kind, self.nodes, w.per.value,
                                          traj0.duration))
            kappa, backoff, rotation = _FINAL_KAPPA, None, None
            nlp = self._nlp(spec, stats)
            X, U = _resample(traj0, self.model, self.nodes)
            w0, lam_x, lam_g = nlp.pack(X, U, traj0.duration), None, None
        # the previous solve's objective scale keeps its multipliers consistent
        j_ref = 1.0 / raw0["p"][_P_JS] if raw0 is not None else max(sc.objective, 1e-9)
        p = self._params(w, is_budget, j_ref, kappa)
        bounds = nlp.bounds(self._bc(self.model, backoff=backoff, risk_budget=budget,
                                     rotation=rotation))
        raw = nlp.solve(w0, p, bounds, lam_x=lam_x, lam_g=lam_g)
        if not raw.success and lam_x is not None:
            self._record(stats, raw)
            raw = nlp.solve(w0, p, bounds)          # retry cold
        self._record(stats, raw)
        traj = self._trajectory(spec, raw.w)
        risk, T, E, obj = self._evaluate(traj, w, is_budget)
        a = _Attempt("warm-start", "final", spec, raw, p, kappa, traj, risk, T, E, obj,
                     way_round(self._track(traj), self.problem), nlp.estimate(raw.w, p),
                     None, raw.iterations, raw.time, backoff=backoff, rotation=rotation)
        a = self._refine(a, w, budget, stats)
        candidates.append(self._candidate(a, "final"))
        return [a], [seed], bool(a.raw.success)

    def _rank_explore(self, a: _Attempt, budget: float | None) -> tuple:
        """:meth:`_rank` with a budget broken by at most 2 % (plus ``1e-3 w r²``) as met: the
        refinement of a polished solution tightens the NLP's budget by such gaps."""
        if budget is None:
            return (0, a.objective)
        over = self.budget_excess(a.risk, budget)
        slack = _MISMATCH_REL * budget + _MISMATCH_ABS * self._wr2
        return (0, a.objective) if over <= slack else (1, over)

    def _rank(self, a: _Attempt, budget: float | None) -> tuple:
        if budget is None:
            return (0, a.objective)
        over = self.budget_excess(a.risk, budget)
        return (0, a.objective) if over <= 0 else (1, over)

    def _mismatch(self, a: _Attempt, w: Objective, budget: float | None) -> bool:
        """The NLP's risk estimate differs from the exact risk by more than 2 % ... and matters.

        A difference matters when it moves the objective by more than 0.1 % (weights), or when
        the exact risk breaks the budget or differs from it by more than 2 % of it (budget).
        Below ``1e-3 w r²`` of the largest zone (0.1 % of a central crossing) it never matters
        (zero-risk paths, whose estimate is the smoothing's tail near the zones).
        """
        d = abs(a.estimate - a.risk)
        if not math.isfinite(d):
            return True
        if budget is not None and self.budget_excess(a.risk, budget) > 0:
            # the NLP met its (smoothed) budget but the exact risk breaks it, even by less
            # than the 2 % tolerance: it matters (the solution is not admissible), so refine
            # (halve kappa, tighten the NLP's budget by the gap)
            return True
        if d <= _MISMATCH_REL * a.risk + _MISMATCH_ABS * self._wr2:
            return False
        if budget is not None:
            return d > _MISMATCH_REL * max(budget, a.risk)
        return w.risk * d > _RESOLUTION * max(a.objective, 1e-12)

    def _mismatch_causes(self, a: _Attempt, w: Objective) -> tuple[bool, bool]:
        """Which zones' part of a mismatching risk estimate is off: ``(step, smooth)``.

        The NLP's estimate and the exact risk are split alike (step densities: uniform circles
        and polygons; smooth ones: linear and quadratic circles).  A part is off when it
        differs by more than its share of the :meth:`_mismatch` tolerance (2 % of the part's
        exact risk plus ``1e-3 w r²`` of its largest zone); when neither is (the whole differs,
        or the exact risk breaks the budget, within the parts' tolerances), the part farther
        out of its tolerance is blamed.  A problem with one kind blames that kind.
        """
        has = (bool(np.any(self._step_zones)), bool(np.any(~self._step_zones)))
        if not all(has):
            return has if any(has) else (False, True)
        if a.risk_parts is None:
            per_zone = a.trajectory.exposure(self.problem.zones, "profile",
                                             w.per.value).per_zone
            a.risk_parts = (float(math.fsum(per_zone[self._step_zones])),
                            float(math.fsum(per_zone[~self._step_zones])))
        ratios = []
        for est, exact, wr2 in zip(a.estimate_parts, a.risk_parts, self._wr2_parts):
            d = abs(est - exact)
            ratios.append(d / (_MISMATCH_REL * exact + _MISMATCH_ABS * wr2)
                          if math.isfinite(d) else math.inf)
        off = (ratios[0] > 1, ratios[1] > 1)
        if any(off):
            return off
        return (ratios[0] >= ratios[1], ratios[1] > ratios[0])

    def _refine(self, a: _Attempt, w: Objective, budget: float | None, stats: dict) -> _Attempt:
        """Re-solve until verified, the 2 % risk check and the sample spacing hold."""
        is_budget = budget is not None
        n_zones = max(1, len(self._circles) + len(self._polygons))
        for _ in range(_MAX_REFINEMENTS + 1):
            if a.report is None:
                a.report = self._verify(a.trajectory)
            if a.raw is None or not a.raw.success:
                return a                   # nothing to refine: the fallback logic decides
            mismatch = self._mismatch(a, w, budget)
            spacing = self._spacing(a)
            dyn_bad = any(v.limit.startswith(("dynamics.", "integration"))
                          for v in a.report.violations)
            lim_bad = (not a.report.ok) and not dyn_bad
            if not (mismatch or spacing or not a.report.ok) or a.refinements >= _MAX_REFINEMENTS:
                if mismatch:
                    logger.info("risk estimate %.6g differs from the exact %.6g after %d "
                                "refinements", a.estimate, a.risk, a.refinements)
                return a
            spec = a.spec
            kappa = a.kappa
            backoff = a.backoff
            m_cap = max(spec.subsamples, 40000 // (spec.nodes * n_zones))
            steps_off, smooth_off = self._mismatch_causes(a, w) if mismatch else (False, False)
            if steps_off and spec.subsamples < m_cap:
                # the step densities' part (uniform circles, polygons): the midpoint rule's
                # error is about a sample spacing per boundary crossing, far above the
                # smoothing's; a sharper step would only alias between the samples, so
                # sample more instead
                spacing = True
            elif steps_off:
                smooth_off = True          # as many samples as allowed: sharpen the steps
            if smooth_off:
                # the smooth densities' part (linear, quadratic): the smoothing's error
                kappa = kappa / 2
            if spacing:
                spec = replace(spec, subsamples=min(2 * spec.subsamples, m_cap))
            rotation = a.rotation if a.rotation is not None else _ROTATION
            if dyn_bad:
                # RK4 error: for the quadrotor first turn the attitude less per interval (no
                # rebuild), then use more sub-steps (the point mass has no attitude)
                if spec.kind == ModelKind.QUADROTOR.value and rotation > _ROTATION / 3:
                    rotation = rotation / 2
                else:
                    spec = replace(spec, steps=min(2 * spec.steps, 8))
            if lim_bad:
                if backoff is None:
                    backoff = _BACKOFF_QUAD if a.spec.kind == ModelKind.QUADROTOR.value \
                        else _BACKOFF
                backoff = min(backoff * 5, 0.05)
            logger.info("refining (%s%s%s%s): M=%d, steps=%d, kappa=%.3g, backoff=%s",
                        "step-zone risk " if steps_off else "",
                        "smooth-zone risk " if smooth_off else "", "spacing " if spacing else "",
                        "verify: " + "; ".join(str(v) for v in a.report.violations[:2])
                        if not a.report.ok else "", spec.subsamples, spec.steps, kappa, backoff)
            stats["refinements"] += 1
            new = self._nlp(spec, stats)
            p = a.p.copy()
            p[_P_KAPPA] = kappa
            bud = a.budget_nlp if a.budget_nlp is not None else budget
            if budget is not None and self.budget_excess(a.risk, budget) > 0:
                # the smoothed risk underestimates here: tighten the NLP's budget by the gap
                bud = max(bud - 1.2 * (a.risk - budget), 0.0)
            bounds = new.bounds(self._bc(new.model, backoff=backoff, risk_budget=bud,
                                         rotation=rotation))
            raw = new.solve(a.raw.w, p, bounds, lam_x=a.raw.lam_x, lam_g=a.raw.lam_g)
            self._record(stats, raw)
            if not raw.success:
                raw2 = new.solve(a.raw.w, p, bounds)
                self._record(stats, raw2)
                raw = raw2 if raw2.success or not raw.success else raw
            traj = self._trajectory(spec, raw.w)
            risk, T, E, obj = self._evaluate(traj, w, is_budget)
            a = _Attempt(a.seed, a.stage, spec, raw, p, kappa, traj, risk, T, E, obj,
                         way_round(self._track(traj), self.problem), new.estimate(raw.w, p),
                         None, a.iterations + raw.iterations, a.solve_time + raw.time,
                         a.refinements + 1, backoff, bud, rotation)
        return a  # pragma: no cover - loop always returns

    def _spacing(self, a: _Attempt) -> bool:
        """Whether risk samples of some interval are more than half the smallest zone apart."""
        if not math.isfinite(self.r_min):
            return False
        tr = _traj_from(a.spec, a.raw.w) if a.raw is not None else a.trajectory
        step = np.linalg.norm(np.diff(tr.positions[:, 0:2], axis=0), axis=1)
        speed_bound = 0.5 * (np.linalg.norm(tr.velocities[:-1, 0:2], axis=1)
                             + np.linalg.norm(tr.velocities[1:, 0:2], axis=1)) * np.diff(tr.t)
        dist = np.maximum(step, speed_bound)
        return bool(np.max(dist) / a.spec.subsamples > 0.5 * self.r_min)

    def _candidate(self, a: _Attempt, stage: str) -> Candidate:
        return Candidate(a.seed, a.way, a.trajectory.model.kind.value, stage,
                         a.raw.status if a.raw is not None else "seed",
                         bool(a.raw.success) if a.raw is not None else True, a.objective, a.risk,
                         a.time, a.energy, a.iterations, a.solve_time,
                         None if a.report is None else bool(a.report.ok), a.trajectory)

    def _finish(self, attempts: list, seed_list: list, complete: bool, w: Objective,
                budget: float | None, stats: dict, candidates: list, t_start: float) -> PlanResult:
        is_budget = budget is not None
        verified = []
        for a in attempts:
            if a.report is None:
                a.report = self._verify(a.trajectory)
            if a.report.ok:
                verified.append(a)
        verified.sort(key=lambda a: self._rank(a, budget))
        best = verified[0] if verified else None
        # the guarantee: never worse than the best seed
        seed_cands = [(self._seed_candidate(s, w, is_budget), s) for s in seed_list]
        seed_cands.sort(key=lambda cs: self._rank_c(cs[0], budget))
        fallback = None
        for c, s in seed_cands:
            if best is not None and self._rank_c(c, budget) >= self._rank(best, budget):
                break
            if self._seed_eligible(s):
                fallback = (c, s)
                break
        message = ""
        kept = None
        if (fallback is not None and best is not None and best.raw.success
                and fallback[1].name == "warm-start" and budget is None
                and best.objective <= fallback[0].objective * (1 + _RESOLUTION) + 1e-12):
            # IPOPT converged to its warm start, or to a point worse than it by less than the
            # smoothed risk's resolution (the smoothing's tail outside the zones costs a little
            # time for no exact risk): the warm start's own trajectory is returned (never
            # worse), with IPOPT's multipliers for the next warm start
            kept, fallback = fallback, None
        if fallback is not None:
            c, s = fallback
            status = PlanStatus.FALLBACK
            traj, report = s.trajectory, s._report
            risk, T, E, obj = c.risk, c.time, c.energy, c.objective
            seed, way, est = s.name, s.way, math.nan
            ret = "seed"
            message = ("no verified NLP solution" if best is None else
                       f"the seed {s.name!r} beats every NLP solution") + "; returning the seed"
            warm = None
        elif best is not None:
            traj, report = best.trajectory, best.report
            risk, T, E, obj = best.risk, best.time, best.energy, best.objective
            seed, way, est = best.seed, best.way, best.estimate
            ret = best.raw.status
            mismatch = self._mismatch(best, w, budget)
            if not best.raw.success:
                status = PlanStatus.SUBOPTIMAL
            elif complete and not mismatch and all(
                    a.raw is not None and a.raw.success for a in attempts):
                status = PlanStatus.OPTIMAL
            else:
                status = PlanStatus.LOCALLY_OPTIMAL
            if best.raw.success:       # ready for warm re-solves (sweeps): build it now
                nlp_best = self._nlp(best.spec, stats)
                if nlp_best._warm_solver is None:
                    tb = _time.perf_counter()
                    nlp_best.warm_solver()
                    stats["build_time"] += _time.perf_counter() - tb
            if kept is not None:
                c, s = kept
                traj, report = s.trajectory, s._report or self._verify(s.trajectory)
                risk, T, E, obj = c.risk, c.time, c.energy, c.objective
                rel = best.objective / max(c.objective, 1e-300) - 1
                if rel <= _SAME_POINT:
                    message = ("IPOPT converged to the warm start (objective within "
                               f"{_SAME_POINT:g}); returning the warm start's trajectory")
                else:
                    if status is PlanStatus.OPTIMAL:
                        status = PlanStatus.LOCALLY_OPTIMAL
                    message = (f"IPOPT's converged point is {100 * rel:.2g} % worse than its "
                               "warm start in the exact objective, within the smoothed risk's "
                               f"{100 * _RESOLUTION:g} % resolution; returning the warm "
                               "start's trajectory")
            warm = {"planner": self, "spec": best.spec, "w": best.raw.w, "lam_x": best.raw.lam_x,
                    "lam_g": best.raw.lam_g, "kappa": best.kappa, "backoff": best.backoff,
                    "rotation": best.rotation,
                    "p": best.p,
                    "budget": budget}
        else:
            # nothing verified, no eligible seed: the least-bad attempt
            pool = attempts or []
            a = min(pool, key=lambda a: self._rank(a, budget)) if pool else None
            status = PlanStatus.FAILED
            if a is not None:
                traj, report = a.trajectory, a.report
                risk, T, E, obj = a.risk, a.time, a.energy, a.objective
                seed, way, est, ret = a.seed, a.way, a.estimate, a.raw.status
            else:  # pragma: no cover - attempts always exist
                s = seed_list[0]
                c = self._seed_candidate(s, w, is_budget)
                traj, report = s.trajectory, self._verify(s.trajectory)
                risk, T, E, obj = c.risk, c.time, c.energy, c.objective
                seed, way, est, ret = s.name, s.way, math.nan, "seed"
            message = "no trajectory passed verify: " + "; ".join(str(v) for v in
                                                                   report.violations[:3])
            warm = None
        met = None
        if is_budget:
            met = self.budget_excess(risk, budget) <= 0
            if not met and status is not PlanStatus.FALLBACK and status is not PlanStatus.FAILED:
                status = PlanStatus.BUDGET_EXCEEDED
        st = SolverStats(stats["iterations"], stats["solve_time"], stats["build_time"],
                         stats["seed_time"], _time.perf_counter() - t_start, stats["solves"], ret,
                         stats["refinements"])
        res = PlanResult(traj, status, risk, T, E, float(traj.length), obj, w, seed, way,
                         tuple(candidates), st, report, est, budget, met, self.nodes, message,
                         warm)
        logger.info("plan %s: %r", self.problem.name, res)
        return res

    def _rank_c(self, c: Candidate, budget: float | None) -> tuple:
        if budget is None:
            return (0, c.objective)
        over = self.budget_excess(c.risk, budget)
        return (0, c.objective) if over <= 0 else (1, over)


# ============================================================================ worker tasks


def _no_progress(done: int, total: int) -> None:
    """The default ``progress`` of :meth:`Planner.solve`: report nothing."""


def _traj_from(spec: _Spec, wv: np.ndarray):
    """The Trajectory of an NLP solution vector."""
    from ..trajectory import Trajectory

    model = make_model(spec.kind, spec.vehicle)
    nx, nu, N = model.nx, model.nu, spec.nodes
    X = np.array(wv[: nx * (N + 1)], dtype=float).reshape(N + 1, nx)
    U = np.array(wv[nx * (N + 1): nx * (N + 1) + nu * N], dtype=float).reshape(N, nu)
    T = float(wv[nx * (N + 1) + nu * N])
    if model.kind is ModelKind.QUADROTOR:
        X[:, 6:10] /= np.linalg.norm(X[:, 6:10], axis=1, keepdims=True)
    return Trajectory(np.linspace(0.0, T, N + 1), X, U, model)


@dataclass(frozen=True)
class _Task:
    """A continuation run from one seed (picklable, for executors)."""

    spec: _Spec
    options: dict
    X: np.ndarray
    U: np.ndarray
    T: float
    bc: _Bounds
    kappas: tuple
    p: np.ndarray


@dataclass(frozen=True)
class _TaskResult:
    raws: tuple
    build_time: float
    estimate: tuple           # (step, smooth), see _NLP.estimate


def _run_task(task: _Task, cache: dict | None = None) -> _TaskResult:
    """Continuation solves of one seed: each ``kappa`` warm started from the previous."""
    nlp = _get_nlp(task.spec, task.options, cache)
    build = nlp.build_time if getattr(nlp, "_fresh", False) else 0.0
    nlp._fresh = False  # type: ignore[attr-defined]
    bounds = nlp.bounds(task.bc)
    w0 = nlp.pack(task.X, task.U, task.T)
    raws: list[_Raw] = []
    lam_x = lam_g = None
    for kappa in task.kappas:
        p = task.p.copy()
        p[_P_KAPPA] = kappa
        raw = nlp.solve(w0, p, bounds, lam_x=lam_x, lam_g=lam_g)
        if not raw.success and lam_x is not None:
            raws.append(raw)
            raw = nlp.solve(w0, p, bounds)
        raws.append(raw)
        if raw.success or lam_x is None:
            w0, lam_x, lam_g = raw.w, raw.lam_x, raw.lam_g
    p = task.p.copy()
    p[_P_KAPPA] = task.kappas[-1]
    return _TaskResult(tuple(raws), build, nlp.estimate(raws[-1].w, p))


# ============================================================================ plan


def plan(problem: Problem, *, model: Any = "quadrotor", weights: Any = None, per: Any = None,
         nodes: int | None = None, seeds: Any = "auto",
         solver_options: Mapping[str, Any] | None = None, executor: Any = None,
         progress: Any = None, **options: Any) -> PlanResult:
    """Plan a trajectory: ``Planner(problem, ...).solve(weights, ...)`` (see :class:`Planner`).

    Parameters
    ----------
    problem : Problem
    model : {"quadrotor", "point-mass"} or Model, keyword-only
    weights : mapping or Objective, optional, keyword-only
        Overrides of the problem's ``risk``, ``time``, ``energy`` weights.
    per : {"distance", "time"}, optional, keyword-only
    nodes : int, optional, keyword-only
    seeds : "auto", a name or a sequence, keyword-only
    solver_options : mapping, optional, keyword-only
    executor : concurrent.futures.Executor, optional, keyword-only
    progress : callable ``(done, total) -> None``, optional, keyword-only
        Progress of the multi-start (see :meth:`Planner.solve`).
    **options
        Further :class:`Planner` keywords (``max_time``, ``start_velocity``,
        ``altitude_band``, ``clearance``, ...).

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> from riskopt.problem import Problem
    >>> res = plan(Problem("hop", [], start=[0, 0], goal=[8, 0], altitude=5),
    ...            model="point-mass", nodes=10)
    >>> res.report.ok, res.status.value
    (True, 'optimal')
    """
    return Planner(problem, model=model, nodes=nodes, solver_options=solver_options,
                   **options).solve(weights, per=per, seeds=seeds, executor=executor,
                                    progress=progress)
