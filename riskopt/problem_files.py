"""Reading problem files safely: a size cap, a nesting cap, no YAML aliases, no repeated keys.

A problem file is small, flat data written by a person, so anything else is refused before it
can cost memory or time, with an error naming the file, the field and the limit:

* a file larger than :attr:`FileLimits.max_bytes` (checked before reading);
* lists and mappings nested deeper than :attr:`FileLimits.max_depth`;
* YAML anchors and aliases (``&anchor`` / ``*alias``): the "billion laughs" expansion is never
  built, because the first anchor stops the reading;
* a key given twice in one YAML mapping, JSON object or TOML table (TOML's own reader already
  refuses it).

YAML is read with a loader derived from ``yaml.SafeLoader`` (libyaml's parser when installed)
that also reads the YAML 1.2 float forms ``4e1``, ``1E-3``, ``.5e2``, ``+4e1`` as numbers, where
YAML 1.1 reads them as strings.

Examples
--------
>>> read_yaml("radius: 4e1\\nsigma: 1e-3\\nname: 1e3x\\n")
{'radius': 40.0, 'sigma': 0.001, 'name': '1e3x'}
>>> read_yaml("a: &x [1, 2]\\nb: *x\\n")
Traceback (most recent call last):
...
riskopt.errors.ValidationError: a has the YAML anchor &x (line 1): problem files do not use YAML aliases (&anchor / *alias)
>>> read_yaml("zones:\\n  - {radius: 1, radius: 2}\\n")
Traceback (most recent call last):
...
riskopt.errors.ValidationError: zones[0] repeats the key 'radius' (lines 2 and 2): a key appears once in a mapping
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.events import AliasEvent, MappingStartEvent, SequenceStartEvent
from yaml.nodes import ScalarNode
from yaml.resolver import Resolver

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

try:
    from yaml._yaml import CParser
except ImportError:  # PyYAML without libyaml
    CParser = None

from .errors import ProblemFileError, ValidationError, bounded_repr

__all__ = ["FileLimits", "DEFAULT_LIMITS", "PROBLEM_SUFFIXES", "ALIAS_MESSAGE",
           "read_problem_file", "read_yaml"]

PROBLEM_SUFFIXES = (".yaml", ".yml", ".json", ".toml")
ALIAS_MESSAGE = "problem files do not use YAML aliases (&anchor / *alias)"
_MIB = 1 << 20
_KEY = 40  # longest echo of one key in a field path or message (characters)


@dataclass(frozen=True, kw_only=True)
class FileLimits:
    """Limits on the problem files :func:`read_problem_file` accepts.

    Attributes
    ----------
    max_bytes : int
        Largest file read, in bytes, checked before reading: 8 MiB (a problem of 10,000 circle
        zones takes about 0.7 MB).
    max_depth : int
        Deepest nesting of lists and mappings, the top mapping being level 1 (a polygon zone's
        point is level 5): 32.

    Examples
    --------
    >>> FileLimits().max_bytes // 2**20, FileLimits().max_depth
    (8, 32)
    """

    max_bytes: int = 8 * _MIB
    max_depth: int = 32


DEFAULT_LIMITS = FileLimits()


def _segment(index: Any) -> str:
    """The field-path segment of a list index or a mapping key."""
    if isinstance(index, int):
        return f"[{index}]"
    if isinstance(index, ScalarNode):
        index = index.value
    if isinstance(index, str) and len(index) <= _KEY and re.fullmatch(r"[\w-]+", index):
        return "." + index
    return f"[{bounded_repr(index, _KEY)}]" if index is not None else ""


def _field(segments: list[str]) -> str:
    return "".join(segments).lstrip(".")


def _line(event_or_node: Any) -> int:
    return event_or_node.start_mark.line + 1


class _Refusals:
    """The composer hooks both YAML loaders share: refuse aliases, deep nesting, repeated keys."""

    def _start(self, limits: FileLimits) -> None:
        self._limits = limits
        self._path: list[str] = []
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._path.append(_segment(index) if parent is not None else "")
        try:
            event = self.peek_event()
            if isinstance(event, AliasEvent):
                raise ValidationError(_field(self._path), f"uses the YAML alias "
                                      f"*{event.anchor[:_KEY]} (line {_line(event)}): "
                                      + ALIAS_MESSAGE)
            if getattr(event, "anchor", None) is not None:
                raise ValidationError(_field(self._path), f"has the YAML anchor "
                                      f"&{event.anchor[:_KEY]} (line {_line(event)}): "
                                      + ALIAS_MESSAGE)
            nested = isinstance(event, (SequenceStartEvent, MappingStartEvent))
            self._depth += nested
            if self._depth > self._limits.max_depth:
                raise ValidationError(_field(self._path), f"is nested deeper than "
                                      f"{self._limits.max_depth} levels (line {_line(event)}): "
                                      "the limit of problem files (FileLimits.max_depth)")
            try:
                return super().compose_node(parent, index)
            finally:
                self._depth -= nested
        finally:
            self._path.pop()

    def compose_mapping_node(self, anchor: Any) -> Any:
        node = super().compose_mapping_node(anchor)
        seen: dict[tuple[str, str], int] = {}
        for key, _ in node.value:
            if not isinstance(key, ScalarNode):
                continue
            ident = (key.tag, key.value)
            if ident in seen:
                raise ValidationError(
                    _field(self._path) or "the top-level mapping",
                    f"repeats the key {bounded_repr(key.value, _KEY)} (lines {seen[ident]} and "
                    f"{_line(key)}): a key appears once in a mapping")
            seen[ident] = _line(key)
        return node


#: YAML 1.2 core-schema floats with an exponent, which YAML 1.1 reads as strings (4e1, .5e2, +4e1)
_FLOAT12 = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+$")


class _Loader(_Refusals, yaml.SafeLoader):
    """The pure-Python problem-file loader (``yaml.SafeLoader`` with the refusals)."""


_LOADERS: list[type] = [_Loader]
if CParser is not None:
    class _FastLoader(_Refusals, CParser, Composer, SafeConstructor, Resolver):
        """libyaml's parser with Python's composer (so the refusals apply) and safe constructor."""

        def __init__(self, stream: str):
            CParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)

        check_node = Composer.check_node
        get_node = Composer.get_node
        get_single_node = Composer.get_single_node

    _LOADERS.insert(0, _FastLoader)

for _cls in _LOADERS:
    _cls.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT12, list("-+0123456789."))


def read_yaml(text: str, limits: FileLimits = DEFAULT_LIMITS) -> Any:
    """Parse problem-file YAML (safe tags only, no aliases, bounded nesting, unique keys).

    Raises
    ------
    ValidationError
        For an alias, an anchor, a repeated key or too deep a nesting, naming the field and line.
    yaml.YAMLError
        For text that is not YAML or uses an unsafe tag.
    """
    loader = _LOADERS[0](text)
    loader._start(limits)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


class _Repeated(dict):
    """A JSON object that repeated a key (``repeated`` lists the keys)."""

    repeated: list[str]


def _json_pairs(pairs: list[tuple[str, Any]]) -> dict:
    out = dict(pairs)
    if len(out) == len(pairs):
        return out
    seen: set[str] = set()
    marked = _Repeated(out)
    marked.repeated = [k for k, _ in pairs if k in seen or seen.add(k)]
    return marked


def _check_tree(data: Any, limits: FileLimits) -> None:
    """Refuse too deep a nesting and (JSON) repeated keys, walking the data without recursion."""
    stack = [(data, [""], 1)]
    while stack:
        value, path, depth = stack.pop()
        if not isinstance(value, (dict, list)):
            continue
        if depth > limits.max_depth:
            raise ValidationError(_field(path), f"is nested deeper than {limits.max_depth} "
                                  "levels: the limit of problem files (FileLimits.max_depth)")
        if isinstance(value, _Repeated):
            raise ValidationError(_field(path) or "the top-level object",
                                  f"repeats the key {bounded_repr(value.repeated[0], _KEY)}: "
                                  "a key appears once in an object")
        items = value.items() if isinstance(value, dict) else enumerate(value)
        stack.extend((v, [*path, _segment(k)], depth + 1) for k, v in reversed(list(items)))


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).replace('"<unicode string>", ', "").split())


def read_problem_file(path: str | Path, limits: FileLimits = DEFAULT_LIMITS) -> Any:
    """The data of a problem file (YAML, JSON or TOML, by suffix), within ``limits``.

    Raises
    ------
    ProblemFileError
        Naming the file and, where there is one, the field: an unknown suffix, a file too large,
        not UTF-8 or unreadable, a syntax error, an alias, a repeated key, too deep a nesting.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in PROBLEM_SUFFIXES:
        raise ProblemFileError(path, "has an unknown suffix: expected "
                               + ", ".join(PROBLEM_SUFFIXES))
    too_big = (f"is larger than {limits.max_bytes:,} bytes, the limit of problem files "
               "(FileLimits.max_bytes)")
    try:
        if path.stat().st_size > limits.max_bytes:
            raise ProblemFileError(path, f"{too_big}: it has {path.stat().st_size:,} bytes")
        with path.open("rb") as stream:
            raw = stream.read(limits.max_bytes + 1)
    except OSError as exc:
        raise ProblemFileError(path, f"cannot be read: {exc.strerror}") from None
    if len(raw) > limits.max_bytes:
        raise ProblemFileError(path, too_big)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemFileError(path, f"is not UTF-8 text (byte {exc.start}: {exc.reason})") \
            from None
    kind = {".yml": "YAML", ".yaml": "YAML", ".json": "JSON", ".toml": "TOML"}[suffix]
    try:
        if kind == "YAML":
            return read_yaml(text, limits)
        data = json.loads(text, object_pairs_hook=_json_pairs) if kind == "JSON" \
            else tomllib.loads(text)
        _check_tree(data, limits)
        return data
    except ValidationError as err:
        raise ProblemFileError(path, err) from None
    except RecursionError:
        raise ProblemFileError(path, f"is nested deeper than {limits.max_depth} levels, the "
                               "limit of problem files (FileLimits.max_depth)") from None
    except (yaml.YAMLError, json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ProblemFileError(path, f"is not valid {kind}: {_one_line(exc)}") from None
