"""The house rules, enforced: imports only point down the layers, rooms stay small, and imports
sit at module top (except the heavy optional libraries, loaded on use).

The layer contract lives in ``pyproject.toml`` (``[tool.importlinter]``) and is checked with
import-linter; a second test proves the check has teeth by planting a wrong-way import in a copy
of the package and expecting the contract to break.
"""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "riskopt"

#: libraries that may be imported inside a function (heavy, optional, or loaded on use)
LAZY_OK = {"casadi", "matplotlib", "mpl_toolkits", "cvxpy", "osqp", "dask", "distributed",
           "pyproj", "fastkml", "plotly", "playwright", "scipy", "shapely", "networkx"}
MAX_LINES = 600


def _lint_imports(cwd: Path, pythonpath: Path) -> subprocess.CompletedProcess:
    code = "import sys; from importlinter.cli import lint_imports_command; lint_imports_command()"
    env = {"PYTHONPATH": str(pythonpath), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-c", code, "--no-cache"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_layers_only_point_down():
    out = _lint_imports(ROOT, ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "KEPT" in out.stdout and "BROKEN" not in out.stdout


def test_layer_contract_catches_a_wrong_way_import(tmp_path):
    shutil.copytree(PACKAGE, tmp_path / "riskopt",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / "riskopt" / "zones" / "circle.py"
    target.write_text(target.read_text() + "\n\ndef _wrong():\n    from .. import sweep  # up\n")
    out = _lint_imports(tmp_path, tmp_path)
    assert out.returncode != 0
    assert "BROKEN" in out.stdout and "riskopt.zones.circle -> riskopt.sweep" in out.stdout


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_room_size(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(ROOT)} has {n} lines (at most {MAX_LINES})"


def _function_imports(tree: ast.AST):
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.Import):
                    for alias in node.names:
                        yield node.lineno, alias.name
                elif isinstance(node, ast.ImportFrom):
                    yield node.lineno, ("." * node.level) + (node.module or "")


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_sit_at_module_top(path):
    tree = ast.parse(path.read_text())
    bad = [(line, name) for line, name in _function_imports(tree)
           if name.split(".")[0] not in LAZY_OK and name != "importlib.metadata"]
    assert not bad, f"imports inside functions in {path.relative_to(ROOT)}: {bad}"
