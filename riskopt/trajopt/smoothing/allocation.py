"""Time allocation: the pieces, their nominal durations, and compression of a feasible allocation.

The path is cut into Bézier pieces from a speed profile (:func:`_profile`, forward-backward
passes on an arc-length grid) that cruises at ``SmoothOptions.cruise`` of the speed bound and
accelerates, turns and ramps from and to hover at a share of the vehicle's capability
(:func:`_pieces`, :func:`_segment`); :class:`_Compression` shortens an allocation whose inputs
meet the limits by line searches along per-piece log time factors (see
:mod:`riskopt.trajopt.smoothing`, *Time allocation*).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...dynamics.models import Model
from ...errors import ValidationError
from ...geometry import Path
from .corridor import (
    _chord_faces,
    _faces,
    _parts,
    _path_points,
    _Prim,
    _primitives,
    _Seg,
    _turn_angle,
)
from .limits import _COMPRESS_POWER, _polygon_ratios, _ramp_accel, _Turns
from .options import _BC_ORDER, _NC, DEFAULT_OPTIONS, DEGREE, SmoothOptions


@dataclass(frozen=True)
class _Limits:
    v_nom: float                 # nominal speed on straights, m/s
    a_nom: float                 # nominal acceleration (and lateral acceleration on arcs), m/s²


@dataclass(frozen=True)
class _Grid:
    """Arc-length grid of the path for speed profiles (about 2000 cells)."""

    s: np.ndarray                # node arc lengths (n+1,), m
    radius: np.ndarray           # per node: radius R bounding the speed by sqrt(a R), m (inf)
    cum: np.ndarray              # arc length at the primitives' ends (k+1,), m
    turn: np.ndarray | None = None   # per node: steady-turn speed of that radius, m/s (inf)


def _grid(prims: list[_Prim], corner_angles: list[float], c: float) -> _Grid:
    """Nodes along the path, each with the radius that bounds the speed there: an arc's radius
    on it, at a corner of turn angle ``alpha`` the radius ``c cos(alpha/2) / (1 - cos(alpha/2))``
    of the circle that turns within the corridor (at least ``c / 4``), else inf."""
    total = sum(p.length for p in prims)
    ds_target = total / 2000.0
    cum = np.array([0.0] + list(np.cumsum([p.length for p in prims])))
    s_parts, r_parts = [], []
    for k, pr in enumerate(prims):
        n = max(4, math.ceil(pr.length / ds_target - 1e-9))
        s = cum[k] + np.linspace(0.0, pr.length, n + 1)
        r = np.full(n + 1, pr.radius if pr.is_arc else math.inf)
        if k > 0:
            # the junction node is the previous primitive's last node
            rj = min(float(r_parts[-1][-1]), float(r[0]))
            alpha = corner_angles[k - 1]
            if alpha > 1e-6:
                ch = math.cos(alpha / 2)
                rho = c * ch / (1 - ch) if ch > 1e-12 else 0.0
                rj = min(rj, max(rho, 0.25 * c))
            r_parts[-1][-1] = rj
            s, r = s[1:], r[1:]
        s_parts.append(s)
        r_parts.append(r)
    s = np.concatenate(s_parts)
    s[-1] = total
    return _Grid(s, np.concatenate(r_parts), cum)


def _profile(grid: _Grid, v_cell: np.ndarray, a_cell: np.ndarray, v_start: float,
             v_end: float, speeds: bool = False, v_node: np.ndarray | None = None
             ) -> np.ndarray | tuple:
    """Times (n+1,) (and with ``speeds`` the speeds (n+1,)) at the grid nodes of the fastest
    speed profile with speed ``<= v`` and ``<= sqrt(a R)`` and ``|d(v²)/ds| <= 2 a`` (``v``,
    ``a`` per cell, (n,); ``v_node`` a further bound per node): forward-backward passes."""
    ds = np.diff(grid.s)
    vn = np.minimum(np.r_[v_cell[:1], v_cell], np.r_[v_cell, v_cell[-1:]])
    a_node = np.minimum(np.r_[a_cell[:1], a_cell], np.r_[a_cell, a_cell[-1:]])
    with np.errstate(invalid="ignore"):
        v = np.minimum(vn, np.sqrt(a_node * grid.radius))
    if v_node is not None:
        v = np.minimum(v, v_node)
    v[0] = min(v[0], v_start)
    v[-1] = min(v[-1], v_end)
    vl = v.tolist()
    two_a_ds = (2.0 * a_cell * ds).tolist()
    n = len(two_a_ds)
    for i in range(n):
        lim = math.sqrt(vl[i] * vl[i] + two_a_ds[i])
        if vl[i + 1] > lim:
            vl[i + 1] = lim
    for i in range(n - 1, -1, -1):
        lim = math.sqrt(vl[i + 1] * vl[i + 1] + two_a_ds[i])
        if vl[i] > lim:
            vl[i] = lim
    v = np.array(vl)
    vs = v[:-1] + v[1:]
    dt = np.where(vs > 0, 2 * ds / np.where(vs > 0, vs, 1.0), 0.0)
    if speeds:
        return np.concatenate([[0.0], np.cumsum(dt)]), v
    return np.concatenate([[0.0], np.cumsum(dt)])


def _segment(prims: list[_Prim], corner_angles: list[float], c: float, lim: _Limits,
             v_start: float, v_end: float, margin: float, grid: _Grid | None = None,
             a_cell: np.ndarray | None = None, *, opts: SmoothOptions
             ) -> tuple[list[_Seg], np.ndarray, float]:
    """Bézier pieces with their polygons, initial durations, and the target piece duration.

    The initial durations come from the speed profile with ``lim`` (:func:`_profile`).  Each
    primitive is cut uniformly in the measure ``t / t_target + V / (opts.dv_piece v_nom)`` (``t``
    the profile's time, ``V`` the total variation of its speed in the ramps from and to
    hover, counted when the flight cruises ``SmoothOptions.cruise_share`` of the time and a ramp is
    shorter than ``t_target``), so that a piece
    lasts at most ``t_target`` and a ramp piece changes speed by at most
    ``SmoothOptions.dv_piece v_nom``:
    an end piece in hover has only three free velocity control points, and the control
    polygon of a piece that accelerates by ``a`` over ``T`` strays about ``a T`` from the
    curve's velocity, so the ramp into a cruise near the speed bound needs short pieces for
    the QP to be feasible (arcs are also cut by the sweep their polygon allows).  A piece much shorter in time than
    its neighbours that is short in that measure too (a remnant at a junction) is then merged
    into one across a tangent junction when the chord rectangle of the union fits
    (:func:`_chord_faces`), since a very short piece among long ones, with C⁵ joints and
    pinned gates, can make the QP infeasible; finally any piece more than ``SmoothOptions.grade`` times
    as long as a neighbour is halved, so durations change gradually."""
    grid = _grid(prims, corner_angles, c) if grid is None else grid
    sg, cum = grid.s, grid.cum
    cells = len(sg) - 1
    a_cell = np.full(cells, lim.a_nom) if a_cell is None else a_cell
    tg, vg = _profile(grid, np.full(cells, lim.v_nom), a_cell, v_start, v_end, speeds=True,
                      v_node=grid.turn)
    total_t = float(tg[-1])
    t_target = max(total_t / 40.0, min(1.0, total_t / opts.min_pieces))
    # speed changes count in the ramps from and to hover, when the flight cruises: from hover
    # up to the first cell where the profile stops accelerating, and from the last where it
    # starts braking down to hover (an end piece has only three free velocity control points,
    # and the one that reaches the cruise speed needs room under the speed bound)
    dv = np.diff(vg)
    weight = np.zeros(cells)
    dt = np.diff(tg)
    cruising = float(dt[np.minimum(vg[1:], vg[:-1]) >= 0.99 * lim.v_nom].sum())
    # (only when a piece of the target duration would outlast the ramp: shorter ones cut it)
    if cruising >= opts.cruise_share * total_t:
        rise = np.flatnonzero(dv <= 1e-12 * max(lim.v_nom, 1e-12))
        fall = np.flatnonzero(dv >= -1e-12 * max(lim.v_nom, 1e-12))
        if v_start == 0.0:
            weight[:rise[0] if len(rise) else cells] = 1.0
        if v_end == 0.0:
            weight[fall[-1] + 1 if len(fall) else 0:] = 1.0
    measure = tg / t_target + np.r_[0.0, np.cumsum(weight * np.abs(dv))] / (
        opts.dv_piece * max(lim.v_nom, 1e-12))

    def t_at(x: float) -> float:
        return float(np.interp(x, sg, tg))

    def u_at(x: float) -> float:
        return float(np.interp(x, sg, measure))

    pieces: list[list[float]] = []
    for k, pr in enumerate(prims):
        a_k, b_k = float(cum[k]), float(cum[k + 1])
        u0, u1 = u_at(a_k), u_at(b_k)
        n = max(1, math.ceil(u1 - u0 - 1e-9))
        phi_max = math.inf
        if pr.is_arc:
            ratio = opts.arc_fill * c / pr.radius
            phi_max = opts.max_sub_sweep if ratio >= 1 else min(opts.max_sub_sweep,
                                                            2 * math.acos(1 - ratio))
            n = max(n, math.ceil(pr.length / pr.radius / phi_max - 1e-9))
        s = np.interp(np.linspace(u0, u1, n + 1), measure, sg)
        s[0], s[-1] = a_k, b_k
        s = np.maximum.accumulate(s)
        if pr.is_arc and np.max(np.diff(s)) / pr.radius > phi_max * (1 + 1e-9):
            s = a_k + np.linspace(0.0, pr.length, n + 1)
        pieces.extend([float(s[i]), float(s[i + 1])] for i in range(len(s) - 1)
                      if s[i + 1] > s[i])
    corner_at = {float(cum[k + 1]) for k, a in enumerate(corner_angles) if a > 1e-6}

    def seg_time(p) -> float:
        return t_at(p[1]) - t_at(p[0])

    # merge pieces much shorter (in time) than a neighbour, across tangent junctions
    changed = True
    while changed and len(pieces) > opts.min_pieces:
        changed = False
        times = [seg_time(p) for p in pieces]
        for j in np.argsort(times):
            j = int(j)
            if u_at(pieces[j][1]) - u_at(pieces[j][0]) >= 0.5:
                continue                # short by design (an acceleration phase)
            nb = [i for i in (j - 1, j + 1) if 0 <= i < len(pieces)]
            nb = [i for i in nb if times[j] < 0.35 * times[i]]
            nb.sort(key=lambda i: times[i])
            for i in nb:
                lo_, hi_ = min(i, j), max(i, j)
                sa, sb = pieces[lo_][0], pieces[hi_][1]
                if pieces[lo_][1] in corner_at:
                    continue
                parts = _parts(prims, cum, sa, sb)
                pa, pb = _path_points(prims, cum, np.array([sa, sb]))
                if len(parts) > 1 and _chord_faces(prims, parts, pa, pb, c, margin,
                                                             opts.arc_fill) is None:
                    continue
                pieces[lo_:hi_ + 1] = [[sa, sb]]
                changed = True
                break
            if changed:
                break
    # graded durations: halve (in time) a piece much longer than a neighbour
    for _ in range(4 * len(pieces)):
        times = [seg_time(p) for p in pieces]
        long_ = [j for j in range(len(pieces)) if any(
            times[j] > opts.grade * times[i] for i in (j - 1, j + 1) if 0 <= i < len(pieces))
            and len(_parts(prims, cum, *pieces[j])) == 1]
        if not long_:
            break
        for j in sorted(long_, reverse=True):
            a, b = pieces[j]
            mid = float(np.interp(0.5 * (t_at(a) + t_at(b)), tg, sg))
            if a < mid < b:
                pieces[j:j + 1] = [[a, mid], [mid, b]]
    # at least opts.min_pieces pieces: split the longest (in time) repeatedly
    while len(pieces) < opts.min_pieces:
        i = max(range(len(pieces)), key=lambda j: seg_time(pieces[j]))
        a, b = pieces[i]
        pieces[i:i + 1] = [[a, 0.5 * (a + b)], [0.5 * (a + b), b]]
    if len(pieces) > opts.max_pieces:
        raise ValidationError("corridor", f"needs {len(pieces)} Bézier pieces (more than "
                              f"{opts.max_pieces}) for this path; use a wider corridor (m)", c)
    segs: list[_Seg] = []
    durations = []
    frac = np.arange(_NC) / DEGREE
    for sa, sb in pieces:
        parts = _parts(prims, cum, sa, sb)
        ref = _path_points(prims, cum, sa + frac * (sb - sa))
        if len(parts) == 1:
            k, a, b = parts[0]
            nrm, off, kinds = _faces(prims[k], a, b, c, margin)
        else:
            nrm, off, kinds = _chord_faces(prims, parts, ref[0], ref[-1], c, margin,
                                            opts.arc_fill)
        d = ref[-1] - ref[0]
        heading = math.atan2(d[1], d[0]) if np.hypot(*d) > 0 else 0.0
        segs.append(_Seg(parts[0][0] if len(parts) == 1 else -1, sa, sb, nrm, off, kinds,
                         ref, heading))
        durations.append(seg_time((sa, sb)))
    dur = np.array(durations)
    # no piece much shorter than a tenth of the target (tiny pieces between corners)
    dur = np.maximum(dur, opts.floor * min(t_target, float(dur.max())))
    # merge the gates of consecutive pieces that meet tangentially: one face, opposite signs
    for j in range(len(segs) - 1):
        e, s_ = segs[j], segs[j + 1]
        ne, oe = e.normals[1], e.offsets[1]
        ns = s_.normals[0]
        if _turn_angle(ne, -ns) < 1e-9 and abs(oe + s_.offsets[0]) <= 1e-9 * (1 + abs(oe)):
            s_.normals[0] = -ne
            s_.offsets[0] = -oe
    return segs, dur, t_target


def _end_caps(segs: list[_Seg], vs: np.ndarray, ve: np.ndarray) -> tuple[float, float]:
    """Longest durations (s) of the first and last pieces for which the control points fixed
    by a nonzero boundary velocity (``P_i = P_0 + i v T / 7``, ``i <= 4``, and likewise at the
    end) stay inside the piece's polygon, with 10 % to spare; ``inf`` for hover."""
    caps = []
    for sg, v, first in ((segs[0], vs, True), (segs[-1], ve, False)):
        if not np.any(v):
            caps.append(math.inf)
            continue
        p0 = sg.ref[0] if first else sg.ref[-1]
        step = (1.0 if first else -1.0) * v * _BC_ORDER / DEGREE   # P_4 - P_0 per second
        cap = math.inf
        for nrm, off in zip(sg.normals, sg.offsets, strict=True):
            rate = float(nrm @ step)
            room = float(off - nrm @ p0)
            if rate > 1e-15:
                cap = min(cap, 0.9 * max(room, 0.0) / rate)
        caps.append(cap)
    return caps[0], caps[1]


def _capped(dur: np.ndarray, caps: tuple[float, float]) -> np.ndarray:
    """``dur`` with the end pieces no longer than their caps (:func:`_end_caps`)."""
    out = dur.copy()
    out[0] = min(out[0], caps[0])
    out[-1] = min(out[-1], caps[1])
    return out


def _nominal(veh: Any, vmax: float, amax: float | None, s: float, opts: SmoothOptions
             ) -> tuple[_Limits, float]:
    """The profile of aggressiveness ``s``: cruise at ``SmoothOptions.cruise`` of the speed bound,
    accelerate at ``s`` times the vehicle's horizontal capability ``a_cap = min(g
    tan(max_tilt), sqrt(f_max² - g²))`` (or ``a_max``); and ``a_cap``."""
    g = veh.gravity
    a_cap = g * math.tan(min(veh.max_tilt, 1.4))
    a_cap = min(a_cap, math.sqrt(max(veh.thrust_accel_max ** 2 - g ** 2, 1e-6)))
    if amax is not None:
        a_cap = min(a_cap, amax)
    return _Limits(v_nom=opts.cruise * min(vmax, veh.max_speed), a_nom=s * a_cap), a_cap


def _ramp_bounds(segs: list[_Seg], prims: list[_Prim], v_start: float, v_end: float,
                 v_bar: float | None, opts: SmoothOptions) -> np.ndarray:
    """Shortest durations (m,) for which an end piece in hover can cover its length: its first
    (last) five control points coincide, so only three of its seven velocity control points
    are free, and they lie in the speed polygon (``T >= L / (opts.ramp_max v_bar)``, ``L`` the
    length along its heading); 0 elsewhere."""
    lower = np.zeros(len(segs))
    if v_bar is None:
        return lower
    for j, hover in ((0, v_start == 0.0), (len(segs) - 1, v_end == 0.0)):
        sg = segs[j]
        chord = float(np.hypot(*(sg.ref[-1] - sg.ref[0])))
        # along the heading: the chord on a straight, less where the gates can tilt
        along = chord if sg.prim >= 0 and not prims[sg.prim].is_arc else 0.8 * chord
        if hover:
            lower[j] = along / (opts.ramp_max * v_bar)
    return lower


def _spread(lf: np.ndarray) -> np.ndarray:
    """Log stretch factors (m,) spilled over to two neighbours on each side (powers 0.6, 0.3
    of the positive ones)."""
    spread = lf.copy()
    for k, wgt in ((1, 0.6), (2, 0.3)):
        spread = np.maximum(spread, wgt * np.r_[np.zeros(k), lf[:-k]])
        spread = np.maximum(spread, wgt * np.r_[lf[k:], np.zeros(k)])
    return spread



class _Compression:
    """Line searches that shorten a feasible allocation.

    From the best allocation so far, each piece gets a log time factor ``d_j <= 0``: the
    largest over the vehicle limits of ``log(ratio / opts.compress_target) / p`` (``p`` at least
    the power with which the ratio grows as the piece is compressed, :data:`_COMPRESS_POWER`:
    never too much) and over the QP's speed and acceleration polygons of ``log(fill /
    opts.compress_target_qp)`` (powers 1 and 2), made gradual along the path (no piece is
    compressed by more than ``SmoothOptions.step_slope`` beyond a neighbour) and at least ``log
    opts.max_compress``.  The trial ``best · exp(beta d)`` starts at ``beta = 1``; a trial that
    misses the limits (or whose QP is infeasible) halves ``beta``, one that meets them is the
    new best and the next search starts from it.  Over when ``beta < opts.min_beta`` or the
    trial would gain less than ``SmoothOptions.compress_gain`` of the duration."""

    def __init__(self, caps: tuple[float, float], lower: np.ndarray, headings: np.ndarray,
                 v_bar: float | None, a_bar: float | None, opts: SmoothOptions):
        self.caps, self.lower, self.headings = caps, lower, headings
        self.opts = opts
        self.v_bar, self.a_bar = v_bar, a_bar
        self.direction: np.ndarray | None = None
        self.beta = self.beta0 = self.opts.beta0
        self.first = True

    def next(self, improved: bool, best: np.ndarray, cps: np.ndarray,
             per: dict[str, np.ndarray]) -> np.ndarray | None:
        """The next trial after the last one met the limits and was the best (``improved``)
        or not; None when the compression is over."""
        self.first = self.direction is None or improved
        if self.direction is None or improved:
            if self.direction is not None:
                # the next search starts at twice the step that worked
                self.beta0 = min(1.0, self.opts.beta_grow * self.beta)
            self.direction = self._direction(best, cps, per)
            self.beta = self.beta0
            if np.sum(best * (1.0 - np.exp(self.direction))) < self.opts.compress_gain * best.sum():
                return None             # nothing left to gain
        else:
            self.beta *= 0.5
            if self.beta < self.opts.min_beta:
                return None
        trial = _capped(np.maximum(best * np.exp(self.beta * self.direction), self.lower),
                        self.caps)
        if trial.sum() >= best.sum() * (1 - 0.5 * self.opts.compress_gain):
            return None
        return trial

    def _direction(self, dur: np.ndarray, cps: np.ndarray,
                   per: dict[str, np.ndarray]) -> np.ndarray:
        lf = np.full(len(dur), math.log(self.opts.max_compress))
        for name, r in per.items():
            lf = np.maximum(lf, np.log(np.maximum(r, 1e-12) / self.opts.compress_target) /
                            _COMPRESS_POWER[name])
        lf = np.minimum(lf, 0.0)
        # a piece's limit ratios follow its neighbours' timing too (the joints are C⁵): no
        # piece is compressed more than any piece within self.opts.compress_window of it allows
        win = self.opts.compress_window
        pad = np.full(win, math.log(self.opts.max_compress))
        padded = np.r_[pad, lf, pad]
        lf = np.max(np.lib.stride_tricks.sliding_window_view(padded, 2 * win + 1), axis=1)
        # (the QP's own bounds are the QP's business: only the piece's own fill counts)
        qv, qa = _polygon_ratios(cps, dur, self.headings, self.v_bar, self.a_bar,
                                 self.opts)
        lf = np.maximum(lf, np.log(np.maximum(qv, 1e-12) / self.opts.compress_target_qp))
        lf = np.maximum(lf, 0.5 * np.log(np.maximum(qa, 1e-12) / self.opts.compress_target_qp))
        lf = np.minimum(lf, 0.0)
        for _ in range(2):
            for j in range(1, len(lf)):
                lf[j] = max(lf[j], lf[j - 1] - self.opts.step_slope)
            for j in range(len(lf) - 2, -1, -1):
                lf[j] = max(lf[j], lf[j + 1] - self.opts.step_slope)
        return lf


def _end_speeds(vs: np.ndarray, ve: np.ndarray) -> tuple[float, float]:
    """Boundary speeds, m/s (a nonzero one at least 1e-9)."""
    v0n, v1n = float(np.hypot(*vs)), float(np.hypot(*ve))
    return (max(v0n, 1e-9) if v0n else 0.0), (max(v1n, 1e-9) if v1n else 0.0)


def _pieces(geo: Path, model: Model, c: float, vmax: float, amax: float | None,
            vs: np.ndarray, ve: np.ndarray, altitude: float, yaw: float,
            options: SmoothOptions = DEFAULT_OPTIONS
            ) -> tuple[list[_Prim], list[_Seg], np.ndarray]:
    """The path's primitives, the Bézier pieces with their polygons (:func:`_segment`) and
    the nominal durations (the profile of aggressiveness ``SmoothOptions.s_start``,
    :func:`_nominal`, with
    the steady-turn speeds of :class:`_Turns`) of :func:`smooth` (m)."""
    opts = options
    prims = _primitives(geo)
    corner = [_turn_angle(prims[k].tangent(prims[k].length), prims[k + 1].tangent(0.0))
              for k in range(len(prims) - 1)]
    lim = _nominal(model.vehicle, vmax, amax, opts.s_start, opts)[0]
    v0n, v1n = _end_speeds(vs, ve)
    grid = _grid(prims, corner, c)
    turns = _Turns(model, grid.radius, lim.v_nom, altitude, yaw, opts)
    grid = _Grid(grid.s, grid.radius, grid.cum, turns.caps(opts.s_start))
    # the ramps from and to hover at the pace their tilt can build up (_ramp_accel)
    mid = 0.5 * (grid.s[1:] + grid.s[:-1])
    a_cell = np.full(len(mid), lim.a_nom)
    for hover, at, heading, braking in (
            (v0n == 0.0, mid, prims[0].tangent(0.0), False),
            (v1n == 0.0, grid.s[-1] - mid, prims[-1].tangent(prims[-1].length), True)):
        if hover:
            a_r = _ramp_accel(model, math.atan2(heading[1], heading[0]), lim.v_nom, lim.a_nom,
                              altitude, yaw, opts.ramp_target, braking, opts=opts)
            a_cell = np.where(at <= lim.v_nom ** 2 / (2.0 * a_r), np.minimum(a_cell, a_r),
                              a_cell)
    segs, dur0, _ = _segment(prims, corner, c, lim, v0n, v1n, 1e-6 * c, grid, a_cell,
                             opts=opts)
    return prims, segs, dur0
