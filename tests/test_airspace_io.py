"""Airspace round trips and plumbing: export zones (QGC .plan geoFence, GeoJSON) and import
them back (the same zones, within the tangent plane round trip's millimetres); the MAVLink fence
file checked with pymavlink's own fence loader and command numbers; the ``riskopt zones``
command; problem files naming zone files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from riskopt import Problem, Rectangle
from riskopt.airspace import load_zones
from riskopt.cli import main
from riskopt.errors import ValidationError
from riskopt.geometry import Straight
from riskopt.io import export
from riskopt.problem import load_problem, problem_from_dict
from riskopt.zones import CircleZone, PolygonZone

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "airspace"
ORIGIN = (47.0, 8.0, 400.0)
MM = 1e-3


def _zones():
    return [
        CircleZone([400, 150], 120.0, weight=2.0, profile="linear", ceiling=90, floor=10,
                   identifier="A", name="alpha", restriction="CONDITIONAL"),
        CircleZone([700, -200], 80.0, hard=True, identifier="P", restriction="PROHIBITED"),
        # no active windows here: a path's export measures its exposure, which a windowed zone
        # refuses without times (issue 17); GeoJSON writes and reads `active` all the same
        PolygonZone([[900, 100], [1100, 120], [1050, 300], [880, 260]], weight=0.5,
                    ceiling=120, hard=True, name="reserve"),
        PolygonZone([[200, -300], [350, -320], [300, -150]], hard=True, floor=200),
    ]


def _problem(zones):
    return Problem("rt", zones, start=[0, 0], goal=[1500, 0],
                   terrain=Rectangle(-200, 1700, -600, 600), altitude=60,
                   origin={"lat": ORIGIN[0], "lon": ORIGIN[1], "alt": ORIGIN[2]})


def _same_polygon(a, b):
    va, vb = a.vertices, b.vertices
    assert len(va) == len(vb)
    k = int(np.argmin(np.linalg.norm(vb - va[0], axis=1)))     # same ring, maybe rotated
    assert np.abs(np.roll(vb, -k, axis=0) - va).max() < MM


def test_geojson_export_round_trips_zones_with_bands(tmp_path):
    zones = _zones()
    path = export(Straight([0, 0], [1500, 0]), tmp_path / "r.geojson", problem=_problem(zones)).path
    back = load_zones(path, origin=ORIGIN)
    assert back.import_report.format == "geojson"
    assert [d.reason for d in back.import_report.dropped] == ["the route of an export, not a zone"]
    assert len(back) == len(zones)
    for z, b in zip(zones, back.zones):
        assert type(z) is type(b)
        for key in ("floor", "ceiling", "hard", "active", "identifier", "name", "restriction",
                    "weight", "profile"):
            assert getattr(b, key) == getattr(z, key), key
        if isinstance(z, CircleZone):                      # an exact circle, not the 64-gon
            assert np.abs(b.center - z.center).max() < MM and abs(b.radius - z.radius) < MM
        else:
            _same_polygon(z, b)


def test_qgc_plan_carries_the_hard_zones_as_a_geofence(tmp_path):
    zones = _zones()
    rep = export(Straight([0, 0], [1500, 0]), tmp_path / "m.plan", problem=_problem(zones))
    fence = json.loads(rep.path.read_text())["geoFence"]
    # hard zones whose band holds the flight's 60 m: P (circle) and the reserve (polygon); the
    # soft zone A and the hard polygon from 200 m up are not fences
    assert [c["inclusion"] for c in fence["circles"]] == [False]
    assert [p["inclusion"] for p in fence["polygons"]] == [True, False]
    assert any("soft zone" in n for n in rep.notes)
    assert any("band misses the flight's altitudes" in n for n in rep.notes)
    back = load_zones(rep.path, origin=ORIGIN)
    circle, poly = back.zones
    assert circle.hard and np.abs(circle.center - zones[1].center).max() < MM
    assert abs(circle.radius - zones[1].radius) < MM
    assert poly.hard
    _same_polygon(zones[2], poly)
    (terrain,) = back.import_report.inclusions             # the terrain, as inclusion fence
    corners = np.array(terrain["points"])
    assert np.abs(corners.min(axis=0) - [-200, -600]).max() < MM
    assert np.abs(corners.max(axis=0) - [1700, 600]).max() < MM


def test_mavlink_fence_file_reads_in_pymavlink(tmp_path):
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil, mavwp

    zones = _zones()
    rep = export(Straight([0, 0], [1500, 0]), tmp_path / "m.fence.waypoints",
                 problem=_problem(zones))
    loader = mavwp.MissionItemProtocol_Fence()
    assert loader.load(str(rep.path)) == 1 + 4 + 4 + 1      # return, terrain, reserve, circle
    items = [loader.item(i) for i in range(loader.count())]
    m = mavutil.mavlink
    assert [it.command for it in items] == (
        [m.MAV_CMD_NAV_FENCE_RETURN_POINT] + [m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION] * 4
        + [m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION] * 4
        + [m.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION])
    assert [it.seq for it in items] == list(range(len(items)))
    assert all(it.param1 == 4 for it in items[1:9])           # vertex count of each polygon
    assert items[-1].param1 == pytest.approx(80.0)            # circle radius, m
    assert items[0].x == pytest.approx(ORIGIN[0]) and items[0].y == pytest.approx(ORIGIN[1])
    assert items[0].z == pytest.approx(ORIGIN[2] + 60)        # return point at the flight's


def test_cli_zones_lists_zones_and_drops(capsys):
    code = main(["zones", str(DATA / "ed269.json"), "--origin", "47,8,400",
                 "--at", "2026-06-20T12:00Z", "--band", "20,60"])
    out = capsys.readouterr().out
    assert code == 0
    assert "CAKE1#1" in out and "NR1" in out and "REQ_AUTHORISATION" in out
    assert "dropped features[1] ('EVT1').geometry[0]: not active at 2026-06-20T12:00:00Z" in out
    assert "outside the flight's band [20, 60] m" in out
    assert main(["zones", str(DATA / "ed269.json"), "--origin", "47,8,400", "--json",
                 "--at", "2026-06-20T16:00Z/2026-06-20T20:00Z"]) == 0
    data = json.loads(capsys.readouterr().out)
    evt = [z for z in data["zones"] if z["identifier"] == "EVT1"][0]
    assert evt["active"] == "partly" and evt["hard"] is True


def test_cli_zones_bad_input_exit_2_names_the_swap():
    proc = subprocess.run([sys.executable, "-m", "riskopt", "zones", str(DATA / "ed269.json"),
                           "--origin", "8,47,400"], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "ed269.json: features[0] ('CAKE1').geometry[0].center" in proc.stderr
    assert "latitude and longitude may be swapped" in proc.stderr


def _problem_file(tmp_path, zones_entries, **extra):
    (tmp_path / "zones").mkdir(exist_ok=True)
    (tmp_path / "zones" / "z.json").write_bytes((DATA / "ed269.json").read_bytes())
    data = {"name": "ref", "zones": zones_entries, "start": [-2500, 0], "goal": [2500, 0],
            "altitude": 60, "origin": {"lat": 47.0, "lon": 8.0, "alt": 400}, **extra}
    f = tmp_path / "p.json"
    f.write_text(json.dumps(data))
    return f


def test_problem_file_names_zone_files_mixed_with_inline_zones(tmp_path):
    inline = {"center": [0, -900], "radius": 50}
    f = _problem_file(tmp_path, [inline, {"file": "zones/z.json", "format": "ed269"}],
                      departure="2026-06-20T18:00Z")
    prob = load_problem(f)            # at: the hour from the departure, EVT1 active in it
    ids = [z.identifier for z in prob.zones]
    # band defaults to the problem's altitude (60 m): the cake's 100-200 m layer is dropped
    assert ids[0] is None and "EVT1" in ids and "CAKE1#3" not in ids and len(prob.zones) == 6
    assert prob.zones.hard.tolist().count(True) == 1
    noon = load_problem(_problem_file(tmp_path, [inline, {"file": "zones/z.json",
                                                          "at": "2026-06-20T12:00Z"}],
                                      departure="2026-06-20T18:00Z"))
    assert "EVT1" not in [z.identifier for z in noon.zones]
    # the round trip inlines the zones read: the saved problem needs no zone file
    again = problem_from_dict(prob.to_dict())
    assert again == prob and again.zones == prob.zones
    saved = prob.save(tmp_path / "elsewhere" / "p.yaml")
    assert load_problem(saved) == prob


def test_problem_file_keeps_a_zone_that_becomes_active_during_the_flight(tmp_path):
    """Departing at 16:45 on a Saturday, EVT1 (weekend evenings from 17:00) is not active at
    departure but is 15 min into the flight: the default window (an hour from the departure)
    keeps it, active from 900 s; a shorter window drops it, and an explicit instant does."""
    entry = {"file": "zones/z.json", "format": "ed269"}
    prob = load_problem(_problem_file(tmp_path, [entry], departure="2026-06-20T16:45Z"))
    evt = [z for z in prob.zones if z.identifier == "EVT1"]
    assert len(evt) == 1 and evt[0].hard and evt[0].active == ((900.0, 3600.0),)
    short = load_problem(_problem_file(tmp_path, [dict(entry, window=600)],
                                       departure="2026-06-20T16:45Z"))
    assert "EVT1" not in [z.identifier for z in short.zones]
    instant = load_problem(_problem_file(tmp_path, [dict(entry, at="2026-06-20T16:45Z")],
                                         departure="2026-06-20T16:45Z"))
    assert "EVT1" not in [z.identifier for z in instant.zones]
    with pytest.raises(ValidationError, match=r"zones\[0\].window applies only without 'at'"):
        load_problem(_problem_file(tmp_path, [dict(entry, at="2026-06-20T16:45Z", window=60)]))


@pytest.mark.parametrize("entry, extra, pattern", [
    ({"file": "zones/z.json"}, {"origin": None}, r"zones\[0\].file needs the problem's origin"),
    ({"file": "zones/missing.json"}, {}, r"zones\[0\] \(zones/missing.json\): path does not "),
    ({"file": "zones/z.json", "fromat": "ed269"}, {},
     r"zones\[0\].fromat is not a valid key.*did you mean 'format'"),
    ({"file": "zones/z.json", "at": "2026-06-20T18:00"}, {},
     r"zones\[0\] \(zones/z.json\): at must be a date-time with a time zone"),
])
def test_problem_file_zone_reference_errors(tmp_path, entry, extra, pattern):
    f = _problem_file(tmp_path, [entry], **extra)
    with pytest.raises(Exception, match=pattern) as err:
        load_problem(f)
    assert str(err.value).startswith(str(f))


def test_shipped_airspace_problem_differs_between_afternoon_and_evening(capsys):
    """The festival ground (PROHIBITED on weekend evenings) is read only for the evening
    departure; there the path goes round it and still clears every hard zone, at zero risk."""
    from riskopt.airspace_demo import AIRSPACE_PROBLEM, run_airspace_demo

    prob = load_problem(AIRSPACE_PROBLEM)                   # departure 19:00Z in the file
    assert [z.identifier for z in prob.zones if z.hard] == ["FEST"]
    out = run_airspace_demo(times=("2026-06-20T14:00Z", "2026-06-20T19:00Z"), fly=False)
    day, evening = out["rows"]
    assert day["hard"] == [] and evening["hard"] == ["FEST"]
    assert day["length"] == pytest.approx(6000.0, abs=1e-6)          # the straight line
    assert evening["length"] > day["length"] + 100                    # the detour
    assert evening["hard_zones_clear"] and day["hard_zones_clear"]
    # the day's straight line crosses the festival ground (3 km to 3 km through the origin)
    fest = [z for z in prob.zones if z.identifier == "FEST"][0]
    assert fest.contains(np.array([[0.0, 0.0]]))[0]
    assert main(["airspace-demo", "--no-fly", "--at", "2026-06-20T19:00Z"]) == 0
    assert "FEST" in capsys.readouterr().out
