"""The circular zone: the paper's model, which may also move, grow and have a band."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import profiles as _profiles
from .._validation import as_float, as_point, positive
from ..errors import ValidationError
from ._attrs import Profile, ZoneAttrs

__all__ = ["CircleZone"]


@dataclass(frozen=True, eq=False)
class CircleZone(ZoneAttrs):
    """A circular risky zone.

    Parameters
    ----------
    center : array_like, shape (2,), metres
        The source point ``p`` (at departure, ``t = 0``).
    radius : float, metres, > 0
        The sensitivity distance ``r`` (at departure).
    weight : float, > 0, default 1
        Multiplies the density.
    profile : Profile or str, default ``"linear"``
        ``"linear"``, ``"uniform"``, ``"quadratic"`` or ``"gaussian"`` (see :mod:`riskopt.zones`).
    sigma : float, metres, > 0, optional
        Width of a ``gaussian`` zone's plume (None: ``radius / 3``); only for that profile.
    velocity : array_like, shape (2,), m/s, keyword-only, default (0, 0)
        The centre drifts: ``center(t) = center + velocity * t``.
    growth : float, m/s, keyword-only, default 0
        The radius grows (or shrinks, < 0): ``radius(t) = radius + growth * t``; the zone
        vanishes at :attr:`vanish_time`.
    floor, ceiling, hard, active, identifier, name, restriction
        Keyword-only, see :class:`~riskopt.zones.ZoneAttrs`.

    Examples
    --------
    >>> z = CircleZone([0, 0], 2.0)
    >>> z.density([[0, 0], [1, 0], [2, 0]]).tolist()
    [2.0, 1.0, 0.0]
    >>> g = CircleZone([0, 0], 3.0, profile="gaussian")          # sigma = 1
    >>> g.density([[0, 0], [1, 0], [3, 0]]).round(6).tolist()
    [1.0, 0.606531, 0.0]
    >>> storm = CircleZone([0, 0], 100.0, velocity=(5, 0), growth=0.5, ceiling=9000)
    >>> storm.center_at(10).tolist(), float(storm.radius_at(10))
    ([50.0, 0.0], 105.0)
    >>> CircleZone([0, 0], -2.0)
    Traceback (most recent call last):
    ...
    riskopt.errors.ValidationError: radius must be > 0, got -2.0
    """

    center: np.ndarray
    radius: float
    weight: float = 1.0
    profile: Profile = Profile.LINEAR
    sigma: float | None = None
    velocity: np.ndarray = field(default=(0.0, 0.0), kw_only=True)  # type: ignore[assignment]
    growth: float = field(default=0.0, kw_only=True)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, "center"))
        object.__setattr__(self, "radius", positive(self.radius, "radius"))
        object.__setattr__(self, "weight", positive(self.weight, "weight"))
        object.__setattr__(self, "profile", Profile.coerce(self.profile, "profile"))
        if self.sigma is not None:
            object.__setattr__(self, "sigma", positive(self.sigma, "sigma"))
            if self.profile is not Profile.GAUSSIAN:
                raise ValidationError("sigma", "applies to the 'gaussian' profile only (this "
                                      f"zone is '{self.profile.value}')", self.sigma)
        vel = as_point(self.velocity, "velocity")
        vel.setflags(write=False)
        object.__setattr__(self, "velocity", vel)
        object.__setattr__(self, "growth", as_float(self.growth, "growth"))
        self._check_attrs()

    @property
    def risk_profile(self) -> _profiles.RiskProfile:
        """The :mod:`riskopt.profiles` object of this zone's profile."""
        return _profiles.get(self.profile.value)

    @property
    def profile_params(self) -> dict[str, Any]:
        """This zone's keyword arguments of the profile's methods (e.g. ``sigma``)."""
        return {name: getattr(self, name) for name in self.risk_profile.params}

    @property
    def moves(self) -> bool:
        """True when the zone drifts or grows."""
        return bool(self.velocity.any()) or self.growth != 0.0

    @property
    def is_static(self) -> bool:
        """True when the zone neither moves, grows nor has activity windows."""
        return not self.moves and self.active is None

    @property
    def vanish_time(self) -> float:
        """Time (s) at which a shrinking zone's radius reaches 0 (``inf`` if it never does)."""
        return self.radius / -self.growth if self.growth < 0 else math.inf

    def center_at(self, t: Any) -> np.ndarray:
        """Centre at times ``t`` (s): shape (...) -> (..., 2)."""
        t = np.asarray(t, dtype=float)
        return self.center + t[..., None] * self.velocity

    def radius_at(self, t: Any) -> np.ndarray:
        """Radius at times ``t`` (s), clipped at 0 once the zone has vanished."""
        return np.maximum(self.radius + self.growth * np.asarray(t, dtype=float), 0.0)

    def at(self, t: float) -> CircleZone | None:
        """The static zone as it is at time ``t`` (None when inactive or vanished then)."""
        if not bool(self.active_at(t)) or t >= self.vanish_time:
            return None
        return replace(self, center=self.center_at(t), radius=float(self.radius_at(t)),
                       velocity=(0.0, 0.0), growth=0.0, active=None)

    def density(self, points: Any) -> np.ndarray:
        """Risk density of the static disk at ``points`` (shape (n, 2) -> (n,); (2,) -> scalar).

        Ignores the band and the motion; :meth:`density_at` accounts for both."""
        p = np.asarray(points, dtype=float)
        d = np.hypot(p[..., 0] - self.center[0], p[..., 1] - self.center[1])
        out = np.asarray(self.risk_profile.density(d, self.radius, self.weight,
                                                   **self.profile_params))
        return out[()] if out.ndim == 0 else out

    def density_at(self, points: Any, t: Any = 0.0) -> np.ndarray:
        """Risk density at 3-D ``points`` (n, 3) — or planar (n, 2), ignoring the band — at
        times ``t`` (s, scalar or (n,)), accounting for the band, the motion and ``active``.

        Examples
        --------
        >>> z = CircleZone([0, 0], 2.0, velocity=(1, 0), ceiling=50)
        >>> z.density_at([[1, 0, 10], [1, 0, 60], [1, 0, 10]], t=[0, 0, 1]).tolist()
        [1.0, 0.0, 2.0]
        """
        p = np.asarray(points, dtype=float)
        t = np.broadcast_to(np.asarray(t, dtype=float), p.shape[:-1])
        c = self.center_at(t)
        r = self.radius_at(t)
        d = np.hypot(p[..., 0] - c[..., 0], p[..., 1] - c[..., 1])
        params = {}
        if self.profile is Profile.GAUSSIAN:       # an unset plume width follows the radius
            params["sigma"] = r / 3.0 if self.sigma is None else self.sigma
        safe_r = np.where(r > 0, r, 1.0)
        val = np.where(r > 0, self.risk_profile.density(d, safe_r, self.weight, **params), 0.0)
        ok = self.active_at(t)
        if p.shape[-1] == 3:
            ok = ok & self.in_band(p[..., 2])
        out = np.where(ok, val, 0.0)
        return out[()] if out.ndim == 0 else out

    def contains(self, points: Any) -> np.ndarray:
        """Whether points lie in the open (static, planar) disk."""
        p = np.asarray(points, dtype=float)
        return np.hypot(p[..., 0] - self.center[0], p[..., 1] - self.center[1]) < self.radius

    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the disk at departure."""
        cx, cy = self.center
        return (cx - self.radius, cy - self.radius, cx + self.radius, cy + self.radius)

    def inflated(self, clearance: float) -> CircleZone:
        """The same zone with ``radius + clearance`` (a gaussian plume keeps its width, so
        only its truncation moves out); band, motion and windows are kept."""
        gauss = self.profile is Profile.GAUSSIAN and self.sigma is None
        sigma = self.radius / 3.0 if gauss else self.sigma
        return replace(self, radius=self.radius + clearance, sigma=sigma)

    def to_dict(self) -> dict[str, Any]:
        """A plain mapping, as in problem files (optional fields only when set)."""
        out: dict[str, Any] = {"center": [float(v) for v in self.center],
                               "radius": self.radius, "weight": self.weight,
                               "profile": self.profile.value}
        if self.sigma is not None:
            out["sigma"] = self.sigma
        if self.velocity.any():
            out["velocity"] = [float(v) for v in self.velocity]
        if self.growth:
            out["growth"] = self.growth
        out.update(self._attr_dict())
        return out

    def _key(self) -> tuple:
        return (tuple(self.center), self.radius, self.weight, self.profile, self.sigma,
                tuple(self.velocity), self.growth) + self._attr_key()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, CircleZone) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        sigma = "" if self.sigma is None else f", sigma={self.sigma!r}"
        motion = ""
        if self.velocity.any():
            motion += f", velocity={self.velocity.tolist()}"
        if self.growth:
            motion += f", growth={self.growth!r}"
        return (f"CircleZone(center={self.center.tolist()}, radius={self.radius!r}, "
                f"weight={self.weight!r}, profile='{self.profile.value}'{sigma}{motion}"
                f"{self._attr_repr()})")
