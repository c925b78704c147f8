r"""Independent feasibility verification of a trajectory: :func:`verify`, its
:class:`FeasibilityReport` and :class:`Violation`.

The model is re-integrated under the trajectory's inputs by the integrator of
:mod:`riskopt.dynamics.simulate`, the states compared, and every limit of the vehicle checked.
This module also attaches :meth:`Trajectory.verify <riskopt.dynamics.trajectory.Trajectory>`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import nonnegative, positive
from ..errors import RiskoptTypeError, ValidationError
from ._trajectory import Trajectory, _ro
from .curves import thrust_tilt, tilt
from .hardzones import HardZoneCheck, hard_zone_check
from .model import ModelKind
from .simulate import _integrate

__all__ = ["Violation", "FeasibilityReport", "verify"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Violation:
    """One violated limit (its worst instance).

    Attributes
    ----------
    limit : str
        What: ``"thrust[2].max"``, ``"body_rate_z"``, ``"tilt"``, ``"speed"``,
        ``"thrust_accel.min"``, ``"quaternion_norm"``, ``"terrain.x_max"``,
        ``"altitude.min"``, ``"dynamics.position"`` (stored and re-simulated states differ),
        ``"integration"``, ``"hard_zone zones[3] 'ID'"`` (a hard zone entered: ``value`` is
        the depth into the zone plus margin, ``bound`` 0, ``time`` the first entry).
    time : float
        When the violation is worst, s.
    value : float
        The offending value there.
    bound : float
        The limit (or the tolerance, for ``dynamics.*`` and ``quaternion_norm``).
    amount : float
        By how much the bound is exceeded (> 0), in ``unit``.
    unit : str
    count : int
        Number of checked samples that violate it.

    Examples
    --------
    >>> print(Violation("thrust[2].max", 1.25, 7.5, 6.88, 0.62, "N", 3))
    thrust[2].max violated at t = 1.25 s: 7.5 N > 6.88 N (by 0.62 N; 3 samples)
    """

    limit: str
    time: float
    value: float
    bound: float
    amount: float
    unit: str = ""
    count: int = 1

    def __str__(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        op = ">" if self.value > self.bound else "<"
        samples = "sample" if self.count == 1 else "samples"
        what = ""
        if self.limit.startswith("dynamics."):
            what = (f" [{self.limit[9:]} differs from the re-simulation of the inputs by more "
                    "than the tolerance]")
        elif self.limit == "quaternion_norm":
            what = " [|q| must be 1 within the tolerance]"
        return (f"{self.limit} violated at t = {self.time:.6g} s: {self.value:.6g}{u} {op} "
                f"{self.bound:.6g}{u} (by {self.amount:.3g}{u}; {self.count} {samples}){what}")


@dataclass(frozen=True, eq=False)
class FeasibilityReport:
    """Result of :func:`verify`: is the plan flyable as planned, and how far it drifts open loop.

    Attributes
    ----------
    ok : bool
        The verdict (``bool(report)`` is ``ok``): no violation.  What it covers depends on the
        mode (see :func:`verify`): by default (and with ``reset=True``) the vehicle's limits and
        the per-interval consistency of the plan; with ``reset=False`` the limits and the
        agreement of one open-loop integration from ``x0`` with every stored node.
    max_position_error : float
        Largest distance between stored and re-simulated node positions in the checked mode,
        m: per interval (each interval re-integrated from its own stored state) unless
        ``reset=False``, open loop otherwise.
    violations : tuple of Violation
        Worst instance of each violated limit.
    state_errors : dict
        Largest error per state group in the checked mode (``position`` m, ``velocity`` m/s,
        ``attitude`` (quaternion distance, up to sign), ``body_rate`` rad/s).
    simulated : ndarray, shape (n, nx)
        The re-simulated states at the nodes (checked mode).
    tol : float
        The state tolerance used (SI units).
    reset : bool
        Whether the consistency check restarted each interval from the stored state (the
        default and ``reset=True``) rather than integrating once from ``x0`` (``reset=False``).
    open_loop_drift : float
        Largest distance between the stored node positions and ONE integration of the inputs
        from ``x0``, m: how far the plan flown blind (no feedback) ends up from itself.  A
        figure, not a failure in the default mode: the quadrotor is open-loop unstable, so any
        per-interval defect grows like ``g t²`` times the attitude error.  ``inf`` if the
        open-loop integration fails, ``nan`` when not computed (``reset=True``).
    open_loop_drift_time : float
        When the open-loop drift is largest (or the integration failed), s; ``nan`` when not
        computed.
    hard_zones : HardZoneCheck or None
        The exact check of the continuous trajectory against the hard zones plus margin
        (:func:`~riskopt.dynamics.hardzones.hard_zone_check`) when ``zones`` were given; a
        violation is also a ``hard_zone ...`` entry of ``violations`` (so ``ok`` is False).

    Examples
    --------
    >>> r = FeasibilityReport(True, 2e-10, (), {}, np.zeros((1, 6)), 1e-3, True, 0.0465, 32.5)
    >>> print(r)
    feasible: no vehicle limit violated; dynamics checked per interval (each re-integrated \
from the plan's own state), largest position defect 2e-10 m (tolerance 0.001). Open-loop drift \
(one integration from the start, no feedback; a figure, not a check): 0.0465 m at t = 32.5 s.
    >>> bool(r), r.open_loop_drift
    (True, 0.0465)
    """

    ok: bool
    max_position_error: float
    violations: tuple
    state_errors: dict
    simulated: np.ndarray
    tol: float
    reset: bool
    open_loop_drift: float = math.nan
    open_loop_drift_time: float = math.nan
    hard_zones: HardZoneCheck | None = None

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        verdict = "feasible" if self.ok else "NOT feasible"
        bad = [v for v in self.violations
               if not v.limit.startswith(("dynamics.", "integration", "hard_zone"))]
        limits = f"{len(bad)} vehicle limits violated" if bad else "no vehicle limit violated"
        if self.hard_zones is not None:
            n = len(self.hard_zones.hits)
            limits += (f"; {n} hard zone{'s' if n != 1 else ''} entered" if n else
                       f"; {self.hard_zones}")
        if self.reset:
            how = ("dynamics checked per interval (each re-integrated from the plan's own "
                   "state), largest position defect")
        else:
            how = "dynamics checked open loop (one integration from x0), largest position error"
        text = (f"{verdict}: {limits}; {how} {self.max_position_error:.3g} m (tolerance "
                f"{self.tol:g}).")
        if self.reset and not math.isnan(self.open_loop_drift):
            drift = ("the integration failed" if math.isinf(self.open_loop_drift) else
                     f"{self.open_loop_drift:.3g} m")
            text += (f" Open-loop drift (one integration from the start, no feedback; a figure,"
                     f" not a check): {drift} at t = {self.open_loop_drift_time:.6g} s.")
        if not self.violations:
            return text
        return text + "\n" + "\n".join(f"  - {v}" for v in self.violations)


class _Checker:
    def __init__(self, limit_tol: float):
        self.limit_tol = limit_tol
        self.found: list[Violation] = []

    def upper(self, limit: str, times: np.ndarray, values: np.ndarray, bound: float,
              unit: str, *, slack: float | None = None) -> None:
        self._check(limit, times, values - bound, values, bound, unit, slack)

    def lower(self, limit: str, times: np.ndarray, values: np.ndarray, bound: float,
              unit: str, *, slack: float | None = None) -> None:
        self._check(limit, times, bound - values, values, bound, unit, slack)

    def _check(self, limit, times, excess, values, bound, unit, slack) -> None:
        if len(excess) == 0:
            return
        allowed = self.limit_tol * max(1.0, abs(bound)) if slack is None else slack
        bad = excess > allowed
        if np.any(bad):
            k = int(np.argmax(excess))
            self.found.append(Violation(limit, float(times[k]), float(values[k]), float(bound),
                                        float(excess[k]), unit, int(np.count_nonzero(bad))))


def verify(trajectory: Trajectory, *, tol: float = 1e-3, limit_tol: float = 1e-6,
           quaternion_tol: float = 1e-6, terrain: Any = None, altitude: Any = None,
           reset: bool | None = None, rtol: float = 1e-10, atol: float = 1e-10,
           substeps: int = 4, zones: Any = None, margin: float = 0.0,
           time_offset: float = 0.0) -> FeasibilityReport:
    """Check a trajectory independently: is it flyable as planned?

    **What ``ok`` means** (three modes, chosen by ``reset``):

    - default (``reset=None``): the vehicle's limits hold and the plan is consistent *per
      interval*: each interval, re-integrated from the plan's own stored state ``x_i`` under
      its inputs, ends within ``tol`` of the stored ``x_{i+1}`` (the multiple-shooting
      defects).  This is what a planner certifies, and what a user means by "the plan obeys
      the dynamics and the limits".  The *open-loop drift* (one integration of the inputs from
      ``x0`` over the whole flight, no feedback) is measured too and reported as a named
      figure, :attr:`FeasibilityReport.open_loop_drift` (m, with its time), **not** as a
      failure: the quadrotor is open-loop unstable (an attitude error ``e`` grows the position
      error like ``g t² e``), so a 30 s plan drifts centimetres from sub-millimetre defects.
      The closed-loop figure a pilot cares about is :func:`~riskopt.dynamics.tracking.track`.
    - ``reset=True``: the same check and verdict, without the open-loop integration (the
      planners' fast check; ``open_loop_drift`` is ``nan``).
    - ``reset=False``: the strict open-loop check (riskopt < 0.9's default): ``ok`` also needs
      the single integration from ``x0`` to stay within ``tol`` of every stored node.  Right
      for short flights and for the (stable) point mass; ``open_loop_drift`` equals
      ``max_position_error``.

    **Dynamics.**  The integrator is scipy's ``solve_ivp`` (DOP853, ``rtol``, ``atol``), one
    call per interval so that it never steps across an input change, with the trajectory's
    inputs under its interpolation rule.  At every node the stored and simulated states are
    compared per group: position (m), velocity (m/s), attitude (quaternion distance, up to
    sign), body rate (rad/s); a group whose largest difference exceeds ``tol`` is a
    ``dynamics.<group>`` violation.

    **Limits** (from the vehicle), each reported once at its worst instance when exceeded by
    more than ``limit_tol * max(1, |bound|)``: rotor thrusts (quadrotor; exact extrema under
    every interpolation rule) or thrust magnitude and tilt (point mass; the input rows, or the
    nodes and 8 interior points per interval);
    body rates, tilt and speed at the stored nodes and, when the dynamics agree, also at
    ``substeps`` simulated points inside each interval; the quaternion norm (``||q| - 1| <=
    quaternion_tol``) at the nodes; and, when given, the terrain rectangle (x, y) and the
    altitude band (z), at the nodes and ``substeps`` Hermite samples per interval.

    Parameters
    ----------
    trajectory : Trajectory
    tol : float, keyword-only
        State tolerance, SI units (default 1e-3).
    limit_tol : float, keyword-only
        Relative slack on the limits.
    quaternion_tol : float, keyword-only
    terrain : Rectangle, optional
        Anything with ``x_min, x_max, y_min, y_max`` (m).
    altitude : (float, float), optional
        ``(min, max)`` altitude, m.
    reset : None or bool, keyword-only
        ``None`` (default): per-interval check plus the open-loop drift figure; ``True``:
        per-interval check only; ``False``: strict open-loop check (see above).
    rtol, atol : float, keyword-only
        Integrator tolerances.
    substeps : int, keyword-only
        Interior samples per interval for the state and terrain checks.
    zones : ZoneSet or sequence of zones, optional, keyword-only
        Check the whole continuous position curve (the legs, not only the nodes) against every
        *hard* zone plus ``margin`` (m), exactly, with bands, motion and active windows
        (``time_offset`` s added to the trajectory's times gives seconds from departure):
        :func:`~riskopt.dynamics.hardzones.hard_zone_check`.  The first entry of each
        violated zone is a ``hard_zone`` violation (zone, time, depth).

    Returns
    -------
    FeasibilityReport

    Examples
    --------
    >>> import numpy as np
    >>> from riskopt.dynamics import Quadrotor, simulate
    >>> m = Quadrotor("rpg-quad")
    >>> up = m.hover_input() * 1.1
    >>> tr = simulate(m, m.hover_state(), [0.0, 1.0, 2.0], [up, [7.0, 7.0, 7.0, 7.0]])
    >>> report = verify(tr)
    >>> report.ok
    False
    >>> print(report.violations[0])
    thrust[0].max violated at t = 1 s: 7 N > 6.87926 N (by 0.121 N; 1 sample)
    >>> verify(tr, altitude=(0.0, 5.0)).violations[-1].limit
    'altitude.max'

    The default verdict is per interval; the open-loop drift is a separate figure:

    >>> hov = simulate(m, m.hover_state(), [0.0, 1.0, 2.0], np.tile(m.hover_input(), (2, 1)))
    >>> x = hov.x.copy(); x[1:, 0] += 5e-4            # a 0.5 mm defect at node 1
    >>> r = verify(Trajectory(hov.t, x, hov.u, m))
    >>> r.ok, round(r.max_position_error, 6), round(r.open_loop_drift, 6), r.open_loop_drift_time
    (True, 0.0005, 0.0005, 1.0)
    >>> verify(Trajectory(hov.t, x, hov.u, m), tol=1e-4, reset=False).ok
    False

    Hard zones: the hover sits inside a no-fly zone's floor-to-ceiling band, not above it:

    >>> from riskopt.zones import CircleZone
    >>> print(verify(hov, zones=[CircleZone([0, 0], 1.0, hard=True, name="TFR")],
    ...              reset=True).violations[0])
    hard_zone zones[0] 'TFR' violated at t = 0 s: 1 m > 0 m (by 1 m; 1 sample)
    >>> verify(hov, zones=[CircleZone([0, 0], 1.0, hard=True, floor=5)], reset=True).ok
    True
    """
    if not isinstance(trajectory, Trajectory):
        raise RiskoptTypeError(f"trajectory must be a Trajectory, got "
                               f"{type(trajectory).__name__}")
    tol = positive(tol, "tol")
    limit_tol = nonnegative(limit_tol, "limit_tol")
    quaternion_tol = positive(quaternion_tol, "quaternion_tol")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 0:
        raise ValidationError("substeps", "must be an integer >= 0", substeps)
    tr = trajectory
    model = tr.model
    veh = model.vehicle
    quad = model.kind is ModelKind.QUADROTOR
    check = _Checker(limit_tol)

    per_interval = reset is None or bool(reset)
    nodes, it, ix, err = _integrate(tr, tr.x[0], reset=per_interval, rtol=rtol, atol=atol,
                                    substeps=int(substeps))
    groups: dict[str, tuple[slice, str]] = {"position": (slice(0, 3), "m"),
                                            "velocity": (slice(3, 6), "m/s")}
    if quad:
        groups["attitude"] = (slice(6, 10), "")
        groups["body_rate"] = (slice(10, 13), "rad/s")
    reached = np.all(np.isfinite(nodes), axis=1)
    state_errors: dict[str, float] = {}
    for name, (sl, unit) in groups.items():
        a, b = tr.x[reached, sl], nodes[reached, sl]
        e = np.linalg.norm(a - b, axis=1)
        if name == "attitude":
            e = np.minimum(e, np.linalg.norm(a + b, axis=1))
        state_errors[name] = float(np.max(e)) if len(e) else math.nan
        check.upper(f"dynamics.{name}", tr.t[reached], e, tol, unit, slack=0.0)
    if err is not None:
        check.found.append(Violation("integration", err[0], math.nan, math.nan, math.inf, "",
                                     1))
    max_pos = state_errors["position"]
    dynamics_ok = not any(v.limit.startswith(("dynamics.", "integration"))
                          for v in check.found)

    # inputs
    ts, us = tr._input_samples()
    if quad:
        for j in range(4):
            check.upper(f"thrust[{j}].max", ts, us[:, j], veh.thrust_max, "N")
            check.lower(f"thrust[{j}].min", ts, us[:, j], veh.thrust_min, "N")
    else:
        fmag = np.linalg.norm(us, axis=1)
        check.upper("thrust_accel.max", ts, fmag, veh.thrust_accel_max, "m/s²")
        check.lower("thrust_accel.min", ts, fmag, veh.thrust_accel_min, "m/s²")
        check.upper("tilt", ts, thrust_tilt(us), veh.max_tilt, "rad")

    # states: stored nodes, plus simulated interior points when the dynamics agree
    st_t, st_x = tr.t, tr.x
    if dynamics_ok and it:
        st_t = np.concatenate([st_t] + it)
        st_x = np.concatenate([st_x] + ix)
    check.upper("speed", st_t, np.linalg.norm(st_x[:, 3:6], axis=1), veh.max_speed, "m/s")
    if quad:
        check.upper("body_rate_x", st_t, np.abs(st_x[:, 10]), veh.max_body_rate_xy, "rad/s")
        check.upper("body_rate_y", st_t, np.abs(st_x[:, 11]), veh.max_body_rate_xy, "rad/s")
        check.upper("body_rate_z", st_t, np.abs(st_x[:, 12]), veh.max_body_rate_z, "rad/s")
        check.upper("tilt", st_t, tilt(st_x[:, 6:10]), veh.max_tilt, "rad")
        qn = np.linalg.norm(tr.x[:, 6:10], axis=1)
        k_bad = np.abs(qn - 1.0)
        if np.any(k_bad > quaternion_tol):
            k = int(np.argmax(k_bad))
            check.found.append(Violation("quaternion_norm", float(tr.t[k]), float(qn[k]), 1.0,
                                         float(k_bad[k]), "",
                                         int(np.count_nonzero(k_bad > quaternion_tol))))

    # terrain and altitude: nodes and Hermite samples
    if terrain is not None or altitude is not None:
        frac = np.linspace(0.0, 1.0, int(substeps) + 2)[1:-1]
        extra = (tr.t[:-1, None] + frac[None, :] * np.diff(tr.t)[:, None]).ravel()
        gt = np.concatenate([tr.t, extra])
        gp = np.concatenate([tr.positions, tr._sample(extra)[:, 0:3]]) if len(extra) else \
            tr.positions
        if terrain is not None:
            try:
                box = {k: float(getattr(terrain, k)) for k in ("x_min", "x_max", "y_min",
                                                               "y_max")}
            except AttributeError as exc:
                raise RiskoptTypeError(f"terrain must be a Rectangle (x_min, x_max, y_min, "
                                       f"y_max), got {terrain!r}") from exc
            check.lower("terrain.x_min", gt, gp[:, 0], box["x_min"], "m")
            check.upper("terrain.x_max", gt, gp[:, 0], box["x_max"], "m")
            check.lower("terrain.y_min", gt, gp[:, 1], box["y_min"], "m")
            check.upper("terrain.y_max", gt, gp[:, 1], box["y_max"], "m")
        if altitude is not None:
            try:
                lo, hi = (float(a) for a in altitude)
            except (TypeError, ValueError) as exc:
                raise ValidationError("altitude", "must be (min, max), m", altitude) from exc
            if not hi >= lo:
                raise ValidationError("altitude", "must be (min, max) with max >= min",
                                      altitude)
            check.lower("altitude.min", gt, gp[:, 2], lo, "m")
            check.upper("altitude.max", gt, gp[:, 2], hi, "m")

    hz = None
    if zones is not None:
        hz = hard_zone_check(tr, zones, margin=margin, time_offset=time_offset)
        for hit in hz.hits:
            check.found.append(Violation(f"hard_zone {hit.label}", hit.time, hit.depth, 0.0,
                                         hit.depth, "m", 1))

    if reset is None:
        drift, drift_t = _open_loop_drift(tr, rtol, atol)
    elif not per_interval:
        drift, drift_t = _drift_of(tr, nodes, err)
    else:
        drift, drift_t = math.nan, math.nan

    violations = tuple(check.found)
    report = FeasibilityReport(not violations, max_pos, violations, state_errors,
                               _ro(nodes), tol, per_interval, drift, drift_t, hz)
    logger.debug("verify: %s", report)
    return report


def _drift_of(tr: Trajectory, nodes: np.ndarray, err: Any) -> tuple[float, float]:
    """Largest stored-vs-open-loop node distance (m) and its time (s); inf where it failed."""
    if err is not None:
        return math.inf, float(err[0])
    e = np.linalg.norm(tr.x[:, 0:3] - nodes[:, 0:3], axis=1)
    k = int(np.argmax(e))
    return float(e[k]), float(tr.t[k])


def _open_loop_drift(tr: Trajectory, rtol: float, atol: float) -> tuple[float, float]:
    nodes, _, _, err = _integrate(tr, tr.x[0], reset=False, rtol=rtol, atol=atol, substeps=0)
    return _drift_of(tr, nodes, err)


def _trajectory_verify(self: Trajectory, **options: Any) -> FeasibilityReport:
    """:func:`verify` this trajectory (same keyword options).

    Attached to :class:`~riskopt.dynamics.trajectory.Trajectory` as ``Trajectory.verify``.

    Examples
    --------
    >>> from riskopt.dynamics import PointMass, Trajectory
    >>> m = PointMass()
    >>> Trajectory([0, 1], [m.hover_state()] * 2, [m.hover_input()], m).verify().ok
    True
    """
    return verify(self, **options)


Trajectory.verify = _trajectory_verify  # type: ignore[attr-defined]
