"""Exports: layouts of REFERENCE §5, round trips, geodesy against PROJ, atomic writes."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np
import pytest

from riskopt import exports as ex
from riskopt.errors import ExportError, ValidationError
from riskopt.exposure import path_exposure
from riskopt.geo import enu_to_geodetic, geodetic_to_enu
from riskopt.geometry import Arc, Path, Straight
from riskopt.trajectory import Trajectory
from riskopt.trajopt import PointMass, Quadrotor
from riskopt.zones import CircleZone, ZoneSet

ORIGIN = (45.4215, -75.6972, 70.0)


@pytest.fixture(scope="module")
def cruise():
    """A point-mass trajectory at 2 m/s along x, at 30 m, through a zone (flyable formats
    write its quadrotor lift, ``lift=True``)."""
    m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
    t = np.linspace(0.0, 10.0, 51)
    x = np.zeros((51, 6))
    x[:, 0] = 2 * t
    x[:, 2] = 30.0
    x[:, 3] = 2.0
    return Trajectory(t, x, np.tile([0.0, 0.0, 9.81], (50, 1)), m)


@pytest.fixture(scope="module")
def detour():
    """A path round a zone of radius 19 m along a circle of radius 20 m (clearance 1 m)."""
    zone = ZoneSet([CircleZone([50, 20], 19.0)])
    path = Path([Straight([0, 0], [50, 0]), Arc([50, 20], 20.0, -math.pi / 2, math.pi),
                 Straight([50, 40], [0, 40])])
    return path, zone


def test_enu_geodetic_matches_proj_to_a_centimetre_at_10_km():
    import pyproj
    lat0, lon0, h0 = ORIGIN
    pipe = (f"+proj=pipeline +step +proj=cart +ellps=WGS84 +step +proj=topocentric "
            f"+ellps=WGS84 +lat_0={lat0} +lon_0={lon0} +h_0={h0}")
    tr = pyproj.Transformer.from_pipeline(pipe)
    rng = np.random.default_rng(0)
    enu = rng.uniform(-10_000, 10_000, (200, 3))
    enu[:, 2] = rng.uniform(-50, 500, 200)
    lla = enu_to_geodetic(enu, ORIGIN)
    e, n, u = tr.transform(lla[:, 1], lla[:, 0], lla[:, 2])
    err = np.linalg.norm(np.column_stack([e, n, u]) - enu, axis=1)
    assert err.max() < 0.01
    np.testing.assert_allclose(geodetic_to_enu(lla, ORIGIN), enu, atol=1e-6)


def test_plan_layout(cruise, tmp_path):
    rep = ex.export(cruise, tmp_path / "m.plan", origin=ORIGIN, lift=True)
    plan = ex.read_plan(rep.path)
    assert (plan["fileType"], plan["version"], plan["groundStation"]) == ("Plan", 1,
                                                                          "QGroundControl")
    mission = plan["mission"]
    assert (mission["version"], mission["firmwareType"], mission["vehicleType"],
            mission["globalPlanAltitudeMode"]) == (2, 12, 2, 1)
    assert mission["plannedHomePosition"] == list(ORIGIN)
    assert plan["geoFence"] == {"version": 2, "circles": [], "polygons": []}
    assert plan["rallyPoints"] == {"version": 2, "points": []}
    cmds = [it["command"] for it in mission["items"]]
    assert cmds[0] == 22 and cmds[-1] == 21 and 16 in cmds and 178 in cmds
    for k, it in enumerate(mission["items"], start=1):
        assert set(it) == {"type", "autoContinue", "command", "doJumpId", "frame", "params",
                           "AMSLAltAboveTerrain", "Altitude", "AltitudeMode"}
        assert it["doJumpId"] == k and len(it["params"]) == 7
    speed = next(it for it in mission["items"] if it["command"] == 178)
    assert speed["params"][1] == pytest.approx(2.0, rel=1e-6)
    wp = [it for it in mission["items"] if it["command"] == 16][-1]
    back = geodetic_to_enu(np.array([[wp["params"][4], wp["params"][5], ORIGIN[2] + 30.0]]),
                           ORIGIN)
    np.testing.assert_allclose(back[0], [20.0, 0.0, 30.0], atol=1e-3)


def test_wpl_layout_and_zero_risk_waypoints(detour, tmp_path):
    path, zone = detour
    rep = ex.export(path, tmp_path / "m.waypoints", origin=ORIGIN, zones=zone, max_deviation=0.8)
    lines = rep.path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    assert all(len(line.split("\t")) == 12 for line in lines[1:])
    items = ex.read_wpl(rep.path)
    assert items[0]["current"] == 1 and items[0]["frame"] == 0
    nav = [it for it in items[1:] if it["command"] in (16, 22)]
    enu = geodetic_to_enu(np.array([[it["lat"], it["lon"], ORIGIN[2]] for it in nav]), ORIGIN)
    assert path_exposure(enu[:, 0:2], zone).total == 0.0
    # within the stated deviation of the path: every dense point of the path near the polyline
    dense = path.sample(0.01)
    seg_a, seg_b = enu[:-1, 0:2], enu[1:, 0:2]
    d = seg_b - seg_a
    dist = []
    for p in dense:
        t = np.clip(np.einsum("ij,ij->i", p - seg_a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        dist.append(np.min(np.linalg.norm(seg_a + t[:, None] * d - p, axis=1)))
    assert max(dist) <= rep.max_deviation + 0.01


def test_path_exports_keep_a_zero_risk_path_out_of_neighbouring_zones(tmp_path):
    """Zones 0.01 m apart: a plain circumscribed sampling of the safest path bulges into the
    neighbour (exposure ~7e-3); the exports sample it with the zones to avoid."""
    from riskopt import safest_path

    zones = ZoneSet.from_circles([[0, 0], [-2.01, 0], [2.01, 0]], 1.0)
    res = safest_path(zones, [0, -3], [0, 3])
    assert res.exposure == 0.0
    assert path_exposure(res.path.sample(0.1), zones).total > 0        # the plain sampling
    for name in ("p.csv", "p.waypoints", "p.geojson"):
        rep = ex.export(res.path, tmp_path / name, origin=ORIGIN, zones=zones, max_deviation=0.1)
        if name.endswith(".csv"):
            cols = ex.read_csv(rep.path)
            xy = np.column_stack([cols["x"], cols["y"]])
        elif name.endswith(".waypoints"):
            nav = [it for it in ex.read_wpl(rep.path)[1:] if it["command"] in (16, 22)]
            xy = geodetic_to_enu(np.array([[it["lat"], it["lon"], ORIGIN[2]] for it in nav]),
                                 ORIGIN)[:, 0:2]
        else:
            coords = json.loads(rep.path.read_text())["features"][0]["geometry"]["coordinates"]
            xy = geodetic_to_enu(np.array([[la, lo, al] for lo, la, al in coords]),
                                 ORIGIN)[:, 0:2]
        # geographic files round to 1e-9 degrees (~0.1 mm), which can push a vertex that
        # touches a zone 0.1 mm inside it: exposure of order (1e-4 m)^1.5; local metres exact
        tol = 1e-12 if name.endswith(".csv") else 1e-6
        assert path_exposure(xy, zones).total <= tol, name


def test_geojson(detour, tmp_path):
    path, zone = detour
    rep = ex.export(path, tmp_path / "m.geojson", origin=ORIGIN, zones=zone)
    gj = json.loads(rep.path.read_text())
    assert gj["type"] == "FeatureCollection"
    line = gj["features"][0]["geometry"]
    assert line["type"] == "LineString" and len(line["coordinates"][0]) == 3
    lon, lat, _alt = line["coordinates"][0]
    assert lat == pytest.approx(ORIGIN[0], abs=1e-6) and lon == pytest.approx(ORIGIN[1], abs=1e-6)
    ring = np.array(gj["features"][1]["geometry"]["coordinates"][0])
    assert np.array_equal(ring[0], ring[-1])
    x, y = ring[:, 0], ring[:, 1]
    assert 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0       # counter-clockwise
    assert gj["features"][1]["properties"]["radius_m"] == 19.0


def test_csv_json_round_trip_and_risk_columns(cruise, tmp_path):
    zone = ZoneSet([CircleZone([10, 3], 5.0)])
    rep = ex.export(cruise, tmp_path / "t.csv", zones=zone)
    cols = ex.read_csv(rep.path)
    np.testing.assert_array_equal(cols["t"], cruise.t)
    np.testing.assert_array_equal(cols["x"], cruise.x[:, 0])
    assert cols["cumulative_risk"][-1] == pytest.approx(cruise.exposure(zone).total, rel=1e-9)
    assert np.all(np.diff(cols["cumulative_risk"]) >= -1e-12)
    assert cols["cumulative_energy"][-1] == pytest.approx(cruise.energy(), rel=1e-9)
    js = ex.read_json(ex.export(cruise, tmp_path / "t.json", zones=zone).path)
    assert js["riskopt_version"] and js["units"]["power"] == "W"
    np.testing.assert_array_equal(js["columns"]["power"], cols["power"])
    assert js["metrics"]["risk"] == pytest.approx(cruise.exposure(zone).total)


def test_crazyflie_matches_trajectory(cruise, tmp_path):
    rep = ex.export(cruise, tmp_path / "t.crazyflie.csv", lift=True)
    header = rep.path.read_text().splitlines()[0].split(",")
    assert len(header) == 33 and header[0] == "Duration" and header[1] == "x^0" and \
        header[-1] == "yaw^7"
    dur, coef = ex.read_crazyflie(rep.path)
    assert len(dur) <= ex.CRAZYFLIE_MAX_PIECES and dur.sum() == pytest.approx(cruise.duration)
    ts = np.linspace(0, cruise.duration, 301)
    fit = ex._eval_pieces(dur, coef, ts, 0.0)[:, 0:3]
    err = np.max(np.linalg.norm(fit - cruise.sample(ts)[:, 0:3], axis=1))
    assert err <= rep.max_deviation + 1e-9 and err < 1e-6
    with pytest.raises(ExportError, match="max_pieces"):
        quad = _hover_then_move()
        ex.export(quad, tmp_path / "q.crazyflie.csv", max_pieces=1, tolerance=1e-9)


@pytest.fixture(scope="module")
def smoothed():
    """A smoothing result with a constant yaw of 0.3 rad (degree-7 pieces in x, y, z, yaw)."""
    from riskopt.trajopt.smoothing import smooth

    return smooth([[0, 0], [10, 0], [10, 6]], "rpg-quad", corridor=0.5, yaw=0.3)


def test_crazyflie_yaw_note_is_modulo_two_pi(tmp_path):
    """A yaw of 4 rad is -2.28 rad as the attitude says: the same heading, no error."""
    from riskopt.trajopt.smoothing import smooth

    res = smooth([[0, 0], [10, 0], [10, 6]], "rpg-quad", corridor=0.5, yaw=4.0)
    rep = ex.export(res, tmp_path / "y.crazyflie.csv")
    note = next(n for n in rep.notes if n.startswith("yaw within"))
    assert float(note.split()[2]) < 1e-6, note
    _dur, coef = ex.read_crazyflie(rep.path)
    np.testing.assert_array_equal(coef[:, 0, 3], 4.0)


def test_crazyflie_export_copies_the_pieces(smoothed, tmp_path):
    """All four dimensions are copied: yaw^0 is the smoothing's yaw, as PX4 and the fit say."""
    rep = ex.export(smoothed, tmp_path / "s.crazyflie.csv")
    assert "pieces copied from the smooth representation" in rep.notes
    dur, coef = ex.read_crazyflie(rep.path)
    np.testing.assert_array_equal(dur, smoothed.polynomial.durations)
    np.testing.assert_array_equal(coef, smoothed.polynomial.coefficients)   # x, y, z and yaw
    np.testing.assert_array_equal(coef[:, 0, 3], 0.3)
    assert rep.max_deviation < 1e-6
    # the fit from the bare trajectory carries the same (Mellinger) yaw, although the vehicle
    # tilts and its Z-Y-X Euler yaw wanders
    fitted = ex.export(smoothed.trajectory, tmp_path / "t.crazyflie.csv")
    assert any(n.startswith("fitted") for n in fitted.notes)
    f_dur, f_coef = ex.read_crazyflie(fitted.path)
    ts = np.linspace(0.0, smoothed.duration, 201)
    np.testing.assert_allclose(ex._eval_pieces(f_dur, f_coef, ts, 0.0)[:, 3], 0.3, atol=1e-6)
    assert np.ptp(ex._yaw_of(smoothed.trajectory, "zyx")) > 0.01
    # PX4 (NED): yaw is pi/2 - the ENU yaw, here at the level start
    px4 = ex.read_px4(ex.export(smoothed, tmp_path / "s.px4.csv").path)
    assert px4["yaw"][0] == pytest.approx(math.pi / 2 - 0.3, abs=1e-9)


def test_crazyflie_pieces_without_yaw_get_the_trajectory_yaw(smoothed, tmp_path):
    @dataclass
    class _Poly:
        durations: np.ndarray
        coefficients: np.ndarray

    @dataclass
    class _Result:
        trajectory: Trajectory
        polynomial: _Poly

    three = _Result(smoothed.trajectory, _Poly(smoothed.polynomial.durations,
                                               smoothed.polynomial.coefficients[:, :, :3]))
    dur, coef = ex.read_crazyflie(ex.export(three, tmp_path / "c.crazyflie.csv").path)
    np.testing.assert_array_equal(coef[:, :, :3], smoothed.polynomial.coefficients[:, :, :3])
    np.testing.assert_allclose(coef[:, 0, 3], 0.3, atol=1e-12)


def test_json_risk_units_and_rate_integrates_to_cumulative(cruise, tmp_path):
    from riskopt.zones import PolygonZone

    linear = ZoneSet([CircleZone([10, 3], 5.0)])
    uniform = ZoneSet([CircleZone([10, 3], 5.0, profile="uniform")])
    square = ZoneSet([PolygonZone([[8, -2], [12, -2], [12, 2], [8, 2]], weight=0.5)])
    expect = {("linear", "distance"): ("m^2/s", "m^2"), ("linear", "time"): ("m", "m*s"),
              ("uniform", "distance"): ("m/s", "m"), ("uniform", "time"): ("1", "s"),
              ("square", "distance"): ("m/s", "m")}
    sets = {"linear": linear, "uniform": uniform, "square": square}
    for (name, per), units in expect.items():
        js = ex.read_json(ex.export(cruise, tmp_path / f"{name}-{per}.json", zones=sets[name],
                                    per=per, dt=0.01).path)
        assert (js["units"]["risk_rate"], js["units"]["cumulative_risk"]) == units
        c = js["columns"]
        # risk_rate is d(cumulative_risk)/dt, whatever the zone's profile
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (c["risk_rate"][1:]
                                                          + c["risk_rate"][:-1])
                                                   * np.diff(c["t"]))])
        np.testing.assert_allclose(integral, c["cumulative_risk"], atol=0.02 * max(
            c["cumulative_risk"][-1], 1e-9))
        assert c["cumulative_risk"][-1] == pytest.approx(js["metrics"]["risk"], rel=1e-9)
    mixed = ZoneSet([CircleZone([10, 3], 5.0), PolygonZone([[30, -1], [32, -1], [32, 1]])])
    js = ex.read_json(ex.export(cruise, tmp_path / "mixed.json", zones=mixed).path)
    assert js["units"]["cumulative_risk"] == "density*m" and "risk_density" in js


def _hover_then_move():
    m = Quadrotor("crazyflie")
    x0 = m.hover_state([0, 0, 1])
    u = np.tile(m.hover_input(), (20, 1))
    u[5:10, 0] *= 1.02
    u[5:10, 3] *= 1.02
    from riskopt.trajectory import simulate

    t = np.linspace(0, 2, 21)
    return simulate(m, x0, t, u)


def test_px4_is_ned_and_consistent(cruise, tmp_path):
    rep = ex.export(cruise, tmp_path / "t.px4.csv", dt=0.05, lift=True)
    cols = ex.read_px4(rep.path)
    assert cols["timestamp"][1] - cols["timestamp"][0] == 50_000
    np.testing.assert_allclose(cols["y"], 2 * cols["timestamp"] * 1e-6, atol=1e-9)  # east
    np.testing.assert_allclose(cols["z"], -30.0)                                   # down
    vel_fd = np.gradient(cols["y"], cols["timestamp"] * 1e-6)
    np.testing.assert_allclose(vel_fd, cols["vy"], atol=1e-6)
    assert np.all(np.isnan(cols["jerk_x"]))


def test_time_formats_need_a_trajectory(detour, tmp_path):
    path, _ = detour
    with pytest.raises(ExportError, match="smooth it first"):
        ex.export(path, tmp_path / "p.px4.csv")
    with pytest.raises(ValidationError, match="origin is required"):
        ex.export(path, tmp_path / "p.plan")
    with pytest.raises(ValidationError, match="format must be given"):
        ex.export(path, tmp_path / "p.xyz")


def test_writes_are_atomic(detour, tmp_path, monkeypatch):
    path, _ = detour
    target = tmp_path / "keep.csv"
    target.write_text("precious\n")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        ex.export(path, target, overwrite=True)
    assert target.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.csv"]
    monkeypatch.undo()
    with pytest.raises(ValidationError, match="already exists"):
        ex.export(path, target, overwrite=False)
    assert target.read_text() == "precious\n"


def test_atomic_write_gives_ordinary_permissions(tmp_path):
    """mkstemp makes private files; the written file gets the mode open() would give it, and a
    replaced file keeps its own mode."""
    import os
    import stat

    from riskopt._io import _UMASK, atomic_write

    new = atomic_write(tmp_path / "new.csv", "a\n")
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~_UMASK
    old = tmp_path / "old.csv"
    old.write_text("x\n")
    os.chmod(old, 0o640)
    atomic_write(old, "y\n")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640
    assert old.read_text() == "y\n"


# ----------------------------------------------------------------------------- the registry


class _LinesWriter:
    """A toy format: one 'x y' line per polyline point (a geometric, non-geographic format)."""

    @staticmethod
    def make():
        from riskopt.io import Writer, Written

        class LinesWriter(Writer):
            name = "lines"
            suffixes = (".lines.txt", ".lines")

            def write(self, obj, request):
                pts = obj if isinstance(obj, np.ndarray) else obj.sample(request.max_deviation)
                text = "".join(f"{x:g} {y:g}\n" for x, y in np.asarray(pts)[:, 0:2])
                return Written(text, len(pts), 0.0, ("toy",))

        return LinesWriter()


@pytest.fixture
def lines_writer():
    from riskopt import io as rio

    w = rio.register_writer(_LinesWriter.make())
    yield w
    if "lines" in rio.formats():
        rio.unregister_writer("lines")


def test_registry_lists_the_builtin_formats_in_order():
    from riskopt import io as rio

    assert rio.formats() == tuple(m.value for m in rio.ExportFormat)
    assert [w.name for w in rio.writers()] == list(rio.formats())
    flags = {w.name: (w.needs_trajectory, w.geographic, w.suffix) for w in rio.writers()}
    assert flags == {"csv": (False, False, ".csv"), "json": (False, False, ".json"),
                     "plan": (False, True, ".plan"), "wpl": (False, True, ".waypoints"),
                     "geojson": (False, True, ".geojson"),
                     "crazyflie": (True, False, ".crazyflie.csv"),
                     "px4": (True, False, ".px4.csv"),
                     "mavlink-fence": (False, True, ".fence.waypoints")}
    assert rio.writer("Crazy_Flie") is rio.writer("crazyflie")
    assert rio.writer_for_file("a.WPL").name == "wpl"
    assert rio.writer_for_file("a.px4.csv").name == "px4"
    assert rio.writer_for_file("a.csv").name == "csv"
    assert ex is rio                                   # riskopt.exports is riskopt.io


def test_registered_writer_exports_by_name_and_suffix(lines_writer, tmp_path):
    from riskopt import io as rio
    from riskopt.errors import UnknownNameError

    assert rio.formats()[-1] == "lines"
    rep = rio.export(np.array([[0.0, 0.0], [3.0, 4.0]]), tmp_path / "r.lines.txt")
    assert (rep.format, rep.items, rep.notes) == ("lines", 2, ("toy",))
    assert rep.path.read_text() == "0 0\n3 4\n"
    rep = rio.export(Straight([0, 0], [10, 0]), tmp_path / "r.out", format="LINES")
    assert rep.format == "lines" and rep.path.read_text().splitlines()[0] == "0 0"
    # a built-in keeps its suffix and its ExportFormat member
    assert rio.export(Straight([0, 0], [1, 0]), tmp_path / "r.csv").format is rio.ExportFormat.CSV
    rio.unregister_writer("lines")
    with pytest.raises(UnknownNameError, match="must be one of .csv."):
        rio.export(Straight([0, 0], [1, 0]), tmp_path / "r2.out", format="lines")
    with pytest.raises(ValidationError, match="must be given for this file name"):
        rio.export(Straight([0, 0], [1, 0]), tmp_path / "r2.lines")


def test_register_writer_checks_what_it_gets():
    from riskopt import io as rio
    from riskopt.errors import RiskoptTypeError

    with pytest.raises(RiskoptTypeError):
        rio.register_writer(object())

    class Nameless(rio.Writer):
        pass

    with pytest.raises(ValidationError, match="writer.name"):
        rio.register_writer(Nameless())

    class BadSuffix(rio.Writer):
        name = "bad"
        suffixes = ("txt",)

    with pytest.raises(ValidationError, match="writer.suffixes"):
        rio.register_writer(BadSuffix())
    assert "bad" not in rio.formats()


def test_trajectory_only_and_geographic_flags_are_enforced(tmp_path):
    from riskopt import io as rio

    class NeedsTime(rio.Writer):
        name = "needs-time"
        suffixes = (".nt",)
        needs_trajectory = True
        geographic = True

        def write(self, obj, request):      # pragma: no cover - never reached
            raise AssertionError

    rio.register_writer(NeedsTime())
    try:
        with pytest.raises(ValidationError, match="origin is required for the geographic"):
            rio.export(Straight([0, 0], [1, 0]), tmp_path / "a.nt")
        with pytest.raises(ExportError, match="'needs-time' format needs a time-parameterised"):
            rio.export(Straight([0, 0], [1, 0]), tmp_path / "a.nt", origin=ORIGIN)
    finally:
        rio.unregister_writer("needs-time")


def _swerve():
    """A point-mass trajectory that accelerates sideways at 20 m/s² and back (a quadrotor
    would tilt 1.11 rad, beyond rpg-quad's 1.05)."""
    from riskopt.dynamics import simulate

    m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
    u = [[0.0, 20.0, 9.81]] * 5 + [[0.0, -20.0, 9.81]] * 5
    return simulate(m, [0, 0, 30, 5, 0, 0], np.linspace(0.0, 2.0, 11), u)


def test_flyable_formats_refuse_a_point_mass_trajectory_unless_lifted_and_verified(
        cruise, detour, tmp_path):
    from riskopt import io as rio

    assert [w.name for w in rio.writers() if w.flyable] == ["plan", "wpl", "crazyflie", "px4"]
    for name in ("m.plan", "m.waypoints", "m.crazyflie.csv", "m.px4.csv"):     # refused
        with pytest.raises(ExportError, match="point-mass trajectory.*pass lift=True.*"
                                              "model='quadrotor'"):
            ex.export(cruise, tmp_path / name, origin=ORIGIN)
        assert not (tmp_path / name).exists()
    rep = ex.export(cruise, tmp_path / "m.px4.csv", lift=True)                 # accepted
    assert "lifted to the quadrotor" in rep.notes[0]
    assert np.all(np.isfinite(ex.read_px4(rep.path)["yaw"]))                  # it has attitude
    lifted = ex.lift_to_quadrotor(cruise)
    assert lifted.model.kind.value == "quadrotor" and lifted.verify().ok
    assert ex.lift_to_quadrotor(lifted) is lifted
    with pytest.raises(ExportError, match="lifted to the quadrotor.*fails verify.*tilt"):
        ex.export(_swerve(), tmp_path / "s.px4.csv", lift=True)               # lift fails verify
    assert not (tmp_path / "s.px4.csv").exists()
    # geometric paths and the csv, json and geojson formats are unaffected
    ex.export(detour[0], tmp_path / "p.plan", origin=ORIGIN)
    for name in ("m.csv", "m.json", "m.geojson"):
        ex.export(cruise, tmp_path / name, origin=ORIGIN)


def test_exports_of_a_trajectory_name_its_model(cruise, tmp_path):
    first = ex.export(cruise, tmp_path / "t.csv").path.read_text().splitlines()[0]
    assert first.startswith("# riskopt ") and "model point-mass" in first
    assert "vehicle rpg-quad" in first
    assert list(ex.read_csv(tmp_path / "t.csv"))[0] == "t"                    # comment skipped
    assert ex.read_json(ex.export(cruise, tmp_path / "t.json").path)["model"] == "point-mass"
    quad = ex.lift_to_quadrotor(cruise)
    assert ex.read_json(ex.export(quad, tmp_path / "q.json").path)["model"] == "quadrotor"
    path_csv = ex.export(Straight([0, 0], [3, 4]), tmp_path / "p.csv").path.read_text()
    assert path_csv.startswith("s,x,y,z")                                     # a path: no model


def test_csv_cumulative_risk_is_the_exact_risk_of_a_curved_trajectory(tmp_path):
    """The column integrates the trajectory's own Hermite pieces (not a polyline): its last
    value is the exact risk, checked against a 2e5-step midpoint rule written here."""
    m = PointMass({"preset": "rpg-quad", "drag_coefficient": 0.0})
    t = np.linspace(0.0, 10.0, 11)
    w, rad = 0.25, 40.0
    x = np.zeros((11, 6))
    x[:, 0], x[:, 1], x[:, 2] = rad * np.cos(w * t), rad * np.sin(w * t), 30.0
    x[:, 3], x[:, 4] = -rad * w * np.sin(w * t), rad * w * np.cos(w * t)
    arc = Trajectory(t, x, np.tile([0.0, 0.0, 9.81], (10, 1)), m)
    zone = ZoneSet([CircleZone([0.0, 40.0], 25.0, profile="quadratic")])
    cols = ex.read_csv(ex.export(arc, tmp_path / "d.csv", zones=zone).path)
    tt = np.linspace(0.0, 10.0, 200_001)
    pos = arc.sample(tt)[:, 0:2]                 # the flown positions; ds from their steps
    ds = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    quad = float(np.sum(zone.density(0.5 * (pos[:-1] + pos[1:])) * ds))
    assert quad > 1.0
    assert cols["cumulative_risk"][-1] == pytest.approx(quad, rel=1e-7)
    exact = arc.exposure(zone, "profile").total
    assert cols["cumulative_risk"][-1] == pytest.approx(exact, rel=1e-12)
