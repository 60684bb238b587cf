"""The command line end to end: generate, info, simulate (CSV columns, consistent initial state)."""
from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np

from mmsgen.reference import quat_to_R

from .conftest import MODELS, ROOT

BIKE = MODELS / "bicycle_benchmark.yaml"


def mmsgen(*args):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return res.stdout, res.stderr


def test_generate_writes_header_and_source(tmp_path):
    _, err = mmsgen("generate", BIKE, "-o", tmp_path / "c")
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["bicycle_benchmark.c", "bicycle_benchmark.h"]
    assert "rhs" in err
    _, err = mmsgen("generate", BIKE, "-o", tmp_path / "q", "-q", "--prefix", "bike")
    assert err == "" and (tmp_path / "q" / "bike.h").exists()
    assert "int bike_rhs(" in (tmp_path / "q" / "bike.h").read_text()


def test_info_reports_structure():
    out, _ = mmsgen("info", BIKE)
    for text in ("B0 frame", "B1 fork: revolute joint 'r1'", "front: disc_wheel on front_wheel",
                 "constraints: 6 rows, rank 6", "degrees of freedom: 9 velocities - 6 constraints = 3",
                 "independent velocities (declared): V0y, Omega0y, r1dot", "10 V0y", "lambda"):
        assert text in out, text


def test_simulate_csv(tmp_path):
    out = tmp_path / "run.csv"
    mmsgen("simulate", BIKE, "--t-end", "0.5", "--dt", "0.005", "--stepper", "abm", "-i", "V0y=4.6", "-i", "Omega0y=0.5",
           "-i", "roll=0.05", "-i", "yaw=0.3", "-i", "x=2", "-i", "y=-1", "-p", "mB=80", "-o", out, "-q")
    with open(out) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    assert len(data) == 101
    for col in ("t", "quat_w", "quat_x", "quat_y", "quat_z", "pos_x", "pos_y", "pos_z", "r1", "r2", "r3", "V0y",
                "Omega0y", "r1dot", "energy", "height_front", "height_rear", "cv_front_x", "lambda1", "lambda6",
                "psi2", "psi3", "yaw", "roll", "pitch", "steer", "x", "y"):
        assert col in header, col
    c = {name: data[:, k] for k, name in enumerate(header)}
    assert abs(c["roll"][0] - 0.05) < 1e-12 and abs(c["yaw"][0] - 0.3) < 1e-12
    assert abs(c["x"][0] - 2) < 1e-12 and abs(c["y"][0] + 1) < 1e-12
    assert abs(c["V0y"][0] - 4.6) < 1e-12 and np.max(np.abs(c["height_front"])) < 1e-10
    assert np.allclose(c["steer"], -c["r1"])


def test_meijaard_sign_conventions(bike):
    """Roll > 0 leans right, yaw > 0 turns right (Meijaard 2007), seen in the ground frame of the
    paper (s_e up, n_e forward, a_e left)."""
    x = bike.initial_state({"roll": 0.2})
    R = quat_to_R(x[:4])
    up_of_frame = R[:, 0]            # s0 in ground axes
    assert up_of_frame[2] < -0.19    # tilted towards -a_e, the rider's right
    x = bike.initial_state({"yaw": 0.2})
    forward = quat_to_R(x[:4])[:, 1]
    assert forward[2] < -0.19        # heading towards the right
    y = bike.named_outputs(x, bike.parameters())
    assert abs(y[bike.outputs.index("yaw")] - 0.2) < 1e-12
