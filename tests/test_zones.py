"""Zones: densities, validation, ZoneSet queries."""

from __future__ import annotations

import numpy as np
import pytest

from riskopt.errors import GeometryError, RiskoptTypeError, UnknownNameError, ValidationError
from riskopt.zones import CircleZone, PolygonZone, Profile, ZoneSet


def test_profiles():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    assert CircleZone([0, 0], 2.0, 3.0).density(pts).tolist() == [6.0, 3.0, 0.0, 0.0]
    assert CircleZone([0, 0], 2.0, 3.0, "uniform").density(pts).tolist() == [3.0, 3.0, 0.0, 0.0]
    np.testing.assert_allclose(CircleZone([0, 0], 2.0, 1.0, "quadratic").density(pts),
                               [2.0, 1.5, 0.0, 0.0])
    assert Profile.coerce("LINEAR") is Profile.LINEAR
    assert Profile("uniform") == "uniform"


def test_validation_messages():
    with pytest.raises(ValidationError, match="radius must be > 0, got -2.0"):
        CircleZone([0, 0], -2.0)
    with pytest.raises(ValidationError, match="weight must be > 0, got -1.0"):
        CircleZone([0, 0], 1.0, -1.0)
    with pytest.raises(UnknownNameError, match="profile must be one of 'linear', 'uniform', "
                       "'quadratic', 'gaussian', got 'linar' \\(did you mean 'linear'\\?\\)"):
        CircleZone([0, 0], 1.0, profile="linar")
    with pytest.raises(ValidationError, match="finite"):
        CircleZone([np.nan, 0], 1.0)
    with pytest.raises(RiskoptTypeError, match="radius must be a number"):
        CircleZone([0, 0], "big")
    with pytest.raises(GeometryError, match="Self-intersection"):
        PolygonZone([[0, 0], [2, 2], [2, 0], [0, 2]])
    with pytest.raises(ValidationError, match="'uniform' for a polygon"):
        PolygonZone([[0, 0], [1, 0], [0, 1]], profile="linear")
    with pytest.raises(ValidationError, match=r"zones\[1\].radius must be > 0"):
        ZoneSet.from_circles([[0, 0], [1, 1]], [1.0, 0.0])


def test_zoneset_density_matches_sum_and_query():
    rng = np.random.default_rng(0)
    zs = ZoneSet([CircleZone(rng.uniform(0, 10, 2), rng.uniform(0.5, 2), rng.uniform(0.5, 2), p)
                  for p in ["linear", "uniform", "quadratic"] * 5]
                 + [PolygonZone([[2, 2], [6, 2], [4, 7]], 0.7)])
    pts = rng.uniform(0, 10, (500, 2))
    direct = sum(z.density(pts) for z in zs)
    np.testing.assert_allclose(zs.density(pts), direct, rtol=1e-14)
    contains = zs.contains(pts)
    assert contains.shape == (500, 16)
    for j, z in enumerate(zs):
        assert np.array_equal(contains[:, j], z.contains(pts))
    assert len(ZoneSet([]).density(pts)) == 500
    assert np.all(ZoneSet([]).density(pts) == 0)
    assert zs.inflated(0.5).radii.tolist() == pytest.approx((zs.radii + 0.5).tolist())


def test_from_circles_rejects_mismatched_or_bad_arrays():
    with pytest.raises(ValidationError, match=r"^radii must be a scalar or have shape \(2,\)"):
        ZoneSet.from_circles([[0, 0], [1, 1]], [1.0, 2.0, 3.0])
    with pytest.raises(ValidationError, match=r"^weights must be a scalar or have shape \(1,\)"):
        ZoneSet.from_circles([[0, 0]], 1.0, [[1.0, 2.0]])
    with pytest.raises(RiskoptTypeError, match=r"^radii must be a number"):
        ZoneSet.from_circles([[0, 0]], "wide")
    with pytest.raises(ValidationError, match=r"^zones\[1\].weight must be > 0, got -1.0"):
        ZoneSet.from_circles([[0, 0], [1, 1]], 1.0, [1.0, -1.0])
    assert len(ZoneSet.from_circles([[0, 0], [5, 5]], [1.0])) == 2   # length 1 is repeated


def test_from_circles_equals_explicit():
    a = ZoneSet.from_circles([[0, 0], [3, 4]], [1.0, 2.0], [1.0, 0.5], ["linear", "uniform"])
    b = ZoneSet([CircleZone([0, 0], 1.0), CircleZone([3, 4], 2.0, 0.5, "uniform")])
    assert a == b
    assert [z.to_dict() for z in a] == b.to_dicts()


def test_gaussian_zone_sigma_round_trip_and_validation():
    g = CircleZone([1, 2], 3.0, 2.0, "gaussian")
    assert g.sigma is None and g.profile is Profile.GAUSSIAN
    assert "sigma" not in g.to_dict()
    np.testing.assert_allclose(g.density([[1, 2], [2, 2], [4, 2]]),
                               [2.0, 2.0 * np.exp(-0.5), 0.0])
    s = CircleZone([1, 2], 3.0, 2.0, "gaussian", sigma=0.5)
    assert s.to_dict()["sigma"] == 0.5 and CircleZone(**s.to_dict()) == s
    assert s != g and hash(s) != hash(g) and "sigma=0.5" in repr(s)
    assert s.inflated(1.0).sigma == 0.5 and g.inflated(1.0).sigma == 1.0   # the plume keeps σ
    with pytest.raises(ValidationError, match="sigma must be > 0, got -1.0"):
        CircleZone([0, 0], 1.0, profile="gaussian", sigma=-1)
    with pytest.raises(ValidationError, match="sigma applies to the 'gaussian' profile only"):
        CircleZone([0, 0], 1.0, sigma=1.0)
    with pytest.raises(ValidationError, match=r"zones\[1\].sigma must be > 0"):
        ZoneSet.from_circles([[0, 0], [1, 1]], 1.0, profile="gaussian", sigmas=[1.0, 0.0])


def test_zoneset_gaussian_sigmas_and_profile_groups():
    zs = ZoneSet.from_circles([[0, 0], [5, 0], [10, 0]], [3.0, 3.0, 1.0],
                              profile=["gaussian", "gaussian", "linear"], sigmas=[np.nan, 2.0, 9.0])
    assert zs.sigmas.tolist() == [1.0, 2.0, 1 / 3]        # unset -> r/3; ignored for linear
    assert [z.sigma for z in zs] == [None, 2.0, None]
    assert zs.profiles == (Profile.GAUSSIAN, Profile.GAUSSIAN, Profile.LINEAR)
    same = ZoneSet(list(zs))
    assert same == zs and same.sigmas.tolist() == zs.sigmas.tolist()
    pts = np.array([[1.0, 0.0], [5.0, 1.0], [10.2, 0.0]])
    np.testing.assert_allclose(zs.density(pts), [np.exp(-0.5), np.exp(-1 / 8), 0.8])
    np.testing.assert_allclose(zs.density(pts), [float(z.density(p)) for z, p in zip(zs, pts)])
    groups = {p.name: (w.tolist(), kw) for p, w, kw in zs.profile_groups([2, 1, 1])}
    assert groups["linear"][0] == [0] and groups["gaussian"][0] == [1, 2]
    assert groups["gaussian"][1]["sigma"].tolist() == [2.0, 2.0]
