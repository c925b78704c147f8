"""The curve of Bézier control points: derivatives, deviation, objective, polynomial, trajectory.

Everything :func:`~riskopt.trajopt.smoothing.smooth` evaluates on a solution: derivatives in
local time (:func:`_derivatives`), the objective ``∫|p⁽ᵏ⁾|² dt`` per piece, the exact checks of
the QP's constraints on the control points, the distance from the path, and the
:class:`~riskopt.trajopt.bezier.PiecewisePolynomial` and flat
:class:`~riskopt.dynamics.trajectory.Trajectory` that are returned.
"""

from __future__ import annotations

import math

import numpy as np

from ...dynamics.flatness import flat_state, flat_trajectory
from ...dynamics.models import Model, ModelKind
from ...dynamics.trajectory import Trajectory
from ..bezier import PiecewisePolynomial, bernstein, cost_matrix, derivative_matrix, monomial_matrix
from .corridor import Corridor, _Prim
from .options import _NC, DEGREE, SmoothOptions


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


def _max_deviation(prims: list[_Prim], cps: np.ndarray, opts: SmoothOptions) -> float:
    """Largest distance from the curve to the path, m (exact, at the samples of ``opts``)."""
    tau = np.linspace(0.0, 1.0, opts.deviation_samples)
    pts = np.einsum("ti,mid->mtd", bernstein(DEGREE, tau), cps).reshape(-1, 2)
    dist = np.full(len(pts), np.inf)
    for pr in prims:
        dist = np.minimum(dist, pr.distance(pts))
    return float(dist.max())


def _polynomial(cps: np.ndarray, dur: np.ndarray, altitude: float, yaw: float
                ) -> PiecewisePolynomial:
    """The pieces in ascending powers of local time, dims ``x, y, z, yaw``."""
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
    """``∫|p⁽ᵏ⁾|² dt`` of the whole curve."""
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


def _trajectory(model: Model, poly: PiecewisePolynomial, cps: np.ndarray, dur: np.ndarray,
                altitude: float, yaw: float, spacing: float,
                per: dict[str, np.ndarray] | None = None, *,
                opts: SmoothOptions) -> Trajectory:
    """The flat trajectory of the pieces on their nodes; ``per``: their limit ratios
    (:func:`_limit_ratios`), for the body rates (else computed)."""
    # nodes per piece: at least opts.min_nodes, spacing <= node_spacing on average and, for the
    # quadrotor, at most opts.node_angle of rotation at the piece's largest body rate (the
    # re-simulated inputs' interpolation error grows with it); half uniform and half
    # Chebyshev-clustered towards the knots (where the thrust's second derivative jumps)
    ratios = per
    per = np.maximum(opts.min_nodes, np.ceil(dur / spacing).astype(int))
    if model.kind is ModelKind.QUADROTOR:
        veh = model.vehicle
        if ratios is not None and "body_rate_xy" in ratios:
            mu = 1.0 - opts.limit_margin
            rate = np.hypot(math.sqrt(2.0) * ratios["body_rate_xy"] * veh.max_body_rate_xy,
                            ratios["body_rate_z"] * veh.max_body_rate_z) * mu
        else:
            tau = np.linspace(0.0, 1.0, opts.samples_per_piece)
            d = _derivatives(cps, dur, tau, 4)
            fs = flat_state(model, _flat_derivs(d.reshape(5, -1, 2), altitude), yaw=yaw)
            rate = np.linalg.norm(fs.body_rates, axis=1).reshape(len(dur), -1).max(axis=1)
        per = np.maximum(per, np.ceil(dur * rate / opts.node_angle).astype(int))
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
