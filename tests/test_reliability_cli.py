"""Issue 19, the rest: ``riskopt validate`` names the strategies that cannot plan around a
file's zones, the study and the report never rank a flight that misses the goal as the best,
and ``--max-pieces`` / ``--fit-tolerance`` reach the exports that ``sweep --report`` and
``report`` embed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from riskopt.cli import main
from riskopt.problem import Problem
from riskopt.report.content import Entry, front_figure
from riskopt.report.page import ReportOptions, _primary, report
from riskopt.strategies import run_strategy
from riskopt.study import StudyConfig, StudyResult
from riskopt.zones import CircleZone

ROOT = Path(__file__).resolve().parents[1]
POLYGON = ROOT / "problems" / "delivery-corridor.yaml"      # zones[4] is a polygon
CIRCLES = ROOT / "problems" / "paper-fig8-detour.yaml"


# ----------------------------------------------------------------------------- validate


def test_validate_notes_the_strategies_that_cannot_handle_the_zones(capsys):
    assert main(["validate", str(POLYGON), str(CIRCLES)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"ok      {POLYGON}")
    assert out[1].startswith(f"note    {POLYGON}: strategies paper, boundary, safest cannot")
    assert "zones[4] is a polygon zone" in out[1] and "nlp" in out[1]
    assert out[2].startswith(f"ok      {CIRCLES}") and len(out) == 3


@pytest.mark.parametrize("strategy", ["paper", "boundary", "safest"])
def test_validate_with_a_curvilinear_strategy_refuses_polygon_zones(strategy, capsys):
    assert main(["validate", str(POLYGON), "--strategy", strategy]) == 2
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"INVALID {POLYGON}: zones must contain only circle zones for the "
                           f"{strategy} strategy") and line.endswith(f"(--strategy {strategy})")
    assert "zones[4] is a polygon zone" in line


def test_validate_with_a_strategy_that_supports_polygons(capsys):
    assert main(["validate", str(POLYGON), "--strategy", "nlp", "--strategy", "straight",
                 "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["ok"] is True and rows[0]["unsupported"] == {}
    assert main(["validate", str(POLYGON), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert sorted(rows[0]["unsupported"]) == ["boundary", "paper", "safest"]


# ----------------------------------------------------------------------------- rankings


def _row(strategy, risk, time, reaches, verified=True):
    return {"n_zones": 3, "blocks": 2, "radii": "fixed", "route": "companion", "seed": 0,
            "strategy": strategy, "risk": risk, "time": time, "reaches_goal": reaches,
            "verified": verified, "counter_risk": 1.0, "battery_used": 1.0,
            "detour_factor": 1.0}


def test_study_ranking_never_ranks_a_missed_goal():
    # the best rectilinear ray: zero risk and the shortest time, but it ends where it leaves
    # the terrain; read back from runs.csv its booleans are strings
    rows = [_row("straight", 100.0, 70.0, True), _row("rectilinear", 0.0, 50.0, False),
            _row("safest", 0.0, 90.0, True), _row("paper", 10.0, 80.0, "True"),
            _row("boundary", 0.0, 95.0, "False"), _row("nlp-w1", 0.0, 60.0, True, False)]
    res = StudyResult(StudyConfig.quick(), rows)
    ranks = res.ranking((3, "fixed", "companion"))
    assert ranks == {"safest": 1, "paper": 2, "straight": 3}
    table = res.summary_markdown().splitlines()
    by = {line.split("|")[4].strip(): line for line in table[2:]}
    assert by["rectilinear"].rstrip().endswith("| 0/1 | - (misses the goal) |")
    assert by["safest"].rstrip().endswith("| 1/1 | 1 |")
    assert by["nlp-w1"].rstrip().endswith("- (misses the goal) |")   # not verified: unranked


def test_study_ranking_counts_every_run_of_a_strategy():
    rows = [_row("safest", 0.0, 90.0, True), _row("safest", 0.0, 91.0, False),
            _row("straight", 5.0, 70.0, True)]
    res = StudyResult(StudyConfig.quick(), rows)
    assert res.ranking((3, "fixed", "companion")) == {"straight": 1}
    assert "| 1/2 | - (misses the goal) |" in res.summary_markdown()


def _entry(key, label, reaches, knee=False):
    return Entry(key, label, "front" if knee else "strategy", object(), np.zeros((2, 3)),
                 None, {"reaches_goal": reaches, "knee": knee, "time": 1.0, "risk": 0.0,
                        "status": "ok", "energy": 1.0})


def test_report_opens_with_a_flight_that_reaches_the_goal():
    missed = _entry("s0", "rectilinear", False)
    nlp_missed = _entry("s1", "nlp", False)
    ok = _entry("s2", "safest", True)
    assert _primary([missed, nlp_missed, ok]) is ok
    assert _primary([_entry("f0", "front 1", False, knee=True), ok]) is ok
    assert _primary([missed]) is missed                  # nothing reaches: still a page
    fig = front_figure([missed, ok], False, "m")
    names = {t.name: t.marker.symbol for t in fig.data}
    assert names == {"rectilinear (does NOT reach the goal)": "diamond-open",
                     "safest": "diamond"}


# ----------------------------------------------------------------------------- fit options


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return Problem("tiny", [CircleZone([10.0, 0.4], 3.0)], start=[0, 0], goal=[20, 0],
                   altitude=5, vehicle="crazyflie").save(tmp_path_factory.mktemp("p") / "tiny.yaml")


def test_report_embeds_the_crazyflie_export_with_the_fit_options(tiny, tmp_path):
    from riskopt import load_problem

    prob = load_problem(tiny)
    res = run_strategy(prob, "straight")
    page = report(prob, {"straight": res}, command="test")
    assert "tiny-straight.crazyflie.csv" in page
    tight = report(prob, {"straight": res}, command="test",
                   options=ReportOptions(max_pieces=1, fit_tolerance=1e-6))
    assert "tiny-straight.crazyflie.csv" not in tight.split("crazyflie: ")[0]
    assert "crazyflie: " in tight and "max_pieces" in tight


def test_report_command_takes_the_fit_options(tiny, tmp_path, capsys):
    out = tmp_path / "r.html"
    assert main(["report", str(tiny), "--strategies", "straight", "--sweep", "0",
                 "--max-pieces", "1", "--fit-tolerance", "1e-6", "--out", str(out)]) == 0
    page = out.read_text()
    assert "crazyflie: " in page and "max_pieces" in page
    assert main(["report", str(tiny), "--strategies", "straight", "--sweep", "0",
                 "--fit-tolerance", "-1", "--out", str(tmp_path / "s.html")]) == 2
    assert "--fit-tolerance must be a finite number > 0" in capsys.readouterr().err
    assert not (tmp_path / "s.html").exists()


def test_sweep_fit_options_need_a_report(tiny, tmp_path, capsys):
    code = main(["sweep", str(tiny), "--n", "2", "--model", "pointmass", "--max-pieces", "4",
                 "--out", str(tmp_path / "f")])
    assert code == 2
    err = capsys.readouterr().err
    assert "--max-pieces/--fit-tolerance" in err and "--report" in err
    assert not (tmp_path / "f").exists()
    assert "--max-pieces" in _help("sweep") and "--fit-tolerance" in _help("report")


def _help(cmd: str) -> str:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
        main([cmd, "--help"])
    return buf.getvalue()
