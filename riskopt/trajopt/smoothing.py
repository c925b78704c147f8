r"""OSQP smoothing: from geometric paths to smooth, dynamically feasible trajectories.

:func:`smooth` turns a path of straights and arcs (or a polyline) into a trajectory a quadrotor
can fly, keeping the guarantees the path had: the smoothed curve stays within ``corridor``
metres of the path *for all times*, so a path with clearance ``c`` from the zones smoothed with
``corridor <= c`` keeps zero exposure.

**Representation.**  ``m`` Bézier pieces of degree 7 in ``x, y`` (``z`` is held at
``altitude``, yaw at ``yaw``), continuous to the crackle (C⁵) at every joint, so the flat
inputs are C¹: rotor thrusts have no kinks at the joints, which the cubic-spline inputs of the
trajectory could not follow (with C⁴ joints re-simulated body rates drift by ~1e-3 rad/s there).
The pieces are also returned in ascending powers of local time
(:class:`~riskopt.trajopt.bezier.PiecewisePolynomial`, degree 7, dims ``x, y, z, yaw``: the
Crazyflie ``Poly4D`` layout the exporter copies).

**Objective.**  ``∫ |p⁽ᵏ⁾|² dt`` (``k = 4`` snap or ``3`` jerk), exact from the Bernstein Gram
matrices (:mod:`riskopt.trajopt.bezier`), plus a tie-breaker ``eps ∫|p - r|² dt`` (``r``: the
reference curve on the path; ``eps`` is ``1e-9`` of the largest snap-Hessian entry in
normalised time, reported as :attr:`SmoothResult.regularization`).  Without it the minimiser is
numerically undetermined: the snap cost of a deformation spread over the whole path is smaller
than that of a one-piece deformation by about ``m⁸`` (1e13 at 45 pieces), so two solutions with
residuals of 1e-12 differ by centimetres.  The tie-breaker raises ``∫|p⁽ᵏ⁾|²`` by 1e-6 (20-arc
benchmark path) to 3e-4 (Fig. 10 with a 3 m corridor) relative to the QP without it; weaker
ones (1e-10) leave the active-set solves too ill-conditioned to certify their optimum.

**Corridor** (:class:`Corridor`).  The path is cut into pieces, one per Bézier piece, and each
gets a convex polygon ``K_j`` lying inside the tube of radius ``corridor`` about the path; all
eight control points of piece ``j`` are constrained to ``K_j``, so by the convex-hull property
the whole continuous piece is in ``K_j``:

- around a stretch of straight: the rectangle of half-width ``corridor`` between the
  perpendiculars ("gates") at its two ends;
- around a sub-arc of radius ``R`` and sweep ``phi`` (at most 90°, and small enough that
  ``R cos(phi/2) >= R - corridor/2``): the annular sector ``R - corridor <= rho <= R +
  corridor`` between the radial gates, made convex by the tangent half-plane of the inner
  circle at mid-angle (every point beyond it is at distance ``>= R - corridor`` from the
  centre) and inscribed chords of the outer circle (every point inside is within ``R +
  corridor``); when ``corridor >= R`` the inner face is dropped;
- around a stretch spanning several tangent-continuous pieces (a very short piece is merged into
  a neighbour: a piece much shorter in time than its neighbours, with C⁵ joints and pinned
  gates, can make the QP infeasible): the rectangle about the chord of half-width ``corridor -
  delta``, ``delta <= corridor / 2`` the path's exact largest distance from the chord line (a
  point at chord coordinate ``s`` and offset ``l`` is within ``|l| + delta`` of the path point
  with the same chord coordinate).

Consecutive polygons meet at a gate (the knot lies on it: one equality row when the gates
coincide; across a corner the two gates differ and the knot lies in the polygons'
intersection, on the inside of the turn).  Faces that bound the tube are pulled in by
``1e-6 corridor`` (:attr:`Corridor.margin`), so the curve keeps at least that distance from
zones the path clears by ``corridor``.

**Speed and acceleration.**  The velocity of a piece is a Bézier curve of degree 6 with control
points ``7 (P_{i+1} - P_i) / T``; constraining them to a polygon inscribed in the disc of
radius ``v_max`` (8 faces, vertices at ±12°, ±45°, ±90°, ±150° from the piece's heading: at
least ``0.978 v_max`` along it, ``0.866 v_max`` backwards) bounds the speed of the continuous
curve.  ``a_max`` bounds the kinematic acceleration ``p''`` the same way (a regular octagon,
``>= 0.924 a_max`` in every direction).

**QP solver.**  Variables are the control points' offsets from reference points on the path
(so every row is well scaled); OSQP is called directly on sparse matrices (upper-triangular
``P``, CSC ``A``), with its inequality bounds tightened by 1e-4 of each row's scale, and, when
the durations change, updated in place (``Px``, ``Ax``, ``l``, ``u``) and warm started.  ADMM
alone stops far from the minimiser of such an ill-conditioned objective (its residuals are
small while the objective is off by 1e-3), so the QP is finished by an exact primal
active-set method (:func:`_finish`: the working set through the Schur complement of the
equality KKT matrix -- updated a row at a time from a cold start, or on one factorisation of
the KKT matrix bordered by a warm start's rows (:class:`_BorderedSet`) --, the final working
set re-solved exactly) and certified by a duality-gap bound (value-function subgradient of the
dually regularised solve) within 1e-4 of the objective's scale --
:attr:`SmoothResult.certified` says whether that succeeded; the bound's own resolution is
about 1e-5 here, while the optimum agrees with CLARABEL's (through cvxpy, in the tests and the
benchmark) to about 1e-7 relative.  The exact QP keeps the speed and acceleration polygons a
hair (1e-9 relative) inside ``v_max`` and ``a_max``, so that rounding never puts a derivative
of an optimum that lies on them outside; rows on control points fixed by the boundary
conditions are left out (constant, they would make the Schur complement singular).

**Time allocation** (the outer loop).  *Nominal allocation:* a speed profile along the path
(forward-backward passes on a grid of about 2000 cells, :func:`_profile`) that cruises at
``0.94 v_max`` (the speed polygon allows ``0.978 v_max`` along a piece), accelerates and brakes
at half the vehicle's horizontal capability ``a_cap = min(g tan(max_tilt), sqrt(f_max² - g²))``
(or ``a_max``), turns no faster than ``sqrt(a R)`` nor than the steady level turn of that
radius whose flat inputs sit at half the vehicle limits (:class:`_Turns`: a table over the
arcs' and the corners' radii, eight directions of flight -- with a constant yaw a turning
quadrotor also rotates about its thrust axis, so the rpg-quad's 0.3 rad/s yaw-rate limit caps
its arcs), and ramps from and to hover no faster than a C⁴-smoothstep ramp in the end pieces'
heading whose inputs use 85 % of the room cruising leaves (:func:`_ramp_accel`: the tilt must
build up, and towards a diagonal heading that turns the body about its thrust axis too).  The
pieces are cut from that profile (:func:`_segment`): about ``t_target`` seconds each (a 40th
of the flight, at most 1 s for short ones), the ramps into a cruise near the speed bound in
pieces that change the speed by at most a quarter of it (an end piece in hover has only three
free velocity control points; a long piece that accelerates into the cruise has a control
polygon far outside its velocity), durations graded (no piece 2.5 times longer than a
neighbour).  *Stretching:* until the flat inputs (:func:`~riskopt.trajopt.flatness.flat_state`,
16 samples per piece) meet the vehicle limits with a 3 % margin -- rotor thrusts (or the point
mass's thrust magnitude), tilt, body rates and speed --, each offending piece is stretched by
15 % more than its ratio of value to limit raised to ``1/p`` (``p = 1`` for speed, ``2`` for
the others: time scaling divides accelerations by ``lambda²``), its two neighbours on each
side by powers 0.6 and 0.3 of that; an infeasible QP stretches everything by 1.5; after a
third of ``max_iterations`` the whole allocation is stretched uniformly by the worst ratio
(every ratio decays at least like ``1/lambda``).  Slower always helps (with the ends at rest a
uniformly stretched solution stays feasible and its inputs tend to hover), so this converges
for any vehicle that can hover.  *Compression* (:class:`_Compression`), once the limits are
met: line searches from the best allocation along per-piece log time factors -- where every
ratio has slack, ``log(ratio / 0.97) / p`` with ``p`` at least the power the ratio grows with
(speed 1, tilt 2, body rate xy 3, thrust and body rate z 4 to 5), no piece compressed more
than any piece within two of it allows (the joints are C⁵: a piece's inputs follow its
neighbours' timing), nor past the fill of its own speed and acceleration polygons (the QP's
bounds), at most 30 % per step and 10 % beyond a neighbour --; a trial that misses the
limits halves the step, one that meets them is the new best (and the next search starts at
twice its step); compression ends when a full step would gain less than 1 %, or when the
halved step fails too.  Every allocation is decided on the exact
QP optimum (the ADMM curve's higher derivatives are not converged: its body rates can be off
by a factor of five); a compression trial is solved on the best allocation's active set
(:meth:`_QP.solve_active`, a few block exchanges on one factorisation), falling back to the
full solve for the first trial of at most two line searches.  With a nonzero boundary velocity
the end pieces are never longer than the duration that keeps their fixed control points inside
their polygon (:func:`_end_caps`).

*Time weight.*  With ``time_weight = rho`` there is no compression.  The nominal allocation's
global time scale is chosen first (scaling every duration by ``lambda`` scales the smoothness
cost by ``lambda^{1-2k}``, so ``lambda* = ((2k - 1) J / (rho T))^{1/(2k)}`` in closed form,
clipped to [the speed bound's minimum, 10]); it is stretched to the limits as above (the exact
finisher runs once the ADMM curve is within 15 % of them); then the per-piece durations descend
on ``J + rho T``: L-BFGS steps (memory 6; the first a diagonal Newton step with curvature
``(2k - 1)² J_j + rho T_j``) on the log durations, with the gradient of the QP's optimal value
``J*(T)`` from the envelope theorem (:meth:`_QP.duration_gradient`: the optimum's multipliers
and one matrix build, no extra solve), each trial a warm-started QP solve finished exactly and
accepted when its sampled flat inputs meet the limits and it satisfies the Armijo condition
(else the step is halved, down to 1/16); a piece within 3 % of a limit, and its two neighbours
on each side, are not shortened.  It stops when a step gains less than 0.1 % of ``J + rho T``,
when no step meets the limits, or when the budget runs out (the message says which).  On the
tests' corner path it ends 36 % below the best global scale, on the benchmark's 86-piece
Algorithm 2 path 16 % (``rho = 7 J / T``: 24 QP solves, 1.5 s) -- the nominal allocation is
shaped for flight time, not for ``J + rho T``.  Each trial's OSQP solve is capped at 1500
iterations and its finisher at 150 steps, and no piece is shortened past the fill of its speed
and acceleration polygons (a trial beyond them is infeasible).  The result is a local optimum
over the durations of the sampled-limit-feasible allocations, not a global one: the limits act
as a filter on the trials, not as constraints of the descent.  With ``rho = 0`` the global scale
is 10 and there is no descent (``J`` alone falls without bound as the flight slows down).

*Budget.*  ``max_iterations`` counts QP solves: one per allocation tried (stretching,
compression trials -- one abandoned because its active set changed too --, descent trials),
one per re-solve that certifies an allocation after the search, and the relaxed fallback's
(``infeasible``: at most two, past the budget if need be, since a result is always returned).
One solve may chain OSQP and the exact finisher (:attr:`SmoothResult.qp_iterations` counts
OSQP's iterations).  Compression keeps one solve in hand to certify its last trial.  When the
budget stops the loop before it is done (limits not met, compression or descent not finished,
a certification or a verify retry skipped), :attr:`SmoothResult.budget_exhausted` is set and
the message says so; the result is the best allocation found.

*Verification* (``verify=True``) is part of the loop.  The allocation the search settles on,
once certified, is flown through :func:`~riskopt.trajectory.verify` (``reset=True``: the
flatness inputs re-simulated per interval by ``solve_ivp``, every limit checked at and between
the nodes; the nodes are made denser, up to twice, while only re-simulation errors fail).  If it
fails, the piece where each violation is worst gets a floor on its duration -- its current one
stretched by ``1.15 max(1, excess)^(1/2)`` (``excess``: the value's distance from hover, or
zero, over the limit's), its two neighbours on each side by the powers 0.6 and 0.3 of that --
and the search runs again from there on the same budget (stretching, then compression or the
time-weight descent, neither below the floors), until an allocation passes.  The result is that
verified allocation.  A search after a failure that solves no QP (the budget ran out, or every
allocation it tried was infeasible) adds nothing: it is not relaxed (``infeasible`` is for a
first search only).  When no round's candidate passed, the first allocations that met the
sampled limits in the first and in the last round -- what a smaller budget would have
settled on -- are flown as a last resort, the cheaper first, no QP solve spent unless the
budget has one left to certify; the first to pass is the result.  Otherwise the rounds'
results are ranked by status (``optimal``, ``limits-violated``, ``inaccurate``,
``infeasible``; a candidate that failed verify counts as ``limits-violated``), then a passed
verify, then the fewest violated limits (the latest among equals).  On the tests' corner path
with the limit samples cut to the knots, ``max_iterations`` 2 to 6 now give 4.82 s and 7 or
more 4.40 s, all verified (before: 4 to 6 ``limits-violated``).  This is no guarantee that
more budget never does worse: the search's path depends on the budget (compression keeps a
solve in hand, stretching turns uniform after a third of it), and the stretched allocation a
smaller budget solves after a failure may never be solved with a larger one.  Only each
round's final candidate (and the last resort's at most two) is re-simulated: verify costs far
more than a QP solve (1 to 2 s for the benchmark's 99 s, 4700-node flight, against about 0.3 s
for the whole smoothing), so a call whose first candidate passes costs one verify.  Without
``verify`` the loop decides on the sampled flat inputs alone (16 samples per piece, at most
0.05 s apart on the longest, with the 3 % margin; every flight of the paper study's 264
geometric runs passes verify with it).

**Statuses** (:class:`SmoothStatus`): ``optimal`` (the QP for the final durations is solved --
certified, or to OSQP's tolerance if the message says so --, its corridor, speed and
acceleration constraints check exactly on the control points, the sampled flat inputs meet
the vehicle limits, and with ``verify=True`` the trajectory passed verify),
``limits-violated`` (the budget ran out before an allocation met the sampled limits or, with
``verify=True``, before one passed verify: the QP guarantees hold, the vehicle limits do not,
and the message gives the worst limit or the verify report), ``infeasible`` (no curve meets
the corridor, bounds and boundary conditions for any tried allocation, e.g. a boundary
velocity above ``v_max``: the result is the same QP without the speed/acceleration bounds, or
without the corridor too, and says so), ``inaccurate`` (the returned curve misses its
constraints by more than the margin: the message gives the amounts).

**Degenerate inputs.**  A single straight is cut into at least four pieces; a 180° turn is a
corner whose two polygons coincide (the curve turns round inside the corridor, possibly before
the far end, slowing down); a very short path gets short durations (the QP works in normalised
time, so durations of milliseconds and minutes are both well conditioned); ``corridor <= 0``
raises :class:`~riskopt.errors.ValidationError`: piecewise polynomials cannot follow an arc or
a corner exactly, so there is no "exact interpolation" mode.

**Yaw.**  Held constant (the rpg-quad's 0.3 rad/s yaw-rate limit makes following the heading
impractical).  With this flatness construction a constant yaw still has ``omega_z != 0`` when
the thrust axis tilts and turns, and the loop keeps it within the limit.

**Planar.**  The QP is in ``x, y`` only: ``z`` is held at ``altitude`` for the whole flight
(riskopt's paths are planar and a problem flies at one altitude), so the vertical velocity,
acceleration and higher derivatives are zero and the vehicle limits are those of level flight;
the issue's "(and z)" is not implemented -- a climbing path would need ``z`` as a third QP
dimension (its continuity, boundary and corridor rows separate from ``x, y``; only the speed
polygons and the vehicle limits couple them), and :class:`Corridor` a vertical extent.

Examples
--------
>>> import numpy as np
>>> res = smooth([[0, 0], [20, 0], [20, 20]], "crazyflie", corridor=0.5, altitude=2.0)
>>> res.status.value, res.trajectory.model
('optimal', Quadrotor('crazyflie'))
>>> bool(res.max_deviation <= 0.5), res.polynomial.coefficients.shape[1:]
(True, (8, 4))
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import Choice, as_float, positive
from ..errors import GeometryError, RiskoptTypeError, ValidationError
from ..geometry import Arc, Path, Straight
from .bezier import (
    PiecewisePolynomial,
    bernstein,
    cost_matrix,
    derivative_matrix,
    gram_matrix,
    monomial_matrix,
)
from .models import Model, ModelKind, Quadrotor
from .vehicles import vehicle as _vehicle

__all__ = ["smooth", "SmoothResult", "SmoothStatus", "SmoothObjective", "Corridor",
           "PiecewisePolynomial", "DEGREE", "CONTINUITY"]

logger = logging.getLogger(__name__)

DEGREE = 7
"""Degree of every Bézier piece (the Crazyflie firmware takes degree <= 7)."""
CONTINUITY = 5
"""Derivatives continuous at the joints: position to crackle (C⁵), so rotor thrusts are C¹."""
_BC_ORDER = 4            # derivatives fixed at the ends: position to snap

_NC = DEGREE + 1
_ARC_FILL = 0.5          # sub-arcs keep at least (1 - fill) * corridor of room at their ends
_MAX_SUB_SWEEP = math.pi / 2
_LIMIT_MARGIN = 0.03     # flat inputs are kept 3 % inside the vehicle limits
_SAMPLES_PER_PIECE = 16
_SAMPLE_DT = 0.05        # s: largest spacing of the limit samples on the longest piece
_DEVIATION_SAMPLES = 32
_MIN_PIECES = 4
_MIN_NODES = 16          # trajectory nodes per piece, at least
_NODE_ANGLE = 0.02       # ... and at most this rotation (rad) between nodes
_MAX_PIECES = 600
# velocity polygon: vertices on the unit circle (degrees from the piece's direction)
_VEL_VERTICES = np.radians([-150.0, -90.0, -45.0, -12.0, 12.0, 45.0, 90.0, 150.0])
_ACC_SIDES = 8
_DV_PIECE = 0.25         # a ramp piece changes the profile's speed by at most this (of v_nom)
_CRUISE_SHARE = 0.3      # ... when the profile cruises this share of the time
_GRADE = 2.5             # no piece lasts more than this many times a neighbour
_FLOOR = 0.1             # no piece lasts less than this (of the target duration)
_RAMP_MAX = 0.4          # largest mean speed of an end piece in hover (3/7 of the polygon's)
_CRUISE = 0.94           # nominal cruise speed, relative to the speed bound
_S_START = 0.5           # the nominal profile: acceleration and steady turns at half the limits
_RAMP_TARGET = 0.85      # ... and ramps from and to hover at this share of what they leave
_COMPRESS_TARGET = 0.97  # compression aims at this limit ratio ...
_COMPRESS_TARGET_QP = 0.99   # ... and this fill of the QP's speed / acceleration polygons
_MAX_COMPRESS = 0.7      # smallest time factor of a piece in one compression step
_COMPRESS_WINDOW = 2     # pieces on each side whose ratios bound a piece's compression
_STEP_SLOPE = 0.1        # a piece is compressed at most this much (log) beyond a neighbour
_BETA0 = 1.0             # first step of the first line search ...
_BETA_GROW = 2.0         # ... of the next: this times the step that worked
_MIN_BETA = 0.4          # a line search gives up below this step
_GUESS_SLACK = 0.02      # the finisher starts from the last active set's rows this near
_BORDERED_MIN = 20       # a warm start of this many rows is factored as a whole
_ACTIVE_BLOCK = 6        # rows held / released per exchange, at most
_ACTIVE_CHANGES = 24     # ... through at most this many held/released rows
_STRETCH_EXTRA = 1.15    # an offending piece is stretched this much beyond its estimate
_COMPRESS_FINISHES = 2   # compression trials that may fall back to the full solve
_TRIAL_FINISH_STEPS = 150   # finisher steps for a compression trial
_COMPRESS_GAIN = 0.01    # compression stops when a full step would gain less (relative)
_ADMM_EPS = 1e-2         # OSQP tolerance before the exact finisher (without a time weight)
_FINISH_BELOW = 1.15     # finish the QP exactly once the ADMM curve is this close to the limits
_REGULARIZATION = 1e-9   # tie-breaker eps ∫|p - r|² dt, relative to the largest snap entry
_DUAL_REG = 1e-8         # relative dual regularisation of the active-set Schur complement
_DEGENERATE = 1e-3       # a wrongly signed multiplier this small (relative) may be degenerate
_CERTIFY_GAP = 1e-4      # duality-gap bound (relative to the objective's scale) to certify
_VERIFY_STRETCH = 1.15   # a piece where verify failed is stretched at least this much
_DESCENT_STEP = 0.3      # time-weight descent: largest change of a log duration per step
_DESCENT_MIN_BETA = 1.0 / 16   # ... its line search gives up below this step
_DESCENT_GAIN = 1e-3     # ... and it stops when a step gains less (relative to J + rho T)
_DESCENT_MEMORY = 6      # L-BFGS pairs kept
_DESCENT_ADMM_ITERATIONS = 1500   # OSQP iterations for a descent trial, at most


class SmoothStatus(Choice):
    """Outcome of :func:`smooth` (see the module docstring)."""

    OPTIMAL = "optimal"
    LIMITS_VIOLATED = "limits-violated"
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"


# how good a result of each status is, when :func:`smooth` picks among its rounds: the QP
# guarantees hold for ``limits-violated`` (the vehicle limits do not), an ``inaccurate`` curve
# misses its constraints, an ``infeasible`` one is relaxed
_STATUS_RANK = {SmoothStatus.OPTIMAL: 3, SmoothStatus.LIMITS_VIOLATED: 2,
                SmoothStatus.INACCURATE: 1, SmoothStatus.INFEASIBLE: 0}


class SmoothObjective(Choice):
    """The derivative whose squared integral is minimised."""

    JERK = "jerk"
    SNAP = "snap"

    @property
    def order(self) -> int:
        """3 for jerk, 4 for snap."""
        return 3 if self is SmoothObjective.JERK else 4


# ----------------------------------------------------------------------------- path primitives


@dataclass(frozen=True)
class _Prim:
    """A straight (``center`` None) or an arc of the input path, with local arc length s."""

    a: np.ndarray            # start point
    length: float
    direction: np.ndarray | None = None    # straight
    center: np.ndarray | None = None       # arc
    radius: float = 0.0
    start_angle: float = 0.0
    sign: float = 1.0

    @property
    def is_arc(self) -> bool:
        return self.center is not None

    def point(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if not self.is_arc:
            return self.a + s[..., None] * self.direction
        ang = self.start_angle + self.sign * s / self.radius
        return self.center + self.radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)

    def tangent(self, s: float) -> np.ndarray:
        if not self.is_arc:
            return self.direction
        ang = self.start_angle + self.sign * s / self.radius
        return self.sign * np.array([-math.sin(ang), math.cos(ang)])

    def distance(self, pts: np.ndarray) -> np.ndarray:
        """Exact distance (n,) from points (n, 2) to the primitive."""
        if not self.is_arc:
            d = pts - self.a
            s = np.clip(d @ self.direction, 0.0, self.length)
            return np.linalg.norm(d - s[:, None] * self.direction, axis=1)
        d = pts - self.center
        rho = np.linalg.norm(d, axis=1)
        ang = np.arctan2(d[:, 1], d[:, 0])
        sweep = self.length / self.radius
        rel = np.mod(self.sign * (ang - self.start_angle), 2 * math.pi)
        on = rel <= sweep
        ends = np.minimum(np.linalg.norm(pts - self.point(0.0), axis=1),
                          np.linalg.norm(pts - self.point(self.length), axis=1))
        return np.where(on, np.abs(rho - self.radius), ends)


def _as_path(path: Any) -> Path:
    if isinstance(path, Path):
        return path
    if isinstance(path, (Straight, Arc)):
        return Path((path,))
    if isinstance(path, (list, tuple, np.ndarray)):
        try:
            pts = np.array(path, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RiskoptTypeError("path must be a Path, a Straight/Arc piece or a polyline "
                                   "array of shape (n, 2)") from exc
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValidationError("path", "must be a polyline of shape (n, 2) with n >= 2, m",
                                  f"shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValidationError("path", "must contain only finite coordinates", "NaN or inf")
        return Path.from_polyline(pts)
    raise RiskoptTypeError(f"path must be a Path, a Straight/Arc piece or a polyline array of "
                           f"shape (n, 2), got {type(path).__name__}")


def _primitives(path: Path) -> list[_Prim]:
    scale = max(1.0, max(abs(v) for v in path.bounds()))
    tol = 1e-9 * scale
    prims: list[_Prim] = []
    for piece in path.pieces:
        if piece.length <= tol:
            continue
        if isinstance(piece, Straight):
            prims.append(_Prim(a=piece.a.copy(), length=piece.length,
                               direction=piece.direction.copy()))
        else:
            prims.append(_Prim(a=piece.start.copy(), length=piece.length,
                               center=piece.center.copy(), radius=float(piece.radius),
                               start_angle=float(piece.start_angle),
                               sign=1.0 if piece.sweep >= 0 else -1.0))
    if not prims:
        raise GeometryError("path", "must have a positive length (m)", float(path.length))
    return prims


def _turn_angle(u: np.ndarray, v: np.ndarray) -> float:
    return float(math.atan2(abs(u[0] * v[1] - u[1] * v[0]), float(u @ v)))


# ----------------------------------------------------------------------------- corridor


@dataclass(frozen=True, eq=False)
class Corridor:
    """The convex polygons the control points of each Bézier piece are constrained to.

    Polygon ``j`` is ``{x : normals[j, f] · x <= offsets[j, f]}`` over its faces
    ``f < counts[j]`` (further rows are padding: zero normal, zero offset).  Every polygon lies
    inside the tube of radius ``width`` about the input path (module docstring), faces bounding
    the tube already pulled in by ``margin``.

    Attributes
    ----------
    width : float
        The corridor (m).
    margin : float
        How far the tube faces were pulled in, m.
    normals : ndarray, shape (m, f, 2)
    offsets : ndarray, shape (m, f), m
    counts : ndarray of int, shape (m,)
    kinds : ndarray of int, shape (m, f)
        0 a tube face, 1 the start gate, 2 the end gate, -1 padding.
    reference : ndarray, shape (m, 8, 2)
        Reference control points: the path's points at equal arc-length fractions ``i/7`` of
        each piece's stretch of path, m (the QP's variables are offsets from them, and the
        tie-breaker term pulls towards their Bézier curve).
    headings : ndarray, shape (m,)
        Direction of each piece (of the chord of its stretch of path), rad: the speed polygon
        of the piece is oriented along it.

    Examples
    --------
    >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=1.0)
    >>> c = res.corridor
    >>> c.normals.shape[0] == res.polynomial.n_pieces, c.width
    (True, 1.0)
    >>> bool(np.all(c.violation(res.control_points) <= 1e-7))
    True
    """

    width: float
    margin: float
    normals: np.ndarray
    offsets: np.ndarray
    counts: np.ndarray
    kinds: np.ndarray
    reference: np.ndarray
    headings: np.ndarray

    def violation(self, control_points: Any, *, tube_only: bool = False) -> np.ndarray:
        """Largest ``normal · P - offset`` per piece (m,) over its control points (m, k, 2), m.

        ``tube_only=True`` checks only the faces that bound the tube (not the gates between
        consecutive polygons).

        Examples
        --------
        >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=1.0)
        >>> float(res.corridor.violation(res.control_points + [0.0, 5.0]).max()) > 3.9
        True
        """
        p = np.asarray(control_points, dtype=float)
        v = np.einsum("mfd,mkd->mfk", self.normals, p) - self.offsets[:, :, None]
        use = self.kinds == 0 if tube_only else self.kinds >= 0
        v = np.where(use[:, :, None], v, -np.inf)
        return v.max(axis=(1, 2))


@dataclass
class _Seg:
    prim: int                    # primitive index, or -1 for a piece spanning several
    s0: float                    # global arc length at the start, m
    s1: float
    normals: list
    offsets: list
    kinds: list
    ref: np.ndarray              # (8, 2) reference control points
    heading: float               # direction of the velocity polygon, rad


def _faces(pr: _Prim, s0: float, s1: float, c: float, margin: float
           ) -> tuple[list, list, list]:
    """Faces (normal, offset, kind) of the convex polygon about ``pr`` between s0 and s1."""
    pa, pb = pr.point(s0), pr.point(s1)
    ua, ub = pr.tangent(s0), pr.tangent(s1)
    normals = [-ua, ub]
    offsets = [float(-ua @ pa), float(ub @ pb)]
    kinds = [1, 2]
    if not pr.is_arc:
        n = np.array([-pr.direction[1], pr.direction[0]])
        for sgn in (1.0, -1.0):
            normals.append(sgn * n)
            offsets.append(float(sgn * n @ pa) + c - margin)
            kinds.append(0)
        return normals, offsets, kinds
    phi = (s1 - s0) / pr.radius
    R = pr.radius
    a0 = pr.start_angle + pr.sign * s0 / R
    mid = a0 + pr.sign * phi / 2
    m = np.array([math.cos(mid), math.sin(mid)])
    if R - c + margin > 0:
        normals.append(-m)
        offsets.append(float(-m @ pr.center) - (R - c + margin))
        kinds.append(0)
    outer = R + c - margin
    # chords of the outer circle: each must keep the arc inside with room c/2
    half = math.acos(min(1.0, (R + 0.5 * c) / outer)) if outer > R + 0.5 * c else 0.0
    q = 1 if half <= 0 else max(1, min(6, math.ceil(phi / (2 * half))))
    for i in range(q):
        ang = a0 + pr.sign * phi * (i + 0.5) / q
        mi = np.array([math.cos(ang), math.sin(ang)])
        normals.append(mi)
        offsets.append(float(mi @ pr.center) + outer * math.cos(phi / (2 * q)))
        kinds.append(0)
    return normals, offsets, kinds


# ----------------------------------------------------------------------------- allocation


@dataclass(frozen=True)
class _Limits:
    v_nom: float                 # nominal speed on straights, m/s
    a_nom: float                 # nominal acceleration (and lateral acceleration on arcs), m/s²


@dataclass(frozen=True)
class _Grid:
    """Arc-length grid of the path for speed profiles (about 2000 cells)."""

    s: np.ndarray                # node arc lengths (n+1,), m
    radius: np.ndarray           # per node: radius R bounding the speed by sqrt(a R), m (inf)
    cum: np.ndarray              # arc length at the primitives' ends (k+1,), m
    turn: np.ndarray | None = None   # per node: steady-turn speed of that radius, m/s (inf)


def _grid(prims: list[_Prim], corner_angles: list[float], c: float) -> _Grid:
    """Nodes along the path, each with the radius that bounds the speed there: an arc's radius
    on it, at a corner of turn angle ``alpha`` the radius ``c cos(alpha/2) / (1 - cos(alpha/2))``
    of the circle that turns within the corridor (at least ``c / 4``), else inf."""
    total = sum(p.length for p in prims)
    ds_target = total / 2000.0
    cum = np.array([0.0] + list(np.cumsum([p.length for p in prims])))
    s_parts, r_parts = [], []
    for k, pr in enumerate(prims):
        n = max(4, math.ceil(pr.length / ds_target - 1e-9))
        s = cum[k] + np.linspace(0.0, pr.length, n + 1)
        r = np.full(n + 1, pr.radius if pr.is_arc else math.inf)
        if k > 0:
            # the junction node is the previous primitive's last node
            rj = min(float(r_parts[-1][-1]), float(r[0]))
            alpha = corner_angles[k - 1]
            if alpha > 1e-6:
                ch = math.cos(alpha / 2)
                rho = c * ch / (1 - ch) if ch > 1e-12 else 0.0
                rj = min(rj, max(rho, 0.25 * c))
            r_parts[-1][-1] = rj
            s, r = s[1:], r[1:]
        s_parts.append(s)
        r_parts.append(r)
    s = np.concatenate(s_parts)
    s[-1] = total
    return _Grid(s, np.concatenate(r_parts), cum)


def _profile(grid: _Grid, v_cell: np.ndarray, a_cell: np.ndarray, v_start: float,
             v_end: float, speeds: bool = False, v_node: np.ndarray | None = None
             ) -> np.ndarray | tuple:
    """Times (n+1,) (and with ``speeds`` the speeds (n+1,)) at the grid nodes of the fastest
    speed profile with speed ``<= v`` and ``<= sqrt(a R)`` and ``|d(v²)/ds| <= 2 a`` (``v``,
    ``a`` per cell, (n,); ``v_node`` a further bound per node): forward-backward passes."""
    ds = np.diff(grid.s)
    vn = np.minimum(np.r_[v_cell[:1], v_cell], np.r_[v_cell, v_cell[-1:]])
    a_node = np.minimum(np.r_[a_cell[:1], a_cell], np.r_[a_cell, a_cell[-1:]])
    with np.errstate(invalid="ignore"):
        v = np.minimum(vn, np.sqrt(a_node * grid.radius))
    if v_node is not None:
        v = np.minimum(v, v_node)
    v[0] = min(v[0], v_start)
    v[-1] = min(v[-1], v_end)
    vl = v.tolist()
    two_a_ds = (2.0 * a_cell * ds).tolist()
    n = len(two_a_ds)
    for i in range(n):
        lim = math.sqrt(vl[i] * vl[i] + two_a_ds[i])
        if vl[i + 1] > lim:
            vl[i + 1] = lim
    for i in range(n - 1, -1, -1):
        lim = math.sqrt(vl[i + 1] * vl[i + 1] + two_a_ds[i])
        if vl[i] > lim:
            vl[i] = lim
    v = np.array(vl)
    vs = v[:-1] + v[1:]
    dt = np.where(vs > 0, 2 * ds / np.where(vs > 0, vs, 1.0), 0.0)
    if speeds:
        return np.concatenate([[0.0], np.cumsum(dt)]), v
    return np.concatenate([[0.0], np.cumsum(dt)])


def _parts(prims: list[_Prim], cum: np.ndarray, sa: float, sb: float) -> list[tuple]:
    """The primitives' local pieces ``(k, s0, s1)`` covering global arc lengths [sa, sb]."""
    out = []
    for k in range(len(prims)):
        a, b = max(sa, cum[k]), min(sb, cum[k + 1])
        if b > a or (sa == sb and cum[k] <= sa <= cum[k + 1]):
            out.append((k, a - cum[k], b - cum[k]))
    return out


def _path_points(prims: list[_Prim], cum: np.ndarray, s: np.ndarray) -> np.ndarray:
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(prims) - 1)
    out = np.empty((len(s), 2))
    for kk in np.unique(k):
        sel = k == kk
        out[sel] = prims[kk].point(np.clip(s[sel] - cum[kk], 0.0, prims[kk].length))
    return out


def _chord_deviation(prims: list[_Prim], parts: list[tuple], a: np.ndarray,
                     n: np.ndarray) -> float:
    """Exact largest ``|n · (p - a)|`` over the path points of ``parts``."""
    dev = 0.0
    for k, s0, s1 in parts:
        pr = prims[k]
        pts = [pr.point(s0), pr.point(s1)]
        if pr.is_arc:
            for sgn in (1.0, -1.0):
                theta = math.atan2(sgn * n[1], sgn * n[0])
                rel = ((pr.sign * (theta - pr.start_angle)) % (2 * math.pi)) * pr.radius
                if s0 <= rel <= s1:
                    pts.append(pr.point(rel))
        dev = max(dev, max(abs(float(n @ (p - a))) for p in pts))
    return dev


def _chord_faces(prims: list[_Prim], parts: list[tuple], pa: np.ndarray, pb: np.ndarray,
                 c: float, margin: float):
    """Rectangle about the chord ``pa -> pb`` of half-width ``c - delta`` (``delta``: the
    path's largest distance from the chord line), or None if ``delta > fill * c``.

    Inside the tube: a point at chord coordinate ``s`` in [0, L] and lateral offset
    ``|l| <= c - delta`` is within ``|l| + delta <= c`` of the path point with the same chord
    coordinate (which exists by continuity, the path running from ``s = 0`` to ``s = L``)."""
    d = pb - pa
    length = float(np.hypot(*d))
    if length <= 0:
        return None
    u = d / length
    n = np.array([-u[1], u[0]])
    delta = _chord_deviation(prims, parts, pa, n)
    if delta > _ARC_FILL * c:
        return None
    normals = [-u, u, n, -n]
    offsets = [float(-u @ pa), float(u @ pb), float(n @ pa) + c - delta - margin,
               float(-n @ pa) + c - delta - margin]
    return normals, offsets, [1, 2, 0, 0]


def _segment(prims: list[_Prim], corner_angles: list[float], c: float, lim: _Limits,
             v_start: float, v_end: float, margin: float, grid: _Grid | None = None,
             a_cell: np.ndarray | None = None) -> tuple[list[_Seg], np.ndarray, float]:
    """Bézier pieces with their polygons, initial durations, and the target piece duration.

    The initial durations come from the speed profile with ``lim`` (:func:`_profile`).  Each
    primitive is cut uniformly in the measure ``t / t_target + V / (_DV_PIECE v_nom)`` (``t``
    the profile's time, ``V`` the total variation of its speed in the ramps from and to
    hover, counted when the flight cruises ``_CRUISE_SHARE`` of the time and a ramp is
    shorter than ``t_target``), so that a piece
    lasts at most ``t_target`` and a ramp piece changes speed by at most ``_DV_PIECE v_nom``:
    an end piece in hover has only three free velocity control points, and the control
    polygon of a piece that accelerates by ``a`` over ``T`` strays about ``a T`` from the
    curve's velocity, so the ramp into a cruise near the speed bound needs short pieces for
    the QP to be feasible (arcs are also cut by the sweep their polygon allows).  A piece much shorter in time than
    its neighbours that is short in that measure too (a remnant at a junction) is then merged
    into one across a tangent junction when the chord rectangle of the union fits
    (:func:`_chord_faces`), since a very short piece among long ones, with C⁵ joints and
    pinned gates, can make the QP infeasible; finally any piece more than ``_GRADE`` times
    as long as a neighbour is halved, so durations change gradually."""
    grid = _grid(prims, corner_angles, c) if grid is None else grid
    sg, cum = grid.s, grid.cum
    cells = len(sg) - 1
    a_cell = np.full(cells, lim.a_nom) if a_cell is None else a_cell
    tg, vg = _profile(grid, np.full(cells, lim.v_nom), a_cell, v_start, v_end, speeds=True,
                      v_node=grid.turn)
    total_t = float(tg[-1])
    t_target = max(total_t / 40.0, min(1.0, total_t / _MIN_PIECES))
    # speed changes count in the ramps from and to hover, when the flight cruises: from hover
    # up to the first cell where the profile stops accelerating, and from the last where it
    # starts braking down to hover (an end piece has only three free velocity control points,
    # and the one that reaches the cruise speed needs room under the speed bound)
    dv = np.diff(vg)
    weight = np.zeros(cells)
    dt = np.diff(tg)
    cruising = float(dt[np.minimum(vg[1:], vg[:-1]) >= 0.99 * lim.v_nom].sum())
    # (only when a piece of the target duration would outlast the ramp: shorter ones cut it)
    if cruising >= _CRUISE_SHARE * total_t:
        rise = np.flatnonzero(dv <= 1e-12 * max(lim.v_nom, 1e-12))
        fall = np.flatnonzero(dv >= -1e-12 * max(lim.v_nom, 1e-12))
        if v_start == 0.0:
            weight[:rise[0] if len(rise) else cells] = 1.0
        if v_end == 0.0:
            weight[fall[-1] + 1 if len(fall) else 0:] = 1.0
    measure = tg / t_target + np.r_[0.0, np.cumsum(weight * np.abs(dv))] / (
        _DV_PIECE * max(lim.v_nom, 1e-12))

    def t_at(x: float) -> float:
        return float(np.interp(x, sg, tg))

    def u_at(x: float) -> float:
        return float(np.interp(x, sg, measure))

    pieces: list[list[float]] = []
    for k, pr in enumerate(prims):
        a_k, b_k = float(cum[k]), float(cum[k + 1])
        u0, u1 = u_at(a_k), u_at(b_k)
        n = max(1, math.ceil(u1 - u0 - 1e-9))
        phi_max = math.inf
        if pr.is_arc:
            ratio = _ARC_FILL * c / pr.radius
            phi_max = _MAX_SUB_SWEEP if ratio >= 1 else min(_MAX_SUB_SWEEP,
                                                            2 * math.acos(1 - ratio))
            n = max(n, math.ceil(pr.length / pr.radius / phi_max - 1e-9))
        s = np.interp(np.linspace(u0, u1, n + 1), measure, sg)
        s[0], s[-1] = a_k, b_k
        s = np.maximum.accumulate(s)
        if pr.is_arc and np.max(np.diff(s)) / pr.radius > phi_max * (1 + 1e-9):
            s = a_k + np.linspace(0.0, pr.length, n + 1)
        pieces.extend([float(s[i]), float(s[i + 1])] for i in range(len(s) - 1)
                      if s[i + 1] > s[i])
    corner_at = {float(cum[k + 1]) for k, a in enumerate(corner_angles) if a > 1e-6}

    def seg_time(p) -> float:
        return t_at(p[1]) - t_at(p[0])

    # merge pieces much shorter (in time) than a neighbour, across tangent junctions
    changed = True
    while changed and len(pieces) > _MIN_PIECES:
        changed = False
        times = [seg_time(p) for p in pieces]
        for j in np.argsort(times):
            j = int(j)
            if u_at(pieces[j][1]) - u_at(pieces[j][0]) >= 0.5:
                continue                # short by design (an acceleration phase)
            nb = [i for i in (j - 1, j + 1) if 0 <= i < len(pieces)]
            nb = [i for i in nb if times[j] < 0.35 * times[i]]
            nb.sort(key=lambda i: times[i])
            for i in nb:
                lo_, hi_ = min(i, j), max(i, j)
                sa, sb = pieces[lo_][0], pieces[hi_][1]
                if pieces[lo_][1] in corner_at:
                    continue
                parts = _parts(prims, cum, sa, sb)
                pa, pb = _path_points(prims, cum, np.array([sa, sb]))
                if len(parts) > 1 and _chord_faces(prims, parts, pa, pb, c, margin) is None:
                    continue
                pieces[lo_:hi_ + 1] = [[sa, sb]]
                changed = True
                break
            if changed:
                break
    # graded durations: halve (in time) a piece much longer than a neighbour
    for _ in range(4 * len(pieces)):
        times = [seg_time(p) for p in pieces]
        long_ = [j for j in range(len(pieces)) if any(
            times[j] > _GRADE * times[i] for i in (j - 1, j + 1) if 0 <= i < len(pieces))
            and len(_parts(prims, cum, *pieces[j])) == 1]
        if not long_:
            break
        for j in sorted(long_, reverse=True):
            a, b = pieces[j]
            mid = float(np.interp(0.5 * (t_at(a) + t_at(b)), tg, sg))
            if a < mid < b:
                pieces[j:j + 1] = [[a, mid], [mid, b]]
    # at least _MIN_PIECES pieces: split the longest (in time) repeatedly
    while len(pieces) < _MIN_PIECES:
        i = max(range(len(pieces)), key=lambda j: seg_time(pieces[j]))
        a, b = pieces[i]
        pieces[i:i + 1] = [[a, 0.5 * (a + b)], [0.5 * (a + b), b]]
    if len(pieces) > _MAX_PIECES:
        raise ValidationError("corridor", f"needs {len(pieces)} Bézier pieces (more than "
                              f"{_MAX_PIECES}) for this path; use a wider corridor (m)", c)
    segs: list[_Seg] = []
    durations = []
    frac = np.arange(_NC) / DEGREE
    for sa, sb in pieces:
        parts = _parts(prims, cum, sa, sb)
        ref = _path_points(prims, cum, sa + frac * (sb - sa))
        if len(parts) == 1:
            k, a, b = parts[0]
            nrm, off, kinds = _faces(prims[k], a, b, c, margin)
        else:
            nrm, off, kinds = _chord_faces(prims, parts, ref[0], ref[-1], c, margin)
        d = ref[-1] - ref[0]
        heading = math.atan2(d[1], d[0]) if np.hypot(*d) > 0 else 0.0
        segs.append(_Seg(parts[0][0] if len(parts) == 1 else -1, sa, sb, nrm, off, kinds,
                         ref, heading))
        durations.append(seg_time((sa, sb)))
    dur = np.array(durations)
    # no piece much shorter than a tenth of the target (tiny pieces between corners)
    dur = np.maximum(dur, _FLOOR * min(t_target, float(dur.max())))
    # merge the gates of consecutive pieces that meet tangentially: one face, opposite signs
    for j in range(len(segs) - 1):
        e, s_ = segs[j], segs[j + 1]
        ne, oe = e.normals[1], e.offsets[1]
        ns = s_.normals[0]
        if _turn_angle(ne, -ns) < 1e-9 and abs(oe + s_.offsets[0]) <= 1e-9 * (1 + abs(oe)):
            s_.normals[0] = -ne
            s_.offsets[0] = -oe
    return segs, dur, t_target


# ----------------------------------------------------------------------------- the QP


@dataclass
class _QPSolution:
    ok: bool                              # OSQP converged: usable for the limit checks
    status: str
    control_points: np.ndarray | None     # (m, 8, 2)
    iterations: int
    solve_time: float
    x: np.ndarray | None = None
    certified: bool = False               # exact optimum, KKT conditions checked
    feasible: bool = False                # meets every constraint to 1e-9
    exact: bool = False                   # the finisher's exact working-set solution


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


class _QP:
    """The smoothing QP for fixed pieces; durations enter through ``Px``, ``Ax``, ``l``, ``u``."""

    def __init__(self, segs: list[_Seg], order: int, start: np.ndarray, end: np.ndarray,
                 v_start: np.ndarray, v_end: np.ndarray, v_bar: float | None,
                 a_bar: float | None, use_corridor: bool = True, width: float = 1.0,
                 regularization: float = 0.0):
        self.m = m = len(segs)
        self.order = order
        self.regularization = regularization
        self.nv = 2 * _NC * m
        self.ref = np.stack([s.ref for s in segs])          # (m, 8, 2)
        self.rvec = self._flat(self.ref)
        self._solver = None
        rb = _RowBuilder()
        idx = self.index
        n = DEGREE
        # boundary conditions: derivatives 0.._BC_ORDER at both ends
        for r in range(_BC_ORDER + 1):
            fwd = derivative_matrix(n, r)[0] / math.perm(n, r)
            bwd = derivative_matrix(n, r)[-1] / math.perm(n, r)
            for d in range(2):
                for j, coef, val in ((0, fwd, start[d] if r == 0 else
                                      (v_start[d] if r == 1 else 0.0)),
                                     (m - 1, bwd, end[d] if r == 0 else
                                      (v_end[d] if r == 1 else 0.0))):
                    nz = np.flatnonzero(coef)
                    # value * T^r / perm(n, r): constant for r = 0
                    c0, c1, pw = (val, 0.0, 0.0) if r == 0 else (0.0, val / math.perm(n, r),
                                                                  float(r))
                    rb.add(np.zeros(len(nz), dtype=np.int64), idx(j, d, 0) + nz, coef[nz],
                           bounds=((c0, c1, j, pw), (c0, c1, j, pw)))
        # continuity: (Tbar/T_j)^r bwd^r P_j - (Tbar/T_{j+1})^r fwd^r P_{j+1} = 0
        jj = np.arange(m - 1)
        for r in range(CONTINUITY + 1):
            fwd = derivative_matrix(n, r)[0] / math.perm(n, r)
            bwd = derivative_matrix(n, r)[-1] / math.perm(n, r)
            nb, nf = np.flatnonzero(bwd), np.flatnonzero(fwd)
            for d in range(2):
                loc = np.concatenate([np.repeat(jj, len(nb)), np.repeat(jj, len(nf))])
                col = np.concatenate([(((2 * jj + d) * _NC)[:, None] + nb[None, :]).ravel(),
                                      (((2 * (jj + 1) + d) * _NC)[:, None] + nf[None, :])
                                      .ravel()])
                val = np.concatenate([np.tile(bwd[nb], m - 1), np.tile(-fwd[nf], m - 1)])
                pc = np.concatenate([np.repeat(jj, len(nb)), np.repeat(jj + 1, len(nf))])
                rb.add(loc, col, val, piece=pc, power=np.full(len(loc), r), n_rows=m - 1,
                       bounds=((0.0, 0.0, 0, 0.0), (0.0, 0.0, 0, 0.0)), tbar=jj)
        self.n_eq = rb.n
        # corridor faces
        if use_corridor:
            self._corridor_rows(rb, segs, width)
        # speed: n_f . (P_{i+1} - P_i) <= v_bar cos(half_f) T_j / 7
        if v_bar is not None:
            self._polygon_rows(rb, segs, _speed_faces(), 1, v_bar)
        # acceleration: n_f . (P_{i+2} - 2 P_{i+1} + P_i) <= a_bar cos(pi/8) T_j^2 / 42
        if a_bar is not None:
            self._polygon_rows(rb, segs, _accel_faces(), 2, a_bar)
        self.n_rows = r_count = rb.n
        rows_a, cols_a, base, piece, power = rb.entries()
        from scipy import sparse

        marker = sparse.csc_matrix((np.arange(1, len(rows_a) + 1, dtype=float),
                                    (rows_a, cols_a)), shape=(r_count, self.nv))
        marker.sort_indices()
        self._a_perm = marker.data.astype(np.int64) - 1
        self._a_indices = marker.indices.copy()
        self._a_indptr = marker.indptr.copy()
        self._a_base = base[self._a_perm]
        self._a_piece = piece[self._a_perm]
        self._a_power = power[self._a_perm]
        self._a_row = rows_a[self._a_perm]
        self._tbar_pair = rb.tbar_pairs()
        (self._lo0, self._lo1, self._lo_j, self._lo_p,
         self._hi0, self._hi1, self._hi_j, self._hi_p) = rb.bounds()
        self._tight_abs, self._tight_rel = rb.tightening()
        self._last: tuple | None = None
        self._pending: tuple | None = None
        self._active: tuple | None = None
        self._sdiag: dict[int, float] = {}   # Schur diagonals S_ii of the finisher's rows
        self.finish_budget = 400
        self.last_gap = math.nan
        self._ineq = (self._lo0 != self._hi0) | (self._lo1 != self._hi1)
        self.finish_steps = 0

        # objective pattern: block diagonal, upper triangle of each 8x8 block
        q = cost_matrix(n, order)
        iu, ju = np.triu_indices(_NC)
        pr_rows, pr_cols, pr_blk, pr_val, pr_gram = [], [], [], [], []
        gram = gram_matrix(n)
        for j in range(m):
            for d in range(2):
                o = idx(j, d, 0)
                pr_rows.append(o + iu)
                pr_cols.append(o + ju)
                pr_blk.append(np.full(len(iu), j))
                pr_val.append(q[iu, ju])
                pr_gram.append(gram[iu, ju])
        pr_rows_a = np.concatenate(pr_rows)
        pr_cols_a = np.concatenate(pr_cols)
        pmark = sparse.csc_matrix((np.arange(1, len(pr_rows_a) + 1, dtype=float),
                                   (pr_rows_a, pr_cols_a)), shape=(self.nv, self.nv))
        pmark.sort_indices()
        perm = pmark.data.astype(np.int64) - 1
        self._p_indices = pmark.indices.copy()
        self._p_indptr = pmark.indptr.copy()
        self._p_base = np.concatenate(pr_val)[perm]
        self._p_blk = np.concatenate(pr_blk)[perm]
        self._p_gram = np.concatenate(pr_gram)[perm]

    def state(self) -> tuple:
        """The warm-start state (last solution and active set)."""
        return (self._last, self._active)

    def restore(self, state: tuple | None) -> None:
        if state is not None:
            self._last, self._active = state

    def project_equalities(self, dur: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Control points (m, 8, 2) of the nearest point to ``x`` meeting the equality rows
        (continuity and boundary conditions) exactly."""
        from scipy import sparse
        from scipy.sparse.linalg import splu

        _, _, A, _, hi, _, _, _ = self.matrices(dur)
        rows = np.flatnonzero(~self._ineq)
        ae = A.tocsr()[rows]
        kk = sparse.bmat([[sparse.identity(self.nv), ae.T], [ae, None]], format="csc")
        z = splu(kk).solve(np.concatenate([x, hi[rows]]))
        return self._unflat(z[:self.nv] + self.rvec)

    def regularization_weight(self, dur: np.ndarray) -> float:
        """The tie-breaker's weight ``eps`` in ``∫|p⁽ᵏ⁾|² dt + eps ∫|p - r|² dt`` (s^-2k)."""
        t_ref = float(np.median(dur))
        w = (dur / t_ref) ** (1 - 2 * self.order)
        big = float(np.max(np.abs(2.0 * self._p_base * w[self._p_blk])))
        return self.regularization * big * t_ref ** (-2 * self.order)

    def duration_gradient(self, dur: np.ndarray) -> np.ndarray:
        """Sensitivity ``dV/dlog T_j`` (m,) of the optimal value ``V(T)`` (``∫|p⁽ᵏ⁾|² dt`` in
        true units, m²/s^(2k-1)) to each piece's duration, at the last exact solution for
        ``dur`` (:meth:`solve` with the finisher, :meth:`solve_active`).

        By the envelope theorem ``dV/dT = ∂L/∂T`` at the optimum ``(x, lam)``, ``L = f(x, T) +
        lam · (A(T) x - b(T))`` over the active rows: the snap term of piece ``j`` scales like
        ``T_j^(1-2k)`` (``∂/∂log T_j = (1 - 2k) J_j``), every entry of ``A`` like ``(Tbar /
        T_piece)^power`` and every bound like ``T_j^p`` (:class:`_RowBuilder`).  The
        tie-breaker's share (1e-9 relative) and the 1e-9 tightening of the speed polygons are
        left out.  Exact where the active set does not change (checked against central
        differences of the re-solved QP in the tests)."""
        x, y, sc = self._last
        k = self.order
        t_ref = float(np.median(dur))
        lam = y / (sc * t_ref ** (2 * k - 1))          # multipliers of the true-unit objective
        xa = x + self.rvec
        g = (1 - 2 * k) * _piece_objectives(self._unflat(xa), dur, k)
        _, _, _, _, _, _, a_data, _ = self.matrices(dur)
        cols = np.repeat(np.arange(self.nv), np.diff(self._a_indptr))
        rows = self._a_row
        piece = self._a_piece
        term = lam[rows] * xa[cols] * a_data * self._a_power
        sel = piece >= 0
        np.add.at(g, piece[sel], -term[sel])
        pairs = self._tbar_pair[rows]
        has = sel & (pairs[:, 0] >= 0)
        tbar = 0.5 * (dur[pairs[has, 0]] + dur[pairs[has, 1]])
        for c in (0, 1):
            np.add.at(g, pairs[has, c], term[has] * 0.5 * dur[pairs[has, c]] / tbar)
        upper = lam > 0
        for c1, j, p, use in ((self._hi1, self._hi_j, self._hi_p, upper),
                              (self._lo1, self._lo_j, self._lo_p, ~upper)):
            db = np.where(use & (p != 0), p * c1 * dur[j] ** p, 0.0)
            np.add.at(g, j, -lam * db)
        return g

    def _tighten(self, dur: np.ndarray) -> np.ndarray:
        hi_p = self._hi0 + self._hi1 * dur[self._hi_j] ** self._hi_p
        return self._tight_abs + self._tight_rel * np.abs(np.where(np.isfinite(hi_p), hi_p,
                                                                   0.0))

    def _corridor_rows(self, rb: _RowBuilder, segs: list[_Seg], width: float) -> None:
        """Rows ``n_f · P_{j,i} <= offset_f`` for every piece, face and control point, except
        control points fixed by the boundary conditions (constant rows: dependent on the
        equality rows, they would make the finisher's Schur complement singular) and knot
        faces the previous piece already imposes; a knot on a merged gate gets an equality."""
        m = self.m
        fj, ff, nrm, off, kind = [], [], [], [], []
        for j, sg in enumerate(segs):
            for f, (nv, ov, kv) in enumerate(zip(sg.normals, sg.offsets, sg.kinds,
                                                 strict=True)):
                fj.append(j)
                ff.append(f)
                nrm.append(nv)
                off.append(ov)
                kind.append(kv)
        fj = np.array(fj)
        nrm = np.array(nrm)
        off = np.array(off)
        kind = np.array(kind)
        nface = len(fj)
        keep = np.ones((nface, _NC), dtype=bool)
        # control points fixed by the boundary conditions: the end point at rest; with a
        # boundary velocity P_i = P_0 + i v T / 7, inside by the end caps (_end_caps)
        keep[fj == 0, :_BC_ORDER + 1] = False
        keep[fj == m - 1, DEGREE - _BC_ORDER:] = False
        merged = np.zeros(nface, dtype=bool)
        for k in range(nface):
            j = fj[k]
            if j > 0 and _same_face(nrm[k], off[k], segs[j - 1]):
                keep[k, 0] = False
            if kind[k] == 2 and j < m - 1 and segs[j + 1].offsets[0] == -off[k] and \
                    np.array_equal(segs[j + 1].normals[0], -nrm[k]):
                merged[k] = True
        kf, ki = np.nonzero(keep)
        nrows = len(kf)
        lo0 = np.full(nrows, -np.inf)
        eq_knot = merged[kf] & (ki == DEGREE)
        lo0[eq_knot] = off[kf[eq_knot]]
        base_col = 2 * fj[kf] * _NC + ki
        loc = np.concatenate([np.arange(nrows), np.arange(nrows)])
        col = np.concatenate([base_col, base_col + _NC])
        val = np.concatenate([nrm[kf, 0], nrm[kf, 1]])
        rb.add(loc, col, val, n_rows=nrows, bounds=((lo0, 0.0, 0, 0.0),
                                                    (off[kf], 0.0, 0, 0.0)),
               tighten=(1e-4 * width, 0.0))

    def _polygon_rows(self, rb: _RowBuilder, segs: list[_Seg], faces: np.ndarray, r: int,
                      bound: float) -> None:
        """Rows ``n_f · (Δ^r P_j)_i <= bound cos(half_f) T_j^r / perm(7, r)`` for every piece
        ``j``, face ``f`` of the polygon (``faces``: (angle, cos(half)) relative to the piece's
        heading for speed, absolute for acceleration) and derivative control point ``i``."""
        m = self.m
        coef = derivative_matrix(DEGREE, r)[0][: r + 1] / math.perm(DEGREE, r)   # Δ^r weights
        npts = DEGREE + 1 - r
        heading = np.array([s.heading for s in segs]) if r == 1 else np.zeros(m)
        ang = heading[:, None] + faces[None, :, 0]                 # (m, F)
        nf = len(faces)
        jj, ff, ii = np.meshgrid(np.arange(m), np.arange(nf), np.arange(npts), indexing="ij")
        jj, ff, ii = jj.ravel(), ff.ravel(), ii.ravel()
        # derivative control points fixed by the boundary conditions (the boundary velocity,
        # zero acceleration): constant rows, checked before (infeasible_boundary)
        fixed = ((jj == 0) & (ii <= _BC_ORDER - r)) | \
            ((jj == m - 1) & (ii >= npts - 1 - _BC_ORDER + r))
        jj, ff, ii = jj[~fixed], ff[~fixed], ii[~fixed]
        nrows = len(jj)
        locs, cols, vals = [], [], []
        for d, trig in ((0, np.cos), (1, np.sin)):
            comp = trig(ang[jj, ff])
            for t in range(r + 1):
                locs.append(np.arange(nrows))
                cols.append((2 * jj + d) * _NC + ii + t)
                vals.append(coef[t] * comp)
        hi1 = bound * faces[ff, 1] / math.perm(DEGREE, r)
        rb.add(np.concatenate(locs), np.concatenate(cols), np.concatenate(vals),
               n_rows=nrows, bounds=((-np.inf, 0.0, 0, 0.0), (0.0, hi1, jj, float(r))),
               tighten=(0.0, 1e-4))

    # indices -------------------------------------------------------------------------
    @staticmethod
    def index(j: int, d: int, i: int) -> int:
        return (2 * j + d) * _NC + i

    def _flat(self, pts: np.ndarray) -> np.ndarray:
        """(m, 8, 2) -> vector in variable order."""
        return np.ascontiguousarray(pts.transpose(0, 2, 1)).ravel()

    def _unflat(self, vec: np.ndarray) -> np.ndarray:
        return vec.reshape(self.m, 2, _NC).transpose(0, 2, 1)

    # matrices --------------------------------------------------------------------------
    def _scaled_kkt(self, dur: np.ndarray):
        """``(P, q, A, lo, hi, sc)`` for the direct KKT solves: ``P`` the full symmetric
        Hessian (CSC) and ``q`` scaled by ``sc``, the inverse of the largest Hessian entry;
        ``A`` in CSR."""
        from scipy import sparse

        P, q, A, lo, hi, p_data, _, _ = self.matrices(dur)
        sc = 1.0 / float(np.max(np.abs(p_data)))
        Pf = ((P + P.T - sparse.diags(P.diagonal())) * sc).tocsc()
        return Pf, q * sc, A.tocsr(), lo, hi, sc

    def matrices(self, dur: np.ndarray):
        from scipy import sparse

        t_ref = float(np.median(dur))
        w = (dur / t_ref) ** (1 - 2 * self.order)
        snap = 2.0 * self._p_base * w[self._p_blk]
        p_snap = sparse.csc_matrix((snap, self._p_indices, self._p_indptr),
                                   shape=(self.nv, self.nv))
        reg = 2.0 * self.regularization * float(np.max(np.abs(snap))) * \
            (dur / t_ref)[self._p_blk] * self._p_gram
        p_data = snap + reg
        P = sparse.csc_matrix((p_data, self._p_indices, self._p_indptr),
                              shape=(self.nv, self.nv))
        tbar = np.ones(self.n_rows)
        pairs = self._tbar_pair
        has = pairs[:, 0] >= 0
        tbar[has] = 0.5 * (dur[pairs[has, 0]] + dur[pairs[has, 1]])
        scale = np.ones(len(self._a_base))
        sel = self._a_piece >= 0
        scale[sel] = (tbar[self._a_row[sel]] / dur[self._a_piece[sel]]) ** self._a_power[sel]
        a_data = self._a_base * scale
        A = sparse.csc_matrix((a_data, self._a_indices, self._a_indptr),
                              shape=(self.n_rows, self.nv))
        lo = self._lo0 + self._lo1 * dur[self._lo_j] ** self._lo_p
        hi = self._hi0 + self._hi1 * dur[self._hi_j] ** self._hi_p
        # the speed / acceleration polygons a hair inside (1e-9 relative), so that rounding
        # (of the solve, or of the pieces in powers of time) never puts an exact solution's
        # derivative on the outside
        hi = np.where(self._tight_rel > 0, hi - 1e-9 * np.abs(hi), hi)
        ar = A @ self.rvec
        q = p_snap @ self.rvec + p_snap.T @ self.rvec - p_snap.diagonal() * self.rvec
        return P, q, A, lo - ar, hi - ar, p_data, a_data, t_ref

    def solve(self, dur: np.ndarray, *, eps: float = 1e-3, max_iter: int = 4000,
              finish: bool = True, polish: bool = False) -> _QPSolution:
        """OSQP (loose, warm started) on the QP with slightly tightened inequality bounds, then,
        with ``finish``, the exact active-set finisher (:func:`_finish`, also :meth:`finish`).

        The ADMM solution of the tightened QP meets the true bounds (OSQP's residual is far
        below the 1e-4 relative tightening), so it is usable as it is, only not optimal to
        better than about 1e-3 in the objective."""
        import osqp

        P, q, A, lo, hi, p_data, a_data, _ = self.matrices(dur)
        sc = 1.0 / float(np.max(np.abs(p_data)))
        P = P * sc
        q = q * sc
        p_data = p_data * sc
        tight = self._tighten(dur)
        lo_t = np.where(self._ineq, lo + tight, lo)
        hi_t = np.where(self._ineq, hi - tight, hi)
        lo_t = np.minimum(lo_t, hi_t)
        t0 = time.perf_counter()
        if self._solver is None:
            solver = osqp.OSQP()
            solver.setup(P, q, A, lo_t, hi_t, verbose=False, eps_abs=eps, eps_rel=eps,
                         max_iter=max_iter, polishing=polish, polish_refine_iter=5,
                         warm_starting=True, adaptive_rho=True, scaling=10)
            self._solver = solver
        else:
            solver = self._solver
            solver.update_settings(eps_abs=eps, eps_rel=eps, max_iter=max_iter,
                                   polishing=polish)
            solver.update(q=q, l=lo_t, u=hi_t, Px=p_data, Ax=a_data)
            if self._last is not None:
                x_last, y_last, sc_last = self._last
                solver.warm_start(x=x_last, y=y_last * (sc / sc_last))
        res = solver.solve(raise_error=False)
        status_val = int(res.info.status_val)
        iters = int(res.info.iter)
        status = str(res.info.status)
        elapsed = time.perf_counter() - t0
        x = None if res.x is None else np.asarray(res.x, dtype=float)
        if x is None or not np.all(np.isfinite(x)) or status_val not in (1, 2, 7, 8):
            self._pending = None
            return _QPSolution(False, status, None, iters, elapsed)
        y = np.asarray(res.y, dtype=float)
        self._last = (x.copy(), y.copy(), sc)
        self._pending = (P, q, A, lo, hi, x, y)
        # usable as it is when it meets the true constraints (to 1e-8): with polishing (an
        # exact solve on OSQP's guess of the active set) the equalities are exact and, thanks
        # to the tightening, the inequalities strict
        ax = A @ x
        eq_res = float(np.max(np.abs(ax[~self._ineq] - hi[~self._ineq]), initial=0.0))
        viol = float(max(np.max(ax - hi, initial=0.0), np.max(lo - ax, initial=0.0)))
        feasible = status_val in (1, 2) and eq_res <= 1e-8 and viol <= 1e-8
        if not feasible:
            status = f"{status} (polishing {'failed' if res.info.status_polish < 0 else 'off'})"
        sol = _QPSolution(status_val in (1, 2), status, self._unflat(x + self.rvec), iters,
                          elapsed, x, feasible=feasible)
        if finish:
            sol = self.finish(sol)
        return sol

    def solve_active(self, dur: np.ndarray, *, start: tuple | None = None, rounds: int = 6,
                     rebases: int = 0) -> _QPSolution | None:
        """The exact optimum for ``dur`` found by block exchanges of held rows from the last
        active set (:meth:`state`) or ``start``, or None.

        One sparse KKT factorisation on the equality rows and the held rows (regularised LU,
        iterative refinement on the exact matrix, as in :func:`_certify`); the point is the
        optimum when it meets every other row (to 1e-9 relative) and the held rows'
        multipliers have the right signs (to ``_DEGENERATE`` of the largest).  An exchange
        holds the rows the point crosses and releases the wrongly signed ones, through a
        small dense Schur complement on the same factorisation (a released row's multiplier
        is constrained to 0); after ``_ACTIVE_CHANGES`` changes the held rows are factored
        anew (at most ``rebases`` times), and after ``rounds`` exchanges on one factorisation
        it gives up.  Much cheaper than :meth:`finish` when the durations changed a little;
        the solution is exact but not certified (no duality-gap bound)."""
        from scipy import sparse
        from scipy.sparse.linalg import splu

        active = self._active if start is None else start
        if active is None or len(active[0]) != self.n_rows:
            return None
        t0 = time.perf_counter()
        Pf, q, A, lo, hi, sc = self._scaled_kkt(dur)
        n = self.nv
        eq = ~self._ineq
        fin_u, fin_l = np.isfinite(hi), np.isfinite(lo)
        scale_u = 1.0 + np.abs(np.where(fin_u, hi, 0.0))
        scale_l = 1.0 + np.abs(np.where(fin_l, lo, 0.0))
        up = active[0] & fin_u & ~eq
        low = active[1] & fin_l & ~eq & ~up
        delta = 1e-12
        for _ in range(rebases + 1):
            up0, low0 = up.copy(), low.copy()
            base = np.flatnonzero(eq | up0 | low0)
            pos = np.full(self.n_rows, -1)
            pos[base] = np.arange(len(base))
            aw = A[base]
            nb = n + len(base)
            kk = sparse.bmat([[Pf + delta * sparse.identity(n), aw.T],
                              [aw, -delta * sparse.identity(len(base))]], format="csc")
            k0 = sparse.bmat([[Pf, aw.T], [aw, None]], format="csc")
            try:
                lu = splu(kk)
            except RuntimeError:
                return None
            r0 = np.concatenate([-q, np.where(up0[base] | eq[base], hi[base], lo[base])])
            added: list[int] = []          # rows held beyond the base
            released: list[int] = []       # base rows let go (their multiplier fixed at 0)
            cols: dict[int, np.ndarray] = {}   # K⁻¹ Cᵀ per change
            for _ in range(rounds + 1):
                chg = added + released
                cmat = np.zeros((len(chg), nb))
                for k, i in enumerate(chg):
                    if pos[i] >= 0:
                        cmat[k, n + pos[i]] = 1.0
                    else:
                        cmat[k, A.indices[A.indptr[i]:A.indptr[i + 1]]] = \
                            A.data[A.indptr[i]:A.indptr[i + 1]]
                    if i not in cols:
                        cols[i] = lu.solve(cmat[k])
                cval = np.array([(hi[i] if up[i] else lo[i]) if pos[i] < 0 else 0.0
                                 for i in chg])
                zc = np.array([cols[i] for i in chg]).reshape(len(chg), nb).T   # (nb, k)
                cmat = sparse.csr_matrix(cmat)
                s = np.asarray(cmat @ zc)
                # held rows can be dependent (the velocity control points on either side of a
                # joint): a relative 1e-10 dual regularisation keeps their Schur block regular
                held_new = np.array([pos[i] < 0 for i in chg], dtype=bool)
                s[np.diag_indices(len(chg))] += np.where(
                    held_new, 1e-10 * np.abs(np.diag(s)) + 1e-300, 0.0)
                try:
                    z, nu = _bordered_solve(lu, cmat, zc, s, r0, cval)
                    for _ in range(2):
                        rt = r0 - (k0 @ z + (cmat.T @ nu if chg else 0.0))
                        dz, dnu = _bordered_solve(lu, cmat, zc, s, rt, cval - cmat @ z)
                        z, nu = z + dz, nu + dnu
                except np.linalg.LinAlgError:
                    logger.debug("QP: active-set exchanges: dependent rows")
                    return None            # dependent changes: the finisher handles them
                if not (np.all(np.isfinite(z)) and np.all(np.isfinite(nu))):
                    return None
                x = z[:n]
                lam = np.zeros(self.n_rows)
                lam[base] = z[n:]
                for i, v in zip(chg, nu, strict=True):
                    if pos[i] < 0:
                        lam[i] = v
                ax = A @ x
                v_up = np.where(fin_u & ~up & ~eq, (ax - hi) / scale_u, 0.0)
                v_lo = np.where(fin_l & ~low & ~eq, (lo - ax) / scale_l, 0.0)
                held = up | low
                tol = _DEGENERATE * max(float(np.max(np.abs(lam[held]))) if held.any()
                                        else 0.0, 1e-300)
                v_w = np.where(up, -lam, 0.0) + np.where(low, lam, 0.0)
                # the worst few of each kind per exchange: the crossed rows of one contact
                # come in clusters, and holding them all at once overshoots
                over, under, wrong = (_worst(v, 1e-9 if k < 2 else tol, _ACTIVE_BLOCK)
                                      for k, v in enumerate((v_up, v_lo, v_w)))
                if not (over.any() or under.any() or wrong.any()):
                    self._active = (up, low)
                    self._last = (x.copy(), lam.copy(), sc)
                    self._pending = None
                    return _QPSolution(True, "solved (exact on the active set, not certified)",
                                       self._unflat(x + self.rvec), 0,
                                       time.perf_counter() - t0, x, feasible=True,
                                       exact=True)
                for i in np.flatnonzero(over | under):
                    up[i], low[i] = bool(over[i]), bool(under[i])
                    if pos[i] >= 0:
                        if up[i] != up0[i]:
                            logger.debug("QP: active-set exchanges: a row at its other bound")
                            return None    # held at its other bound: not this simple
                        released.remove(i)  # a released base row back at its bound
                        cols.pop(i, None)
                    else:
                        added.append(i)
                for i in np.flatnonzero(wrong):
                    up[i] = low[i] = False
                    if pos[i] >= 0:
                        released.append(i)
                    else:
                        added.remove(i)
                        cols.pop(i, None)
                if len(added) + len(released) > _ACTIVE_CHANGES:
                    break                  # factor the held rows anew
            else:
                logger.debug("QP: active-set exchanges: %d rounds (%d held, %d released)",
                             rounds, len(added), len(released))
                return None                # exchanges cycle, or too slowly
        logger.debug("QP: active-set exchanges: more than %d changes", _ACTIVE_CHANGES)
        return None

    def certify_active(self, dur: np.ndarray) -> _QPSolution | None:
        """Certify the last exact solution (:meth:`solve_active`) for ``dur`` as the finisher
        does (:func:`_certify`), without its steps: the working-set problem with the dual
        regularisation ``_DUAL_REG S_ii`` on the held rows (``S_ii`` as the finisher last
        computed them, :func:`_fill_sdiag` for the others) solved by one sparse KKT
        factorisation; None when its multipliers are wrongly signed or it is not feasible."""
        from scipy import sparse
        from scipy.sparse.linalg import splu

        if self._active is None or len(self._active[0]) != self.n_rows or not self._sdiag:
            return None
        t0 = time.perf_counter()
        Pf, q, A, lo, hi, sc = self._scaled_kkt(dur)
        n = self.nv
        eq = ~self._ineq
        up, low = self._active
        rows = np.flatnonzero(eq | up | low)
        held = ~eq[rows]
        eq_rows = np.flatnonzero(eq)
        try:
            _fill_sdiag(self._sdiag, Pf, q, A, eq_rows, hi[eq_rows], rows[held])
        except RuntimeError:
            return None
        dreg = np.array([_DUAL_REG * abs(self._sdiag[int(i)]) if h else 0.0
                         for i, h in zip(rows, held, strict=True)])
        aw = A[rows]
        b = np.where(up[rows] | eq[rows], hi[rows], lo[rows])
        delta = 1e-10
        kk = sparse.bmat([[Pf + delta * sparse.identity(n), aw.T],
                          [aw, -sparse.diags(np.maximum(dreg, delta))]], format="csc")
        k0 = sparse.bmat([[Pf, aw.T], [aw, -sparse.diags(dreg)]], format="csc")
        rhs = np.concatenate([-q, b])
        try:
            lu = splu(kk)
        except RuntimeError:
            return None
        z = lu.solve(rhs)
        for _ in range(2):
            z = z + lu.solve(rhs - k0 @ z)
        if not np.all(np.isfinite(z)):
            return None
        lam = np.zeros(self.n_rows)
        lam[rows] = z[n:]
        mu = lam[rows[held]]
        tol_d = 1e-9 * max(1.0, float(np.max(np.abs(mu))) if len(mu) else 1.0)
        wrong = np.where(up, -lam, 0.0) + np.where(low, lam, 0.0)
        # wrongly signed by little (relative): degenerate, multiplier 0 (as the finisher)
        if np.any(wrong > max(_DEGENERATE * (float(np.max(np.abs(mu))) if len(mu) else 0.0),
                              10.0 * tol_d)):
            return None
        lam[wrong > tol_d] = 0.0
        fin_u, fin_l = np.isfinite(hi), np.isfinite(lo)
        out = _certify(Pf, q, A, lo, hi, eq, up, low, z[:n], lam,
                       1.0 + np.abs(np.where(fin_u, hi, 0.0)),
                       1.0 + np.abs(np.where(fin_l, lo, 0.0)))
        if out is None or out[0] != "ok":
            return None
        x, gap = out[1], out[2]
        certified = bool(gap <= _CERTIFY_GAP)
        self._last = (x.copy(), lam.copy(), sc)
        self.last_gap = gap
        status = "solved (KKT certified)" if certified else \
            f"solved (active set; duality-gap bound {gap:.1e}, not certified)"
        logger.debug("QP: certified on the active set (%d rows), gap %.1e", int(held.sum()), gap)
        return _QPSolution(True, status, self._unflat(x + self.rvec), 0,
                           time.perf_counter() - t0, x, certified=certified, feasible=True,
                           exact=True)

    def finish_exact(self, dur: np.ndarray) -> _QPSolution:
        """The finisher (warm: the last active set) started from the last solution, which
        must be an exact, feasible one for these durations (:meth:`solve_active`): no ADMM
        solve first."""
        P, q, A, lo, hi, p_data, _, _ = self.matrices(dur)
        sc = 1.0 / float(np.max(np.abs(p_data)))
        x, y, _ = self._last
        self._pending = (P * sc, q * sc, A, lo, hi, x, y)
        return self.finish(_QPSolution(True, "exact start", self._unflat(x + self.rvec), 0,
                                       0.0, x, feasible=True, exact=True))

    def finish(self, sol: _QPSolution) -> _QPSolution:
        """Run the exact finisher from the last ADMM solution (warm: the last active set)."""
        if self._pending is None:
            return sol
        P, q, A, lo, hi, x, y = self._pending
        t0 = time.perf_counter()
        guess = self._active
        if guess is not None and len(guess[0]) == len(lo):
            # of the last active set, only the rows near their bound at the new point: a
            # stale row can lead the active-set steps far astray
            ax = A @ x
            su = 1.0 + np.abs(np.where(np.isfinite(hi), hi, 0.0))
            sl = 1.0 + np.abs(np.where(np.isfinite(lo), lo, 0.0))
            with np.errstate(invalid="ignore"):
                guess = (guess[0] & ((hi - ax) / su <= _GUESS_SLACK),
                         guess[1] & ((ax - lo) / sl <= _GUESS_SLACK))
        xf, yf, certified, steps, active = _finish(P, q, A, lo, hi, x, y, guess=guess,
                                                   max_steps=self.finish_budget,
                                                   sdiag=self._sdiag)
        logger.debug("QP: OSQP %s after %d iterations; finisher %d step(s), %s", sol.status,
                     sol.iterations, steps, "certified" if certified else "NOT certified")
        self.finish_steps += steps
        elapsed = sol.solve_time + time.perf_counter() - t0
        if active is None:
            return _QPSolution(sol.ok, sol.status, sol.control_points, sol.iterations, elapsed,
                               sol.x, feasible=sol.feasible)
        self._active = active[:2]
        self._last = (xf.copy(), yf.copy(), self._last[2])
        self._pending = None
        self.last_gap = active[2]
        status = "solved (KKT certified)" if certified else \
            f"solved (active set; duality-gap bound {active[2]:.1e}, not certified)"
        return _QPSolution(True, status, self._unflat(xf + self.rvec), sol.iterations, elapsed,
                           xf, certified=certified, feasible=True, exact=True)


def _worst(v: np.ndarray, tol: float, k: int) -> np.ndarray:
    """Mask of the (at most ``k``) largest entries of ``v`` above ``tol``."""
    idx = np.flatnonzero(v > tol)
    if len(idx) > k:
        idx = idx[np.argsort(v[idx])[-k:]]
    out = np.zeros(len(v), dtype=bool)
    out[idx] = True
    return out


def _bordered_solve(lu, cmat, zc: np.ndarray, s: np.ndarray, rt: np.ndarray,
                    rb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``[[K, Cᵀ], [C, 0]] [z; nu] = [rt; rb]`` from the factorisation ``lu`` of ``K``,
    ``zc = K⁻¹ Cᵀ`` and the Schur complement ``s = C zc`` (small, dense; ``C`` sparse)."""
    z = lu.solve(rt)
    if not s.shape[0]:
        return z, np.zeros(0)
    nu = _small_solve(s, cmat @ z - rb)
    return z - zc @ nu, nu


def _small_solve(s: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``s⁻¹ r`` for a small dense ``s`` by Gaussian elimination with partial pivoting, in
    numpy row operations: no LAPACK (its multithreaded BLAS-3 can be slower than this by
    orders of magnitude on a busy machine).  Raises ``LinAlgError`` when singular."""
    # symmetric diagonal scaling first: the entries of a held row and of a released one
    # differ by many orders of magnitude
    dg = np.abs(np.diag(np.asarray(s, dtype=float)))
    sd = np.where(dg > 0, 1.0 / np.sqrt(np.where(dg > 0, dg, 1.0)), 1.0)
    a = np.asarray(s, dtype=float) * sd[:, None] * sd[None, :]
    b = np.asarray(r, dtype=float) * sd
    k = len(b)
    tiny = 1e-14 * max(float(np.max(np.abs(a))) if k else 0.0, 1e-300)
    for j in range(k):
        p = j + int(np.argmax(np.abs(a[j:, j])))
        if abs(a[p, j]) <= tiny:
            raise np.linalg.LinAlgError("singular Schur complement")
        if p != j:
            a[[j, p]] = a[[p, j]]
            b[[j, p]] = b[[p, j]]
        f = a[j + 1:, j] / a[j, j]
        a[j + 1:, j:] -= f[:, None] * a[j, j:][None, :]
        b[j + 1:] -= f * b[j]
    x = np.zeros(k)
    for j in range(k - 1, -1, -1):
        x[j] = (b[j] - float(a[j, j + 1:] @ x[j + 1:])) / a[j, j]
    return x * sd


class _KKT:
    """The equality-constrained KKT matrix ``[[P, A_Eᵀ], [A_E, 0]]``, factored once (sparse LU
    of the regularised quasi-definite matrix, one step of iterative refinement on the exact
    one).  Inequality rows of a working set enter through a dense Schur complement."""

    def __init__(self, Pf, a_eq, b_eq: np.ndarray, q: np.ndarray):
        from scipy import sparse
        from scipy.sparse.linalg import splu

        n, ne = Pf.shape[0], a_eq.shape[0]
        delta = 1e-10
        reg = sparse.bmat([[Pf + delta * sparse.identity(n), a_eq.T],
                           [a_eq, -delta * sparse.identity(ne)]], format="csc")
        self.exact = sparse.bmat([[Pf, a_eq.T], [a_eq, None]], format="csc")
        self.lu = splu(reg)
        self.n = n
        self.z0 = self.solve(np.concatenate([-q, b_eq]), refine=2)

    def solve(self, rhs: np.ndarray, refine: int = 1) -> np.ndarray:
        z = self.lu.solve(rhs)
        for _ in range(refine):
            z = z + self.lu.solve(rhs - self.exact @ z)
        return z


class _WorkingSet:
    """Inequality rows held at a bound, with ``W = K_E⁻¹ [A_Wᵀ; 0]`` and the Cholesky factor
    ``L`` of the Schur complement ``S = A_W W[:n]`` (symmetric positive semi-definite) plus a
    dual regularisation ``1e-8 S_ii`` on its diagonal, both updated a row at a time: adding a
    row costs one sparse solve and one triangular solve, removing one a rank-one update.  (No
    dense factorisation: multithreaded BLAS-3 calls on small matrices can be slower than these
    updates by orders of magnitude on a busy machine.)"""

    def __init__(self, kkt: _KKT, A, sdiag: dict | None = None):
        self.kkt, self.A, self.n = kkt, A, kkt.n
        self.sdiag = {} if sdiag is None else sdiag     # S_ii per row, kept for the caller
        self.rows: list[int] = []
        self.cols = np.zeros((len(kkt.z0), 16))
        self.L = np.zeros((16, 16))
        self.az0: list[float] = []
        self._cache: dict[int, np.ndarray] = {}
        self._floor = 0.0

    def _row(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Column indices and values of row ``i`` of ``A`` (CSR)."""
        lo_, hi_ = self.A.indptr[i], self.A.indptr[i + 1]
        return self.A.indices[lo_:hi_], self.A.data[lo_:hi_]

    def _column(self, i: int) -> np.ndarray:
        w = self._cache.get(i)
        if w is None:
            rhs = np.zeros(len(self.kkt.z0))
            idx, val = self._row(i)
            rhs[idx] = val
            w = self._cache[i] = self.kkt.solve(rhs)
        return w

    def add(self, i: int) -> None:
        from scipy.linalg import solve_triangular

        k = len(self.rows)
        if k == self.cols.shape[1]:
            self.cols = np.concatenate([self.cols, np.zeros_like(self.cols)], axis=1)
            grown = np.zeros((2 * k, 2 * k))
            grown[:k, :k] = self.L[:k, :k]
            self.L = grown
        w = self._column(i)
        idx, val = self._row(i)
        self.cols[:, k] = w
        s_new = val @ self.cols[idx, :k + 1]
        d = float(s_new[k])
        self.sdiag[i] = d
        self._floor = max(self._floor, 1e-14 * abs(d))
        reg = _DUAL_REG * abs(d)
        if k:
            lk = solve_triangular(self.L[:k, :k], s_new[:k], lower=True, check_finite=False)
            self.L[k, :k] = lk
            with np.errstate(over="ignore", invalid="ignore"):   # non-finite: caught later
                piv = d + reg - float(lk @ lk)
        else:
            piv = d + reg
        # a (numerically) dependent row keeps at least the regularisation as its pivot
        self.L[k, k] = math.sqrt(max(piv, reg, self._floor, 1e-300))
        self.rows.append(i)
        self.az0.append(float(val @ self.kkt.z0[idx]))

    def remove(self, i: int) -> None:
        k = self.rows.index(i)
        last = len(self.rows) - 1
        L = self.L
        x = L[k + 1:last + 1, k].copy()
        # drop row and column k, then fold the column back in: L22 L22ᵀ + x xᵀ
        L[k:last, :k] = L[k + 1:last + 1, :k]
        L[k:last, k:last] = L[k + 1:last + 1, k + 1:last + 1]
        L[last, :] = 0.0
        L[:, last] = 0.0
        for j in range(len(x)):
            jj = k + j
            r = math.hypot(L[jj, jj], x[j])
            c, s = r / L[jj, jj], x[j] / L[jj, jj]
            L[jj, jj] = r
            if j + 1 < len(x):
                col = L[jj + 1:last, jj]
                col += s * x[j + 1:]
                col /= c
                x[j + 1:] = c * x[j + 1:] - s * col
        self.cols[:, k:last] = self.cols[:, k + 1:last + 1]
        del self.rows[k]
        del self.az0[k]

    def solve(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Optimum ``z`` (n + ne,) on the working set with bounds ``b`` and multipliers."""
        from scipy.linalg import solve_triangular

        k = len(self.rows)
        if k == 0:
            return self.kkt.z0, np.zeros(0)
        L = self.L[:k, :k]
        rhs = np.asarray(self.az0) - b
        mu = solve_triangular(L, rhs, lower=True, check_finite=False)
        mu = solve_triangular(L.T, mu, lower=False, check_finite=False)
        return self.kkt.z0 - self.cols[:, :k] @ mu, mu


def _fill_sdiag(sdiag: dict, Pf, q: np.ndarray, A, eq_rows: np.ndarray, b_eq: np.ndarray,
                rows) -> None:
    """Add to ``sdiag`` the Schur diagonals ``S_ii = a_i K_E⁻¹ a_iᵀ`` (the scale of the dual
    regularisation, :class:`_WorkingSet`) of the ``rows`` it lacks: one factorisation of the
    equality KKT matrix and one solve per row."""
    missing = [int(i) for i in rows if int(i) not in sdiag]
    if not missing:
        return
    kkt = _KKT(Pf, A[eq_rows], b_eq, q)
    for i in missing:
        rhs = np.zeros(len(kkt.z0))
        lo_, hi_ = A.indptr[i], A.indptr[i + 1]
        rhs[A.indices[lo_:hi_]] = A.data[lo_:hi_]
        sdiag[i] = float(A.data[lo_:hi_] @ kkt.solve(rhs)[A.indices[lo_:hi_]])


class _BorderedSet:
    """The working set of :class:`_WorkingSet` on a factorised base: the equality KKT matrix
    bordered by the rows of a warm start (``base``, dual regularisation ``_DUAL_REG S_ii``
    with ``S_ii`` as the finisher last computed them, :func:`_fill_sdiag` for the others),
    factored once (regularised LU, refinement on the exact matrix); later changes -- a row
    held beyond the base, or a base row released (its multiplier constrained to 0) -- enter
    through a small dense Schur complement.  A warm start of ``k`` rows then costs one
    factorisation instead of ``k`` sparse solves.  Same iterates as :class:`_WorkingSet` up
    to the regularisation's values."""

    def __init__(self, Pf, q: np.ndarray, A, eq_rows: np.ndarray, b_eq: np.ndarray,
                 base: np.ndarray, b_base: np.ndarray, sdiag: dict):
        from scipy import sparse
        from scipy.sparse.linalg import splu

        self.A, self.n, self.ne = A, Pf.shape[0], len(eq_rows)
        self.base = [int(i) for i in base]
        self.pos = {i: k for k, i in enumerate(self.base)}
        self.sdiag = sdiag
        _fill_sdiag(sdiag, Pf, q, A, eq_rows, b_eq, self.base)
        dreg = np.array([_DUAL_REG * abs(sdiag[i]) for i in self.base])
        ae, ab = A[eq_rows], A[base]
        n, ne, nb = self.n, self.ne, len(base)
        delta = 1e-10
        reg = sparse.bmat([[Pf + delta * sparse.identity(n), ae.T, ab.T],
                           [ae, -delta * sparse.identity(ne), None],
                           [ab, None, -sparse.diags(np.maximum(dreg, delta))]], format="csc")
        self.exact = sparse.bmat([[Pf, ae.T, ab.T], [ae, None, None],
                                  [ab, None, -sparse.diags(dreg)]], format="csc")
        self.lu = splu(reg)
        self.size = n + ne + nb
        rhs = np.concatenate([-q, b_eq, b_base])
        self.y0 = self._solve(rhs, 2)
        self.released: list[int] = []
        self.added: list[int] = []
        self.dadd: list[float] = []
        self.cols: dict[tuple, np.ndarray] = {}

    def _solve(self, rhs: np.ndarray, refine: int = 1) -> np.ndarray:
        z = self.lu.solve(rhs)
        for _ in range(refine):
            z = z + self.lu.solve(rhs - self.exact @ z)
        return z

    def _crow(self, key: tuple) -> np.ndarray:
        v = np.zeros(self.size)
        kind, i = key
        if kind == "r":
            v[self.n + self.ne + self.pos[i]] = 1.0
        else:
            lo_, hi_ = self.A.indptr[i], self.A.indptr[i + 1]
            v[self.A.indices[lo_:hi_]] = self.A.data[lo_:hi_]
        return v

    @property
    def rows(self) -> list[int]:
        gone = set(self.released)
        return [i for i in self.base if i not in gone] + self.added

    def add(self, i: int) -> None:
        # (a released base row held again stays released and is held anew: maybe at its
        # other bound)
        col = self.cols.get(("a", i))
        if col is None:
            col = self.cols[("a", i)] = self._solve(self._crow(("a", i)))
        d = float(self._crow(("a", i)) @ col)
        self.sdiag.setdefault(i, d)
        self.added.append(i)
        self.dadd.append(_DUAL_REG * abs(self.sdiag.get(i, d)))

    def remove(self, i: int) -> None:
        if i in self.added:
            k = self.added.index(i)
            del self.added[k]
            del self.dadd[k]
        else:
            self.released.append(i)
            if ("r", i) not in self.cols:
                self.cols[("r", i)] = self._solve(self._crow(("r", i)))

    def solve(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`_WorkingSet.solve`: ``z`` (n + ne,) and the multipliers of ``rows``."""
        keys = [("r", i) for i in self.released] + [("a", i) for i in self.added]
        rows = self.rows
        nbase = len(rows) - len(self.added)
        n_all = self.n + self.ne
        y = self.y0
        nu = np.zeros(0)
        if keys:
            from scipy import sparse

            cmat = sparse.csr_matrix(np.array([self._crow(k) for k in keys]))
            zc = np.array([self.cols[k] for k in keys]).T
            s = np.asarray(cmat @ zc)
            s[np.diag_indices(len(keys))] += np.r_[np.zeros(len(self.released)), self.dadd]
            cval = np.r_[np.zeros(len(self.released)), b[nbase:]]
            nu = _small_solve(s, cmat @ y - cval)
            y = y - zc @ nu
        mu_base = np.array([y[n_all + self.pos[i]] for i in rows[:nbase]])
        return y[:n_all], np.r_[mu_base, nu[len(self.released):]]


def _certify(Pf, q, A, lo, hi, eq, up, low, x_reg, lam, scale_u, scale_l):
    """Certify the active-set solution with a duality-gap bound.

    ``x_reg, lam`` solve the working-set problem with the dual regularisation: a KKT pair
    (stationary, multipliers correctly signed, the other rows feasible) of the QP whose held
    rows are moved to ``b' = A_W x_reg``.  The value function ``v(b)`` is convex with
    subgradient ``-lam``, so ``v(b) >= f(x_reg) - lam · (b - b')``: a lower bound on the true
    optimum, as exact as the pair's stationarity.  (Multipliers recomputed at ``x``, or the
    Lagrangian dual ``-½ wᵀP⁻¹w - lam · b``, are no better: at the exact solution the
    stationarity residual cannot be pushed below about 1e-3 relative in double precision
    when the tie-breaker is weaker than 1e-9.)
    ``x``: the held rows at their true bounds, by a direct sparse KKT solve
    (regularised LU plus iterative refinement on the exact matrix), checked feasible to 1e-9
    (relative), else the rows it crosses are returned (``("cross", upper rows, lower rows)``:
    the working set was incomplete).  Returns ``("ok", x, gap)`` with ``gap = |f(x) - bound|``
    relative to the objective's scale ``|½xᵀPx| + |qᵀx|`` (two-sided: the regularised pair is
    stationary only to the accuracy of the ill-conditioned solves, which puts some noise on
    the bound; :data:`_CERTIFY_GAP` decides), or None if the KKT matrix is singular.
    """
    from scipy import sparse
    from scipy.sparse.linalg import splu

    n = Pf.shape[0]
    rows = np.flatnonzero(eq | up | low)
    aw = A[rows]
    b = np.where(eq[rows] | up[rows], hi[rows], lo[rows])
    delta = 1e-12
    kk = sparse.bmat([[Pf + delta * sparse.identity(n), aw.T],
                      [aw, -delta * sparse.identity(len(rows))]], format="csc")
    k0 = sparse.bmat([[Pf, aw.T], [aw, None]], format="csc")
    rhs = np.concatenate([-q, b])
    try:
        lu = splu(kk)
    except RuntimeError:
        return None
    z = lu.solve(rhs)
    for _ in range(3):
        z = z + lu.solve(rhs - k0 @ z)
    x = z[:n]
    if not np.all(np.isfinite(z)):
        return None
    ax = A @ x
    fin_u, fin_l = np.isfinite(hi), np.isfinite(lo)
    over = np.where(fin_u & ~up, (ax - hi) / scale_u, 0.0)
    under = np.where(fin_l & ~low, (lo - ax) / scale_l, 0.0)
    if max(float(over.max()), float(under.max())) > 1e-9:
        # the working set is incomplete: its exact solution crosses these rows
        return "cross", np.flatnonzero(over > 1e-9), np.flatnonzero(under > 1e-9)

    def f(v: np.ndarray) -> tuple[float, float]:
        quad = 0.5 * float(v @ (Pf @ v))
        lin = float(q @ v)
        return quad + lin, abs(quad) + abs(lin)

    f_x, size = f(x)
    f_reg, _ = f(x_reg)
    bound = f_reg - float(lam[rows] @ (b - aw @ x_reg))
    return "ok", x, abs(f_x - bound) / max(size, 1e-300)


def _finish(P, q, A, lo, hi, x, y, *, max_steps: int = 400, guess: tuple | None = None,
            sdiag: dict | None = None):
    """Exact optimum of ``min ½xᵀPx + qᵀx`` s.t. ``lo <= Ax <= hi`` from an ADMM point.

    A primal active-set method (``P`` upper triangular; equality rows ``lo == hi`` always
    active) in range-space form: the equality KKT matrix is factored once (:class:`_KKT`) and
    the working set of inequality rows enters through its Schur complement, updated a row at a
    time (:class:`_WorkingSet`), so a step costs a sparse solve for an entering row plus a
    small dense Cholesky solve.  The start ``x`` is OSQP's solution of the QP with its
    inequality bounds tightened, so it is feasible; the working set starts as the rows with a
    non-negligible OSQP multiplier (and ``guess``, e.g. the previous solve's active set).  Each
    step moves towards the optimum on the working set as far as the other rows allow (ratio
    test; the blocking row joins the set); at a full step the row with the most wrongly
    signed multiplier leaves (except a row released twice already: degenerate, its multiplier
    zero to rounding -- without this, releasing it and adding it back when the exact solution
    crosses it can cycle), or, if none, the point is the certified optimum (KKT conditions:
    feasibility to 1e-9, multiplier signs).  The min-snap QP is very ill-conditioned in the
    long-wavelength directions (the condition number of its reduced Hessian grows like
    ``m⁸``), so ADMM stops with small residuals far from the minimiser; this step gives the
    exact optimum.

    Returns ``(x, y, certified, steps, (up, low))``, ``y`` in OSQP's sign convention (upper
    bound active: ``y > 0``) and the final working set.
    """
    from scipy import sparse

    Pf = (P + P.T - sparse.diags(P.diagonal())).tocsc()
    A = A.tocsr()
    n = Pf.shape[0]
    eq = lo == hi
    eq_rows = np.flatnonzero(eq)
    fin_u = np.isfinite(hi)
    fin_l = np.isfinite(lo)
    y = np.asarray(y, dtype=float)
    ymax = float(np.max(np.abs(y))) if len(y) else 0.0
    up = ~eq & fin_u & (y > 1e-9 * ymax)
    low = ~eq & fin_l & (y < -1e-9 * ymax) & ~up
    if guess is not None and len(guess[0]) == len(lo):
        up |= guess[0] & ~eq & fin_u & ~low
        low |= guess[1] & ~eq & fin_l & ~up
    x = np.asarray(x, dtype=float).copy()
    scale_u = 1.0 + np.abs(np.where(fin_u, hi, 0.0))
    scale_l = 1.0 + np.abs(np.where(fin_l, lo, 0.0))
    start = np.flatnonzero(up | low)
    ws = None
    if sdiag and len(start) >= _BORDERED_MIN:
        # a warm start: the held rows in one factorisation (_BorderedSet)
        try:
            ws = _BorderedSet(Pf, q, A, eq_rows, hi[eq_rows], start,
                              np.where(up[start], hi[start], lo[start]), sdiag)
        except RuntimeError:
            ws = None
    if ws is None:
        try:
            kkt = _KKT(Pf, A[eq_rows], hi[eq_rows], q)
        except RuntimeError:
            return x, y, False, 0, None
        ws = _WorkingSet(kkt, A, sdiag)
        for i in start:
            ws.add(int(i))
    lam = np.zeros(len(lo))
    removed = np.zeros(len(lo), dtype=np.int64)
    for step in range(1, max_steps + 1):
        rows = np.asarray(ws.rows, dtype=np.int64)
        b = np.where(up[rows], hi[rows], lo[rows])
        try:
            with np.errstate(over="ignore", invalid="ignore"):     # checked just below
                z, mu = ws.solve(b)
        except np.linalg.LinAlgError:
            if not isinstance(ws, _BorderedSet):
                return x, lam, False, step, None
            # dependent rows on the bordered base: the row-at-a-time working set copes
            try:
                kkt = _KKT(Pf, A[eq_rows], hi[eq_rows], q)
            except RuntimeError:
                return x, lam, False, step, None
            held = ws.rows
            ws = _WorkingSet(kkt, A, sdiag)
            for i in held:
                ws.add(int(i))
            rows = np.asarray(ws.rows, dtype=np.int64)
            with np.errstate(over="ignore", invalid="ignore"):
                z, mu = ws.solve(b)
        xs = z[:n]
        if not np.all(np.isfinite(xs)):
            return x, lam, False, step, None
        lam = np.zeros(len(lo))
        lam[eq_rows] = z[n:]
        lam[rows] = mu
        p = xs - x
        ax, ap = A @ x, A @ p
        ratio = np.full(len(lo), np.inf)
        mu_ = ~eq & ~up & fin_u & (ap > 0)
        ratio[mu_] = np.maximum(hi[mu_] - ax[mu_], 0.0) / ap[mu_]
        ratio_l = np.full(len(lo), np.inf)
        ml = ~eq & ~low & fin_l & (ap < 0)
        ratio_l[ml] = np.maximum(lo[ml] - ax[ml], 0.0) / ap[ml]
        iu, il = int(np.argmin(ratio)), int(np.argmin(ratio_l))
        alpha = min(1.0, ratio[iu], ratio_l[il])
        x = x + alpha * p
        if alpha < 1.0:
            if ratio[iu] <= ratio_l[il]:
                up[iu] = True
                ws.add(iu)
            else:
                low[il] = True
                ws.add(il)
            continue
        axx = A @ x
        over = np.where(fin_u & ~up & ~eq, (axx - hi) / scale_u, -np.inf)
        under = np.where(fin_l & ~low & ~eq, (lo - axx) / scale_l, -np.inf)
        k_o, k_u = int(np.argmax(over)), int(np.argmax(under))
        if max(over[k_o], under[k_u]) > 1e-9:      # a row violated from the start
            if over[k_o] >= under[k_u]:
                up[k_o] = True
                ws.add(k_o)
            else:
                low[k_u] = True
                ws.add(k_u)
            continue
        tol_d = 1e-9 * max(1.0, float(np.max(np.abs(mu))) if len(mu) else 1.0)
        wrong = np.where(up, -lam, 0.0) + np.where(low, lam, 0.0)
        # anti-cycling: a row released twice already whose multiplier is wrong by little
        # (relative to the largest) is degenerate -- its multiplier is zero to rounding, and
        # the optimum without it crosses it --: it stays, with multiplier 0
        stuck = (removed >= 2) & (wrong <= max(_DEGENERATE * (float(np.max(np.abs(mu)))
                                                              if len(mu) else 0.0),
                                               10.0 * tol_d))
        wrong[stuck] = 0.0
        lam[stuck] = 0.0
        k = int(np.argmax(wrong))
        if wrong[k] <= tol_d:
            # certify on the exact solution of the final working set (direct KKT solve)
            out = _certify(Pf, q, A, lo, hi, eq, up, low, xs, lam, scale_u, scale_l)
            if out is None:
                return x, lam, False, step, None
            if out[0] == "cross":              # add the rows the exact solution crosses
                for i in out[1][:8]:
                    up[i] = True
                    ws.add(int(i))
                for i in out[2][:8]:
                    if not up[i]:
                        low[i] = True
                        ws.add(int(i))
                continue
            # the exact, feasible solution of the working set; certified by the gap bound
            return out[1], lam, bool(out[2] <= _CERTIFY_GAP), step, (up.copy(), low.copy(),
                                                                     out[2])
        up[k] = False
        low[k] = False
        removed[k] += 1
        ws.remove(k)
    return x, lam, False, max_steps, None


def _same_face(nrm: np.ndarray, off: float, prev: _Seg) -> bool:
    """Whether ``nrm · x <= off`` (or its merged-gate opposite) is a face of ``prev``."""
    tol = 1e-12 * max(1.0, abs(off))
    for n2, o2, k2 in zip(prev.normals, prev.offsets, prev.kinds, strict=True):
        if k2 == 2 and np.array_equal(n2, -nrm) and o2 == -off:
            return True      # merged gate: an equality on the knot
        if k2 == 0 and abs(o2 - off) <= tol and float(np.max(np.abs(n2 - nrm))) <= 1e-12:
            return True
    return False


class _RowBuilder:
    """Rows of the constraint matrix, added in vectorised blocks.

    Each row's bounds are ``c0 + c1 * T[j] ** p`` (``lo`` and ``hi``); each entry's value is
    ``base * (Tbar_row / T[piece]) ** power`` (``piece = -1``: constant), ``Tbar_row`` the mean
    duration of the pair ``(tbar, tbar + 1)`` for continuity rows."""

    def __init__(self) -> None:
        self.n = 0
        self._e: list[tuple] = []
        self._b: list[tuple] = []
        self._t: list[tuple] = []
        self._tb: list[np.ndarray] = []

    def add(self, loc, col, val, *, piece=None, power=None, n_rows: int = 1, bounds,
            tighten=(0.0, 0.0), tbar=None) -> None:
        loc = np.asarray(loc, dtype=np.int64)
        k = len(loc)
        piece = np.full(k, -1, dtype=np.int64) if piece is None else np.asarray(piece)
        power = np.zeros(k) if power is None else np.asarray(power, dtype=float)
        self._e.append((loc + self.n, np.asarray(col, dtype=np.int64),
                        np.asarray(val, dtype=float), piece, power))
        out = []
        for c0, c1, j, p in bounds:
            out.append(tuple(np.broadcast_to(np.asarray(v, dtype=dt), (n_rows,)).copy()
                             for v, dt in ((c0, float), (c1, float), (j, np.int64),
                                           (p, float))))
        self._b.append(out)
        self._t.append((np.full(n_rows, tighten[0]), np.full(n_rows, tighten[1])))
        self._tb.append(np.full(n_rows, -1, dtype=np.int64) if tbar is None else
                        np.asarray(tbar, dtype=np.int64))
        self.n += n_rows

    def entries(self):
        return tuple(np.concatenate([e[i] for e in self._e]) for i in range(5))

    def bounds(self):
        lo = [np.concatenate([b[0][i] for b in self._b]) for i in range(4)]
        hi = [np.concatenate([b[1][i] for b in self._b]) for i in range(4)]
        return (*lo, *hi)

    def tightening(self):
        return (np.concatenate([t[0] for t in self._t]),
                np.concatenate([t[1] for t in self._t]))

    def tbar_pairs(self) -> np.ndarray:
        tb = np.concatenate(self._tb)
        return np.column_stack([tb, np.where(tb >= 0, tb + 1, -1)])


def _polygon_faces(vertices: np.ndarray) -> np.ndarray:
    """(angle of the normal, distance) (F, 2) of the faces of the polygon whose vertices lie
    on the unit circle at ``vertices`` (rad, increasing)."""
    out = []
    for f in range(len(vertices)):
        b0, b1 = vertices[f], vertices[(f + 1) % len(vertices)]
        if b1 < b0:
            b1 += 2 * math.pi
        out.append((0.5 * (b0 + b1), math.cos(0.5 * (b1 - b0))))
    return np.array(out)


def _speed_faces() -> np.ndarray:
    return _polygon_faces(_VEL_VERTICES)


def _accel_faces() -> np.ndarray:
    return _polygon_faces(2 * math.pi * np.arange(_ACC_SIDES) / _ACC_SIDES)


def _end_caps(segs: list[_Seg], vs: np.ndarray, ve: np.ndarray) -> tuple[float, float]:
    """Longest durations (s) of the first and last pieces for which the control points fixed
    by a nonzero boundary velocity (``P_i = P_0 + i v T / 7``, ``i <= 4``, and likewise at the
    end) stay inside the piece's polygon, with 10 % to spare; ``inf`` for hover."""
    caps = []
    for sg, v, first in ((segs[0], vs, True), (segs[-1], ve, False)):
        if not np.any(v):
            caps.append(math.inf)
            continue
        p0 = sg.ref[0] if first else sg.ref[-1]
        step = (1.0 if first else -1.0) * v * _BC_ORDER / DEGREE   # P_4 - P_0 per second
        cap = math.inf
        for nrm, off in zip(sg.normals, sg.offsets, strict=True):
            rate = float(nrm @ step)
            room = float(off - nrm @ p0)
            if rate > 1e-15:
                cap = min(cap, 0.9 * max(room, 0.0) / rate)
        caps.append(cap)
    return caps[0], caps[1]


def _capped(dur: np.ndarray, caps: tuple[float, float]) -> np.ndarray:
    out = dur.copy()
    out[0] = min(out[0], caps[0])
    out[-1] = min(out[-1], caps[1])
    return out


def _nominal(veh: Any, vmax: float, amax: float | None, s: float = 0.5
             ) -> tuple[_Limits, float]:
    """The profile of aggressiveness ``s``: cruise at ``_CRUISE`` of the speed bound,
    accelerate at ``s`` times the vehicle's horizontal capability ``a_cap = min(g
    tan(max_tilt), sqrt(f_max² - g²))`` (or ``a_max``); and ``a_cap``."""
    g = veh.gravity
    a_cap = g * math.tan(min(veh.max_tilt, 1.4))
    a_cap = min(a_cap, math.sqrt(max(veh.thrust_accel_max ** 2 - g ** 2, 1e-6)))
    if amax is not None:
        a_cap = min(a_cap, amax)
    return _Limits(v_nom=_CRUISE * min(vmax, veh.max_speed), a_nom=s * a_cap), a_cap


def _ramp_bounds(segs: list[_Seg], prims: list[_Prim], v_start: float, v_end: float,
                 v_bar: float | None) -> np.ndarray:
    """Shortest durations (m,) for which an end piece in hover can cover its length: its first
    (last) five control points coincide, so only three of its seven velocity control points
    are free, and they lie in the speed polygon (``T >= L / (_RAMP_MAX v_bar)``, ``L`` the
    length along its heading); 0 elsewhere."""
    lower = np.zeros(len(segs))
    if v_bar is None:
        return lower
    for j, hover in ((0, v_start == 0.0), (len(segs) - 1, v_end == 0.0)):
        sg = segs[j]
        chord = float(np.hypot(*(sg.ref[-1] - sg.ref[0])))
        # along the heading: the chord on a straight, less where the gates can tilt
        along = chord if sg.prim >= 0 and not prims[sg.prim].is_arc else 0.8 * chord
        if hover:
            lower[j] = along / (_RAMP_MAX * v_bar)
    return lower


def _spread(lf: np.ndarray) -> np.ndarray:
    """Log stretch factors (m,) spilled over to two neighbours on each side (powers 0.6, 0.3
    of the positive ones)."""
    spread = lf.copy()
    for k, wgt in ((1, 0.6), (2, 0.3)):
        spread = np.maximum(spread, wgt * np.r_[np.zeros(k), lf[:-k]])
        spread = np.maximum(spread, wgt * np.r_[lf[k:], np.zeros(k)])
    return spread


class _Compression:
    """Line searches that shorten a feasible allocation.

    From the best allocation so far, each piece gets a log time factor ``d_j <= 0``: the
    largest over the vehicle limits of ``log(ratio / _COMPRESS_TARGET) / p`` (``p`` at least
    the power with which the ratio grows as the piece is compressed, :data:`_COMPRESS_POWER`:
    never too much) and over the QP's speed and acceleration polygons of ``log(fill /
    _COMPRESS_TARGET_QP)`` (powers 1 and 2), made gradual along the path (no piece is
    compressed by more than ``_STEP_SLOPE`` beyond a neighbour) and at least ``log
    _MAX_COMPRESS``.  The trial ``best · exp(beta d)`` starts at ``beta = 1``; a trial that
    misses the limits (or whose QP is infeasible) halves ``beta``, one that meets them is the
    new best and the next search starts from it.  Over when ``beta < _MIN_BETA`` or the
    trial would gain less than ``_COMPRESS_GAIN`` of the duration."""

    def __init__(self, caps: tuple[float, float], lower: np.ndarray, headings: np.ndarray,
                 v_bar: float | None, a_bar: float | None):
        self.caps, self.lower, self.headings = caps, lower, headings
        self.v_bar, self.a_bar = v_bar, a_bar
        self.direction: np.ndarray | None = None
        self.beta = self.beta0 = _BETA0
        self.first = True

    def next(self, improved: bool, best: np.ndarray, cps: np.ndarray,
             per: dict[str, np.ndarray]) -> np.ndarray | None:
        """The next trial after the last one met the limits and was the best (``improved``)
        or not; None when the compression is over."""
        self.first = self.direction is None or improved
        if self.direction is None or improved:
            if self.direction is not None:
                # the next search starts at twice the step that worked
                self.beta0 = min(1.0, _BETA_GROW * self.beta)
            self.direction = self._direction(best, cps, per)
            self.beta = self.beta0
            if np.sum(best * (1.0 - np.exp(self.direction))) < _COMPRESS_GAIN * best.sum():
                return None             # nothing left to gain
        else:
            self.beta *= 0.5
            if self.beta < _MIN_BETA:
                return None
        trial = _capped(np.maximum(best * np.exp(self.beta * self.direction), self.lower),
                        self.caps)
        if trial.sum() >= best.sum() * (1 - 0.5 * _COMPRESS_GAIN):
            return None
        return trial

    def _direction(self, dur: np.ndarray, cps: np.ndarray,
                   per: dict[str, np.ndarray]) -> np.ndarray:
        lf = np.full(len(dur), math.log(_MAX_COMPRESS))
        for name, r in per.items():
            lf = np.maximum(lf, np.log(np.maximum(r, 1e-12) / _COMPRESS_TARGET) /
                            _COMPRESS_POWER[name])
        lf = np.minimum(lf, 0.0)
        # a piece's limit ratios follow its neighbours' timing too (the joints are C⁵): no
        # piece is compressed more than any piece within _COMPRESS_WINDOW of it allows
        win = _COMPRESS_WINDOW
        pad = np.full(win, math.log(_MAX_COMPRESS))
        padded = np.r_[pad, lf, pad]
        lf = np.max(np.lib.stride_tricks.sliding_window_view(padded, 2 * win + 1), axis=1)
        # (the QP's own bounds are the QP's business: only the piece's own fill counts)
        qv, qa = _polygon_ratios(cps, dur, self.headings, self.v_bar, self.a_bar)
        lf = np.maximum(lf, np.log(np.maximum(qv, 1e-12) / _COMPRESS_TARGET_QP))
        lf = np.maximum(lf, 0.5 * np.log(np.maximum(qa, 1e-12) / _COMPRESS_TARGET_QP))
        lf = np.minimum(lf, 0.0)
        for _ in range(2):
            for j in range(1, len(lf)):
                lf[j] = max(lf[j], lf[j - 1] - _STEP_SLOPE)
            for j in range(len(lf) - 2, -1, -1):
                lf[j] = max(lf[j], lf[j + 1] - _STEP_SLOPE)
        return lf


def _polygon_ratios(cps: np.ndarray, dur: np.ndarray, headings: np.ndarray,
                    v_bar: float | None, a_bar: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Per piece (m,): the largest ratio of a speed (acceleration) control point's projection
    on a face normal of the QP's polygon to that face's distance (1 on the polygon; 0 without
    the bound)."""
    m = len(dur)
    out = []
    for r, bound, faces, rel in ((1, v_bar, _speed_faces(), True),
                                 (2, a_bar, _accel_faces(), False)):
        if bound is None:
            out.append(np.zeros(m))
            continue
        d = math.perm(DEGREE, r) * np.diff(cps, n=r, axis=1) / dur[:, None, None] ** r
        ang = (headings[:, None] if rel else np.zeros((m, 1))) + faces[None, :, 0]   # (m, F)
        proj = (np.cos(ang)[:, :, None] * d[:, None, :, 0] +
                np.sin(ang)[:, :, None] * d[:, None, :, 1])                            # (m, F, k)
        out.append(np.max(proj / (bound * faces[None, :, 1, None]), axis=(1, 2)))
    return out[0], out[1]


#: powers ``p`` of the time scaling of each limit ratio (``ratio ~ lambda^-p``) used to
#: stretch an offending piece (at most the true power: enough stretch)
_STRETCH_POWER = {"speed": 1.0, "thrust_max": 2.0, "thrust_min": 2.0, "tilt": 2.0,
                  "body_rate_xy": 2.0, "body_rate_z": 2.0}
#: ... and to compress a piece (at least the true power: not too much)
_COMPRESS_POWER = {"speed": 1.0, "thrust_max": 4.0, "thrust_min": 4.0, "tilt": 2.0,
                   "body_rate_xy": 3.0, "body_rate_z": 5.0}


def _velocity_polygon_ratio(v: np.ndarray, heading: float) -> float:
    """Smallest v_bar for which the velocity ``v`` lies in the piece's velocity polygon, m/s."""
    verts = _VEL_VERTICES
    out = 0.0
    for f in range(len(verts)):
        b0, b1 = verts[f], verts[(f + 1) % len(verts)]
        if b1 < b0:
            b1 += 2 * math.pi
        ang = heading + 0.5 * (b0 + b1)
        out = max(out, (v[0] * math.cos(ang) + v[1] * math.sin(ang)) / math.cos(0.5 * (b1 - b0)))
    return out


# ----------------------------------------------------------------------------- evaluation


def _derivatives(cps: np.ndarray, dur: np.ndarray, tau: np.ndarray, upto: int) -> np.ndarray:
    """(upto+1, m, len(tau), 2) derivatives in local time of each piece at tau."""
    out = []
    for r in range(upto + 1):
        e = bernstein(DEGREE - r, tau) @ derivative_matrix(DEGREE, r)   # (nt, 8)
        out.append(np.einsum("ti,mid->mtd", e, cps) / dur[:, None, None] ** r)
    return np.stack(out)


def _flat_derivs(d2: np.ndarray, altitude: float) -> np.ndarray:
    """(k, n, 2) planar derivatives -> (k, n, 3) with z = altitude."""
    k, n, _ = d2.shape
    out = np.zeros((k, n, 3))
    out[:, :, :2] = d2
    out[0, :, 2] = altitude
    return out


def _flat_ratios(model: Model, flat: np.ndarray, yaw: float) -> dict[str, np.ndarray]:
    """Ratio value / limit (with the 3 % margin) of each vehicle limit at each sample of the
    flat output ``flat`` (5, n, 3): ``speed``, ``thrust_max``, ``thrust_min``, ``tilt`` and, for
    the quadrotor, ``body_rate_xy``, ``body_rate_z`` ((n,) each, or (n, 4) for rotor thrusts)."""
    from .flatness import flat_state

    veh = model.vehicle
    mu = 1.0 - _LIMIT_MARGIN
    fs = flat_state(model, flat, yaw=yaw)
    ratios: dict[str, np.ndarray] = {}
    ratios["speed"] = np.linalg.norm(flat[1], axis=1) / (veh.max_speed * mu)
    if model.kind is ModelKind.QUADROTOR:
        th = fs.u
        hover = veh.hover_thrust
        ratios["thrust_max"] = np.max(th - hover, axis=1) / ((veh.thrust_max - hover) * mu)
        ratios["thrust_min"] = np.max(hover - th, axis=1) / ((hover - veh.thrust_min) * mu)
        tilt = np.arccos(np.clip(fs.rotation[:, 2, 2], -1.0, 1.0))
        ratios["body_rate_xy"] = np.max(np.abs(fs.body_rates[:, :2]), axis=1) / (
            veh.max_body_rate_xy * mu)
        ratios["body_rate_z"] = np.abs(fs.body_rates[:, 2]) / (veh.max_body_rate_z * mu)
    else:
        f = fs.u
        fmag = np.linalg.norm(f, axis=1)
        g = veh.gravity
        ratios["thrust_max"] = (fmag - g) / ((veh.thrust_accel_max - g) * mu)
        ratios["thrust_min"] = (g - fmag) / ((g - veh.thrust_accel_min) * mu)
        tilt = np.arctan2(np.hypot(f[:, 0], f[:, 1]), f[:, 2])
    max_tilt = veh.max_tilt * mu
    if max_tilt < math.pi / 2:
        ratios["tilt"] = np.tan(np.minimum(tilt, math.pi / 2 - 1e-9)) / math.tan(max_tilt)
    return ratios


def _limit_ratios(model: Model, cps: np.ndarray, dur: np.ndarray, altitude: float,
                  yaw: float) -> tuple[np.ndarray, np.ndarray, dict[str, float],
                                       dict[str, np.ndarray]]:
    """Per piece: worst ratio value/limit (m,), stretch factor (m,); worst ratio per limit, and
    per limit and piece ((m,) each), on ``_SAMPLES_PER_PIECE`` samples per piece."""
    # at least _SAMPLES_PER_PIECE per piece, and at most _SAMPLE_DT apart on the longest one
    # (up to 4 times as many): a rotor thrust can dip between samples of a long final piece
    n_tau = int(np.clip(math.ceil(float(np.max(dur, initial=0.0)) / _SAMPLE_DT) + 1,
                        _SAMPLES_PER_PIECE, 4 * _SAMPLES_PER_PIECE))
    tau = np.linspace(0.0, 1.0, n_tau)
    m = len(dur)
    d = _derivatives(cps, dur, tau, 4)                          # (5, m, nt, 2)
    ratios = _flat_ratios(model, _flat_derivs(d.reshape(5, -1, 2), altitude), yaw)
    worst = np.zeros(m)
    stretch = np.ones(m)
    summary = {}
    pieces = {}
    for name, r in ratios.items():
        per = np.max(r.reshape(m, len(tau)), axis=1)
        pieces[name] = per
        summary[name] = float(per.max())
        worst = np.maximum(worst, per)
        stretch = np.maximum(stretch, np.maximum(per, 1.0) ** (1.0 / _STRETCH_POWER[name]))
    return worst, stretch, summary, pieces


class _Turns:
    """Limit ratios of steady level turns: for each distinct radius of the grid (corner radii
    included; radii within 4 % together), the worst ratio over the vehicle limits other than
    the speed (:func:`_flat_ratios`) and eight directions of flight, on a grid of speeds up to
    ``v_top``."""

    def __init__(self, model: Model, radii: np.ndarray, v_top: float, altitude: float,
                 yaw: float):
        self.fin = np.isfinite(radii) & (radii > 0)
        self.n = len(radii)
        self.speeds = v_top * np.geomspace(0.02, 1.0, 32)
        if not np.any(self.fin):
            self.worst = np.zeros((0, len(self.speeds)))
            self.inv = np.zeros(0, dtype=int)
            return
        # radii within 4 % share a row (the smaller radius: the lower speeds)
        key = np.floor(np.log(radii[self.fin]) / math.log(1.04))
        keys, self.inv = np.unique(key, return_inverse=True)
        rad = np.full(len(keys), np.inf)
        np.minimum.at(rad, self.inv, radii[self.fin])
        # (turning the other way mirrors the flight and gives the same ratios with yaw 0;
        # with another yaw the headings sample both)
        az = np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
        R, V, A = np.meshgrid(rad, self.speeds, az, indexing="ij")
        w = (V / R).ravel()                                      # turn rate, rad/s
        ca, sa = np.cos(A).ravel(), np.sin(A).ravel()
        R = R.ravel()
        flat = np.zeros((5, len(R), 3))
        flat[0, :, 0], flat[0, :, 1], flat[0, :, 2] = R * ca, R * sa, altitude
        for k in range(1, 5):
            # d^k/dt^k of R (cos, sin)(a + w t): R w^k times the unit vector turned by k pi/2
            ck, sk = math.cos(k * math.pi / 2), math.sin(k * math.pi / 2)
            flat[k, :, 0] = R * w ** k * (ca * ck - sa * sk)
            flat[k, :, 1] = R * w ** k * (sa * ck + ca * sk)
        ratios = _flat_ratios(model, flat, yaw)
        ratios.pop("speed")             # the profile's cruise speed bounds it
        worst = np.max(np.stack([np.asarray(r, dtype=float) for r in ratios.values()]), axis=0)
        # the worst ratio at this speed or any slower one (so that the lookup is monotone)
        self.worst = np.maximum.accumulate(worst.reshape(len(rad), len(self.speeds), -1)
                                           .max(axis=2), axis=1)

    def caps(self, target: float) -> np.ndarray:
        """Per node (n,): the largest grid speed whose steady turn keeps every limit ratio at
        most ``target`` (inf on straights; the slowest grid speed if none does), m/s."""
        out = np.full(self.n, math.inf)
        if len(self.worst):
            k = np.sum(self.worst <= target, axis=1)           # monotone: a prefix
            out[self.fin] = self.speeds[np.maximum(k - 1, 0)][self.inv]
        return out


def _ramp_accel(model: Model, heading: float, v_top: float, a_top: float, altitude: float,
                yaw: float, target: float, braking: bool = False) -> float:
    """The mean acceleration ``v_top / T`` of the fastest smooth ramp from hover to ``v_top``
    along ``heading`` (rad) -- the speed ``v_top h(t / T)`` with ``h`` the C⁴ smoothstep
    ``126τ⁵ - 420τ⁶ + 540τ⁷ - 315τ⁸ + 70τ⁹`` (or ``v_top (1 - h)`` with ``braking``, down to
    hover) -- whose flat inputs keep the limit ratios other than the speed within ``target``
    of the room cruising at ``v_top`` leaves (``r <= r_cruise + target (1 - r_cruise)``, on a
    grid of ramp times), at most ``a_top``.  The tilt must build up: with a
    constant yaw a quadrotor tilting towards a diagonal heading also turns about its thrust
    axis, so a vehicle with a slow yaw rate ramps slowly."""
    if v_top <= 0 or a_top <= 0:
        return a_top
    tau = np.linspace(0.0, 1.0, 25)
    hp = [np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])]
    for _ in range(3):
        hp.append(hp[-1].deriv())
    times = (v_top / a_top) * np.geomspace(1.0, 60.0, 40)       # ramp times, s
    T, TAU = np.meshgrid(times, tau, indexing="ij")
    T, TAU = T.ravel(), TAU.ravel()
    u = np.array([math.cos(heading), math.sin(heading)])
    sgn = -1.0 if braking else 1.0
    flat = np.zeros((5, len(T), 3))
    flat[0, :, 2] = altitude
    for k in range(1, 5):
        # the k-th derivative of the position is the (k-1)-th of the speed
        if k == 1:
            val = 1.0 - hp[0](TAU) if braking else hp[0](TAU)
        else:
            val = sgn * hp[k - 1](TAU)
        mag = v_top * val / T ** (k - 1)
        flat[k, :, :2] = mag[:, None] * u[None, :]
    ratios = _flat_ratios(model, flat, yaw)
    ratios.pop("speed")
    worst = np.max(np.stack([np.asarray(r, dtype=float) for r in ratios.values()]), axis=0)
    worst = worst.reshape(len(times), len(tau))
    # of what cruising at v_top leaves (the drag's tilt, say), the share ``target``
    steady = float(worst[:, 0 if braking else -1].max())
    if steady >= 1.0:
        return a_top                   # cannot cruise that fast anyway: the limits will say
    worst = worst.max(axis=1)
    bad = np.flatnonzero(worst > steady + target * (1.0 - steady))
    if not len(bad):
        return a_top
    if bad[-1] + 1 >= len(times):
        return v_top / times[-1]
    return min(a_top, v_top / times[bad[-1] + 1])


def _max_deviation(prims: list[_Prim], cps: np.ndarray) -> float:
    tau = np.linspace(0.0, 1.0, _DEVIATION_SAMPLES)
    pts = np.einsum("ti,mid->mtd", bernstein(DEGREE, tau), cps).reshape(-1, 2)
    dist = np.full(len(pts), np.inf)
    for pr in prims:
        dist = np.minimum(dist, pr.distance(pts))
    return float(dist.max())


def _polynomial(cps: np.ndarray, dur: np.ndarray, altitude: float, yaw: float
                ) -> PiecewisePolynomial:
    mono = monomial_matrix(DEGREE)                      # (8, 8): tau-power coefficients
    coef_tau = np.einsum("ki,mid->mkd", mono, cps)      # (m, 8, 2)
    powers = dur[:, None] ** np.arange(_NC)[None, :]
    coef = np.zeros((len(dur), _NC, 4))
    coef[:, :, :2] = coef_tau / powers[:, :, None]
    coef[:, 0, 2] = altitude
    coef[:, 0, 3] = yaw
    return PiecewisePolynomial(dur, coef, ("x", "y", "z", "yaw"))


def _piece_objectives(cps: np.ndarray, dur: np.ndarray, order: int) -> np.ndarray:
    """``∫|p⁽ᵏ⁾|² dt`` of each piece (m,)."""
    q = cost_matrix(DEGREE, order)
    rel = cps - cps[:, :1, :]        # translation-invariant: no cancellation of large positions
    per = np.einsum("mid,ij,mjd->m", rel, q, rel)
    return per * dur ** (1 - 2 * order)


def _objective_value(cps: np.ndarray, dur: np.ndarray, order: int) -> float:
    return float(np.sum(_piece_objectives(cps, dur, order)))


def _constraint_check(corridor: Corridor, cps: np.ndarray, dur: np.ndarray,
                      v_max: float | None, a_max: float | None) -> tuple[float, float, float]:
    """Exact checks on the control points: corridor excess (m), speed and acceleration ratios."""
    corr = float(corridor.violation(cps, tube_only=True).max())
    gate = float(corridor.violation(cps).max())
    corr = max(corr, gate - 1e-6 * max(1.0, corridor.width))
    vel = DEGREE * np.diff(cps, axis=1) / dur[:, None, None]
    v_ratio = float(np.linalg.norm(vel, axis=2).max() / v_max) if v_max else 0.0
    acc = DEGREE * (DEGREE - 1) * np.diff(cps, n=2, axis=1) / dur[:, None, None] ** 2
    a_ratio = float(np.linalg.norm(acc, axis=2).max() / a_max) if a_max else 0.0
    return corr, v_ratio, a_ratio


# ----------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class SmoothResult:
    """Result of :func:`smooth`.

    Attributes
    ----------
    trajectory : Trajectory
        Full states and inputs of the model from differential flatness at the nodes
        (``"cubic"`` input interpolation), ``z = altitude``, constant yaw.
    status : SmoothStatus
    max_deviation : float
        Largest distance from the smoothed curve to the input path, m (exact distances at 32
        samples per piece; the corridor bounds it for the continuous curve when the status is
        ``optimal`` or ``limits-violated``).
    iterations : int
        QP solves used, all of them (the budget ``max_iterations``): one per allocation tried
        and one per certifying re-solve (module docstring, *Budget*).
    solve_time : float
        Wall time of the whole call, s.
    polynomial : PiecewisePolynomial
        The pieces: ``durations (m,)``, ``coefficients (m, 8, 4)`` in ascending powers of local
        time for ``x, y, z, yaw``.
    control_points : ndarray, shape (m, 8, 2)
        Bézier control points of ``x, y`` per piece, m.
    corridor : Corridor
        The polygons the control points were constrained to.
    objective : float
        ``∫ |p⁽ᵏ⁾|² dt`` of the result (m²/s⁷ for snap, m²/s⁵ for jerk).
    qp_iterations : int
        Total OSQP iterations.
    limit_ratio : float
        Worst sampled value/limit over the vehicle limits (<= 1 when met; the limits carry a
        3 % margin, so 1 is 97 % of the vehicle's limit).
    limit_ratios : dict
        The same per limit (``speed``, ``thrust_max``, ``thrust_min``, ``tilt``,
        ``body_rate_xy``, ``body_rate_z``).
    message : str
        What happened, in words.
    report : FeasibilityReport or None
        With ``verify=True``, the :func:`~riskopt.trajectory.verify` report.
    certified : bool
        The final QP's optimum was certified: the active-set finisher's exact solution is
        feasible to 1e-9 and its duality-gap bound is within 1e-4 of the objective's scale
        (otherwise the message says what was returned: the exact active-set solution with its
        gap bound, or OSQP's solution to its tolerance).
    v_max, a_max : float or None
        The speed and acceleration bounds the QP imposed (m/s, m/s²), None for none.
    regularization : float
        Weight ``eps`` (s^-2k) of the tie-breaker: the QP minimises ``objective + eps ∫|p -
        r|² dt``, ``r`` the Bézier curve of ``corridor.reference``.  It is tiny (``1e-9`` of the
        largest snap-Hessian entry in normalised time) and makes the minimiser unique to
        working precision: without it the long-wavelength directions are flat to 1e-13.
    objective_kind : SmoothObjective
    budget_exhausted : bool
        The budget of QP solves stopped the loop before it was done: the limits were not met
        (``limits-violated``), or the compression or descent was cut short, or a certification
        or a retry after a failed verify was skipped (the message says which).

    Examples
    --------
    >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=0.5)
    >>> res.status is SmoothStatus.OPTIMAL, res.iterations >= 1
    (True, True)
    >>> round(res.duration, 3) == round(res.polynomial.duration, 3)
    True
    """

    trajectory: Any
    status: SmoothStatus
    max_deviation: float
    iterations: int
    solve_time: float
    polynomial: PiecewisePolynomial
    control_points: np.ndarray
    corridor: Corridor
    objective: float
    qp_iterations: int
    limit_ratio: float
    limit_ratios: dict = field(default_factory=dict)
    message: str = ""
    report: Any = None
    certified: bool = False
    v_max: float | None = None
    a_max: float | None = None
    regularization: float = 0.0
    objective_kind: SmoothObjective = SmoothObjective.SNAP
    budget_exhausted: bool = False

    @property
    def duration(self) -> float:
        """Flight time, s."""
        return self.polynomial.duration

    @property
    def durations(self) -> np.ndarray:
        """Piece durations (m,), s."""
        return self.polynomial.durations

    @property
    def ok(self) -> bool:
        """``status is SmoothStatus.OPTIMAL``."""
        return self.status is SmoothStatus.OPTIMAL


# ----------------------------------------------------------------------------- smooth


def _as_model(value: Any) -> Model:
    if isinstance(value, Model):
        return value
    return Quadrotor(_vehicle(value))


def _boundary_velocity(value: Any, name: str) -> np.ndarray:
    if value is None:
        return np.zeros(2)
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{name} must be 2 (or 3) numbers, m/s") from exc
    if v.shape not in ((2,), (3,)) or not np.all(np.isfinite(v)):
        raise ValidationError(name, "must be finite (vx, vy) or (vx, vy, 0), m/s", value)
    if v.shape == (3,):
        if v[2] != 0.0:
            raise ValidationError(f"{name}[2]", "must be 0: the altitude is held constant",
                                  float(v[2]))
        v = v[:2]
    return v


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValidationError(name, "must be an integer >= 1", value)
    return int(value)


def _end_speeds(vs: np.ndarray, ve: np.ndarray) -> tuple[float, float]:
    v0n, v1n = float(np.hypot(*vs)), float(np.hypot(*ve))
    return (max(v0n, 1e-9) if v0n else 0.0), (max(v1n, 1e-9) if v1n else 0.0)


def _pieces(geo: Path, model: Model, c: float, vmax: float, amax: float | None,
            vs: np.ndarray, ve: np.ndarray, altitude: float, yaw: float
            ) -> tuple[list[_Prim], list[_Seg], np.ndarray]:
    """The path's primitives, the Bézier pieces with their polygons (:func:`_segment`) and
    the nominal durations (the profile of aggressiveness ``_S_START``, :func:`_nominal`, with
    the steady-turn speeds of :class:`_Turns`) of :func:`smooth` (m)."""
    prims = _primitives(geo)
    corner = [_turn_angle(prims[k].tangent(prims[k].length), prims[k + 1].tangent(0.0))
              for k in range(len(prims) - 1)]
    lim = _nominal(model.vehicle, vmax, amax, _S_START)[0]
    v0n, v1n = _end_speeds(vs, ve)
    grid = _grid(prims, corner, c)
    turns = _Turns(model, grid.radius, lim.v_nom, altitude, yaw)
    grid = _Grid(grid.s, grid.radius, grid.cum, turns.caps(_S_START))
    # the ramps from and to hover at the pace their tilt can build up (_ramp_accel)
    mid = 0.5 * (grid.s[1:] + grid.s[:-1])
    a_cell = np.full(len(mid), lim.a_nom)
    for hover, at, heading, braking in (
            (v0n == 0.0, mid, prims[0].tangent(0.0), False),
            (v1n == 0.0, grid.s[-1] - mid, prims[-1].tangent(prims[-1].length), True)):
        if hover:
            a_r = _ramp_accel(model, math.atan2(heading[1], heading[0]), lim.v_nom, lim.a_nom,
                              altitude, yaw, _RAMP_TARGET, braking)
            a_cell = np.where(at <= lim.v_nom ** 2 / (2.0 * a_r), np.minimum(a_cell, a_r),
                              a_cell)
    segs, dur0, _ = _segment(prims, corner, c, lim, v0n, v1n, 1e-6 * c, grid, a_cell)
    return prims, segs, dur0


def smooth(path: Any, vehicle: Any = "rpg-quad", *, corridor: float | None = None,
           objective: SmoothObjective | str = "snap", time_weight: float | None = None,
           v_max: float | None = None, a_max: float | None = None, start_velocity: Any = None,
           end_velocity: Any = None, max_iterations: int = 25, altitude: float = 30.0,
           yaw: float = 0.0, node_spacing: float = 0.03, verify: bool = False
           ) -> SmoothResult:
    r"""Smooth a geometric path into a dynamically feasible trajectory (OSQP).

    Parameters
    ----------
    path : Path, Straight, Arc, or array_like of shape (n, 2)
        The geometric path (m); a polyline is a sequence of straights with corners.
    vehicle : str, Mapping, Vehicle or Model, default ``"rpg-quad"``
        A preset name, vehicle parameters, or a model (``Quadrotor`` or ``PointMass``; a
        vehicle gives a ``Quadrotor``).  Its limits drive the time allocation.
    corridor : float, keyword-only
        Largest distance (m, > 0) of the smoothed curve from the path, guaranteed for the
        continuous curve.  Default 1 m.  Use the path's clearance from the zones to keep zero
        risk.  0 is rejected (see the module docstring).
    objective : {"snap", "jerk"}, keyword-only
        Minimise ``∫|p''''|² dt`` or ``∫|p'''|² dt``.
    time_weight : float, optional, keyword-only
        ``rho >= 0``: minimise ``J + rho T`` (``J`` the snap or jerk integral, ``T`` the
        duration; cost units per second) over the piece durations: the best global time scale
        of the nominal allocation (closed form), stretched where the limits need, then
        descent steps on every piece's duration with the QP's sensitivity ``dJ*/dT_j``
        (module docstring: a local optimum among the allocations whose sampled inputs meet the
        limits; ``rho = 0`` only scales by 10).  Default None: as fast as the limits allow --
        the nominal allocation (cruise at ``0.94 v_max``, accelerations, turns and ramps at
        about half the vehicle's capability) stretched where the limits need, then compressed
        where they have slack (module docstring).
    v_max : float, optional, keyword-only
        Speed bound imposed on the continuous curve by the QP, m/s.  Default: the vehicle's
        ``max_speed``; ``math.inf`` for none.
    a_max : float, optional, keyword-only
        Bound on the kinematic acceleration ``|p''|`` of the continuous curve, m/s².  Default:
        none (the vehicle's thrust and tilt limits are met by the time allocation).
    start_velocity, end_velocity : array_like (2,) or (3,), optional, keyword-only
        Horizontal velocity at the ends, m/s (default 0: hover, with acceleration, jerk and
        snap 0 as well, so the flight starts and ends in the hover state).
    max_iterations : int, keyword-only
        Budget of QP solves: every allocation tried (stretching, compression or descent
        trials, retries after a failed verify) and every re-solve that certifies one (module
        docstring); ``result.iterations`` is what was used, ``result.budget_exhausted`` says
        whether the budget stopped the loop early.
    altitude : float, keyword-only
        Constant flight altitude ``z``, m (default 30; pass ``problem.altitude``).  Smoothing
        is planar: the QP is in ``x, y``, ``z`` stays at this altitude (no climbs).
    yaw : float, keyword-only
        Constant heading, rad (the rpg-quad's 0.3 rad/s yaw-rate limit makes following the
        path's heading impractical).
    node_spacing : float, keyword-only
        Mean time between the trajectory's nodes, s (each piece gets at least 16, clustered
        towards its ends); 0.03 s re-simulates within :func:`~riskopt.trajectory.verify`'s
        default tolerances.
    verify : bool, keyword-only
        Make :func:`~riskopt.trajectory.verify` (``reset=True``: re-simulation by
        ``solve_ivp`` and every limit) part of the loop: a candidate that fails it is
        stretched where it failed and solved again, within ``max_iterations``; the result is
        the verified one (``result.report``), or, when the budget runs out first, an earlier
        allocation that passes verify (module docstring), else the least violating one with
        status ``limits-violated``.  Costs at least one re-simulation (seconds for a
        minute-long flight, several times the smoothing itself).

    Returns
    -------
    SmoothResult
        Never None: a failure is a status with the best result found.

    Raises
    ------
    ValidationError
        Bad input: a path of zero length, ``corridor <= 0``, negative weights or bounds, ...
    RiskoptTypeError
        A path or vehicle of the wrong type.

    Examples
    --------
    An arc joined to straights, flown by the crazyflie at 1 m altitude:

    >>> import math
    >>> from riskopt.geometry import Arc, Path, Straight
    >>> p = Path([Straight([0, 0], [5, 0]), Arc([5, 2], 2.0, -math.pi / 2, math.pi / 2),
    ...           Straight([7, 2], [7, 6])])
    >>> res = smooth(p, "crazyflie", corridor=0.2, altitude=1.0)
    >>> res.status.value, bool(res.max_deviation <= 0.2), bool(res.limit_ratio <= 1.0)
    ('optimal', True, True)
    >>> res.trajectory.positions[0].round(6).tolist(), res.trajectory.positions[-1].round(6).tolist()
    ([0.0, 0.0, 1.0], [7.0, 6.0, 1.0])
    >>> smooth(p, "crazyflie", corridor=0.0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: corridor must be > 0 m (piecewise polynomials cannot follow arcs and corners exactly), got 0.0
    """
    t_start = time.perf_counter()
    geo = _as_path(path)
    model = _as_model(vehicle)
    veh = model.vehicle
    c = 1.0 if corridor is None else as_float(corridor, "corridor")
    if not c > 0:
        raise ValidationError("corridor", "must be > 0 m (piecewise polynomials cannot follow "
                              "arcs and corners exactly)", c)
    obj = SmoothObjective.coerce(objective, "objective")
    rho = None if time_weight is None else as_float(time_weight, "time_weight")
    if rho is not None and rho < 0:
        raise ValidationError("time_weight", "must be >= 0 (cost per second)", rho)
    if v_max is None:
        vmax = veh.max_speed * (1.0 - _LIMIT_MARGIN)
    else:
        vmax = as_float(v_max, "v_max", finite=False)
        if not vmax > 0:
            raise ValidationError("v_max", "must be > 0 m/s (or math.inf)", vmax)
    amax = None
    if a_max is not None:
        amax = as_float(a_max, "a_max", finite=False)
        if not amax > 0:
            raise ValidationError("a_max", "must be > 0 m/s² (or math.inf)", amax)
        if math.isinf(amax):
            amax = None
    v_bar = None if math.isinf(vmax) else vmax
    vs = _boundary_velocity(start_velocity, "start_velocity")
    ve = _boundary_velocity(end_velocity, "end_velocity")
    iters = _positive_int(max_iterations, "max_iterations")
    alt = positive(altitude, "altitude")
    psi = as_float(yaw, "yaw")
    spacing = positive(node_spacing, "node_spacing")

    prims, segs, dur0 = _pieces(geo, model, c, vmax, amax, vs, ve, alt, psi)
    margin = 1e-6 * c
    v0n, v1n = _end_speeds(vs, ve)
    corridor_obj = _corridor_of(segs, c, margin)
    start = prims[0].point(0.0)
    end = prims[-1].point(prims[-1].length)
    caps = _end_caps(segs, vs, ve)
    lower = _ramp_bounds(segs, prims, v0n, v1n, v_bar)
    dur = _capped(np.maximum(dur0, lower), caps)
    qp = _QP(segs, obj.order, start, end, vs, ve, v_bar, amax, width=c,
             regularization=_REGULARIZATION)
    logger.debug("smooth: %d primitives, %d pieces, %d variables, %d rows", len(prims),
                 len(segs), qp.nv, qp.n_rows)

    qp_iters = 0
    it = 0                        # QP solves, every one of them (the budget: max_iterations)
    n_infeasible = 0
    budget_hit = False            # the budget stopped the loop before it was done
    floors = lower.copy()         # shortest durations; raised where verify failed
    compress = rho is None        # no time weight: compress once the limits are met
    infeasible_boundary = v_bar is not None and max(
        _velocity_polygon_ratio(vs, segs[0].heading),
        _velocity_polygon_ratio(ve, segs[-1].heading)) > v_bar * (1 + 1e-12)

    def cost_of(cps: np.ndarray, d: np.ndarray) -> float:
        if rho is None:
            return float(d.sum())
        return _objective_value(cps, d, obj.order) + rho * float(d.sum())

    def entry_of(sol: _QPSolution, d: np.ndarray, limits: tuple) -> _Entry:
        worst, _, summary, per = limits
        return _Entry(float(worst.max()), d.copy(), sol.control_points.copy(), summary, per,
                      sol.certified, sol.feasible, sol.exact, qp.state(), sol.status,
                      cost_of(sol.control_points, d))

    def search(dur: np.ndarray, scale: bool) -> tuple:
        """The stretching / compression loop from ``dur`` (module docstring): ``(best,
        entries meeting the limits, duration when they were first met, or nan)``."""
        nonlocal it, qp_iters, n_infeasible, budget_hit
        best: _Entry | None = None
        feasible: list[_Entry] = []
        comp: _Compression | None = None
        n_full = 0
        first_feasible = math.nan
        scaled = not scale
        local_left = max(1, (iters - it) // 3)
        while not infeasible_boundary:
            # a compression trial is exact but not certified: keep one solve to certify
            if it >= iters - (1 if comp is not None else 0):
                budget_hit = True
                break
            it += 1
            sol = None
            if comp is not None:
                # a compression trial: on the best allocation's active set; where that changed
                # too much, the full solve for the first trial of a line search (at most
                # _COMPRESS_FINISHES times), else the trial counts as failed
                qp.restore(best.state)
                sol = qp.solve_active(dur)
                if sol is None and comp.first and n_full < _COMPRESS_FINISHES:
                    n_full += 1
                    sol = qp.solve(dur, finish=False, eps=_ADMM_EPS)
                    qp_iters += sol.iterations
                    sol = qp.finish(sol) if sol.ok else None
                    sol = sol if sol is not None and sol.exact else None
                if sol is None:
                    logger.debug("smooth: QP solve %d: duration %.4g s, the active set changed",
                                 it, dur.sum())
                    dur = comp.next(False, best.dur, best.cps, best.per)
                    if dur is None:
                        break
                    continue
            if sol is None:
                sol = qp.solve(dur, finish=False, eps=_ADMM_EPS if compress else 1e-3)
                qp_iters += sol.iterations
                converged = sol.ok and sol.status.startswith("solved")
                if not sol.ok or (compress and not sol.certified):
                    # ADMM ran out of iterations: try to finish its point; without a time
                    # weight always: the limit ratios of the ADMM curve can be far off (its
                    # higher derivatives are not converged), the allocation is decided on the
                    # optimum
                    sol = qp.finish(sol)
                if compress and converged and not sol.exact and _ADMM_EPS > 1e-3:
                    # the loose ADMM point was too far for the finisher: OSQP to 1e-3 first
                    sol = qp.solve(dur, finish=False)
                    qp_iters += sol.iterations
                    sol = qp.finish(sol)
                if compress and sol.ok and not (sol.exact or sol.feasible) and \
                        sol.status.startswith("solved inaccurate"):
                    # OSQP did not converge and the finisher failed: as good as infeasible
                    # (an allocation too aggressive for the QP's bounds, usually)
                    sol.ok = False
            if not sol.ok:
                n_infeasible += 1
                logger.debug("smooth: QP solve %d: %s", it, sol.status)
                if comp is not None:
                    qp.restore(best.state)
                    dur = comp.next(False, best.dur, best.cps, best.per)
                    if dur is None:
                        break
                else:
                    dur = _capped(dur * 1.5, caps)
                continue
            if not scaled:
                scaled = True
                sol = qp.finish(sol)
                jv = _objective_value(sol.control_points, dur, obj.order)
                k2 = 2 * obj.order
                lam = ((k2 - 1) * jv / (rho * dur.sum())) ** (1.0 / k2) if rho > 0 else 10.0
                # keep the QP's speed / acceleration bounds feasible for the scaled curve
                _, vr, ar = _constraint_check(corridor_obj, sol.control_points, dur, v_bar,
                                              amax)
                lam_min = max(vr, math.sqrt(ar), 1e-3)
                lam = float(min(max(lam, lam_min), 10.0))
                logger.debug("smooth: time weight %g: global time scale %.4g", rho, lam)
                if abs(lam - 1.0) > 1e-3:
                    dur = _capped(np.maximum(dur * lam, floors), caps)
                    continue
            limits = _limit_ratios(model, sol.control_points, dur, alt, psi)
            if not sol.certified and not sol.exact and float(limits[0].max()) <= _FINISH_BELOW:
                # close to the limits: the exact optimum decides
                sol = qp.finish(sol)
                if sol.exact:
                    limits = _limit_ratios(model, sol.control_points, dur, alt, psi)
            entry = entry_of(sol, dur, limits)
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
            logger.debug("smooth: QP solve %d: duration %.4g s, worst limit ratio %.4g%s", it,
                         dur.sum(), w, "" if sol.exact else " (ADMM solution)")
            if w <= 1.0 and not compress:
                break
            if compress and best.w <= 1.0:
                if comp is None:
                    first_feasible = float(dur.sum())
                    comp = _Compression(caps, floors.copy(), corridor_obj.headings, v_bar,
                                        amax)
                    # a trial whose optimum is far from the last one is not worth a long
                    # finish
                    qp.finish_budget = _TRIAL_FINISH_STEPS
                dur = comp.next(improved, best.dur, best.cps, best.per)
                if dur is None:
                    break
                continue
            if local_left > 0:
                # redistribute: stretch the offending pieces, spill over to two neighbours
                local_left -= 1
                f = np.where(stretch > 1.0, stretch * _STRETCH_EXTRA, 1.0)
                dur = _capped(dur * np.exp(_spread(np.log(f))), caps)
            else:
                # uniform stretch: every limit ratio decays at least like 1/lambda, so this
                # meets them unless the re-solved QP moves the curve
                dur = _capped(dur * (w * 1.01), caps)
        return best, feasible, first_feasible

    def descend(best: _Entry, feasible: list[_Entry], start: str) -> tuple[_Entry, str]:
        """With a time weight: L-BFGS steps on the log durations that lower ``J + rho T``
        (the gradient from :meth:`_QP.duration_gradient`), each trial a warm-started QP
        solve accepted when it meets the limits and the Armijo condition."""
        nonlocal it, qp_iters, budget_hit
        if qp.m < 2 or not best.exact or best.w > 1.0:
            return best, ""
        k2 = 2 * obj.order - 1
        start_cost = best.cost
        qp.restore(best.state)
        grad = qp.duration_gradient(best.dur) + rho * best.dur
        pairs: list[tuple[np.ndarray, np.ndarray]] = []
        steps = 0
        converged = False
        stop = "the budget ran out"
        while True:
            d = best.dur
            # diagonal Newton scaling: each piece alone, J_j T_j^(1-2k) + rho T_j
            h = k2 * k2 * _piece_objectives(best.cps, d, obj.order) + rho * d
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
            tight = np.max(np.stack(list(best.per.values())), axis=0) >= _COMPRESS_TARGET
            tight = _spread(tight.astype(float)) > 0
            p = np.where(tight & (p < 0), 0.0, p)
            qv, qa = _polygon_ratios(best.cps, d, corridor_obj.headings, v_bar, amax)
            room = np.maximum(np.log(np.maximum(qv, 1e-12) / _COMPRESS_TARGET_QP),
                              0.5 * np.log(np.maximum(qa, 1e-12) / _COMPRESS_TARGET_QP))
            p = np.where(p < 0, np.maximum(p, np.minimum(room, 0.0)), p)
            big = float(np.max(np.abs(p), initial=0.0))
            if big <= 1e-12:
                converged = True
                break
            p *= min(1.0, _DESCENT_STEP / big)
            beta = 1.0
            accepted = None
            while beta >= _DESCENT_MIN_BETA:
                if it >= iters:
                    budget_hit = True
                    break
                trial = _capped(np.maximum(d * np.exp(beta * p), floors), caps)
                s = np.log(trial / d)
                it += 1
                qp.restore(best.state)
                qp.finish_budget = _TRIAL_FINISH_STEPS
                sol = qp.solve(trial, max_iter=_DESCENT_ADMM_ITERATIONS)
                qp_iters += sol.iterations
                if sol.ok and sol.exact:
                    e = entry_of(sol, trial, _limit_ratios(model, sol.control_points, trial,
                                                           alt, psi))
                    if e.w <= 1.0 and e.cost <= best.cost + 1e-4 * float(grad @ s):
                        accepted = e
                        break
                beta *= 0.5
            if accepted is None:
                if not budget_hit:
                    stop = "no step met the limits and lowered J + rho T"
                break
            steps += 1
            g_new = qp.duration_gradient(accepted.dur) + rho * accepted.dur
            yv = g_new - grad
            if float(s @ yv) > 1e-12 * float(np.linalg.norm(s) * np.linalg.norm(yv)):
                pairs = (pairs + [(s, yv)])[-_DESCENT_MEMORY:]
            gain = (best.cost - accepted.cost) / max(abs(best.cost), 1e-300)
            best, grad = accepted, g_new
            feasible.append(best)
            logger.debug("smooth: descent step %d: J + rho T %.6g (duration %.4g s)", steps,
                         best.cost, best.dur.sum())
            if gain < _DESCENT_GAIN:
                converged = True
                break
        note = (f"; time allocation: {steps} descent step(s) on the piece durations, J + rho T "
                f"{100.0 * (1.0 - best.cost / start_cost):.1f} % below {start}"
                f"{'' if converged else f' (stopped: {stop})'}")
        return best, note

    def certify(entry: _Entry) -> _Entry:
        """The entry's QP again, warm from its own solution: the exact finisher; else OSQP
        tightly (feasible within the tightening), else its projection onto the equality
        constraints.  One QP solve (its stages chained)."""
        nonlocal qp_iters
        cps, certified, feasible, exact, qp_status = entry.cps, entry.certified, \
            entry.feasible, entry.exact, entry.qp_status
        dur = entry.dur
        qp.finish_budget = 1000
        runs = ((1e-3, 4000, False), (1e-6, 20000, True))
        if entry.qp_status.startswith("solved (exact on the active set"):
            # its own active set first: certified directly, else the finisher from its exact
            # solution
            runs = (("active", 0, False), ("exact", 0, False)) + runs
        sol = None
        for eps_, iters_, polish_ in runs:
            qp.restore(entry.state)
            if eps_ == "active":
                sol = qp.certify_active(dur)
                if sol is None:
                    continue
            elif eps_ == "exact":
                sol = qp.finish_exact(dur)
            else:
                sol = qp.solve(dur, eps=eps_, max_iter=iters_, polish=polish_)
            qp_iters += sol.iterations
            if sol.certified or (sol.feasible and not feasible) or \
                    (sol.feasible and sol.status.startswith("solved (active set")):
                cps, certified, feasible, exact = sol.control_points, sol.certified, True, \
                    sol.exact
                qp_status = sol.status
            if certified:
                break
        if not feasible and sol is not None and sol.x is not None:
            cps_p = qp.project_equalities(dur, sol.x)
            if _constraint_check(corridor_obj, cps_p, dur, v_bar, amax)[0] <= 0.5 * margin:
                cps, feasible, exact = cps_p, True, False
        worst, _, summary, per = _limit_ratios(model, cps, dur, alt, psi)
        # exact: the returned points are a finisher's working-set solution (the entry's own
        # if no stage replaced them), not an OSQP point or its projection
        return _Entry(float(worst.max()), dur, cps, summary, per, certified, feasible, exact,
                      qp.state(), qp_status, cost_of(cps, dur))

    def finalize(best: _Entry | None, feasible: list[_Entry], first_feasible: float,
                 note: str) -> tuple[_Entry, SmoothStatus, str]:
        """Certify the result (the best entries, shortest or cheapest first, until one's
        certified optimum meets the limits; each a counted QP solve) and decide its status."""
        nonlocal it, qp_iters, budget_hit
        if best is None:
            # no QP solve succeeded: relax the speed/acceleration bounds, then the corridor
            cps_r, dur_r, relaxed_note, extra, n_solves = _relaxed(
                segs, obj.order, start, end, vs, ve, dur_start, c)
            it += n_solves
            qp_iters += extra
            worst, _, summary, per = _limit_ratios(model, cps_r, dur_r, alt, psi)
            why = ("the boundary velocity exceeds the speed bound" if infeasible_boundary else
                   f"the QP was infeasible for {n_infeasible} allocation(s)")
            return (_Entry(float(worst.max()), dur_r, cps_r, summary, per, False, True, False,
                           None, "relaxed", cost_of(cps_r, dur_r)),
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
                if it >= iters:
                    budget_hit = True
                    continue
                it += 1
                got = certify(cand)
                first = first or got
                if got.w <= 1.0 and got.certified:
                    out = got
                    break
            else:
                out = first or best   # none certified and met the limits: the best's
        corr_ex, v_ratio, a_ratio = _constraint_check(corridor_obj, out.cps, out.dur, v_bar,
                                                      amax)
        if corr_ex > 0.5 * margin + 1e-9 or v_ratio > 1 + 1e-6 or a_ratio > 1 + 1e-6:
            return out, SmoothStatus.INACCURATE, (
                f"the QP solution misses its constraints (corridor by {corr_ex:.3g} m, "
                f"speed ratio {v_ratio:.6g}, acceleration ratio {a_ratio:.6g})")
        if out.w > 1.0:
            worst_name = max(out.summary, key=out.summary.get)
            return out, SmoothStatus.LIMITS_VIOLATED, (
                f"the vehicle limits were not met within max_iterations={iters} "
                f"(worst: {worst_name} at {out.summary[worst_name]:.4g} of its limit "
                f"with a {_LIMIT_MARGIN:.0%} margin); returned the least violating result")
        if not out.certified:
            note += ("; QP: exact active-set solution, " +
                     out.qp_status.split("(", 1)[1].rstrip(")")
                     if out.qp_status.startswith("solved (active set") else
                     "; QP optimum to OSQP's tolerance (not certified)")
        if first_feasible > out.dur.sum():
            note = f" (compressed from {first_feasible:.4g} s)" + note
        return out, SmoothStatus.OPTIMAL, f"duration {out.dur.sum():.4g} s{note}"

    def flown(entry: _Entry) -> tuple:
        """The polynomial and trajectory of the entry, with ``verify``: its report (nodes
        made denser, up to twice, while only re-simulation errors fail)."""
        poly_ = _polynomial(entry.cps, entry.dur, alt, psi)
        sp = spacing
        traj_ = _trajectory(model, poly_, entry.cps, entry.dur, alt, psi, sp, entry.per)
        report_ = None
        if verify:
            report_ = traj_.verify(reset=True)
            for _ in range(2):
                if report_.ok or not all(v.limit.startswith("dynamics.")
                                         for v in report_.violations):
                    break
                sp /= 2
                traj_ = _trajectory(model, poly_, entry.cps, entry.dur, alt, psi, sp,
                                    entry.per)
                report_ = traj_.verify(reset=True)
        return poly_, traj_, report_

    # rounds: search, certify, verify; a verify failure raises the floors of the pieces
    # where it failed (and their neighbours) and searches again from there
    dur_start = dur
    rounds: list[tuple] = []      # (entry, status, message, poly, traj, report)
    firsts: list[tuple] = []      # (round, its first entry meeting the sampled limits)
    verify_failures: list[str] = []
    lost_round = False            # a search after a verify failure solved no allocation
    while True:
        qp.finish_budget = 400
        first_round = not rounds
        best, feasible, first_feasible = search(dur_start, scale=rho is not None and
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
        if rho is not None and rho > 0 and best is not None and best.w <= 1.0:
            best, note = descend(best, feasible, "the global time scale's" if first_round
                                 else "the allocation stretched where verify failed")
        entry, status, message = finalize(best, feasible, first_feasible, note)
        poly, traj, report = flown(entry)
        rounds.append((entry, status, message, poly, traj, report))
        if report is None or report.ok or status is not SmoothStatus.OPTIMAL:
            break
        verify_failures.append(str(report.violations[0]) if report.violations else
                               str(report))
        if it >= iters:
            budget_hit = True
            break
        # stretch where verify failed: each violation's piece by at least _VERIFY_STRETCH
        # (more for a larger excess), two neighbours on each side less
        b = poly.breakpoints
        lf = np.zeros(len(entry.dur))
        for v in report.violations:
            ratio = _violation_ratio(v, veh)
            if math.isfinite(v.time):
                j = int(np.clip(np.searchsorted(b, v.time, side="right") - 1, 0,
                                len(entry.dur) - 1))
                lf[j] = max(lf[j], math.log(_VERIFY_STRETCH * max(1.0, ratio) ** 0.5))
            else:
                lf[:] = np.maximum(lf, math.log(_VERIFY_STRETCH))
        spread = _spread(lf)
        floors = np.where(spread > 0, np.maximum(floors, entry.dur * np.exp(spread)), floors)
        dur_start = _capped(np.maximum(entry.dur, floors), caps)
        logger.debug("smooth: verify failed (%s); %d piece(s) stretched, searching again",
                     verify_failures[-1], int(np.count_nonzero(spread)))

    n_rounds = len(rounds)
    resorts: dict[int, int] = {}  # last-resort results (index in rounds: their search round)

    def standing(i: int) -> tuple:
        """How good result ``i`` is: its honest status first (``optimal`` only when verify
        passed too), then a passed verify, fewer violated limits, the lower cost among
        optimal ones, the later round among equals (a last resort's below them)."""
        entry_, status_, _, _, _, report_ = rounds[i]
        passed = report_ is None or report_.ok
        if status_ is SmoothStatus.OPTIMAL and not passed:
            status_ = SmoothStatus.LIMITS_VIOLATED
        return (_STATUS_RANK[status_], passed,
                -(len(report_.violations) if report_ is not None else 0),
                -entry_.cost if status_ is SmoothStatus.OPTIMAL else 0.0, i < n_rounds, i)

    pick = max(range(len(rounds)), key=standing)
    if verify and standing(pick)[0] < _STATUS_RANK[SmoothStatus.OPTIMAL]:
        # no round's result passed verify (the budget ran out, or the last search failed):
        # fly the first allocations that met the sampled limits -- the last round's and the
        # first round's, the cheaper first --, which a smaller budget would have settled on
        tried = [r[0].dur for r in rounds]
        for k, cand in sorted({id(f[1]): f for f in (firsts[:1] + firsts[-1:])}.values(),
                              key=lambda f: f[1].cost):
            if any(np.array_equal(cand.dur, d) for d in tried):
                continue
            tried.append(cand.dur)
            out_, status_, message_ = finalize(cand, [cand], math.nan, "")
            resorts[len(rounds)] = k
            rounds.append((out_, status_, message_) + flown(out_))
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
    if budget_hit:
        message += f"; the budget of max_iterations={iters} QP solves ran out"
    if status is SmoothStatus.OPTIMAL:
        message = f"solved in {it} QP solve(s); " + message
    cps, dur, w, summary = entry.cps, entry.dur, entry.w, entry.summary
    certified = entry.certified
    dev = _max_deviation(prims, cps)
    result = SmoothResult(
        trajectory=traj, status=status, max_deviation=dev, iterations=it,
        solve_time=time.perf_counter() - t_start, polynomial=poly, control_points=cps,
        corridor=corridor_obj, objective=_objective_value(cps, dur, obj.order),
        qp_iterations=qp_iters, limit_ratio=w, limit_ratios=summary, message=message,
        report=report, certified=bool(certified), v_max=v_bar, a_max=amax,
        regularization=qp.regularization_weight(dur), objective_kind=obj,
        budget_exhausted=budget_hit)
    logger.info("smooth: %s (%s)", status.value, message)
    return result


def _corridor_of(segs: list[_Seg], c: float, margin: float) -> Corridor:
    m = len(segs)
    kmax = max(len(s.normals) for s in segs)
    normals = np.zeros((m, kmax, 2))
    offsets = np.zeros((m, kmax))
    kinds = np.full((m, kmax), -1, dtype=int)
    counts = np.zeros(m, dtype=int)
    for j, s in enumerate(segs):
        k = len(s.normals)
        normals[j, :k] = np.array(s.normals)
        offsets[j, :k] = s.offsets
        kinds[j, :k] = s.kinds
        counts[j] = k
    ref = np.stack([s.ref for s in segs])
    head = np.array([s.heading for s in segs])
    for arr in (normals, offsets, kinds, counts, ref, head):
        arr.setflags(write=False)
    return Corridor(c, margin, normals, offsets, counts, kinds, ref, head)


def _relaxed(segs, order, start, end, vs, ve, dur, width):
    """Solve without the speed/acceleration bounds, then without the corridor: ``(control
    points, durations, what was returned, OSQP iterations, QP solves)``."""
    n_it = 0
    for k, (use_corridor, note) in enumerate((
            (True, "the curve without the speed and acceleration bounds"),
            (False, "the curve without the corridor and bounds"))):
        qp = _QP(segs, order, start, end, vs, ve, None, None, use_corridor=use_corridor,
                 width=width, regularization=_REGULARIZATION)
        sol = qp.solve(dur)
        n_it += sol.iterations
        if sol.ok:
            return sol.control_points, dur, note, n_it, k + 1
    # equality-constrained QP without a corridor is always solvable; fall back to the
    # reference points only if OSQP itself failed
    return np.stack([s.ref for s in segs]), dur, "the reference control points", n_it, 2


def _violation_ratio(v: Any, veh: Any) -> float:
    """How far a :class:`~riskopt.trajectory.Violation` exceeds its limit, as a ratio of the
    room the limit leaves (rotor thrusts and the point mass's thrust measured from hover);
    1 for re-simulation errors and anything without a ratio."""
    name = v.limit
    value, bound = float(v.value), float(v.bound)
    if not (math.isfinite(value) and math.isfinite(bound)) or name.startswith(
            ("dynamics.", "integration", "quaternion")):
        return 1.0
    if name.startswith("thrust["):
        hover = veh.hover_thrust
    elif name.startswith("thrust_accel"):
        hover = veh.gravity
    else:
        hover = 0.0
    room, excess = abs(bound - hover), abs(value - hover)
    return excess / room if room > 0 else 1.0


def _trajectory(model: Model, poly: PiecewisePolynomial, cps: np.ndarray, dur: np.ndarray,
                altitude: float, yaw: float, spacing: float,
                per: dict[str, np.ndarray] | None = None):
    """The flat trajectory of the pieces on their nodes; ``per``: their limit ratios
    (:func:`_limit_ratios`), for the body rates (else computed)."""
    from .flatness import flat_state, flat_trajectory

    # nodes per piece: at least _MIN_NODES, spacing <= node_spacing on average and, for the
    # quadrotor, at most _NODE_ANGLE of rotation at the piece's largest body rate (the
    # re-simulated inputs' interpolation error grows with it); half uniform and half
    # Chebyshev-clustered towards the knots (where the thrust's second derivative jumps)
    ratios = per
    per = np.maximum(_MIN_NODES, np.ceil(dur / spacing).astype(int))
    if model.kind is ModelKind.QUADROTOR:
        veh = model.vehicle
        if ratios is not None and "body_rate_xy" in ratios:
            mu = 1.0 - _LIMIT_MARGIN
            rate = np.hypot(math.sqrt(2.0) * ratios["body_rate_xy"] * veh.max_body_rate_xy,
                            ratios["body_rate_z"] * veh.max_body_rate_z) * mu
        else:
            tau = np.linspace(0.0, 1.0, _SAMPLES_PER_PIECE)
            d = _derivatives(cps, dur, tau, 4)
            fs = flat_state(model, _flat_derivs(d.reshape(5, -1, 2), altitude), yaw=yaw)
            rate = np.linalg.norm(fs.body_rates, axis=1).reshape(len(dur), -1).max(axis=1)
        per = np.maximum(per, np.ceil(dur * rate / _NODE_ANGLE).astype(int))
    taus = []
    for k in per:
        u = np.arange(k) / k
        taus.append(0.5 * u + 0.25 * (1.0 - np.cos(np.pi * u)))
    k_need = 5 if model.kind is ModelKind.QUADROTOR else 3
    chunks_t, chunks_d = [], []
    b = poly.breakpoints
    for j, tau in enumerate(taus):
        d = _derivatives(cps[j:j + 1], dur[j:j + 1], tau, k_need - 1)[:, 0]   # (k, nt, 2)
        chunks_t.append(b[j] + tau * dur[j])
        chunks_d.append(d)
    d_end = _derivatives(cps[-1:], dur[-1:], np.array([1.0]), k_need - 1)[:, 0]
    chunks_t.append(b[-1:])
    chunks_d.append(d_end)
    t = np.concatenate(chunks_t)
    d2 = np.concatenate(chunks_d, axis=1)
    return flat_trajectory(model, _flat_derivs(d2, altitude), t, yaw=yaw)
