"""Exact conversion between riskopt's local frame and geographic coordinates (WGS84).

riskopt's local frame is East-North-Up (ENU) at an :class:`~riskopt.problem.Origin`: ``x`` east,
``y`` north, ``z`` up, in metres.  The conversion is the exact ellipsoidal local tangent plane
(ENU -> ECEF by the rotation at the origin, ECEF -> geodetic by fixed-point iteration on the
latitude to below 1e-12 rad), not a flat-earth approximation; the tests check it against PROJ's
``topocentric`` conversion to well below 1 cm at 10 km.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["WGS84_A", "WGS84_F", "geodetic_to_ecef", "ecef_to_geodetic", "enu_to_geodetic",
           "geodetic_to_enu"]

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)


def geodetic_to_ecef(lat: Any, lon: Any, alt: Any) -> np.ndarray:
    """Geodetic (degrees, degrees, metres above the ellipsoid) to ECEF, shape (..., 3), m.

    Examples
    --------
    >>> geodetic_to_ecef(0.0, 0.0, 0.0).tolist()
    [6378137.0, 0.0, 0.0]
    """
    phi = np.radians(np.asarray(lat, dtype=float))
    lam = np.radians(np.asarray(lon, dtype=float))
    h = np.asarray(alt, dtype=float)
    n = WGS84_A / np.sqrt(1.0 - _E2 * np.sin(phi) ** 2)
    return np.stack([(n + h) * np.cos(phi) * np.cos(lam), (n + h) * np.cos(phi) * np.sin(lam),
                     (n * (1.0 - _E2) + h) * np.sin(phi)], axis=-1)


def ecef_to_geodetic(xyz: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ECEF (..., 3) in metres to geodetic latitude, longitude (degrees) and height (m).

    Examples
    --------
    >>> lat, lon, h = ecef_to_geodetic(geodetic_to_ecef(45.0, -75.0, 100.0))
    >>> round(float(lat), 12), round(float(lon), 12), round(float(h), 6)
    (45.0, -75.0, 100.0)
    """
    p = np.asarray(xyz, dtype=float)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    lam = np.arctan2(y, x)
    rho = np.hypot(x, y)
    phi = np.arctan2(z, rho * (1.0 - _E2))
    for _ in range(20):
        n = WGS84_A / np.sqrt(1.0 - _E2 * np.sin(phi) ** 2)
        h = np.where(np.abs(np.cos(phi)) > 1e-9, rho / np.maximum(np.cos(phi), 1e-300) - n,
                     np.abs(z) - n * (1 - _E2))
        new = np.arctan2(z, rho * (1.0 - _E2 * n / (n + h)))
        done = np.all(np.abs(new - phi) < 1e-14)
        phi = new
        if done:
            break
    n = WGS84_A / np.sqrt(1.0 - _E2 * np.sin(phi) ** 2)
    # height from the well-conditioned formula valid at all latitudes
    h = rho * np.cos(phi) + z * np.sin(phi) - WGS84_A ** 2 / n
    return np.degrees(phi), np.degrees(lam), h


def _rotation(lat0: float, lon0: float) -> np.ndarray:
    phi, lam = math.radians(lat0), math.radians(lon0)
    sp, cp, sl, cl = math.sin(phi), math.cos(phi), math.sin(lam), math.cos(lam)
    return np.array([[-sl, cl, 0.0], [-sp * cl, -sp * sl, cp], [cp * cl, cp * sl, sp]])


def enu_to_geodetic(enu: Any, origin: Any) -> np.ndarray:
    """Local ENU points (..., 3) (or (..., 2) at z = 0) to (lat, lon, alt), shape (..., 3).

    Parameters
    ----------
    enu : array_like, metres
    origin : Origin or (lat, lon, alt)
        Degrees and metres (altitude above the ellipsoid, or above mean sea level if the
        caller's altitudes are AMSL; riskopt does not model the geoid).

    Examples
    --------
    >>> out = enu_to_geodetic([[0.0, 0.0, 0.0]], (45.0, -75.0, 70.0))
    >>> out.round(9).tolist()
    [[45.0, -75.0, 70.0]]
    """
    lat0, lon0, alt0 = _origin_tuple(origin)
    p = np.asarray(enu, dtype=float)
    if p.shape[-1] == 2:
        p = np.concatenate([p, np.zeros(p.shape[:-1] + (1,))], axis=-1)
    ecef = geodetic_to_ecef(lat0, lon0, alt0) + p @ _rotation(lat0, lon0)
    lat, lon, h = ecef_to_geodetic(ecef)
    return np.stack([lat, lon, h], axis=-1)


def geodetic_to_enu(lla: Any, origin: Any) -> np.ndarray:
    """(lat, lon, alt) points (..., 3) to local ENU metres (..., 3).

    Examples
    --------
    >>> o = (45.0, -75.0, 70.0)
    >>> back = geodetic_to_enu(enu_to_geodetic([[1000.0, -2000.0, 30.0]], o), o)
    >>> bool(np.allclose(back, [[1000.0, -2000.0, 30.0]], atol=1e-6))
    True
    """
    lat0, lon0, alt0 = _origin_tuple(origin)
    q = np.asarray(lla, dtype=float)
    ecef = geodetic_to_ecef(q[..., 0], q[..., 1], q[..., 2])
    return (ecef - geodetic_to_ecef(lat0, lon0, alt0)) @ _rotation(lat0, lon0).T


def _origin_tuple(origin: Any) -> tuple[float, float, float]:
    if hasattr(origin, "lat"):
        return float(origin.lat), float(origin.lon), float(getattr(origin, "alt", 0.0))
    vals = [float(v) for v in origin]
    if len(vals) == 2:
        vals.append(0.0)
    return vals[0], vals[1], vals[2]
