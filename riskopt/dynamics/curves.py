r"""Formulas of a trajectory's curves: polynomial input pieces, the cubic Hermite position
curve through the nodes, and the tilt of an attitude or of a thrust vector.

Examples
--------
>>> import numpy as np
>>> p = hermite(np.zeros(3), np.ones(3), np.ones(3), np.ones(3), 1.0, 0.5)   # p(t) = t
>>> p.tolist()
[0.5, 0.5, 0.5]
>>> round(float(thrust_tilt(np.array([[1.0, 0.0, 1.0]]))[0]) * 4 / np.pi, 12)
1.0
"""

from __future__ import annotations

import numpy as np

__all__ = ["horner", "hermite", "hermite_d1", "tilt", "thrust_tilt"]


def horner(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Evaluate pieces: coef (k+1, m, nu) highest power first, s (m,) -> (m, nu)."""
    out = coef[0].copy()
    for c in coef[1:]:
        out = out * s[:, None] + c
    return out


def hermite(p0, v0, p1, v1, h, tau):
    """Cubic Hermite point at ``tau`` in [0, 1] of a piece of duration ``h`` (ends p, v)."""
    t2, t3 = tau * tau, tau * tau * tau
    return ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + tau) * h * v0
            + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * h * v1)


def hermite_d1(p0, v0, p1, v1, h, tau):
    """Time derivative (velocity) of :func:`hermite` at ``tau``."""
    t2 = tau * tau
    return ((6 * t2 - 6 * tau) * p0 / h + (3 * t2 - 4 * tau + 1) * v0
            + (-6 * t2 + 6 * tau) * p1 / h + (3 * t2 - 2 * tau) * v1)


def tilt(q: np.ndarray) -> np.ndarray:
    """Angle between body z and world z, rad, for quaternions (m, 4) (normalised here)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    n2 = np.sum(q * q, axis=1)
    c = (w * w - x * x - y * y + z * z) / np.where(n2 > 0, n2, 1.0)
    return np.arccos(np.clip(c, -1.0, 1.0))


def thrust_tilt(f: np.ndarray) -> np.ndarray:
    """Angle between thrust vectors (m, 3) and world z, rad (0 for a zero vector)."""
    norm = np.linalg.norm(f, axis=1)
    c = f[:, 2] / np.where(norm > 0, norm, 1.0)
    return np.where(norm > 0, np.arccos(np.clip(c, -1.0, 1.0)), 0.0)
