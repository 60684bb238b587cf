"""Bad input gets one line naming the file, the line and the field, exit status 2, no traceback."""
from __future__ import annotations

import re
import subprocess
import sys

import pytest

from .conftest import MODELS, ROOT

BIKE = (MODELS / "bicycle_benchmark.yaml").read_text()


def mmsgen(*args):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT)
    return res.returncode, res.stdout, res.stderr


def mutate(tmp_path, old, new, count=1):
    assert old in BIKE, old
    path = tmp_path / "bad.yaml"
    path.write_text(BIKE.replace(old, new, count))
    return path


def line_of(path, needle):
    for k, line in enumerate(path.read_text().splitlines(), start=1):
        if needle in line:
            return k
    raise AssertionError(needle)


def check(code, err, path, field, line=None, words=()):
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    msg = lines[0]
    assert str(path) in msg
    m = re.search(re.escape(str(path)) + r":(\d+)", msg)
    assert m, msg
    if line is not None:
        assert int(m.group(1)) == line, msg
    assert field in msg, msg
    for w in words:
        assert w in msg, msg
    return msg


CASES = [
    # (description, old text, new text, field, line needle (None: the replaced line), words)
    ("speed scale zero", "speed: V0y", "speed: {velocity: V0y, scale: 0}", "speed.scale", None, ["nonzero"]),
    ("speed unknown velocity", "speed: V0y", "speed: {velocity: V0q, scale: 2}", "speed.velocity", None,
     ["unknown velocity 'V0q'"]),
    ("speed unknown field", "speed: V0y", "speed: {velocity: V0y, unit: m}", "speed.unit", None,
     ["unknown field (expected one of: velocity, scale)"]),
    ("unknown parent", "    parent: fork\n", "    parent: forks\n", "bodies[2].parent", "parent: forks", ["unknown parent"]),
    ("missing mass", "    mass: mF\n", "", "bodies[2].mass", None, ["missing required field"]),
    ("non-positive mass", "    mass: mF\n", "    mass: -mF\n", "bodies[2].mass", "mass: -mF", ["positive"]),
    ("zero mass", "    mass: mR\n", "    mass: 0\n", "bodies[3].mass", "mass: 0", ["positive"]),
    ("asymmetric inertia", "inertia: [[IFxx, 0, 0], [0, IFxx, 0], [0, 0, IFyy]]",
     "inertia: [[IFxx, 0.01, 0], [0, IFxx, 0], [0, 0, IFyy]]", "bodies[2].inertia", "IFxx, 0.01", ["symmetric"]),
    ("not positive definite", "inertia: [[IFxx, 0, 0], [0, IFxx, 0], [0, 0, IFyy]]",
     "inertia: [[IFxx, 0, 0], [0, -IFxx, 0], [0, 0, IFyy]]", "bodies[2].inertia", "-IFxx", ["positive definite"]),
    ("contact on an unknown body", "body: front_wheel, radius: rF", "body: front_whel, radius: rF",
     "contacts[0].body", "front_whel", ["unknown body"]),
    ("unparseable expression", "origin: [fo, 0, 0]", "origin: [fo +* 2, 0, 0]", "bodies[2].joint.origin[0]",
     "fo +* 2", ["cannot parse"]),
    ("unknown name in an expression", "mass: mH\n", "mass: mass_of_fork\n", "bodies[1].mass", "mass_of_fork",
     ["unknown name"]),
    ("malicious expression", "mass: mH\n", "mass: \"__import__('os').system('true')\"\n", "bodies[1].mass",
     "__import__", ["not allowed"]),
    ("complex parameter default (found by the fuzzer)", "  w:      {value: 1.02,", "  w:      {value: sqrt(-1),",
     "parameters.w.value", "sqrt(-1)", ["real number"]),
    ("wrong type (schema)", "    mass: mF\n", "    mass: [mF]\n", "bodies[2].mass", "mass: [mF]",
     ["expected a number or an expression, got a list"]),
    ("unknown joint type (schema)", "      type: revolute\n      coordinate: r2", "      type: ball\n      coordinate: r2",
     "bodies[2].joint.type", "type: ball", ["expected one of: revolute, prismatic, fixed"]),
    ("field of another contact model (schema)", "radius: rF, angle_name: psi2", "radius: rF, direction: x, angle_name: psi2",
     "contacts[0].direction", "direction: x", ["unknown field"]),
    ("unknown field", "    com: [0, 0, 0]\n    inertia: [[IFxx", "    com: [0, 0, 0]\n    colour: red\n    inertia: [[IFxx",
     "bodies[2].colour", "colour: red", ["unknown field"]),
    # issue 36, item 3: the key a parameter's mapping may not have is named; the value of a bad axis echoed
    ("unknown key of a parameter's mapping", "  w:      {value: 1.02,    unit: m,      description: wheel base}",
     "  w:      {value: 1.02,    unit: m,      descripton: wheel base}", "parameters.w.descripton", "descripton",
     ["unknown field (expected one of: value, unit, description)"]),
    ("an axis by a name that is none", "      axis: z\n", "      axis: up\n", "bodies[1].joint.axis", "axis: up",
     ["got text 'up'"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_model(tmp_path, case):
    _, old, new, field, needle, words = case
    path = mutate(tmp_path, old, new)
    line = line_of(path, needle) if needle else None
    code, _, err = mmsgen("info", path)
    check(code, err, path, field, line, words)


def test_triangle_inequality_warns_by_default_and_strict_refuses(tmp_path):
    """Issue 36, item 12: a rear wheel whose spin moment exceeds the sum of the other two is a
    located one-line warning (the file loads: the dynamics need only a positive-definite inertia);
    `strict_inertia: true` makes it the located error."""
    path = mutate(tmp_path, "inertia: [[IRxx, 0, 0], [0, IRxx, 0], [0, 0, IRyy]]",
                  "inertia: [[IRxx, 0, 0], [0, IRxx, 0], [0, 0, 3*IRyy]]")
    code, out, err = mmsgen("info", path)
    assert code == 0 and "Traceback" not in err and "bodies (" in out, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"mmsgen: warning: {path}:{line_of(path, '3*IRyy')}:"), err
    assert "bodies[3].inertia" in err and "triangle inequality" in err and "strict_inertia" in err
    path.write_text(path.read_text() + "\nstrict_inertia: true\n")
    code, _, err = mmsgen("info", path)
    check(code, err, path, "bodies[3].inertia", line_of(path, "3*IRyy"), ["triangle inequality"])


def test_two_typos_of_one_field_report_the_first(tmp_path):
    """Issue 36, item 3: 'mas:' in two bodies is reported at the first (it was the second), as the
    unknown field it is rather than the missing mass."""
    path = tmp_path / "bad.yaml"
    path.write_text(BIKE.replace("    mass: mB\n", "    mas: mB\n").replace("    mass: mH\n", "    mas: mH\n"))
    code, _, err = mmsgen("info", path)
    check(code, err, path, "bodies[0].mas", line_of(path, "mas: mB"), ["unknown field"])


def test_speed_that_is_not_independent(tmp_path):
    """Issue 36, item 2: with the independent velocities chosen automatically the benchmark's V0y is
    dependent; the model is refused at `speed:` (info printed it, and eig then failed with an unknown
    initial value no one gave)."""
    path = mutate(tmp_path, "\nindependent_velocities: [V0y, Omega0y, r1dot]\n", "\nindependent_velocities: auto\n")
    code, _, err = mmsgen("info", path)
    check(code, err, path, "speed", line_of(path, "speed: V0y"), ["'V0y' is not an independent velocity",
                                                                  "independent_velocities"])


def test_invalid_yaml(tmp_path):
    path = mutate(tmp_path, "  - name: fork", "  - name: fork\n   bad: [indent")
    code, _, err = mmsgen("info", path)
    check(code, err, path, "invalid YAML")


def test_cycle(tmp_path):
    text = BIKE.replace("    parent: frame\n    joint:\n      type: revolute\n      coordinate: r1",
                        "    parent: front_wheel\n    joint:\n      type: revolute\n      coordinate: r1")
    path = tmp_path / "cycle.yaml"
    path.write_text(text)
    code, _, err = mmsgen("info", path)
    check(code, err, path, "parent", words=["cycle"])


def test_two_roots(tmp_path):
    path = mutate(tmp_path, "    parent: frame\n    joint:\n      type: revolute\n      coordinate: r3",
                  "    joint:\n      type: revolute\n      coordinate: r3")
    code, _, err = mmsgen("info", path)
    check(code, err, path, "bodies", words=["no parent"])


def test_too_many_constraints(tmp_path):
    """Rows are counted, then ranked: a skid disc on the frame and one on the fork give 12 rows of
    rank 9 (no motion left); the frame's skid alone gives 9 rows of rank 8 (one rear row follows
    from the others), leaving 1 velocity, not the 3 declared."""
    skid = "  - {name: skid, type: disc_wheel, body: frame, radius: 0.1, axis: z}\n"
    skid2 = "  - {name: skid2, type: disc_wheel, body: fork, radius: 0.2, axis: z}\n"
    auto = BIKE.replace("\nindependent_velocities: [V0y, Omega0y, r1dot]\n", "\nindependent_velocities: auto\n")
    path = tmp_path / "over.yaml"
    path.write_text(auto.replace("angle_name: psi3}\n", "angle_name: psi3}\n" + skid + skid2))
    code, _, err = mmsgen("info", path)
    check(code, err, path, "contacts", words=["mobility", "12 constraint rows of rank 9"])
    path = tmp_path / "over1.yaml"
    path.write_text(BIKE.replace("angle_name: psi3}\n", "angle_name: psi3}\n" + skid))
    code, _, err = mmsgen("info", path)
    check(code, err, path, "independent_velocities", words=["9 constraint rows of rank 8 leave 1"])


def test_unknown_parameter_override():
    code, _, err = mmsgen("eig", MODELS / "bicycle_benchmark.yaml", "--speed", "0:1:1", "-p", "wheelbase=1", "-q")
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "unknown parameter 'wheelbase'" in err


def test_unknown_initial_value(tmp_path):
    code, _, err = mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "0.01", "--dt", "0.001",
                          "-i", "speed=3", "-o", tmp_path / "o.csv", "-q")
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "unknown initial value 'speed'" in err


def test_bad_values_on_the_command_line(tmp_path):
    for args in (["eig", MODELS / "bicycle_benchmark.yaml", "--speed", "0:10"],
                 ["eig", MODELS / "bicycle_benchmark.yaml", "--speed", "0:10:1", "-p", "w=abc"],
                 ["simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "1", "--dt", "-1", "-o", tmp_path / "o.csv"],
                 ["info", tmp_path / "missing.yaml"],
                 ["frobnicate"]):
        code, _, err = mmsgen(*args)
        assert code == 2, (args, err)
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
