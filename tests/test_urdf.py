"""`mmsgen import-urdf`: robots described by others, in URDF, made into mmsgen models and checked
against what no one here wrote: Meijaard's eigenvalues for a URDF of the benchmark bicycle, energy,
the constraints and the independent numeric reference for Clearpath's Husky as pybullet ships it
(tests/data/urdf/README.md: sources and licences)."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("yourdfpy")

from mmsgen import api  # noqa: E402
from mmsgen.analysis import linear  # noqa: E402
from mmsgen.urdf import import_urdf  # noqa: E402

from .agreement import assert_agrees_with_reference  # noqa: E402
from .conftest import DATA, ROOT  # noqa: E402

URDF = DATA / "urdf"


def mmsgen(*args):
    return subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT)


def imported(tmp_path_factory, stem):
    out = tmp_path_factory.mktemp("urdf") / f"{stem}.yaml"
    r = mmsgen("import-urdf", URDF / f"{stem}.urdf", "--overlay", URDF / f"{stem}.overlay.yaml", "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    model = api.load(out)
    return model, api.compile(api.generate(model), model)


@pytest.fixture(scope="module")
def bicycle(tmp_path_factory):
    return imported(tmp_path_factory, "benchmark_bicycle")


@pytest.fixture(scope="module")
def husky(tmp_path_factory):
    return imported(tmp_path_factory, "husky")


def test_a_urdf_of_the_benchmark_bicycle_reproduces_meijaards_eigenvalues(bicycle, meijaard):
    _, cm = bicycle
    for row in meijaard["eigenvalue_table"]:
        ev = linear.eigenvalues(cm, row["v"])
        ev = np.sort_complex(ev[np.abs(ev) > 1e-8])
        pub = np.sort_complex(np.array([complex(a, b) for a, b in row["eigenvalues_published"]]))
        assert len(ev) == len(pub) == 4, row["v"]
        assert np.max(np.abs(ev - pub)) <= 1e-10, row["v"]


def test_husky_conserves_energy_holds_its_contacts_and_runs_straight(husky):
    model, cm = husky
    assert len(model.bodies) == 5          # base_footprint with base_link and the plates merged by the loader, 4 wheels
    x0 = cm.initial_state({"V0x": 1.5, "yaw": 0.3})
    run = cm.simulate(x0, 10.0, 0.01)
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for h in cm.meta["holonomic"] + cm.meta["velocity_rows"]:
        assert np.max(np.abs(run[h])) < 1e-10, h
    # a robot on two fixed axles rolling without slip goes straight at constant speed along its yaw
    # (yaw turns about the down axis, positive to the right: a heading of -0.3 rad from x towards y)
    dx, dy = run["pos_x"][-1] - run["pos_x"][0], run["pos_y"][-1] - run["pos_y"][0]
    assert np.hypot(dx, dy) == pytest.approx(15.0, rel=1e-9)
    assert np.arctan2(dy, dx) == pytest.approx(-0.3, abs=1e-9)


def test_husky_agrees_with_the_numeric_reference(husky):
    _, cm = husky
    rng = np.random.default_rng(7)
    states = []
    for _ in range(5):
        x = cm.initial_state({"V0x": float(rng.uniform(-2, 2)), "yaw": float(rng.uniform(-3, 3)),
                              "x": float(rng.uniform(-5, 5)), "y": float(rng.uniform(-5, 5))})
        states.append((x, rng.uniform(-2, 2, cm.nin)))
    # four wheels on two axles: redundant rows, so the generalised constraint force is compared
    assert_agrees_with_reference(cm, states, multipliers=None, forces=1e-9)


def test_the_imported_model_is_the_same_text_on_every_run():
    a = import_urdf(URDF / "husky.urdf", URDF / "husky.overlay.yaml")
    assert a == import_urdf(URDF / "husky.urdf", URDF / "husky.overlay.yaml")


BAD = {
    "xacro": (None, "husky.urdf:97: joint 'imu_joint'.origin", "unexpanded xacro"),
    "floating": ('<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>',
                 "joint 'j'.type", "cannot be imported"),
    "loop": ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>'
             '<joint name="k" type="revolute"><parent link="a"/><child link="b"/></joint>',
             "joint 'k'", "closed kinematic loop"),
    "massless": ('<joint name="i" type="continuous"><parent link="a"/><child link="b"/></joint>'
                 '<joint name="j" type="continuous"><parent link="a"/><child link="c"/></joint>',
                 "link 'c'.inertial", "needs a mass"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_urdf_problems_are_one_located_line_and_exit_2(tmp_path, case):
    extra, where, what = BAD[case]
    overlay = tmp_path / "o.yaml"
    if extra is None:
        urdf = URDF / "husky.urdf"
        overlay.write_text("contacts:\n  - {name: w, link: front_left_wheel_link, type: disc_wheel, radius: 0.2}\n")
    else:
        urdf = tmp_path / "r.urdf"
        inertial = '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>'
        urdf.write_text(f'<?xml version="1.0"?>\n<robot name="r">\n<link name="a">{inertial}</link>\n'
                        f'<link name="b">{inertial}</link>\n<link name="c"/>\n{extra}\n</robot>\n')
        overlay.write_text("contacts:\n  - {name: w, link: b, type: disc_wheel, radius: 0.2}\n")
    r = mmsgen("import-urdf", urdf, "--overlay", overlay, "-o", tmp_path / "m.yaml")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and where in lines[0] and what in lines[0], r.stderr
    assert not (tmp_path / "m.yaml").exists()


def test_an_overlay_naming_an_unknown_link_is_located_in_the_overlay(tmp_path):
    overlay = tmp_path / "o.yaml"
    overlay.write_text("drop: [imu_link]\ncontacts:\n  - {name: w, link: nowhere, type: disc_wheel, radius: 0.2}\n")
    r = mmsgen("import-urdf", URDF / "husky.urdf", "--overlay", overlay, "-o", tmp_path / "m.yaml")
    assert r.returncode == 2 and "o.yaml:3" in r.stderr and "no link 'nowhere'" in r.stderr, r.stderr
