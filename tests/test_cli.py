"""The command line: every command's exit codes, JSON, messages, files and help."""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

from riskopt.cli import main
from riskopt.exposure import path_exposure
from riskopt.geometry import Straight
from riskopt.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]
FIG8 = ROOT / "problems" / "paper-fig8-detour.yaml"
FIG10 = ROOT / "problems" / "paper-fig10-overlap.yaml"      # has no origin


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """One zone just off a 20 m line: every strategy and NLP solve takes well under a second."""
    from riskopt.problem import Problem
    from riskopt.zones import CircleZone

    return Problem("tiny", [CircleZone([10.0, 0.4], 3.0)], start=[0, 0], goal=[20, 0],
                   altitude=5, vehicle="crazyflie").save(tmp_path_factory.mktemp("p") / "tiny.yaml")


def _run_module(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          cwd=ROOT)


def test_python_dash_m_runs_every_command():
    """`python -m riskopt` and `python -m riskopt.cli` both know solve, sweep, demo, study
    (run as __main__, cli.py used to register them into a second copy of itself)."""
    for entry in ("riskopt", "riskopt.cli"):
        proc = _run_module(entry, "--help")
        assert proc.returncode == 0, proc.stderr
        for name in ("validate", "exposure", "solve", "sweep", "demo", "study"):
            assert name in proc.stdout
        proc = _run_module(entry, "solve", "--help")
        assert proc.returncode == 0 and "--strategy" in proc.stdout, proc.stderr
        proc = _run_module(entry, "validate", str(FIG8))
        assert proc.returncode == 0 and proc.stdout.startswith("ok "), proc.stderr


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

    out = tmp_path / "out"
    code = main(["solve", str(FIG8), "--strategy", "safest", "--out", str(out),
                 "--export", "plan,wpl,crazyflie,csv", "--origin", "47.3769,8.5417,408",
                 "--plot", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["risk"] == 0.0 and summary["verified"] and summary["exit_code"] == 0
    plan = read_plan(out / "paper-fig8-detour-safest.plan")
    assert plan["mission"]["items"][0]["command"] == 22
    assert all(len(line.split("\t")) == 12 for line in
               (out / "paper-fig8-detour-safest.waypoints").read_text().splitlines()[1:])
    assert len(read_wpl(out / "paper-fig8-detour-safest.waypoints")) >= 3
    dur, coef = read_crazyflie(out / "paper-fig8-detour-safest.crazyflie.csv")
    assert coef.shape[1:] == (8, 4) and len(dur) <= 31
    # the Crazyflie export's fit error (its ExportReport) is in the summary
    cf = {e["format"]: e for e in summary["exports"]}["crazyflie"]
    assert cf["items"] == len(dur) and 0.0 <= cf["max_deviation"] < 0.05
    assert "pieces copied from the smooth representation" in cf["notes"]
    assert {e["format"] for e in summary["exports"]} == {"plan", "wpl", "crazyflie", "csv"}
    for k in ("terrain", "risk", "controls"):
        png = out / f"paper-fig8-detour-safest-{k}.png"
        assert png.read_bytes()[:4] == b"\x89PNG" and str(png) in summary["files"]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]     # no staging left
    # outputs are never silently overwritten
    assert main(["solve", str(FIG8), "--strategy", "safest", "--out", str(out),
                 "--export", "plan", "--origin", "47.3769,8.5417"]) == 2
    assert "--force" in capsys.readouterr().err


def test_solve_text_output_reports_the_fit_error(tiny, tmp_path, capsys):
    assert main(["solve", str(tiny), "--strategy", "straight", "--export", "crazyflie,px4",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.endswith(")") and "crazyflie" in ln)
    assert line.startswith(f"wrote {tmp_path / 'tiny-straight.crazyflie.csv'} (")
    assert "fit error" in line and line.endswith(" m)")
    assert "tiny-straight.px4.csv (" in out and " rows)" in out


def test_solve_checks_every_input_before_solving(tiny, tmp_path, monkeypatch, capsys):
    import riskopt.strategies

    def no_solving(*args, **kwargs):
        raise AssertionError("solved before the input was checked")

    monkeypatch.setattr(riskopt.strategies, "run_strategy", no_solving)
    out = tmp_path / "out"
    bad = {
        # the geographic formats need an origin, which fig. 10 does not have
        "--origin is required by the geographic format plan":
            [str(FIG10), "--export", "csv,plan", "--out", str(out)],
        "--export must list formats among csv, json":
            [str(FIG10), "--export", "csv,kml", "--out", str(out)],
        "--out is required with --export or --plot": [str(FIG10), "--plot"],
        "--nodes applies to --strategy nlp only":
            [str(FIG10), "--strategy", "safest", "--nodes", "20"],
    }
    for message, argv in bad.items():
        assert main(["solve", *argv]) == 2, message
        assert message in capsys.readouterr().err
        assert not out.exists()                                # nothing written
    # an existing output stops the command before it solves, and nothing else is written
    out.mkdir()
    (out / "tiny-nlp.json").write_text("precious\n")
    assert main(["solve", str(tiny), "--export", "csv,json", "--out", str(out)]) == 2
    assert "would overwrite existing files" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["tiny-nlp.json"]
    assert (out / "tiny-nlp.json").read_text() == "precious\n"
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    assert main(["solve", str(tiny), "--export", "csv", "--out", str(not_a_folder)]) == 2
    assert "--out must be a folder" in capsys.readouterr().err


def test_solve_failing_export_keeps_the_solve(tiny, tmp_path, monkeypatch, capsys):
    """Issue 19: a failed export does not throw the solve away: the other formats are written,
    the failed one is named, exit 1, and no staging folder is left (was: nothing written,
    exit 2)."""
    import riskopt.exports
    from riskopt.errors import ExportError

    real = riskopt.exports.export

    def fail_on_plan(obj, file, **kw):
        if kw.get("format") == "plan":
            raise ExportError("disk on fire")
        return real(obj, file, **kw)

    monkeypatch.setattr(riskopt.exports, "export", fail_on_plan)
    out = tmp_path / "out"
    assert main(["solve", str(tiny), "--strategy", "straight", "--export", "csv,json,plan",
                 "--origin", "45,-75,70", "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "export plan FAILED" in text and "disk on fire" in text
    assert sorted(p.name for p in out.iterdir()) == ["tiny-straight.csv", "tiny-straight.json"]
    (out / "tiny-straight.csv").write_text("old\n")
    assert main(["solve", str(tiny), "--strategy", "straight", "--export", "csv,plan",
                 "--origin", "45,-75,70", "--out", str(out), "--force", "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert [f["format"] for f in summary["failed_exports"]] == ["plan"]
    assert sorted(p.name for p in out.iterdir()) == ["tiny-straight.csv", "tiny-straight.json"]
    assert (out / "tiny-straight.csv").read_text() != "old\n"      # --force replaced it


def test_solve_fallback_exits_1(tiny, capsys):
    """IPOPT stopped after one iteration cannot beat the best seed: the seed is returned with
    status FALLBACK, and the exit code says so."""
    argv = ["solve", str(tiny), "--model", "pointmass", "--nodes", "20", "--max-iter", "1"]
    assert main([*argv, "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "fallback" and summary["exit_code"] == 1
    assert summary["verified"]                           # the seed itself is a valid flight
    assert main(argv) == 1
    assert "status fallback: exit code 1" in capsys.readouterr().out


def test_sweep_command(tiny, tmp_path, capsys):
    out = tmp_path / "front"
    assert main(["sweep", str(tiny), "--n", "3", "--budgets", "1", "--nodes", "24", "--out",
                 str(out), "--model", "pointmass"]) == 0
    captured = capsys.readouterr()
    assert "points on the front" in captured.out and "knee" in captured.out
    assert "point-mass" in captured.out                      # the table names the model
    assert captured.err == ""                  # no progress bar: stderr is not a terminal
    for name in ("front.csv", "front.json", "front.png"):
        assert (out / name).stat().st_size > 0


def test_sweep_json_and_fallback_exit_code(tiny, tmp_path, capsys):
    """Exit code 1 when a point on the front has a FALLBACK (or worse) status."""
    out = tmp_path / "front"
    assert main(["sweep", str(tiny), "--n", "2", "--budgets", "0", "--nodes", "20",
                 "--max-iter", "1", "--out", str(out), "--json", "--model", "pointmass"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["problem"] == "tiny" and data["exit_code"] == 1
    assert data["front"] and {row["status"] for row in data["front"]} == {"fallback"}
    assert {row["model"] for row in data["front"]} == {"point-mass"}
    assert data["fallback_solves"] == data["stats"]["solves"] == 2
    assert sum(row["knee"] == "<- knee" for row in data["front"]) == 1
    assert data["files"] == [str(out / n) for n in ("front.csv", "front.json", "front.png")]
    assert all(Path(f).stat().st_size > 0 for f in data["files"])
    front = json.loads((out / "front.json").read_text())
    assert front["problem"] == "tiny" and len(front["solutions"]) == 2


class _Stop(Exception):
    pass


def test_workers_and_scheduler_reach_the_executor(tiny, tmp_path, monkeypatch):
    import types
    from concurrent.futures import ProcessPoolExecutor

    from riskopt.cli._common import _executor

    sweep_module = sys.modules["riskopt.sweep"]         # riskopt.sweep is the function

    seen: dict = {}

    def fake_sweep(problem, **kwargs):
        seen.update(kwargs)
        raise _Stop

    monkeypatch.setattr(sweep_module, "sweep", fake_sweep)
    base = ["sweep", str(tiny), "--out", str(tmp_path / "f")]
    with pytest.raises(_Stop):
        main([*base, "--workers", "3"])
    assert seen["workers"] == 3 and seen["executor"] is None      # sweep makes the pool
    assert seen["model"] == "quadrotor"                           # the default --model
    assert seen["progress"].enabled is False                      # stderr is not a terminal

    class FakeClient:
        def __init__(self, address, timeout=None):   # riskopt passes a connect timeout
            self.address = address

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            seen["closed"] = True

    monkeypatch.setitem(sys.modules, "dask.distributed",
                        types.SimpleNamespace(Client=FakeClient))
    seen.clear()
    with pytest.raises(_Stop):
        main([*base, "--scheduler", "tcp://10.0.0.5:8786"])
    assert isinstance(seen["executor"], FakeClient) and seen["workers"] is None
    assert seen["executor"].address == "tcp://10.0.0.5:8786" and seen["closed"]
    # study gets a process pool of its own for --workers
    with _executor(argparse.Namespace(scheduler=None, workers=2)) as ex:
        assert isinstance(ex, ProcessPoolExecutor) and ex._max_workers == 2
    with _executor(argparse.Namespace(scheduler=None, workers=None)) as ex:
        assert ex is None
    for bad in (["--workers", "0"], ["--workers", "3", "--scheduler", "tcp://x:1"]):
        with pytest.raises(SystemExit) as exc:       # argparse: bad input, exit code 2
            main([*base, *bad])
        assert exc.value.code == 2


def test_progress_only_on_a_terminal(monkeypatch):
    from riskopt.cli._common import Progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for stream, shown in ((io.StringIO(), False), (Terminal(), True)):
        monkeypatch.setattr(sys, "stderr", stream)
        bar = Progress("sweep")
        assert bar.enabled is shown
        bar(1, 4)
        bar(4, 4)
        text = stream.getvalue()
        assert (("[#######" in text and "4/4" in text and text.endswith("\n")) if shown
                else text == "")
    monkeypatch.setattr(sys, "stderr", None)           # pythonw: no stderr at all
    assert Progress("x").enabled is False


def test_demo_quick(tiny, tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--quick", "--problem", str(tiny), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["exit_code"] == 0 and summary["nlp_model"] == "pointmass"
    assert summary["sweep_model"] == "pointmass"                      # --quick says so
    assert {r["model"] for r in summary["front"]} == {"point-mass"}
    nlp = next(r for r in summary["strategies"] if r["strategy"] == "nlp")
    assert nlp["model"] == "point-mass"
    assert {r["model"] for r in summary["strategies"] if r["strategy"] != "nlp"} == {
        "quadrotor"}                                       # smoothed paths fly the quadrotor
    assert [r["strategy"] for r in summary["strategies"]] == [
        "straight", "rectilinear", "paper", "boundary", "safest", "nlp"]
    assert all(r["verified"] for r in summary["strategies"])
    assert 1 <= len(summary["front"]) <= 3
    names = sorted(Path(f).name for f in summary["files"])
    # a point-mass NLP's flyable files are its verified quadrotor lift, or not written
    flyable = {"nlp.plan", "nlp.waypoints", "nlp.crazyflie.csv", "nlp.px4.csv"}
    refused = set(summary["not_written"])
    assert refused <= flyable and all("fails verify" in why
                                      for why in summary["not_written"].values())
    assert names == sorted({"summary.json", "terrain.png", "fig11.png", "pareto.png",
                            "nlp-controls.png", "front.csv", "nlp.csv", "nlp.json",
                            "nlp.geojson", "safest.crazyflie.csv", "report.html"}
                           | (flyable - refused))
    assert sorted(p.name for p in out.iterdir()) == names          # and nothing else
    assert json.loads((out / "summary.json").read_text())["problem"] == "tiny"
    before = (out / "summary.json").read_bytes()
    assert main(["demo", "--quick", "--problem", str(tiny), "--out", str(out)]) == 2
    assert "out would overwrite existing files" in capsys.readouterr().err
    assert (out / "summary.json").read_bytes() == before


def test_help_teaches():
    import contextlib

    def help_of(*argv: str) -> str:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit) as exc:
            main([*argv, "--help"])
        assert exc.value.code == 0
        return " ".join(buf.getvalue().split())          # argparse wraps the help lines

    text = help_of("solve")
    assert "--strategy" in text and "Algorithm 2" in text and "examples:" in text
    assert "pointmass (translational dynamics" in text and "exit codes:" in text
    for name in ("sweep", "exposure", "demo", "study"):
        text = help_of(name)
        assert "examples:" in text and f"riskopt {name} " in text, name
    assert "pointmass (translational dynamics" in help_of("sweep")
    for name in ("sweep", "report", "solve"):                # the default model, said
        assert "(default quadrotor" in help_of(name), name
    assert "point-mass model" in help_of("demo")
    assert "epsilon-constraint" in help_of("sweep") and "--scheduler" in help_of("study")
    assert "Lemma 1" in help_of("exposure")


def test_study_checks_its_outputs_before_running(tmp_path, monkeypatch, capsys):
    import riskopt.study

    def no_running(*args, **kwargs):
        raise AssertionError("ran before the outputs were checked")

    monkeypatch.setattr(riskopt.study, "run", no_running)
    # a short relative --out: the message shortens long values, and a long tmp path (an xdist
    # worker's) would cut the file name off
    monkeypatch.chdir(tmp_path)
    (tmp_path / "front.png").write_bytes(b"old")        # the full study also writes its front
    assert main(["study", "--out", "."]) == 2
    assert "front.png" in capsys.readouterr().err
    assert (tmp_path / "front.png").read_bytes() == b"old"


def test_solve_help_and_export_take_the_registered_formats(tiny, tmp_path, capsys):
    """The CLI reads its format list from riskopt.io: a registered writer is listed by
    'solve --help', accepted by --export and names its file with its first suffix."""
    import contextlib

    from riskopt import io as rio

    class Lines(rio.Writer):
        name = "lines"
        suffixes = (".lines.txt",)

        def write(self, obj, request):
            return rio.Written("toy\n", 1)

    def solve_help() -> str:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
            main(["solve", "--help"])
        # argparse may wrap a line at the hyphen of 'mavlink-fence'
        return " ".join(buf.getvalue().split()).replace("mavlink- fence", "mavlink-fence")

    assert "comma-separated: csv,json,plan,wpl,geojson,crazyflie,px4,mavlink-fence " in solve_help()
    rio.register_writer(Lines())
    try:
        assert "comma-separated: csv,json,plan,wpl,geojson,crazyflie,px4,mavlink-fence,lines " in solve_help()
        out = tmp_path / "out"
        assert main(["solve", str(tiny), "--strategy", "straight", "--export", "lines",
                     "--out", str(out), "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["files"] == [str(out / "tiny-straight.lines.txt")]
        assert (out / "tiny-straight.lines.txt").read_text() == "toy\n"
    finally:
        rio.unregister_writer("lines")
