r"""Trajectories of a vehicle model, their metrics, and independent feasibility verification.

A :class:`Trajectory` holds node times ``t (n,)``, states ``x (n, nx)`` and inputs ``u`` of a
model (:class:`~riskopt.dynamics.models.Quadrotor` or
:class:`~riskopt.dynamics.models.PointMass`), and says how the inputs run between the nodes:

- ``"zoh"`` (default, multiple shooting): ``u`` has shape ``(n - 1, nu)``; row ``i`` is held
  on ``[t_i, t_{i+1})`` (and at ``t_n``, the last row).
- ``"linear"`` (first-order hold): ``u`` has shape ``(n, nu)``, the values at the nodes,
  joined linearly.
- ``"cubic"``: ``u`` has shape ``(n, nu)``, joined by the not-a-knot cubic spline through
  them (scipy's ``CubicSpline``).  Trajectories from differential flatness use it: the spline
  reproduces the smooth flat inputs to ``O(h⁴)``, where a hold is only ``O(h²)`` accurate.

States between nodes (:meth:`Trajectory.sample`) are interpolated: positions by the cubic
Hermite curve through the node positions and velocities (``p' = v`` in both models), the
other states linearly, quaternions normalised after linear interpolation.

:func:`verify` re-integrates the model from ``x0`` with the trajectory's inputs (scipy
``solve_ivp``, DOP853, tight tolerances, one integration per interval so the integrator never
steps over a change of input), compares the states, and checks every limit.

Examples
--------
>>> from riskopt.dynamics import PointMass
>>> m = PointMass("rpg-quad")
>>> traj = simulate(m, m.hover_state([0, 0, 10]), [0.0, 1.0, 2.0],
...                 [[1.0, 0.0, 9.81], [-1.0, 0.0, 9.81]])
>>> traj.duration, traj.positions.shape
(2.0, (3, 3))
>>> report = traj.verify()
>>> report.ok, report.max_position_error < 1e-8
(True, True)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .._validation import Choice, nonnegative, positive
from ..errors import MetricError, RiskoptTypeError, UnknownNameError, ValidationError
from .models import Model, ModelKind, model_from_dict

__all__ = [
    "Interpolation",
    "PowerModel",
    "Trajectory",
    "Violation",
    "FeasibilityReport",
    "verify",
    "simulate",
]

logger = logging.getLogger(__name__)

_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)


class Interpolation(Choice):
    """How a trajectory's inputs run between nodes (see the module docstring)."""

    ZOH = "zoh"
    LINEAR = "linear"
    CUBIC = "cubic"


class PowerModel(Choice):
    """Power model for :meth:`Trajectory.battery`.

    ``momentum``: momentum theory (:mod:`riskopt.dynamics.energy`), as :meth:`Trajectory.energy`.
    ``swarmlab``: SwarmLab's rpm-power fit, rotor speeds from the vehicle's ``prop_constant``.
    """

    MOMENTUM = "momentum"
    SWARMLAB = "swarmlab"


def _ro(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def _array(value: Any, name: str, ndim: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RiskoptTypeError(f"{name} must be a numeric array, got {type(value).__name__}"
                               ) from exc
    if arr.ndim != ndim:
        raise ValidationError(name, f"must be a {ndim}-D array", f"shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        raise ValidationError(name, f"must be finite (first bad entry at index {bad})",
                              "NaN or inf")
    return arr


def _horner(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Evaluate pieces: coef (k+1, m, nu) highest power first, s (m,) -> (m, nu)."""
    out = coef[0].copy()
    for c in coef[1:]:
        out = out * s[:, None] + c
    return out


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A trajectory of a vehicle model: node times, states and inputs.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing node times, s (n >= 2).
    x : array_like, shape (n, nx)
        States at the nodes (SI units, order ``model.state_names``).
    u : array_like, shape (n - 1, nu) for ``"zoh"``, (n, nu) otherwise
        Inputs (order ``model.input_names``; N for the quadrotor, m/s² for the point mass).
    model : Quadrotor or PointMass
    interpolation : Interpolation or str, default ``"zoh"``
        ``"zoh"`` (row ``i`` held on ``[t_i, t_{i+1})``), ``"linear"`` or ``"cubic"`` (node
        values joined linearly or by a not-a-knot cubic spline).

    Examples
    --------
    >>> from riskopt.dynamics import Quadrotor
    >>> m = Quadrotor("crazyflie")
    >>> hover = Trajectory([0.0, 1.0], [m.hover_state(), m.hover_state()],
    ...                    [m.hover_input()], m)
    >>> hover.duration, hover.length, round(hover.energy(), 2)
    (1.0, 0.0, 8.6)
    >>> hover.verify().ok
    True
    >>> Trajectory([0.0, 1.0], [m.hover_state()] * 2, [m.hover_input()] * 2, m)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: u must have shape (1, 4) (one row per interval for 'zoh'), got 'shape (2, 4)'
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    model: Model
    interpolation: Interpolation = Interpolation.ZOH

    def __post_init__(self) -> None:
        if not isinstance(self.model, Model):
            raise RiskoptTypeError(f"model must be a Quadrotor or PointMass, got "
                                   f"{type(self.model).__name__}")
        interp = Interpolation.coerce(self.interpolation, "interpolation")
        t = _array(self.t, "t", 1)
        if len(t) < 2:
            raise ValidationError("t", "must hold at least 2 node times", t.tolist())
        dt = np.diff(t)
        if not np.all(dt > 0):
            i = int(np.argmin(dt))
            raise ValidationError("t", f"must be strictly increasing (t[{i}] = {t[i]} >= "
                                  f"t[{i + 1}] = {t[i + 1]})", t.tolist()[:6])
        n = len(t)
        m = self.model
        x = _array(self.x, "x", 2)
        if x.shape != (n, m.nx):
            raise ValidationError("x", f"must have shape ({n}, {m.nx}) (one row per node, "
                                  f"{m.nx} states of {type(m).__name__})", f"shape {x.shape}")
        u = _array(self.u, "u", 2)
        rows = n - 1 if interp is Interpolation.ZOH else n
        if u.shape != (rows, m.nu):
            what = "one row per interval" if interp is Interpolation.ZOH else "one row per node"
            raise ValidationError("u", f"must have shape ({rows}, {m.nu}) ({what} for "
                                  f"'{interp.value}')", f"shape {u.shape}")
        set_ = object.__setattr__
        set_(self, "t", _ro(t))
        set_(self, "x", _ro(x))
        set_(self, "u", _ro(u))
        set_(self, "interpolation", interp)

    def __repr__(self) -> str:
        return (f"Trajectory({self.model!r}, n={len(self.t)}, duration={self.duration:.6g} s, "
                f"interpolation='{self.interpolation.value}')")

    # -- basic quantities ------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of nodes."""
        return len(self.t)

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]``, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def positions(self) -> np.ndarray:
        """Node positions (n, 3), m (``x, y`` horizontal, ``z`` altitude)."""
        return self.x[:, 0:3]

    @property
    def velocities(self) -> np.ndarray:
        """Node velocities (n, 3), m/s."""
        return self.x[:, 3:6]

    @cached_property
    def _coef(self) -> np.ndarray:
        """Input pieces, (k + 1, n - 1, nu), highest power first in ``s = t - t_i``."""
        u, t = self.u, self.t
        if self.interpolation is Interpolation.ZOH:
            return _ro(u[None].copy())
        if self.interpolation is Interpolation.LINEAR:
            slope = np.diff(u, axis=0) / np.diff(t)[:, None]
            return _ro(np.stack([slope, u[:-1]]))
        from scipy.interpolate import CubicSpline

        return _ro(np.ascontiguousarray(CubicSpline(t, u, axis=0, bc_type="not-a-knot").c))

    def _interval(self, tq: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.t, tq, side="right") - 1, 0, len(self.t) - 2)

    def _times(self, times: Any, name: str = "t") -> tuple[np.ndarray, bool]:
        tq = np.asarray(times, dtype=float)
        scalar = tq.ndim == 0
        tq = np.atleast_1d(tq)
        if tq.ndim != 1 or not np.all(np.isfinite(tq)):
            raise ValidationError(name, "must be a finite time or a 1-D array of times, s",
                                  times)
        span = 1e-9 * max(1.0, abs(self.t[-1]))
        if np.any(tq < self.t[0] - span) or np.any(tq > self.t[-1] + span):
            raise ValidationError(name, f"must lie in [{self.t[0]}, {self.t[-1]}] s",
                                  float(tq[np.argmax((tq < self.t[0]) | (tq > self.t[-1]))]))
        return np.clip(tq, self.t[0], self.t[-1]), scalar

    def input_at(self, times: Any) -> np.ndarray:
        """Inputs at ``times`` under the interpolation rule: (m, nu), or (nu,) for a scalar.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> m = PointMass()
        >>> tr = Trajectory([0, 1, 2], [m.hover_state()] * 3, [[0, 0, 1], [0, 0, 3]], m)
        >>> tr.input_at([0.5, 1.0, 2.0])[:, 2].tolist()
        [1.0, 3.0, 3.0]
        >>> tr2 = Trajectory([0, 1, 2], tr.x, [[0, 0, 1], [0, 0, 3], [0, 0, 5]], m,
        ...                  interpolation="linear")
        >>> tr2.input_at(1.5).tolist()
        [0.0, 0.0, 4.0]
        """
        tq, scalar = self._times(times)
        i = self._interval(tq)
        out = _horner(self._coef[:, i, :], tq - self.t[i])
        return out[0] if scalar else out

    def sample(self, times: Any) -> np.ndarray:
        """States at ``times``: (m, nx), or (nx,) for a scalar (see the module docstring).

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> m = PointMass()
        >>> x = [[0, 0, 0, 1, 0, 0], [1, 0, 0, 1, 0, 0]]
        >>> tr = Trajectory([0.0, 1.0], x, [[0, 0, 9.81]], m)
        >>> tr.sample(0.25)[:4].tolist()
        [0.25, 0.0, 0.0, 1.0]
        """
        tq, scalar = self._times(times)
        out = self._sample(tq)
        return out[0] if scalar else out

    def _sample(self, tq: np.ndarray) -> np.ndarray:
        i = self._interval(tq)
        h = (self.t[i + 1] - self.t[i])[:, None]
        tau = ((tq - self.t[i])[:, None]) / h
        x0, x1 = self.x[i], self.x[i + 1]
        out = x0 + tau * (x1 - x0)
        out[:, 0:3] = _hermite(x0[:, 0:3], x0[:, 3:6], x1[:, 0:3], x1[:, 3:6], h, tau)
        if self.model.kind is ModelKind.QUADROTOR:
            q0, q1 = x0[:, 6:10], x1[:, 6:10]
            sign = np.where(np.sum(q0 * q1, axis=1) < 0, -1.0, 1.0)[:, None]
            q = q0 + tau * (sign * q1 - q0)
            norm = np.linalg.norm(q, axis=1, keepdims=True)
            out[:, 6:10] = np.where(norm > 0, q / np.where(norm > 0, norm, 1.0), q)
        return out

    def _hermite_derivs(self) -> tuple[np.ndarray, np.ndarray]:
        """p'' at both ends of each interval, (n-1, 3) each."""
        h = np.diff(self.t)[:, None]
        p0, v0, p1, v1 = self.x[:-1, 0:3], self.x[:-1, 3:6], self.x[1:, 0:3], self.x[1:, 3:6]
        a0 = (-6 * p0 - 4 * h * v0 + 6 * p1 - 2 * h * v1) / h ** 2
        a1 = (6 * p0 + 2 * h * v0 - 6 * p1 + 4 * h * v1) / h ** 2
        return a0, a1

    @cached_property
    def length(self) -> float:
        """Arc length of the position curve (cubic Hermite through the nodes), m.

        8-point Gauss-Legendre quadrature of the speed on each interval.
        """
        h = np.diff(self.t)
        p0, v0, p1, v1 = self.x[:-1, 0:3], self.x[:-1, 3:6], self.x[1:, 0:3], self.x[1:, 3:6]
        total = 0.0
        for xg, wg in zip(_GL8_X, _GL8_W, strict=True):
            tau = 0.5 * (xg + 1.0)
            d = _hermite_d1(p0, v0, p1, v1, h[:, None], tau)
            total += 0.5 * float(wg) * float(np.sum(h * np.linalg.norm(d, axis=1)))
        return float(total)

    # -- sampled metrics -------------------------------------------------------------------
    @property
    def max_speed(self) -> float:
        """Largest node speed ``|v|``, m/s (velocities are linear between nodes)."""
        return float(np.max(np.linalg.norm(self.velocities, axis=1)))

    @property
    def max_tilt(self) -> float:
        """Largest tilt, rad: of the body z axis (quadrotor, at the nodes) or of the thrust
        vector (point mass: at the input rows for ``zoh``, else at the nodes and 8 interior
        points per interval)."""
        if self.model.kind is ModelKind.QUADROTOR:
            return float(np.max(_tilt(self.x[:, 6:10])))
        _, f = self._input_samples()
        return float(np.max(_thrust_tilt(f)))

    @property
    def max_body_rate(self) -> float:
        """Largest ``|omega|`` (Euclidean norm) at the nodes, rad/s; NaN for the point mass
        (it has no attitude)."""
        if self.model.kind is not ModelKind.QUADROTOR:
            return math.nan
        return float(np.max(np.linalg.norm(self.x[:, 10:13], axis=1)))

    @property
    def thrust_range(self) -> tuple[float, float]:
        """``(min, max)`` rotor thrust, N (for the point mass: the per-rotor equivalent
        ``m |f| / 4``).

        Exact for the quadrotor under every interpolation rule (input rows, nodes, and the
        roots of the cubic pieces' derivatives); for the point mass under ``linear``/``cubic``
        the nodes and 8 interior points per interval are sampled."""
        _, u = self._input_samples()
        if self.model.kind is ModelKind.QUADROTOR:
            return float(u.min()), float(u.max())
        per_rotor = self.model.vehicle.mass * np.linalg.norm(u, axis=1) / 4.0
        return float(per_rotor.min()), float(per_rotor.max())

    def _input_samples(self, substeps: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """Times and inputs where input extrema can occur.

        ``zoh``: the rows (at ``t_i``).  ``linear``: the nodes (plus ``substeps`` interior
        points, for nonlinear functions of the input).  ``cubic``: also the roots of each
        component's derivative in each interval.
        """
        if self.interpolation is Interpolation.ZOH:
            return self.t[:-1].copy(), self.u.copy()
        t = self.t
        frac = np.linspace(0.0, 1.0, substeps + 2)[1:-1]
        extra = [(t[:-1, None] + frac[None, :] * np.diff(t)[:, None]).ravel()]
        if self.interpolation is Interpolation.CUBIC:
            c = self._coef
            h = np.diff(t)
            for j in range(c.shape[2]):
                a, b, cc = 3 * c[0, :, j], 2 * c[1, :, j], c[2, :, j]
                disc = b * b - 4 * a * cc
                ok = disc >= 0
                sq = np.sqrt(np.where(ok, disc, 0.0))
                with np.errstate(divide="ignore", invalid="ignore"):
                    for r in ((-b + sq) / (2 * a), (-b - sq) / (2 * a)):
                        good = ok & np.isfinite(r) & (r > 0) & (r < h)
                        extra.append(t[:-1][good] + r[good])
                    lin = ok & (a == 0) & (b != 0)
                    r = -cc / np.where(b != 0, b, 1.0)
                    good = lin & (r > 0) & (r < h)
                    extra.append(t[:-1][good] + r[good])
        ts = np.unique(np.concatenate([t] + extra))
        return ts, self.input_at(ts)

    # -- exposure ---------------------------------------------------------------------------
    def dense_positions(self, max_deviation: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
        """Times (m,) and positions (m, 3) whose polyline stays within ``max_deviation`` (m)
        of the position curve (cubic Hermite through the nodes) in x and y.

        Each interval is cut into ``ceil(h sqrt(M / (8 delta)))`` equal steps, ``M`` bounding
        ``|p''|`` on it (``p''`` is linear on a cubic piece: its larger end value); the node
        times are always included.  The bound also counts acceleration along the path (a
        straight flight that speeds up is refined too), which keeps the per-segment mean
        speeds of per-time exposure accurate.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> m = PointMass()
        >>> x = [[0, 0, 5, 0, 0, 0], [10, 0, 5, 0, 0, 0]]       # rest to rest: curved in time
        >>> times, pts = Trajectory([0.0, 4.0], x, [[0, 0, 9.81]], m).dense_positions(0.01)
        >>> len(times), pts[-1].tolist()
        (29, [10.0, 0.0, 5.0])
        """
        return self._dense_positions(positive(max_deviation, "max_deviation"))

    def _dense_positions(self, max_deviation: float) -> tuple[np.ndarray, np.ndarray]:
        a0, a1 = self._hermite_derivs()
        h = np.diff(self.t)
        bound = np.sqrt(np.sum(np.maximum(np.abs(a0[:, :2]), np.abs(a1[:, :2])) ** 2, axis=1))
        pieces = np.maximum(1, np.ceil(h * np.sqrt(bound / (8.0 * max_deviation)))).astype(int)
        total = int(pieces.sum())
        if total > 2_000_000:
            raise ValidationError("max_deviation", f"needs {total} samples; use a larger "
                                  "value (m)", max_deviation)
        times = np.concatenate([self.t[i] + h[i] * np.arange(k) / k
                                for i, k in enumerate(pieces)] + [self.t[-1:]])
        return times, self._sample(times)[:, 0:3]

    def exposure(self, zones: Any, metric: Any = "linear", per: Any = "distance", *,
                 max_deviation: float = 0.01):
        """Exposure of the ground track (x, y) to risky zones (vertical cylinders).

        The position curve (cubic Hermite through the node positions and velocities) is
        sampled so that the polyline through the samples stays within ``max_deviation`` of it
        (sub-steps of length ``h_j <= sqrt(8 delta / max|p''|)`` per interval), and the
        polyline's exposure is computed exactly (closed forms, :func:`riskopt.exposure.
        path_exposure`).  The polyline is shorter than the curve by at most
        ``dL = (8/3) sum delta_j² / l_j``; for the ``linear`` density (``w``-Lipschitz, at most
        ``w r``) the difference from the curve's exposure is at most ``sum_zones w (delta L +
        r dL)`` (L the path length), i.e. ``O(delta)``.  For ``uniform``/``chord`` densities
        each boundary crossing at angle ``alpha`` moves by at most ``delta / sin alpha``.

        Parameters
        ----------
        zones : ZoneSet or sequence of zones
        metric : str, default ``"linear"``
            ``linear``, ``chord``, ``quadratic``, ``profile`` or ``segment`` (see
            :mod:`riskopt.exposure`).
        per : {"distance", "time"}
            ``"time"`` integrates ``rho dt``: each polyline segment's distance integral is
            divided by its mean speed (segment length over its duration); segments with no
            horizontal motion (hover, vertical climb) add ``rho(p) dt`` at their midpoint.
        max_deviation : float, keyword-only
            ``delta``, m.

        Returns
        -------
        ExposureReport
            ``total`` and ``per_zone`` (k,); ``per_piece`` refers to the sampled polyline.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> from riskopt.zones import ZoneSet
        >>> m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
        >>> x = [[0, 0, 5, 2, 0, 0], [10, 0, 5, 2, 0, 0]]       # 2 m/s along y = 0
        >>> tr = Trajectory([0.0, 5.0], x, [[0, 0, 9.81]], m)
        >>> zs = ZoneSet.from_circles([[5, 0]], [1.0])
        >>> round(tr.exposure(zs).total, 9), round(tr.exposure(zs, per="time").total, 9)
        (1.0, 0.5)
        """
        from ..exposure import Metric, Per, path_exposure
        from ..zones import as_zoneset

        delta = positive(max_deviation, "max_deviation")
        zs = as_zoneset(zones)
        met = Metric.coerce(metric, "metric")
        pr = Per.coerce(per, "per")
        times, pts = self._dense_positions(delta)
        xy = pts[:, 0:2]
        if pr is Per.DISTANCE:
            return path_exposure(xy, zs, metric=met, per=pr)
        seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        dt = np.diff(times)
        still = seg <= 1e-12 * max(1.0, float(np.max(np.abs(xy))))
        speed = np.where(still, 1.0, seg / dt)
        report = path_exposure(xy, zs, metric=met, per=pr, speed=speed)
        if not np.any(still) or len(zs) == 0:
            return report
        if met is Metric.SEGMENT:
            raise MetricError("metric", "'segment' (an area) has no time integral while the "
                              "vehicle does not move horizontally; use 'linear' or 'chord'",
                              met.value)
        mid = 0.5 * (xy[:-1][still] + xy[1:][still])
        dose = np.array([_zone_density(z, met, mid) * dt[still] for z in zs])  # (k, m_still)
        per_piece = report.per_piece.copy()
        per_piece[still] += dose.sum(axis=0)
        per_zone = report.per_zone + dose.sum(axis=1)
        return type(report)(float(math.fsum(per_zone)), per_zone, per_piece, report.metric,
                            report.per)

    # -- power, energy, battery ------------------------------------------------------------
    def power(self, times: Any = None) -> np.ndarray:
        """Electrical power (momentum theory) at ``times`` (default: the node times), W.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> m = PointMass("crazyflie")
        >>> tr = Trajectory([0.0, 1.0], [m.hover_state()] * 2, [m.hover_input()], m)
        >>> tr.power().round(2).tolist()
        [8.6, 8.6]
        """
        tq = self.t if times is None else self._times(times)[0]
        return np.asarray(self.model.power(self.input_at(tq)), dtype=float)

    def energy(self) -> float:
        """Electrical energy of the flight, J (momentum theory, :mod:`riskopt.dynamics.energy`).

        Exact for ``zoh`` (constant power per interval); 8-point Gauss-Legendre per interval
        for ``linear``/``cubic``.

        Examples
        --------
        >>> from riskopt.dynamics import Quadrotor
        >>> m = Quadrotor("rpg-quad")
        >>> tr = Trajectory([0.0, 10.0], [m.hover_state()] * 2, [m.hover_input()], m)
        >>> round(tr.energy() / 3600, 4)      # Wh
        0.4094
        """
        h = np.diff(self.t)
        if self.interpolation is Interpolation.ZOH:
            return float(np.sum(np.asarray(self.model.power(self.u)) * h))
        total = 0.0
        for xg, wg in zip(_GL8_X, _GL8_W, strict=True):
            tq = self.t[:-1] + 0.5 * (xg + 1.0) * h
            total += 0.5 * float(wg) * float(np.sum(np.asarray(self.model.power(self.input_at(tq)))
                                                     * h))
        return float(total)

    def battery(self, *, dt: float = 0.01, power: PowerModel | str = "momentum",
                battery: Any = None):
        """Battery voltage, charge used and percentage along the flight (SwarmLab's model).

        Parameters
        ----------
        dt : float, keyword-only
            Step of the battery model, s (SwarmLab's 0.01 s); the last step is shorter.
        power : {"momentum", "swarmlab"}, keyword-only
            Electrical power from momentum theory (as :meth:`energy`), or from SwarmLab's
            rpm-power fit (needs the vehicle's ``prop_constant``); board power is added.
        battery : Battery or mapping, optional
            Default: the vehicle's.

        Returns
        -------
        BatteryState
            Arrays of shape (m,) on the grid ``t0, t0 + dt, ..., t_end``.

        Examples
        --------
        >>> from riskopt.dynamics import Quadrotor
        >>> m = Quadrotor("swarmlab-quad")
        >>> tr = Trajectory([0.0, 60.0], [m.hover_state()] * 2, [m.hover_input()], m)
        >>> s = tr.battery()
        >>> round(s.final_percent, 2), round(float(s.voltage[-1]), 3)
        (95.61, 12.487)
        >>> round(tr.battery(power="swarmlab").final_percent, 2)
        95.61
        """
        from .energy import Battery, battery_discharge, rotor_speed, swarmlab_motor_power
        from .vehicles import _battery_from_mapping

        step = positive(dt, "dt")
        pm = PowerModel.coerce(power, "power")
        veh = self.model.vehicle
        if battery is None:
            bat = veh.battery
        elif isinstance(battery, Battery):
            bat = battery
        elif isinstance(battery, Mapping):
            bat = _battery_from_mapping(battery)
        else:
            raise RiskoptTypeError(f"battery must be a Battery or a mapping, got "
                                   f"{type(battery).__name__}")
        k = max(1, int(math.ceil(self.duration / step - 1e-9)))
        grid = np.minimum(self.t[0] + step * np.arange(k + 1), self.t[-1])
        grid[-1] = self.t[-1]
        grid = np.unique(grid)
        mid = 0.5 * (grid[:-1] + grid[1:])
        u = self.input_at(mid)
        if pm is PowerModel.MOMENTUM:
            pw = np.asarray(self.model.power(u), dtype=float)
        else:
            if veh.prop_constant is None:
                raise ValidationError("power", f"'swarmlab' needs the vehicle's prop_constant "
                                      f"(vehicle {veh.name!r} has none); use 'momentum'",
                                      pm.value)
            if self.model.kind is ModelKind.QUADROTOR:
                thrusts = u
            else:
                thrusts = np.repeat(veh.mass * np.linalg.norm(u, axis=1, keepdims=True) / 4, 4,
                                    axis=1)
            rpm = rotor_speed(thrusts, veh.prop_constant) * 30.0 / math.pi
            pw = np.sum(swarmlab_motor_power(rpm), axis=1) + veh.board_power
        return battery_discharge(grid, pw, bat)

    # -- verification and serialisation ----------------------------------------------------
    def verify(self, **options: Any) -> FeasibilityReport:
        """:func:`verify` this trajectory (same keyword options).

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> m = PointMass()
        >>> Trajectory([0, 1], [m.hover_state()] * 2, [m.hover_input()], m).verify().ok
        True
        """
        return verify(self, **options)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping (lists of floats); :meth:`from_dict` inverts it exactly.

        Examples
        --------
        >>> import json
        >>> from riskopt.dynamics import PointMass
        >>> m = PointMass("crazyflie")
        >>> tr = Trajectory([0, 1], [m.hover_state()] * 2, [m.hover_input()], m)
        >>> back = Trajectory.from_dict(json.loads(json.dumps(tr.to_dict())))
        >>> bool(np.array_equal(back.x, tr.x)), back.model == tr.model
        (True, True)
        """
        return {
            "type": "riskopt.Trajectory",
            "version": 1,
            "model": self.model.to_dict(),
            "interpolation": self.interpolation.value,
            "state_names": list(self.model.state_names),
            "input_names": list(self.model.input_names),
            "t": self.t.tolist(),
            "x": self.x.tolist(),
            "u": self.u.tolist(),
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> Trajectory:
        """Rebuild a trajectory from :meth:`to_dict` output (validated)."""
        if not isinstance(data, Mapping):
            raise RiskoptTypeError(f"trajectory data must be a mapping, got "
                                   f"{type(data).__name__}")
        valid = ("type", "version", "model", "interpolation", "state_names", "input_names",
                 "t", "x", "u")
        for key in data:
            if key not in valid:
                raise UnknownNameError("trajectory key", key, valid)
        for key in ("model", "t", "x", "u"):
            if key not in data:
                raise ValidationError(f"trajectory.{key}", "is required")
        if data.get("version", 1) != 1:
            raise ValidationError("trajectory.version", "must be 1", data.get("version"))
        model = model_from_dict(data["model"])
        for key, names in (("state_names", model.state_names), ("input_names", model.input_names)):
            if key in data and tuple(data[key]) != names:
                raise ValidationError(f"trajectory.{key}", f"must be {list(names)} for "
                                      f"{type(model).__name__}", data[key])
        return cls(data["t"], data["x"], data["u"], model,
                   interpolation=data.get("interpolation", "zoh"))


def _zone_density(zone: Any, metric: Any, points: np.ndarray) -> np.ndarray:
    from ..exposure import Metric
    from ..zones import CircleZone

    if not isinstance(zone, CircleZone) or metric is Metric.PROFILE:
        return np.asarray(zone.density(points), dtype=float).reshape(len(points))
    d = np.hypot(points[:, 0] - zone.center[0], points[:, 1] - zone.center[1])
    r, w = zone.radius, zone.weight
    inside = d < r
    if metric is Metric.CHORD:
        val = np.full(len(d), w)
    elif metric is Metric.QUADRATIC:
        val = w * (r - d) * (r + d) / r
    else:
        val = w * (r - d)
    return np.where(inside, val, 0.0)


def _hermite(p0, v0, p1, v1, h, tau):
    t2, t3 = tau * tau, tau * tau * tau
    return ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + tau) * h * v0
            + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * h * v1)


def _hermite_d1(p0, v0, p1, v1, h, tau):
    t2 = tau * tau
    return ((6 * t2 - 6 * tau) * p0 / h + (3 * t2 - 4 * tau + 1) * v0
            + (-6 * t2 + 6 * tau) * p1 / h + (3 * t2 - 2 * tau) * v1)


def _tilt(q: np.ndarray) -> np.ndarray:
    """Angle between body z and world z, rad, for quaternions (m, 4) (normalised here)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    n2 = np.sum(q * q, axis=1)
    c = (w * w - x * x - y * y + z * z) / np.where(n2 > 0, n2, 1.0)
    return np.arccos(np.clip(c, -1.0, 1.0))


def _thrust_tilt(f: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(f, axis=1)
    c = f[:, 2] / np.where(norm > 0, norm, 1.0)
    return np.where(norm > 0, np.arccos(np.clip(c, -1.0, 1.0)), 0.0)


# ------------------------------------------------------------------------------ verification

@dataclass(frozen=True)
class Violation:
    """One violated limit (its worst instance).

    Attributes
    ----------
    limit : str
        What: ``"thrust[2].max"``, ``"body_rate_z"``, ``"tilt"``, ``"speed"``,
        ``"thrust_accel.min"``, ``"quaternion_norm"``, ``"terrain.x_max"``,
        ``"altitude.min"``, ``"dynamics.position"`` (stored and re-simulated states differ),
        ``"integration"``.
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
    """Result of :func:`verify`.

    Attributes
    ----------
    ok : bool
        No violation (``bool(report)`` is ``ok``).
    max_position_error : float
        Largest distance between stored and re-simulated node positions, m.
    violations : tuple of Violation
        Worst instance of each violated limit.
    state_errors : dict
        Largest error per state group (``position`` m, ``velocity`` m/s, ``attitude``
        (quaternion distance, up to sign), ``body_rate`` rad/s).
    simulated : ndarray, shape (n, nx)
        The re-simulated states at the nodes.
    tol : float
        The state tolerance used.
    reset : bool
        Whether each interval restarted from the stored state (shooting defects) rather than
        integrating once from ``x0``.

    Examples
    --------
    >>> r = FeasibilityReport(True, 0.0, (), {}, np.zeros((1, 6)), 1e-3, False)
    >>> print(r)
    feasible: max position error 0 m (open loop from x0, tolerance 0.001), no limit violated
    """

    ok: bool
    max_position_error: float
    violations: tuple
    state_errors: dict
    simulated: np.ndarray
    tol: float
    reset: bool

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        mode = "per interval from the stored states" if self.reset else "open loop from x0"
        head = (f"{'feasible' if self.ok else 'NOT feasible'}: max position error "
                f"{self.max_position_error:.3g} m ({mode}, tolerance {self.tol:g})")
        if not self.violations:
            return head + ", no limit violated"
        return head + "\n" + "\n".join(f"  - {v}" for v in self.violations)


def _piece_input(traj: Trajectory, i: int):
    c = traj._coef[:, i, :]
    if c.shape[0] == 1:
        const = c[0].copy()
        return lambda s: const
    t0 = traj.t[i]

    def u_of(s: float) -> np.ndarray:
        tau = s - t0
        out = c[0].copy()
        for row in c[1:]:
            out = out * tau + row
        return out

    return u_of


def _integrate(traj: Trajectory, x0: np.ndarray, *, reset: bool, rtol: float, atol: float,
               substeps: int, method: str = "DOP853"):
    """Integrate interval by interval.  Returns (nodes (n, nx), interior t, interior x, error)."""
    from scipy.integrate import solve_ivp

    model = traj.model
    rhs = model.numeric_rhs()
    t = traj.t
    n = len(t)
    nodes = np.full((n, model.nx), np.nan)
    nodes[0] = x0
    it: list[np.ndarray] = []
    ix: list[np.ndarray] = []
    frac = np.linspace(0.0, 1.0, substeps + 2)[1:]
    for i in range(n - 1):
        start = traj.x[i] if reset else nodes[i]
        u_of = _piece_input(traj, i)
        t_eval = t[i] + frac * (t[i + 1] - t[i])
        t_eval[-1] = t[i + 1]

        def fun(s: float, y: np.ndarray, u_of=u_of) -> np.ndarray:
            return rhs(y, u_of(s))

        sol = solve_ivp(fun, (t[i], t[i + 1]), start, method=method, t_eval=t_eval, rtol=rtol,
                        atol=atol)
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            return nodes, it, ix, (float(t[i]), sol.message)
        nodes[i + 1] = sol.y[:, -1]
        if substeps:
            it.append(sol.t[:-1])
            ix.append(sol.y[:, :-1].T)
    return nodes, it, ix, None


def simulate(model: Model, x0: Any, t: Any, u: Any, *, interpolation: Any = "zoh",
             rtol: float = 1e-10, atol: float = 1e-10) -> Trajectory:
    """Integrate a model from ``x0`` under inputs ``u`` and return the trajectory.

    Same integrator as :func:`verify` (scipy DOP853, one call per interval).

    Parameters
    ----------
    model : Quadrotor or PointMass
    x0 : array_like, shape (nx,)
    t : array_like, shape (n,)
        Node times, s.
    u : array_like, shape (n - 1, nu) (``zoh``) or (n, nu)
    interpolation : str, keyword-only
        See :class:`Trajectory`.
    rtol, atol : float, keyword-only

    Examples
    --------
    >>> from riskopt.dynamics import PointMass
    >>> m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
    >>> tr = simulate(m, np.zeros(6), [0.0, 1.0], [[0.0, 0.0, 0.0]])    # free fall
    >>> round(float(tr.x[-1, 2]), 9)
    -4.905
    """
    if not isinstance(model, Model):
        raise RiskoptTypeError(f"model must be a Quadrotor or PointMass, got "
                               f"{type(model).__name__}")
    x0a = _array(x0, "x0", 1)
    if x0a.shape != (model.nx,):
        raise ValidationError("x0", f"must have shape ({model.nx},)", f"shape {x0a.shape}")
    tt = _array(t, "t", 1)
    draft = Trajectory(tt, np.repeat(x0a[None], len(tt), axis=0), u, model,
                       interpolation=interpolation)
    nodes, _, _, err = _integrate(draft, x0a, reset=False, rtol=rtol, atol=atol, substeps=0)
    if err is not None:
        raise ValidationError("u", f"cannot be integrated past t = {err[0]} s ({err[1]})")
    return Trajectory(tt, nodes, draft.u, model, interpolation=draft.interpolation)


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
           reset: bool = False, rtol: float = 1e-10, atol: float = 1e-10,
           substeps: int = 4) -> FeasibilityReport:
    """Check a trajectory independently: re-simulate its inputs and check every limit.

    **Dynamics.**  The model is integrated from the stored ``x0`` (or, with ``reset=True``,
    from each stored ``x_i`` over its interval: the multiple-shooting defects, the right check
    for long trajectories of the open-loop unstable quadrotor, whose open-loop error grows like
    ``g t²`` times the attitude error) with the trajectory's inputs under its interpolation
    rule, by scipy's ``solve_ivp`` (DOP853, ``rtol``, ``atol``), one call per interval so the
    integrator never steps across an input change.  At every node the stored and simulated
    states are compared per group: position (m), velocity (m/s), attitude (quaternion
    distance, up to sign), body rate (rad/s); a group whose largest difference exceeds ``tol``
    is a ``dynamics.<group>`` violation.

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
    reset : bool, keyword-only
        Restart every interval from the stored state (see above).
    rtol, atol : float, keyword-only
        Integrator tolerances.
    substeps : int, keyword-only
        Interior samples per interval for the state and terrain checks.

    Returns
    -------
    FeasibilityReport

    Examples
    --------
    >>> from riskopt.dynamics import Quadrotor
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

    nodes, it, ix, err = _integrate(tr, tr.x[0], reset=bool(reset), rtol=rtol, atol=atol,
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
        check.upper("tilt", ts, _thrust_tilt(us), veh.max_tilt, "rad")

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
        check.upper("tilt", st_t, _tilt(st_x[:, 6:10]), veh.max_tilt, "rad")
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

    violations = tuple(check.found)
    report = FeasibilityReport(not violations, max_pos, violations, state_errors,
                               _ro(nodes), tol, bool(reset))
    logger.debug("verify: %s", report)
    return report

