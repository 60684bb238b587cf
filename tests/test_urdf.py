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

# one worker for the whole module: its module-scoped fixtures (tens of seconds each on a
# cold cache) are made once, not once on each pytest-xdist worker (`make test` runs --dist loadgroup)
pytestmark = pytest.mark.xdist_group("urdf")

from mmsgen import api  # noqa: E402
from mmsgen.analysis import linear  # noqa: E402
from mmsgen.model.urdf import import_urdf  # noqa: E402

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


def test_an_overlay_with_a_ground_and_no_reference_imports_and_loads(tmp_path):
    """Issue 36, item 21: the ground written again as the reference frame was a YAML alias, which
    the loader refuses; the model is now plain YAML and loads."""
    overlay = tmp_path / "o.yaml"
    overlay.write_text((URDF / "husky.overlay.yaml").read_text() + "ground: {up: z, forward: x}\n")
    r = mmsgen("import-urdf", URDF / "husky.urdf", "--overlay", overlay, "-o", tmp_path / "m.yaml")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "m.yaml").read_text()
    assert "&id" not in text and "*id" not in text
    r = mmsgen("info", tmp_path / "m.yaml")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("old,new,field", [
    ("speed: V0x", "speed: V0q", "speed"),
    ("type: disc_wheel, radius: 0.05}", "type: disc_wheel, radius: -0.05}", "contacts[0].radius"),
    ("independent_velocities: [V0x, left_steering_hinge_jointdot]", "independent_velocities: [V0x]",
     "independent_velocities"),
])
def test_what_the_overlay_says_wrong_is_located_in_the_overlay(tmp_path, old, new, field):
    """Issue 36, item 21: a field the overlay gives, found wrong once the model is checked, is said at
    the overlay's line (it was said at a line of the model, which is never written)."""
    text = (URDF / "racecar.overlay.yaml").read_text()
    assert old in text
    overlay = tmp_path / "o.yaml"
    overlay.write_text(text.replace(old, new, 1))
    line = next(k for k, ln in enumerate(overlay.read_text().splitlines(), start=1) if new in ln)
    r = mmsgen("import-urdf", URDF / "racecar.urdf", "--overlay", overlay, "-o", tmp_path / "m.yaml")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stderr.startswith(f"mmsgen: {overlay}:{line}:") and f" {field}: " in r.stderr, r.stderr
    assert "nothing was written" in r.stderr and not (tmp_path / "m.yaml").exists()


# -- MIT's RACECAR (pybullet_data): Ackermann steering from the overlay ------------------------------
WB, TRACK = 0.325, 0.2          # the steering hinges' and rear wheels' origins in racecar.urdf


@pytest.fixture(scope="module")
def racecar(tmp_path_factory):
    return imported(tmp_path_factory, "racecar")


def test_racecar_imports_with_its_right_angles_and_two_freedoms(racecar):
    model, cm = racecar
    text = import_urdf(URDF / "racecar.urdf", URDF / "racecar.overlay.yaml")
    assert "snap_angles 0.0001: 6 rpy angles" in text                   # 1.5708 in six joint origins
    assert len(model.bodies) == 7                    # base_link with the chassis, its inertia, laser and cameras
    assert cm.meta["independent"] == ["V0x", "left_steering_hinge_jointdot"]


@pytest.mark.parametrize("steer", [0.3, -0.15])
def test_racecar_turns_on_the_circle_its_steering_geometry_predicts(racecar, steer):
    """With no slip, all four axles meet at one centre on the rear axle line: at a left knuckle angle
    d, O0 (the middle of the rear axle) runs on the circle of radius R = wb / tan d + track / 2 about
    it, the right knuckle stands at atan(wb / (R + track / 2)), and the yaw rate is V / R."""
    _, cm = racecar
    V = 1.0
    x0 = cm.initial_state({"V0x": V, "left_steering_hinge_joint": steer})
    run = cm.simulate(x0, 10.0, 1e-3)
    R = WB / np.tan(steer) + TRACK / 2
    centre = np.array([0.0, R])                                          # yaw 0: x forward, y left
    r = np.hypot(run["pos_x"] - centre[0], run["pos_y"] - centre[1])
    assert np.max(np.abs(r - abs(R))) < 1e-9
    assert np.max(np.abs(run["right_steering_hinge_joint"] - np.arctan(WB / (R + TRACK / 2)))) < 1e-12
    assert np.max(np.abs(run["Omega0z"] - V / R)) < 1e-9
    travelled = np.unwrap(np.arctan2(run["pos_y"] - R, run["pos_x"]) - np.arctan2(-R, 0.0))
    assert travelled[-1] * R == pytest.approx(10.0 * V, rel=1e-9)        # the arc is the distance run


def test_racecar_conserves_energy_and_holds_its_contacts_and_linkage(racecar):
    _, cm = racecar
    x0 = cm.initial_state({"V0x": 1.2, "left_steering_hinge_joint": 0.1, "left_steering_hinge_jointdot": 0.6})
    run = cm.simulate(x0, 10.0, 1e-3)
    E = run["energy"]
    assert np.ptp(run["left_steering_hinge_joint"]) > 0.05              # not a steady turn: the steer moves
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for h in cm.meta["holonomic"] + cm.meta["velocity_rows"]:
        assert np.max(np.abs(run[h])) < 1e-10, h


def test_racecar_agrees_with_the_numeric_reference(racecar):
    _, cm = racecar
    rng = np.random.default_rng(11)
    states = []
    for _ in range(5):
        x = cm.initial_state({"V0x": float(rng.uniform(-2, 2)), "left_steering_hinge_joint": float(rng.uniform(-0.6, 0.6)),
                              "left_steering_hinge_jointdot": float(rng.uniform(-1, 1)), "yaw": float(rng.uniform(-3, 3))})
        states.append((x, rng.uniform(-0.1, 0.1, cm.nin)))
    assert_agrees_with_reference(cm, states, multipliers=None, forces=1e-9)


@pytest.mark.parametrize("value", ["1", "-1e-4", "yes"])
def test_a_bad_snap_tolerance_is_one_located_line(tmp_path, value):
    overlay = tmp_path / "o.yaml"
    overlay.write_text((URDF / "racecar.overlay.yaml").read_text().replace("snap_angles: 1.0e-4", f"snap_angles: {value}"))
    r = mmsgen("import-urdf", URDF / "racecar.urdf", "--overlay", overlay, "-o", tmp_path / "m.yaml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "snap_angles" in r.stderr and "o.yaml:" in r.stderr, r.stderr


# -- pybullet's bicycle: a file written by others, read as leniently as pybullet reads it --------------
@pytest.fixture(scope="module")
def bike(tmp_path_factory):
    return imported(tmp_path_factory, "bike")


def test_pybullets_bike_imports_and_says_what_it_read_leniently(bike):
    model, cm = bike
    text = import_urdf(URDF / "bike.urdf", URDF / "bike.overlay.yaml")
    assert "# bike.urdf: XML version '0.0' read as 1.0." in text
    assert "# bike.urdf: commas between the numbers of 2 xyz or rpy lists read as spaces." in text
    assert len(model.bodies) == 4 and cm.meta["independent"] == ["V0x", "Omega0x", "frame_to_handlebardot"]


def test_pybullets_bike_conserves_energy_holds_its_contacts_and_agrees_with_the_reference(bike):
    _, cm = bike
    x0 = cm.initial_state({"V0x": 5.0, "Omega0x": 0.05})
    run = cm.simulate(x0, 3.0, 1e-3)
    assert np.ptp(run["roll"]) > 1e-3 and np.max(np.abs(run["roll"])) < 1.0     # it leans, it stays up
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for h in cm.meta["holonomic"] + cm.meta["velocity_rows"]:
        assert np.max(np.abs(run[h])) < 1e-10, h
    rng = np.random.default_rng(5)
    states = [(cm.initial_state({"V0x": float(rng.uniform(-6, 6)), "Omega0x": float(rng.uniform(-1, 1)),
                                 "frame_to_handlebardot": float(rng.uniform(-1, 1)), "roll": float(rng.uniform(-0.5, 0.5)),
                                 "frame_to_handlebar": float(rng.uniform(-0.8, 0.8))}), rng.uniform(-1, 1, cm.nin))
              for _ in range(5)]
    assert_agrees_with_reference(cm, states)


# -- URDF's <mimic>: a joint geared to another becomes a coupling ------------------------------------------
def test_a_mimic_joint_gears_the_drive_onto_the_circle_it_predicts(tmp_path_factory):
    """The right wheel mimics the left at half its rate (tests/data/urdf/mimic_drive.urdf): with no
    slip, the wheels' speeds r w and r w / 2 on a 0.3 m axle turn the axle's middle on a circle of
    radius 0.3 (1 + 1/2) / (2 (1 - 1/2)) = 0.45 m, towards the slower (right) wheel."""
    model, cm = imported(tmp_path_factory, "mimic_drive")
    assert [c.name for c in model.couplings] == ["mimic_right_wheel_joint"]
    x0 = cm.initial_state({"V0x": 0.6})
    run = cm.simulate(x0, 5.0, 1e-3)
    assert np.max(np.abs(run["right_wheel_joint"] - 0.5 * run["left_wheel_joint"] - 0.1)) < 1e-10
    assert np.max(np.abs(np.hypot(run["pos_x"], run["pos_y"] + 0.45) - 0.45)) < 1e-9
    assert np.max(np.abs(run["Omega0z"] + 0.6 / 0.45)) < 1e-9
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9


@pytest.mark.parametrize("mimic, words", [
    ('<mimic joint="nowhere"/>', "no moving joint 'nowhere'"),
    ('<mimic joint="left_wheel_joint" multiplier="half"/>', 'multiplier="half" is not 1 numbers'),
])
def test_a_bad_mimic_is_one_located_line(tmp_path, mimic, words):
    urdf = tmp_path / "m.urdf"
    urdf.write_text((URDF / "mimic_drive.urdf").read_text().replace(
        '<mimic joint="left_wheel_joint" multiplier="0.5" offset="0.1"/>', mimic))
    r = mmsgen("import-urdf", urdf, "--overlay", URDF / "mimic_drive.overlay.yaml", "-o", tmp_path / "m.yaml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "m.urdf:" in r.stderr and words in r.stderr, r.stderr


# -- re-rooting: the tree hung from another link ------------------------------------------------------------
def test_the_bicycle_rerooted_at_its_front_wheel_is_the_same_machine(tmp_path_factory, bicycle):
    """base: front_wheel turns two joints around (front_axle, steer). The same physical state, the
    new base's pose and twist taken from the numeric reference's forward kinematics of the original,
    has the same energy, and its joint coordinates (same names, signs and values) accelerate alike."""
    from mmsgen.analysis.reference import Reference, quat_to_R
    from mmsgen.core.rotations import rotation_to_quat
    model1, cm1 = bicycle
    d = tmp_path_factory.mktemp("reroot")
    text = (URDF / "benchmark_bicycle.overlay.yaml").read_text()
    text = text.replace("independent_velocities: [V0x, Omega0x, steerdot]\nspeed: V0x\n", "") + "base: front_wheel\n"
    (d / "overlay.yaml").write_text(text)
    r = mmsgen("import-urdf", URDF / "benchmark_bicycle.urdf", "--overlay", d / "overlay.yaml", "-o", d / "m.yaml", "-q")
    assert r.returncode == 0, r.stderr
    model2 = api.load(d / "m.yaml")
    cm2 = api.compile(api.generate(model2), model2)
    assert model2.bodies[0].name == "front_wheel" and [b.name for b in model2.bodies][1] == "fork"
    ref = Reference(model1)
    names1, names2 = cm1.states, cm2.states
    rng = np.random.default_rng(3)
    for _ in range(4):
        x1 = cm1.initial_state({"V0x": float(rng.uniform(2, 6)), "Omega0x": float(rng.uniform(-0.5, 0.5)),
                                "steerdot": float(rng.uniform(-1, 1)), "roll": float(rng.uniform(-0.3, 0.3)),
                                "steer": float(rng.uniform(-0.5, 0.5)), "yaw": float(rng.uniform(-3, 3))})
        s1 = dict(zip(names1, x1))
        r_ = np.array([s1[c] for c in model1.coordinates])
        v = np.array([s1[n] for n in model1.velocity_names])
        (R, P), J = ref.poses(r_)[3], ref.jacobians(r_)[1][3]          # body 3: the front wheel
        R_e0 = quat_to_R([s1[c] for c in ("quat_w", "quat_x", "quat_y", "quat_z")])
        O0 = np.array([s1[c] for c in ("pos_x", "pos_y", "pos_z")])
        twist = J @ v                                                   # (V, Omega) of the wheel, in its frame
        s2 = dict(zip(("quat_w", "quat_x", "quat_y", "quat_z"), np.asarray(rotation_to_quat((R_e0 @ R).tolist()), float)))
        s2.update(zip(("pos_x", "pos_y", "pos_z"), O0 + R_e0 @ P))
        s2.update(zip(("V0x", "V0y", "V0z", "Omega0x", "Omega0y", "Omega0z"), twist))
        for c in model1.coordinates:
            s2[c], s2[c + "dot"] = s1[c], s1[c + "dot"]
        x2 = np.array([s2[n] for n in names2], float)
        p1, p2 = cm1.parameters(), cm2.parameters()
        assert cm2.energy(x2, p2)[2] == pytest.approx(cm1.energy(x1, p1)[2], rel=1e-10)
        h, vel = cm2.residuals(x2, p2)
        assert np.max(np.abs(h)) < 1e-10 and np.max(np.abs(vel)) < 1e-9
        xd1, xd2 = dict(zip(names1, cm1.rhs(x1, np.zeros(cm1.nin), p1))), dict(zip(names2, cm2.rhs(x2, np.zeros(cm2.nin), p2)))
        for c in model1.coordinates:
            assert xd2[c + "dot"] == pytest.approx(xd1[c + "dot"], rel=1e-8, abs=1e-8), c


def _mimic_drive(**edits) -> str:
    text = (URDF / "mimic_drive.urdf").read_text()
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _duplicated(text: str, start: str, changes: dict) -> str:
    """``text`` with the element that begins at ``start`` written twice, the copy changed."""
    i = text.index(start)
    tag = start.split()[0][1:]
    j = text.index(f"</{tag}>", i) + len(tag) + 3
    copy = text[i:j]
    for old, new in changes.items():
        copy = copy.replace(old, new)
    return text[:j] + "\n  " + copy + text[j:]


BAD_BEFORE_WRITING = {      # issue 33, items 5 and 6: each refused, and an earlier good import kept whole
    "negative-inertia": (_mimic_drive(**{'ixx="0.02"': 'ixx="-0.02"'}), "positive definite"),
    "huge-mass": (_mimic_drive(**{'<mass value="2.0"/>': '<mass value="1e300"/>'}), "at most 1e+06"),
    "huge-axis-breaks-mobility": (_mimic_drive(**{'<axis xyz="0 1 0"/>': '<axis xyz="1e308 1e308 0"/>'}),
                                  "mobility condition"),
    "duplicate-link": (_duplicated(_mimic_drive(), '<link name="left_wheel">', {'value="0.2"': 'value="5.0"'}),
                       "a second link named 'left_wheel'"),
    "duplicate-joint": (_duplicated(_mimic_drive(), '<joint name="left_wheel_joint"', {"left_wheel\"/>": "right_wheel\"/>"}),
                        "a second joint named 'left_wheel_joint'"),
    "entity-reference": (_mimic_drive(**{'<robot name="mimic_drive">':
                                         '<!DOCTYPE robot [<!ENTITY xxe "x">]>\n<robot name="mimic_drive">',
                                         '<link name="left_wheel">': '<link name="left_wheel">&xxe;'}),
                         "entity reference &xxe;"),
}


@pytest.mark.parametrize("case", sorted(BAD_BEFORE_WRITING))
def test_a_bad_urdf_is_refused_before_anything_is_written(tmp_path, case):
    """The model is checked whole before it is written: the invalid result never reaches -o, so an
    earlier good import at the same path (which import-urdf may replace without --force) stays."""
    out = tmp_path / "robot.yaml"
    good = mmsgen("import-urdf", URDF / "mimic_drive.urdf", "--overlay", URDF / "mimic_drive.overlay.yaml", "-o", out,
                  "-q")
    assert good.returncode == 0, good.stderr
    before = out.read_bytes()
    text, words = BAD_BEFORE_WRITING[case]
    (tmp_path / "bad.urdf").write_text(text)
    r = mmsgen("import-urdf", tmp_path / "bad.urdf", "--overlay", URDF / "mimic_drive.overlay.yaml", "-o", out)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and words in lines[0], r.stderr
    assert "Traceback" not in r.stderr and "RuntimeWarning" not in r.stderr
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.urdf", "robot.yaml"]
