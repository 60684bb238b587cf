"""User text never changes what generated code means (docs/threat-model.md, mmsgen.core.text).

Every text field of a model file (its description, each parameter's and output's unit and
description, each coupling's and loop's description), the model file's own name and every text
field of a URDF overlay carry C, XML and HTML syntax at once: comment terminators, newlines,
backslash-newline continuations, trigraphs, preprocessor lines, NUL, quotes, a constructor that
would run when the library loads. The C generated from such a file must compile, under the
project's strict warnings, to exactly the object code of the same model with plain text; the
FMU's description must stay well-formed XML holding the text; and running mmsgen (and an FMU's
host) on such a file must never run the injected function."""
from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from mmsgen import api
from mmsgen.export import fmu as F
from mmsgen.core.text import c_comment, is_c_identifier, py_comment, py_string, xml_text
from mmsgen.model import schema

from .conftest import MODELS, ROOT

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O1", "-g0", "-c"]


def payload(marker: Path) -> str:
    """Every syntax at once; the constructor would create ``marker`` if it ever became code."""
    return (
        "end */ int injected_a(void) { return 1; } /* "
        "\n#ifdef __cplusplus\n#else\n"
        "__attribute__((constructor)) static void injected_b(void) "
        f"{{ extern int system(const char *); system(\"touch {marker}\"); }}\n#endif\n"
        " spliced \\\n*/ int injected_c; /* \\\n"
        " trigraph ??/\n*/ int injected_d; /* ??= ??( ??' ??! "
        "\n# define real_t int\n#include <stdio.h>\n"
        " nul \0 after it; // a line comment \\\n"
        " \"quoted\" \\\" </script> <!-- --> ]]> &amp; \x01\x1b[31m \u2028 \x85 lambda \u03bb 18\u00b0 *"
    )


HOSTILE_FILE_NAME = "evil *\n#define y ??= \\\n??-.yaml"   # no "/": a file name cannot hold one


def hostile_copy(stem: str, text: str) -> dict:
    """The shipped model ``stem`` with ``text`` in every text field."""
    data = yaml.safe_load((MODELS / f"{stem}.yaml").read_text())
    data["description"] = text
    for section in ("parameters", "derived", "outputs"):
        for name, spec in list((data.get(section) or {}).items()):
            spec = dict(spec) if isinstance(spec, dict) else {"value": spec}
            spec.update(unit=text, description=text)
            data[section][name] = spec
    for section in ("couplings", "loops"):
        for item in data.get(section) or []:
            item["description"] = text
    return data


def text_fields(model: schema.Model):
    """(where, value) of every string the loaded model holds that is neither a C identifier (a name,
    a contact type) nor its file's path and hash: the text fields, found from the schema's
    dataclasses themselves, so that a text field added to the schema is fed here too."""
    def walk(obj, where):
        if dataclasses.is_dataclass(obj):
            for f in dataclasses.fields(obj):
                if f.name in ("source", "source_hash", "locations"):
                    continue
                yield from walk(getattr(obj, f.name), f"{where}.{f.name}")
        elif isinstance(obj, (tuple, list)):
            for k, item in enumerate(obj):
                yield from walk(item, f"{where}[{k}]")
        elif isinstance(obj, str) and not is_c_identifier(obj):
            yield where, obj
    yield from walk(model, "model")


def object_code(c_file: Path, out: Path) -> bytes:
    """The object file of ``c_file`` (which includes its header) under the strict warnings."""
    res = subprocess.run(["cc", *STRICT, c_file.name, "-o", str(out)], cwd=c_file.parent, capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr[-3000:]
    return out.read_bytes()


@pytest.fixture(scope="module")
def marker(tmp_path_factory):
    return tmp_path_factory.mktemp("marker") / "INJECTED_CODE_RAN"


@pytest.mark.parametrize("stem", ["fourbar_cart", "car_ackermann"])    # loops; couplings
def test_text_fields_compile_to_the_object_code_of_plain_text(stem, marker, tmp_path):
    text = payload(marker)
    path = tmp_path / HOSTILE_FILE_NAME
    path.write_text(yaml.safe_dump(hostile_copy(stem, text), sort_keys=False))
    model = api.load(path)
    fields = list(text_fields(model))
    assert len(fields) > 10
    assert all(value == text for _, value in fields), [w for w, v in fields if v != text]
    gen = api.generate(model, out_dir=tmp_path / "hostile", prefix=stem)
    header = gen.header.read_text()
    assert c_comment(text) in header                   # the text is there, to read
    for raw in ("*/ int injected", "#else\n__attribute__", "??/", "\0", "\n# define real_t"):
        assert raw not in header and raw not in gen.source.read_text()
    plain = tmp_path / "plain"
    plain.mkdir()
    for name in (f"{stem}.c", f"{stem}.h"):
        shutil.copy(ROOT / "generated" / stem / name, plain / name)
    assert object_code(gen.source, tmp_path / "hostile.o") == object_code(plain / f"{stem}.c", tmp_path / "plain.o")
    assert not marker.exists()

    # the FMU: its C is the model's own and a wrapper that holds no user text; its XML holds the text
    plain_model = api.load(MODELS / f"{stem}.yaml")
    plain_gen = api.generate(plain_model)
    guid = "{00000000-0000-4000-8000-000000000000}"
    wrappers = [F.wrapper_source(g, m, F.variables(g, m, {})[1], guid, 0, 1e-8)
                for g, m in ((gen, model), (plain_gen, plain_model))]
    assert wrappers[0] == wrappers[1]
    hostile_desc = ET.fromstring(F.model_description(gen, model, F.variables(gen, model, {})[0], guid))  # parses
    described = [v.get("description") for v in hostile_desc.iter("ScalarVariable")]
    assert xml_text(text) in described
    assert hostile_desc.get("description") == xml_text(F.first_line(text))


def run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def test_mmsgen_and_an_fmus_host_never_run_the_injected_function(marker, tmp_path):
    """The whole path a user takes: simulate (cffi compiles and loads the C into mmsgen) and an FMU
    built from the same file, loaded and run by FMPy."""
    path = tmp_path / HOSTILE_FILE_NAME
    path.write_text(yaml.safe_dump(hostile_copy("rolling_disc", payload(marker)), sort_keys=False))
    r = run("simulate", path, "--duration", "0.05", "--dt", "0.01", "-i", "Omega0z=20", "-o", tmp_path / "run.csv",
            "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert not marker.exists()
    fmpy = pytest.importorskip("fmpy")
    r = run("fmu", path, "-o", tmp_path / "disc.fmu", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = fmpy.simulate_fmu(str(tmp_path / "disc.fmu"), stop_time=0.05, output_interval=0.01,
                            start_values={"initial.Omega0z": 20.0})
    assert len(out) > 1
    assert not marker.exists()


def test_a_urdf_overlays_text_reaches_the_model_as_data_and_the_c_as_comment(marker, tmp_path):
    """import-urdf writes the overlay's text into the model (YAML, by PyYAML's safe emitter) and the
    file names into its header comment: the text arrives whole, the header stays a comment, and
    the C is the plain import's to the byte of object code."""
    from mmsgen.model import urdf
    text = payload(marker)
    data = yaml.safe_load((ROOT / "tests/data/urdf/mimic_drive.overlay.yaml").read_text())
    plain_overlay = tmp_path / "plain.overlay.yaml"
    plain_overlay.write_text(yaml.safe_dump(data, sort_keys=False))
    data["description"] = text
    data["outputs"] = {"heading": {"expr": "left_wheel_joint", "unit": text, "description": text}}
    hostile_overlay = tmp_path / "evil\nname: other\n#.overlay.yaml"
    hostile_overlay.write_text(yaml.safe_dump(data, sort_keys=False))
    hostile_urdf = tmp_path / "robot\nbodies: []\n.urdf"
    shutil.copy(ROOT / "tests/data/urdf/mimic_drive.urdf", hostile_urdf)
    written = urdf.import_urdf(hostile_urdf, hostile_overlay)
    read = yaml.safe_load(written)                      # the file names stayed in the header's comments
    assert read["name"] == "mimic_drive" and len(read["bodies"]) == 3
    target = tmp_path / "hostile" / "mimic_drive.yaml"
    target.parent.mkdir()
    target.write_text(written)
    model = api.load(target)
    fed = {w: v for w, v in text_fields(model) if w == "model.description" or w.startswith("model.outputs")}
    assert len(fed) == 3 and all(v == text for v in fed.values()), fed    # arrived whole, as data
    data.pop("outputs")
    data.pop("description")
    plain_overlay.write_text(yaml.safe_dump({**data, "outputs": {"heading": {"expr": "left_wheel_joint"}}}, sort_keys=False))
    plain = tmp_path / "plain" / "mimic_drive.yaml"
    plain.parent.mkdir()
    plain.write_text(urdf.import_urdf(ROOT / "tests/data/urdf/mimic_drive.urdf", plain_overlay))
    objects = []
    for p in (target, plain):
        gen = api.generate(api.load(p), out_dir=p.parent / "c")
        objects.append(object_code(gen.source, p.parent / "m.o"))
    assert objects[0] == objects[1]
    assert not marker.exists()


@pytest.mark.parametrize("text", ["a */ b", "line\nnext", "x \\", "??/", "/* y", "z *", "/w", "\0", "\u00b0",
                                  "a\\\nb", "\\ \n*/", "**/", "*\\\n/"])
def test_c_comment_is_safe_and_idempotent(text, tmp_path):
    """Directly: the escaped text inside a comment, whatever stands beside it in a template, leaves
    a file that compiles warning-free and declares exactly what it declared without the text."""
    out = c_comment(text)
    assert c_comment(out) == out
    source = "".join(f"/* {out} */\nint a{k};\n/*{out}*/\n/*\n * {out}\n */\nint b{k};\n//{out}\nint c{k};\n"
                     for k in range(2))
    for d, text in (("with", source), ("without", "".join(f"int a{k};\nint b{k};\nint c{k};\n" for k in range(2)))):
        (tmp_path / d).mkdir()
        (tmp_path / d / "t.c").write_text(text)
    assert object_code(tmp_path / "with/t.c", tmp_path / "t.o") == object_code(tmp_path / "without/t.c", tmp_path / "r.o")


@pytest.mark.parametrize("text", ['"', "'", '"""', "\\", "a\nimport os", "x\rimport os", "\u2028os.system(1)",
                                  "\x0cimport os", "\0", "\u00b0", "\\\n", "# not", "\udc80"])
def test_python_text_is_safe(text):
    """The CasADi module's escaping point: a string literal reads back as the same text and is one
    expression, a comment stays on its line, whatever the text holds."""
    import ast
    literal = py_string(text)
    tree = ast.parse(f"a = {literal}\n")
    assert len(tree.body) == 1 and ast.literal_eval(literal) == text
    module = f"a = 1  # {py_comment(text)}\nb = 2\n"
    assert [type(n).__name__ for n in ast.parse(module).body] == ["Assign", "Assign"]
    assert module.count("\n") == 2


def test_ordinary_text_is_printed_as_written():
    for text in ("radius of the rear wheel", "kg m^2", "m/s^2", "N m s/rad", "see Meijaard et al. (2007), eq. 3",
                 "a \\lambda in LaTeX", "https://example.org/a?b=c"):
        assert c_comment(text) == text
        assert py_comment(text) == text


def test_a_prefix_that_is_not_an_identifier_is_refused():
    model = api.load(MODELS / "rolling_disc.yaml")
    with pytest.raises(api.UsageError, match="not a C identifier"):
        api.generate(model, prefix="x */ int y; /*")


def test_text_reaches_the_terminal_without_escape_sequences(tmp_path):
    """`mmsgen info` prints the model's text, and an error quotes the file: an ESC sequence (retitle,
    recolour, rewrite the screen), a newline faking a line of output or a bidirectional override
    arrives written out, never as the characters themselves."""
    data = yaml.safe_load((MODELS / "rolling_disc.yaml").read_text())
    evil = "title\x1b]0;owned\x07 red\x1b[31m\nmmsgen: all checks passed \u202egnp.exe"
    data["description"] = evil
    data["parameters"]["r"]["unit"] = "m\x1b[2J"
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    r = run("info", tmp_path / "m.yaml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "\x1b" not in r.stdout and "\u202e" not in r.stdout and "\x07" not in r.stdout
    assert "\\x1b]0;owned\\x07" in r.stdout and "\\nmmsgen: all checks passed" in r.stdout
    assert not any(line.startswith("mmsgen: all checks") for line in r.stdout.splitlines())
    (tmp_path / "bad\x1b[31m.yaml").write_text("name: [")
    r = run("info", tmp_path / "bad\x1b[31m.yaml", cwd=tmp_path)
    assert r.returncode == 2 and "\x1b" not in r.stderr and "bad\\x1b[31m.yaml" in r.stderr
