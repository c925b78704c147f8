"""Huge problems (issue 19): 10,000 zones with the safest strategy, once a crash at 7.3 GB, then
minutes.  The planner's memory is bounded (the run below is a subprocess under a 2 GiB
address-space limit) and its work too: past :data:`~riskopt.planners.graph.ZERO_RISK_SEGMENTS`
segment tests the exact zero-risk graph gives way to the local graph, and the result says so.
Speed is measured in ``examples/benchmarks/bench_curvilinear.py``, not here.

Oracles: the segment queries against a brute-force test of every disk; a zero-risk path
against dense sampling of the path (every sample outside every zone grown by the clearance);
the local graph's path against the exact one (never shorter).
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from riskopt.geometry import Rectangle
from riskopt.planners import safest as safest_module
from riskopt.planners.curvilinear_result import _prepare
from riskopt.planners.disks import Disks
from riskopt.planners.safest import _safest
from riskopt.zones import ZoneSet

ROOT = Path(__file__).resolve().parents[1]
MEMORY = 2 << 30          # bytes of address space of the 10,000-zone subprocess


def _limit() -> None:     # runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def _clear_of(path, centers, radii, clearance, step):
    """Oracle: the smallest margin (distance to a zone's rim minus the clearance) over samples
    of ``path`` every ``step`` metres."""
    pts = path.sample(step)[:, :2]
    worst = np.inf
    for s in range(0, len(pts), 2000):
        d = np.hypot(pts[s:s + 2000, None, 0] - centers[None, :, 0],
                     pts[s:s + 2000, None, 1] - centers[None, :, 1]) - radii[None, :]
        worst = min(worst, float(d.min()) - clearance)
    return worst


_HUGE = """
import json, logging, resource, sys
logging.basicConfig(level=logging.WARNING)
import numpy as np
from riskopt import Problem
from riskopt.geometry import Rectangle
from riskopt.planners.dispatch import default_clearance, plan_path
from riskopt.zones import ZoneSet
rng = np.random.default_rng(0)
side = 10_000.0
c = rng.uniform(0, side, (10_000, 2)); r = rng.uniform(20, 60, 10_000)
S, T = np.array([50.0, 5000.0]), np.array([9950.0, 5000.0])
keep = (np.hypot(*(c - S).T) > r + 20) & (np.hypot(*(c - T).T) > r + 20)
prob = Problem("huge", ZoneSet.from_circles(c[keep], r[keep]), start=S, goal=T,
               terrain=Rectangle(0, side, 0, side), altitude=30)
path, raw, status = plan_path(prob, "safest")
pts = path.sample(2.0)[:, :2]
margin = min(float((np.hypot(pts[s:s + 500, None, 0] - c[keep][None, :, 0],
                             pts[s:s + 500, None, 1] - c[keep][None, :, 1])
                    - r[keep][None, :]).min()) for s in range(0, len(pts), 500))
print(json.dumps({"status": status, "length": path.length, "margin": margin,
                  "clearance": default_clearance(prob), "degraded": raw.stats.get("degraded"),
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def test_ten_thousand_zones_safest_is_bounded_and_honest():
    proc = subprocess.run([sys.executable, "-c", _HUGE], cwd=ROOT, capture_output=True,
                          text=True, timeout=1200, preexec_fn=_limit,
                          env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin",
                               "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["status"].startswith("zero-risk (degraded: ")   # the status itself says so
    assert out["length"] >= 9900.0                   # |ST|
    assert out["margin"] >= out["clearance"] - 0.1   # 2 m samples: within a chord's sag
    # the exact graph ran out of budget: the result says it is not proven the shortest, and
    # the warning says so too
    assert "not proven the shortest" in out["degraded"]
    assert "local zero-risk graph" in proc.stderr


def test_segment_queries_find_every_disk_a_segment_meets():
    rng = np.random.default_rng(3)
    k = 400
    c = rng.uniform(0, 1000, (k, 2))
    r = rng.uniform(2, 30, k)
    d = Disks(c, r, np.arange(k), scale=1000.0)
    c, r = d.c, d.r                                      # contained disks are dropped
    a = rng.uniform(-50, 1050, (500, 2))
    b = a + rng.normal(0, 200, (500, 2)) * rng.uniform(0, 4, (500, 1))
    b[:10] = a[:10]                                      # points too
    si, di = d.query_segments(a, b)
    got = set(zip(si.tolist(), di.tolist()))
    # brute force: the exact distance from each disk's centre to each segment
    ab = b - a
    l2 = np.maximum((ab ** 2).sum(1), 1e-300)
    t = np.clip(((c[None, :, :] - a[:, None, :]) * ab[:, None, :]).sum(2) / l2[:, None], 0, 1)
    foot = a[:, None, :] + t[:, :, None] * ab[:, None, :]
    dist = np.hypot(*(foot - c[None, :, :]).transpose(2, 0, 1))
    meets = set(zip(*np.nonzero(dist <= r[None, :])))
    assert meets <= got                                  # no disk missed
    assert len(set(zip(si.tolist(), di.tolist()))) == len(si)   # each pair once
    enters = dist < r[None, :] - d.eps
    assert np.array_equal(d.blocked(a, b), enters.any(axis=1))


def _field(k, seed):
    rng = np.random.default_rng(seed)
    side = 1000.0 * np.sqrt(k / 1e4)
    c = rng.uniform(0, side, (k, 2))
    r = rng.uniform(2.0, 6.0, k)
    S, T = np.array([0.0, 0.5 * side]), np.array([side, 0.45 * side])
    keep = (np.hypot(*(c - S).T) > r + 1) & (np.hypot(*(c - T).T) > r + 1)
    return ZoneSet.from_circles(c[keep], r[keep]), S, T, Rectangle(0, side, 0, side)


@pytest.mark.parametrize("seed", [0, 1])
def test_local_graph_when_the_budget_runs_out(seed, monkeypatch, caplog):
    zs, S, T, terrain = _field(300, seed)
    pb = _prepare(zs, S, T, 0.5, terrain)
    exact = _safest(pb, None)
    assert exact.status.value == "zero-risk" and "degraded" not in exact.stats
    monkeypatch.setattr(safest_module, "ZERO_RISK_SEGMENTS", 200)
    pb = _prepare(zs, S, T, 0.5, terrain)
    local = _safest(pb, None)
    assert local.status.value == "zero-risk"
    assert "not proven the shortest" in local.stats["degraded"]
    assert "local zero-risk graph" in caplog.text
    assert local.length >= exact.length * (1 - 1e-12)
    assert _clear_of(local.path, zs.centers, zs.radii, 0.5, 0.05) >= -1e-3


def test_local_crossing_graph_on_many_disks(monkeypatch):
    # a field with no zero-risk path (S inside a zone): past LOCAL_DISKS the crossing graph is
    # the local one, says so, and stays certified and never worse than the straight line
    zs, S, T, terrain = _field(300, 2)
    zs = ZoneSet.from_circles(np.vstack([zs.centers, S]), np.append(zs.radii, 4.0))
    exact = _safest(_prepare(zs, S, T, 0.5, terrain), None)
    assert exact.status.value == "no-zero-risk-path" and "degraded" not in exact.stats
    monkeypatch.setattr(safest_module, "LOCAL_DISKS", 10)
    local = _safest(_prepare(zs, S, T, 0.5, terrain), None)
    w = local.stats["risk_weight"]
    assert local.status.value == "no-zero-risk-path"
    assert "is the local one" in local.stats["degraded"]
    assert local.stats["lower_bound"] == pytest.approx(exact.stats["lower_bound"], rel=1e-12)
    assert local.stats["lower_bound"] <= local.cost(w) <= exact.stats["upper_bound"] * (1 + 1e-9)
    assert local.cost(w) >= exact.cost(w) * (1 - 1e-9)       # a subgraph: never below the exact
