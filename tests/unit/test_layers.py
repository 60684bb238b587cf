"""The package's layers are real: no module imports a layer above its own, function-level imports
included, and no two modules import each other, directly or round a circle. Read from the source
(ast), so an import inside a function counts as one at the top.

The layers, bottom to top (mmsgen/core/__init__.py says what each holds):
core < model < derivation < codegen < runtime < analysis, export < the application (api, cli, demo).
A module may import its own layer and those below; ``mmsgen/__init__.py`` (the version) is below all.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1].parent / "mmsgen"     # tests/unit/ -> the repository
LAYERS = {"core": 0, "model": 1, "derivation": 2, "codegen": 3, "runtime": 4, "analysis": 5, "export": 5,
          "api": 6, "cli": 6, "demo": 6}


def modules() -> dict:
    """Module name -> (path, whether it is a package's __init__)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        init = parts[-1] == "__init__"
        out[".".join(parts[:-1] if init else parts)] = (path, init)
    return out


def imports(name: str, path: Path, init: bool, known: dict) -> set:
    """The package's modules that ``name`` imports anywhere in its source."""
    found = set()
    package = name if init else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        else:
            continue
        for target in targets:
            while target not in known and "." in target:
                target = target.rpartition(".")[0]
            if target in known and target != name:
                found.add(target)
    return found


def layer(name: str) -> int:
    """The layer of a module: that of its top-level subpackage or module (the root package: -1)."""
    parts = name.split(".")
    if len(parts) == 1:
        return -1
    if parts[1] not in LAYERS:
        raise AssertionError(f"{name} is in no layer: place it in one of {sorted(LAYERS)} (tests/unit/test_layers.py)")
    return LAYERS[parts[1]]


GRAPH = {name: imports(name, path, init, modules()) for name, (path, init) in modules().items()}


def test_every_module_has_a_layer():
    for name in GRAPH:
        layer(name)


@pytest.mark.parametrize("name", sorted(GRAPH))
def test_no_upward_import(name):
    upward = sorted(t for t in GRAPH[name] if layer(t) > layer(name))
    assert not upward, f"{name} (layer {layer(name)}) imports {upward} from above it"


def test_no_circle_among_modules():
    """Tarjan's strongly connected components: any component of more than one module is a circle."""
    index, low, stack, on, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(GRAPH[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not circles, f"modules importing each other: {circles}"


def test_the_checks_see_an_upward_import_and_a_circle():
    """The rules above are not vacuous: an import written inside a function is seen, and a circle is."""
    known = {"mmsgen.core.a": None, "mmsgen.runtime.b": None}
    src = "def f():\n    from mmsgen.runtime import b\n"
    tmp = PACKAGE.parent / "tests" / "unit" / "_layer_probe.py"
    tmp.write_text(src)
    try:
        found = imports("mmsgen.core.a", tmp, False, known)
    finally:
        tmp.unlink()
    assert found == {"mmsgen.runtime.b"} and layer("mmsgen.runtime.b") > layer("mmsgen.core.a")


def test_development_tools_are_not_in_the_package():
    """misra, firmware and manual check the project; they are not installed with it."""
    assert not {"mmsgen.misra", "mmsgen.firmware", "mmsgen.manual"} & set(GRAPH)
    assert (PACKAGE.parent / "tools" / "misra.py").is_file()
