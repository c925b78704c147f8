r"""The common interface of the vehicle models (:class:`Model`), their kinds and constraints.

:class:`~riskopt.dynamics.quadrotor.Quadrotor` and :class:`~riskopt.dynamics.pointmass.PointMass`
derive from :class:`Model`; the conventions they share are in :mod:`riskopt.dynamics.models`.
CasADi is imported on first use, not when this module is imported.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._validation import Choice
from ..errors import MissingDependencyError, RiskoptTypeError, ValidationError
from . import energy
from .vehicles import Vehicle, vehicle

__all__ = ["Model", "ModelKind", "Constraint"]


class ModelKind(Choice):
    """The vehicle models riskopt knows."""

    QUADROTOR = "quadrotor"
    POINT_MASS = "point-mass"


@dataclass(frozen=True)
class Constraint:
    """A path constraint ``lower <= expr <= upper`` (``expr`` symbolic or numeric).

    Examples
    --------
    >>> c = Constraint("speed_squared", 4.0, 0.0, 25.0)
    >>> c.satisfied()
    True
    """

    name: str
    expr: Any
    lower: float
    upper: float

    def satisfied(self, tol: float = 0.0) -> bool:
        """Whether a numeric ``expr`` lies in ``[lower - tol, upper + tol]`` (all entries)."""
        value = np.asarray(self.expr, dtype=float)
        return bool(np.all((value >= self.lower - tol) & (value <= self.upper + tol)))


def _casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a dependency
        raise MissingDependencyError("casadi", "the vehicle models") from exc
    return casadi


class Model:
    """Common interface of :class:`Quadrotor` and :class:`PointMass` (not instantiated itself).

    Parameters
    ----------
    vehicle : Vehicle, str or Mapping, default ``"rpg-quad"``
        Anything :func:`~riskopt.dynamics.vehicles.vehicle` accepts.

    Examples
    --------
    >>> from riskopt.dynamics import PointMass, Quadrotor
    >>> m = PointMass("rpg-quad")
    >>> m == PointMass("rpg-quad"), m == Quadrotor("rpg-quad")
    (True, False)
    """

    kind: ClassVar[ModelKind]
    nx: ClassVar[int]
    nu: ClassVar[int]
    state_names: ClassVar[tuple[str, ...]]
    input_names: ClassVar[tuple[str, ...]]
    input_units: ClassVar[str]

    def __init__(self, vehicle: Vehicle | str | Mapping = "rpg-quad"):
        if type(self) is Model:
            raise RiskoptTypeError("Model is abstract: use Quadrotor or PointMass")
        self._vehicle = _as_vehicle(vehicle)

    @property
    def vehicle(self) -> Vehicle:
        """The :class:`~riskopt.dynamics.vehicles.Vehicle` whose parameters the model uses."""
        return self._vehicle

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.vehicle == self.vehicle  # type: ignore

    def __hash__(self) -> int:
        return hash((self.kind.value, self.vehicle))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.vehicle.name!r})"

    # -- the single symbolic definition ----------------------------------------------------
    def _expr(self, x: Any, u: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def f(self):
        """The continuous-time dynamics as a CasADi ``Function`` ``f(x, u) -> xdot``.

        Built once per (model, vehicle) from ``SX`` symbols and cached; call it with ``SX``,
        ``MX`` or numeric arguments, or embed it in an NLP.  Inputs and output are named
        ``x``, ``u`` and ``xdot``.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, Quadrotor
        >>> f = PointMass("rpg-quad").f
        >>> f.name(), f.size_in(0), f.size_in(1)
        ('point_mass_rpg_quad', (6, 1), (3, 1))
        """
        return _compiled(self)

    def dynamics_sx(self):
        """Fresh ``SX`` symbols and the dynamics expression, ``(x, u, xdot)``.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, Quadrotor
        >>> x, u, xdot = Quadrotor("crazyflie").dynamics_sx()
        >>> x.shape, u.shape, xdot.shape
        ((13, 1), (4, 1), (13, 1))
        """
        ca = _casadi()
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        return x, u, self._expr(x, u)

    def dynamics(self, x: Any, u: Any) -> Any:
        """``f(x, u)``: symbolic for CasADi arguments, an ndarray for numeric ones.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, Quadrotor
        >>> PointMass("rpg-quad").dynamics(np.zeros(6), [0, 0, 0]).tolist()
        [0.0, 0.0, 0.0, 0.0, 0.0, -9.81]
        """
        if energy._is_casadi(x) or energy._is_casadi(u):
            return self.f(x, u)
        return self.xdot(x, u)

    def xdot(self, x: Any, u: Any) -> np.ndarray:
        """Numeric ``f(x, u)`` for one state (nx,) or many (m, nx) with inputs (m, nu).

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, Quadrotor
        >>> m = PointMass("rpg-quad")
        >>> m.xdot(np.zeros((2, 6)), [[0, 0, 9.81], [1, 0, 9.81]])[:, 3:].tolist()
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
        """
        xa = np.asarray(x, dtype=float)
        ua = np.asarray(u, dtype=float)
        single = xa.ndim == 1
        xa2 = np.atleast_2d(xa)
        ua2 = np.atleast_2d(ua)
        if xa2.shape[1] != self.nx or ua2.shape[1] != self.nu or len(xa2) != len(ua2):
            raise ValidationError("x, u", f"must have shapes (nx={self.nx},) and "
                                  f"(nu={self.nu},), or (m, {self.nx}) and (m, {self.nu})",
                                  f"shapes {xa.shape} and {ua.shape}")
        out = np.asarray(self.f(xa2.T, ua2.T), dtype=float).T
        return out[0] if single else out

    def numeric_rhs(self) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """A fast numeric ``f(x, u) -> xdot`` for simulators (about 1 µs per call).

        It evaluates the compiled :attr:`f` through private buffers, so each returned callable
        must be used by one thread at a time (get one per thread).

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, Quadrotor
        >>> rhs = Quadrotor("rpg-quad").numeric_rhs()
        >>> m = Quadrotor("rpg-quad")
        >>> bool(np.allclose(rhs(m.hover_state(), m.hover_input()), 0.0))
        True
        """
        fn = self.f
        nx, nu = self.nx, self.nu
        try:
            buf, ev = fn.buffer()
        except AttributeError:  # pragma: no cover - very old casadi
            return lambda x, u: np.asarray(fn(x, u), dtype=float).ravel()
        xa, ua, out = np.zeros(nx), np.zeros(nu), np.zeros(nx)
        buf.set_arg(0, memoryview(xa))
        buf.set_arg(1, memoryview(ua))
        buf.set_res(0, memoryview(out))

        def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
            xa[:] = x
            ua[:] = u
            ev()
            return out.copy()

        rhs._keepalive = (buf, ev)  # type: ignore[attr-defined]
        return rhs

    def rk4(self, x: Any, u: Any, dt: Any, *, steps: int = 1) -> Any:
        """Classical Runge-Kutta steps of ``x' = f(x, u)`` over ``dt`` with ``u`` held.

        Symbolic (SX/MX) in, symbolic out (for multiple shooting); numeric in, ndarray out.

        Parameters
        ----------
        x : (nx,) array or CasADi column
        u : (nu,) array or CasADi column
        dt : float or CasADi scalar
            Total step, s.
        steps : int, keyword-only
            Number of RK4 sub-steps.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, Quadrotor
        >>> m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
        >>> x1 = m.rk4(np.zeros(6), [0, 0, 0], 1.0)     # free fall is exact under RK4
        >>> round(float(x1[2]), 6), round(float(x1[5]), 6)
        (-4.905, -9.81)
        """
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValidationError("steps", "must be an integer >= 1", steps)
        symbolic = any(energy._is_casadi(a) for a in (x, u, dt))
        if symbolic:
            f = self.f
        else:
            x = np.asarray(x, dtype=float)
            u = np.asarray(u, dtype=float)
            rhs = self.numeric_rhs()

            def f(xx: Any, uu: Any) -> np.ndarray:
                return rhs(xx, uu)
        h = dt / steps
        for _ in range(int(steps)):
            k1 = f(x, u)
            k2 = f(x + h / 2 * k1, u)
            k3 = f(x + h / 2 * k2, u)
            k4 = f(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    # -- equilibrium, limits ---------------------------------------------------------------
    def hover_state(self, position: Any = (0.0, 0.0, 0.0)) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def hover_input(self) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def path_constraints(self, x: Any, u: Any) -> tuple[Constraint, ...]:  # pragma: no cover
        raise NotImplementedError

    def power(self, u: Any, *, smoothing: float = energy.DEFAULT_SMOOTHING) -> Any:
        """Electrical power for inputs ``u`` (numpy (..., nu) or CasADi (nu, m)), W."""
        raise NotImplementedError  # pragma: no cover

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe ``{"kind": ..., "vehicle": {...}}``.

        Examples
        --------
        >>> from riskopt.dynamics import PointMass, model_from_dict
        >>> model_from_dict(PointMass("crazyflie").to_dict()) == PointMass("crazyflie")
        True
        """
        return {"kind": self.kind.value, "vehicle": self.vehicle.to_dict()}


def _as_vehicle(value: Any) -> Vehicle:
    return vehicle(value)


@functools.lru_cache(maxsize=64)
def _compiled(model: Model):
    ca = _casadi()
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    name = f"{model.kind.value}_{model.vehicle.name}".replace("-", "_").replace(" ", "_")
    name = "".join(c for c in name if c.isalnum() or c == "_")
    return ca.Function(name, [x, u], [model._expr(x, u)], ["x", "u"], ["xdot"])
