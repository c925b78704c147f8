"""Hostile and huge problem files (issue 19): each is refused with a one-line, bounded message
that names the file and the field, under a memory and a time cap, with no traceback.

Every CLI case runs ``python -m riskopt validate FILE`` in a subprocess limited to 1 GiB of
address space and 30 s; the in-process cases call :func:`riskopt.load_problem`.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from riskopt import load_problem
from riskopt.errors import ProblemFileError, ValidationError
from riskopt.problem_files import DEFAULT_LIMITS, FileLimits, read_yaml

ROOT = Path(__file__).resolve().parents[1]
MEMORY = 1 << 30          # bytes of address space for each subprocess
TIMEOUT = 30              # seconds for each subprocess
MAX_STDERR = 2048         # bytes

TAIL = "start: [0, 0]\ngoal: [1, 0]\n"


def _laughs(levels: int = 9) -> str:
    """A flow list whose last item expands to 9**levels strings: the "billion laughs"."""
    items = ['&a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    items += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def _limit() -> None:  # runs in the child, before python starts
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def _validate(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "riskopt", "validate", str(path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT,
                          preexec_fn=_limit)


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _assert_refused(path: Path, *words: str, cli: bool = True) -> str:
    """The one-line message for ``path``: from ``riskopt validate`` (``cli``) and the API alike."""
    if not cli:
        with pytest.raises(ProblemFileError) as info:
            load_problem(path)
        message = str(info.value)
        assert "\n" not in message and len(message) < MAX_STDERR
        assert all(word in message for word in words), message
        return message
    out = _validate(path)
    assert out.returncode == 2, out.stdout[:500] + out.stderr[:500]
    assert "Traceback" not in out.stderr and len(out.stderr) < MAX_STDERR, out.stderr[:500]
    lines = out.stdout.splitlines()
    assert len(lines) == 1 and len(lines[0]) < MAX_STDERR, out.stdout[:500]
    assert lines[0].startswith(f"INVALID {path}: ")
    for word in words:
        assert word in lines[0], lines[0]
    with pytest.raises(ProblemFileError) as info:       # the API says the same
        load_problem(path)
    assert str(info.value) == lines[0].removeprefix("INVALID ")
    return lines[0]


BOMBS = {
    "description": f"name: p\ndescription: {_laughs()}\nzones: []\n" + TAIL,
    "zones[0].center": f"name: p\nzones:\n  - {{center: {_laughs()}, radius: 1}}\n" + TAIL,
    "vehicle.inertia": f"name: p\nzones: []\nvehicle: {{mass: 1, inertia: {_laughs()}}}\n" + TAIL,
    "zones[1]": f"name: p\nzones:\n  - {{center: [0, 0], radius: 1}}\n  - {_laughs()}\n" + TAIL,
}


@pytest.mark.parametrize("field", list(BOMBS))
def test_billion_laughs_is_refused_at_the_first_anchor(tmp_path, field):
    _assert_refused(_write(tmp_path, "bomb.yaml", BOMBS[field]),
                    f" {field}", "problem files do not use YAML aliases (&anchor / *alias)",
                    "&a0 (line ")


def test_an_alias_alone_names_its_field_and_line(tmp_path):
    text = "name: p\nzones: []\nstart: [0, 0]\ngoal: *home\n"
    line = _assert_refused(_write(tmp_path, "alias.yaml", text), "goal uses the YAML alias *home",
                           cli=False)
    assert "(line 4)" in line


def test_a_50_mb_file_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.yaml"
    with path.open("w") as f:
        f.write("name: p\nzones: []\n" + TAIL + "# " + "x" * (50 << 20) + "\n")
    _assert_refused(path, "is larger than 8,388,608 bytes", "FileLimits.max_bytes")


def test_the_size_limit_is_an_option(tmp_path):
    path = _write(tmp_path, "p.yaml", "name: p\nzones: []\n" + TAIL)
    with pytest.raises(ProblemFileError, match="larger than 10 bytes"):
        load_problem(path, limits=FileLimits(max_bytes=10))
    assert load_problem(path).name == "p"


@pytest.mark.parametrize("suffix, text", [
    (".yaml", "name: p\ndescription: " + "[" * 100_000 + "]" * 100_000 + "\nzones: []\n" + TAIL),
    (".yaml", "name: p\ndescription: " + "[" * 33 + "]" * 33 + "\nzones: []\n" + TAIL),
    (".json", '{"name": "p", "description": ' + "[" * 100_000 + "]" * 100_000
     + ', "zones": [], "start": [0, 0], "goal": [1, 0]}'),
    (".json", '{"name": "p", "description": ' + "[" * 40 + "]" * 40
     + ', "zones": [], "start": [0, 0], "goal": [1, 0]}'),
    (".toml", 'name = "p"\ndescription = ' + "[" * 40 + "]" * 40 + "\n"),
], ids=["yaml-100000", "yaml-33", "json-100000", "json-40", "toml-40"])
def test_deep_nesting_is_refused(tmp_path, suffix, text):
    _assert_refused(_write(tmp_path, "deep" + suffix, text),
                    f"nested deeper than {DEFAULT_LIMITS.max_depth} levels",
                    cli=len(text) > 100_000)      # the 100,000-deep ones through the CLI


def test_nesting_at_the_limit_is_read():
    text = "a: " + "[" * (DEFAULT_LIMITS.max_depth - 1) + "]" * (DEFAULT_LIMITS.max_depth - 1)
    assert read_yaml(text)["a"] is not None


@pytest.mark.parametrize("name, text, words", [
    ("top.yaml", "name: p\nzones: []\n" + TAIL + "name: q\n",
     ("the top-level mapping repeats the key 'name' (lines 1 and 5)",)),
    ("zone.yaml", "name: p\nzones:\n  - center: [0, 0]\n    radius: 1\n    radius: 2\n" + TAIL,
     ("zones[0] repeats the key 'radius' (lines 4 and 5)",)),
    ("flow.yaml", "name: p\nzones: [{center: [0, 0], radius: 1, radius: 2}]\n" + TAIL,
     ("zones[0] repeats the key 'radius'",)),
    ("top.json", '{"name": "p", "zones": [], "start": [0, 0], "goal": [1, 0], "name": "q"}',
     ("the top-level object repeats the key 'name'",)),
    ("zone.json", json.dumps({"name": "p", "zones": [{"center": [0, 0], "radius": 1}],
                              "start": [0, 0], "goal": [1, 0]}).replace('"radius": 1',
                                                                        '"radius": 1, "radius": 2'),
     ("zones[0] repeats the key 'radius'",)),
    ("top.toml", 'name = "p"\nname = "q"\n', ("is not valid TOML", "line 2")),
])
def test_duplicate_keys_are_errors(tmp_path, name, text, words):
    _assert_refused(_write(tmp_path, name, text), *words,
                    cli=name in ("top.yaml", "zone.yaml", "zone.json"))


def test_a_long_key_or_value_is_echoed_bounded(tmp_path):
    key = "k" * 1000
    path = _write(tmp_path, "long.yaml", f"name: p\nzones: []\n{key}: 1\n{key}: 2\n" + TAIL)
    assert len(_assert_refused(path, "repeats the key 'kkk", cli=False)) < 300
    path = _write(tmp_path, "value.yaml", "name: p\nzones: []\nvehicle: [" + "1, " * 20_000
                  + "1]\n" + TAIL)
    assert len(_assert_refused(path, "vehicle must be a preset name or a mapping")) < 400


def test_yaml_12_floats_are_numbers():
    data = read_yaml("a: 4e1\nb: 1E-3\nc: .5e2\nd: +4e1\ne: -1.5e+2\nf: 1.0e+3\n")
    assert data == {"a": 40.0, "b": 0.001, "c": 50.0, "d": 40.0, "e": -150.0, "f": 1000.0}
    assert all(isinstance(v, float) for v in data.values())
    strings = read_yaml("a: 4e\nb: e1\nc: 1e1x\nd: 0x1e1\ne: 4 e1\nf: '4e1'\ng: 1.2.3e4\n")
    assert strings == {"a": "4e", "b": "e1", "c": "1e1x", "d": 0x1E1, "e": "4 e1", "f": "4e1",
                       "g": "1.2.3e4"}
    assert read_yaml("a: 12\nb: 1.5\nc: .inf\n") == {"a": 12, "b": 1.5, "c": float("inf")}


def test_radius_4e1_is_accepted(tmp_path):
    path = _write(tmp_path, "r.yaml", "name: p\nzones: [{center: [0, 0], radius: 4e1}]\n"
                  "start: [-100, 0]\ngoal: [100, 0]\n")
    out = _validate(path)
    assert out.returncode == 0 and out.stdout.startswith("ok "), out.stdout + out.stderr
    assert load_problem(path).zones[0].radius == 40.0


def test_the_loader_refuses_on_its_own():
    with pytest.raises(ValidationError, match=r"^a has the YAML anchor &x \(line 1\)"):
        read_yaml("a: &x 1\n")
