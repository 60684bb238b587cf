"""A robot from URDF as an mmsgen model (`mmsgen import-urdf ROBOT.urdf --overlay CONTACTS.yaml`).

URDF (parsed by yourdfpy; lxml's element lines locate the errors) gives the tree: links with their inertials (mass, centre of mass, the
inertia tensor in the frame of ``<inertial><origin rpy>``) and joints (revolute, continuous,
prismatic, fixed) with their origins (``xyz``, ``rpy``: the child's frame in the parent's) and
axes (in the child's frame). mmsgen's model says the same things the same way: a joint's
``origin`` and ``rotation`` (columns: the child's axes in the parent frame) are the URDF origin's
translation and rotation, its ``axis`` is the URDF axis, and a body's ``com`` and ``inertia`` are
the inertial's, turned into the link's axes (I = R I_inertial R^T).

Fixed joints are merged here (masses add, centres and inertias combine by parallel axes), so a
massless frame link (base_footprint, a sensor's) costs nothing; a link that moves must have mass.

What URDF cannot say comes from the overlay file:

    name: husky                      # optional: the model's name (default: the robot's)
    base: base_link                  # optional: the root link (default: URDF's root)
    gravity: 9.81                    # optional, m/s^2
    ground: {up: z, forward: x}      # optional (default REP 103: z up, x forward)
    drop: [imu_link]                 # optional: links left out with their joints (sensor frames)
    contacts:                        # which links roll on the ground, and how
      - {name: front_left, link: front_left_wheel_link, type: disc_wheel, radius: 0.1651, axis: y}
    independent_velocities: [V0x, Omega0z]
    speed: V0x
    couplings: ...                   # passed to the model as written (models.md)
    outputs: ...

Masses become parameters ``m_<body>`` and contact radii ``r_<contact>``, so ``-p`` and the FMU
can vary them; every other number is written as URDF gives it.
"""
from __future__ import annotations

import hashlib
import io
import math
import re
from pathlib import Path

import numpy as np
import yaml

from .files import FileProblem, read_bounded
from .model.errors import ModelError
from .model.loader import read_yaml

JOINT_TYPES = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}
OVERLAY_FIELDS = ("name", "description", "base", "gravity", "ground", "reference", "drop", "contacts",
                  "independent_velocities", "speed", "couplings", "outputs", "nominal")
CONTACT_FIELDS = ("name", "link", "type", "radius", "axis", "center", "angle_name", "crown", "friction")
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0),
        "-x": (-1.0, 0.0, 0.0), "-y": (0.0, -1.0, 0.0), "-z": (0.0, 0.0, -1.0)}


def identifier(name: str) -> str:
    """A URDF name as an mmsgen identifier: other characters become '_'."""
    out = re.sub(r"\W", "_", name, flags=re.ASCII)
    return out if re.match(r"[A-Za-z_]", out) else "l_" + out


class _Urdf:
    """The URDF's elements by name, with their lines, for located errors."""

    def __init__(self, path: Path):
        try:
            from lxml import etree
        except ImportError:
            raise ModelError(str(path), None, None, "", "import-urdf needs yourdfpy: pip install 'mmsgen[urdf]'") from None
        self.file = str(path)
        try:
            raw = read_bounded(path)
        except FileProblem as exc:
            raise ModelError(self.file, None, None, "", exc.reason) from None
        try:
            self.root = etree.fromstring(raw, parser=etree.XMLParser(resolve_entities=False, no_network=True,
                                                                   huge_tree=False))
        except etree.XMLSyntaxError as exc:
            raise ModelError(self.file, exc.lineno, None, "", f"invalid XML: {exc.msg}") from None
        if self.root.tag != "robot":
            raise ModelError(self.file, self.root.sourceline, None, "", "not a URDF file (no <robot> element)")
        self.raw = raw

    def fail(self, element, field: str, message: str):
        raise ModelError(self.file, getattr(element, "sourceline", None), None, field, message)

    def named(self, tag: str) -> dict:
        return {e.get("name"): e for e in self.root.findall(tag)}


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                     [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                     [-sp_, cp * sr, cp * cr]])


def _numbers(u: _Urdf, element, attr: str, n: int, default: str, field: str) -> list:
    text = element.get(attr, default) if element is not None else default
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        hint = " (an unexpanded xacro substitution: run xacro first, or drop the link)" if "$(" in text else ""
        u.fail(element, field, f"{attr}=\"{text}\" is not {n} numbers{hint}")
    if len(values) != n or not all(math.isfinite(v) for v in values):
        u.fail(element, field, f"{attr}=\"{text}\" is not {n} finite numbers")
    return values


def _origin(u: _Urdf, element, field: str) -> np.ndarray:
    """The 4x4 transform of an <origin> child of ``element`` (identity where there is none)."""
    o = element.find("origin")
    T = np.eye(4)
    if o is not None:
        T[:3, 3] = _numbers(u, o, "xyz", 3, "0 0 0", field + ".origin")
        T[:3, :3] = _rpy_matrix(_numbers(u, o, "rpy", 3, "0 0 0", field + ".origin"))
    return T


def _parse(u: _Urdf, drop: set):
    """The robot as yourdfpy parses it (the dropped links and their joints left out): name -> link,
    name -> joint. The numbers were checked first (located errors), so yourdfpy's parse succeeds."""
    import copy
    try:
        import yourdfpy
        from lxml import etree
    except ImportError:
        raise ModelError(u.file, None, None, "", "import-urdf needs yourdfpy: pip install 'mmsgen[urdf]'") from None
    root = copy.deepcopy(u.root)
    for el in list(root):
        if el.tag == "link" and el.get("name") in drop:
            root.remove(el)
        elif el.tag == "joint" and ({c.get("link") for c in el if c.tag in ("parent", "child")} & drop):
            root.remove(el)
    robot = yourdfpy.URDF.load(io.BytesIO(etree.tostring(root)), build_scene_graph=False,
                               build_collision_scene_graph=False, load_meshes=False, load_collision_meshes=False)
    return {l.name: l for l in robot.robot.links}, {j.name: j for j in robot.robot.joints}


def _transform(origin) -> np.ndarray:
    return np.eye(4) if origin is None else np.asarray(origin, float)


def _inertial_of(y_link) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass, inertia at it in the link's axes) from yourdfpy's link."""
    el = y_link.inertial
    if el is None or el.mass is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    T = _transform(el.origin)
    R = T[:3, :3]
    I = np.zeros((3, 3)) if el.inertia is None else np.asarray(el.inertia, float)
    return float(el.mass), T[:3, 3].copy(), R @ I @ R.T


def _inertial(u: _Urdf, link) -> tuple[float, np.ndarray, np.ndarray]:
    """Check a link's <inertial> (located errors); (mass, centre, inertia) as read here."""
    name = link.get("name")
    el = link.find("inertial")
    if el is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    field = f"link '{name}'.inertial"
    m_el = el.find("mass")
    if m_el is None:
        u.fail(el, field, "missing <mass>")
    mass = _numbers(u, m_el, "value", 1, "", field + ".mass")[0]
    if mass < 0:
        u.fail(m_el, field + ".mass", f"mass must be >= 0, got {mass:g}")
    T = _origin(u, el, field)
    i_el = el.find("inertia")
    if i_el is None:
        u.fail(el, field, "missing <inertia>")
    k = {a: _numbers(u, i_el, a, 1, "0", field + ".inertia")[0] for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    I = np.array([[k["ixx"], k["ixy"], k["ixz"]], [k["ixy"], k["iyy"], k["iyz"]], [k["ixz"], k["iyz"], k["izz"]]])
    R = T[:3, :3]
    return mass, T[:3, 3].copy(), R @ I @ R.T


def _merge(a, b, T):
    """Body a and body b (in its own frame, placed by T in a's frame) as one body in a's frame."""
    ma, ca, Ia = a
    mb, cb, Ib = b
    R = T[:3, :3]
    cb = T[:3, :3] @ cb + T[:3, 3]
    Ib = R @ Ib @ R.T
    m = ma + mb
    if m == 0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    c = (ma * ca + mb * cb) / m

    def shift(I, mass, d):       # parallel axes: from the body's own centre to c
        return I + mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return m, c, shift(Ia, ma, ca - c) + shift(Ib, mb, cb - c)


def _clean(v: float) -> float:
    """Rounding noise of the rpy products (1e-17 where a cosine of pi/2 should be 0) written as 0."""
    v = float(v)
    return 0.0 if abs(v) < 1e-13 else v


def _vec(v) -> list:
    return [_clean(c) for c in v]


def _mat(M) -> list:
    return [[_clean(c) for c in row] for row in M]


def read_overlay(path) -> tuple[object, dict]:
    doc, data, _ = read_yaml(path)
    if not isinstance(data, dict):
        doc.fail((), "the overlay must be a mapping")
    for key in data:
        if key not in OVERLAY_FIELDS:
            doc.fail((key,), f"unknown field (expected one of: {', '.join(OVERLAY_FIELDS)})")
    if "contacts" not in data or not isinstance(data["contacts"], list) or not data["contacts"]:
        doc.fail(("contacts",), "the overlay must list the contacts with the ground (link, type, radius)")
    for k, c in enumerate(data["contacts"]):
        if not isinstance(c, dict):
            doc.fail(("contacts", k), "expected a mapping")
        for key in c:
            if key not in CONTACT_FIELDS:
                doc.fail(("contacts", k, key), f"unknown field (expected one of: {', '.join(CONTACT_FIELDS)})")
        for key in ("name", "link", "type"):
            if key not in c:
                doc.fail(("contacts", k), f"missing required field '{key}'")
    return doc, data


def import_urdf(urdf_path, overlay_path) -> str:
    """The mmsgen model (YAML text) of a URDF robot with its overlay."""
    u = _Urdf(Path(urdf_path))
    doc, ov = read_overlay(overlay_path)
    drop = set(ov.get("drop", []) or [])
    links, joints = u.named("link"), u.named("joint")
    for k, name in enumerate(sorted(drop)):
        if name not in links:
            doc.fail(("drop",), f"no link '{name}' in {u.file}")
    parent_of, children = {}, {}
    for jname, j in joints.items():
        jtype = j.get("type")
        p_el, c_el = j.find("parent"), j.find("child")
        if p_el is None or c_el is None:
            u.fail(j, f"joint '{jname}'", "a joint needs <parent link> and <child link>")
        parent, child = p_el.get("link"), c_el.get("link")
        if child in drop or parent in drop:
            if parent in drop and child not in drop:
                u.fail(j, f"joint '{jname}'", f"link '{child}' hangs from dropped link '{parent}': drop it too")
            continue
        for ln in (parent, child):
            if ln not in links:
                u.fail(j, f"joint '{jname}'", f"no link '{ln}'")
        if jtype not in JOINT_TYPES:
            u.fail(j, f"joint '{jname}'.type", f"joint type '{jtype}' cannot be imported "
                                               f"(revolute, continuous, prismatic, fixed)")
        if child in parent_of:
            u.fail(j, f"joint '{jname}'", f"link '{child}' is the child of joints '{parent_of[child][0]}' and "
                                          f"'{jname}': a closed kinematic loop (mmsgen takes trees)")
        parent_of[child] = (jname, j, parent)
        children.setdefault(parent, []).append(child)
    kept = [n for n in links if n not in drop]
    roots = [n for n in kept if n not in parent_of]
    if len(roots) != 1:
        u.fail(u.root, "robot", f"expected one root link, found {len(roots)}: {', '.join(roots) or 'none'} "
                                "(a loop, or links that no joint connects)")
    base = ov.get("base", roots[0])
    if base != roots[0]:
        doc.fail(("base",), f"the base must be the URDF's root link '{roots[0]}' (re-rooting the tree is not supported)")
    for ln in kept:                 # every number checked, located, before yourdfpy reads them
        _inertial(u, links[ln])
    for child, (jname, j, _) in parent_of.items():
        _origin(u, j, f"joint '{jname}'")
        if j.find("axis") is not None:
            _numbers(u, j.find("axis"), "xyz", 3, "1 0 0", f"joint '{jname}'.axis")
    y_links, y_joints = _parse(u, drop)
    # fixed joints merged: each link's body, and the link's frame in that body's frame
    body_of = {base: (base, np.eye(4))}
    inertials = {base: _inertial_of(y_links[base])}
    moving = []                 # (link, joint name, joint element, parent body, T in the parent body's frame)
    order = [base]
    k = 0
    while k < len(order):
        parent = order[k]
        k += 1
        for child in children.get(parent, []):
            jname, j, _ = parent_of[child]
            pbody, Tp = body_of[parent]
            T = Tp @ _transform(y_joints[jname].origin)
            if y_joints[jname].type == "fixed":
                body_of[child] = (pbody, T)
                inertials[pbody] = _merge(inertials[pbody], _inertial_of(y_links[child]), T)
            else:
                body_of[child] = (child, np.eye(4))
                inertials[child] = _inertial_of(y_links[child])
                moving.append((child, jname, j, pbody, T))
            order.append(child)
    seen = {}
    for ln in [base] + [m[0] for m in moving]:
        ident = identifier(ln)
        if ident in seen:
            u.fail(links[ln], f"link '{ln}'", f"its name and that of link '{seen[ident]}' both become '{ident}'")
        seen[ident] = ln
    params, bodies = {}, []
    g = ov.get("gravity", 9.81)
    params["g"] = {"value": float(g), "unit": "m/s^2", "description": "gravity"}
    for ln in [base] + [m[0] for m in moving]:
        mass, com, I = inertials[ln]
        if not mass > 0:
            what = "the base" if ln == base else "a link that moves"
            u.fail(links[ln], f"link '{ln}'.inertial", f"{what} needs a mass (its inertial, with those of the links "
                                                       "fixed to it, has none)")
        pname = f"m_{identifier(ln)}"
        params[pname] = {"value": float(mass), "unit": "kg", "description": f"mass of link '{ln}'"
                         + (" and the links fixed to it" if any(b == ln and lk != ln for lk, (b, _) in body_of.items())
                            else "")}
        entry = {"name": identifier(ln)}
        bodies.append((ln, entry, pname, com, I))
    for child, jname, j, pbody, T in moving:
        entry = next(e for ln, e, *_ in bodies if ln == child)
        jt = JOINT_TYPES[y_joints[jname].type]
        ax_el = j.find("axis")
        axis = np.array([1.0, 0.0, 0.0] if y_joints[jname].axis is None else y_joints[jname].axis, float)
        n = np.linalg.norm(axis)
        if not n > 0:
            u.fail(ax_el, f"joint '{jname}'.axis", "the axis is zero")
        entry["parent"] = identifier(pbody)
        entry["joint"] = {"type": jt, "coordinate": identifier(jname), "origin": _vec(T[:3, 3]),
                          "rotation": _mat(T[:3, :3]), "axis": _vec(axis / n)}
    body_list = []
    for ln, entry, pname, com, I in bodies:
        entry["mass"] = pname
        entry["com"] = _vec(com)
        entry["inertia"] = _mat((I + I.T) / 2)
        body_list.append(entry)
    contacts = []
    for k, c in enumerate(ov["contacts"]):
        ln = c["link"]
        if ln not in body_of:
            doc.fail(("contacts", k, "link"), f"no link '{ln}' in {u.file}" + (" (it is dropped)" if ln in drop else ""))
        body, T = body_of[ln]
        out = {"name": c["name"], "type": c["type"], "body": identifier(body)}
        if "radius" in c:
            rname = f"r_{identifier(str(c['name']))}"
            try:
                params[rname] = {"value": float(c["radius"]), "unit": "m", "description": f"radius of contact '{c['name']}'"}
            except (TypeError, ValueError):
                doc.fail(("contacts", k, "radius"), "expected a number (m)")
            out["radius"] = rname
        R, t = T[:3, :3], T[:3, 3]
        if "center" in c or body != ln:
            center = np.array(c.get("center", [0, 0, 0]), float)
            out["center"] = _vec(R @ center + t)
        if "axis" in c or body != ln:
            a = c.get("axis")
            if a is None:           # the default, the joint's axis, is the body's: say it in the body's frame
                out.pop("axis", None)
            else:
                av = np.array(AXES[a] if isinstance(a, str) and a in AXES else a, float)
                out["axis"] = _vec(R @ av)
        for key in ("angle_name", "crown", "friction"):
            if key in c:
                out[key] = c[key]
        contacts.append(out)
    model = {"name": ov.get("name", identifier(u.root.get("name", "robot"))),
             "description": ov.get("description", f"imported from {Path(urdf_path).name} (URDF)"),
             "parameters": params, "gravity": "g",
             "ground": ov.get("ground", {"up": "z", "forward": "x"}),
             "reference": ov.get("reference", ov.get("ground", {"up": "z", "forward": "x"})),
             "bodies": body_list, "contacts": contacts}
    for key in ("couplings", "independent_velocities", "speed", "outputs", "nominal"):
        if key in ov:
            model[key] = ov[key]
    head = (f"# Imported by mmsgen import-urdf from {Path(urdf_path).name} "
            f"(sha256 {hashlib.sha256(u.raw).hexdigest()[:16]}) and {Path(overlay_path).name}.\n"
            "# Masses are parameters m_<body>, contact radii r_<contact>; fixed links are merged into their bodies.\n")
    text = io.StringIO()
    yaml.safe_dump(model, text, sort_keys=False, default_flow_style=None, width=110)
    return head + text.getvalue()
