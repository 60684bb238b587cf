"""A robot from URDF as an mmsgen model (`mmsgen import-urdf ROBOT.urdf --overlay CONTACTS.yaml`).

URDF (parsed by yourdfpy; lxml's element lines locate the errors) gives the tree: links with their inertials (mass, centre of mass, the
inertia tensor in the frame of ``<inertial><origin rpy>``) and joints (revolute, continuous,
prismatic, fixed) with their origins (``xyz``, ``rpy``: the child's frame in the parent's) and
axes (in the child's frame). mmsgen's model says the same things the same way: a joint's
``origin`` and ``rotation`` (columns: the child's axes in the parent frame) are the URDF origin's
translation and rotation, its ``axis`` is the URDF axis, and a body's ``com`` and ``inertia`` are
the inertial's, turned into the link's axes (I = R I_inertial R^T).

Fixed joints are written as such: the loader merges them (mmsgen/model/fixed.py: masses add,
centres and inertias combine by parallel axes), so a massless frame link (base_footprint, a
sensor's) costs nothing; a link that moves, with the links fixed to it, must have mass.

What URDF cannot say comes from the overlay file:

    name: husky                      # optional: the model's name (default: the robot's)
    base: base_link                  # optional: the base body (default: URDF's root; another link
                                     # re-roots the tree there, joint_tree)
    gravity: 9.81                    # optional, m/s^2
    ground: {up: z, forward: x}      # optional (default REP 103: z up, x forward)
    drop: [imu_link]                 # optional: links left out with their joints (sensor frames)
    snap_angles: 1.0e-4              # optional: rpy angles this close to a multiple of pi/2 become it
    contacts:                        # which links roll on the ground, and how
      - {name: front_left, link: front_left_wheel_link, type: disc_wheel, radius: 0.1651, axis: y}
    independent_velocities: [V0x, Omega0z]
    speed: V0x
    couplings: ...                   # passed to the model as written (models.md)
    outputs: ...

A ``<mimic>`` joint becomes a coupling (:func:`mimic_couplings`). Masses become parameters
``m_<link>`` and contact radii ``r_<contact>``, so ``-p`` and the FMU can vary them; every other
number is written as URDF gives it (snapped angles and leniently read lists are named in the
written model's header).
"""
from __future__ import annotations

import hashlib
import io
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mmsgen.model.contact_types import CONTACT_TYPES
from mmsgen.core.files import FileProblem, read_bounded
from mmsgen.core.errors import ModelError
from mmsgen.core.text import yaml_comment
from mmsgen.model.loader import read_yaml

JOINT_TYPES = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}
OVERLAY_FIELDS = ("name", "description", "base", "gravity", "ground", "reference", "drop", "snap_angles",
                  "contacts", "independent_velocities", "speed", "couplings", "outputs", "nominal")
CONTACT_FIELDS = ("name", "link", "type", "radius", "axis", "center", "point", "direction", "angle_name", "crown",
                  "friction")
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
        self.raw = raw
        self.lenient = []           # what was read more kindly than XML and URDF say (the model's header lists it)
        declared = re.match(rb'\s*<\?xml\s+version\s*=\s*["\']([^"\']*)["\']', raw)
        if declared and declared[1] != b"1.0":   # pybullet's bike.urdf declares version "0.0"
            self.lenient.append(f"XML version '{declared[1].decode(errors='replace')}' read as 1.0")
            raw = raw[:declared.start(1)] + b"1.0" + raw[declared.end(1):]
        try:
            self.root = etree.fromstring(raw, parser=etree.XMLParser(resolve_entities=False, no_network=True,
                                                                   huge_tree=False))
        except etree.XMLSyntaxError as exc:
            raise ModelError(self.file, exc.lineno, None, "", f"invalid XML: {exc.msg}") from None
        for node in self.root.iter(etree.Entity):   # never expanded (resolve_entities=False); refused, not dropped
            raise ModelError(self.file, node.getparent().sourceline, None, "",
                             f"entity reference {node.text}: not read (a URDF needs no entity; write the text itself)")
        if self.root.tag != "robot":
            raise ModelError(self.file, self.root.sourceline, None, "", "not a URDF file (no <robot> element)")
        commas = 0
        for el in self.root.iter("origin", "axis"):  # "0.07, 0, -0.69": pybullet's parser takes commas too
            for attr in ("xyz", "rpy"):
                text = el.get(attr)
                if text is not None and "," in text:
                    el.set(attr, text.replace(",", " "))
                    commas += 1
        if commas:
            self.lenient.append(f"commas between the numbers of {commas} xyz or rpy lists read as spaces")
        self._refuse_duplicates()

    def _refuse_duplicates(self) -> None:
        """Two links (or two joints) of one name: a parser keeps one silently (the last, in yourdfpy),
        so a 0.5 kg wheel could become another's 5 kg; refused at the second one's line."""
        for tag in ("link", "joint"):
            first: dict = {}
            for e in self.root.findall(tag):
                name = e.get("name")
                if name in first:
                    self.fail(e, f"{tag} '{name}'", f"a second {tag} named '{name}' (the first is at line "
                              f"{first[name]}): URDF names are unique")
                first[name] = e.sourceline

    def fail(self, element, field: str, message: str):
        raise ModelError(self.file, getattr(element, "sourceline", None), None, field, message)

    def named(self, tag: str) -> dict:
        return {e.get("name"): e for e in self.root.findall(tag)}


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


def _check_origin(u: _Urdf, element, field: str) -> None:
    """The <origin> child of ``element``, if any: its xyz and rpy are numbers."""
    o = element.find("origin")
    if o is not None:
        _numbers(u, o, "xyz", 3, "0 0 0", field + ".origin")
        _numbers(u, o, "rpy", 3, "0 0 0", field + ".origin")


def snapped(root, tol: float) -> int:
    """Set every ``<origin rpy>`` angle within ``tol`` of a multiple of pi/2 to that multiple, in the
    element tree ``root``; the number of angles changed. URDF files often write pi/2 as 1.5708, which
    tilts an axle by 3.7e-6 rad: enough to make a rigid four-wheeled vehicle's rows independent, so
    that it cannot roll without slipping (the overlay's ``snap_angles`` asks for this)."""
    changed = 0
    for o in root.iter("origin"):
        if o.get("rpy") is None:
            continue
        angles = [float(a) for a in o.get("rpy").split()]
        exact = [round(a / (math.pi / 2)) * (math.pi / 2) for a in angles]
        new = [e if abs(a - e) <= tol else a for a, e in zip(angles, exact)]
        changed += sum(n != a for n, a in zip(new, angles))
        o.set("rpy", " ".join(repr(a) for a in new))
    return changed


def _parse(u: _Urdf, drop: set, snap: float | None = None):
    """The robot as yourdfpy parses it (the dropped links and their joints left out, the rpy angles
    snapped to multiples of pi/2 within ``snap``): name -> link, name -> joint, and how many angles
    were snapped. The numbers were checked first (located errors), so yourdfpy's parse succeeds."""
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
    n_snapped = snapped(root, snap) if snap is not None else 0
    robot = yourdfpy.URDF.load(io.BytesIO(etree.tostring(root)), build_scene_graph=False,
                               build_collision_scene_graph=False, load_meshes=False, load_collision_meshes=False)
    return {l.name: l for l in robot.robot.links}, {j.name: j for j in robot.robot.joints}, n_snapped


def joint_tree(u: _Urdf, parent_of, y_joints, root, base):
    """The tree rooted at ``base``: link -> (parent, joint name, type, T, unit axis or None), T the
    pose of the link's frame in its parent's at zero joint coordinate; link -> E, the pose of a
    link's new frame in its URDF frame, for the links whose frame re-rooting moves; and link -> the
    axis of its own URDF joint in its new frame, for the links re-rooting turned around (a wheel's
    axle, once its joint hangs the rest from it).

    URDF's joint j sets child = parent . T_j . M_j(q), M_j the turn about (or slide along) a_j in
    the child's frame. Re-rooted at ``base``, each joint on the path from base to the old root is
    taken the other way: its URDF parent L' hangs from its URDF child L by M_j(q)^-1 T_j^-1. The
    model's joints are a fixed pose followed by the motion, so L' gets the frame G' = L' . T_j (the
    joint's frame, carried by L'); then G' = G . E_L^-1 . M_j(-q): the fixed pose E_L^-1 (E_L the
    frame L itself was given, the identity at the base) and the motion about -a_j by the same
    coordinate q, which keeps URDF's meaning and sign. What L' carries (its inertial, its other
    children's joints, the overlay's contact points) is re-expressed in G'."""
    up = {}
    for child, (jname, j, parent) in parent_of.items():
        yj = y_joints[jname]
        jt = JOINT_TYPES[yj.type]
        axis = None
        if jt != "fixed":
            axis = np.array([1.0, 0.0, 0.0] if yj.axis is None else yj.axis, float)
            big = float(np.max(np.abs(axis)))   # scaled first: (1e308, 1e308, 0) is a direction, not an overflow
            if not big > 0:
                u.fail(j.find("axis"), f"joint '{jname}'.axis", "the axis is zero")
            axis = axis / big
            axis = axis / np.linalg.norm(axis)
        up[child] = (parent, jname, jt, _transform(yj.origin), axis)
    frame: dict = {}
    own: dict = {}
    if base == root:
        return up, frame, own
    path = [base]
    while path[-1] != root:
        path.append(up[path[-1]][0])
    turned = {}
    for lo, hi in zip(path, path[1:]):               # hi was lo's URDF parent
        _, jname, jt, T, axis = up[lo]
        frame[hi] = T
        if axis is not None:                          # lo's own URDF joint axis, in lo's new frame
            own[lo] = axis if lo == base else frame[lo][:3, :3].T @ axis
        E_lo = frame.get(lo, np.eye(4))
        turned[hi] = (lo, jname, jt, np.linalg.inv(E_lo), None if axis is None else -axis)
    del up[base]
    for ln, (parent, jname, jt, T, axis) in list(up.items()):
        if parent in frame:                           # an off-path child of a moved frame
            up[ln] = (parent, jname, jt, np.linalg.inv(frame[parent]) @ T, axis)
    up.update(turned)
    return up, frame, own


def _reframed_inertial(inertial, E):
    """(mass, centre, inertia at it) of a link, in its new frame E (pose in the URDF frame)."""
    mass, com, I = inertial
    if E is None:
        return inertial
    R, p = E[:3, :3], E[:3, 3]
    return mass, R.T @ (com - p), R.T @ I @ R


def _reframed(doc, path, value, E, is_point):
    """An overlay point or direction given in a link's URDF frame, in the link's new frame E."""
    from mmsgen.model.loader import AXES
    if isinstance(value, str) and value.strip() in AXES:
        value = AXES[value.strip()]
    if not (isinstance(value, (list, tuple)) and len(value) == 3
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in value)):
        doc.fail(path, "with a re-rooted base, expected three numbers in the link's URDF frame")
    v = np.asarray(value, float)
    R, p = E[:3, :3], E[:3, 3]
    return _vec(R.T @ (v - p) if is_point else R.T @ v)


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


def _check_inertial(u: _Urdf, link) -> None:
    """A link's <inertial>, if any: a mass >= 0, its origin and its six moments are numbers."""
    name = link.get("name")
    el = link.find("inertial")
    if el is None:
        return
    field = f"link '{name}'.inertial"
    m_el = el.find("mass")
    if m_el is None:
        u.fail(el, field, "missing <mass>")
    mass = _numbers(u, m_el, "value", 1, "", field + ".mass")[0]
    if mass < 0:
        u.fail(m_el, field + ".mass", f"mass must be >= 0, got {mass:g}")
    _check_origin(u, el, field)
    i_el = el.find("inertia")
    if i_el is None:
        u.fail(el, field, "missing <inertia>")
    for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        _numbers(u, i_el, a, 1, "0", field + ".inertia")


def _clean(v: float) -> float:
    """Rounding noise of the rpy products (1e-17 where a cosine of pi/2 should be 0) written as 0."""
    v = float(v)
    return 0.0 if abs(v) < 1e-13 else v


def _vec(v) -> list:
    return [_clean(c) for c in v]


def _mat(M) -> list:
    return [[_clean(c) for c in row] for row in M]


def _gravity(doc, ov) -> float:
    g = ov.get("gravity", 9.81)
    if not isinstance(g, (int, float)) or isinstance(g, bool) or not (math.isfinite(g) and g >= 0):
        doc.fail(("gravity",), "expected a number >= 0 (m/s^2)")
    return g


def read_overlay(path) -> tuple[Any, dict]:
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


def mimic_couplings(u: _Urdf, jnames, y_joints) -> list:
    """URDF's ``<mimic joint multiplier offset>`` as couplings (a gear, a linkage written as one
    joint following another): q = multiplier q_other + offset, the mimicking joint the follower.
    ``jnames``: the kept joints, in the order of the bodies."""
    out = []
    elements = u.named("joint")
    moving = {jn for jn in jnames if y_joints[jn].type != "fixed"}
    for jname in jnames:
        m = elements[jname].find("mimic")
        if m is None:
            continue
        field = f"joint '{jname}'.mimic"
        other = m.get("joint")
        if y_joints[jname].type == "fixed":
            u.fail(m, field, "a fixed joint cannot follow another")
        if other == jname or other not in moving:
            u.fail(m, field, f"no moving joint '{other}' to follow" + (" (it is dropped or fixed)" if other in y_joints
                                                                        or other in u.named("joint") else ""))
        ratio = _numbers(u, m, "multiplier", 1, "1", field)[0]
        offset = _numbers(u, m, "offset", 1, "0", field)[0]
        me, leader = identifier(jname), identifier(other)
        out.append({"name": f"mimic_{me}", "follower": me, "constraint": f"{me} - ({ratio!r})*{leader} - ({offset!r})",
                    "description": f"URDF <mimic>: joint '{jname}' follows '{other}'"})
    return out


_FIELD_PART = re.compile(r"\[(\d+)\]|\.?([^.\[\]]+)")
# a field of the written model that the overlay gives under another name (the model's contact body is
# the overlay's link)
_OVERLAY_NAMES = {"body": "link"}


def overlay_location(overlay_path, field: str) -> tuple[int, int] | None:
    """(line, column) in the overlay of a field of the model import-urdf writes (``contacts[0].radius``,
    ``speed``), when the overlay gave it (or the entry holding it); None for what came from the URDF."""
    path: list = []
    for index, name in _FIELD_PART.findall(field):
        path.append(int(index) if index else (_OVERLAY_NAMES.get(name, name) if path else name))
    try:
        doc, _, _ = read_yaml(overlay_path)
    except Exception:                    # the overlay was read once already; nothing better to say
        return None
    at = tuple(path)
    while at and at not in doc.marks:
        at = at[:-1]
    return doc.marks[at] if at else None


def import_urdf(urdf_path, overlay_path) -> str:
    """The mmsgen model (YAML text) of a URDF robot with its overlay."""
    u = _Urdf(Path(urdf_path))
    doc, ov = read_overlay(overlay_path)
    drop_list = ov.get("drop") or []
    if not isinstance(drop_list, list) or not all(isinstance(n, str) for n in drop_list):
        doc.fail(("drop",), "expected a list of link names")
    drop = set(drop_list)
    links, joints = u.named("link"), u.named("joint")
    for name in sorted(drop):
        if name not in links:
            doc.fail(("drop",), f"no link '{name}' in {u.file}")
    parent_of: dict = {}
    children: dict = {}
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
    if not isinstance(base, str) or base not in kept:
        doc.fail(("base",), f"no link '{base}' in {u.file}" + (" (it is dropped)" if base in drop else ""))
    for ln in kept:                 # every number checked, located, before yourdfpy reads them
        _check_inertial(u, links[ln])
    for child, (jname, j, _) in parent_of.items():
        _check_origin(u, j, f"joint '{jname}'")
        if j.find("axis") is not None:
            _numbers(u, j.find("axis"), "xyz", 3, "1 0 0", f"joint '{jname}'.axis")
        if j.find("mimic") is not None:
            for attr, default in (("multiplier", "1"), ("offset", "0")):
                _numbers(u, j.find("mimic"), attr, 1, default, f"joint '{jname}'.mimic")
    snap = ov.get("snap_angles")
    if snap is not None and not (isinstance(snap, (int, float)) and not isinstance(snap, bool) and 0 < snap <= 0.01):
        doc.fail(("snap_angles",), "expected a tolerance in (0, 0.01] rad")
    y_links, y_joints, n_snapped = _parse(u, drop, snap)
    up, frame, own_axis = joint_tree(u, parent_of, y_joints, roots[0], base)
    below: dict = {}
    for ln, (parent, *_) in up.items():
        below.setdefault(parent, []).append(ln)
    order, k = [base], 0            # parents before children, as the model file wants them
    while k < len(order):
        order.extend(sorted(below.get(order[k], []), key=kept.index))
        k += 1
    seen: dict = {}
    for ln in order:
        ident = identifier(ln)
        if ident in seen:
            u.fail(links[ln], f"link '{ln}'", f"its name and that of link '{seen[ident]}' both become '{ident}'")
        seen[ident] = ln
    # the bodies as URDF has them, fixed joints included: the loader merges those (model/fixed.py)
    params = {"g": {"value": float(_gravity(doc, ov)), "unit": "m/s^2", "description": "gravity"}}
    inertial = {ln: _reframed_inertial(_inertial_of(y_links[ln]), frame.get(ln)) for ln in order}
    carrier: dict = {}              # each link's nearest ancestor that moves (itself if it does)
    for ln in order:
        fixed = ln != base and up[ln][2] == "fixed"
        carrier[ln] = carrier[up[ln][0]] if fixed else ln
    for ln in order:
        if carrier[ln] == ln and not sum(inertial[o][0] for o in order if carrier[o] == ln) > 0:
            what = "the base" if ln == base else "a link that moves"
            u.fail(links[ln], f"link '{ln}'.inertial", f"{what} needs a mass (its inertial, with those of the "
                                                       "links fixed to it, has none)")
    bodies = []
    for ln in order:
        mass, com, I = inertial[ln]
        entry: dict = {"name": identifier(ln)}
        if ln != base:
            parent, jname, jt, T, axis = up[ln]
            entry["parent"] = identifier(parent)
            entry["joint"] = {"type": jt, "origin": _vec(T[:3, 3]), "rotation": _mat(T[:3, :3])}
            if jt != "fixed":
                entry["joint"] = {"type": jt, "coordinate": identifier(jname), **entry["joint"], "axis": _vec(axis)}
        if mass > 0:
            pname = f"m_{identifier(ln)}"
            params[pname] = {"value": mass, "unit": "kg", "description": f"mass of link '{ln}'"}
            entry["mass"] = pname
        else:                       # a frame link: the loader merges it into its carrier
            entry["mass"] = 0
        entry["com"] = _vec(com)
        entry["inertia"] = _mat((I + I.T) / 2)
        bodies.append(entry)
    contacts = []
    for k, c in enumerate(ov["contacts"]):
        ln = c["link"]
        if ln not in seen.values():
            doc.fail(("contacts", k, "link"), f"no link '{ln}' in {u.file}" + (" (it is dropped)" if ln in drop else ""))
        out = {"name": c["name"], "type": c["type"], "body": identifier(ln)}
        if "radius" in c:
            if not isinstance(c["radius"], (int, float)) or isinstance(c["radius"], bool):
                doc.fail(("contacts", k, "radius"), "expected a number (m)")
            rname = f"r_{identifier(str(c['name']))}"
            params[rname] = {"value": float(c["radius"]), "unit": "m", "description": f"radius of contact '{c['name']}'"}
            out["radius"] = rname
        for key in ("center", "axis", "point", "direction", "angle_name", "crown", "friction"):   # checked by the loader, in the link's frame
            if key in c:
                out[key] = c[key]
        if "axis" not in c and ln in own_axis and c["type"] in CONTACT_TYPES and "axis" in CONTACT_TYPES[c["type"]].fields:
            out["axis"] = _vec(own_axis[ln])         # a wheel's axle is its URDF joint's, which now points up the tree
        if frame.get(ln) is not None:               # the link's frame moved by re-rooting: its points and axes follow
            for key in ("center", "point", "axis", "direction"):
                if key in c:
                    out[key] = _reframed(doc, ("contacts", k, key), out[key], frame[ln], key in ("center", "point"))
        contacts.append(out)
    model = {"name": ov.get("name", identifier(u.root.get("name", "robot"))),
             "description": ov.get("description", f"imported from {Path(urdf_path).name} (URDF)"),
             "parameters": params, "gravity": "g",
             "ground": ov.get("ground", {"up": "z", "forward": "x"}),
             "reference": ov.get("reference", ov.get("ground", {"up": "z", "forward": "x"})),
             "bodies": bodies, "contacts": contacts}
    mimics = mimic_couplings(u, [up[ln][1] for ln in order if ln != base], y_joints)
    if mimics or "couplings" in ov:
        if "couplings" in ov and not isinstance(ov["couplings"], list):
            doc.fail(("couplings",), "expected a list of couplings")
        model["couplings"] = mimics + list(ov.get("couplings") or [])
    for key in ("independent_velocities", "speed", "outputs", "nominal"):
        if key in ov:
            model[key] = ov[key]
    urdf_name, overlay_name = yaml_comment(Path(urdf_path).name), yaml_comment(Path(overlay_path).name)
    head = (f"# Imported by mmsgen import-urdf from {urdf_name} "
            f"(sha256 {hashlib.sha256(u.raw).hexdigest()[:16]}) and {overlay_name}.\n"
            "# Masses are parameters m_<link>, contact radii r_<contact>; mmsgen merges the fixed links.\n"
            + (f"# snap_angles {snap:g}: {n_snapped} rpy angles set to the multiple of pi/2 within {snap:g} rad "
               "of them.\n" if snap is not None else "")
            + "".join(f"# {urdf_name}: {yaml_comment(note)}.\n" for note in u.lenient))
    text = io.StringIO()
    # never an anchor and alias (&id001, *id001) for a value written twice (the ground as the
    # reference frame too): mmsgen's own loader refuses aliases, as untrusted YAML's bomb
    yaml.dump(model, text, Dumper=_PlainDumper, sort_keys=False, default_flow_style=None, width=110)
    return head + text.getvalue()


class _PlainDumper(yaml.SafeDumper):
    """PyYAML's safe emitter, with every repeated value written out in full."""

    def ignore_aliases(self, data):
        return True
