"""Pareto sweeps of exact risk against flight time, on one machine or a Dask cluster.

:func:`sweep` solves the planning problem for a log-spaced grid of risk weights (time weight 1,
the weighted-sum form) and then, to find the points a weighted sum cannot reach on a non-convex
front, for a set of risk budgets (the epsilon-constraint form: minimise time subject to the
risk <= budget).  Every solution is re-evaluated exactly (its trajectory's exact risk, time and
energy); a non-dominated filter on (time, risk) gives the front.

Budget solves start from what the weighted sums found: each is warm-started from the fastest
known solution meeting its budget and from the one just above it, so a budget point is never
slower than a weighted-sum point meeting the same budget, and finds the points between them
(on a non-convex front, points no weight reaches).

Execution: one :class:`~riskopt.plan.Planner` is built and re-solved along the weights with
warm starts (no rebuilds).  With an ``executor`` (any :class:`concurrent.futures.Executor`,
``workers=N`` for a process pool, or a ``dask.distributed.Client``) the weights, then the
budgets, are split into contiguous chunks, each solved by its own Planner warm-starting along
its chunk (the budget chunks receive the weighted-sum solutions as warm starts); results are
the same within solver tolerance.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ._io import atomic_write
from .errors import RiskoptTypeError, ValidationError

__all__ = ["ParetoFront", "sweep", "default_risk_weights", "non_dominated"]

log = logging.getLogger(__name__)


def non_dominated(times: Sequence[float], risks: Sequence[float], *, rtol: float = 1e-6
                  ) -> np.ndarray:
    """Indices of the points not dominated in (time, risk) (both minimised), sorted by time.

    A point is dominated when another is no worse in both and better in one (beyond ``rtol``
    relative, so that solver noise does not remove points).

    Examples
    --------
    >>> non_dominated([1, 2, 3, 2.5], [5, 3, 1, 4]).tolist()
    [0, 1, 2]
    """
    t = np.asarray(times, dtype=float)
    r = np.asarray(risks, dtype=float)
    order = np.lexsort((r, t))
    keep: list[int] = []
    best = math.inf
    for i in order:
        tol = rtol * max(1.0, abs(best)) if math.isfinite(best) else 0.0
        if r[i] < best - tol:
            keep.append(int(i))
            best = r[i]
    return np.array(keep, dtype=int)


@dataclass(frozen=True)
class ParetoFront:
    """A risk/time Pareto front (what :func:`sweep` returns).

    Attributes
    ----------
    points : tuple of PlanResult
        The non-dominated solutions, sorted by time (each with exact ``risk``, ``time``,
        ``energy``).  Empty when every solve failed.
    all : tuple of PlanResult
        Every solution computed (weighted sums and budgets), in the order solved.
    weights : tuple of float
        Risk weight of each entry of ``all`` (NaN for a budget solve).
    budgets : tuple of float
        Risk budget of each entry of ``all`` (NaN for a weighted-sum solve).
    problem : str
        The problem's name.
    stats : dict
        Timing and counts.

    Examples
    --------
    :func:`sweep` solves for a front (see its example); :meth:`from_results` makes one from any
    solutions.  The examples here use the values of :func:`sweep`'s hop, without solving:

    >>> from types import SimpleNamespace as Sol         # anything with time, risk, energy
    >>> sols = [Sol(time=2.02, risk=2.12, energy=27.1), Sol(time=2.09, risk=0.12, energy=30.4),
    ...         Sol(time=2.30, risk=0.50, energy=31.0), Sol(time=2.11, risk=0.0, energy=30.7)]
    >>> front = ParetoFront.from_results(sols, weights=[0.0, 0.1, 1.0, 10.0], problem="hop")
    >>> [(p.time, p.risk) for p in front.points]           # the third is dominated by the fourth
    [(2.02, 2.12), (2.09, 0.12), (2.11, 0.0)]
    >>> len(front.all), front.weights, front.budgets[0]
    (4, (0.0, 0.1, 1.0, 10.0), nan)
    """

    points: tuple
    all: tuple
    weights: tuple
    budgets: tuple
    problem: str = ""
    stats: dict = field(default_factory=dict)

    @classmethod
    def from_results(cls, results: Sequence, *, weights: Sequence[float] | None = None,
                     budgets: Sequence[float] | None = None, problem: str = "",
                     stats: dict | None = None) -> ParetoFront:
        """The front of some solutions: the usable ones (not failed, finite risk and time)
        that no other dominates in (time, risk), sorted by time (:func:`non_dominated`).

        Parameters
        ----------
        results : sequence of PlanResult
            Or anything with ``time``, ``risk`` and ``energy`` (and optionally ``status``,
            ``seed``, ``length``, ``objective``); becomes ``all``, in order.
        weights, budgets : sequence of float, optional, keyword-only
            The risk weight and the risk budget of each result (NaN when not used, the
            default).
        problem : str, keyword-only
        stats : dict, optional, keyword-only

        Returns
        -------
        ParetoFront

        Raises
        ------
        ValidationError
            ``weights`` or ``budgets`` not one per result.

        Examples
        --------
        >>> from types import SimpleNamespace as Sol
        >>> sols = [Sol(time=1.0, risk=3.0, energy=0.0, status="optimal"),
        ...         Sol(time=2.0, risk=3.0, energy=0.0, status="optimal"),   # dominated
        ...         Sol(time=0.5, risk=9.0, energy=0.0, status="failed")]    # never on it
        >>> front = ParetoFront.from_results(sols)
        >>> front.points == (sols[0],), len(front.all), front.weights
        (True, 3, (nan, nan, nan))
        """
        every = tuple(results)
        cols = []
        for name, vals in (("weights", weights), ("budgets", budgets)):
            col = (math.nan,) * len(every) if vals is None else tuple(float(v) for v in vals)
            if len(col) != len(every):
                raise ValidationError(name, f"must give one value per result ({len(every)})",
                                      list(col))
            cols.append(col)
        usable = [i for i, r in enumerate(every) if _usable(r)]
        idx = non_dominated([every[i].time for i in usable], [every[i].risk for i in usable])
        points = tuple(every[usable[i]] for i in idx)
        return cls(points, every, cols[0], cols[1], problem, {} if stats is None else stats)

    def knee(self) -> Any:
        """The point of best trade-off: the front point farthest from the chord of its ends.

        Method ("maximum distance to the chord"): time and risk are scaled to [0, 1] over the
        front (``(t - t_min) / (t_max - t_min)``, likewise risk; an axis with no spread stays
        0); the knee is the point at the largest perpendicular distance from the straight line
        between the fastest point and the safest one (the front's ends).  Ties go to the
        faster point; with one or two points on the front the knee is the fastest.

        Returns
        -------
        PlanResult
            A member of ``points``.  When the front is empty (every solve failed, see
            :class:`~riskopt.plan.PlanStatus`), the least-bad solution of ``all`` (least exact
            risk, then least time, finite values first), whose ``status`` says that it failed:
            like a failed solve, never ``None``.

        Raises
        ------
        ValidationError
            When the front holds no solution at all (``all`` is empty).

        Examples
        --------
        The hop's front (values of :func:`sweep`'s example): skirting the zone costs 3.5 %
        more time for 94 % less risk, avoiding it 1 % more again -- the knee is the skirt.

        >>> from types import SimpleNamespace as Sol         # anything with time, risk, energy
        >>> front = ParetoFront.from_results(
        ...     [Sol(time=t, risk=r, energy=e, status="optimal") for t, r, e in
        ...      [(2.02, 2.12, 27.1), (2.09, 0.12, 30.4), (2.11, 0.0, 30.7)]],
        ...     weights=[0.0, 0.1, 10.0], problem="hop")
        >>> knee = front.knee()
        >>> knee in front.points, knee.time, knee.risk
        (True, 2.09, 0.12)

        The middle point of an L-shaped front is the knee, whatever the units:

        >>> pts = (Sol(time=100.0, risk=9.0), Sol(time=101.0, risk=1.0),
        ...        Sol(time=130.0, risk=0.0))
        >>> ParetoFront(pts, pts, (0.0,) * 3, (math.nan,) * 3).knee() is pts[1]
        True
        """
        pts = self.points
        if not pts:
            return _least_bad(self.all)
        if len(pts) < 3:
            return pts[0]
        t = np.array([p.time for p in pts], dtype=float)
        r = np.array([p.risk for p in pts], dtype=float)
        tn = (t - t.min()) / max(t.max() - t.min(), 1e-300)
        rn = (r - r.min()) / max(r.max() - r.min(), 1e-300)
        a = np.array([tn[0], rn[0]])
        b = np.array([tn[-1], rn[-1]])
        d = b - a
        dist = np.abs(d[0] * (rn - a[1]) - d[1] * (tn - a[0])) / max(np.hypot(*d), 1e-300)
        return pts[int(np.argmax(dist))]

    def rows(self) -> list[dict[str, Any]]:
        """One mapping per solution of ``all``, in order: weight or budget, exact values,
        status, seed, and whether it is on the front and the knee.

        Returns
        -------
        list of dict
            Keys ``risk_weight``, ``risk_budget`` (NaN when not used), ``time`` (s), ``risk``
            (exact), ``energy`` (J), ``length`` (m), ``objective``, ``status``, ``seed``,
            ``on_front``, ``knee``.

        Examples
        --------
        >>> from types import SimpleNamespace as Sol         # anything with time, risk, energy
        >>> front = ParetoFront.from_results(
        ...     [Sol(time=t, risk=r, energy=e, status="optimal") for t, r, e in
        ...      [(2.02, 2.12, 27.1), (2.09, 0.12, 30.4), (2.11, 0.0, 30.7)]],
        ...     weights=[0.0, 0.1, 10.0], problem="hop")
        >>> rows = front.rows()
        >>> [(r["risk_weight"], r["status"], r["on_front"], r["knee"]) for r in rows]
        [(0.0, 'optimal', True, False), (0.1, 'optimal', True, True), (10.0, 'optimal', True, False)]
        >>> rows[0]["risk_budget"], rows[0]["length"]          # not used, not given: NaN
        (nan, nan)
        """
        front_ids = {id(p) for p in self.points}
        knee = self.knee() if self.points else None
        out = []
        for p, w, b in zip(self.all, self.weights, self.budgets):
            out.append({"risk_weight": w, "risk_budget": b, "time": float(p.time),
                        "risk": float(p.risk), "energy": float(p.energy),
                        "length": float(getattr(p, "length", math.nan)),
                        "objective": float(getattr(p, "objective", math.nan)),
                        "status": _status_name(p),
                        "seed": str(getattr(p, "seed", "")),
                        "on_front": id(p) in front_ids, "knee": p is knee})
        return out

    def to_csv(self, file: str | FsPath, *, overwrite: bool = True) -> FsPath:
        """Write every solution as CSV (atomically): one row of :meth:`rows` per solution.

        Parameters
        ----------
        file : str or Path
        overwrite : bool, keyword-only
            Replace an existing file (otherwise an existing file is an error).

        Returns
        -------
        Path
            The file written.

        Examples
        --------
        >>> from types import SimpleNamespace as Sol         # anything with time, risk, energy
        >>> front = ParetoFront.from_results(
        ...     [Sol(time=t, risk=r, energy=e, status="optimal") for t, r, e in
        ...      [(2.02, 2.12, 27.1), (2.09, 0.12, 30.4), (2.11, 0.0, 30.7)]],
        ...     weights=[0.0, 0.1, 10.0], problem="hop")
        >>> import csv, tempfile, pathlib
        >>> out = front.to_csv(pathlib.Path(tempfile.mkdtemp()) / "front.csv")
        >>> table = list(csv.DictReader(out.open()))
        >>> len(table), table[0]["risk_weight"], table[1]["knee"]
        (3, '0.0', 'True')
        """
        rows = self.rows()
        buf = io.StringIO()
        names = list(rows[0]) if rows else ["risk_weight", "risk_budget", "time", "risk"]
        w = csv.DictWriter(buf, fieldnames=names, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow(r)
        return atomic_write(file, buf.getvalue(), overwrite=overwrite)

    def to_json(self, file: str | FsPath, *, overwrite: bool = True) -> FsPath:
        """Write the front, every solution and the knee as JSON (atomically).

        The document holds ``problem``, ``riskopt_version``, ``units``, ``knee_method``,
        ``solutions`` (:meth:`rows`, NaN as ``null``) and ``stats``.

        Parameters
        ----------
        file : str or Path
        overwrite : bool, keyword-only

        Returns
        -------
        Path
            The file written.

        Examples
        --------
        >>> from types import SimpleNamespace as Sol         # anything with time, risk, energy
        >>> front = ParetoFront.from_results(
        ...     [Sol(time=t, risk=r, energy=e, status="optimal") for t, r, e in
        ...      [(2.02, 2.12, 27.1), (2.09, 0.12, 30.4), (2.11, 0.0, 30.7)]],
        ...     weights=[0.0, 0.1, 10.0], problem="hop")
        >>> import json, tempfile, pathlib
        >>> out = front.to_json(pathlib.Path(tempfile.mkdtemp()) / "front.json")
        >>> data = json.loads(out.read_text())
        >>> data["problem"], len(data["solutions"]), data["solutions"][0]["risk_budget"]
        ('hop', 3, None)
        """
        from . import __version__

        rows = self.rows()
        clean = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                  for k, v in r.items()} for r in rows]
        data = {"problem": self.problem, "riskopt_version": __version__,
                "units": {"time": "s", "risk": "exact exposure (each zone's profile)",
                          "energy": "J", "length": "m"},
                "knee_method": "maximum distance to the chord between the front's ends, on "
                               "time and risk scaled to [0, 1]",
                "solutions": clean, "stats": self.stats}
        return atomic_write(file, json.dumps(data, indent=2) + "\n", overwrite=overwrite)

    def plot(self):
        """:func:`riskopt.plot.plot_pareto` of this front: risk against time, coloured by
        energy, the knee marked (matplotlib is imported here).

        Returns
        -------
        matplotlib.figure.Figure

        Examples
        --------
        >>> from types import SimpleNamespace as Sol         # anything with time, risk, energy
        >>> front = ParetoFront.from_results(
        ...     [Sol(time=t, risk=r, energy=e, status="optimal") for t, r, e in
        ...      [(2.02, 2.12, 27.1), (2.09, 0.12, 30.4), (2.11, 0.0, 30.7)]],
        ...     weights=[0.0, 0.1, 10.0], problem="hop")
        >>> fig = front.plot()
        >>> fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()
        ('flight time, s', 'exact risk')
        """
        from .plot import plot_pareto

        return plot_pareto(self)


def _least_bad(results: Sequence) -> Any:
    """The least-bad of failed solutions: least exact risk, then time, finite values first."""
    if not results:
        raise ValidationError("front", "has no solution to choose a knee from (all is empty)")

    def key(r: Any) -> tuple:
        risk, t = float(r.risk), float(r.time)
        finite = math.isfinite(risk) and math.isfinite(t)
        return (not finite, risk if finite else math.inf, t if finite else math.inf)

    return min(results, key=key)


def default_risk_weights(problem: Any, n: int, *, span: float = 1e3) -> np.ndarray:
    """``n`` risk weights: 0, then log-spaced around the straight line's break-even weight.

    The break-even weight ``w0 = T0 / R0`` makes risk and time terms equal on the straight
    start-to-goal line flown at the vehicle's cruise speed (``T0`` its time, ``R0`` its exact
    linear exposure); the grid spans ``w0 / sqrt(span)`` to ``w0 sqrt(span)``.

    Examples
    --------
    >>> from riskopt import load_problem
    >>> w = default_risk_weights(load_problem("problems/paper-fig10-overlap.yaml"), 5)
    >>> len(w), float(w[0])
    (5, 0.0)
    """
    from .exposure import path_exposure
    from .geometry import Straight

    if n < 2:
        raise ValidationError("n", "must be >= 2", n)
    s, g = problem.endpoints()
    line = Straight(s, g)
    r0 = path_exposure(line, problem.zones).total
    speed = 5.0
    t0 = max(line.length, 1e-9) / speed
    w0 = t0 / r0 if r0 > 0 else 1.0
    return np.concatenate([[0.0], w0 * np.logspace(-0.5 * math.log10(span),
                                                   0.5 * math.log10(span), n - 1)])


def _make_planner(problem_data: dict, model: str, nodes: Any, planner_options: dict):
    from .plan import Planner
    from .problem import problem_from_dict

    prob = problem_from_dict(problem_data)
    return Planner(prob, model=model, nodes=nodes, **planner_options)


class _Pool:
    """Distinct local solutions seen so far, one per way round the zones (homotopy class).

    Warm starts from a single previous solution stay in its homotopy class, so a sweep that
    only followed the previous point would never leave the straight line's class as the risk
    weight grows.  Each new weight is therefore warm-started from every class in the pool (up
    to ``max_classes``, the best under the new weights first) and the best solution kept.
    """

    def __init__(self, max_classes: int):
        self.max_classes = max_classes
        self.items: dict[Any, Any] = {}

    def add(self, res: Any) -> None:
        for cand in getattr(res, "candidates", ()) or ():
            if getattr(cand, "stage", "") == "final" and cand.success \
                    and cand.trajectory is not None and cand.feasible is not False:
                self._put(cand.way_round, cand.trajectory, cand.objective)
        way = getattr(res, "way", getattr(res, "way_round", None))
        if way is not None and getattr(res, "trajectory", None) is not None:
            self._put(tuple(way), res, float(getattr(res, "objective", math.inf)))

    def _put(self, way: Any, start: Any, objective: float) -> None:
        key = tuple(way) if way is not None else ()
        self.items[key] = start

    def starts(self, weights: dict[str, float]) -> list[Any]:
        def score(item: Any) -> float:
            traj = getattr(item, "trajectory", item)
            return weights["time"] * traj.duration + weights["risk"] * float(
                getattr(item, "risk", 0.0) or 0.0)

        return sorted(self.items.values(), key=score)[: self.max_classes]


def _meets(res: Any, budget: float, planner: Any) -> bool:
    """Whether a solution's exact risk meets ``budget``: a solve of this budget says so in
    ``budget_met``; any other is held to the same tolerance, the planner's
    :meth:`~riskopt.plan.Planner.budget_excess`."""
    if not _usable(res):
        return False
    if getattr(res, "risk_budget", None) == budget and getattr(res, "budget_met", None) \
            is not None:
        return bool(res.budget_met)
    return planner.budget_excess(float(res.risk), budget) <= 0


def _best(results: list, budget: float | None, planner: Any = None) -> Any:
    """The best of several solves of one point: least objective (weights); for a budget
    (``planner`` judges whether it is met), the least objective among those meeting it (a
    converged NLP solution before a fallback at the same objective), else the least risk."""
    ok = [r for r in results if _usable(r)]
    if not ok:
        return results[0]
    if budget is None:
        return min(ok, key=lambda r: r.objective)
    met = [r for r in ok if _meets(r, budget, planner)]
    if met:
        return min(met, key=lambda r: (round(float(r.objective), 9), _is_fallback(r)))
    return min(ok, key=lambda r: r.risk)


def _status_name(res: Any) -> str:
    """A solution's status as its name (``"optimal"``; a PlanStatus or a plain string)."""
    st = getattr(res, "status", "")
    return str(getattr(st, "value", st))


def _is_fallback(res: Any) -> bool:
    return _status_name(res).lower() == "fallback"


def _budget_starts(known: Sequence, budget: float, max_classes: int, planner: Any) -> list:
    """Warm starts of a budget solve from the solutions already known.

    The fastest solution meeting the budget in each of the ``max_classes`` fastest homotopy
    classes (ways round the zones) that have one, then the solution nearest to the budget from
    above (least risk over it): the first start is feasible, so the budget solve is never
    slower than it; the last starts on the other side of the trade-off.
    """
    ok = [r for r in known if _usable(r) and getattr(r, "trajectory", None) is not None]
    starts: list = []
    classes: set = set()
    for r in sorted((r for r in ok if _meets(r, budget, planner)), key=lambda r: float(r.time)):
        way = tuple(getattr(r, "way_round", ()) or ())
        if way not in classes and len(classes) < max(1, max_classes):
            classes.add(way)
            starts.append(r)
    above = [r for r in ok if not _meets(r, budget, planner)]
    if above:
        starts.append(min(above, key=lambda r: (float(r.risk), float(r.time))))
    return starts


def _run(planner: Any, weights: list[float], budgets: list[float], per: Any, warm_start: bool,
         time_weight: float, energy_weight: float, max_classes: int,
         progress: Callable[[], None] | None = None, known: Sequence = ()) -> list:
    """Solve weights, then budgets, with one Planner (weights first, in their order).

    Weighted sums: the first and the last solve are cold (multi-start from every seed, which
    finds the homotopy classes that matter at both ends of the weight range); the others are
    warm-started from every class seen so far (see :class:`_Pool`).

    Budgets: each is warm-started from the known solutions that bracket it
    (:func:`_budget_starts` over ``known``, the weighted sums of this run and the budgets
    solved before it) and the best admissible result kept; a cold multi-start, with those
    solutions as extra seeds, runs when no warm solve meets the budget or when
    ``warm_start`` is False.
    """
    out = _run_weights(planner, weights, per, warm_start, time_weight, energy_weight,
                       max_classes, progress) if weights else []
    seen = list(known) + out
    wts = {"risk": 0.0, "time": time_weight, "energy": energy_weight}
    for b in budgets:
        starts = _budget_starts(seen, b, max_classes, planner)
        tries = []
        if warm_start:
            tries = [planner.solve(weights=wts, per=per, risk_budget=b, warm_start=s)
                     for s in starts]
        if not any(_meets(r, b, planner) and not _is_fallback(r) for r in tries):
            from .plan import SEED_NAMES

            seeds = list(SEED_NAMES) + [s.trajectory for s in starts]
            tries.append(planner.solve(weights=wts, per=per, risk_budget=b, seeds=seeds))
        res = _best(tries, b, planner)
        seen.append(res)
        out.append(res)
        if progress:
            progress()
    return out


def _run_weights(planner: Any, weights: list[float], per: Any, warm_start: bool,
                 time_weight: float, energy_weight: float, max_classes: int,
                 progress: Callable[[], None] | None = None) -> list:
    pool = _Pool(max_classes)
    out = []
    jobs = list(weights)
    cold = {0, len(jobs) - 1} if warm_start else set(range(len(jobs)))
    early: dict[int, Any] = {}
    if warm_start and len(jobs) > 1:      # the last job's cold solve first, to fill the pool
        w = jobs[-1]
        early[len(jobs) - 1] = planner.solve(
            weights={"risk": w, "time": time_weight, "energy": energy_weight}, per=per)
        pool.add(early[len(jobs) - 1])
    for j, w in enumerate(jobs):
        wts = {"risk": w, "time": time_weight, "energy": energy_weight}
        if j in early:
            res = early[j]
            if pool.items:
                tries = [res] + [planner.solve(weights=wts, per=per, warm_start=s)
                                 for s in pool.starts(wts)]
                res = _best(tries, None)
        elif j in cold or not pool.items:
            res = planner.solve(weights=wts, per=per)
        else:
            tries = [planner.solve(weights=wts, per=per, warm_start=s)
                     for s in pool.starts(wts)]
            res = _best(tries, None)
            for r in tries:
                pool.add(r)
        pool.add(res)
        out.append(res)
        if progress:
            progress()
    return out


def _shippable(res: Any, *, light: bool = False) -> Any:
    """A result to send between processes: without the CasADi warm-start data (it refers to
    one process's solver); ``light`` also drops the candidate list (the trajectory of every
    local solution), for results sent only as warm starts."""
    import dataclasses

    if dataclasses.is_dataclass(res) and hasattr(res, "_warm"):
        extra = {"candidates": ()} if light and hasattr(res, "candidates") else {}
        return dataclasses.replace(res, _warm=None, **extra)
    return res


def _solve_chunk(problem_data: dict, model: str, nodes: Any, weights: list[float],
                 budgets: list[float], per: Any, warm_start: bool, planner_options: dict,
                 time_weight: float, energy_weight: float, max_classes: int = 2,
                 known: Sequence = ()) -> list:
    """Solve a chunk of weights (then budgets) with its own Planner (an executor task)."""
    planner = _make_planner(problem_data, model, nodes, planner_options)
    out = _run(planner, weights, budgets, per, warm_start, time_weight, energy_weight,
               max_classes, known=known)
    return [_shippable(r) for r in out]


def _chunks(values: Sequence[float], k: int) -> list[list[float]]:
    k = max(1, min(k, len(values)))
    bounds = np.linspace(0, len(values), k + 1).round().astype(int)
    return [list(values[bounds[i]:bounds[i + 1]]) for i in range(k) if bounds[i + 1] > bounds[i]]


def _auto_budgets(results: list, n: int) -> list[float]:
    """Budgets in the largest risk gaps of the weighted-sum front."""
    if n <= 0 or len(results) < 2:
        return []
    t = [r.time for r in results]
    rk = [r.risk for r in results]
    idx = non_dominated(t, rk)
    risks = sorted({float(rk[i]) for i in idx}, reverse=True)
    if len(risks) < 2:
        return []
    gaps = sorted(((risks[i] - risks[i + 1], i) for i in range(len(risks) - 1)), reverse=True)
    out = []
    for _, i in gaps[:n]:
        out.append(0.5 * (risks[i] + risks[i + 1]))
    return sorted(out, reverse=True)


def sweep(problem: Any, *, n: int = 20, risk_weights: Sequence[float] | None = None,
          risk_budgets: Sequence[float] | str | None = "auto", n_budgets: int | None = None,
          model: str = "pointmass", nodes: int | None = None, per: Any = None,
          executor: Any = None, workers: int | None = None, warm_start: bool = True,
          progress: Callable[[int, int], None] | None = None, time_weight: float = 1.0,
          energy_weight: float = 0.0, planner_options: dict | None = None,
          max_classes: int = 2) -> ParetoFront:
    """Sweep risk against flight time and return the Pareto front.

    Parameters
    ----------
    problem : Problem
    n : int, keyword-only
        Number of weighted-sum solves (ignored when ``risk_weights`` is given).
    risk_weights : sequence of float, optional
        Default :func:`default_risk_weights`.
    risk_budgets : sequence of float, "auto" or None
        Epsilon-constraint solves (minimise time subject to exact risk <= budget), after the
        weighted sums: each is warm-started from the fastest known solution meeting its
        budget (one per way round the zones, up to ``max_classes``) and from the one nearest
        above it, so it is never slower than a weighted-sum point meeting the same budget; a
        cold multi-start (with those solutions as extra seeds) runs when no warm solve meets
        the budget, or always with ``warm_start=False``.  ``"auto"`` puts ``n_budgets``
        (default ``max(2, n // 4)``) budgets in the largest risk gaps of the weighted-sum
        front; ``None`` skips them.
    n_budgets : int, optional
        Number of automatic budgets.
    model : {"pointmass", "quadrotor"}
    nodes : int, optional
        Shooting nodes (the Planner's default otherwise).
    per : {"distance", "time"}, optional
        Default: the problem's objective.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
    workers : int, optional
        Make a process pool of this size (ignored when ``executor`` is given).
    warm_start : bool
        Warm-start each solve from the previous one in its chunk.
    progress : callable (done, total), optional
        Called after every solve (sequential) or every finished chunk (executor), budget
        solves included; ``total`` shrinks to the budgets actually used when ``"auto"``
        finds fewer risk gaps than ``n_budgets``.
    time_weight, energy_weight : float
        The other weights of the objective.
    planner_options : dict, optional
        Passed to :class:`~riskopt.plan.Planner`.
    max_classes : int
        Warm starts per point: one from each of the best ``max_classes`` homotopy classes
        (ways round the zones) found so far, so the sweep can leave a class as weights change.

    Returns
    -------
    ParetoFront
        Failed solves stay in ``all`` but never reach ``points``; every risk is the exact
        risk of its trajectory.

    Examples
    --------
    A 10 m hop past a zone 0.2 m off the straight line (a Crazyflie, point-mass model): three
    weighted sums and one risk budget.

    >>> from riskopt import CircleZone, Problem
    >>> hop = Problem("hop", [CircleZone([5, 0.2], 1.5)], start=[0, 0], goal=[10, 0],
    ...               altitude=5, vehicle="crazyflie")
    >>> front = sweep(hop, risk_weights=[0.0, 0.1, 10.0], risk_budgets=[1.0], nodes=12)
    >>> [(round(p.time, 2), round(p.risk, 2)) for p in front.points]   # s, exact risk
    [(2.02, 2.12), (2.04, 1.0), (2.09, 0.12), (2.11, 0.0)]
    >>> at_budget = front.all[-1]
    >>> front.budgets[-1], at_budget.status.value, bool(at_budget.risk <= 1.0)
    (1.0, 'optimal', True)

    The budget point (2.04 s at risk 1.0) lies between two weighted-sum points, where no
    weight of this grid lands.  ``workers=2`` (a process pool) or ``executor=client`` (Dask)
    run the same sweep in parallel.
    """
    import time as _time

    t_start = _time.perf_counter()
    if n_budgets is None:
        n_budgets = max(2, n // 4)
    weights = list(default_risk_weights(problem, n) if risk_weights is None else risk_weights)
    if not weights:
        raise ValidationError("risk_weights", "must not be empty", weights)
    if any((not math.isfinite(w)) or w < 0 for w in weights):
        raise ValidationError("risk_weights", "must be finite and >= 0", weights)
    weights = sorted(weights)
    if progress is not None and not callable(progress):
        raise RiskoptTypeError(f"progress must be a callable (done, total) -> None, or None; "
                               f"got {progress!r} ({type(progress).__name__})")
    data = problem.to_dict()
    opts = dict(planner_options or {})
    own_pool = None
    if executor is None and workers:
        from concurrent.futures import ProcessPoolExecutor

        own_pool = executor = ProcessPoolExecutor(max_workers=int(workers))
    try:
        results: list = []
        total = len(weights) + (n_budgets if risk_budgets == "auto" else
                                len(risk_budgets or []))
        done = 0

        def tick(k: int = 1) -> None:
            nonlocal done
            done += k
            if progress:
                progress(done, total)

        planner = None
        if executor is None:
            planner = _make_planner(data, model, nodes, opts)
            results = _run(planner, weights, [], per, warm_start, time_weight, energy_weight,
                           max_classes, tick)
        else:
            if not hasattr(executor, "submit"):
                raise RiskoptTypeError("executor must have a submit() method (a "
                                       "concurrent.futures.Executor or a dask Client), got "
                                       f"{type(executor).__name__}")
            k = _executor_width(executor)
            futures = [executor.submit(_solve_chunk, data, model, nodes, chunk, [], per,
                                       warm_start, opts, time_weight, energy_weight,
                                       max_classes)
                       for chunk in _chunks(weights, k)]
            for fut in futures:
                part = fut.result()
                results.extend(part)
                tick(len(part))
        if risk_budgets == "auto":
            budgets = _auto_budgets(results, n_budgets)
        else:
            budgets = [float(b) for b in (risk_budgets or [])]
            if any((not math.isfinite(b)) or b < 0 for b in budgets):
                raise ValidationError("risk_budgets", "must be finite and >= 0", budgets)
        if total != len(weights) + len(budgets):
            # fewer automatic budgets than asked for (a front with few risk gaps)
            total = len(weights) + len(budgets)
            if progress and not budgets:
                progress(done, total)
        budget_results: list = []
        if budgets:
            if executor is None:
                budget_results = _run(planner, [], budgets, per, warm_start, time_weight,
                                      energy_weight, max_classes, tick, known=results)
            else:
                known = [_shippable(r, light=True) for r in results]
                futures = [executor.submit(_solve_chunk, data, model, nodes, [], chunk, per,
                                           warm_start, opts, time_weight, energy_weight,
                                           max_classes, known)
                           for chunk in _chunks(budgets, _executor_width(executor))]
                for fut in futures:
                    part = fut.result()
                    budget_results.extend(part)
                    tick(len(part))
    finally:
        if own_pool is not None:
            own_pool.shutdown()
    every = results + budget_results
    w_all = tuple(float(w) for w in weights) + (math.nan,) * len(budget_results)
    b_all = (math.nan,) * len(results) + tuple(float(b) for b in budgets)
    stats = {"solves": len(every), "seconds": _time.perf_counter() - t_start,
             "executor": type(executor).__name__ if executor is not None else None}
    front = ParetoFront.from_results(every, weights=w_all, budgets=b_all, problem=problem.name,
                                     stats=stats)
    stats["front_points"] = len(front.points)
    return front


def _usable(res: Any) -> bool:
    return res is not None and _status_name(res).lower() != "failed" and \
        math.isfinite(float(res.risk)) and math.isfinite(float(res.time))


def _executor_width(executor: Any) -> int:
    for attr in ("_max_workers", "max_workers"):
        v = getattr(executor, attr, None)
        if isinstance(v, int) and v > 0:
            return v
    ncores = getattr(executor, "ncores", None)  # dask Client
    if callable(ncores):
        try:
            return max(1, len(ncores()))
        except Exception:
            pass
    return 2
