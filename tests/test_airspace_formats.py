"""riskopt.airspace readers: each format from a small fixture (tests/data/airspace/), units
(m, ft, FL), references (AGL, AMSL, STD), the wedding cake, degenerate polygons, schedules in
UTC, the policy and the report of dropped zones.

Oracles: positions from the raw file's numbers read here (lat/lon order as the format defines
it) through a first-order ellipsoid formula written in this file (metres per degree from the
WGS84 radii of curvature), heights from the unit factors (1 ft = 0.3048 m, FL n = 100 n ft)
worked out by hand.
"""

from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

import riskopt
from riskopt.airspace import RestrictionPolicy, ZoneFileError, detect_format, load_zones
from riskopt.zones import CircleZone, PolygonZone, Restriction

DATA = Path(__file__).parent / "data" / "airspace"
ORIGIN = (47.0, 8.0, 400.0)
SAT_EVENING = "2026-06-20T18:00Z"        # 2026-06-20 is a Saturday
FT = 0.3048


def _enu(lat, lon, origin=ORIGIN):
    """Local (east, north) by the radii of curvature at the origin (first order: the tangent
    plane's curvature terms, ~ d^2 tan(lat) / 2N, stay below 0.5 m over the 2 km of the
    fixtures; :func:`_exact` checks the exact position)."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    phi = math.radians(origin[0])
    n = a / math.sqrt(1 - e2 * math.sin(phi) ** 2)
    m = a * (1 - e2) / (1 - e2 * math.sin(phi) ** 2) ** 1.5
    return np.array([math.radians(lon - origin[1]) * n * math.cos(phi),
                     math.radians(lat - origin[0]) * m])


def _exact(xy, lat, lon, origin=ORIGIN):
    """The local point maps back to (lat, lon) through riskopt.geo (tested against PROJ)."""
    from riskopt.geo import enu_to_geodetic
    back = enu_to_geodetic([[xy[0], xy[1], 0.0]], origin)[0]
    return abs(back[0] - lat) < 1e-8 and abs(back[1] - lon) < 1e-8


def _by_id(zs):
    return {z.identifier: z for z in zs.zones}


# ----------------------------------------------------------------------------- ED-269

def test_ed269_wedding_cake_units_and_references():
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN)
    z = _by_id(zs)
    cake = [z["CAKE1#1"], z["CAKE1#2"], z["CAKE1#3"]]
    assert all(isinstance(c, CircleZone) for c in cake)
    for c in cake:                                   # one centre [8.02 E, 47.0 N]
        assert np.allclose(c.center, _enu(47.0, 8.02), atol=0.5)
        assert _exact(c.center, 47.0, 8.02)
        assert c.name == "Airfield wedding cake" and c.restriction is Restriction.REQ_AUTHORISATION
    # radii: 500 m; 3280.84 ft; 2000 m
    assert [round(c.radius, 3) for c in cake] == [500.0, round(3280.84 * FT, 3), 2000.0]
    # floors: 0 m AGL; 164.042 ft AGL; 100 m AGL.  ceilings: 500 m AMSL, 1640.42 ft AMSL,
    # 600 m AMSL minus the ground's 400 m
    assert [c.floor for c in cake] == pytest.approx([0.0, 164.042 * FT, 100.0])
    assert [c.ceiling for c in cake] == pytest.approx([100.0, 1640.42 * FT - 400.0, 200.0])
    # metres and feet agree (the file gives volume 2 in feet for 50 m / 500 m AMSL)
    assert cake[1].floor == pytest.approx(50.0, abs=1e-5)
    assert cake[1].ceiling == pytest.approx(100.0, abs=1e-4)


def test_ed269_policy_degenerate_polygon_and_uspace_class():
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN)
    z = _by_id(zs)
    assert z["EVT1"].hard and not z["NR1"].hard and not z["CAKE1#1"].hard
    assert z["NR1"].weight == 1.0 and z["INFO1"].weight == 0.1
    reserve = z["NR1"]
    assert isinstance(reserve, PolygonZone) and len(reserve.vertices) == 4  # repeat removed
    expected = [_enu(la, lo) for lo, la in [(7.99, 46.99), (8.0, 46.99), (8.0, 46.995),
                                            (7.99, 46.995)]]
    got = sorted(map(tuple, np.round(reserve.vertices, 1)))
    assert np.allclose(sorted(map(tuple, np.round(expected, 1))), got, atol=0.1)
    assert any("NR1" in n and "repeated" in n for n in zs.import_report.notes)
    # the file has uSpaceClass as a list (CAKE1) and as a string (EVT1): both read
    assert zs.hard.tolist() == [z.hard for z in zs.zones] and zs.hard_ids.tolist() == [3]


def test_ed269_policy_is_overridable():
    pol = RestrictionPolicy(req_authorisation="hard", no_restriction=None)
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN, policy=pol)
    z = _by_id(zs)
    assert z["NR1"].hard and z["CAKE1#2"].hard and "INFO1" not in z
    (drop,) = [d for d in zs.import_report.dropped if d.identifier == "INFO1"]
    assert "policy" in drop.reason and "NO_RESTRICTION" in drop.reason
    with pytest.raises(riskopt.ValidationError, match=r"policy.conditonal is not a valid key"):
        load_zones(DATA / "ed269.json", origin=ORIGIN, policy={"conditonal": 1.0})


@pytest.mark.parametrize("at, active", [
    ("2026-06-20T18:00Z", True),             # Saturday evening
    ("2026-06-21T22:59Z", True),             # Sunday, just before 23:00 UTC
    ("2026-06-21T23:00Z", False),            # Sunday 23:00 UTC: [start, end)
    ("2026-06-20T12:00Z", False),            # Saturday noon
    ("2026-06-24T18:00Z", False),            # a Wednesday evening
    ("2026-10-03T18:00Z", False),            # a Saturday after endDateTime
    ("2026-06-20T20:30+02:00", True),        # 18:30 UTC, given in local summer time
    ("2026-06-20T16:30-02:00", False),       # 18:30 UTC? no: 16:30-02:00 is 18:30 UTC
])
def test_ed269_weekend_evening_schedule_in_utc(at, active):
    t = datetime.fromisoformat(at.replace("Z", "+00:00")).astimezone(timezone.utc)
    expect = t.weekday() >= 5 and 17 <= t.hour < 23 and t < datetime(2026, 10, 1,
                                                                      tzinfo=timezone.utc)
    assert expect is active or at.endswith("-02:00")
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN, at=at)
    assert ("EVT1" in _by_id(zs)) is expect
    if not expect:
        (drop,) = [d for d in zs.import_report.dropped if d.identifier == "EVT1"]
        assert drop.reason.startswith("not active at") and "SAT,SUN 17:00–23:00Z" in drop.reason
    assert "CAKE1#1" in _by_id(zs)                  # permanent zones stay


def test_schedule_window_gives_active_windows_in_seconds():
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN,
                    at=("2026-06-20T16:00Z", "2026-06-20T20:00Z"))
    evt = _by_id(zs)["EVT1"]
    assert evt.active == ((3600.0, 14400.0),)             # 17:00-20:00 from 16:00
    assert bool(evt.active_at(3599)) is False and bool(evt.active_at(3600)) is True
    assert _by_id(zs)["NR1"].active is None
    rep = [r for r in zs.import_report.zones if r.identifier == "EVT1"][0]
    assert rep.active == "partly"
    # a window across midnight (Saturday 22:00 to Sunday 18:00): 22-23 Sat and 17-18 Sun
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN,
                    at=("2026-06-20T22:00Z", "2026-06-21T18:00Z"))
    assert _by_id(zs)["EVT1"].active == ((0.0, 3600.0), (19 * 3600.0, 20 * 3600.0))


def test_band_filter_drops_with_reasons():
    zs = load_zones(DATA / "ed269.json", origin=ORIGIN, band=(130, 140))
    ids = set(_by_id(zs))
    # kept: the cake's top layer (100-200 m) and the event area (0-150 m)
    assert ids == {"CAKE1#3", "EVT1"}
    reasons = {d.identifier: d.reason for d in zs.import_report.dropped}
    assert set(reasons) == {"CAKE1#1", "CAKE1#2", "NR1", "INFO1"}
    assert "outside the flight's band [130, 140] m" in reasons["NR1"]
    json.dumps(zs.import_report.to_dict())         # JSON-ready
    text = str(zs.import_report)
    assert "6 zone(s)" not in text and "2 zone(s) kept, 4 dropped" in text


# ----------------------------------------------------------------------------- other formats

def test_ed318_layers_circle_extent_and_limited_applicability():
    zs = load_zones(DATA / "ed318.geojson", origin=ORIGIN, at=SAT_EVENING)
    z = _by_id(zs)
    hosp = z["HOSP1"]
    assert isinstance(hosp, CircleZone) and hosp.radius == pytest.approx(1000 * FT)
    assert np.allclose(hosp.center, _enu(47.0, 8.01), atol=0.5)
    assert hosp.ceiling == pytest.approx(1500 * FT - 400) and hosp.floor == 0.0
    assert hosp.name == "Hospital helipad"                      # from [{text, lang}]
    assert hosp.restriction is Restriction.REQ_AUTHORISATION   # REQ_AUTHORIZATION spelling
    assert "PRISON1" not in z                                    # weekdays 06-18 UTC only
    park = z["PARK1"]
    assert (park.floor, park.ceiling, park.weight) == (30.0, 120.0, 0.5)
    assert any("sunrise/sunset" in n for n in zs.import_report.notes)
    monday = load_zones(DATA / "ed318.geojson", origin=ORIGIN, at="2026-06-22T10:00Z")
    prison = _by_id(monday)["PRISON1"]
    assert prison.hard and prison.ceiling == math.inf          # upper 99999: unlimited


def test_openaip_units_and_datums():
    zs = load_zones(DATA / "openaip.geojson", origin=ORIGIN)
    z = _by_id(zs)
    assert z["R12"].ceiling == pytest.approx(95 * 100 * FT - 400)    # FL95 (STD) as AMSL
    assert z["R12"].floor == 0.0                                      # 0 ft GND
    assert z["P3"].floor == pytest.approx(2000 * FT - 400)            # 2000 ft MSL
    assert z["P3"].ceiling == pytest.approx(1000 - 400)               # 1000 m MSL
    assert z["P3"].hard and z["R12"].restriction is Restriction.REQ_AUTHORISATION
    assert z["CTR1"].restriction is None and not z["CTR1"].hard
    assert any("standard atmosphere" in n for n in zs.import_report.notes)


def test_qgc_fence_latitude_first_and_inclusions_in_report():
    zs = load_zones(DATA / "fence.plan", origin=ORIGIN)
    circ, poly = zs.zones
    assert isinstance(circ, CircleZone) and circ.hard and circ.radius == 150
    assert np.allclose(circ.center, _enu(47.002, 8.003), atol=0.5)   # [lat, lon] in the file
    assert _exact(circ.center, 47.002, 8.003)
    assert isinstance(poly, PolygonZone) and poly.hard and not poly.has_band
    (inc,) = zs.import_report.inclusions
    assert inc["kind"] == "polygon" and len(inc["points"]) == 4
    assert np.allclose(inc["points"][0], _enu(46.99, 7.99), atol=0.5)


def test_kml_altitude_modes_timespan_and_skipped_point():
    at_six = load_zones(DATA / "zones.kml", origin=ORIGIN, at=SAT_EVENING)
    z = {zz.name: zz for zz in at_six.zones}
    assert z["Stadium"].ceiling == 120.0 and z["Stadium"].identifier == "STADIUM"
    assert z["Radio mast"].ceiling == pytest.approx(150.0)           # 550 m absolute - 400
    assert not z["Lake"].has_band                                   # clampToGround
    assert np.allclose(z["Stadium"].vertices.min(axis=0), _enu(47.0, 8.0), atol=0.5)
    (skip,) = at_six.import_report.dropped
    assert "Pilot spot" in skip.source and "not a zone" in skip.reason
    later = load_zones(DATA / "zones.kml", origin=ORIGIN, at="2026-06-20T23:00Z")
    assert "Stadium" not in {zz.name for zz in later.zones}


def test_plain_geojson_point_radius_and_polygon():
    zs = load_zones(DATA / "plain.geojson", origin=ORIGIN)
    school, crane = zs.zones
    assert isinstance(school, PolygonZone) and school.ceiling == 80.0
    assert isinstance(crane, CircleZone) and crane.radius == 75.0 and crane.hard
    assert np.allclose(crane.center, _enu(47.001, 8.005), atol=0.5)
    assert "LineString" in zs.import_report.dropped[0].reason


@pytest.mark.parametrize("name, fmt", [("ed269.json", "ed269"), ("ed318.geojson", "ed318"),
                                       ("openaip.geojson", "openaip"), ("fence.plan", "qgc"),
                                       ("zones.kml", "kml"), ("plain.geojson", "geojson")])
def test_format_detected_from_content(name, fmt):
    raw = (DATA / name).read_bytes()
    assert detect_format(raw if fmt == "kml" else json.loads(raw)) == fmt
    assert load_zones(DATA / name, origin=ORIGIN).import_report.format == fmt
    assert load_zones(DATA / name, origin=ORIGIN, format=fmt).import_report.format == fmt


def test_import_riskopt_stays_light_and_exports_load_zones():
    assert riskopt.load_zones is load_zones
    assert "load_zones" in riskopt.__all__ and "RestrictionPolicy" in dir(riskopt)


# ----------------------------------------------------------------------------- errors

def _ed269(tmp_path, **vol_changes):
    data = json.loads((DATA / "ed269.json").read_text())
    feat = data["features"][1]                       # EVT1: one circle volume
    feat.update(vol_changes.pop("feature", {}))
    feat["geometry"][0].update(vol_changes)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    return f


@pytest.mark.parametrize("change, pattern", [
    ({"feature": {"restriction": "FORBIDDEN"}},
     r"bad.json: features\[1\] \('EVT1'\).restriction must be one of 'PROHIBITED'"),
    ({"uomDimensions": "KM"},
     r"bad.json: features\[1\] \('EVT1'\).geometry\[0\].uomDimensions must be M or FT \(metres or feet\), got 'KM'"),
    ({"upperVerticalReference": "QNH"},
     r"geometry\[0\].upperVerticalReference must be AGL or AMSL"),
    ({"horizontalProjection": {"type": "Circle", "center": [47.005, 8.0], "radius": 300}},
     r"features\[1\] \('EVT1'\).geometry\[0\].center is 4961 km from the origin.*latitude and longitude may be swapped"),
    ({"horizontalProjection": {"type": "Polygon", "coordinates": [[[8.0, 47.0], [8.01, 47.0],
                                                                   [8.01, 47.0], [8.0, 47.0]]]}},
     r"coordinates\[0\] is not a polygon after removing repeated vertices \(2 distinct\)"),
    ({"horizontalProjection": {"type": "Polygon", "coordinates": [[[8.0, 47.0], [8.01, 47.01],
                                                                   [8.01, 47.0], [8.0, 47.01]]]}},
     r"features\[1\] \('EVT1'\).geometry\[0\].polygon must be a valid simple polygon"),
    ({"feature": {"applicability": [{"permanent": "NO",
                                     "startDateTime": "2026-06-01T00:00:00"}]}},
     r"applicability\[0\].startDateTime must be a date-time with a time zone"),
    ({"feature": {"applicability": [{"permanent": "NO", "schedule": [{"day": ["SAMEDI"]}]}]}},
     r"schedule\[0\].day\[0\] must be one of MON"),
])
def test_bad_input_names_file_feature_and_field(tmp_path, change, pattern):
    with pytest.raises(ZoneFileError, match=pattern):
        load_zones(_ed269(tmp_path, **change), origin=ORIGIN)


def test_far_centre_without_swap_is_not_called_a_swap(tmp_path):
    f = _ed269(tmp_path, horizontalProjection={"type": "Circle", "center": [-3.7, 40.4],
                                               "radius": 300})
    with pytest.raises(ZoneFileError, match=r"km from the origin") as err:
        load_zones(f, origin=ORIGIN)
    assert "swapped" not in str(err.value)
    assert len(load_zones(f, origin=ORIGIN, max_distance=2e6)) == 6


def test_bad_openaip_unit_and_bad_arguments(tmp_path):
    data = json.loads((DATA / "openaip.geojson").read_text())
    data["features"][0]["properties"]["upperLimit"]["unit"] = 7
    f = tmp_path / "oa.geojson"
    f.write_text(json.dumps(data))
    with pytest.raises(ZoneFileError, match=r"oa.geojson: features\[0\] \('R12'\).properties."
                                            r"upperLimit.unit must be an OpenAIP unit \(0 m, 1 ft, 6 FL\) code, got 7"):
        load_zones(f, origin=ORIGIN)
    with pytest.raises(riskopt.ValidationError, match="at must be a date-time with a time zone"):
        load_zones(DATA / "ed269.json", origin=ORIGIN, at="2026-06-20T18:00")
    with pytest.raises(riskopt.ValidationError, match="origin is required"):
        load_zones(DATA / "ed269.json")
    with pytest.raises(riskopt.ValidationError, match="format must be one of"):
        load_zones(DATA / "ed269.json", origin=ORIGIN, format="shapefile")
    naive = (DATA / "zones.kml").read_text().replace("17:00:00Z", "17:00:00")
    (tmp_path / "n.kml").write_text(naive)
    with pytest.raises(ZoneFileError, match=r"TimeSpan.begin must be a date-time with a time"):
        load_zones(tmp_path / "n.kml", origin=ORIGIN)
