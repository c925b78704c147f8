r"""Integration of a model under a trajectory's inputs: :func:`simulate`, the integrator
:func:`~riskopt.dynamics.verify.verify` re-simulates with, and the plan's own states between
its nodes (each interval from its stored state) that :func:`~riskopt.dynamics.tracking.track`
flies as its reference.

scipy's ``solve_ivp`` (DOP853, tight tolerances) integrates one interval at a time, so the
integrator never steps over a change of input; the inputs follow the trajectory's
interpolation rule (its polynomial pieces).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import RiskoptTypeError, ValidationError
from ._trajectory import Trajectory
from ._trajectory import _array as as_array
from .model import Model

__all__ = ["simulate"]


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
    """Integrate interval by interval.  Returns (nodes (n, nx), interior t, interior x, error).

    ``error`` is None, or ``(time, message)`` where the integration failed.
    """
    from scipy.integrate import solve_ivp  # scipy.integrate costs ~0.5 s to import: on use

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


def _states_at(traj: Trajectory, times: np.ndarray, *, rtol: float = 1e-10,
               atol: float = 1e-10) -> np.ndarray:
    """The plan's states at sorted ``times`` (m,) -> (m, nx), each interval integrated from its
    own stored state ``x_i`` under its inputs (the motion ``verify`` checks per interval).

    A time on a node ``t_i`` (``i < n - 1``) gives the stored ``x_i``; the final time gives the
    end of the last interval's integration.

    Examples
    --------
    >>> from riskopt.dynamics import PointMass
    >>> m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
    >>> tr = simulate(m, np.zeros(6), [0.0, 1.0], [[0.0, 0.0, 0.0]])    # free fall
    >>> _states_at(tr, np.array([0.0, 0.5, 1.0]))[:, 2].round(9).tolist()
    [0.0, -1.22625, -4.905]
    """
    from scipy.integrate import solve_ivp  # on use, as in _integrate

    rhs = traj.model.numeric_rhs()
    t = traj.t
    out = np.empty((len(times), traj.model.nx))
    idx = traj._interval(times)
    for i in np.unique(idx):
        sel = np.nonzero(idx == i)[0]
        at_node = times[sel] <= t[i]
        out[sel[at_node]] = traj.x[i]
        later = sel[~at_node]
        if not len(later):
            continue
        u_of = _piece_input(traj, int(i))
        sol = solve_ivp(lambda s, y, u_of=u_of: rhs(y, u_of(s)), (t[i], times[later[-1]]),
                        traj.x[i], method="DOP853", t_eval=times[later], rtol=rtol, atol=atol)
        if sol.status != 0 or sol.y.shape[1] != len(later):
            raise ValidationError("trajectory", f"cannot be integrated past t = {t[i]} s "
                                  f"({sol.message})")
        out[later] = sol.y.T
    return out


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
    x0a = as_array(x0, "x0", 1)
    if x0a.shape != (model.nx,):
        raise ValidationError("x0", f"must have shape ({model.nx},)", f"shape {x0a.shape}")
    tt = as_array(t, "t", 1)
    draft = Trajectory(tt, np.repeat(x0a[None], len(tt), axis=0), u, model,
                       interpolation=interpolation)
    nodes, _, _, err = _integrate(draft, x0a, reset=False, rtol=rtol, atol=atol, substeps=0)
    if err is not None:
        raise ValidationError("u", f"cannot be integrated past t = {err[0]} s ({err[1]})")
    return Trajectory(tt, nodes, draft.u, model, interpolation=draft.interpolation)
