"""The command line: validate and exposure (exit codes, JSON, messages)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from riskopt.cli import main
from riskopt.exposure import path_exposure
from riskopt.geometry import Straight
from riskopt.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]


def test_validate_all_shipped_problems(capsys):
    # what the shell gives for `riskopt validate problems/*`: the README too, listed as skipped
    everything = sorted((ROOT / "problems").iterdir())
    files = [p for p in everything if p.suffix in (".yaml", ".json", ".toml")]
    assert len(files) >= 8 and len(everything) > len(files)
    assert main(["validate", *map(str, everything)]) == 0
    out = capsys.readouterr().out
    assert out.count("ok ") == len(files)
    assert "skipped " in out and "README.md: not a problem file" in out
    assert main(["validate", str(ROOT / "problems" / "README.md")]) == 2
    assert "no problem file among the files given" in capsys.readouterr().out
    assert main(["validate", str(ROOT / "problems" / "paper-fig8-detour.yaml"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["zones"] == 1


def test_validate_unreadable_file_exits_2(tmp_path, capsys):
    f = tmp_path / "latin1.yaml"
    f.write_bytes(b"name: caf\xe9\nzones: []\nstart: [0, 0]\ngoal: [1, 0]\n")
    assert main(["validate", str(f)]) == 2
    assert f"{f}: is not UTF-8 text" in capsys.readouterr().out


def test_validate_bad_file_exits_2(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("name: bad\nzones: [{center: [0, 0], radius: -2.0}]\nstart: [0, 0]\n"
                 "goal: [1, 0]\n")
    assert main(["validate", str(f)]) == 2
    assert "zones[0].radius must be > 0, got -2.0" in capsys.readouterr().out


def test_exposure_json_matches_library(capsys):
    f = ROOT / "problems" / "paper-fig10-overlap.yaml"
    assert main(["exposure", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    prob = load_problem(f)
    line = Straight(prob.start, prob.goal)
    for metric in ("segment", "linear", "chord"):
        assert data["metrics"][metric]["total"] == path_exposure(line, prob.zones,
                                                                 metric=metric).total


def test_exposure_bad_input_exit_code(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "riskopt.cli", "exposure",
                           str(tmp_path / "nope.yaml")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "does not exist" in proc.stderr


def test_solve_exports_and_plots(tmp_path, capsys):
    from riskopt.exports import read_crazyflie, read_plan, read_wpl

    prob = ROOT / "problems" / "paper-fig8-detour.yaml"
    out = tmp_path / "out"
    code = main(["solve", str(prob), "--strategy", "safest", "--out", str(out),
                 "--export", "plan,wpl,crazyflie,csv", "--origin", "47.3769,8.5417,408",
                 "--plot", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["risk"] == 0.0 and summary["verified"]
    plan = read_plan(out / "paper-fig8-detour-safest.plan")
    assert plan["mission"]["items"][0]["command"] == 22
    assert all(len(line.split("\t")) == 12 for line in
               (out / "paper-fig8-detour-safest.waypoints").read_text().splitlines()[1:])
    assert len(read_wpl(out / "paper-fig8-detour-safest.waypoints")) >= 3
    dur, coef = read_crazyflie(out / "paper-fig8-detour-safest.crazyflie.csv")
    assert coef.shape[1:] == (8, 4) and len(dur) <= 31
    assert (out / "paper-fig8-detour-safest-terrain.png").exists()
    # outputs are never silently overwritten
    assert main(["solve", str(prob), "--strategy", "safest", "--out", str(out),
                 "--export", "plan", "--origin", "47.3769,8.5417"]) == 2
    assert "--force" in capsys.readouterr().err


def test_sweep_command(tmp_path, capsys):
    from riskopt.problem import Problem
    from riskopt.zones import CircleZone

    f = Problem("tiny", [CircleZone([10.0, 0.4], 3.0)], start=[0, 0], goal=[20, 0], altitude=5,
                vehicle="crazyflie").save(tmp_path / "tiny.yaml")
    out = tmp_path / "front"
    assert main(["sweep", str(f), "--n", "3", "--budgets", "1", "--nodes", "24", "--out",
                 str(out)]) == 0
    text = capsys.readouterr().out
    assert "points on the front" in text and "knee" in text
    for name in ("front.csv", "front.json", "front.png"):
        assert (out / name).stat().st_size > 0


def test_help_teaches():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        try:
            main(["solve", "--help"])
        except SystemExit as exc:
            assert exc.code == 0
    assert "--strategy" in buf.getvalue() and "Algorithm 2" in buf.getvalue()
