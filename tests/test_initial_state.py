"""The C API's consistent initial state and attitude helpers, checked against computations the C
does not share: the state built in Python from :mod:`mmsgen.core.rotations` and brought onto the
contacts by a damped Gauss-Newton (``_initial_state_damped``), the model's own residuals, and the
named outputs yaw, roll and pitch that the derivation emits symbolically."""
from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from mmsgen import api
from mmsgen.codegen.emit import c_identifier_upper
from mmsgen.core.interface import STATUS
from mmsgen.core.rotations import axis_rot, frame_rotation, quat_to_R, rotation_to_quat
from mmsgen.runtime import initial

from .conftest import MODELS, compiled

STEMS = sorted(p.stem for p in MODELS.glob("*.yaml"))
CDIR = Path(__file__).parent / "c"
HOST = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2"]


def start_values(cm) -> dict:
    values = {"roll": 0.05, "yaw": 0.3, "x": 1.0, "y": -0.5}
    values.update({nm: 0.7 for nm in cm.meta["independent"]})
    return values


@pytest.mark.parametrize("stem", STEMS)
def test_the_c_solve_agrees_with_an_independent_one(stem):
    cm = compiled(stem)
    p = cm.parameters()
    values = start_values(cm)
    x = cm.initial_state(values, p)                 # the C's <prefix>_initial_state
    independent = initial.damped_initial_state(cm, values, p)
    assert np.abs(x - independent).max() < 1e-12
    hol, vel = cm.residuals(x, p)
    assert np.abs(hol).max(initial=0) < 1e-12 and np.abs(vel).max(initial=0) < 1e-12
    for nm in cm.meta["independent"]:
        assert x[cm.states.index(nm)] == values[nm]
    y = dict(zip(cm.outputs, cm.named_outputs(x, p)))
    assert abs(y["yaw"] - 0.3) < 1e-12
    # the position given is where the reference body is, along the ground's forward and left axes
    fwd = np.array(cm.meta["ground_forward"])
    left = np.cross(cm.meta["ground_up"], fwd)
    pos = x[4:7]
    assert abs(pos @ fwd - 1.0) < 1e-12 and abs(pos @ left + 0.5) < 1e-12


def python_quat(cm, yaw, roll, pitch):
    """The attitude's quaternion built from rotation matrices (mmsgen.core.rotations), not quaternions."""
    up = np.array(cm.meta["ground_up"])
    fwd = np.array(cm.meta["ground_forward"])
    left = np.cross(up, fwd)
    R = axis_rot(-up, yaw) @ axis_rot(fwd, roll) @ axis_rot(-left, pitch)
    return rotation_to_quat(R @ frame_rotation(cm.model.reference, cm.model.ground))


@pytest.mark.parametrize("stem", ["bicycle_benchmark", "rolling_disc", "two_wheeled_robot"])
def test_attitude_helpers_against_rotation_matrices(stem):
    cm = compiled(stem)
    rng = np.random.default_rng(7)
    for _ in range(200):
        att = np.array([rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi)])
        q = np.zeros(4)
        assert getattr(cm.lib, f"{cm.prefix}_quat_from_attitude")(cm._ptr(cm._real(att)), cm._ptr(q)) == 0
        assert q[0] >= 0
        ref = python_quat(cm, *att)
        assert np.abs(q - ref).max() < 1e-14 or np.abs(quat_to_R(q) - quat_to_R(ref)).max() < 1e-14
        back = np.zeros(3)
        assert getattr(cm.lib, f"{cm.prefix}_attitude_from_quat")(cm._ptr(cm._real(1.5 * q)), cm._ptr(back)) == 0
        assert np.abs(back - att).max() < 1e-11


def test_attitude_helpers_refuse_what_they_cannot_convert(bike):
    """A zero, far-from-unit or NaN quaternion, or an angle that is not finite: an error status and
    the output untouched, never a NaN with OK."""
    to_att = getattr(bike.lib, f"{bike.prefix}_attitude_from_quat")
    to_quat = getattr(bike.lib, f"{bike.prefix}_quat_from_attitude")
    for q in ([0, 0, 0, 0], [3, 0, 0, 0], [np.nan, 0, 0, 0], [1, np.inf, 0, 0]):
        out = np.full(3, 7.0)
        assert to_att(bike._ptr(bike._real(np.array(q, float))), bike._ptr(out)) == STATUS["MMS_ERR_STATE"]
        assert (out == 7.0).all()
    for att in ([np.nan, 0, 0], [0, np.inf, 0]):
        out = np.full(4, 7.0)
        assert to_quat(bike._ptr(bike._real(np.array(att, float))), bike._ptr(out)) == STATUS["MMS_ERR_ARGUMENT"]
        assert (out == 7.0).all()


def test_attitude_from_quat_is_the_named_outputs(bike):
    """The hand-written inverse in the template against the symbolic outputs yaw, roll, pitch."""
    p = bike.parameters()
    x = bike.initial_state({"roll": -0.2, "yaw": 2.0, "r1": 0.4, "V0y": 3.0})
    y = dict(zip(bike.outputs, bike.named_outputs(x, p)))
    back = np.zeros(3)
    assert getattr(bike.lib, f"{bike.prefix}_attitude_from_quat")(bike._ptr(bike._real(x[:4])), bike._ptr(back)) == 0
    assert np.abs(back - [y["yaw"], y["roll"], y["pitch"]]).max() < 1e-12


def test_the_c_api_from_a_c_program(tmp_path, bike):
    """An embedding program: prepare, initial_defaults, set two values by their macros' indices,
    initial_state; the state equals the Python API's, and a NaN among the values is refused."""
    gen = api.generate(bike.model)
    exe = tmp_path / "init"
    cmd = ["cc", *HOST, f"-DMODEL={gen.prefix}", f"-DPFX={c_identifier_upper(gen.prefix)}", f"-I{gen.directory}",
           str(CDIR / "initial_state.c"), str(gen.source), "-lm", "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr, res.stderr
    names = [e[0] for e in bike.meta["initial"]]
    header = gen.header.read_text()
    for nm in names:                          # the header's macros are the order of meta["initial"]
        assert f"#define BICYCLE_BENCHMARK_INIT_{c_identifier_upper(nm)} {names.index(nm)}\n" in header
    args = [str(names.index("V0y")), "4.6", str(names.index("roll")), "0.1", str(names.index("r1")), "-0.2"]
    out = subprocess.run([str(exe), *args], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "0"
    x = np.array([float(v) for v in out[1:1 + bike.nx]])
    assert np.abs(x - bike.initial_state({"V0y": 4.6, "roll": 0.1, "r1": -0.2})).max() == 0
    y = dict(zip(bike.outputs, bike.named_outputs(x, bike.parameters())))
    att = [float(v) for v in out[1 + bike.nx:]]
    assert np.abs(np.array(att) - [y["yaw"], y["roll"], y["pitch"]]).max() < 1e-12
    bad = subprocess.run([str(exe), str(names.index("roll")), "nan"], capture_output=True, text=True, check=True)
    assert bad.stdout.split() == [str(STATUS["MMS_ERR_ARGUMENT"])]
