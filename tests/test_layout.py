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
    """A clone alone must pass make test and run make bench: no code, Makefile or CI script names a
    path beside the repository (the benchmark's data is in tests/data, with its source)."""
    offenders = []
    for path in tracked("*.py", "Makefile", "*.mk", ".ci/run", "*.sh", "*.toml"):
        if path == Path(__file__):
            continue
        for k, line in enumerate(path.read_text().splitlines(), 1):
            if OUTSIDE.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
