"""Fixed joints: a body welded to its parent is the same system as the parent carrying the sum,
merged here by hand (NumPy, parallel axes) and written as numbers. Checked on the two-wheeled robot
with a payload bolted on top (turned about the vertical) and on the Chaplygin sleigh whose left
support sits on a welded outrigger turned half a turn (its contact point re-expressed)."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from mmsgen import api

from .conftest import MODELS


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def merged(m1, c1, I1, m2, P, R, c2, I2):
    """Mass, centre and inertia (at the centre, parent axes) of a parent and a welded child."""
    g2 = P + R @ c2
    m = m1 + m2
    c = (m1 * c1 + m2 * g2) / m

    def shift(mass, d):
        return mass * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, I1 + shift(m1, c1 - c) + R @ I2 @ R.T + shift(m2, g2 - c)


def compile_text(tmp_path, name, data):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    model = api.load(path)
    return api.compile(api.generate(model), model)


def numbers(d):
    return {k: float(v["value"]) for k, v in d["parameters"].items()}


def test_payload_welded_on_the_robot(tmp_path):
    base = yaml.safe_load((MODELS / "two_wheeled_robot.yaml").read_text())
    par = numbers(base)
    R = rz(np.pi / 2)
    P, c2, I2 = np.array([0.05, 0.0, 0.5]), np.array([0.1, 0.0, 0.0]), np.diag([0.1, 0.2, 0.25])
    welded = yaml.safe_load(yaml.safe_dump(base))
    welded["name"] = "robot_welded"
    welded["bodies"].insert(1, {"name": "payload", "parent": "body",
                                "joint": {"type": "fixed", "origin": P.tolist(), "rotation": R.round(15).tolist()},
                                "mass": 4.0, "com": c2.tolist(), "inertia": I2.tolist()})
    m, c, I = merged(par["mb"], np.array([0, 0, par["l"]]), np.diag([par["Ibx"], par["Iby"], par["Ibz"]]),
                     4.0, P, R.round(15), c2, I2)
    by_hand = yaml.safe_load(yaml.safe_dump(base))
    by_hand["name"] = "robot_by_hand"
    by_hand["bodies"][0].update(mass=float(m), com=c.tolist(), inertia=I.tolist())
    a, b = compile_text(tmp_path, "welded", welded), compile_text(tmp_path, "by_hand", by_hand)
    assert a.states == b.states and len(a.model.bodies) == 3
    rng = np.random.default_rng(1)
    pa, pb = a.parameters(), b.parameters()
    for _ in range(50):
        x = b.initial_state({"yaw": rng.normal(), "pitch": rng.uniform(-1, 1), "Omega0y": rng.normal(),
                             "rLdot": rng.normal(), "rRdot": rng.normal()}, pb)
        u = rng.normal(size=b.nin)
        assert np.max(np.abs(a.rhs(x, u, pa) - b.rhs(x, u, pb))) < 1e-12 * max(1.0, np.max(np.abs(b.rhs(x, u, pb))))
        assert abs(a.energy(x, pa)[2] - b.energy(x, pb)[2]) < 1e-12 * max(1.0, abs(b.energy(x, pb)[2]))


def test_contact_on_a_welded_outrigger(tmp_path):
    base = yaml.safe_load((MODELS / "chaplygin_sleigh.yaml").read_text())
    par = numbers(base)
    R, P = rz(np.pi).round(15), np.array([0.5, 0.0, 0.0])
    c2, I2 = np.array([0.1, 0.0, 0.05]), np.diag([0.002, 0.003, 0.004])
    welded = yaml.safe_load(yaml.safe_dump(base))
    welded["name"] = "sleigh_welded"
    welded["bodies"].append({"name": "outrigger", "parent": "sleigh",
                             "joint": {"type": "fixed", "origin": P.tolist(), "rotation": R.tolist()},
                             "mass": 0.5, "com": c2.tolist(), "inertia": I2.tolist()})
    left = next(c for c in welded["contacts"] if c["name"] == "left")
    left.update(body="outrigger", point=[0, -0.25, 0])            # (0.5, 0.25, 0) on the sleigh
    m, c, I = merged(par["m"], np.array([par["a"], 0, par["hc"]]), np.diag([par["Ixx"], par["Iyy"], par["Izz"]]),
                     0.5, P, R, c2, I2)
    by_hand = yaml.safe_load(yaml.safe_dump(base))
    by_hand["name"] = "sleigh_by_hand"
    by_hand["bodies"][0].update(mass=float(m), com=c.tolist(), inertia=I.tolist())
    a, b = compile_text(tmp_path, "welded", welded), compile_text(tmp_path, "by_hand", by_hand)
    assert a.model.contacts[1].body == 0
    pa, pb = a.parameters(), b.parameters()
    x = b.initial_state({"V0x": 0.7, "Omega0z": 1.1, "yaw": 0.4}, pb)
    ra, rb = a.simulate(x, 2.0, 1e-3, "rk4", p=pa), b.simulate(x, 2.0, 1e-3, "rk4", p=pb)
    for k in ("V0x", "Omega0z", "lambda3", "lambda4"):
        assert np.max(np.abs(ra[k] - rb[k])) < 1e-11, k


@pytest.mark.parametrize("joint, message", [
    ({"type": "fixed", "coordinate": "q"}, "bodies[1].joint.coordinate"),
    ({"type": "fixed", "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}, "proper orthonormal"),
])
def test_fixed_joint_errors(tmp_path, joint, message):
    base = yaml.safe_load((MODELS / "two_wheeled_robot.yaml").read_text())
    base["bodies"].insert(1, {"name": "payload", "parent": "body", "joint": joint, "mass": 1.0,
                              "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]})
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(base, sort_keys=False))
    with pytest.raises(api.ModelError) as err:
        api.load(path)
    assert message in str(err.value)


def zero():
    return [[0, 0, 0], [0, 0, 0], [0, 0, 0]]


def test_a_massless_frame_welded_on_is_the_same_model(tmp_path):
    """A frame without mass or inertia (a sensor mount, URDF's base_footprint) welded to a body
    changes nothing, even as the root that carries the body."""
    base = yaml.safe_load((MODELS / "two_wheeled_robot.yaml").read_text())
    framed = yaml.safe_load(yaml.safe_dump(base))
    framed["name"] = "robot_framed"
    body = framed["bodies"][0]
    framed["bodies"][0] = {"name": "footprint", "mass": 0, "inertia": zero()}      # the root, massless
    body.update(parent="footprint", joint={"type": "fixed", "origin": [0, 0, 0]})
    framed["bodies"].insert(1, body)
    framed["bodies"].append({"name": "imu", "parent": "body", "joint": {"type": "fixed", "origin": [0.1, 0, 0.3]},
                             "mass": 0, "inertia": zero()})
    for b in framed["bodies"][2:4]:
        b["parent"] = "body"
    a, b = compile_text(tmp_path, "framed", framed), compile_text(tmp_path, "plain", base)
    assert len(a.model.bodies) == 3
    x = b.initial_state({"Omega0y": 0.3, "rLdot": 1.0, "rRdot": -0.5})
    u = np.array([0.1, -0.2])
    assert np.max(np.abs(a.rhs(x, u, a.parameters()) - b.rhs(x, u, b.parameters()))) < 1e-12


@pytest.mark.parametrize("change, message", [
    ("moving", "bodies[1].mass: mass must be positive, got 0"),
    ("welded wheel", "contacts[0].axis: body 'wheel_left' is welded by a fixed joint"),
])
def test_massless_bodies_that_move_and_welded_wheels_are_refused(tmp_path, change, message):
    base = yaml.safe_load((MODELS / "two_wheeled_robot.yaml").read_text())
    wheel = base["bodies"][1]
    if change == "moving":
        wheel.update(mass=0, inertia=zero())
    else:       # a wheel welded on has no joint axis for its axle to default to
        wheel["joint"] = {"type": "fixed", "origin": wheel["joint"]["origin"]}
        base["independent_velocities"] = ["Omega0y", "rRdot"]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(base, sort_keys=False))
    with pytest.raises(api.ModelError) as err:
        api.load(path)
    assert message in str(err.value)
