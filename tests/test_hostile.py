"""Hostile input (docs/threat-model.md): model files and command-line values built to exhaust the
machine, to execute code or to slip a wrong value through. Each case runs the real CLI in a
child process and must end, within 10 s of CPU time and 500 MB of memory (measured by the
kernel: os.wait4's resource usage), in one located line with exit status 2, or in a correct
result. Nothing here is a mock: the files are written as a stranger would write them."""
from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from mmsgen.model.schemas import MAX_BODIES

ROOT = Path(__file__).resolve().parents[1]
DISC = (ROOT / "models" / "rolling_disc.yaml").read_text()
CPU_LIMIT_S = 10.0
MEMORY_LIMIT_MB = 500.0


def run_bounded(argv, cwd, env=None, timeout=60):
    """(exit status, stdout, stderr, CPU seconds, peak resident MB) of ``mmsgen argv`` in a child
    whose address space is capped (a runaway fails instead of taking the machine); the usage is
    the child's own, from os.wait4."""
    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        proc = subprocess.Popen([sys.executable, "-m", "mmsgen.cli", *map(str, argv)], cwd=cwd,
                                env={**os.environ, **(env or {})}, stdout=fo, stderr=fe, preexec_fn=limits)
        deadline = time.monotonic() + timeout
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                proc.kill()
                os.wait4(proc.pid, 0)
                pytest.fail(f"mmsgen {' '.join(map(str, argv))} still running after {timeout} s")
            time.sleep(0.02)
        proc.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read().decode(errors="replace"), fe.read().decode(errors="replace")
    return proc.returncode, out, err, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


@pytest.fixture
def bounded(tmp_path, monkeypatch):
    """Run the CLI on a file written into tmp_path; check the bounds; return (status, stderr)."""
    monkeypatch.setenv("MMSGEN_CACHE", str(tmp_path / "cache"))

    def go(argv, files=None):
        for name, content in (files or {}).items():
            path = tmp_path / name
            if isinstance(content, bytes):
                path.write_bytes(content)
            else:
                path.write_text(content)
        status, out, err, cpu, rss = run_bounded(argv, tmp_path)
        assert cpu < CPU_LIMIT_S, f"{cpu:.1f} s of CPU time"
        assert rss < MEMORY_LIMIT_MB, f"{rss:.0f} MB resident"
        assert "Traceback" not in err and "internal error" not in err, err
        return status, out, err
    return go


def one_error(status, err, *needles):
    """Exit status 2 and one line that says what is wrong."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert status == 2, (status, err)
    assert len(lines) == 1, err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def disc(**edits) -> str:
    """The rolling disc's model file with some lines replaced (old text -> new text)."""
    text = DISC
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


MASS = "    mass: m\n"
SIM = ["--duration", "0.1", "--dt", "0.01", "-o", "x.csv"]
BILLION_LAUGHS = "".join([
    'a0: &a0 ["x","x","x","x","x","x","x","x","x","x"]\n',
    *[f"a{k}: &a{k} [" + ",".join([f"*a{k - 1}"] * 10) + "]\n" for k in range(1, 9)],
])

# (case id, files, argv, substrings of the one error line)
CASES = [
    ("billion-laughs", {"m.yaml": BILLION_LAUGHS + DISC}, ["info", "m.yaml"], ["aliases"]),
    ("one-alias", {"m.yaml": disc(**{"  r: {value: 0.1, unit: m, description: radius}":
                                     "  r: &rr {value: 0.1, unit: m, description: radius}",
                                     "  m: {value: 0.5, unit: kg, description: mass}": "  m: *rr"})},
     ["info", "m.yaml"], ["aliases"]),
    ("binary-tag", {"m.yaml": disc(**{MASS: "    mass: !!binary aGVsbG8=\n"})}, ["info", "m.yaml"], ["tags (!!binary)"]),
    ("python-tag", {"m.yaml": disc(**{MASS: "    mass: !!python/object/apply:os.system ['true']\n"})},
     ["info", "m.yaml"], ["tags"]),
    ("local-tag", {"m.yaml": disc(**{MASS: "    mass: !mine 3\n"})}, ["info", "m.yaml"], ["tags"]),
    ("sexagesimal", {"m.yaml": disc(**{MASS: "    mass: 1:30\n"})}, ["info", "m.yaml"], ["bodies[0].mass", "1:30"]),
    ("yes-is-text", {"m.yaml": disc(**{MASS: "    mass: yes\n"})}, ["info", "m.yaml"], ["unknown name 'yes'"]),
    ("power-tower", {"m.yaml": disc(**{MASS: '    mass: "((((((9**64)**64)**64)**64)**64)**64)"\n'})},
     ["info", "m.yaml"], ["bodies[0].mass", "too large"]),
    ("power-right-assoc", {"m.yaml": disc(**{MASS: '    mass: "2**64**64"\n'})}, ["info", "m.yaml"], ["too large"]),
    ("nested-exp", {"m.yaml": disc(**{MASS: '    mass: "exp(exp(exp(100)))"\n'})}, ["info", "m.yaml"],
     ["bodies[0].mass", "exp"]),
    ("nested-exp-of-parameter", {"m.yaml": disc(**{MASS: '    mass: "exp(exp(exp(100*m)))"\n'})},
     ["info", "m.yaml"], ["bodies[0].mass"]),
    ("near-zero-denominator", {"m.yaml": disc(**{MASS: '    mass: "m/(r-0.1)"\n'})}, ["info", "m.yaml"],
     ["bodies[0].mass", "divides by zero"]),
    ("absurd-mass", {"m.yaml": disc(**{MASS: '    mass: 9e16\n'})}, ["info", "m.yaml"],
     ["bodies[0].mass", "beyond the range"]),
    ("inf-literal", {"m.yaml": disc(**{MASS: '    mass: .inf\n'})}, ["info", "m.yaml"], ["bodies[0].mass", "not finite"]),
    ("nan-literal", {"m.yaml": disc(**{MASS: '    mass: .nan\n'})}, ["info", "m.yaml"], ["bodies[0].mass", "not finite"]),
    ("huge-float", {"m.yaml": disc(**{MASS: '    mass: 1e400\n'})}, ["info", "m.yaml"], ["bodies[0].mass", "not finite"]),
    ("huge-integer", {"m.yaml": disc(**{MASS: "    mass: " + "9" * 5000 + "\n"})}, ["info", "m.yaml"], []),
    ("sqrt-negative", {"m.yaml": disc(**{MASS: '    mass: "sqrt(-m)"\n'})}, ["info", "m.yaml"], ["bodies[0].mass"]),
    ("log-zero", {"m.yaml": disc(**{MASS: '    mass: "log(m-0.5)"\n'})}, ["info", "m.yaml"], ["bodies[0].mass"]),
    ("asin-domain", {"m.yaml": disc(**{MASS: '    mass: "asin(2)"\n'})}, ["info", "m.yaml"], ["bodies[0].mass"]),
    ("fullwidth-letter", {"m.yaml": disc(**{MASS: "    mass: \uff4d\n"})}, ["info", "m.yaml"], ["U+FF4D"]),
    ("math-bold-letter", {"m.yaml": disc(**{"radius: r,": "radius: \U0001d42b,"})}, ["info", "m.yaml"], ["U+1D42B"]),
    ("unicode-name", {"m.yaml": disc(**{"  m: {value": "  \uff4d: {value"})}, ["info", "m.yaml"], ["identifier"]),
    ("keyword-name", {"m.yaml": disc(**{MASS: '    mass: "lambda*2"\n'})}, ["info", "m.yaml"], ["unknown name 'lambda'"]),
    # names the emitted C's upper-case macros could not tell apart (they were an internal error)
    ("case-only-parameters", {"m.yaml": disc(**{"  m: {value: 0.5,": "  M: {value: 1.0, unit: kg}\n  m: {value: 0.5,"})},
     ["info", "m.yaml"], ["parameters.m", "differs from 'M' only in case"]),
    ("velocity-named-like-the-pose", {"m.yaml": disc(**{"bodies:\n  - name: disc\n": "bodies:\n  - name: disc\n"
                                                        "    velocity_names: [V0x, V0y, V0z, Omega0x, Roll, Omega0z]\n"})},
     ["info", "m.yaml"], ["velocity_names[4]", "pose"]),
    ("import", {"m.yaml": disc(**{MASS: "    mass: \"__import__('os').system('touch pwned')\"\n"})},
     ["info", "m.yaml"], ["bodies[0].mass"]),
    ("attribute", {"m.yaml": disc(**{MASS: '    mass: "m.__class__"\n'})}, ["info", "m.yaml"], ["not allowed"]),
    ("lambda", {"m.yaml": disc(**{MASS: '    mass: "(lambda: 1)()"\n'})}, ["info", "m.yaml"], ["bodies[0].mass"]),
    ("string-literal", {"m.yaml": disc(**{MASS: "    mass: \"'a'*2\"\n"})}, ["info", "m.yaml"], ["bodies[0].mass"]),
    ("long-expression", {"m.yaml": disc(**{MASS: '    mass: "' + "+".join(["m"] * 1500) + '"\n'})},
     ["info", "m.yaml"], ["longer than"]),
    ("deep-parentheses", {"m.yaml": disc(**{MASS: '    mass: "' + "(" * 400 + "m" + ")" * 400 + '"\n'})},
     ["info", "m.yaml"], ["bodies[0].mass"]),
    ("deep-yaml", {"m.yaml": "a: " + "[" * 20000 + "]" * 20000 + "\n"}, ["info", "m.yaml"], ["m.yaml"]),
    ("many-entries", {"m.yaml": "a:\n" + "- 1\n" * 200000}, ["info", "m.yaml"], ["m.yaml"]),
    ("big-file", {"m.yaml": DISC + "#" * (2 << 20) + "\n"}, ["info", "m.yaml"], ["bytes"]),
    ("many-parameters", {"m.yaml": DISC.replace("parameters:\n", "parameters:\n" + "".join(
        f"  q{k}: 1\n" for k in range(600)))}, ["info", "m.yaml"], ["parameters", "at most 500"]),
    ("dev-zero", {}, ["info", "/dev/zero"], ["not a regular file"]),
    ("directory", {}, ["info", "."], []),
    ("missing-file", {}, ["info", "nothing.yaml"], ["nothing.yaml"]),
    ("not-utf8", {"m.yaml": b"name: \xff\xfe\n"}, ["info", "m.yaml"], ["UTF-8"]),
    ("empty-file", {"m.yaml": ""}, ["info", "m.yaml"], ["empty"]),
    ("two-documents", {"m.yaml": DISC + "---\n" + DISC}, ["info", "m.yaml"], ["m.yaml"]),
    ("duplicate-key", {"m.yaml": disc(**{MASS: "    mass: m\n    mass: m\n"})}, ["info", "m.yaml"], ["duplicate key"]),
    ("complex-key", {"m.yaml": disc(**{MASS: "    ? [a, b]\n    : 1\n    mass: m\n"})}, ["info", "m.yaml"], ["keys"]),
    ("negative-mass", {"m.yaml": disc(**{MASS: "    mass: -m\n"})}, ["info", "m.yaml"], ["positive"]),
    ("too-many-bodies", {"m.yaml": disc(**{"contacts:\n": "".join(
        f"  - {{name: b{k}, parent: {'disc' if k == 0 else f'b{k - 1}'}, mass: m, inertia: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],"
        f" joint: {{type: revolute, axis: z, coordinate: j{k}}}}}\n" for k in range(MAX_BODIES)) + "contacts:\n"})},
     ["info", "m.yaml"], ["bodies", "at most"]),
    ("param-negative-mass", {"m.yaml": DISC}, ["simulate", "m.yaml", "-p", "m=-2", "--duration", "0.1", "--dt", "0.01", "-o", "x.csv"],
     ["m=-2"]),
    ("param-not-finite", {"m.yaml": DISC}, ["simulate", "m.yaml", "-p", "r=1e400", "--duration", "0.1", "--dt", "0.01", "-o", "x.csv"],
     ["not finite"]),
    ("param-nested-exp", {"m.yaml": DISC}, ["simulate", "m.yaml", "-p", "r=exp(exp(exp(100)))", "--duration", "0.1",
                                            "--dt", "0.01", "-o", "x.csv"], ["-p"]),
    ("param-power-tower", {"m.yaml": DISC}, ["simulate", "m.yaml", "-p", "r=((9**64)**64)**64", "--duration", "0.1",
                                             "--dt", "0.01", "-o", "x.csv"], ["too large"]),
    ("plot-dev-zero", {}, ["plot", "/dev/zero"], ["/dev/zero", "not a regular file"]),
    ("plot-not-a-table", {"r.csv": "t,roll\nx,y\n"}, ["plot", "r.csv"], ["r.csv", "not a table"]),
    ("check-against-a-fifo", {"m.yaml": DISC}, ["check", "m.yaml", "fifo_dir"], ["not a regular file"]),
    # round 2 (issue 33): one set of bounds everywhere, sweeps refused by size, a wheel lying flat
    ("param-tiny-mass", {"m.yaml": DISC}, ["simulate", "m.yaml", "-p", "m=1e-300", *SIM], ["not physical", "m=1e-300"]),
    ("param-huge", {"m.yaml": DISC}, ["simulate", "m.yaml", "-p", "m=1e300", *SIM], ["-p m", "1e+06"]),
    ("default-huge", {"m.yaml": disc(**{"  m: {value: 0.5,": "  m: {value: 1e11,"})}, ["info", "m.yaml"],
     ["parameters.m.value", "at most 1e+06"]),
    ("initial-huge-position", {"m.yaml": DISC}, ["simulate", "m.yaml", "-i", "x=1e299", *SIM], ["-i x", "1e+06"]),
    ("initial-huge-rate", {"m.yaml": DISC}, ["simulate", "m.yaml", "-i", "Omega0z=1e150", *SIM], ["-i Omega0z"]),
    ("sweep-grid-product", {"m.yaml": DISC}, ["sweep", "m.yaml", "--grid", "r=0.05:0.15:1e-6", "--grid",
                                              "m=0.1:1:1e-5", "--speed", "1", "-o", "s.parquet"],
     ["9,000,190,001 rows", "1,000,000"]),
    ("sweep-samples", {"m.yaml": DISC}, ["sweep", "m.yaml", "--initial-dist", "Omega0x=normal(0,0.1)", "--samples",
                                         "1000000000000", "-o", "s.parquet"], ["1,000,000,000,000 rows"]),
    ("sweep-grid-huge", {"m.yaml": DISC}, ["sweep", "m.yaml", "--grid", "m=1e299:1e300:1e299", "--speed", "1",
                                           "-o", "s.parquet"], ["--grid m", "beyond the range"]),
    ("sweep-speed-huge", {"m.yaml": DISC}, ["sweep", "m.yaml", "--speed", "0:1e300:1e299", "-o", "s.parquet"],
     ["--speed", "beyond the range"]),
    ("disc-lying-flat", {"m.yaml": disc(**{"reference: {up: x, forward: y}": "reference: {up: z, forward: x}"})},
     ["simulate", "m.yaml", *SIM, "-q"], ["reference", "'rim' lies flat"]),
    ("long-integer-quoted-short", {"m.yaml": disc(**{MASS: "    mass: " + "9" * 1999 + "\n"})}, ["info", "m.yaml"],
     ["(1,999 digits)"]),
]


@pytest.mark.parametrize("case, files, argv, needles", CASES, ids=[c[0] for c in CASES])
def test_hostile_input(bounded, tmp_path, case, files, argv, needles):
    if case == "check-against-a-fifo":
        (tmp_path / "fifo_dir").mkdir()
        os.mkfifo(tmp_path / "fifo_dir" / "rolling_disc.h")
    status, out, err = bounded(argv, files)
    assert not (tmp_path / "pwned").exists()
    line = one_error(status, err, *needles)
    assert len(line) < 600, line                       # a message, not a dump of the input
    assert not {"x.csv", "s.parquet"} & {p.name for p in tmp_path.iterdir()}, "written on error"


def test_octal_reads_as_yaml_1_2(bounded, tmp_path):
    """017 is seventeen in YAML 1.2 (YAML 1.1 read fifteen): the CLI takes the file, and the
    parameter loads as 17."""
    text = disc(**{"  m: {value: 0.5,": "  m: {value: 017,"})
    status, out, err = bounded(["info", "m.yaml"], {"m.yaml": text})
    assert status == 0, err
    from mmsgen.model.loader import load_model
    assert next(p.default for p in load_model(tmp_path / "m.yaml").parameters if p.name == "m") == 17.0


def test_a_long_derived_chain_costs_linear_time(bounded, tmp_path):
    """d{k+1} = sin(d{k}) + cos(d{k}) doubles the written-out expression at every link. Derived
    quantities stay symbols (the C's prepare computes them once, in order), so 300 links load,
    generate and simulate within the bounds; and the disc's mass, which names the last link, is
    the value computed here link by link: its potential energy at rest is m g r."""
    n = 300
    chain = "derived:\n  d0: r\n" + "".join(f"  d{k + 1}: sin(d{k}) + cos(d{k})\n" for k in range(n))
    text = disc(**{"gravity: g\n": chain + "gravity: g\n", MASS: f"    mass: m*(1 + 0.1*sin(d{n}))\n"})
    status, out, err = bounded(["simulate", "m.yaml", "--duration", "0.1", "--dt", "0.01", "-i", "Omega0z=5",
                                "-o", "run.csv", "-q"], {"m.yaml": text})
    assert status == 0, err
    from mmsgen import api
    model = api.load(tmp_path / "m.yaml")
    cm = api.compile(api.generate(model), model)
    d = model.defaults()["r"]
    for _ in range(n):
        d = math.sin(d) + math.cos(d)
    mass = model.defaults()["m"] * (1 + 0.1 * math.sin(d))
    x = cm.initial_state({}, cm.parameters())
    height = float(x[4:7] @ cm.meta["ground_up"])
    V = cm.energy(x, cm.parameters())[1]
    assert abs(V - mass * model.defaults()["g"] * height) < 1e-12 * abs(V)


def test_there_are_forty_cases():
    assert len(CASES) >= 40
