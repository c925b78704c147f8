"""The flight report (riskopt.report), tested in a real headless browser.

The page is loaded from disk (file://) in Debian's chromium, driven by playwright: no console
errors, the map, the front and the profiles drawn, a real mouse click on a front point swaps
the trajectory shown, and a screenshot is saved under pytest's tmp dir (and, with
RISKOPT_UPDATE_SCREENSHOT=1, as the committed examples/report/report.png for reviewers, so a
plain test run leaves the checkout clean).  Chromium and playwright are required: CI installs
both (.ci/run), so a missing one fails with a message instead of skipping.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from riskopt import CircleZone, Origin, Problem, cli
from riskopt.demo import run_demo
from riskopt.report import ReportOptions, report
from riskopt.strategies import run_strategy
from riskopt.sweep import sweep

ROOT = Path(__file__).resolve().parents[1]
SCREENSHOT = ROOT / "examples" / "report" / "report.png"


@pytest.fixture(scope="module")
def hop() -> Problem:
    return Problem("report-hop", [CircleZone([30, 2], 9.0), CircleZone([55, -4], 7.0)],
                   start=[0, 0], goal=[80, 0], altitude=10, vehicle="crazyflie",
                   origin=Origin(47.3769, 8.5417, 408.0))


@pytest.fixture(scope="module")
def solved(hop):
    results = {name: run_strategy(hop, name, **kw) for name, kw in (
        ("straight", {}), ("safest", {}), ("nlp", {"model": "pointmass", "nodes": 15}))}
    front = sweep(hop, n=3, model="pointmass", nodes=15, n_budgets=0)
    assert len(front.points) >= 2
    return results, front


@pytest.fixture(scope="module")
def browser():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail("the report's browser tests need Debian's chromium: apt-get install -y "
                    "chromium (.ci/run installs it)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the report's browser tests need playwright: pip install playwright "
                    "(it is in riskopt[test])")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        yield b
        b.close()


def _open(browser, file: Path):
    """A page showing ``file``, drawn; and the list its console errors go to."""
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(file.resolve().as_uri())
    page.wait_for_selector("body[data-ready='1']", timeout=20000)
    return page, errors


def _traces(page, div: str) -> list[dict]:
    return page.evaluate(f"""() => document.getElementById("{div}").data.map(t => (
        {{name: t.name, type: t.type || "scatter", n: (t.x || []).length, meta: t.meta || null,
          key: t.customdata && typeof t.customdata[0] === "string" ? t.customdata : null}}))""")


def test_page_in_a_browser(browser, hop, solved, tmp_path):
    results, front = solved
    out = tmp_path / "report.html"
    page_html = report(hop, results, front=front, out=out, command="pytest")
    assert out.read_text() == page_html
    page, errors = _open(browser, out)
    # the map: density raster, zones, every strategy's path and the selected trajectory
    traces = _traces(page, "map")
    names = [t["name"] for t in traces]
    assert traces[0]["type"] == "heatmap" and traces[0]["n"] > 10
    assert {"straight", "safest", "nlp", "zones", "start / goal"} - set(names) == set()
    assert all(t["n"] > 10 for t in traces if t["name"] in results)
    selected = [t for t in traces if t["meta"] == "selected"]
    assert len(selected) == 1 and selected[0]["name"].startswith("selected: front")
    # the front: its points and one marker per strategy, all keyed to an entry
    ftraces = _traces(page, "front")
    assert ftraces[0]["name"] == "Pareto front" and ftraces[0]["n"] == len(front.points)
    assert {"straight", "safest", "nlp"} <= {t["name"] for t in ftraces}
    # the profiles panel: risk rate, cumulative risk, speed, altitude, thrust, battery
    assert page.evaluate("document.getElementById('profiles').data.length") >= 6
    before = page.evaluate("""() => ({key: document.body.dataset.selected,
        map: Array.from(document.getElementById("map").data.find(t => t.meta === "selected").x),
        prof: Array.from(document.getElementById("profiles").data[1].y),
        label: document.getElementById("selected-label").textContent})""")
    # a real mouse click on another front point (its pixel from plotly's axes)
    keys = ftraces[0]["key"]
    target = next(k for k in keys if k != before["key"])
    i = keys.index(target)
    x, y = page.evaluate(f"""() => {{
        const gd = document.getElementById("front"), L = gd._fullLayout;
        const p = gd.data[0], r = gd.getBoundingClientRect();
        return [r.left + L._size.l + L.xaxis.l2p(p.x[{i}]),
                r.top + L._size.t + L.yaxis.l2p(p.y[{i}])];}}""")
    page.mouse.move(x, y)
    page.mouse.click(x, y)
    page.wait_for_function(f"document.body.dataset.selected === '{target}'", timeout=5000)
    after = page.evaluate("""() => ({
        map: Array.from(document.getElementById("map").data.find(t => t.meta === "selected").x),
        prof: Array.from(document.getElementById("profiles").data[1].y),
        label: document.getElementById("selected-label").textContent,
        row: document.querySelector("tr.selected").dataset.key})""")
    assert after["map"] != before["map"] and after["prof"] != before["prof"]
    assert after["label"] != before["label"] and after["row"] == target
    page.mouse.move(5, 5)                                  # no hover label in the picture
    page.wait_for_timeout(300)
    page.screenshot(path=str(tmp_path / "report.png"), full_page=True)
    assert (tmp_path / "report.png").stat().st_size > 10_000
    if os.environ.get("RISKOPT_UPDATE_SCREENSHOT") == "1":
        SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SCREENSHOT), full_page=True)
    assert errors == []
    page.close()


def test_uncompressed_page_draws_too(browser, hop, solved, tmp_path):
    results, _ = solved
    out = tmp_path / "plain.html"
    report(hop, {"nlp": results["nlp"]}, out=out, exports=False,
           options=ReportOptions(compress=False))
    page, errors = _open(browser, out)
    assert page.evaluate("typeof Plotly") == "object" and errors == []
    assert _traces(page, "front")[0]["name"] == "nlp"      # no front: the strategies' points
    page.close()


def test_contents_exports_and_provenance(hop, solved, tmp_path):
    results, front = solved
    problem_file = hop.save(tmp_path / "hop.yaml")
    html = report(problem_file, results, front=front, options=ReportOptions(compress=False))
    # lat/lon hover (the problem has an origin), the table, the provenance
    assert "customdata[0]:.6f}°" in html and "47.37" in html
    assert hashlib.sha256(problem_file.read_bytes()).hexdigest() in html
    for col in ("risk", "time, s", "energy, J", "battery used, %", "verified", "status",
                "model"):
        assert f"<th>{col}" in html
    # one download link per format, each decoding to the export itself
    links = dict(re.findall(r'download="([^"]+)" href="data:application/octet-stream;base64,'
                            r'([^"]+)"', html))
    kinds = {Path(n).name.split(".", 1)[1] for n in links}
    assert kinds >= {"csv", "json", "geojson"}
    assert "point-mass (crazyflie)" in html                 # the model column says so
    # the knee is a point-mass solution (asked for, to stay fast): a flyable format is
    # embedded only as its verified quadrotor lift, else a note says why (issue 14)
    for kind, fmt in (("plan", "plan"), ("waypoints", "wpl"), ("px4.csv", "px4")):
        assert kind in kinds or (f"{fmt}: the &#x27;{fmt}&#x27; format is flown by an "
                                 "autopilot" in html and "fails verify" in html), kind
    if "plan" in kinds:
        plan = json.loads(base64.b64decode(links["report-hop-front-2.plan"]))
        assert plan["fileType"] == "Plan"


def test_demo_report_is_under_5_mb(tmp_path):
    # the quick demo on two of its strategies (each adds some 40 kB); the size is mostly
    # plotly's bundle (1.9 MB packed) and the knee's exports (0.5 MB)
    summary = run_demo(tmp_path, quick=True, strategies=("straight", "nlp"),
                       sweep_points=2, nodes=20)
    page = tmp_path / "report.html"
    assert str(page) in summary["files"] and (tmp_path / "terrain.png").exists()
    size = page.stat().st_size
    assert 1e6 < size < 5e6, size
    text = page.read_text()
    assert all(s["strategy"] in text for s in summary["strategies"])


def test_commands_write_reports(hop, tmp_path, capsys):
    problem_file = hop.save(tmp_path / "hop.yaml")
    out = tmp_path / "r.html"
    assert cli.main(["report", str(problem_file), "--out", str(out), "--strategies",
                     "straight,safest", "--sweep", "0"]) == 0
    assert "wrote" in capsys.readouterr().out and out.stat().st_size > 1e6
    assert cli.main(["report", str(problem_file), "--out", str(out), "--sweep", "0"]) == 2
    solve_html = tmp_path / "solve.html"
    assert cli.main(["solve", str(problem_file), "--strategy", "straight", "--report",
                     str(solve_html)]) == 0
    assert "straight" in solve_html.read_text()
    sweep_html = tmp_path / "sweep.html"
    assert cli.main(["sweep", str(problem_file), "--n", "2", "--budgets", "0", "--nodes", "12",
                     "--model", "pointmass", "--out", str(tmp_path / "front"), "--report",
                     str(sweep_html)]) in (0, 1)
    assert "Pareto front" in sweep_html.read_text()


def test_import_riskopt_report_stays_light():
    code = ("import sys, riskopt, riskopt.report; print([m for m in ('plotly', 'matplotlib', "
            "'casadi') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
