"""The repository's own rules, checked by reading its files: it stands alone (nothing outside it is
read), and the numeric reference stays independent of the derivation it checks."""
from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def tracked(*patterns) -> list[Path]:
    out = subprocess.run(["git", "ls-files", *patterns], capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:          # not a git checkout (an exported tree): every file on disk
        return sorted(p for pat in patterns for p in ROOT.glob(f"**/{pat}") if ".venv" not in p.parts)
    return [ROOT / line for line in out.stdout.split()]


OUTSIDE = re.compile(r"""parents\[(?:[2-9])\]|\.\./shared|["']shared["']\s*/|ROOT\.parent""")


def test_nothing_reads_outside_the_repository():
    """A clone alone must pass make test and run make bench: no code, Makefile, CI script, model,
    template or document names a path beside the repository (the benchmark's data is in tests/data,
    with its source)."""
    offenders = []
    for path in tracked("*.py", "Makefile", "*.mk", ".ci/run", "*.sh", "*.toml", "*.yaml", "*.md", "*.c", "*.h",
                        "*.j2"):
        if path == Path(__file__):
            continue
        for k, line in enumerate(path.read_text().splitlines(), 1):
            if OUTSIDE.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


# -- imports -------------------------------------------------------------------------------------
PACKAGE = ROOT / "mmsgen"
# the numeric reference may read the model's data and the contact registry's declarations (plain
# data), evaluate the model's derived quantities (mmsgen.model.expr's double-precision walk of an
# expression) and raise the errors every layer raises (whose texts name the C's statuses): nothing
# of the derivation it checks
REFERENCE_MAY_IMPORT = {"mmsgen", "mmsgen.core", "mmsgen.core.errors", "mmsgen.core.interface", "mmsgen.core.layout",
                        "mmsgen.core.text",
                        "mmsgen.model", "mmsgen.model.schema", "mmsgen.model.errors", "mmsgen.model.contact_types",
                        "mmsgen.model.expr"}
# the derivation and the loader: what must never import the reference
DERIVATION = ("mmsgen.derivation", "mmsgen.core", "mmsgen.codegen", "mmsgen.model")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def imported(name: str, path: Path) -> set:
    """Every mmsgen module that ``name`` imports, at the top or inside a function, with the packages
    that importing it runs (importing a.b.c runs a/__init__ and a/b/__init__)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in MODULES else module for a in node.names]
        else:
            continue
        for t in targets:
            parts = t.split(".")
            out |= {".".join(parts[:k]) for k in range(1, len(parts) + 1) if ".".join(parts[:k]) in MODULES}
    return out - {name}


GRAPH = {name: imported(name, path) for name, path in MODULES.items()}


def reachable(start: str) -> set:
    seen, stack = set(), [start]
    while stack:
        for m in GRAPH[stack.pop()]:
            if m not in seen:
                seen.add(m)
                stack.append(m)
    return seen


def in_derivation(name: str) -> bool:
    return any(name == d or name.startswith(d + ".") for d in DERIVATION)


def test_the_reference_imports_nothing_of_the_derivation():
    """mmsgen.analysis.reference checks the generated C; a mistake shared with the derivation (even in the
    spatial algebra) would pass unseen, so everything it imports, directly or not, is model data."""
    assert reachable("mmsgen.analysis.reference") <= REFERENCE_MAY_IMPORT, \
        sorted(reachable("mmsgen.analysis.reference") - REFERENCE_MAY_IMPORT)


def test_nothing_of_the_derivation_or_the_loader_imports_the_reference():
    """The reference checks instead of deciding: the partition, the sample configuration and the
    loader's checks evaluate the symbolic rows themselves."""
    users = sorted(m for m in GRAPH if in_derivation(m) and "mmsgen.analysis.reference" in reachable(m))
    assert not users, users


def test_no_circle_of_imports():
    """Function-level imports included: a circle hidden by them is a circle all the same."""
    def cycle_from(start):
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for m in GRAPH[node]:
                if m == start:
                    return path + [m]
                if m not in path and m.startswith("mmsgen"):
                    stack.append((m, path + [m]))
        return None
    circles = [c for c in (cycle_from(m) for m in sorted(GRAPH) if m != "mmsgen") if c and "mmsgen" not in c[1:-1]]
    assert not circles, " -> ".join(circles[0])


def test_the_rules_can_fail():
    """The graph is read right: the derivation imports what it evidently does, and an import
    inside a function (cli's commands import the stages they run) counts."""
    assert "mmsgen.derivation.newton_euler" in reachable("mmsgen.derivation.dynamics")
    assert "mmsgen.derivation.contacts.disc_wheel" in reachable("mmsgen.derivation.partition")
    assert "mmsgen.analysis.summary" in GRAPH["mmsgen.cli"]       # imported in the bodies of `info` and speed_label only
    assert "mmsgen.model.contact_types" in GRAPH["mmsgen.analysis.reference"]
