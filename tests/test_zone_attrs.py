"""Zone attributes (band, hardness, windows, identity, motion), the altitude band and the
departure time: validation, round trips through problem files, and the density in 3-D and time
against a direct evaluation written here."""

import math

import numpy as np
import pytest

from riskopt import AltitudeBand, CircleZone, PolygonZone, Problem, ZoneSet, load_problem
from riskopt.errors import RiskoptError, ValidationError
from riskopt.problem import problem_from_dict
from riskopt.zones import zone_from_dict


def _direct_density(center, radius, weight, v, g, floor, ceil, windows, p, t):
    """The linear profile at (x, y, z, t), written from the definition."""
    cx, cy = center[0] + v[0] * t, center[1] + v[1] * t
    r = radius + g * t
    if r <= 0 or not (floor < p[2] < ceil):
        return 0.0
    if windows is not None and not any(a <= t < b for a, b in windows):
        return 0.0
    d = math.hypot(p[0] - cx, p[1] - cy)
    return weight * (r - d) if d < r else 0.0


def test_density_at_matches_the_definition():
    rng = np.random.default_rng(3)
    z = CircleZone([10, -5], 20.0, 1.5, velocity=(2.0, -1.0), growth=-0.4, floor=15,
                   ceiling=80, active=[[0, 30], [35, 60]])
    ts = rng.uniform(0, 70, 400)
    pts = np.column_stack([10 + 2 * ts + rng.uniform(-25, 25, 400),
                           -5 - ts + rng.uniform(-25, 25, 400), rng.uniform(0, 100, 400)])
    got = z.density_at(pts, ts)
    want = [_direct_density([10, -5], 20.0, 1.5, (2, -1), -0.4, 15, 80,
                            [(0, 30), (35, 60)], p, t) for p, t in zip(pts, ts)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert (got > 0).sum() > 15                     # the check is not vacuous
    zs = ZoneSet([z, PolygonZone([[0, 0], [50, 0], [50, 50]], 0.5, ceiling=40)])
    poly = np.array([0.5 * (0 < p[2] < 40) * (p[1] < p[0] and 0 < p[0] < 50 and p[1] > 0)
                     for p in pts])
    assert poly.sum() > 0
    np.testing.assert_allclose(zs.density_at(pts, ts), np.asarray(want) + poly, atol=1e-12)


def test_at_snapshots_and_vanishing():
    z = CircleZone([0, 0], 10.0, velocity=(1, 0), growth=-1.0, active=[[2, 100]])
    assert z.vanish_time == 10.0
    assert z.at(1.0) is None                       # not yet active
    snap = z.at(4.0)
    assert snap.center.tolist() == [4.0, 0.0] and snap.radius == 6.0 and snap.is_static
    assert z.at(10.0) is None                      # vanished
    zs = ZoneSet([z, CircleZone([50, 0], 3.0)])
    assert len(zs.at(1.0)) == 1 and zs.active_ids(4.0).tolist() == [0, 1]
    assert ZoneSet([CircleZone([0, 0], 1.0)]).at(5.0).is_static


@pytest.mark.parametrize("kwargs, field", [
    ({"floor": 50, "ceiling": 40}, "ceiling"),
    ({"floor": float("nan")}, "floor"),
    ({"active": [[10, 5]]}, "active[0]"),
    ({"active": "always"}, "active"),
    ({"restriction": "FORBIDDEN"}, "restriction"),
    ({"velocity": (1, float("inf"))}, "velocity"),
    ({"hard": "yes"}, "hard"),
])
def test_bad_attributes_name_the_field(kwargs, field):
    with pytest.raises(RiskoptError) as err:
        CircleZone([0, 0], 1.0, **kwargs)
    assert field in str(err.value)
    assert isinstance(err.value, (ValueError, TypeError))


def test_from_circles_matches_explicit_zones():
    zs = ZoneSet.from_circles([[0, 0], [9, 0]], [2.0, 3.0], floors=[None, 10],
                              ceilings=[60, None], velocities=[(1, 0), (0, 2)],
                              growths=[0.5, 0], hard=[True, False])
    explicit = ZoneSet([CircleZone([0, 0], 2.0, ceiling=60, velocity=(1, 0), growth=0.5,
                                   hard=True),
                        CircleZone([9, 0], 3.0, floor=10, velocity=(0, 2))])
    assert zs == explicit
    for name in ("floors", "ceilings", "hard", "velocities", "growths"):
        np.testing.assert_array_equal(getattr(zs, name), getattr(explicit, name))
    assert zs.hard_ids.tolist() == [0] and zs.soft_ids.tolist() == [1]
    assert not zs.is_static and zs.has_bands and zs.any_hard
    with pytest.raises(ValidationError, match=r"zones\[1\].ceiling"):
        ZoneSet.from_circles([[0, 0], [9, 0]], 1.0, floors=[0, 50], ceilings=[10, 20])


def test_inflated_keeps_the_attributes():
    zs = ZoneSet([CircleZone([0, 0], 2.0, ceiling=60, hard=True, identifier="A"),
                  PolygonZone([[0, 0], [4, 0], [4, 4]], floor=5, name="B", active=[[0, 9]])])
    big = zs.inflated(1.0)
    assert big[0].radius == 3.0 and big[0].hard and big[0].identifier == "A"
    assert big[1].floor == 5 and big[1].name == "B" and big[1].active == ((0.0, 9.0),)
    assert big[1].polygon.area > zs[1].polygon.area


def test_problem_file_round_trip(tmp_path):
    text = """
name: layered
zones:
  - {center: [100, 0], radius: 30, ceiling: 60, identifier: colony, name: Bird colony}
  - {center: [200, 0], radius: 40, velocity: [-2, 0], growth: 0.1, active: [[0, 40]]}
  - {polygon: [[0, 50], [50, 50], [50, 90]], hard: true, restriction: PROHIBITED, floor: 10}
start: [0, 0]
goal: [300, 0]
altitude: {min: 20, max: 120}
departure: 2026-06-20T18:00:00Z
"""
    f = tmp_path / "p.yaml"
    f.write_text(text)
    p = load_problem(f)
    assert p.band == AltitudeBand(20, 120) and p.altitude == 20.0
    assert p.departure.isoformat() == "2026-06-20T18:00:00+00:00"
    assert p.zones[0].ceiling == 60 and p.zones[0].name == "Bird colony"
    assert p.zones[1].growth == 0.1 and p.zones[1].active == ((0.0, 40.0),)
    assert p.zones[2].hard and p.zones[2].restriction.value == "PROHIBITED"
    for suffix in (".yaml", ".json", ".toml"):
        assert load_problem(p.save(tmp_path / f"q{suffix}")) == p
    level = Problem("level", [], start=[0, 0], goal=[1, 0], altitude=40)
    assert level.band.is_level and level.to_dict()["altitude"] == 40


@pytest.mark.parametrize("altitude, field", [
    ({"min": 50, "max": 20}, "altitude.max"),
    ({"min": 20}, "altitude.max"),
    ({"min": 20, "max": 100, "start": 150}, "altitude.start"),
    ({"min": 20, "max": 100, "top": 1}, "altitude.top"),
])
def test_bad_band_names_the_field(altitude, field):
    with pytest.raises(ValidationError) as err:
        problem_from_dict({"name": "p", "zones": [], "start": [0, 0], "goal": [1, 0],
                           "altitude": altitude})
    assert field in str(err.value)


def test_departure_needs_a_time_zone():
    with pytest.raises(ValidationError, match="time zone"):
        Problem("p", [], start=[0, 0], goal=[1, 0], departure="2026-06-20T18:00")


def test_zone_from_dict_rejects_unknown_keys_with_a_hint():
    with pytest.raises(ValidationError, match="did you mean 'ceiling'"):
        zone_from_dict({"center": [0, 0], "radius": 1, "cieling": 3}, "zones[0]")
