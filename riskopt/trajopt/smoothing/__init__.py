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


**Options.**  Every tuning constant named above (the 3 % limit margin, the 16 samples per
piece, the 0.94 cruise, the compression and descent steps, the finisher's tolerances, ...) is
a field of :class:`SmoothOptions` with that default; pass ``smooth(..., options=SmoothOptions(
samples_per_piece=32))`` to change one.

**Layout.**  :mod:`~riskopt.trajopt.smoothing.options` (:class:`SmoothOptions`, ``DEGREE``,
``CONTINUITY``), :mod:`~riskopt.trajopt.smoothing.result` (:class:`SmoothResult`,
:class:`SmoothStatus`, :class:`SmoothObjective`), :mod:`~riskopt.trajopt.smoothing.corridor`
(path primitives, :class:`Corridor`), :mod:`~riskopt.trajopt.smoothing.allocation` (the
pieces, the nominal profile, compression), :mod:`~riskopt.trajopt.smoothing.limits` (vehicle
limit ratios, steady turns, ramps), :mod:`~riskopt.trajopt.smoothing.curve` (derivatives,
objective, polynomial, trajectory), :mod:`~riskopt.trajopt.smoothing.rows` and
:mod:`~riskopt.trajopt.smoothing.qp` (the QP and OSQP),
:mod:`~riskopt.trajopt.smoothing.kkt` and :mod:`~riskopt.trajopt.smoothing.active_set` (the
exact finisher and its certificate), :mod:`~riskopt.trajopt.smoothing.search` (the outer
loop, a class) and :mod:`~riskopt.trajopt.smoothing.smooth` (:func:`smooth`).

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

# private helpers (``as`` re-exports) are reached as ``smoothing._name`` by the tests and the
# benchmark
from ..bezier import PiecewisePolynomial
from .active_set import _QPSolution as _QPSolution
from .allocation import _pieces as _pieces
from .corridor import Corridor
from .corridor import _as_path as _as_path
from .curve import _objective_value as _objective_value
from .options import CONTINUITY, DEFAULT_OPTIONS, DEGREE, SmoothOptions
from .qp import _QP as _QP
from .result import SmoothObjective, SmoothResult, SmoothStatus
from .smooth import smooth

__all__ = ["smooth", "SmoothResult", "SmoothStatus", "SmoothObjective", "SmoothOptions",
           "Corridor", "PiecewisePolynomial", "DEGREE", "CONTINUITY"]

#: the default tie-breaker weight (``SmoothOptions().regularization``), for callers that build
#: the private :class:`~riskopt.trajopt.smoothing.qp._QP` themselves (the tests, the benchmark)
_REGULARIZATION = DEFAULT_OPTIONS.regularization
