"""Issue 19, interrupted and failing runs, honest statuses: each command-line case runs in a
subprocess with a timeout and must end with a named error or an honest status, no traceback
and nothing left behind in the output folder."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from riskopt.errors import RiskoptError, RiskoptTypeError, ValidationError

ROOT = Path(__file__).resolve().parents[1]
FIG10 = ROOT / "problems" / "paper-fig10-overlap.yaml"


def _riskopt(*args: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "riskopt", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT, **kw)


def _clean(proc: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in proc.stderr + proc.stdout


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """One zone just off a 20 m line: every solve takes well under a second."""
    from riskopt.problem import Problem
    from riskopt.zones import CircleZone

    return Problem("tiny", [CircleZone([10.0, 0.4], 3.0)], start=[0, 0], goal=[20, 0],
                   altitude=5, vehicle="crazyflie").save(tmp_path_factory.mktemp("p") / "tiny.yaml")


def _unwritable(tmp_path: Path) -> list[Path]:
    afile = tmp_path / "afile"
    afile.write_text("x")
    return [Path("/proc/riskopt-test"), Path("/sys/riskopt-test"), afile / "out"]


@pytest.mark.parametrize("cmd", [
    ["solve", "{tiny}", "--strategy", "straight", "--plot"],
    ["sweep", "{tiny}", "--n", "2", "--model", "pointmass"],
    ["demo", "--quick"],
    ["study", "--quick"],
])
def test_unwritable_out_is_refused_before_solving(cmd, tiny, tmp_path):
    for out in _unwritable(tmp_path):
        # a bounded subprocess (no wall-time assertion): refused before any solve, so no table
        proc = _riskopt(*[c.format(tiny=tiny) for c in cmd], "--out", out, timeout=60)
        assert proc.returncode == 2, proc.stderr
        assert "--out" in proc.stderr or "out " in proc.stderr
        assert "writable" in proc.stderr or "is a file" in proc.stderr
        _clean(proc)
        assert "risk (exact)" not in proc.stdout


def test_unwritable_report_is_refused(tiny, tmp_path):
    proc = _riskopt("report", tiny, "--out", "/proc/riskopt-test/r.html", timeout=60)
    assert proc.returncode == 2 and "not writable" in proc.stderr
    _clean(proc)


_SLOW_WRITE = textwrap.dedent("""
    import sys, time
    import riskopt.cli.solve as s
    real = s.save_figure
    def slow(fig, path, *a, **k):
        out = real(fig, path, *a, **k)
        print("WRITING", flush=True)
        time.sleep(60)
        return out
    s.save_figure = slow
    from riskopt.cli import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("sig, code, words", [
    (signal.SIGTERM, 143, "stopped by SIGTERM"),
    (signal.SIGHUP, 129, "stopped by SIGHUP"),
    (signal.SIGINT, 130, "interrupted (SIGINT)"),
])
def test_signal_while_writing_leaves_nothing(sig, code, words, tiny, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_WRITE, "solve", str(tiny),
                             "--strategy", "straight", "--out", str(out), "--plot"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        line = proc.stdout.readline()            # the first figure is in the staging folder
        assert line.strip() == "WRITING"
        assert any(p.name.startswith(".riskopt-staging-") for p in out.iterdir())
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    assert words in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() or list(out.iterdir()) == []


def test_unreachable_scheduler_fails_fast(tiny, tmp_path):
    pytest.importorskip("dask.distributed")
    proc = _riskopt("sweep", tiny, "--n", "2", "--out", tmp_path / "f",   # fails fast: the
                    "--scheduler", "tcp://127.0.0.1:1", timeout=25)         # bound is the timeout
    assert proc.returncode == 2 and "--scheduler" in proc.stderr
    _clean(proc)
    assert not (tmp_path / "f").exists()


def test_broken_pipe_is_quiet():
    code = ("import sys; from riskopt.cli import main; "
            "sys.stdout.write('x' * 300000 + '\\n'); "
            f"sys.exit(main(['exposure', {str(FIG10)!r}, '--json']))")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=ROOT)
    proc.stdout.read(10)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 1
    assert "Traceback" not in err and "BrokenPipeError" not in err


def test_failed_export_keeps_the_solve(tiny, tmp_path):
    out = tmp_path / "out"
    proc = _riskopt("solve", tiny, "--strategy", "straight", "--out", out,
                    "--export", "csv,crazyflie", "--max-pieces", "1", "--fit-tolerance", "1e-6")
    assert proc.returncode == 1, proc.stderr
    assert "export crazyflie FAILED" in proc.stdout and "--max-pieces" in proc.stdout
    _clean(proc)
    assert sorted(p.name for p in out.iterdir()) == ["tiny-straight.csv"]


def test_fit_options_need_crazyflie(tiny, tmp_path):
    proc = _riskopt("solve", tiny, "--strategy", "straight", "--out", tmp_path / "o",
                    "--export", "csv", "--max-pieces", "3")
    assert proc.returncode == 2 and "crazyflie only" in proc.stderr
    _clean(proc)


def test_api_errors_are_riskopt_errors(tmp_path):
    from riskopt import load_problem, sweep
    from riskopt.geometry import Path as GPath
    from riskopt.geometry import Straight
    from riskopt.io import export

    line = GPath([Straight([0, 0], [100, 0])])
    with pytest.raises(ValidationError, match="origin"):
        export(line, tmp_path / "a.plan", origin="ottawa")
    with pytest.raises(ValidationError, match="is a folder"):
        export(line, tmp_path)
    export(line, tmp_path / "b.csv")
    with pytest.raises(ValidationError, match="already exists"):
        export(line, tmp_path / "b.csv")             # the CLI's default: no silent overwrite
    export(line, tmp_path / "b.csv", overwrite=True)
    with pytest.raises(RiskoptTypeError, match="problem_from_dict"):
        load_problem({"name": "x"})
    prob = load_problem(FIG10)
    with pytest.raises(RiskoptTypeError, match="n must be an integer"):
        sweep(prob, n="five")
    with pytest.raises(ValidationError, match="workers must be >= 1"):
        sweep(prob, workers=-1)
    for err in (ValidationError, RiskoptTypeError):
        assert issubclass(err, RiskoptError)


ENCLOSED = """\
name: enclosed
zones: [{center: [80, 50], radius: 15}]
start: [0, 50]
goal: [80, 50]
altitude: 10
terrain: {x: [0, 100], y: [0, 100]}
"""


def test_missed_goal_is_reported(tmp_path):
    f = tmp_path / "enclosed.yaml"
    f.write_text(ENCLOSED)
    proc = _riskopt("solve", f, "--strategy", "rectilinear", "--json")
    assert proc.returncode == 1, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["reaches_goal"] is False and summary["goal_miss"] > 1
    assert "does NOT reach the goal" in summary["status"]
    assert summary["fallback_or_worse"] is True
    _clean(proc)
    table = _riskopt("solve", f, "--strategy", "rectilinear")
    assert "reaches goal" in table.stdout and " NO " in table.stdout


def test_start_equal_goal_names_goal(tmp_path):
    f = tmp_path / "same.yaml"
    f.write_text(ENCLOSED.replace("goal: [80, 50]", "goal: [0, 50]"))
    for strategy in ("rectilinear", "straight", "safest"):
        proc = _riskopt("solve", f, "--strategy", strategy)
        assert proc.returncode == 2 and "goal" in proc.stderr, proc.stderr
        _clean(proc)


def test_cruise_speed_above_the_vehicle_is_said(tiny):
    proc = _riskopt("solve", tiny, "--strategy", "straight", "--cruise-speed", "1000")
    assert proc.returncode == 0, proc.stderr
    assert "above the vehicle's max speed" in proc.stdout
    assert "cruise m/s" in proc.stdout
    _clean(proc)


def test_every_table_column_has_a_header():
    import contextlib
    import io

    from riskopt.cli._common import print_table

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print_table([{"a": 1, "knee": "<- knee"}], [("a", "a"), ("knee", "")])
    assert buf.getvalue().splitlines()[0].split() == ["a", "knee"]


def test_reaching_a_free_side_counts():
    from riskopt.geometry import Rectangle
    from riskopt.problem import FreeSide, Problem
    from riskopt.strategies import goal_reached

    p = Problem("p", [], start=[0, 5], goal=FreeSide("x_max"), terrain=Rectangle(0, 10, 0, 10))
    assert goal_reached(p, [10, 2]) == (True, 0.0)
    assert goal_reached(p, [7, 5])[0] is False
