"""Problem files: round trips, error messages with file and field, the shipped problems."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from riskopt import profiles
from riskopt.errors import ProblemFileError, RiskoptError, ValidationError
from riskopt.exposure import path_exposure
from riskopt.problem import FreeSide, Problem, load_problem, problem_from_dict
from riskopt.scenarios import builtin_problems, companion_centers, companion_zones
from riskopt.zones import CircleZone

ROOT = Path(__file__).resolve().parents[1]
PROBLEM_FILES = sorted((ROOT / "problems").glob("*.yaml"))


def test_problem_files_exist():
    assert len(PROBLEM_FILES) >= 8


@pytest.mark.parametrize("path", PROBLEM_FILES, ids=lambda p: p.name)
def test_problem_file_round_trip_unchanged(path, tmp_path):
    prob = load_problem(path)
    out = prob.save(tmp_path / path.name)
    assert out.read_text() == path.read_text()        # the text itself round-trips
    assert load_problem(out) == prob
    for suffix in (".json", ".toml"):
        assert load_problem(prob.save(tmp_path / (path.stem + suffix))) == prob


def test_shipped_files_match_the_generators():
    shipped = {p.stem: load_problem(p) for p in PROBLEM_FILES}
    assert set(shipped) == set(builtin_problems())    # every shipped file has its generator
    for name, prob in builtin_problems().items():
        assert shipped[name] == prob, name


BASE = {"name": "t", "zones": [{"center": [0, 0], "radius": 1.0}], "start": [-5, 0],
        "goal": [5, 0]}


@pytest.mark.parametrize("change, message", [
    ({"zones": [{"center": [0, 0], "radius": 1}, {"center": [1, 1], "radius": 1},
                {"center": [2, 2], "radius": 1}, {"center": [3, 3], "radius": -2.0}]},
     r"zones\[3\].radius must be > 0, got -2.0"),
    ({"zones": [{"center": [0, 0], "radius": "wide"}]}, r"zones\[0\].radius must be a number"),
    ({"zones": [{"centre": [0, 0], "radius": 1}]},
     r"zones\[0\].centre is not a valid key.*did you mean 'center'"),
    ({"zones": [{"center": [0, float("nan")], "radius": 1}]}, r"zones\[0\].center must contain"),
    ({"zones": [{"center": [0, 0], "radius": 1, "profile": "cubic"}]},
     r"zones\[0\].profile must be one of 'linear', 'uniform', 'quadratic'"),
    ({"zones": [{"polygon": [[0, 0], [2, 2], [2, 0], [0, 2]]}]},
     r"zones\[0\].polygon must be a valid simple polygon \(Self-intersection"),
    ({"goal": [5]}, r"goal must be a point of 2 numbers"),
    ({"golas": [1, 1]}, r"golas is not a valid key.*did you mean 'goal'"),
    ({"objective": {"risk": -1}}, r"objective.risk must be >= 0, got -1.0"),
    ({"objective": {"riks": 1}}, r"objective.riks is not a valid key.*did you mean 'risk'"),
    ({"terrain": {"x": [0, 10], "y": [0, 1]}}, r"start must lie in the terrain"),
    ({"start": {"x": "x_min"}}, r"start can be a free side only with a terrain"),
    ({"altitude": 0}, r"altitude must be > 0, got 0.0"),
    ({"origin": {"lat": 100, "lon": 0}}, r"origin.lat must be in \[-90, 90\], got 100.0"),
    ({"origin": {"lat": 1}}, r": origin.lon is required$"),
    ({"origin": {"lat": "north", "lon": 0}}, r": origin.lat must be a number, got 'north'"),
    ({"objective": "fast"}, r": objective must be a mapping with keys risk, .*got 'fast'"),
    ({"objective": {"time": "x"}}, r": objective.time must be a number, got 'x'"),
    ({"terrain": {"x": ["a", 10], "y": [0, 1]}}, r": terrain.x\[0\] must be a number, got 'a'"),
    ({"terrain": {"x": [10, 0], "y": [0, 1]}}, r": terrain.x_max must be > x_min"),
    ({"vehicle": {"preset": "rpg-quad", "arm_length": -1}},
     r": vehicle.arm_length must be > 0, got -1.0"),
    ({"vehicle": {"preset": "rpg-quad", "bogus": 1}}, r": vehicle key must be one of"),
    ({"vehicle": "rpgquad"}, r": vehicle must be one of .*did you mean 'rpg-quad'"),
    ({"vehicle": 3}, r": vehicle must be a preset name or a mapping, got 3"),
])
def test_file_errors_name_file_and_field(tmp_path, change, message):
    data = {**BASE, **change}
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    with pytest.raises(ProblemFileError, match=message) as info:
        load_problem(f)
    assert str(info.value).startswith(str(f))
    assert isinstance(info.value, ValueError)


def test_yaml_is_safe_and_errors_are_reported(tmp_path):
    f = tmp_path / "evil.yaml"
    f.write_text("name: !!python/object/apply:os.system ['echo hi']\nzones: []\n"
                 "start: [0, 0]\ngoal: [1, 0]\n")
    with pytest.raises(ProblemFileError, match="not valid YAML"):
        load_problem(f)
    with pytest.raises(ProblemFileError, match="does not exist"):
        load_problem(tmp_path / "missing.yaml")


def test_empty_zone_set_and_free_sides():
    p = problem_from_dict({"name": "empty", "zones": [], "start": {"x": "x_min"},
                           "goal": {"x": "x_max"}, "terrain": {"x": [0, 10], "y": [0, 2]}})
    assert len(p.zones) == 0 and isinstance(p.start, FreeSide)
    s, g = p.endpoints()
    assert s.tolist() == [0.0, 1.0] and g.tolist() == [10.0, 1.0]


def test_save_refuses_to_overwrite_when_asked(tmp_path):
    p = Problem("p", [CircleZone([0, 0], 1.0)], start=[-2, 0], goal=[2, 0])
    f = p.save(tmp_path / "p.yaml")
    before = f.read_text()
    with pytest.raises(ValidationError, match="already exists"):
        p.replace(altitude=50.0).save(f, overwrite=False)
    assert f.read_text() == before
    assert not [x for x in tmp_path.iterdir() if x.name.startswith(".")]


def test_companion_layout_counts_and_radii():
    for n, k in ((1, 1), (2, 3), (3, 8), (4, 14)):
        c, bw = companion_centers(n)
        assert len(c) == k and bw == 150 / n
    fixed = companion_zones(4, "fixed")
    assert set(fixed.radii.tolist()) == {37.5}
    over = companion_zones(4, "overlap", seed=3)
    assert over.radii.min() >= 37.5 and over.radii.max() <= 1.6 * 37.5
    none = companion_zones(4, "no-overlap", seed=3)
    assert none.radii.min() >= 25.0 - 1e-12 and none.radii.max() <= 37.5
    assert companion_zones(4, "overlap", seed=3) == over          # deterministic


def test_plume_release_problem_gaussian_zones():
    prob = load_problem(ROOT / "problems" / "plume-release.yaml")
    zs = prob.zones
    assert [p.value for p in zs.profiles] == ["gaussian", "gaussian", "gaussian", "linear"]
    assert [z.sigma for z in zs] == [10.0, 18.0, None, None]
    assert zs.sigmas[:3].tolist() == [10.0, 18.0, 20.0]              # unset: r / 3
    assert "plume" in prob.description
    # the straight line start -> goal: each gaussian zone's erf closed form, the school missed
    rep = path_exposure([prob.start, prob.goal], zs, metric="profile")
    h = np.abs(zs.centers[:3, 1] - 100.0)
    exact = profiles.GAUSSIAN.line_integral(zs.radii[:3], h, w=zs.weights[:3],
                                            sigma=zs.sigmas[:3])
    np.testing.assert_allclose(rep.per_zone, [*exact, 0.0], rtol=1e-12)


@pytest.mark.parametrize("zone, message", [
    ({"center": [0, 0], "radius": 3, "profile": "gaussian", "sigma": -1},
     r"zones\[2\].sigma must be > 0, got -1.0"),
    ({"center": [0, 0], "radius": 3, "profile": "gaussian", "sigma": "wide"},
     r"zones\[2\].sigma must be a number"),
    ({"center": [0, 0], "radius": 3, "sigma": 1},
     r"zones\[2\].sigma applies to the 'gaussian' profile only"),
    ({"center": [0, 0], "radius": 3, "profile": "gaussian", "sigam": 1},
     r"zones\[2\].sigam is not a valid key.*did you mean 'sigma'"),
])
def test_gaussian_zone_file_errors(zone, message):
    zones = [{"center": [0, 0], "radius": 1}, {"center": [1, 1], "radius": 1}, zone]
    with pytest.raises(RiskoptError, match=message):
        problem_from_dict({**BASE, "zones": zones})
    ok = problem_from_dict({**BASE, "zones": [{"center": [0, 0], "radius": 3,
                                               "profile": "gaussian", "sigma": 2}]})
    assert ok.zones[0].sigma == 2.0 and problem_from_dict(ok.to_dict()) == ok
