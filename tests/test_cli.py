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
    files = [str(p) for p in sorted((ROOT / "problems").glob("*.yaml"))]
    assert main(["validate", *files]) == 0
    out = capsys.readouterr().out
    assert out.count("ok ") == len(files)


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
