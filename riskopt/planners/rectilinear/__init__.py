r"""Rectilinear strategies (Section IV of the paper): Algorithm 1, Corollary 3 and Theorem 4 as
exact, certified programs.

The terrain is a :class:`~riskopt.geometry.Rectangle` traversed from the side ``x = x_min`` to
the side ``x = x_max``.  A rectilinear crossing is the straight segment from an entry point
``A`` to an exit point ``B``; it lies inside the (convex) rectangle, and its exposure is the sum
over the zones of the closed forms of :mod:`riskopt.exposure` (zones cut by the sides, or
containing a start point, give *partial* crossings: only the part of the line inside the terrain
counts).

=====================  ==========================================  =============================
function               the family of lines                         parameter
=====================  ==========================================  =============================
:func:`best_offset`    ``y = c``, parallel to the long sides        ``c`` in ``[y_min, y_max]``
                       (Algorithm 1 / Theorem 2)
:func:`best_ray`       from a fixed start ``S`` to ``(x_max, y)``   exit height ``y``
                       (Theorem 4, the rotating line)
:func:`best_crossing`  from ``(x_min, y_in)`` to ``(x_max, y_out)``  ``(y_in, y_out)``
                       (Corollary 3, and the overall optimum)
=====================  ==========================================  =============================

Each returns a :class:`RectilinearResult` with the answer, its exact exposure, a *proven* lower
bound on the optimum of the problem solved, the gap between them, and a status.

Algorithm
---------
All three are branch and bound over the line parameters with rigorous bounds; the one-dimensional
ones are organised as the paper's event scan.

*Events.*  For each zone the set of parameters whose line meets it is an open interval, its
*shadow* (a line meets the zone when it crosses the open disk inside the terrain; a zone cut by a
side of the terrain has a smaller shadow than its disk).  The shadow ends are computed exactly
(tangent lines, or lines through the points where the circle meets a side).  Outside the union of
the shadows the exposure is exactly 0: when such a *zero-risk gap* exists the answer is the point
of the gaps closest to the middle, with lower bound 0, and no search is needed.

*Bounds on a cell* ``[l, u]`` of parameters (a box in 2-D), summed over the zones whose shadow
meets it:

- per zone, the exposure is non-increasing in the distance ``h`` from the centre to the line and
  non-decreasing in the traversed piece, so it is at least the closed form at the largest ``h``
  over the cell and on the part of the piece common to all lines of the cell (first order);
- an interval enclosure ``[g_lo, g_hi]`` of the derivative of each term over the cell (from the
  partial derivatives of the closed forms in ``h`` and in the piece's ends, which are monotone, and
  interval arithmetic on the line geometry) gives, for the sum of the terms that are Lipschitz on
  the cell, ``F(c) >= max(F(l) + G_lo (c - l), F(u) + G_hi (c - u))`` (the mean-value form about
  the centre in 2-D); cancellation between the terms makes this second order near a minimum;
- terms known to be concave on the cell contribute their secant (chords on parallel lines: the
  length of parallel sections of a convex set is concave, Brunn-Minkowski), and need no
  derivative enclosure; chords of the rotating line are concave up to a second-order deficit,
  subtracted (see ``_Ray.enclose``).

Cells whose bound is above the best exposure found (less the tolerance) are discarded; the others
are split (in 1-D at a kink or singularity of one of their terms when one lies near the middle,
else into 2 to 8 equal parts, more when few pairs are alive so that fewer rounds are needed; in
2-D into four).  The answer is certified when every cell is discarded: then
``lower_bound = min`` of the discarded cells' bounds and ``gap = exposure - lower_bound <= tol *
max(1, exposure)``.  Bounds are exact real-number bounds evaluated in floating point; they are
lowered by ``1e-12`` of the cell's exposure to cover rounding (the closed forms are accurate to
about 1e-13).

Shapes of the profile (DESIGN.md §4), and how they are used
-----------------------------------------------------------
- ``segment``: the derivative of a term in ``h`` is minus the traversed chord length, which is
  monotone, so every term is convex in the offset on each side of its centre, *partial crossings
  included*; the profile is convex between consecutive centres.  For horizontal lines the
  derivative enclosure is exactly the pair of one-sided derivatives at the cell's ends, so the
  bound is the pair of tangent lines of a convex function; centres (kinks) are split points.
- ``chord``: on parallel lines each term is concave on its shadow, so the profile is concave
  between consecutive shadow ends (tangent events) and its minima lie at events or at the terrain
  bounds; cells are split at events and a cell with no event inside is bounded exactly by the
  smaller of its end values.
- ``profile``: each zone's own profile (:mod:`riskopt.profiles`, through
  :meth:`ZoneSet.profile_groups <riskopt.zones.ZoneSet.profile_groups>`); the bounds above use
  only that every density is nonincreasing in the distance.  A step density that is not constant
  (``gaussian``) has its shadow ends as split points, like ``chord``, but none of the chord's
  concavity shortcuts: it is bounded by the derivative enclosures (its ``dh_enclosure``).
- ``linear`` (and ``quadratic``): no global shape (``linear`` terms change from concave to convex
  at ``h = 0.55243 r``); the derivative enclosures give the rigorous branch and bound.
- For the rotating line (:func:`best_ray`), ``chord`` terms of zones lying in ``s_x <= x <=
  x_max`` are ``2 sqrt(Q(t)) / sqrt(1 + t²)`` in the slope ``t`` of the line, ``Q`` a concave
  quadratic: on a cell with chords at both ends (and ``|t| <= 1/sqrt(2)``) such a term is at
  least its secant less ``max(0, Δsqrt(Q) Δ(1 + t²)^(-1/2)) / 2`` (weight 1), a second-order
  deficit (``_Ray.enclose`` has the proof).  Otherwise, and for general crossings, no shape is
  assumed: the derivative enclosures do all the work.

Complexity
----------
The paper's ``O(k)`` counts events but neither sorting them nor the work between them.  Here:
shadows ``O(k)``, sorting them (zero-risk gaps, initial cells by ``np.searchsorted``)
``O(k log k)``, then ``O(p)`` for the ``p`` (cell, zone) pairs the search visits, each zone
being paired only with the cells its shadow meets.  ``p`` is at most the number of cells times
the number of zones covering a point (``k`` times the mean shadow width over the terrain height)
and, because of the second-order bounds, the number of cells grows only like
``log(1 / tol)`` plus the number of near-optimal local minima.  In 2-D (:func:`best_crossing`)
the bounds are second order too, but the number of boxes near a minimum grows with their
curvature; the search is budgeted (``max_evaluations``) and reports ``GAP_LIMIT`` with its best
answer if the budget runs out.

Ties
----
Two exposures within ``1e-12 * max(1, exposure)`` of each other (rounding) are equal.  Among
equal optima the answer is the one closest to the middle of the terrain: the offset or exit
height closest to ``y_mid = (y_min + y_max) / 2``; for :func:`best_crossing` the
``(y_in, y_out)`` closest (in the Euclidean sense) to ``(y_mid, y_mid)`` (for the
``n_directions`` scheme: in each direction, the line whose middle is closest to ``y_mid``);
remaining ties go to the lower value.  Zero-risk gaps of the one-dimensional problems are handled
exactly (up to a rounding margin of ``1e-13`` of the coordinates, so that the chosen line is
outside every zone in floating point too).  Otherwise the search keeps refining every cell that
could hold an equal exposure closer to the middle, down to a resolution of ``1e-9`` of the
terrain's height (``1e-7`` in 2-D), so mirror-image optima are resolved by the rule.

Modules
-------
:mod:`.kernels` (each zone's kernel from the profiles registry, ``segment``'s own), :mod:`.shadows` (which lines meet which zones),
:mod:`.families` (the three line families and their cell bounds), :mod:`.branch_bound` (the
searches), :mod:`.result` (status and result); this module holds the public functions.

Polygon zones are not supported here (``segment`` is Lemma 1's circular-segment area); a zone set
with polygons raises :class:`~riskopt.errors.MetricError`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..._validation import as_float, as_point
from ...errors import MetricError, RiskoptTypeError, ValidationError
from ...exposure import Metric
from ...geometry import Rectangle
from ...zones import ZoneSet, as_zoneset
from .branch_bound import _TIE, _bb1d, _bb2d, _Incumbent, _Outcome
from .families import _Crossing, _eval_points_1d, _eval_points_2d, _Parallel, _Ray
from .kernels import _Terms
from .result import RectilinearResult, RectilinearStatus, _result
from .shadows import _zero_point

__all__ = [
    "RectilinearStatus",
    "RectilinearResult",
    "best_offset",
    "best_ray",
    "best_crossing",
]


# ----------------------------------------------------------------------------- validation


def _terrain(terrain: Any) -> Rectangle:
    if isinstance(terrain, Rectangle):
        return terrain
    if isinstance(terrain, (tuple, list)) and len(terrain) == 4:
        return Rectangle(*terrain)
    raise RiskoptTypeError("terrain must be a Rectangle (or (x_min, x_max, y_min, y_max)), "
                           f"got {terrain!r}")


def _zones_and_metric(zones: Any, metric: Any) -> tuple[ZoneSet, Metric]:
    zs = as_zoneset(zones)
    m = Metric.coerce(metric, "metric")
    if len(zs.polygon_ids):
        raise MetricError("zones", "must be circle zones for the rectilinear planners "
                          f"('{m.value}' with polygon zones is not supported here; Lemma 1's "
                          "segment area is defined for circles)",
                          f"{len(zs.polygon_ids)} polygon zone(s)")
    return zs, m


def _tol(tol: Any) -> float:
    t = as_float(tol, "tol")
    if not t > 0:
        raise ValidationError("tol", "must be > 0 (a relative tolerance on the gap)", t)
    return t


def _budget(max_evaluations: Any) -> int:
    if max_evaluations is None:
        return 2_000_000
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, (int, np.integer)):
        raise RiskoptTypeError(f"max_evaluations must be an int, got {max_evaluations!r}")
    if max_evaluations < 1:
        raise ValidationError("max_evaluations", "must be >= 1", int(max_evaluations))
    return int(max_evaluations)



# ----------------------------------------------------------------------------- public API


def best_offset(zones: Any, terrain: Any, *, metric: Metric | str = "segment",
                tol: float = 1e-9, max_evaluations: int | None = None) -> RectilinearResult:
    r"""Algorithm 1 / Theorem 2: the best line ``y = c`` parallel to the long sides.

    Minimises, over ``c`` in ``[y_min, y_max]``, the exposure of the part of the line inside the
    terrain (``x_min <= x <= x_max``), certified to ``tol``.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
        Weights are honoured; polygon zones raise :class:`~riskopt.errors.MetricError`.
    terrain : Rectangle
    metric : {"segment", "linear", "chord", "quadratic", "profile"}, keyword-only
        ``segment`` (default) is Lemma 1's area, the paper's metric.
    tol : float, keyword-only, > 0
        Relative tolerance: the result is ``OPTIMAL`` when
        ``exposure - lower_bound <= tol * max(1, exposure)``.
    max_evaluations : int, keyword-only, optional
        Budget of candidate lines; when exhausted the status is ``GAP_LIMIT``.

    Returns
    -------
    RectilinearResult
        ``parameter = [c]``; ``entry = (x_min, c)``, ``exit = (x_max, c)``.

    Notes
    -----
    ``O(k log k)`` for the shadows and their sorting, plus the branch and bound (see the module
    docstring); a zero-risk gap between the shadows is found exactly and the point of the gaps
    closest to the middle is returned.

    Examples
    --------
    >>> from riskopt.geometry import Rectangle
    >>> from riskopt.zones import ZoneSet
    >>> terrain = Rectangle(0, 10, 0, 1)
    >>> best_offset(ZoneSet([]), terrain).parameter.tolist()       # no zones: the middle
    [0.5]
    >>> gap = ZoneSet.from_circles([[3, -0.2], [7, 1.2]], [0.6, 0.6])
    >>> best_offset(gap, terrain).parameter.tolist()     # a zero-risk gap: its point nearest 0.5
    [0.5]
    >>> zs = ZoneSet.from_circles([[3, -0.2], [7, 1.2]], [0.75, 0.75], weights=[1, 2])
    >>> res = best_offset(zs, terrain)
    >>> res.status.value, round(float(res.parameter[0]), 6), round(res.exposure, 6)
    ('optimal', 0.469332, 0.045549)
    >>> res.gap <= 1e-9 * max(1.0, res.exposure)
    True
    >>> best_offset(zs, terrain, tol=0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: tol must be > 0 (a relative tolerance on the gap), got 0.0
    """
    zs, m = _zones_and_metric(zones, metric)
    box = _terrain(terrain)
    t = _tol(tol)
    budget = _budget(max_evaluations)
    terms = _Terms(zs, m)
    fam = _Parallel(terms, box, 0.0)
    keep = fam.hi_sh > fam.lo_sh
    if not np.all(keep):
        fam = _Parallel(terms.subset(keep), box, 0.0)
    out = _solve_parallel(fam, box.y_min, box.y_max, t, budget)
    c = float(out.param[0])

    def prof(v):
        return _eval_points_1d(fam, v)

    return _result(zs, m, "offset", np.array([c]), [box.x_min, c], [box.x_max, c], out.lower,
                   out.evaluations, t, prof)


def _solve_parallel(fam: _Parallel, lo: float, hi: float, tol: float, budget: int,
                    mid: float | None = None) -> _Outcome:
    """The best offset of ``fam`` in ``[lo, hi]``: a zero-risk gap if there is one, else
    :func:`_bb1d`; ties go to the offset closest to ``mid`` (default: the middle)."""
    mid = 0.5 * (lo + hi) if mid is None else min(max(mid, lo), hi)
    if hi <= lo:
        v = float(_eval_points_1d(fam, np.array([lo]))[0])
        return _Outcome(np.array([lo]), v, v, 1, True)
    zero = _zero_point(fam.lo_sh, fam.hi_sh, lo, hi, mid)
    if zero is not None:
        v = float(_eval_points_1d(fam, np.array([zero]))[0])
        if v <= _TIE:
            return _Outcome(np.array([zero]), v, 0.0, 1, True)
    return _bb1d(fam, lo, hi, tol=tol, mid=mid, max_evals=budget)


def best_ray(zones: Any, terrain: Any, start: Any, *, metric: Metric | str = "segment",
             tol: float = 1e-9, max_evaluations: int | None = None) -> RectilinearResult:
    r"""Theorem 4: from a fixed start ``S``, the best exit height on the side ``x = x_max``.

    Minimises, over ``y`` in ``[y_min, y_max]``, the exposure of the segment from ``S`` to
    ``(x_max, y)`` (the rotating line), certified to ``tol``.  A start inside a zone gives a
    partial crossing of that zone.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
    terrain : Rectangle
    start : array_like, shape (2,), metres
        Must lie in the (closed) terrain.  A start on the side ``x = x_max`` is already out:
        the answer is ``S`` itself, with exposure 0.
    metric, tol, max_evaluations : keyword-only
        As in :func:`best_offset`.

    Returns
    -------
    RectilinearResult
        ``entry = S``, ``exit = (x_max, y)``, ``parameter = [y]``.

    Examples
    --------
    >>> from riskopt.geometry import Rectangle
    >>> from riskopt.zones import ZoneSet
    >>> terrain = Rectangle(0, 10, 0, 2)
    >>> zs = ZoneSet.from_circles([[5.0, 1.0]], [0.8])
    >>> res = best_ray(zs, terrain, [0.0, 0.2])
    >>> res.exit.round(6).tolist(), res.exposure      # the tangent exit: zero risk
    ([10.0, 0.2], 0.0)
    >>> res = best_ray(zs, terrain, [5.0, 1.0])       # from the centre every exit ties
    >>> res.exit.tolist(), round(res.exposure, 6)      # (a quarter disk): the middle wins
    ([10.0, 1.0], 0.502655)
    >>> best_ray(zs, terrain, [11.0, 1.0])
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: start must lie in the terrain ..., got [11.0, 1.0]
    """
    zs, m = _zones_and_metric(zones, metric)
    box = _terrain(terrain)
    t = _tol(tol)
    budget = _budget(max_evaluations)
    s = as_point(start, "start")
    if not bool(box.contains(s)):
        raise ValidationError("start", f"must lie in the terrain x in [{box.x_min}, {box.x_max}],"
                              f" y in [{box.y_min}, {box.y_max}]", s.tolist())
    lo, hi = box.y_min, box.y_max
    mid = 0.5 * (lo + hi)
    if s[0] >= box.x_max:
        def prof0(v):
            return np.zeros(np.size(v))

        return _result(zs, m, "ray", np.array([s[1]]), s, s, 0.0, 0, t, prof0)
    terms = _Terms(zs, m)
    fam = _Ray(terms, box, s)
    keep = (fam.hi_sh > fam.lo_sh) & (terms.px + terms.r > s[0]) & (terms.px - terms.r < box.x_max)
    if not np.all(keep):
        fam = _Ray(terms.subset(keep), box, s)

    def prof(v):
        return _eval_points_1d(fam, v)

    out = None
    if hi <= lo:
        v = float(prof(np.array([lo]))[0])
        out = _Outcome(np.array([lo]), v, v, 1, True)
    else:
        zero = _zero_point(fam.lo_sh, fam.hi_sh, lo, hi, mid)
        if zero is not None:
            v = float(prof(np.array([zero]))[0])
            if v <= _TIE:
                out = _Outcome(np.array([zero]), v, 0.0, 1, True)
        if out is None:
            out = _bb1d(fam, lo, hi, tol=t, mid=mid, max_evals=budget)
    y = float(out.param[0])
    return _result(zs, m, "ray", np.array([y]), s, [box.x_max, y], out.lower, out.evaluations,
                   t, prof)


def best_crossing(zones: Any, terrain: Any, *, metric: Metric | str = "segment",
                  n_directions: int | None = None, tol: float = 1e-6,
                  max_evaluations: int | None = None) -> RectilinearResult:
    r"""Corollary 3: the best straight crossing from the side ``x = x_min`` to ``x = x_max``.

    The crossings are the segments from ``(x_min, y_in)`` to ``(x_max, y_out)`` with
    ``(y_in, y_out)`` in ``[y_min, y_max]²``.

    - ``n_directions=None`` (default): the certified global optimum, by branch and bound over
      ``(y_in, y_out)`` with rigorous bounds (the paper says it does not know how to compute it).
    - ``n_directions=n``: the paper's scheme: the exact best offset (Algorithm 1 on parallel
      lines) in each of ``n`` evenly spaced directions of the feasible range, the best of them.
      The feasible directions are the angles ``θ`` with ``|tan θ| <= (y_max - y_min) /
      (x_max - x_min)``; direction ``j`` is the middle of the ``j``-th of ``n`` equal parts of
      that range (``n = 1`` is :func:`best_offset`).  ``lower_bound`` then bounds the best line
      in those directions only; the paper's claim ``|V_opt - V| <= A / n`` is *not* a proven
      bound (it fails, e.g., for weighted or stacked zones) — compare with the certified optimum.

    Parameters
    ----------
    zones : ZoneSet or sequence of CircleZone
    terrain : Rectangle
    metric : keyword-only
        As in :func:`best_offset`.
    n_directions : int >= 1 or None, keyword-only
    tol : float, keyword-only, > 0, default 1e-6
        Relative tolerance on the gap (``gap <= tol * max(1, exposure)`` is ``OPTIMAL``).
    max_evaluations : int, keyword-only, optional
        Budget of candidate lines (default two million).

    Returns
    -------
    RectilinearResult
        ``parameter = [y_in, y_out]``.

    Examples
    --------
    >>> from riskopt.geometry import Rectangle
    >>> from riskopt.zones import ZoneSet
    >>> terrain = Rectangle(0, 10, 0, 2)
    >>> zs = ZoneSet.from_circles([[2.5, 0.6], [7.5, 1.4]], [0.9, 0.9])
    >>> res = best_crossing(zs, terrain)
    >>> res.status.value, res.parameter.round(6).tolist(), round(res.exposure, 6)
    ('optimal', [2.0, 0.0], 0.008242)
    >>> round(best_offset(zs, terrain).exposure, 6)              # horizontal lines only
    0.278773
    >>> [round(best_crossing(zs, terrain, n_directions=n).exposure, 6) for n in (4, 16)]
    [0.174571, 0.035961]
    """
    zs, m = _zones_and_metric(zones, metric)
    box = _terrain(terrain)
    t = _tol(tol)
    budget = _budget(max_evaluations)
    if n_directions is not None:
        if (isinstance(n_directions, bool)
                or not isinstance(n_directions, (int, np.integer)) or n_directions < 1):
            raise ValidationError("n_directions", "must be None or an int >= 1", n_directions)
    lo, hi = box.y_min, box.y_max
    mid = 0.5 * (lo + hi)
    terms = _Terms(zs, m)
    keep = (terms.px + terms.r > box.x_min) & (terms.px - terms.r < box.x_max)
    if not np.all(keep):
        terms = terms.subset(keep)
    fam = _Crossing(terms, box)

    def prof(v):
        return _eval_points_2d(fam, v)

    if hi <= lo:
        v = float(prof(np.array([[lo, lo]]))[0])
        out = _Outcome(np.array([lo, lo]), v, v, 1, True)
    elif n_directions is not None:
        out = _directions(terms, box, int(n_directions), t, budget)
    else:
        horiz = best_offset(zs, box, metric=m, tol=min(t, 1e-9), max_evaluations=budget)
        c = float(horiz.parameter[0])
        seeds = [(mid, mid), (c, c)]
        out = _bb2d(fam, lo, hi, tol=t, mid=mid, max_evals=budget, seeds=seeds)
        out.evaluations += horiz.evaluations
    ya, yb = float(out.param[0]), float(out.param[1])
    return _result(zs, m, "crossing", np.array([ya, yb]), [box.x_min, ya], [box.x_max, yb],
                   out.lower, out.evaluations, t, prof)


def _directions(terms: _Terms, box: Rectangle, n: int, tol: float, budget: int) -> _Outcome:
    """The paper's scheme: exact best offset in n directions; the best of them (ties: middle)."""
    width, height = box.width, box.height
    theta_max = math.atan2(height, width)
    mid = 0.5 * (box.y_min + box.y_max)
    inc = _Incumbent(np.array([mid, mid]), tol)
    lower = math.inf
    evaluations = 0
    complete = True
    for j in range(n):
        theta = -theta_max + (2 * j + 1) * theta_max / n
        slope = math.tan(theta)
        dy = slope * width
        c_lo = max(box.y_min, box.y_min - dy)
        c_hi = min(box.y_max, box.y_max - dy)
        if c_hi < c_lo:  # rounding at the extreme directions
            c_lo = c_hi = min(max(c_lo, box.y_min), box.y_max)
        fam = _Parallel(terms, box, slope)
        keep = fam.hi_sh > fam.lo_sh
        if not np.all(keep):
            fam = _Parallel(terms.subset(keep), box, slope)
        out = _solve_parallel(fam, c_lo, c_hi, tol, budget, mid - 0.5 * dy)
        c = float(out.param[0])
        inc.offer(np.array([[c, c + dy]]), np.array([out.value]))
        lower = min(lower, out.lower)
        evaluations += out.evaluations
        complete = complete and out.complete
    return _Outcome(inc.param, inc.value, lower, evaluations, complete)
