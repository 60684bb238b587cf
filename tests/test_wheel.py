"""The wheel is a complete product: built from pyproject.toml, installed (not editable) in a fresh
virtual environment and run from another working directory, it generates every shipped model byte
for byte as generated/ has it. The dependencies come from the project's own environment through a .pth
file, so the test needs no network; the package itself comes from the wheel alone."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STEMS = sorted(p.stem for p in (ROOT / "models").glob("*.yaml"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    src = out / "src"                      # build from a copy: the build leaves nothing in the checkout
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".venv", ".git", "out", "build", "*.egg-info",
                                                             "__pycache__", ".pytest_cache", ".mmsgen-cache",
                                                             "node_modules"))
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                          str(src), "-w", str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    (whl,) = out.glob("mmsgen-*.whl")
    return whl


def test_wheel_ships_the_templates(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    templates = sorted(p.relative_to(ROOT / "templates").as_posix() for p in (ROOT / "templates").rglob("*.j2"))
    assert "runtime/steppers.c.j2" in templates and "kernels/functions.c.j2" in templates
    for template in templates:
        assert f"mmsgen/templates/{template}" in names
    assert not [n for n in names if n.startswith(("tests/", "bench/", "models/", "tools/"))]
    # the development tools are not installed (they live in tools/)
    assert not {"mmsgen/misra.py", "mmsgen/firmware.py", "mmsgen/manual.py"} & set(names)
    # the 3D viewer's bundle (make view) and three.js's licence travel with it
    assert "mmsgen/viewer.js" in names and "mmsgen/three.LICENSE.txt" in names


@pytest.mark.slow
def test_installed_wheel_generates_every_shipped_model(wheel, tmp_path):
    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    # the dependencies (sympy, numpy, ...) from this environment; mmsgen itself only from the wheel
    (Path(site) / "_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    res = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
                          "--no-index", str(wheel)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    for stem in STEMS:
        shutil.copy(ROOT / "models" / f"{stem}.yaml", work / f"{stem}.yaml")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MMSGEN_TEMPLATES")}
    env["MMSGEN_CACHE"] = str(tmp_path / "cache")
    where = subprocess.run([str(python), "-c", "import mmsgen, mmsgen.codegen.emit as e; print(mmsgen.__file__);"
                            " print(e.TEMPLATES)"], capture_output=True, text=True, cwd=work, env=env, check=True)
    package_file, templates = where.stdout.split()
    assert Path(package_file).is_relative_to(site) and Path(templates).is_relative_to(site), where.stdout
    for stem in STEMS:          # every shipped model, byte for byte (issue 34: judged on all of generated/)
        res = subprocess.run([str(python), "-m", "mmsgen.cli", "generate", f"{stem}.yaml", "-o", f"out/{stem}", "-q"],
                             capture_output=True, text=True, cwd=work, env=env)
        assert res.returncode == 0, res.stderr
        for ext in ("h", "c"):
            assert (work / "out" / stem / f"{stem}.{ext}").read_bytes() == \
                (ROOT / "generated" / stem / f"{stem}.{ext}").read_bytes(), f"{stem}.{ext}"
