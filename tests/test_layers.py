"""The package's layers (docs/layout.md): every import of a floedem module, those inside
functions included, points to its own layer or one below, and no modules import each other in
a circle. Read from the sources with ``ast``, so that an import hidden in a function counts."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import floedem

PACKAGE = Path(floedem.__file__).parent
# bottom to top; a layer may import its own and the lower ones (studies and bench side by side)
LAYERS = {"_kernel": 0, "core": 1, "data": 2, "runs": 3, "analysis": 4, "claims": 5,
          "studies": 6, "bench": 6, "workflow": 7, "plots": 8, "cli": 9, "__main__": 9}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
KNOWN = set(MODULES) | {"floedem._kernel"}


def is_package(name: str) -> bool:
    return MODULES.get(name, Path()).name == "__init__.py"


def imports(name: str) -> set:
    """The floedem modules that module ``name`` imports, anywhere in its source."""
    here = name if is_package(name) else name.rpartition(".")[0]
    return source_imports(MODULES[name], here) - {name}


def source_imports(path: Path, here: str = "") -> set:
    """The floedem modules a source file imports (``here``: its package, for relative
    imports)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "floedem"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            if base.split(".")[0] != "floedem":
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                out.add(sub if sub in KNOWN else base)
    return out


GRAPH = {name: imports(name) for name in MODULES}


def layer(name: str) -> float:
    """The rank of a module's layer; the package's face (``floedem/__init__``) sits on the
    core, which is all it imports."""
    parts = name.split(".")
    if len(parts) == 1:
        return LAYERS["core"] + 0.5
    return LAYERS[parts[1]]


def test_every_module_belongs_to_a_layer():
    unknown = sorted(m for m in MODULES if len(m.split(".")) > 1 and m.split(".")[1] not in LAYERS)
    assert not unknown, f"modules outside the layers of LAYERS: {unknown}"


def test_the_graph_sees_imports_inside_functions(tmp_path):
    """The reader counts an import in a function body (the kind that hid the old circles)."""
    assert "floedem.workflow.programme" in GRAPH["floedem.cli"]  # imported in cli.prepare


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_point_down(name):
    up = sorted(m for m in GRAPH[name] if layer(m) > layer(name))
    assert not up, f"{name} (layer {layer(name)}) imports a higher layer: {up}"


def circles(graph: dict) -> list:
    """Every circle that a depth-first search closes (a back edge), as a list of modules."""
    state, found = {}, []

    def visit(m, path):
        state[m] = "open"
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                found.append(path[path.index(n):] + [n])
            elif n not in state:
                visit(n, path + [n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    return found


def test_the_search_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    assert circles({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


def test_no_import_circle():
    found = circles(GRAPH)
    assert not found, "import circles: " + "; ".join(" -> ".join(c) for c in found)


def test_no_module_over_600_lines():
    """One concept per module: a module that outgrows this holds more than one."""
    long = {name: n for name, path in MODULES.items()
            if (n := len(path.read_text().splitlines())) > 600}
    assert not long, f"modules over 600 lines: {long}"


ROOT = Path(__file__).resolve().parents[1]


def closure(modules: set) -> set:
    """``modules`` and every floedem module they import, directly or not."""
    seen, todo = set(), [m for m in modules if m in GRAPH]
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            todo += [n for n in GRAPH[m] if n in GRAPH]
    return seen


def code_hashes() -> dict:
    """The module lists of ``workflow/rules/common.smk``'s ``<NAME>_CODE = code_hash(...)``."""
    import re

    text = (ROOT / "workflow/rules/common.smk").read_text()
    return {m[1]: set(ast.literal_eval(f"({m[2]},)"))
            for m in re.finditer(r"^(\w+_CODE) = code_hash\((.*?)\)$", text, re.S | re.M)}


@pytest.mark.parametrize("code, script", [("SAMPLES_CODE", "prepare_sample.py"),
                                          ("EXPERIMENT_CODE", "run_experiments.py")])
def test_a_jobs_code_hash_is_the_code_it_runs(code, script):
    """The costly jobs rerun when the code they import changes, and only then: the hash's
    modules are those the script imports, directly or not (the job log's module and the
    packages' faces aside)."""
    names = code_hashes()[code]
    used = {m.removeprefix("floedem.") for m in closure(
        source_imports(ROOT / "workflow/scripts" / script))
        if not is_package(m) and m != "floedem.workflow.support"}

    def covered(m):
        return any(m == n or m.startswith(n + ".") for n in names)

    assert not {m for m in used if not covered(m)}, f"{code} misses modules its job runs"
    needless = {n for n in names if not any(m == n or m.startswith(n + ".") for m in used)}
    assert not needless, f"{code} names modules its job does not run: {needless}"
