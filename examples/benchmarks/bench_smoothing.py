"""Benchmark: OSQP smoothing of an Algorithm 2 path (20 arcs) for the rpg-quad.

Targets (issue 6): the whole :func:`riskopt.trajopt.smoothing.smooth` call (segmentation, the
time-allocation loop of QP solves -- stretching to the vehicle limits, then compressing where
they have slack, and certifying the result --, flatness, the trajectory) in <= 0.5 s, on the
path :func:`riskopt.bug_path` (``mode="paper"``, Algorithm 2) plans through a seeded layout of
20 zones (:func:`zone_layout`).  The same call with ``verify=True`` (re-simulation by
``solve_ivp`` inside the loop) is timed too, without a target.

Baseline, in the same run: the same QP written in cvxpy (:func:`cvxpy_qp`, from the documented
math, not from the module's matrices) and solved by CLARABEL (:func:`solve_cvxpy`: the
oracle's ladder: 1e-12, then 1e-10, a stronger static regularisation, no equilibration, until
one is optimal), once for every allocation the smoother's
loop solved -- recorded from that run, each rebuilt and solved in cvxpy (a certification
re-solve of an allocation is not repeated: an interior-point solve carries its own duality
gap).  Its time is reported whole (``baseline s``: building the model, cvxpy's
canonicalisation, CLARABEL), as CLARABEL's own share (``solver_s``: every try of the ladder)
and as the share of the tries that answered (``answer_s``: CLARABEL had it known the settings
that work upfront), each with its ratio to our whole call, so no ratio flatters.

Time optimality (no wall-time target; the flight durations are the result): the paper study's
cruise at 8 m/s -- a 424 m straight against the trapezoid bound ``L / v + v / a`` (speed ``v``,
the vehicle's horizontal acceleration capability ``a``; no flight from hover to hover is
faster), and the Fig. 10 safest path (444 m, zero risk with a 3 m corridor) for the rpg-quad and
a swarmlab-quad allowed 8.5 m/s.

Run ``python examples/benchmarks/bench_smoothing.py [--quick]``; ``run(quick)`` returns the rows.
"""

from __future__ import annotations

import math
import re
import sys
import time
import warnings
from pathlib import Path as FsPath
from typing import NamedTuple

import numpy as np

sys.path.insert(0, str(FsPath(__file__).resolve().parent))

from _common import format_table, median_time, row

from riskopt.geometry import Path, Straight
from riskopt.zones import ZoneSet

# ----------------------------------------------------------------------------- the path


def zone_layout(n_zones: int = 20, *, clearance: float = 2.0, seed: int = 0,
                spacing: float = 40.0) -> tuple[ZoneSet, np.ndarray, np.ndarray]:
    """``n_zones`` disjoint zones strung along ST, and S, T.

    Zone ``i`` is centred at ``(spacing (i + 1/2), y_i)``, radius in [8, 14] m, ``|y_i|``
    between 0.2 and 0.7 of ``r_i + clearance`` with alternating signs (so the detours weave);
    ST runs along ``y = 0`` from ``(0, 0)`` to ``(spacing n, 0)``, through every zone.  The
    circles inflated by ``clearance`` stay disjoint (radius <= 16 m at 40 m spacing).

    Examples
    --------
    >>> zones, s, t = zone_layout(3, seed=1)
    >>> len(zones), t.tolist()
    (3, [120.0, 0.0])
    """
    rng = np.random.default_rng(seed)
    radii = rng.uniform(8.0, 14.0, n_zones)
    ys = np.array([(-1) ** i * rng.uniform(0.2, 0.7) * (radii[i] + clearance)
                   for i in range(n_zones)])
    centers = np.column_stack([spacing * (np.arange(n_zones) + 0.5), ys])
    return (ZoneSet.from_circles(centers, radii), np.array([0.0, 0.0]),
            np.array([spacing * n_zones, 0.0]))


def algorithm2_path(n_zones: int = 20, *, clearance: float = 2.0, seed: int = 0,
                    spacing: float = 40.0) -> tuple[Path, ZoneSet]:
    """Algorithm 2 (:func:`riskopt.bug_path`, ``mode="paper"``) through :func:`zone_layout`,
    the circles followed at ``r + clearance``: each detour leaves ST where it enters the
    inflated circle (a corner) and follows the shorter arc to where ST leaves it, so the path
    has ``n_zones`` arcs and keeps the clearance from every zone (zero risk).

    Examples
    --------
    >>> path, zones = algorithm2_path(3, seed=1)
    >>> len(path.arcs), len(zones)
    (3, 3)
    """
    from riskopt import bug_path

    zones, s, t = zone_layout(n_zones, clearance=clearance, seed=seed, spacing=spacing)
    res = bug_path(zones, s, t, mode="paper", clearance=clearance)
    if res.status.value != "zero-risk" or len(res.path.arcs) != n_zones:
        raise RuntimeError(f"the layout gave {res.status.value} with {len(res.path.arcs)} "
                           f"arcs, not a zero-risk path with {n_zones}")
    return res.path, zones


# ----------------------------------------------------------------------------- cvxpy oracle


def _bernstein(n: int, tau: np.ndarray) -> np.ndarray:
    t = np.asarray(tau, dtype=float)[:, None]
    i = np.arange(n + 1)[None, :]
    return np.array([math.comb(n, k) for k in range(n + 1)])[None, :] * t ** i * (1 - t) ** (n - i)


def _diff(n: int, r: int) -> np.ndarray:
    """Control points (n+1) -> those of the r-th derivative in tau: n!/(n-r)! Δ^r."""
    d = np.eye(n + 1)
    for _ in range(r):
        d = d[1:] - d[:-1]
    return math.perm(n, r) * d


def _polygon_faces(vertex_angles: np.ndarray) -> list[tuple[float, float]]:
    """(normal angle, distance) of the faces of the polygon with unit-circle vertices."""
    out = []
    k = len(vertex_angles)
    for f in range(k):
        a, b = vertex_angles[f], vertex_angles[(f + 1) % k]
        if b < a:
            b += 2 * math.pi
        out.append((0.5 * (a + b), math.cos(0.5 * (b - a))))
    return out


#: speed polygon vertices, degrees from the piece's heading (riskopt.trajopt.smoothing docs)
SPEED_POLYGON = np.radians([-150.0, -90.0, -45.0, -12.0, 12.0, 45.0, 90.0, 150.0])


def cvxpy_qp(result, start, end, *, start_velocity=(0.0, 0.0), end_velocity=(0.0, 0.0),
             durations=None):
    """The smoothing QP of ``result``'s final durations (or of ``durations``: another
    allocation of the same pieces, as the smoother's loop tried), written in cvxpy.

    Decision variables: the offsets of the Bézier control points of x and y per piece from
    ``result.corridor.reference`` (so that the solver sees numbers of the corridor's size, not
    of the path's coordinates).  Objective:
    ``∫|p⁽ᵏ⁾|² dt + eps ∫|p - r|² dt`` by Gauss-Legendre quadrature (exact for these degrees);
    constraints: continuity of derivatives 0..5 at the joints, derivatives 0..4 at the ends
    (position, the given velocity, zero acceleration, jerk and snap), every control point of
    piece ``j`` in its corridor polygon, the speed control points ``7 ΔP / T`` in the 8-face
    polygon about the piece's heading scaled to ``v_max``, and, with ``a_max``, the acceleration
    control points ``42 Δ²P / T²`` in the regular octagon scaled to ``a_max``.  The objective
    is divided by ``result``'s value so that the solver sees numbers near 1.  The tie-breaker
    weight ``eps`` is ``result.regularization`` (for other durations the smoother's own weight
    differs a little: the same QP up to that 1e-9 term).

    Returns ``(problem, DX, DY, scale)``, ``DX, DY`` the offset variables (m, 8):
    ``problem.value * scale`` is the optimum.
    """
    import cvxpy as cp
    from scipy import sparse

    n = 7
    order = result.objective_kind.order
    dur = np.asarray(result.polynomial.durations if durations is None else durations,
                     dtype=float)
    m = len(dur)
    if len(result.polynomial.durations) != m:
        raise ValueError(f"durations: {m} given for {len(result.polynomial.durations)} pieces")
    cor = result.corridor
    ref = np.asarray(cor.reference)
    DX = cp.Variable((m, n + 1))
    DY = cp.Variable((m, n + 1))
    X = ref[:, :, 0] + DX
    Y = ref[:, :, 1] + DY
    cons = []
    # (rows scaled by T^r / perm(7, r) so that their coefficients are of order 1)
    for r in range(6):
        d = _diff(n, r) / math.perm(n, r)
        for j in range(m - 1):
            tb = 0.5 * (dur[j] + dur[j + 1])
            for V in (X, Y):
                cons.append((tb / dur[j]) ** r * (d[-1] @ V[j])
                            == (tb / dur[j + 1]) ** r * (d[0] @ V[j + 1]))
    for r in range(5):
        d = _diff(n, r) / math.perm(n, r)
        for V, k in ((X, 0), (Y, 1)):
            v0 = start[k] if r == 0 else (start_velocity[k] if r == 1 else 0.0)
            v1 = end[k] if r == 0 else (end_velocity[k] if r == 1 else 0.0)
            cons.append(d[0] @ V[0] == v0 * dur[0] ** r / math.perm(n, r))
            cons.append(d[-1] @ V[m - 1] == v1 * dur[m - 1] ** r / math.perm(n, r))
    # corridor polygons
    for j in range(m):
        f = cor.kinds[j] >= 0
        nx, ny, off = cor.normals[j, f, 0], cor.normals[j, f, 1], cor.offsets[j, f]
        normals = np.column_stack([nx, ny])
        cons.append(normals @ cp.vstack([X[j], Y[j]]) <= np.outer(off, np.ones(n + 1)))
    d1 = _diff(n, 1)
    if result.v_max is not None:
        for j in range(m):
            for ang, dist in _polygon_faces(SPEED_POLYGON):
                a = cor.headings[j] + ang
                cons.append(math.cos(a) * (d1 @ X[j]) + math.sin(a) * (d1 @ Y[j])
                            <= result.v_max * dist * dur[j])
    if result.a_max is not None:
        d2 = _diff(n, 2)
        octagon = 2 * math.pi * np.arange(8) / 8
        for j in range(m):
            for ang, dist in _polygon_faces(octagon):
                cons.append(math.cos(ang) * (d2 @ X[j]) + math.sin(ang) * (d2 @ Y[j])
                            <= result.a_max * dist * dur[j] ** 2)
    # objective by Gauss-Legendre quadrature, assembled as sparse linear maps of the variables
    xg, wg = np.polynomial.legendre.leggauss(8)
    tau, wq = 0.5 * (xg + 1), 0.5 * wg
    e_k = _bernstein(n - order, tau) @ _diff(n, order)          # (8, 8)
    e_0 = _bernstein(n, tau)
    blocks_k = [np.sqrt(wq * dur[j])[:, None] * e_k / dur[j] ** order for j in range(m)]
    blocks_0 = [np.sqrt(wq * dur[j])[:, None] * e_0 for j in range(m)]
    mk = sparse.block_diag(blocks_k, format="csr")
    m0 = sparse.block_diag(blocks_0, format="csr")
    eps = float(result.regularization)
    scale = max(float(result.objective), 1e-300)
    dxv, dyv = cp.vec(DX.T, order="F"), cp.vec(DY.T, order="F")
    obj = cp.sum_squares(mk @ ref[:, :, 0].ravel() + mk @ dxv) + \
        cp.sum_squares(mk @ ref[:, :, 1].ravel() + mk @ dyv)
    if eps > 0:
        obj = obj + eps * (cp.sum_squares(m0 @ dxv) + cp.sum_squares(m0 @ dyv))
    problem = cp.Problem(cp.Minimize(obj / scale), cons)
    return problem, DX, DY, scale


class CvxpySolution(NamedTuple):
    """What :func:`solve_cvxpy` found."""

    value: float              # CLARABEL's optimum of cvxpy_qp
    ours: float               # the same objective at the smoother's control points (final QP)
    control_points: np.ndarray | None    # CLARABEL's control points (m, 8, 2)
    status: str
    residual: float           # largest violation of cvxpy_qp's constraints by ours, m (nan
    #                           for other durations)
    wall_s: float             # building the model, canonicalisation and solves
    solver_s: float           # CLARABEL's own time, every try of the ladder included
    answer_s: float           # ... of the try that answered alone (the settings known upfront)


def solve_cvxpy(result, start, end, *, durations=None, **kw) -> CvxpySolution:
    """Build and solve :func:`cvxpy_qp` with CLARABEL, and, for ``result``'s own durations,
    evaluate its objective and constraint residuals at ``result``'s control points.

    CLARABEL is asked for 1e-12 (gap and feasibility): its default 1e-8 stops about 1e-3 from
    the optimum of such an ill-conditioned QP."""
    import cvxpy as cp

    t0 = time.perf_counter()
    problem, DX, DY, scale = cvxpy_qp(result, start, end, durations=durations, **kw)
    ref = np.asarray(result.corridor.reference)
    solver_s, answer_s = 0.0, math.nan
    with warnings.catch_warnings():
        # asked for 1e-12, CLARABEL may stop near 1e-10 and say "optimal_inaccurate"; a run
        # that stops at its iteration limit may leave overflowing iterates
        warnings.simplefilter("ignore", UserWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        # at 1e-12 its equilibration can stall on a fast allocation's wide range of row
        # scales (NumericalError, or the iteration limit): then 1e-10, then a stronger static
        # regularisation, then no equilibration (slower, but it gets there)
        tries = (dict(tol=1e-12), dict(tol=1e-10), dict(tol=1e-10,
                                                      static_regularization_constant=1e-7),
                 dict(tol=1e-12, equilibrate_enable=False))
        for kw_ in tries:
            tol = kw_.pop("tol")
            t_try = time.perf_counter()
            try:
                problem.solve(solver="CLARABEL", tol_gap_abs=tol, tol_gap_rel=tol,
                              tol_feas=tol, max_iter=500, **kw_)
            except cp.error.SolverError:
                # (no solver statistics: the try's wall time, canonicalisation included)
                solver_s += time.perf_counter() - t_try
                continue
            answer_s = float(problem.solver_stats.solve_time or 0.0)
            solver_s += answer_s
            if problem.status in ("optimal", "optimal_inaccurate"):
                break
    wall = time.perf_counter() - t0
    value = float(problem.value) * scale if problem.value is not None else math.nan
    cps = ref + np.stack([DX.value, DY.value], axis=-1) if DX.value is not None else None
    ours, residual = math.nan, math.nan
    if durations is None:
        DX.value = np.asarray(result.control_points[:, :, 0]) - ref[:, :, 0]
        DY.value = np.asarray(result.control_points[:, :, 1]) - ref[:, :, 1]
        ours = float(problem.objective.value) * scale
        residual = max(float(np.max(c.violation())) for c in problem.constraints)
    return CvxpySolution(value, ours, cps, problem.status, residual, wall, solver_s, answer_s)


def allocations(fn):
    """``fn()`` (a :func:`~riskopt.trajopt.smoothing.smooth` call) and the distinct piece
    durations its QPs were built for, in order (every QP solve of the loop; a certification
    re-solves one of them)."""
    from riskopt.trajopt import smoothing as sm

    seen: list[np.ndarray] = []
    keys: set[bytes] = set()
    original = sm._QP.matrices

    def spy(self, dur):
        d = np.array(dur, dtype=float)
        if d.tobytes() not in keys:
            keys.add(d.tobytes())
            seen.append(d)
        return original(self, dur)

    sm._QP.matrices = spy
    try:
        out = fn()
    finally:
        sm._QP.matrices = original
    return out, seen


# ----------------------------------------------------------------------------- benchmark


def run(quick: bool = False) -> list[dict]:
    """Benchmark rows (see ``_common.row``)."""
    from riskopt.trajopt import smoothing as sm

    repeats = 3 if quick else 7
    clearance = 2.0
    path, zones = algorithm2_path(20, clearance=clearance)
    size = f"{len(path.arcs)} arcs, {len(path.pieces)} pieces"
    rows = []

    def call(**kw):
        return sm.smooth(path, "rpg-quad", corridor=clearance, **kw)

    med, res = median_time(call, repeats=repeats)
    start, end = path.start, path.end
    # every allocation the loop solved, through cvxpy (one run of the loop, recorded)
    _, allocs = allocations(call)
    base, final = [], None
    for d in allocs:
        if final is None and np.array_equal(d, res.durations):
            final = solve_cvxpy(res, start, end)       # the result's: residuals, objective
            base.append(final)
        else:
            base.append(solve_cvxpy(res, start, end, durations=d))
    if final is None:
        raise RuntimeError("the result's durations are not among the loop's allocations")
    wall = sum(b.wall_s for b in base)
    solver = sum(b.solver_s for b in base)
    answer = sum(b.answer_s for b in base)
    rel = (final.ours - final.value) / abs(final.value)
    rows.append(row("smooth: Algorithm 2 path (bug_path, paper mode), rpg-quad", size, med,
                    wall, 0.5, status=res.status.value, iterations=res.iterations,
                    cvxpy_qps=len(base), solver_s=round(solver, 3),
                    solver_ratio=round(solver / med, 2), answer_s=round(answer, 3),
                    answer_ratio=round(answer / med, 2), pieces=res.polynomial.n_pieces,
                    duration_s=round(res.duration, 2), certified=res.certified,
                    objective_rel_diff=f"{rel:.1e}", residual_m=f"{final.residual:.1e}",
                    cvxpy_status=final.status))
    med_v, res_v = median_time(lambda: call(verify=True), repeats=max(1, repeats // 3))
    rows.append(row("smooth(verify=True): the same, re-simulated in the loop", size, med_v,
                    None, None, status=res_v.status.value, iterations=res_v.iterations,
                    duration_s=round(res_v.duration, 2),
                    verified=bool(res_v.report is not None and res_v.report.ok)))

    # the time weight: the best global scale, then descent on every piece's duration
    rho = 7.0 * res.objective / res.duration      # J and rho T of the same size
    med_w, res_w = median_time(lambda: call(time_weight=rho), repeats=max(1, repeats // 3))
    gain = re.search(r"J \+ rho T ([0-9.]+) % below", res_w.message)
    rows.append(row("smooth(time_weight=7 J/T): per-piece descent on J + rho T", size, med_w,
                    None, None, status=res_w.status.value, iterations=res_w.iterations,
                    duration_s=round(res_w.duration, 2),
                    descent_gain=f"{gain.group(1)} %" if gain else "-"))

    # one QP (the final allocation): OSQP + exact finisher, cold, vs cvxpy + CLARABEL
    def one_qp():
        # the smoother's own pieces and polygons for this path (as smooth() builds them)
        _, segs, _ = sm._pieces(path, res.trajectory.model, clearance, res.v_max, None,
                                np.zeros(2), np.zeros(2), 30.0, 0.0)
        qp = sm._QP(segs, 4, start, end, np.zeros(2), np.zeros(2), res.v_max, None,
                    width=clearance, regularization=sm._REGULARIZATION)
        return qp.solve(np.asarray(res.durations))

    t_ours, sol = median_time(one_qp, repeats=repeats)
    again = [final] + [solve_cvxpy(res, start, end) for _ in range(0 if quick else 2)]
    rows.append(row("one QP: OSQP + active-set finisher vs cvxpy/CLARABEL",
                    f"{res.polynomial.n_pieces} pieces", t_ours,
                    float(np.median([b.wall_s for b in again])), None,
                    solver_s=round(float(np.median([b.solver_s for b in again])), 3),
                    answer_s=round(float(np.median([b.answer_s for b in again])), 3),
                    certified=sol.certified, cvxpy_status=final.status))

    # time optimality at the study's cruise speed
    rows.extend(cruise_rows(repeats))
    return rows


def cruise_rows(repeats: int = 3) -> list[dict]:
    """Rows of the time-optimality cases at 8 m/s (module docstring): median wall time, the
    flight's duration and peak speed, and for the straight its trapezoid bound."""
    from riskopt.planners import safest_path
    from riskopt.problem import load_problem
    from riskopt.trajopt import smoothing as sm
    from riskopt.trajopt.vehicles import vehicle

    v = 8.0
    root = FsPath(__file__).resolve().parents[2]
    pb = load_problem(root / "problems" / "paper-fig10-overlap.yaml")
    s, g = pb.endpoints()
    paper = safest_path(pb.zones, s, g, clearance=3.0).path
    straight = Path([Straight([0, 0], [424, 0])])
    out = []
    for name, path, veh, kw in (
            ("424 m straight, rpg-quad", straight, "rpg-quad", {}),
            ("Fig. 10 safest path, rpg-quad", paper, "rpg-quad", {"corridor": 3.0}),
            ("Fig. 10 safest path, swarmlab-quad at 8.5 m/s", paper,
             {"preset": "swarmlab-quad", "max_speed": 8.5}, {"corridor": 3.0})):
        med, res = median_time(lambda p=path, vh=veh, k=kw: sm.smooth(p, vh, v_max=v, **k),
                               repeats=repeats)
        t = np.linspace(0.0, res.duration, 20001)
        peak = float(np.linalg.norm(res.polynomial.evaluate(t, 1)[:, :2], axis=1).max())
        notes = {}
        if path is straight:
            vh = vehicle(veh)
            a = min(vh.gravity * math.tan(vh.max_tilt),
                    math.sqrt(vh.thrust_accel_max ** 2 - vh.gravity ** 2))
            notes["ideal_s"] = round(path.length / v + v / a, 2)
        out.append(row(f"cruise at 8 m/s: {name}", f"{res.polynomial.n_pieces} pieces", med,
                       None, None, duration_s=round(res.duration, 2),
                       peak_speed=round(peak, 2), iterations=res.iterations,
                       status=res.status.value, **notes))
    return out


def main() -> None:
    quick = "--quick" in sys.argv
    rows = run(quick)
    print(format_table(rows))


if __name__ == "__main__":
    main()
