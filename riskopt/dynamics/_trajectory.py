r"""The :class:`Trajectory` class, :class:`Interpolation` and the helpers for trajectory arrays.

Its public home is :mod:`riskopt.dynamics.trajectory` (which also holds :func:`simulate` and
:func:`verify`); see there for the interpolation rules.

Examples
--------
>>> from riskopt.dynamics import PointMass
>>> m = PointMass("crazyflie")
>>> Trajectory([0.0, 2.0], [m.hover_state()] * 2, [m.hover_input()], m)
Trajectory(PointMass('crazyflie'), n=2, duration=2 s, interpolation='zoh')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .._validation import Choice, positive
from ..errors import RiskoptTypeError, UnknownNameError, ValidationError
from ..exposure import ExposureReport, Metric, Per
from ..zones import as_zoneset
from .curves import hermite, hermite_d1, horner, thrust_tilt, tilt
from .energy import BatteryState
from .exact_risk import RiskQuadratureOptions, RiskReport, cumulative_exposure, pieces_exposure
from .groundtrack import track_exposure
from .model import Model, ModelKind
from .models import model_from_dict
from .polypieces import hermite_pieces
from .power import PowerModel, battery_along

__all__ = ["Interpolation", "PowerModel", "Trajectory"]

_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)


class Interpolation(Choice):
    """How a trajectory's inputs run between nodes (see the module docstring)."""

    ZOH = "zoh"
    LINEAR = "linear"
    CUBIC = "cubic"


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

    Notes
    -----
    ``trajectory.verify(**options)`` is ``verify(trajectory, **options)``; the method is
    attached by :mod:`riskopt.dynamics.verify`, which sits above this module.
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
        from scipy.interpolate import CubicSpline  # ~0.8 s to import: loaded on use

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
        out = horner(self._coef[:, i, :], tq - self.t[i])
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
        out[:, 0:3] = hermite(x0[:, 0:3], x0[:, 3:6], x1[:, 0:3], x1[:, 3:6], h, tau)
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
            d = hermite_d1(p0, v0, p1, v1, h[:, None], tau)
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
            return float(np.max(tilt(self.x[:, 6:10])))
        _, f = self._input_samples()
        return float(np.max(thrust_tilt(f)))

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

    @cached_property
    def _position_pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """The position's cubic Hermite pieces (x, y, z) in ``u = (t - t_i) / h_i``."""
        coef, h = hermite_pieces(self.t, self.x[:, 0:3], self.x[:, 3:6])
        return _ro(coef), _ro(h)

    def exposure(self, zones: Any, metric: Any = "linear", per: Any = "distance", *,
                 max_deviation: float | None = None,
                 options: RiskQuadratureOptions | None = None) -> ExposureReport:
        """The exact risk of the flight to risky zones (vertical cylinders or prisms).

        Each zone's density is integrated along the actual position curve, the cubic Hermite
        pieces through the node positions and velocities, at the times they are flown (``t``
        is seconds from departure: moving, growing zones and activity windows count), within
        each zone's band, split at every boundary, band and window crossing and integrated by
        adaptive Gauss-Kronrod quadrature (:mod:`riskopt.dynamics.exact_risk`), with an error
        bound far below the printed digits (default target ``1e-12`` relative).  This is the
        risk that planners report (``PlanResult.risk``, sweep fronts, exports).

        Parameters
        ----------
        zones : ZoneSet or sequence of zones
        metric : str, default ``"linear"``
            ``linear``, ``chord``, ``quadratic`` (that density on every circle), ``profile``
            (each zone's own; what the planners report) or ``segment`` (see below).
        per : {"distance", "time"}
            ``∫ rho |p'| dt`` (3-D arc length; the paper's) or ``∫ rho dt`` (a dose).
        max_deviation : float, optional, keyword-only
            No longer sets the accuracy (accepted for compatibility, and checked to be > 0).
            It is used only by ``metric="segment"``: Lemma 1's area is defined for straight
            pieces, so that metric keeps summing it over the polyline within ``max_deviation``
            (default 0.01 m) of the curve (:meth:`dense_positions`,
            :func:`~riskopt.dynamics.groundtrack.track_exposure`).
        options : RiskQuadratureOptions, optional, keyword-only
            Tolerances of the quadrature.

        Returns
        -------
        RiskReport
            An :class:`~riskopt.exposure.ExposureReport` (``total``, ``per_zone`` (k,),
            ``per_piece`` per interval) with ``error_bound``; a plain ``ExposureReport`` of the
            polyline for ``segment``.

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
        >>> tr.exposure(zs).error_bound < 1e-12
        True
        """
        delta = 0.01 if max_deviation is None else positive(max_deviation, "max_deviation")
        zs = as_zoneset(zones)
        met = Metric.coerce(metric, "metric")
        pr = Per.coerce(per, "per")
        if met is Metric.SEGMENT:
            times, pts = self._dense_positions(delta)
            return track_exposure(times, pts, zs, met, pr)
        coef, h = self._position_pieces
        return pieces_exposure(coef, h, zs, met, pr, t0=float(self.t[0]), options=options)

    def cumulative_exposure(self, zones: Any, times: Any, metric: Any = "linear",
                            per: Any = "distance", *,
                            options: RiskQuadratureOptions | None = None
                            ) -> tuple[np.ndarray, RiskReport]:
        """The exact risk flown from ``t[0]`` up to each of ``times`` (as :meth:`exposure`).

        Returns
        -------
        cumulative : ndarray, shape (q,)
        report : RiskReport
            Of the pieces split at ``times``; its ``error_bound`` bounds every value's error.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass
        >>> from riskopt.zones import ZoneSet
        >>> m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
        >>> tr = Trajectory([0.0, 5.0], [[0, 0, 5, 2, 0, 0], [10, 0, 5, 2, 0, 0]],
        ...                 [[0, 0, 9.81]], m)
        >>> cum, _ = tr.cumulative_exposure(ZoneSet.from_circles([[5, 0]], [1.0]), [2.5, 5.0])
        >>> [round(float(c), 12) for c in cum]
        [0.5, 1.0]
        """
        tq, _ = self._times(times, "times")
        met = Metric.coerce(metric, "metric")
        coef, h = self._position_pieces
        return cumulative_exposure(coef, h, float(self.t[0]), as_zoneset(zones), tq, met,
                                   Per.coerce(per, "per"), options=options)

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
                battery: Any = None) -> BatteryState:
        """Battery voltage, charge used and percentage along the flight (SwarmLab's model).

        The inputs at the midpoints of the battery model's steps go to
        :func:`~riskopt.dynamics.power.battery_along`.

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
        step = positive(dt, "dt")
        k = max(1, int(math.ceil(self.duration / step - 1e-9)))
        grid = np.minimum(self.t[0] + step * np.arange(k + 1), self.t[-1])
        grid[-1] = self.t[-1]
        grid = np.unique(grid)
        u = self.input_at(0.5 * (grid[:-1] + grid[1:]))
        return battery_along(self.model, grid, u, power=power, battery=battery)

    # -- serialisation ---------------------------------------------------------------------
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
