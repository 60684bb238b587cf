"""Firmware-grade C: Cortex-M4F builds in both precisions, libm-only objects, the example control
loop on the host and the target, float against double, sanitised runs through singular states,
several models in one program, and `mmsgen check` for CI diffs."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mmsgen import api
from tools import firmware
from mmsgen.codegen.emit import c_identifier_upper
from mmsgen.analysis.reference import quat_mul

from .conftest import MODELS, ROOT

STEMS = sorted(p.stem for p in MODELS.glob("*.yaml"))
HOST = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-fno-tree-loop-distribute-patterns"]
CDIR = Path(__file__).parent / "c"
# debug information for the sanitised builds; gcc notes (on stderr, which these builds keep empty)
# that the largest models' functions exceed its variable-tracking limit before retrying without it
DEBUG = ["-g", "-fno-var-tracking-assignments"]


def need_toolchain():
    if firmware.toolchain() is None:
        if os.environ.get("MMSGEN_SKIP_CROSS"):
            pytest.skip("MMSGEN_SKIP_CROSS is set and arm-none-eabi-gcc is missing")
        pytest.fail("arm-none-eabi-gcc is missing: `make test` installs it (make toolchain)")


def gen(stem, tmp, prefix, real="double"):
    model = api.load(MODELS / f"{stem}.yaml")
    return api.generate(model, out_dir=tmp, prefix=prefix, real=real)


@pytest.mark.parametrize("stem", STEMS)
@pytest.mark.parametrize("real", ["float", "double"])
def test_cortex_m4f_build(stem, real, tmp_path):
    need_toolchain()
    g = gen(stem, tmp_path, stem, real)
    rep = firmware.cross_build(g.source, real, tmp_path)
    assert rep["not_allowed"] == []
    assert rep["data"] == 0 and rep["bss"] == 0          # no global or static mutable state
    if real == "float":
        assert all(u.endswith("f") for u in rep["undefined"]), rep["undefined"]
    worst = max(s["worst"] for s in rep["stack"].values())
    assert worst < stack_budget(g.meta["sizes"], real), (stack_budget(g.meta["sizes"], real), rep["stack"])


def stack_budget(sizes, real) -> int:
    """The documented bound on any entry point's stack (docs/firmware.md), in bytes: the
    error-controlled stepper's stages and the constrained solve's matrices, in reals."""
    nvel, nd = sizes["NQ"] - 1, sizes["ND"]
    reals = 40 * sizes["NX"] + nvel * nvel + nvel * nd + nd * nd + 256
    return reals * (4 if real == "float" else 8)


@pytest.mark.parametrize("real", ["float", "double"])
def test_host_object_needs_only_libm(real, tmp_path):
    g = gen("bicycle_benchmark", tmp_path, "bike", real)
    obj = tmp_path / "bike.o"
    extra = ["-Wdouble-promotion"] if real == "float" else []
    res = subprocess.run(["cc", *HOST, *extra, "-c", str(g.source), "-o", str(obj)], capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr, res.stderr
    undefined = {l.split()[-1] for l in subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True).stdout.splitlines()}
    assert undefined <= firmware.LIBM, undefined - firmware.LIBM


def test_example_firmware_loop(tmp_path):
    need_toolchain()
    build = tmp_path / "fw"
    mm = str(Path(sys.executable).with_name("mmsgen"))
    res = subprocess.run(["make", "-C", str(ROOT / "examples" / "firmware"), f"MMSGEN={mm}", f"BUILD={build}", "run", "arm"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "max |roll| over the last second" in res.stdout
    assert (build / "loop.elf").exists()
    # without the controller the same bicycle at 3 m/s falls over: the controller does the work
    res = subprocess.run(["make", "-C", str(ROOT / "examples" / "firmware"), f"MMSGEN={mm}", f"BUILD={build}",
                          str(build / "loop_open")], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert subprocess.run([str(build / "loop_open")], capture_output=True).returncode != 0


def test_example_gains_are_current():
    sys.path.insert(0, str(ROOT / "examples" / "firmware"))
    try:
        import design
    finally:
        sys.path.pop(0)
    K, _, closed = design.gains()
    text = (ROOT / "examples" / "firmware" / "gains.h").read_text()
    committed = [float(re.search(rf"#define {n} ([-0-9.e]+)f", text).group(1))
                 for n in ("K_ROLL", "K_STEER", "K_ROLL_RATE", "K_STEER_RATE")]
    assert np.allclose(committed, K, rtol=1e-6), "gains.h is stale: run examples/firmware/design.py"
    assert np.all(closed.real < 0)


def harness_names(prefix):
    """tests/c/model.h's macros naming the generated model a harness is compiled against."""
    return [f"-DMODEL={prefix}", f"-DPFX={c_identifier_upper(prefix)}"]


def build_c(tmp_path, source, gens, out, extra=()):
    cmd = ["cc", *HOST, *extra, *(f"-I{g.directory}" for g in gens), str(source), *(str(g.source) for g in gens),
           "-lm", "-o", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr, res.stderr
    return out


FLOAT_BOUNDS = {"roll": 2e-6, "steer": 2e-6, "V0y": 2e-5, "height": 2e-6}   # 10x what was measured (README)


def test_float_against_double_and_three_models_in_one_program(tmp_path, bike):
    gens = [gen("bicycle_benchmark", tmp_path / "f", "bikef", "float"),
            gen("bicycle_benchmark", tmp_path / "d", "biked", "double"),
            gen("bicycle_paper", tmp_path / "p", "bikep", "double")]
    exe = build_c(tmp_path, CDIR / "float_vs_double.c", gens, tmp_path / "fvd")
    x0 = bike.initial_state({"V0y": 4.6, "Omega0y": 0.5})
    res = subprocess.run([str(exe), *map(repr, map(float, x0))], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    droll, dsteer, dspeed, hmax = map(float, res.stdout.split())
    assert droll < FLOAT_BOUNDS["roll"] and dsteer < FLOAT_BOUNDS["steer"] and dspeed < FLOAT_BOUNDS["V0y"]
    assert hmax < FLOAT_BOUNDS["height"]
    print(f"float vs double over 5 s: roll {droll:.2e} rad, steer {dsteer:.2e} rad, V0y {dspeed:.2e} m/s; "
          f"float heights {hmax:.2e} m")


def probes(cm):
    """States near or at the singularities: rolled or pitched onto a side (a wheel lying flat, a
    blade standing up), steer at +-90 degrees and at the singular partition, NaN, absurd speeds, a
    zero quaternion."""
    out = []
    base = cm.initial_state(moving(cm))
    fwd = np.array([float(c) for c in cm.model.ground.forward])
    up = np.array([float(c) for c in cm.model.ground.up])
    for axis in (fwd, np.cross(up, fwd)):
        for angle in (np.pi / 2, -np.pi / 2, 1.5, 1.57):
            x = base.copy()      # the upright attitude turned about a ground axis
            x[:4] = quat_mul(np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis]), base[:4])
            out.append(x)
    if "r1" in cm.meta["coordinates"]:
        for r1 in (np.pi / 2, -np.pi / 2, 1.6017, 1.60171, 3.0):
            x = base.copy()
            x[cm.states.index("r1")] = r1
            out.append(x)
    for index, value in ((-1, np.nan), (-2, 1e300), (slice(0, 4), 0.0), (4, np.inf)):
        x = base.copy()
        x[index] = value
        out.append(x)
    return out


AT_REST = {"bicycle_rider_arms"}      # unstable at every speed (mmsgen eig): runs from its equilibrium


def moving(cm):
    """Initial values that set the model moving: the speed, or the first independent velocities.
    4.4 m/s forward is self-stable for every shipped bicycle but the rider with arms (benchmark
    4.29-6.02, paper 4.30-6.04, toroidal tyres 3.94-4.56, leaning rider 3.94-5.37, suspended fork
    4.20-5.91), so 1e5 steps stay upright; that one stays at its equilibrium at rest."""
    speed = cm.meta["speed"]
    if cm.model.name in AT_REST:
        return {}
    if speed:
        value = 4.4 / cm.speed_scale(cm.parameters())     # forward, whatever the speed velocity's sign
        extra = {"Omega0y": 0.5} if "Omega0y" in cm.meta["independent"] and speed != "Omega0y" else {}
        return {speed: value} | extra
    return {v: 1.0 for v in cm.meta["independent"][:2]}


@pytest.mark.parametrize("stem", STEMS)
def test_sanitised_runs(stem, tmp_path):
    g = gen(stem, tmp_path, stem)      # the files users get: the derivation the cache already holds
    n_steps = 10000 if stem in AT_REST else 100000      # its upright equilibrium holds ~15 s, then it falls
    exe = build_c(tmp_path, CDIR / "sanitize.c", [g], tmp_path / "san",
                  [*harness_names(stem), *DEBUG, f"-DSTEPS={n_steps}", "-fsanitize=address,undefined",
                   "-fno-sanitize-recover=all"])
    model = api.load(MODELS / f"{stem}.yaml")
    cm = api.compile(api.generate(model), model)
    x0 = cm.initial_state(moving(cm))
    stdin = "\n".join(" ".join(repr(float(v)) for v in x) for x in probes(cm)) + "\n"
    res = subprocess.run([str(exe), *map(repr, map(float, x0))], input=stdin, capture_output=True, text=True,
                         env=dict(os.environ, ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="halt_on_error=1"))
    assert res.returncode == 0, res.stdout + res.stderr
    assert "runtime error" not in res.stderr and "AddressSanitizer" not in res.stderr
    steps, n, errors, *hist = map(int, res.stdout.split())
    assert steps == n_steps and n == len(probes(cm))
    assert errors >= 4          # lying flat (2), a NaN velocity, a zero quaternion (an absurd speed may stay finite)
    assert hist[3] >= 2 and hist[4] >= 1 and hist[6] >= 1   # contact, non-finite, invalid state


def test_mmsgen_check_reports_a_hand_edit(tmp_path):
    target = tmp_path / "gen"
    shutil.copytree(ROOT / "generated" / "bicycle_benchmark", target)
    mm = [sys.executable, "-m", "mmsgen.cli", "check", str(MODELS / "bicycle_benchmark.yaml"), str(target)]
    assert subprocess.run(mm, capture_output=True, cwd=ROOT).returncode == 0
    c = target / "bicycle_benchmark.c"
    c.write_text(c.read_text().replace("p[BICYCLE_BENCHMARK_P_W] = 1.02;", "p[BICYCLE_BENCHMARK_P_W] = 1.03;"))
    res = subprocess.run(mm, capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 1
    assert "-    p[BICYCLE_BENCHMARK_P_W] = 1.03;" in res.stdout and "+    p[BICYCLE_BENCHMARK_P_W] = 1.02;" in res.stdout
    assert "stale" in res.stderr
    # the hand-edited file is not replaced without --force (it is not what mmsgen wrote there)
    regen = [sys.executable, "-m", "mmsgen.cli", "generate", str(MODELS / "bicycle_benchmark.yaml"), "-o", str(target), "-q"]
    refused = subprocess.run(regen, capture_output=True, text=True, cwd=ROOT)
    assert refused.returncode == 2 and "changed since mmsgen wrote it" in refused.stderr
    subprocess.run(regen + ["--force"], check=True, cwd=ROOT)
    assert subprocess.run(mm, capture_output=True, cwd=ROOT).returncode == 0
    bad = subprocess.run([sys.executable, "-m", "mmsgen.cli", "check", str(tmp_path / "nope.yaml"), str(target)],
                         capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("stem", STEMS)
def test_c_contract(stem, real, tmp_path):
    """Under ASan and UBSan, for every function of every shipped model in both real types: a call
    that fails (a NaN, a zero or huge quaternion, a wheel lying flat, nu at the singular steer) returns an
    error status and leaves its outputs as they were; prepare refuses a NaN parameter; a failed
    predictor-corrector step leaves its history, so the next good step is bit for bit an
    undisturbed run's; integrate refuses stepper 7, a negative step count and a NaN step."""
    g = gen(stem, tmp_path, stem, real)     # as users get them: the derivations the cache holds
    exe = build_c(tmp_path, CDIR / "contract.c", [g], tmp_path / "con",
                  [*harness_names(stem), *DEBUG, "-fsanitize=address,undefined", "-fno-sanitize-recover=all"])
    model = api.load(MODELS / f"{stem}.yaml")
    cm = api.compile(api.generate(model), model)
    x0 = cm.initial_state(moving(cm))
    bad = probes(cm)
    big = x0.copy()
    big[:4] *= 3.0                                   # |q|^2 = 9: not a rotation
    bad.append(big)
    stdin = "\n".join(" ".join(repr(float(v)) for v in x) for x in bad) + "\n"
    res = subprocess.run([str(exe), *map(repr, map(float, x0))], input=stdin, capture_output=True, text=True,
                         env=dict(os.environ, ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="halt_on_error=1"))
    assert res.returncode == 0, res.stdout + res.stderr
    n, checked = map(int, res.stdout.split())
    # most probes fail most functions (the singular partition's steer no longer fails rhs or the
    # steppers: the mechanics is regular there, only complete refuses)
    assert n == len(bad) and checked >= 4 * len(bad), res.stdout
