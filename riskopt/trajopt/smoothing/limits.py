"""Vehicle limits: the flat inputs' ratios to the limits, the QP polygons' fill, steady turns.

The time allocation (:mod:`~riskopt.trajopt.smoothing.allocation`,
:mod:`~riskopt.trajopt.smoothing.search`) is decided on these ratios: the flat inputs
(:func:`~riskopt.dynamics.flatness.flat_state`) sampled on every piece against the vehicle's
speed, thrust, tilt and body-rate limits with ``SmoothOptions.limit_margin``
(:func:`_limit_ratios`); the fill of the QP's own speed and acceleration polygons
(:func:`_polygon_ratios`); the steady level turns and the ramps from and to hover a vehicle can
fly at a share of its limits (:class:`_Turns`, :func:`_ramp_accel`); and how far a verify
violation exceeds its limit (:func:`_violation_ratio`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...dynamics.flatness import flat_state
from ...dynamics.models import Model, ModelKind
from .curve import _derivatives, _flat_derivs
from .options import DEGREE, SmoothOptions
from .rows import _accel_faces, _speed_faces


def _polygon_ratios(cps: np.ndarray, dur: np.ndarray, headings: np.ndarray,
                    v_bar: float | None, a_bar: float | None, opts: SmoothOptions
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Per piece (m,): the largest ratio of a speed (acceleration) control point's projection
    on a face normal of the QP's polygon to that face's distance (1 on the polygon; 0 without
    the bound)."""
    m = len(dur)
    out = []
    for r, bound, faces, rel in ((1, v_bar, _speed_faces(opts), True),
                                 (2, a_bar, _accel_faces(opts), False)):
        if bound is None:
            out.append(np.zeros(m))
            continue
        d = math.perm(DEGREE, r) * np.diff(cps, n=r, axis=1) / dur[:, None, None] ** r
        ang = (headings[:, None] if rel else np.zeros((m, 1))) + faces[None, :, 0]   # (m, F)
        proj = (np.cos(ang)[:, :, None] * d[:, None, :, 0] +
                np.sin(ang)[:, :, None] * d[:, None, :, 1])                            # (m, F, k)
        out.append(np.max(proj / (bound * faces[None, :, 1, None]), axis=(1, 2)))
    return out[0], out[1]


#: powers ``p`` of the time scaling of each limit ratio (``ratio ~ lambda^-p``) used to
#: stretch an offending piece (at most the true power: enough stretch)
_STRETCH_POWER = {"speed": 1.0, "thrust_max": 2.0, "thrust_min": 2.0, "tilt": 2.0,
                  "body_rate_xy": 2.0, "body_rate_z": 2.0}
#: ... and to compress a piece (at least the true power: not too much)
_COMPRESS_POWER = {"speed": 1.0, "thrust_max": 4.0, "thrust_min": 4.0, "tilt": 2.0,
                   "body_rate_xy": 3.0, "body_rate_z": 5.0}


def _velocity_polygon_ratio(v: np.ndarray, heading: float, opts: SmoothOptions) -> float:
    """Smallest v_bar for which the velocity ``v`` lies in the piece's velocity polygon, m/s."""
    out = 0.0
    for ang, cos_half in _speed_faces(opts):
        a = heading + ang
        out = max(out, (v[0] * math.cos(a) + v[1] * math.sin(a)) / cos_half)
    return out


def _flat_ratios(model: Model, flat: np.ndarray, yaw: float, opts: SmoothOptions
                 ) -> dict[str, np.ndarray]:
    """Ratio value / limit (with the 3 % margin) of each vehicle limit at each sample of the
    flat output ``flat`` (5, n, 3): ``speed``, ``thrust_max``, ``thrust_min``, ``tilt`` and, for
    the quadrotor, ``body_rate_xy``, ``body_rate_z`` ((n,) each, or (n, 4) for rotor thrusts)."""
    veh = model.vehicle
    mu = 1.0 - opts.limit_margin
    fs = flat_state(model, flat, yaw=yaw)
    ratios: dict[str, np.ndarray] = {}
    ratios["speed"] = np.linalg.norm(flat[1], axis=1) / (veh.max_speed * mu)
    if model.kind is ModelKind.QUADROTOR:
        th = fs.u
        hover = veh.hover_thrust
        ratios["thrust_max"] = np.max(th - hover, axis=1) / ((veh.thrust_max - hover) * mu)
        ratios["thrust_min"] = np.max(hover - th, axis=1) / ((hover - veh.thrust_min) * mu)
        tilt = np.arccos(np.clip(fs.rotation[:, 2, 2], -1.0, 1.0))
        ratios["body_rate_xy"] = np.max(np.abs(fs.body_rates[:, :2]), axis=1) / (
            veh.max_body_rate_xy * mu)
        ratios["body_rate_z"] = np.abs(fs.body_rates[:, 2]) / (veh.max_body_rate_z * mu)
    else:
        f = fs.u
        fmag = np.linalg.norm(f, axis=1)
        g = veh.gravity
        ratios["thrust_max"] = (fmag - g) / ((veh.thrust_accel_max - g) * mu)
        ratios["thrust_min"] = (g - fmag) / ((g - veh.thrust_accel_min) * mu)
        tilt = np.arctan2(np.hypot(f[:, 0], f[:, 1]), f[:, 2])
    max_tilt = veh.max_tilt * mu
    if max_tilt < math.pi / 2:
        ratios["tilt"] = np.tan(np.minimum(tilt, math.pi / 2 - 1e-9)) / math.tan(max_tilt)
    return ratios


def _limit_ratios(model: Model, cps: np.ndarray, dur: np.ndarray, altitude: float,
                  yaw: float, opts: SmoothOptions) -> tuple[np.ndarray, np.ndarray, dict[str, float],
                                       dict[str, np.ndarray]]:
    """Per piece: worst ratio value/limit (m,), stretch factor (m,); worst ratio per limit, and
    per limit and piece ((m,) each), on ``SmoothOptions.samples_per_piece`` samples per piece."""
    # at least opts.samples_per_piece per piece, and at most opts.sample_dt apart on the
    # longest one
    # (up to 4 times as many): a rotor thrust can dip between samples of a long final piece
    n_tau = int(np.clip(math.ceil(float(np.max(dur, initial=0.0)) / opts.sample_dt) + 1,
                        opts.samples_per_piece, 4 * opts.samples_per_piece))
    tau = np.linspace(0.0, 1.0, n_tau)
    m = len(dur)
    d = _derivatives(cps, dur, tau, 4)                          # (5, m, nt, 2)
    ratios = _flat_ratios(model, _flat_derivs(d.reshape(5, -1, 2), altitude), yaw, opts)
    worst = np.zeros(m)
    stretch = np.ones(m)
    summary = {}
    pieces = {}
    for name, r in ratios.items():
        per = np.max(r.reshape(m, len(tau)), axis=1)
        pieces[name] = per
        summary[name] = float(per.max())
        worst = np.maximum(worst, per)
        stretch = np.maximum(stretch, np.maximum(per, 1.0) ** (1.0 / _STRETCH_POWER[name]))
    return worst, stretch, summary, pieces


class _Turns:
    """Limit ratios of steady level turns: for each distinct radius of the grid (corner radii
    included; radii within 4 % together), the worst ratio over the vehicle limits other than
    the speed (:func:`_flat_ratios`) and eight directions of flight, on a grid of speeds up to
    ``v_top``."""

    def __init__(self, model: Model, radii: np.ndarray, v_top: float, altitude: float,
                 yaw: float, opts: SmoothOptions):
        self.fin = np.isfinite(radii) & (radii > 0)
        self.n = len(radii)
        self.speeds = v_top * np.geomspace(0.02, 1.0, 32)
        if not np.any(self.fin):
            self.worst = np.zeros((0, len(self.speeds)))
            self.inv = np.zeros(0, dtype=int)
            return
        # radii within 4 % share a row (the smaller radius: the lower speeds)
        key = np.floor(np.log(radii[self.fin]) / math.log(1.04))
        keys, self.inv = np.unique(key, return_inverse=True)
        rad = np.full(len(keys), np.inf)
        np.minimum.at(rad, self.inv, radii[self.fin])
        # (turning the other way mirrors the flight and gives the same ratios with yaw 0;
        # with another yaw the headings sample both)
        az = np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
        R, V, A = np.meshgrid(rad, self.speeds, az, indexing="ij")
        w = (V / R).ravel()                                      # turn rate, rad/s
        ca, sa = np.cos(A).ravel(), np.sin(A).ravel()
        R = R.ravel()
        flat = np.zeros((5, len(R), 3))
        flat[0, :, 0], flat[0, :, 1], flat[0, :, 2] = R * ca, R * sa, altitude
        for k in range(1, 5):
            # d^k/dt^k of R (cos, sin)(a + w t): R w^k times the unit vector turned by k pi/2
            ck, sk = math.cos(k * math.pi / 2), math.sin(k * math.pi / 2)
            flat[k, :, 0] = R * w ** k * (ca * ck - sa * sk)
            flat[k, :, 1] = R * w ** k * (sa * ck + ca * sk)
        ratios = _flat_ratios(model, flat, yaw, opts)
        ratios.pop("speed")             # the profile's cruise speed bounds it
        worst = np.max(np.stack([np.asarray(r, dtype=float) for r in ratios.values()]), axis=0)
        # the worst ratio at this speed or any slower one (so that the lookup is monotone)
        self.worst = np.maximum.accumulate(worst.reshape(len(rad), len(self.speeds), -1)
                                           .max(axis=2), axis=1)

    def caps(self, target: float) -> np.ndarray:
        """Per node (n,): the largest grid speed whose steady turn keeps every limit ratio at
        most ``target`` (inf on straights; the slowest grid speed if none does), m/s."""
        out = np.full(self.n, math.inf)
        if len(self.worst):
            k = np.sum(self.worst <= target, axis=1)           # monotone: a prefix
            out[self.fin] = self.speeds[np.maximum(k - 1, 0)][self.inv]
        return out


def _ramp_accel(model: Model, heading: float, v_top: float, a_top: float, altitude: float,
                yaw: float, target: float, braking: bool = False, *,
                opts: SmoothOptions) -> float:
    """The mean acceleration ``v_top / T`` of the fastest smooth ramp from hover to ``v_top``
    along ``heading`` (rad) -- the speed ``v_top h(t / T)`` with ``h`` the C⁴ smoothstep
    ``126τ⁵ - 420τ⁶ + 540τ⁷ - 315τ⁸ + 70τ⁹`` (or ``v_top (1 - h)`` with ``braking``, down to
    hover) -- whose flat inputs keep the limit ratios other than the speed within ``target``
    of the room cruising at ``v_top`` leaves (``r <= r_cruise + target (1 - r_cruise)``, on a
    grid of ramp times), at most ``a_top``.  The tilt must build up: with a
    constant yaw a quadrotor tilting towards a diagonal heading also turns about its thrust
    axis, so a vehicle with a slow yaw rate ramps slowly."""
    if v_top <= 0 or a_top <= 0:
        return a_top
    tau = np.linspace(0.0, 1.0, 25)
    hp = [np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])]
    for _ in range(3):
        hp.append(hp[-1].deriv())
    times = (v_top / a_top) * np.geomspace(1.0, 60.0, 40)       # ramp times, s
    T, TAU = np.meshgrid(times, tau, indexing="ij")
    T, TAU = T.ravel(), TAU.ravel()
    u = np.array([math.cos(heading), math.sin(heading)])
    sgn = -1.0 if braking else 1.0
    flat = np.zeros((5, len(T), 3))
    flat[0, :, 2] = altitude
    for k in range(1, 5):
        # the k-th derivative of the position is the (k-1)-th of the speed
        if k == 1:
            val = 1.0 - hp[0](TAU) if braking else hp[0](TAU)
        else:
            val = sgn * hp[k - 1](TAU)
        mag = v_top * val / T ** (k - 1)
        flat[k, :, :2] = mag[:, None] * u[None, :]
    ratios = _flat_ratios(model, flat, yaw, opts)
    ratios.pop("speed")
    worst = np.max(np.stack([np.asarray(r, dtype=float) for r in ratios.values()]), axis=0)
    worst = worst.reshape(len(times), len(tau))
    # of what cruising at v_top leaves (the drag's tilt, say), the share ``target``
    steady = float(worst[:, 0 if braking else -1].max())
    if steady >= 1.0:
        return a_top                   # cannot cruise that fast anyway: the limits will say
    worst = worst.max(axis=1)
    bad = np.flatnonzero(worst > steady + target * (1.0 - steady))
    if not len(bad):
        return a_top
    if bad[-1] + 1 >= len(times):
        return v_top / times[-1]
    return min(a_top, v_top / times[bad[-1] + 1])


def _violation_ratio(v: Any, veh: Any) -> float:
    """How far a :class:`~riskopt.trajectory.Violation` exceeds its limit, as a ratio of the
    room the limit leaves (rotor thrusts and the point mass's thrust measured from hover);
    1 for re-simulation errors and anything without a ratio."""
    name = v.limit
    value, bound = float(v.value), float(v.bound)
    if not (math.isfinite(value) and math.isfinite(bound)) or name.startswith(
            ("dynamics.", "integration", "quaternion")):
        return 1.0
    if name.startswith("thrust["):
        hover = veh.hover_thrust
    elif name.startswith("thrust_accel"):
        hover = veh.gravity
    else:
        hover = 0.0
    room, excess = abs(bound - hover), abs(value - hover)
    return excess / room if room > 0 else 1.0
