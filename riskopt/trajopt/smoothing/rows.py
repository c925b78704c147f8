"""Rows of the smoothing QP's constraint matrix: corridor faces and speed / acceleration polygons.

Each row's bounds and entries depend on the piece durations through powers of time
(:class:`_RowBuilder`), so the QP (:class:`~riskopt.trajopt.smoothing.qp._QP`) updates them in
place when the durations change.
"""

from __future__ import annotations

import math

import numpy as np

from ..bezier import derivative_matrix
from .corridor import _Seg
from .options import _BC_ORDER, _NC, DEGREE, SmoothOptions


def _same_face(nrm: np.ndarray, off: float, prev: _Seg) -> bool:
    """Whether ``nrm · x <= off`` (or its merged-gate opposite) is a face of ``prev``."""
    tol = 1e-12 * max(1.0, abs(off))
    for n2, o2, k2 in zip(prev.normals, prev.offsets, prev.kinds, strict=True):
        if k2 == 2 and np.array_equal(n2, -nrm) and o2 == -off:
            return True      # merged gate: an equality on the knot
        if k2 == 0 and abs(o2 - off) <= tol and float(np.max(np.abs(n2 - nrm))) <= 1e-12:
            return True
    return False


class _RowBuilder:
    """Rows of the constraint matrix, added in vectorised blocks.

    Each row's bounds are ``c0 + c1 * T[j] ** p`` (``lo`` and ``hi``); each entry's value is
    ``base * (Tbar_row / T[piece]) ** power`` (``piece = -1``: constant), ``Tbar_row`` the mean
    duration of the pair ``(tbar, tbar + 1)`` for continuity rows."""

    def __init__(self) -> None:
        self.n = 0
        self._e: list[tuple] = []
        self._b: list[tuple] = []
        self._t: list[tuple] = []
        self._tb: list[np.ndarray] = []

    def add(self, loc, col, val, *, piece=None, power=None, n_rows: int = 1, bounds,
            tighten=(0.0, 0.0), tbar=None) -> None:
        loc = np.asarray(loc, dtype=np.int64)
        k = len(loc)
        piece = np.full(k, -1, dtype=np.int64) if piece is None else np.asarray(piece)
        power = np.zeros(k) if power is None else np.asarray(power, dtype=float)
        self._e.append((loc + self.n, np.asarray(col, dtype=np.int64),
                        np.asarray(val, dtype=float), piece, power))
        out = []
        for c0, c1, j, p in bounds:
            out.append(tuple(np.broadcast_to(np.asarray(v, dtype=dt), (n_rows,)).copy()
                             for v, dt in ((c0, float), (c1, float), (j, np.int64),
                                           (p, float))))
        self._b.append(out)
        self._t.append((np.full(n_rows, tighten[0]), np.full(n_rows, tighten[1])))
        self._tb.append(np.full(n_rows, -1, dtype=np.int64) if tbar is None else
                        np.asarray(tbar, dtype=np.int64))
        self.n += n_rows

    def entries(self):
        return tuple(np.concatenate([e[i] for e in self._e]) for i in range(5))

    def bounds(self):
        lo = [np.concatenate([b[0][i] for b in self._b]) for i in range(4)]
        hi = [np.concatenate([b[1][i] for b in self._b]) for i in range(4)]
        return (*lo, *hi)

    def tightening(self):
        return (np.concatenate([t[0] for t in self._t]),
                np.concatenate([t[1] for t in self._t]))

    def tbar_pairs(self) -> np.ndarray:
        tb = np.concatenate(self._tb)
        return np.column_stack([tb, np.where(tb >= 0, tb + 1, -1)])


def _polygon_faces(vertices: np.ndarray) -> np.ndarray:
    """(angle of the normal, distance) (F, 2) of the faces of the polygon whose vertices lie
    on the unit circle at ``vertices`` (rad, increasing)."""
    out = []
    for f in range(len(vertices)):
        b0, b1 = vertices[f], vertices[(f + 1) % len(vertices)]
        if b1 < b0:
            b1 += 2 * math.pi
        out.append((0.5 * (b0 + b1), math.cos(0.5 * (b1 - b0))))
    return np.array(out)


def _speed_faces(opts: SmoothOptions) -> np.ndarray:
    """Faces of the speed polygon, relative to the piece's heading (``opts.speed_vertices``)."""
    return _polygon_faces(np.radians(opts.speed_vertices))


def _accel_faces(opts: SmoothOptions) -> np.ndarray:
    """Faces of the regular acceleration polygon (``opts.acceleration_sides``)."""
    sides = opts.acceleration_sides
    return _polygon_faces(2 * math.pi * np.arange(sides) / sides)


def _corridor_rows(rb: _RowBuilder, segs: list[_Seg], width: float) -> None:
    """Rows ``n_f · P_{j,i} <= offset_f`` for every piece, face and control point, except
    control points fixed by the boundary conditions (constant rows: dependent on the
    equality rows, they would make the finisher's Schur complement singular) and knot
    faces the previous piece already imposes; a knot on a merged gate gets an equality."""
    m = len(segs)
    fj, ff, nrm, off, kind = [], [], [], [], []
    for j, sg in enumerate(segs):
        for f, (nv, ov, kv) in enumerate(zip(sg.normals, sg.offsets, sg.kinds,
                                             strict=True)):
            fj.append(j)
            ff.append(f)
            nrm.append(nv)
            off.append(ov)
            kind.append(kv)
    fj = np.array(fj)
    nrm = np.array(nrm)
    off = np.array(off)
    kind = np.array(kind)
    nface = len(fj)
    keep = np.ones((nface, _NC), dtype=bool)
    # control points fixed by the boundary conditions: the end point at rest; with a
    # boundary velocity P_i = P_0 + i v T / 7, inside by the end caps (_end_caps)
    keep[fj == 0, :_BC_ORDER + 1] = False
    keep[fj == m - 1, DEGREE - _BC_ORDER:] = False
    merged = np.zeros(nface, dtype=bool)
    for k in range(nface):
        j = fj[k]
        if j > 0 and _same_face(nrm[k], off[k], segs[j - 1]):
            keep[k, 0] = False
        if kind[k] == 2 and j < m - 1 and segs[j + 1].offsets[0] == -off[k] and \
                np.array_equal(segs[j + 1].normals[0], -nrm[k]):
            merged[k] = True
    kf, ki = np.nonzero(keep)
    nrows = len(kf)
    lo0 = np.full(nrows, -np.inf)
    eq_knot = merged[kf] & (ki == DEGREE)
    lo0[eq_knot] = off[kf[eq_knot]]
    base_col = 2 * fj[kf] * _NC + ki
    loc = np.concatenate([np.arange(nrows), np.arange(nrows)])
    col = np.concatenate([base_col, base_col + _NC])
    val = np.concatenate([nrm[kf, 0], nrm[kf, 1]])
    rb.add(loc, col, val, n_rows=nrows, bounds=((lo0, 0.0, 0, 0.0),
                                                (off[kf], 0.0, 0, 0.0)),
           tighten=(1e-4 * width, 0.0))

def _polygon_rows(rb: _RowBuilder, segs: list[_Seg], faces: np.ndarray, r: int,
                  bound: float) -> None:
    """Rows ``n_f · (Δ^r P_j)_i <= bound cos(half_f) T_j^r / perm(7, r)`` for every piece
    ``j``, face ``f`` of the polygon (``faces``: (angle, cos(half)) relative to the piece's
    heading for speed, absolute for acceleration) and derivative control point ``i``."""
    m = len(segs)
    coef = derivative_matrix(DEGREE, r)[0][: r + 1] / math.perm(DEGREE, r)   # Δ^r weights
    npts = DEGREE + 1 - r
    heading = np.array([s.heading for s in segs]) if r == 1 else np.zeros(m)
    ang = heading[:, None] + faces[None, :, 0]                 # (m, F)
    nf = len(faces)
    jj, ff, ii = np.meshgrid(np.arange(m), np.arange(nf), np.arange(npts), indexing="ij")
    jj, ff, ii = jj.ravel(), ff.ravel(), ii.ravel()
    # derivative control points fixed by the boundary conditions (the boundary velocity,
    # zero acceleration): constant rows, checked before (infeasible_boundary)
    fixed = ((jj == 0) & (ii <= _BC_ORDER - r)) | \
        ((jj == m - 1) & (ii >= npts - 1 - _BC_ORDER + r))
    jj, ff, ii = jj[~fixed], ff[~fixed], ii[~fixed]
    nrows = len(jj)
    locs, cols, vals = [], [], []
    for d, trig in ((0, np.cos), (1, np.sin)):
        comp = trig(ang[jj, ff])
        for t in range(r + 1):
            locs.append(np.arange(nrows))
            cols.append((2 * jj + d) * _NC + ii + t)
            vals.append(coef[t] * comp)
    hi1 = bound * faces[ff, 1] / math.perm(DEGREE, r)
    rb.add(np.concatenate(locs), np.concatenate(cols), np.concatenate(vals),
           n_rows=nrows, bounds=((-np.inf, 0.0, 0, 0.0), (0.0, hi1, jj, float(r))),
           tighten=(0.0, 1e-4))

# indices -------------------------------------------------------------------------
