r"""Structured derivatives of the multiple-shooting NLP, with compiled per-interval kernels.

CasADi's own Hessian of the expanded NLP differentiates one large ``SX`` graph (seconds to
build for a quadrotor with ``N = 100``) and evaluates it on its virtual machine, about 16 ms
per IPOPT iteration.  The NLP is a sum over intervals, so its Lagrangian Hessian and
constraint Jacobian are sums of small per-interval blocks:

.. math::

    \nabla^2 L = \sum_k S_k^\top H_k S_k + H_\text{rest},
    \qquad \nabla g = \text{rows of } J_k S_k,

with ``S_k`` selecting interval ``k``'s variables ``(x_k, x_{k+1}, u_k, h)``, ``h = T / N``.
This module builds ``H_k`` and ``J_k`` once symbolically (a few thousand operations each),
compiles them to C with the system's C compiler when there is one (cached on disk by the hash
of the generated source, so a vehicle's kernels compile once per machine), maps them over the
``N`` intervals and scatters their values into the global sparse matrices with constant
sparse matrices.  The zones' risk stays an uncompiled ``SX`` kernel (its code depends on the
zones), as does the small rest (input-rate regulariser, yaw term, quaternion norm).

The result is the same matrices as CasADi's own (tests compare them entry by entry), at about
a twentieth of the evaluation time and a tenth of the build time.  Set ``RISKOPT_COMPILE=0``
to skip the compiler (the kernels then run on CasADi's virtual machine, still structured) and
``RISKOPT_CACHE_DIR`` to move the cache (default ``$XDG_CACHE_HOME/riskopt`` or
``~/.cache/riskopt``).
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

logger = logging.getLogger(__name__)


_LOCK = threading.Lock()
_LOADED: dict[str, object] = {}     # shared object path -> loaded functions (per process)


_FLAGS = ("-O1", "-fPIC", "-shared")


def cache_dir() -> Path:
    """Folder of the compiled kernels (``RISKOPT_CACHE_DIR`` or the user's cache folder)."""
    env = os.environ.get("RISKOPT_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "riskopt"


def _compiler() -> str | None:
    if os.environ.get("RISKOPT_COMPILE", "1").strip().lower() in ("0", "no", "false", "off"):
        return None
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def compiled(funcs: list, tag: str) -> list:
    """Compiled copies of CasADi functions (same names, inputs and outputs), or the originals.

    The C source of ``funcs`` is hashed; the shared object lives in :func:`cache_dir` under
    that hash, so it is compiled once per machine and loaded afterwards.  Any failure (no
    compiler, a read-only cache, a compiler error) logs and returns ``funcs`` unchanged: the
    result is the same, only slower.
    """
    import casadi as ca

    cc = _compiler()
    if cc is None:
        return funcs
    try:
        cg = ca.CodeGenerator(f"{tag}.c", {"with_header": False})
        for f in funcs:
            cg.add(f)
        src = cg.dump()
        digest = hashlib.sha256((src + " ".join(_FLAGS) + sys.platform).encode()).hexdigest()[:20]
        folder = cache_dir() / "kernels"
        so = folder / f"{tag}-{digest}.so"
        with _LOCK:
            if str(so) in _LOADED:
                return _LOADED[str(so)]  # type: ignore[return-value]
            if not so.exists():
                folder.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryDirectory(dir=folder) as tmp:
                    c_file = Path(tmp) / f"{tag}.c"
                    c_file.write_text(src)
                    out = Path(tmp) / "k.so"
                    proc = subprocess.run([cc, *_FLAGS, str(c_file), "-o", str(out), "-lm"],
                                          capture_output=True, text=True, timeout=600)
                    if proc.returncode != 0:
                        raise RuntimeError(proc.stderr[-2000:])
                    os.replace(out, so)      # atomic: concurrent builders agree
                logger.info("compiled %s kernels into %s", tag, so)
            loaded = [ca.external(f.name(), str(so)) for f in funcs]
            _LOADED[str(so)] = loaded
            return loaded
    except Exception as exc:  # any failure falls back to the same functions, uncompiled
        logger.info("kernels %s not compiled (%s); using CasADi's virtual machine", tag,
                    str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        return funcs


def _triplets(sp) -> tuple[np.ndarray, np.ndarray]:
    r, c = sp.get_triplet()
    return np.asarray(r, dtype=np.int64), np.asarray(c, dtype=np.int64)


class _Scatter:
    """Collects (global row, global column, source index, factor) and builds the matrices."""

    def __init__(self, n_rows: int, n_cols: int, *, triu: bool):
        self.n_rows, self.n_cols, self.triu = n_rows, n_cols, triu
        self.parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]] = []

    def add(self, rows: np.ndarray, cols: np.ndarray, src: np.ndarray, fac: np.ndarray,
            n_src: int) -> int:
        """Register one source vector of length ``n_src``; returns its slot."""
        if self.triu:
            rows, cols = np.minimum(rows, cols), np.maximum(rows, cols)
        self.parts.append((rows, cols, src, fac, n_src))
        return len(self.parts) - 1

    def build(self):
        """(global sparsity, [scatter matrix per source])."""
        import casadi as ca

        allr = np.concatenate([p[0] for p in self.parts])
        allc = np.concatenate([p[1] for p in self.parts])
        key = allc * self.n_rows + allr
        uniq = np.unique(key)                   # column-major order = CasADi's nonzero order
        ur, uc = uniq % self.n_rows, uniq // self.n_rows
        sp = ca.Sparsity.triplet(self.n_rows, self.n_cols, ur.tolist(), uc.tolist())
        sr, sc = _triplets(sp)
        order = sc * self.n_rows + sr
        assert np.array_equal(order, uniq)
        mats = []
        for rows, cols, src, fac, n_src in self.parts:
            nz = np.searchsorted(uniq, cols * self.n_rows + rows)
            A = ca.DM(ca.Sparsity.triplet(len(uniq), n_src, nz.tolist(), src.tolist()),
                      fac.astype(float))
            mats.append(A)
        return sp, mats


def build_derivatives(*, quad: bool, N: int, nx: int, nu: int, steps_fn, path_fn,
                      herm_fn, power_fn, risk_fn, n_path: int, n_mid: int, n_herm: int,
                      n_w: int, n_g: int, i_T: int, i_C: int, free_q0: bool, p_idx: dict,
                      yaw_scale: float, u_scale: np.ndarray, n_p: int, compile_tag: str):
    """``(hess_lag, jac_g)`` Functions for nlpsol, built from per-interval kernels.

    ``steps_fn(x, u, h) -> (x_next, mids)``, ``path_fn(x1, u)``, ``herm_fn(x, x1, h)``,
    ``power_fn(u)`` and ``risk_fn(x, x1, h, p)`` are the NLP's own SX functions; the layout
    arguments say where each block sits in the variable and constraint vectors (see
    :class:`riskopt.trajopt.ocp.transcription.MultipleShooting`).
    """
    import casadi as ca

    n_rot = 3 if quad else 0
    # ---------------------------------------------------------------- the dynamics kernel
    xa = ca.SX.sym("xa", nx)
    xb = ca.SX.sym("xb", nx)
    u = ca.SX.sym("u", nu)
    h = ca.SX.sym("h")
    z = ca.vertcat(xa, xb, u, h)               # ascending global order for every interval
    xn, mid = steps_fn(xa, u, h)
    parts = [xn - xb, path_fn(xb, u)]
    if n_mid:
        parts.append(mid)
    parts.append(herm_fn(xa, xb, h))
    if quad:
        parts.append(xb[10:13] * h)
    gD = ca.vertcat(*parts)
    nD = gD.shape[0]
    lam = ca.SX.sym("lam", nD)
    lamE = ca.SX.sym("lamE")
    LD = ca.dot(lam, gD) + lamE * power_fn(u) * h
    HD = ca.triu(ca.hessian(LD, z)[0])
    JD = ca.jacobian(gD, z)
    f_hD = ca.Function(f"{compile_tag}_hess", [z, lam, lamE], [HD.nz[:]])
    f_jD = ca.Function(f"{compile_tag}_jac", [z], [JD.nz[:]])
    f_hD, f_jD = compiled([f_hD, f_jD], compile_tag)

    # ------------------------------------------------------------------- the risk kernel
    xr = ca.vertcat(xa, xb, h)
    pp = ca.SX.sym("p", n_p)
    mu = ca.SX.sym("mu")
    rows = risk_fn(xa, xb, h, pp)
    HR = ca.triu(ca.hessian(-mu * rows, xr)[0])
    JR = ca.jacobian(-rows, xr)
    f_hR = ca.Function("risk_hess", [xr, pp, mu], [HR.nz[:]])
    f_jR = ca.Function("risk_jac", [xr, pp], [JR.nz[:]])

    # ---------------------------------------------------------------- global index maps
    ks = np.arange(N)
    zidx = np.concatenate([ks[:, None] * nx + np.arange(nx),
                           (ks[:, None] + 1) * nx + np.arange(nx),
                           nx * (N + 1) + ks[:, None] * nu + np.arange(nu),
                           np.full((N, 1), i_T)], axis=1)            # (N, nz)
    nzD = zidx.shape[1]
    zfac = np.ones(nzD)
    zfac[-1] = 1.0 / N                                                # d h / d T
    ridx = np.concatenate([zidx[:, :2 * nx], zidx[:, -1:]], axis=1)   # (x_k, x_{k+1}, h)
    rfac = np.concatenate([zfac[:2 * nx], zfac[-1:]])
    off_path = nx * N
    off_mid = off_path + n_path * N
    off_herm = off_mid + n_mid * N
    off_rot = off_herm + n_herm * N
    off_crow = off_rot + n_rot * N
    blocks = [(0, nx), (off_path, n_path)] + ([(off_mid, n_mid)] if n_mid else []) \
        + [(off_herm, n_herm)] + ([(off_rot, n_rot)] if quad else [])
    grow = np.concatenate([off + ks[:, None] * n + np.arange(n) for off, n in blocks],
                          axis=1)                                     # (N, nD)
    assert grow.shape[1] == nD

    def expand(sp, ridx_local, cidx_local, fac_r, fac_c, n_local):
        """Global (row, col, src, factor) of a per-interval kernel's nonzeros."""
        r, c = _triplets(sp)
        R = ridx_local[:, r]                                          # (N, nnz)
        C = cidx_local[:, c]
        src = (ks[:, None] * n_local + np.arange(n_local)).ravel()
        return R.ravel(), C.ravel(), src, np.tile(fac_r[r] * fac_c[c], N)

    # ------------------------------------------------------------------------- Hessian
    hs = _Scatter(n_w, n_w, triu=True)
    nnz = HD.sparsity().nnz()
    sD = hs.add(*expand(HD.sparsity(), zidx, zidx, zfac, zfac, nnz), nnz * N)
    nnzr = HR.sparsity().nnz()
    sR = hs.add(*expand(HR.sparsity(), ridx, ridx, rfac, rfac, nnzr), nnzr * N)
    # the rest: input-rate regulariser, yaw term, quaternion norm (quadratic, small)
    ws = ca.SX.sym("w", n_w)
    ps = ca.SX.sym("p", n_p)
    lf = ca.SX.sym("lf")
    lq = ca.SX.sym("lq")
    Xs = ca.reshape(ws[: nx * (N + 1)], nx, N + 1)
    Us = ca.reshape(ws[nx * (N + 1): nx * (N + 1) + nu * N], nu, N)
    rest = 0
    if N > 1:
        dU = (Us[:, 1:] - Us[:, :-1]) / ca.DM(u_scale)
        rest = rest + ps[p_idx["reg"]] * ca.sumsqr(dU)
    if quad:
        rest = rest + ps[p_idx["yaw"]] * ca.sumsqr(Xs[12, :]) / yaw_scale
    Lrest = lf * rest
    if free_q0 and quad:
        Lrest = Lrest + lq * ca.sumsqr(Xs[6:10, 0])
    HE = ca.triu(ca.hessian(Lrest, ws)[0])
    f_hE = ca.Function("rest_hess", [ws, ps, lf, lq], [HE.nz[:]])
    er, ec = _triplets(HE.sparsity())
    nnze = len(er)
    sE = hs.add(er, ec, np.arange(nnze), np.ones(nnze), nnze) if nnze else None
    hsp, hmats = hs.build()

    W = ca.MX.sym("x", n_w)
    P = ca.MX.sym("p", n_p)
    LF = ca.MX.sym("lam_f")
    LG = ca.MX.sym("lam_g", n_g)
    Xm = ca.reshape(W[: nx * (N + 1)], nx, N + 1)
    Um = ca.reshape(W[nx * (N + 1): nx * (N + 1) + nu * N], nu, N)
    Tm = W[i_T]
    Zm = ca.vertcat(Xm[:, 0:N], Xm[:, 1:N + 1], Um, ca.repmat(Tm / N, 1, N))
    lam_blocks = [ca.reshape(LG[off: off + n * N], n, N) for off, n in blocks]
    LamD = ca.vertcat(*lam_blocks)
    lamE = LF * P[p_idx["js"]] * P[p_idx["we"]]
    hD_vals = f_hD.map(N)(Zm, LamD, lamE)
    Zr = ca.vertcat(Xm[:, 0:N], Xm[:, 1:N + 1], ca.repmat(Tm / N, 1, N))
    MU = ca.reshape(LG[off_crow: off_crow + N], 1, N)
    hR_vals = f_hR.map(N)(Zr, P, MU)
    vals = ca.mtimes(hmats[sD], ca.vec(hD_vals)) + ca.mtimes(hmats[sR], ca.vec(hR_vals))
    if sE is not None:
        lq_m = LG[n_g - 1] if (free_q0 and quad) else ca.MX(0)
        vals = vals + ca.mtimes(hmats[sE], f_hE(W, P, LF, lq_m))
    hess = ca.Function("nlp_hess_l", [W, P, LF, LG], [ca.MX(hsp, vals)],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])

    # ------------------------------------------------------------------------ Jacobian
    js = _Scatter(n_g, n_w, triu=False)
    nnzj = JD.sparsity().nnz()
    jD_slot = js.add(*expand(JD.sparsity(), grow, zidx, np.ones(nD), zfac, nnzj), nnzj * N)
    crow = (off_crow + ks)[:, None]
    nnzjr = JR.sparsity().nnz()
    jR_slot = js.add(*expand(JR.sparsity(), crow, ridx, np.ones(1), rfac, nnzjr), nnzjr * N)
    # constant entries: d crow_k / d C_k = -1, d / d C_{k+1} = +1
    c_rows = np.concatenate([off_crow + ks, off_crow + ks])
    c_cols = np.concatenate([i_C + ks, i_C + ks + 1])
    c_vals = np.concatenate([-np.ones(N), np.ones(N)])
    jC_slot = js.add(c_rows, c_cols, np.arange(2 * N), np.ones(2 * N), 2 * N)
    if free_q0 and quad:
        q_cols = 6 + np.arange(4)
        jQ_slot = js.add(np.full(4, n_g - 1), q_cols, np.arange(4), np.full(4, 2.0), 4)
    jsp, jmats = js.build()
    jvals = (ca.mtimes(jmats[jD_slot], ca.vec(f_jD.map(N)(Zm)))
             + ca.mtimes(jmats[jR_slot], ca.vec(f_jR.map(N)(Zr, P)))
             + ca.mtimes(jmats[jC_slot], ca.DM(c_vals)))
    if free_q0 and quad:
        jvals = jvals + ca.mtimes(jmats[jQ_slot], W[6:10])
    jac = ca.Function("nlp_jac_g_struct", [W, P], [ca.MX(jsp, jvals)], ["x", "p"],
                      ["jac_g_x"])
    return hess, jac
