"""Every third-party package that floedem imports is declared in kernel/pyproject.toml, and
pinned in requirements.lock."""

import ast
import re
import sys
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")

ROOT = Path(__file__).resolve().parents[1]
# import name -> distribution name, where they differ
DISTRIBUTION = {"yaml": "pyyaml"}


def imported_packages() -> set:
    names = set()
    for path in (ROOT / "kernel" / "src" / "floedem").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    third = names - set(sys.stdlib_module_names) - {"floedem"}
    return {DISTRIBUTION.get(n, n).lower() for n in third}


def requirement_name(req: str) -> str:
    return re.match(r"[A-Za-z0-9_.-]+", req).group(0).lower()


def test_every_imported_package_is_declared_and_pinned():
    project = tomllib.loads((ROOT / "kernel" / "pyproject.toml").read_text())["project"]
    declared = {requirement_name(r) for r in project["dependencies"]}
    lock = (ROOT / "requirements.lock").read_text().splitlines()
    pinned = {requirement_name(line) for line in lock if line.strip() and not line.startswith("#")}
    imported = imported_packages()
    assert {"numpy", "pandas", "scipy", "xarray"} <= imported
    assert sorted(imported - declared) == []
    assert sorted(imported - pinned) == []
