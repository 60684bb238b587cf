"""The command line starts without the derivation (issue 36, item 11): `--version` and the help
pages import neither SymPy nor SciPy (they took 1.6 s of CPU when every command imported the
whole package); bench/startup.py measures the times, the README reports them."""
from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = ("import sys\nfrom mmsgen.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
         "print(sorted(m for m in ('sympy', 'scipy', 'matplotlib', 'cffi') if m in sys.modules))")


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["simulate", "--help"], ["eig", "--help"]])
def test_help_and_version_import_no_derivation(argv):
    res = subprocess.run([sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]", res.stdout
