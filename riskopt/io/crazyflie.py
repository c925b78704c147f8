"""Crazyflie polynomial trajectories (``.crazyflie.csv``): degree-7 pieces in ``x, y, z, yaw``
as the firmware's ``uploadTrajectory`` takes them, and their reader.

A smoothing result's pieces are copied as they are; otherwise degree-7 pieces (C3 at the
joints, exact position and velocity at both ends) are fitted by least squares, doubling their
number until the fit is within the tolerance.  The yaw is the heading the Crazyflie's
controller takes (Mellinger's construction).
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .._validation import positive
from ..errors import ExportError, ValidationError
from ._common import _yaw_of, read_csv
from ._registry import ExportRequest, Writer, Written, register_writer

__all__ = ["CrazyflieWriter", "read_crazyflie", "CRAZYFLIE_MAX_PIECES"]

#: the Crazyflie firmware holds at most 31 polynomial pieces (4096 bytes, 132 bytes a piece)
CRAZYFLIE_MAX_PIECES = 31

#: rounds of joint placement (equidistributing the fit error) once the pieces reach max_pieces
_KNOT_ROUNDS = 8


def _poly_from_result(original: Any) -> Any:
    for attr in ("polynomial", "spline", "pieces", "representation"):
        rep = getattr(original, attr, None)
        if rep is not None and hasattr(rep, "durations") and hasattr(rep, "coefficients"):
            return rep
    return None


def _basis(s: float, der: int, nc: int = 8) -> np.ndarray:
    """Row of the ``der``-th derivative of ``s**k`` (k < nc) at ``s``."""
    row = np.zeros(nc)
    for k in range(der, nc):
        row[k] = math.factorial(k) / math.factorial(k - der) * s ** (k - der)
    return row


def _fit_pieces(traj: Any, edges: np.ndarray, yaw: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares degree-7 pieces (C3 at joints, exact p and v at both ends).

    Each piece is fitted in its own normalised time ``s = tau / T`` in ``[0, 1]`` and about the
    start position (so the normal equations stay well conditioned on long flights and far from
    the origin: in local time, ``tau**7`` reaches ``1e7`` on a 10 s piece), then converted to
    ascending powers of the local time ``tau``.

    ``edges`` are the piece boundaries (n + 1 increasing times from ``traj.t[0]`` to
    ``traj.t[-1]``).  Returns durations (n,) and coefficients (n, 8, 4) ascending in local time
    (x, y, z, yaw).
    """
    nc = 8
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    n_pieces = len(edges) - 1
    dur = np.diff(edges)
    m_per = 24
    ts = np.concatenate([np.linspace(edges[i], edges[i + 1], m_per, endpoint=False)
                         for i in range(n_pieces)] + [edges[-1:]])
    s0, s1 = traj.sample(np.array([t0, t1]))
    ref = np.concatenate([s0[0:3], [0.0 if yaw is None else float(yaw[0])]])
    yaw_t = np.interp(ts, traj.t, yaw) if yaw is not None else np.zeros(len(ts))
    targets = np.column_stack([traj.sample(ts)[:, 0:3], yaw_t]) - ref
    n_var = n_pieces * nc
    piece = np.minimum(np.searchsorted(edges, ts, side="right") - 1, n_pieces - 1)
    sn = (ts - edges[piece]) / dur[piece]
    a_mat = np.zeros((len(ts), n_var))
    for k in range(nc):
        a_mat[np.arange(len(ts)), piece * nc + k] = sn ** k

    # constraints in normalised time: d^r/dt^r = T^-r d^r/ds^r; a joint's rows are multiplied
    # by T_{i+1}^r (well scaled whatever the durations)
    cons = []
    rhs_rows = []
    yaw_end = (0.0, 0.0) if yaw is None else (float(yaw[0]), float(yaw[-1]))
    for end, st in ((0, s0), (1, s1)):
        i = 0 if end == 0 else n_pieces - 1
        for der, val in ((0, st[0:3]), (1, st[3:6])):
            row = np.zeros(n_var)
            row[i * nc:(i + 1) * nc] = _basis(float(end), der)
            cons.append(row)
            if der == 0:
                rhs_rows.append(np.concatenate([np.asarray(val, float), [yaw_end[end]]]) - ref)
            else:
                rhs_rows.append(np.concatenate([np.asarray(val, float) * dur[i], [0.0]]))
    for i in range(n_pieces - 1):
        ratio = dur[i + 1] / dur[i]
        for der in range(4):
            row = np.zeros(n_var)
            row[i * nc:(i + 1) * nc] = _basis(1.0, der) * ratio ** der
            row[(i + 1) * nc:(i + 2) * nc] = -_basis(0.0, der)
            cons.append(row)
            rhs_rows.append(np.zeros(4))
    c_mat = np.array(cons)
    d = np.array(rhs_rows)
    # small snap regularisation (in normalised time) keeps the system well posed
    reg = np.zeros((n_var, n_var))
    for i in range(n_pieces):
        for k in range(4, nc):
            for j in range(4, nc):
                ck = math.factorial(k) / math.factorial(k - 4)
                cj = math.factorial(j) / math.factorial(j - 4)
                p_ = k + j - 8 + 1
                reg[i * nc + k, i * nc + j] = ck * cj / p_
    h = a_mat.T @ a_mat + 1e-10 * np.trace(a_mat.T @ a_mat) / np.trace(reg) * reg
    kkt = np.block([[h, c_mat.T], [c_mat, np.zeros((len(c_mat), len(c_mat)))]])
    rhs = np.vstack([a_mat.T @ targets, d])
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:n_var].reshape(n_pieces, nc, 4)
    coef = sol / dur[:, None, None] ** np.arange(nc)[None, :, None]     # ascending powers of tau
    coef[:, 0, :] += ref
    return dur, coef


def _eval_pieces(dur: np.ndarray, coef: np.ndarray, ts: np.ndarray, t0: float) -> np.ndarray:
    edges = t0 + np.concatenate([[0.0], np.cumsum(dur)])
    i = np.clip(np.searchsorted(edges, ts, side="right") - 1, 0, len(dur) - 1)
    tau = ts - edges[i]
    powers = tau[:, None] ** np.arange(coef.shape[1])[None, :]
    return np.einsum("mk,mkd->md", powers, coef[i])


def _fit_errors(dur: np.ndarray, coef: np.ndarray, check_t: np.ndarray, truth: np.ndarray,
                t0: float) -> np.ndarray:
    return np.linalg.norm(_eval_pieces(dur, coef, check_t, t0)[:, 0:3] - truth, axis=1)


def _fit(traj: Any, n: int, yaw: np.ndarray | None, check_t: np.ndarray, truth: np.ndarray,
         tolerance: float, max_pieces: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Pieces within ``tolerance``: ``n`` equal pieces, doubled up to ``max_pieces``; then, at
    ``max_pieces``, the joints moved (up to ``_KNOT_ROUNDS`` times) so that every piece
    carries about the same error (the error of a degree-7 piece of duration T scales as T^8).
    Returns durations, coefficients and the largest deviation (m) of the best fit."""
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    while True:
        edges = np.linspace(t0, t1, n + 1)
        dur, coef = _fit_pieces(traj, edges, yaw)
        e = _fit_errors(dur, coef, check_t, truth, t0)
        if e.max() <= tolerance or n >= max_pieces:
            break
        n = min(max_pieces, 2 * n)
    best = (dur, coef, float(e.max()))
    for _ in range(_KNOT_ROUNDS if best[2] > tolerance and n > 1 else 0):
        piece = np.clip(np.searchsorted(edges, check_t, side="right") - 1, 0, n - 1)
        per = np.zeros(n)
        np.maximum.at(per, piece, e)
        density = np.maximum(per, 1e-3 * tolerance) ** (1 / 8) / np.diff(edges)
        cum = np.concatenate([[0.0], np.cumsum(density * np.diff(edges))])
        edges = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, edges)
        edges[0], edges[-1] = t0, t1
        dur, coef = _fit_pieces(traj, edges, yaw)
        e = _fit_errors(dur, coef, check_t, truth, t0)
        if e.max() < best[2]:
            best = (dur, coef, float(e.max()))
        if best[2] <= tolerance:
            break
    return best


def _crazyflie(traj: Any, original: Any, *, max_pieces: int, tolerance: float
               ) -> tuple[str, int, float, list[str]]:
    notes: list[str] = []
    if not 1 <= max_pieces:
        raise ValidationError("max_pieces", "must be >= 1", max_pieces)
    if max_pieces > CRAZYFLIE_MAX_PIECES:
        notes.append(f"max_pieces={max_pieces} exceeds the firmware's {CRAZYFLIE_MAX_PIECES} "
                     "pieces (4096 bytes)")
    # the deviation is measured on this grid (and stated): dense enough for every piece
    check_t = np.linspace(traj.t[0], traj.t[-1], max(2001, 256 * max_pieces + 1))
    truth = traj.sample(check_t)[:, 0:3]
    yaw = _yaw_of(traj, "zxy")
    rep = _poly_from_result(original)
    coef = dur = None
    if rep is not None:
        c = np.asarray(rep.coefficients, dtype=float)
        dd = np.asarray(rep.durations, dtype=float)
        if c.ndim == 3 and c.shape[1] <= 8 and len(dd) <= max_pieces:
            full = np.zeros((len(dd), 8, 4))
            dims = min(c.shape[2], 4)
            full[:, :c.shape[1], :dims] = c[:, :, :dims]
            if dims == 2:
                full[:, 0, 2] = float(np.median(truth[:, 2]))
            if dims < 4 and yaw is not None and np.ptp(yaw) > 1e-9:
                full = None      # a turning yaw the pieces do not carry: fit all four instead
            elif dims < 4 and yaw is not None:
                full[:, 0, 3] = float(yaw[0])
            if full is not None:
                coef, dur = full, dd
                notes.append("pieces copied from the smooth representation")
    if coef is None:
        n = min(max_pieces, max(1, math.ceil(traj.duration / 1.0)))
        dur, coef, err = _fit(traj, n, yaw, check_t, truth, tolerance, max_pieces)
        notes.append(f"fitted {len(dur)} degree-7 pieces (least squares in each piece's "
                     "normalised time, C3 at the joints)")
    fit = _eval_pieces(dur, coef, check_t, traj.t[0])
    dev = np.linalg.norm(fit[:, 0:3] - truth, axis=1)
    # the stated deviation: the grid's largest, refined around the grid's worst points
    last = len(check_t) - 1
    near = np.concatenate([np.linspace(check_t[max(k - 1, 0)], check_t[min(k + 1, last)], 65)
                           for k in np.argsort(dev)[-4:]])
    err = max(float(dev.max()), float(np.max(_fit_errors(dur, coef, near, traj.sample(
        near)[:, 0:3], traj.t[0]))))
    if yaw is not None:
        diff = fit[:, 3] - np.interp(check_t, traj.t, yaw)
        yaw_err = float(np.max(np.abs(np.angle(np.exp(1j * diff)))))   # modulo 2 pi
        notes.append(f"yaw within {yaw_err:.2g} rad of the trajectory's (Mellinger convention)")
    if err > tolerance:
        raise ExportError(f"the Crazyflie fit with {len(dur)} pieces deviates {err:.3g} m from "
                          f"the trajectory (tolerance {tolerance:g} m); pass max_pieces > "
                          f"{len(dur)} (the firmware holds at most {CRAZYFLIE_MAX_PIECES}) or a "
                          "larger tolerance")
    header = ["Duration"] + [f"{ax}^{k}" for ax in ("x", "y", "z", "yaw") for k in range(8)]
    lines = [",".join(header)]
    for i in range(len(dur)):
        vals = [dur[i]] + [coef[i, k, d] for d in range(4) for k in range(8)]
        lines.append(",".join(repr(float(v)) for v in vals))
    return "\n".join(lines) + "\n", len(dur), err, notes


def read_crazyflie(file: str | FsPath) -> tuple[np.ndarray, np.ndarray]:
    """Read a Crazyflie polynomial CSV: durations (m,) and coefficients (m, 8, 4) ascending in
    local time for x, y, z, yaw.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from riskopt.trajopt.smoothing import smooth
    >>> from riskopt.io import export
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> res = smooth([[0, 0], [10, 0]], "rpg-quad", corridor=0.5, yaw=0.3)
    >>> dur, coef = read_crazyflie(export(res, d / "f.crazyflie.csv").path)
    >>> coef.shape[1:], bool(abs(dur.sum() - res.duration) < 1e-9)
    ((8, 4), True)
    >>> coef[:, 0, 3].tolist() == [0.3] * len(dur)           # yaw^0 of every piece
    True
    """
    cols = read_csv(file)
    names = list(cols)
    if len(names) != 33 or names[0] != "Duration":
        raise ValidationError("header", "must have 33 columns starting with 'Duration'", names[:3])
    dur = cols["Duration"]
    coef = np.stack([np.column_stack([cols[f"{ax}^{k}"] for k in range(8)])
                     for ax in ("x", "y", "z", "yaw")], axis=2)
    return dur, coef


class CrazyflieWriter(Writer):
    """``crazyflie``: one row per piece, ``Duration`` then 8 coefficients each of x, y, z, yaw
    (ascending powers of the piece's local time)."""

    name = "crazyflie"
    suffixes = (".crazyflie.csv",)
    needs_trajectory = True
    flyable = True

    def write(self, obj: Any, request: ExportRequest) -> Written:
        text, items, err, notes = _crazyflie(obj, request.original,
                                             max_pieces=int(request.max_pieces),
                                             tolerance=positive(request.tolerance, "tolerance"))
        return Written(text, items, err, tuple(notes))


register_writer(CrazyflieWriter())
