"""The example scripts run (small settings) and say what they claim."""

from __future__ import annotations

import runpy
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name: str) -> dict:
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_quickstart(tmp_path):
    out = _load("quickstart.py")["main"](tmp_path)
    assert out["area"] > out["linear"] > 0        # Lemma 1's area exceeds the line integral
    assert out["safest_risk"] == 0.0 and out["verified"]
    assert all(Path(f).exists() for f in out["files"])
    assert 0.0 <= out["fit_error"] < 0.05                    # the Crazyflie export's fit
    assert (tmp_path / "terrain.png").read_bytes()[:4] == b"\x89PNG"


def test_export_qgc(tmp_path):
    out = _load("export_qgc.py")["main"](tmp_path)
    assert out["risk"] == 0.0
    assert out["plan_items"] >= 3 and out["wpl_items"] >= 3
    assert out["commands"][0] == 22 and out["commands"][-1] == 21 and 16 in out["commands"]
    assert out["home"] == [47.3769, 8.5417, 408.0] and out["deviation"] == 0.5


def test_pareto_sweep(tmp_path):
    out = _load("pareto_sweep.py")["main"](tmp_path, quick=True)
    assert out["points"] >= 2
    assert (tmp_path / "front.png").stat().st_size > 2000


def test_dask_sweep(tmp_path):
    out = _load("dask_sweep.py")["main"](tmp_path, quick=True)
    assert out["points"] >= 2
    risks = [r for _, r in out["front"]]
    assert risks == sorted(risks, reverse=True)
