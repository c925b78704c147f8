"""Pareto fronts of exact risk against flight time: the non-dominated filter, the knee, files.

:class:`ParetoFront` is what :func:`riskopt.sweep` returns, and :meth:`ParetoFront.from_results`
makes one from any solutions (anything with ``time``, ``risk`` and ``energy``): the usable ones
(a status with a solution, finite risk and time) that no other dominates in (time, risk), sorted
by time (:func:`non_dominated`).  :meth:`ParetoFront.knee` picks the point of best trade-off (the
maximum distance to the chord between the front's ends); :meth:`~ParetoFront.rows`,
:meth:`~ParetoFront.to_csv`, :meth:`~ParetoFront.to_json` and :meth:`~ParetoFront.plot` report it.

Statuses are asked, not compared as strings: a :class:`riskopt.results.Status` answers
``has_solution`` and ``is_fallback`` itself; a plain string (a geometric strategy's ``"ok"``, a
hand-made result's ``"failed"``) is read through :func:`riskopt.results.status_name`.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ._io import atomic_write
from ._version import __version__
from .errors import ValidationError
from .results import NO_SOLUTION_NAMES, Status, status_name

__all__ = ["ParetoFront", "non_dominated", "plot_pareto"]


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
        """One mapping per solution of ``all``, in order: weight or budget, the model that
        produced it, exact values, status, seed, and whether it is on the front and the knee.

        Returns
        -------
        list of dict
            Keys ``risk_weight``, ``risk_budget`` (NaN when not used), ``model`` (the
            trajectory's :class:`~riskopt.dynamics.ModelKind` value, ``"quadrotor"`` or
            ``"point-mass"``; ``""`` for a solution without a trajectory), ``time`` (s), ``risk``
            (exact), ``energy`` (J), ``length`` (m), ``objective``, ``status``, ``seed``,
            ``on_front``, ``knee``, ``homotopy`` (how the solution passes the zones in its way:
            ``"round-left"``, ``"over"``, ``"wait"``, ...; :attr:`PlanResult.homotopy
            <riskopt.trajopt.ocp.result.PlanResult>`; ``""`` when not known).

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
        >>> rows[0]["model"]                                   # no trajectory, no model
        ''

        """
        front_ids = {id(p) for p in self.points}
        knee = self.knee() if self.points else None
        out = []
        for p, w, b in zip(self.all, self.weights, self.budgets):
            out.append({"risk_weight": w, "risk_budget": b, "model": _model_of(p),
                        "time": float(p.time),
                        "risk": float(p.risk), "energy": float(p.energy),
                        "length": float(getattr(p, "length", math.nan)),
                        "objective": float(getattr(p, "objective", math.nan)),
                        "status": status_name(_status_of(p)),
                        "seed": str(getattr(p, "seed", "")),
                        "on_front": id(p) in front_ids, "knee": p is knee,
                        "homotopy": str(getattr(p, "homotopy", "") or "")})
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

        The document holds ``problem``, ``riskopt_version``, ``models`` (the models of the
        solutions, e.g. ``["quadrotor"]``), ``units``, ``knee_method``, ``solutions``
        (:meth:`rows`, NaN as ``null``; each names its ``model``) and ``stats``.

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
        rows = self.rows()
        clean = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                  for k, v in r.items()} for r in rows]
        data = {"problem": self.problem, "riskopt_version": __version__,
                "models": sorted({r["model"] for r in rows if r["model"]}),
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



def _model_of(res: Any) -> str:
    """The model that produced a solution: its trajectory's model kind (``"quadrotor"``,
    ``"point-mass"``), ``""`` without one."""
    kind = getattr(getattr(getattr(res, "trajectory", None), "model", None), "kind", None)
    return str(getattr(kind, "value", kind or ""))


def _status_of(res: Any) -> Any:
    """A solution's status (None when it has none)."""
    return getattr(res, "status", None)


def _usable(res: Any) -> bool:
    """Whether a solution can be on a front: a status with a solution (a
    :class:`~riskopt.results.Status` says so; a plain string names no failure), and finite exact
    risk and time."""
    if res is None:
        return False
    st = _status_of(res)
    ok = st.has_solution if isinstance(st, Status) else \
        status_name(st).lower() not in NO_SOLUTION_NAMES
    return ok and math.isfinite(float(res.risk)) and math.isfinite(float(res.time))


def _is_fallback(res: Any) -> bool:
    """Whether a solution is a fallback (a solver's warm start or seed, returned as is)."""
    st = _status_of(res)
    return st.is_fallback if isinstance(st, Status) else status_name(st).lower() == "fallback"


def plot_pareto(front: Any, *, ax: Any = None):
    """Risk against flight time, coloured by energy, with the knee marked.

    Parameters
    ----------
    front : ParetoFront, or a sequence of results with ``risk``, ``time`` and ``energy``
        A front's ``knee()`` is marked when it has one.

    ax : matplotlib Axes, keyword-only, optional
        Draw into it instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as P
    >>> pts = [P(time=10, risk=5, energy=100), P(time=12, risk=2, energy=110),
    ...        P(time=20, risk=1, energy=160)]
    >>> ax = plot_pareto(pts).axes[0]
    >>> ax.get_xlabel(), ax.get_ylabel(), ax.collections[0].get_offsets().shape
    ('flight time, s', 'exact risk', (3, 2))
    """
    pts = list(getattr(front, "points", front))
    t = np.array([p.time for p in pts], dtype=float)
    r = np.array([p.risk for p in pts], dtype=float)
    e = np.array([p.energy for p in pts], dtype=float)
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6, 4.5), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    order = np.argsort(t)
    ax.plot(t[order], r[order], color="0.6", lw=1, zorder=1)
    sc = ax.scatter(t, r, c=e, cmap="viridis", zorder=2)
    fig.colorbar(sc, ax=ax, label="energy, J")
    knee = getattr(front, "knee", None)
    if callable(knee) and pts:
        k = knee()
        if k is not None:
            ax.scatter([k.time], [k.risk], s=160, facecolors="none", edgecolors="r", lw=2,
                       zorder=3, label="knee")
            ax.legend(fontsize="small")
    ax.set_xlabel("flight time, s")
    ax.set_ylabel("exact risk")
    ax.set_title("Pareto front: risk against time")
    return fig
