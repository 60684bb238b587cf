"""The command line end to end: generate, info, simulate (CSV columns, consistent initial state)."""
from __future__ import annotations

import csv
import re
import subprocess
import sys

import numpy as np

from mmsgen.analysis.reference import quat_to_R

from .conftest import MODELS, ROOT

BIKE = MODELS / "bicycle_benchmark.yaml"


def mmsgen(*args):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return res.stdout, res.stderr


def test_generate_writes_header_and_source(tmp_path):
    _, err = mmsgen("generate", BIKE, "-o", tmp_path / "c")
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == [".mmsgen-manifest.json", "bicycle_benchmark.c",
                                                                  "bicycle_benchmark.h"]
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
    mmsgen("simulate", BIKE, "--duration", "0.5", "--dt", "0.005", "--stepper", "abm", "-i", "V0y=4.6", "-i", "Omega0y=0.5",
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


def _mmsgen(*args):
    import subprocess
    import sys
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT)
    return res.returncode, res.stdout, res.stderr


def test_a_run_ends_at_t_end_or_is_refused(tmp_path):
    """--t-end 1 --dt 0.3 would stop at 0.9 s: refused, with a step that divides it proposed."""
    code, _, err = _mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "1", "--dt", "0.3", "-o",
                           tmp_path / "o.csv", "-q")
    assert code == 2 and "does not divide" in err and "--dt 0.25" in err and len(err.strip().splitlines()) == 1
    code, _, err = _mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "0.3", "--dt", "0.1", "-o",
                           tmp_path / "o.csv", "-q")
    assert code == 0, err                      # 0.3 / 0.1 is 2.9999999999999996 steps: divides
    code, _, err = _mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "2", "--dt", "0.0298",
                           "-o", tmp_path / "o.csv", "-q")
    assert code == 2 and "--dt 0.025" in err, err     # a round step, not 2/68 = 0.0294118 (issue 36, item 8)


def test_the_python_api_names_its_own_arguments_and_parameters():
    """The API's errors speak of its arguments, not the CLI's flags; a parameter set <prefix>_prepare
    refuses is named with the condition it breaks (issue 36, item 9)."""
    import pytest

    from mmsgen import api
    cm = api.open_model(MODELS / "bicycle_benchmark.yaml")
    p = cm.parameters()
    x = cm.initial_state({"V0y": 4.0}, p)
    with pytest.raises(api.UsageError) as exc:
        cm.simulate(x, 1.0, 0.3)
    assert "dt 0.3 does not divide t_end 1" in str(exc.value) and "--" not in str(exc.value)
    with pytest.raises(api.StatusError, match="not physical with mB = -1: mB is not positive"):
        cm.rhs(x, [0, 0, 0], cm.parameters({"mB": -1.0}))


def test_a_failed_run_keeps_its_good_steps_and_says_why(tmp_path):
    """A slow bicycle falls: the run fails, exit 3, and the CSV holds every step before the failure,
    the message naming the time, the cause and where the vehicle was."""
    out = tmp_path / "fall.csv"
    out.write_text("t,x\n0,0\n")               # a CSV of an earlier run is replaced, not left in place
    code, _, err = _mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "6", "--dt", "0.001",
                           "-i", "V0y=0.5", "-i", "Omega0y=0.05", "-o", out, "-q")
    assert code == 3 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    m = re.search(r"step from t = ([0-9.]+) s failed: .*; there roll .* rad.*; wrote the (\d+) steps before it", err)
    assert m, err
    t_fail, n = float(m[1]), int(m[2])
    rows = out.read_text().splitlines()
    assert len(rows) == n + 2                  # header, the initial state, n steps
    assert abs(float(rows[-1].split(",")[0]) - t_fail) < 1e-12


def test_the_energy_line_is_a_balance_with_the_work_of_the_torques(tmp_path):
    """With a steering torque the energy changes by the work it does: E - E0 - int tau rdot dt stays
    at the stepper's error, and the summary says it is a balance."""
    code, _, err = _mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "2", "--dt", "0.001",
                           "-i", "V0y=4.6", "-u", "tau_r1=0.2", "-o", tmp_path / "t.csv")
    assert code == 0, err
    m = re.search(r"energy balance \|E - E0 - work of torques and dampers\| ([0-9.e+-]+)", err)
    assert m and float(m[1]) < 1e-8, err
    import numpy as np
    cols = np.genfromtxt(tmp_path / "t.csv", delimiter=",", names=True)
    assert np.ptp(cols["energy"]) > 1e-3         # the torque did work: a drift alone would be meaningless


def test_initial_values_not_taken_as_given_are_named(tmp_path):
    """-i roll=10 is an attitude outside roll's range, read back as another roll; -i pitch=0.3 is
    undone by the projection on the contacts (both wheels touch the ground): each gets a warning
    naming the value used; a value taken as given gets none."""
    def warnings(*given):
        args = [a for g in given for a in ("-i", g)]
        code, _, err = _mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", "0.01", "--dt", "0.001",
                               *args, "-i", "V0y=4", "-o", tmp_path / "w.csv", "-q")
        assert code == 0, err
        return [line for line in err.splitlines() if "warning" in line]
    (roll,) = warnings("roll=10")
    assert "roll=10 is outside its range" in roll and "roll = -0.575222" in roll
    (pitch,) = warnings("pitch=0.3")
    assert "pitch=0.3 was changed by the projection" in pitch
    assert warnings("roll=0.2", "r1=0.1") == []


def test_an_angle_given_in_degrees_is_warned_of():
    """-p lambda=18 (degrees for a rad parameter) still runs, with a warning that says so, even with
    -q; a value within a turn says nothing (issue 36, item 10)."""
    code, _, err = _mmsgen("linearize", MODELS / "bicycle_benchmark.yaml", "--speed", "5", "-p", "lambda=18", "-q")
    assert code == 0 and "mmsgen: warning: -p lambda=18 rad is more than a turn: an angle in degrees?" in err, err
    assert "0.314159 rad" in err
    code, _, err = _mmsgen("linearize", MODELS / "bicycle_benchmark.yaml", "--speed", "5", "-p", "lambda=0.3", "-q")
    assert code == 0 and "warning" not in err, err


def test_a_misspelled_flag_is_offered_the_current_spelling():
    """Issue 36, item 8: --sped suggested the old --speeds beside --speed."""
    code, _, err = _mmsgen("eig", MODELS / "rolling_disc.yaml", "--sped", "1")
    assert code == 2 and "--speeds" not in err and "'--speed'" in err, err


def test_a_missing_file_gets_one_message_whatever_the_command(tmp_path):
    """Issue 36, item 8: plot said "Invalid value for 'OUT.csv'", view "cannot read file"; both now
    say the second, plot calls its argument RUN.csv as view does, and check's missing DIR the same."""
    missing = tmp_path / "nothing.csv"
    said = set()
    for args in (["plot", missing], ["view", missing, "-o", tmp_path / "v.html"]):
        code, _, err = _mmsgen(*args)
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        said.add(err.strip())
    assert said == {f"mmsgen: error: {missing}: cannot read file: No such file or directory"}
    code, _, err = _mmsgen("check", MODELS / "rolling_disc.yaml", tmp_path / "none")
    assert code == 2 and err.strip() == f"mmsgen: error: {tmp_path / 'none'}: cannot read directory: No such file or directory"
    code, out, _ = _mmsgen("plot", "--help")
    assert code == 0 and "RUN.csv" in out and "OUT.csv" not in out
