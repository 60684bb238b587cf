"""MISRA C:2012 check of emitted C with cppcheck's MISRA addon (Debian's ``cppcheck``).

``python -m tools.misra [MODEL.yaml ...]`` generates each model (all shipped models by default)
in both real types, runs ``cppcheck --addon=misra`` on the C and prints, per file, the findings by
rule. It exits 1 when a finding is against a required or mandatory rule, or against an advisory
rule that is not a documented deviation (``DEVIATIONS``, explained in docs/misra.md), as MISRA's
deviation procedure asks: every rule the emitted C departs from is named with its reason.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

# The advisory rules of MISRA C:2012 (with Amendments 1 and 2); the others are required or mandatory.
ADVISORY = {"1.2", "2.3", "2.4", "2.5", "2.6", "2.7", "4.2", "5.9", "8.7", "8.9", "8.11", "8.13", "10.5", "11.4",
            "11.5", "12.1", "12.3", "12.4", "13.3", "13.4", "15.1", "15.4", "15.5", "17.5", "17.8", "18.4", "18.5",
            "19.2", "20.1", "20.5", "20.10", "21.12"}

# Advisory rules the emitted C departs from, and why (docs/misra.md says more).
DEVIATIONS = {
    "15.1": "each check of a generated function jumps forward to the function's one exit (done_:) as soon "
            "as an input is found invalid or a quantity singular, before any output is written and before "
            "the math library sees the invalid value; the jumps respect 15.2 and 15.3, and nesting the "
            "straight-line code under every check instead would be a hundred levels deep",
    "15.5": "the hand-written solvers and steppers of templates/model.c.j2 return as soon as a call fails "
            "or a pivot is singular: the C contract (outputs untouched on any error, never a NaN with an OK "
            "status) is kept by returning before any output is written",
    "8.7": "the functions with external linkage are the library's interface, called from the user's own "
           "translation units, which the check does not see",
    "2.5": "the size and index macros of the header are for the user's code (state layout, array sizes)",
}

FINDING = re.compile(r"^(?P<file>[^:]+):(?P<line>\d+):(?P<col>\d+): \w+: .*\[misra-c2012-(?P<rule>[\d.]+)\]")


def cppcheck() -> str | None:
    return shutil.which("cppcheck")


def findings(c_file: Path, *others: Path) -> Counter:
    """Rule -> number of findings of cppcheck's MISRA addon on ``c_file`` (one configuration: the
    header's defaults). cppcheck's own style checkers are not run: the addon reads the dump, which
    they do not change, and they cost a sixth of the time). With ``others``, the files are checked
    as one program, as a firmware links them: the rules across translation units (5.6, a typedef
    name unique; 5.8, an external identifier unique) see them all."""
    files = [c_file.name] if not others else [str(f.resolve()) for f in (c_file, *others)]
    proc = subprocess.run([cppcheck(), "--addon=misra", "--std=c99", "--max-configs=1", "-q", *files],
                          cwd=c_file.parent, capture_output=True, text=True)
    out = Counter()
    for line in proc.stderr.splitlines():
        m = FINDING.match(line)
        if m:
            out[m["rule"]] += 1
    return out


def unexplained(counts: Counter) -> dict:
    """The findings a reviewer must not accept: required or mandatory rules, and advisory ones
    that are not documented deviations."""
    return {r: n for r, n in counts.items() if r not in ADVISORY or r not in DEVIATIONS}


def emit(model: Path, real: str, directory: Path, jacobians: bool = False) -> Path:
    from mmsgen import api
    m = api.load(model)
    gen = api.generate(m, out_dir=directory, real=real, force=True, jacobians=jacobians)
    return gen.source


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if cppcheck() is None:
        print("tools.misra: cppcheck is not installed (make toolchain installs it)", file=sys.stderr)
        return 2
    root = Path(__file__).resolve().parents[1]
    models = [Path(a) for a in argv] or sorted((root / "models").glob("*.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(m, real, emit(m, real, Path(tmp) / f"{m.stem}-{real}")) for m in models for real in ("double", "float")]
        with ThreadPoolExecutor(2) as pool:
            results = list(pool.map(lambda job: findings(job[2]), jobs))
    bad = False
    for (m, real, _), counts in zip(jobs, results):
        left = unexplained(counts)
        bad |= bool(left)
        listed = ", ".join(f"{r} x{n}" for r, n in sorted(counts.items(), key=lambda kv: [int(p) for p in kv[0].split(".")]))
        print(f"{m.stem:20s} {real:6s} {'FAIL' if left else 'ok  '} {listed or 'no findings'}")
    print("deviations (advisory rules, docs/misra.md): " + ", ".join(sorted(DEVIATIONS)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
