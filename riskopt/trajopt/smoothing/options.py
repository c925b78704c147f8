"""The smoothing's fixed structure (degree, continuity) and its tuning knobs (:class:`SmoothOptions`).

The defaults are the values every test and benchmark of :func:`~riskopt.trajopt.smoothing.smooth`
was tuned with; the package docstring (:mod:`riskopt.trajopt.smoothing`) explains what each
stage does with them.

Examples
--------
>>> opts = SmoothOptions()
>>> opts.limit_margin, opts.samples_per_piece, opts.cruise
(0.03, 16, 0.94)
>>> SmoothOptions(samples_per_piece=32).samples_per_piece
32
>>> SmoothOptions(limit_margin=1.5)
Traceback (most recent call last):
...
riskopt.errors.ValidationError: limit_margin must be in [0, 1), got 1.5
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..._validation import as_float
from ...errors import ValidationError

__all__ = ["SmoothOptions", "DEGREE", "CONTINUITY", "DEFAULT_OPTIONS"]

DEGREE = 7
"""Degree of every Bézier piece (the Crazyflie firmware takes degree <= 7)."""
CONTINUITY = 5
"""Derivatives continuous at the joints: position to crackle (C⁵), so rotor thrusts are C¹."""
_BC_ORDER = 4            # derivatives fixed at the ends: position to snap
_NC = DEGREE + 1         # control points per piece

# fields that must be integers >= 1
_INTEGER_FIELDS = ("samples_per_piece", "deviation_samples", "min_pieces", "min_nodes",
                   "max_pieces", "acceleration_sides", "compress_window", "bordered_min",
                   "active_block", "active_changes", "compress_finishes", "trial_finish_steps",
                   "descent_memory", "descent_admm_iterations")
# fields that are ratios in [0, 1)
_FRACTION_FIELDS = ("limit_margin",)


@dataclass(frozen=True, kw_only=True)
class SmoothOptions:
    """Tuning constants of :func:`~riskopt.trajopt.smoothing.smooth` (keyword-only, frozen).

    Every field has the default the smoothing was tuned and tested with; change one only to
    study its effect (the results of :func:`smooth` change with them).  Ratios are
    dimensionless; "of the speed bound" means a fraction of ``v_max``.

    Attributes
    ----------
    arc_fill : float
        A sub-arc keeps at least ``(1 - arc_fill) corridor`` of room at its ends (its sweep is
        bounded by it), and a chord rectangle may deviate from the path by at most
        ``arc_fill corridor``; default 0.5.
    max_sub_sweep : float
        Largest sweep of one sub-arc's polygon, rad; default ``pi / 2``.
    limit_margin : float
        The flat inputs are kept this fraction inside the vehicle limits (and the default speed
        bound is ``(1 - limit_margin) max_speed``); default 0.03.
    samples_per_piece : int
        Samples per piece of the flat inputs checked against the limits, at least; default 16.
    sample_dt : float
        Largest spacing of those samples on the longest piece, s (up to 4 times
        ``samples_per_piece``); default 0.05.
    deviation_samples : int
        Samples per piece of :attr:`SmoothResult.max_deviation`; default 32.
    min_pieces : int
        Bézier pieces at least; default 4.
    min_nodes : int
        Trajectory nodes per piece, at least; default 16.
    node_angle : float
        Largest rotation between trajectory nodes at the piece's largest body rate, rad;
        default 0.02.
    max_pieces : int
        Bézier pieces at most (more raises :class:`~riskopt.errors.ValidationError`: use a
        wider corridor); default 600.
    speed_vertices : tuple of float
        Vertices of the speed polygon on the unit circle, degrees from the piece's heading;
        default ``(-150, -90, -45, -12, 12, 45, 90, 150)``.
    acceleration_sides : int
        Sides of the regular acceleration polygon; default 8.
    dv_piece : float
        A ramp piece changes the nominal profile's speed by at most this fraction of the
        cruise speed; default 0.25.
    cruise_share : float
        ... counted when the profile cruises at least this share of the flight time;
        default 0.3.
    grade : float
        No piece lasts more than this many times a neighbour; default 2.5.
    floor : float
        No piece lasts less than this fraction of the target piece duration; default 0.1.
    ramp_max : float
        Largest mean speed of an end piece in hover, fraction of the speed bound (3/7 of the
        polygon's); default 0.4.
    cruise : float
        Nominal cruise speed, fraction of the speed bound; default 0.94.
    s_start : float
        The nominal profile accelerates and turns at this fraction of the vehicle's limits;
        default 0.5.
    ramp_target : float
        ... and ramps from and to hover at this share of the room cruising leaves; default
        0.85.
    compress_target : float
        Compression aims at this limit ratio; default 0.97.
    compress_target_qp : float
        ... and at this fill of the QP's speed and acceleration polygons; default 0.99.
    max_compress : float
        Smallest time factor of a piece in one compression step; default 0.7.
    compress_window : int
        Pieces on each side whose limit ratios bound a piece's compression; default 2.
    step_slope : float
        A piece is compressed at most this much (log time factor) beyond a neighbour;
        default 0.1.
    beta0 : float
        First step of the first compression line search; default 1.
    beta_grow : float
        The next line search starts at this times the step that worked; default 2.
    min_beta : float
        A compression line search gives up below this step; default 0.4.
    guess_slack : float
        The finisher starts from the last active set's rows this near their bound
        (relative); default 0.02.
    bordered_min : int
        A warm start of at least this many rows is factored as a whole (bordered KKT);
        default 20.
    active_block : int
        Rows held or released per active-set exchange, at most; default 6.
    active_changes : int
        ... through at most this many held or released rows on one factorisation; default 24.
    stretch_extra : float
        An offending piece is stretched this much beyond its estimate; default 1.15.
    compress_finishes : int
        Compression trials that may fall back to the full solve; default 2.
    trial_finish_steps : int
        Finisher steps for a compression or descent trial; default 150.
    compress_gain : float
        Compression stops when a full step would gain less than this fraction of the
        duration; default 0.01.
    admm_eps : float
        OSQP tolerance before the exact finisher, without a time weight; default 1e-2.
    finish_below : float
        The QP is finished exactly once the ADMM curve's worst limit ratio is below this;
        default 1.15.
    regularization : float
        Tie-breaker weight ``eps`` of ``eps ∫|p - r|² dt``, relative to the largest
        snap-Hessian entry in normalised time; default 1e-9.
    dual_reg : float
        Relative dual regularisation of the active-set Schur complement; default 1e-8.
    degenerate : float
        A wrongly signed multiplier this small (relative to the largest) may be degenerate;
        default 1e-3.
    certify_gap : float
        Duality-gap bound, relative to the objective's scale, that certifies the optimum;
        default 1e-4.
    verify_stretch : float
        A piece where verify failed is stretched at least this much; default 1.15.
    descent_step : float
        Time-weight descent: largest change of a log duration per step; default 0.3.
    descent_min_beta : float
        ... its line search gives up below this step; default 1/16.
    descent_gain : float
        ... and it stops when a step gains less than this fraction of ``J + rho T``;
        default 1e-3.
    descent_memory : int
        L-BFGS pairs kept by the descent; default 6.
    descent_admm_iterations : int
        OSQP iterations of a descent trial, at most; default 1500.

    Examples
    --------
    >>> SmoothOptions().speed_vertices
    (-150.0, -90.0, -45.0, -12.0, 12.0, 45.0, 90.0, 150.0)
    """

    arc_fill: float = 0.5
    max_sub_sweep: float = math.pi / 2
    limit_margin: float = 0.03
    samples_per_piece: int = 16
    sample_dt: float = 0.05
    deviation_samples: int = 32
    min_pieces: int = 4
    min_nodes: int = 16
    node_angle: float = 0.02
    max_pieces: int = 600
    speed_vertices: tuple[float, ...] = (-150.0, -90.0, -45.0, -12.0, 12.0, 45.0, 90.0, 150.0)
    acceleration_sides: int = 8
    dv_piece: float = 0.25
    cruise_share: float = 0.3
    grade: float = 2.5
    floor: float = 0.1
    ramp_max: float = 0.4
    cruise: float = 0.94
    s_start: float = 0.5
    ramp_target: float = 0.85
    compress_target: float = 0.97
    compress_target_qp: float = 0.99
    max_compress: float = 0.7
    compress_window: int = 2
    step_slope: float = 0.1
    beta0: float = 1.0
    beta_grow: float = 2.0
    min_beta: float = 0.4
    guess_slack: float = 0.02
    bordered_min: int = 20
    active_block: int = 6
    active_changes: int = 24
    stretch_extra: float = 1.15
    compress_finishes: int = 2
    trial_finish_steps: int = 150
    compress_gain: float = 0.01
    admm_eps: float = 1e-2
    finish_below: float = 1.15
    regularization: float = 1e-9
    dual_reg: float = 1e-8
    degenerate: float = 1e-3
    certify_gap: float = 1e-4
    verify_stretch: float = 1.15
    descent_step: float = 0.3
    descent_min_beta: float = 1.0 / 16
    descent_gain: float = 1e-3
    descent_memory: int = 6
    descent_admm_iterations: int = 1500

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _INTEGER_FIELDS:
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise ValidationError(f.name, "must be an integer >= 1", value)
            elif f.name == "speed_vertices":
                verts = tuple(as_float(v, f.name) for v in value)
                if len(verts) < 3:
                    raise ValidationError(f.name, "must have at least 3 vertices (degrees)",
                                          value)
                object.__setattr__(self, f.name, verts)
            else:
                v = as_float(value, f.name)
                if f.name in _FRACTION_FIELDS and not 0.0 <= v < 1.0:
                    raise ValidationError(f.name, "must be in [0, 1)", v)
                if not v > 0 and f.name not in _FRACTION_FIELDS:
                    raise ValidationError(f.name, "must be > 0", v)
                object.__setattr__(self, f.name, v)


DEFAULT_OPTIONS = SmoothOptions()
"""The defaults, shared by every call that passes no ``options``."""
