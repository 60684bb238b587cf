"""Load a model file (YAML) into a checked :class:`~mmsgen.model.schema.Model`.

Every problem is reported as a :class:`ModelError` carrying the file, line, column and field, so the
CLI can print one line and exit with status 2.  Checks: the YAML itself, unknown and duplicate keys,
the tree (a single root, known parents, no cycles), positive masses, symmetric positive definite
inertias that satisfy the triangle inequality, orthonormal joint rotations, unit axes, contacts on
known bodies. The mobility condition m < 6 + n (paper §2) needs the constraints' rank, so the
partition checks it (:func:`mmsgen.derivation.partition.check_mobility`).
"""
from __future__ import annotations

import hashlib
import os
import math
import re
import warnings
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import sympy as sp
import yaml

from mmsgen.model.contact_types import AXLE, CONTACT_TYPES, CROWN, LENGTH, POINT
from mmsgen.model import schemas
from mmsgen.model.configuration import (CouplingError, LoopError, default_solve_for, fd_column, generic_joint_angles, loop_chain, loop_functions, onto_closures)
from mmsgen.core.errors import ModelError, ModelWarning
from mmsgen.core.interface import DERIVED_GROUP, MACRO_GROUPS, macro_key
from mmsgen.model.errors import field_name
from mmsgen.core import layout
from mmsgen.core.files import FileProblem, read_bounded
from mmsgen.model.expr import ExprError, float_value, parse_expr
from mmsgen.model.fixed import merge_fixed
from mmsgen.model.validity import MAX_VALUE
from mmsgen.model.schema import Body, Contact, Coupling, Derived, Frame, Joint, Loop, Model, Output, Parameter

__all__ = ["ModelError", "load_model", "read_yaml"]

IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
RESERVED = {"t", "x", "y", "p", "u", "h", "E", "pi", "status", "work", "real", "int", "double",
            "float", "const", "return", "if", "else", "for", "while", "static", "void", "struct",
            "sizeof", "char", "long", "short", "signed", "unsigned", "auto", "register", "extern",
            "inline", "restrict", "case", "switch", "default", "break", "continue", "goto", "do",
            "enum", "union", "typedef", "volatile"}
AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1),
        "-x": (-1, 0, 0), "-y": (0, -1, 0), "-z": (0, 0, -1)}


class _Doc:
    """Plain data from YAML plus the source position of every node, addressed by a path."""

    def __init__(self, file: str):
        self.file = file
        self.marks: dict[tuple, tuple[int, int]] = {}

    def convert(self, node, path=()):
        self.marks[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
        if isinstance(node, yaml.MappingNode):
            out = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    self.fail(path, "mapping keys must be plain names", key_node)
                key = key_node.value
                if key in out:
                    self.fail(path + (key,), "duplicate key", key_node)
                out[key] = self.convert(value_node, path + (key,))
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.convert(v, path + (i,)) for i, v in enumerate(node.value)]
        return _scalar(node)

    def where(self, path):
        while path not in self.marks and path:
            path = path[:-1]
        return self.marks.get(path, (None, None))

    def error(self, path, message, node=None) -> ModelError:
        if node is not None:
            line, col = node.start_mark.line + 1, node.start_mark.column + 1
        else:
            line, col = self.where(tuple(path))
        return ModelError(self.file, line, col, field_name(path), message)

    def fail(self, path, message, node=None):
        raise self.error(path, message, node)


MAX_FIELD = MAX_VALUE   # a field's largest magnitude at the defaults (validity.MAX_VALUE: a 9e16 kg mass is a typo or a 1/0)
MAX_NODES = 100_000   # entries of a model or scenario file, counted as they are parsed


class _Loader(yaml.SafeLoader):
    """YAML 1.2's core schema and nothing else: no aliases (a 'billion laughs' file is refused
    before anything is expanded), no tags (!!binary, !!python/...), at most MAX_NODES entries, and
    the 1.2 scalars (1:30 is text, not 90; 017 is 17; yes is text, not true)."""
    yaml_implicit_resolvers: dict = {}

    def __init__(self, stream):
        super().__init__(stream)
        self.n_nodes = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed", event.start_mark)
        if getattr(event, "tag", None) is not None:
            raise yaml.composer.ComposerError(None, None, f"tags ({event.tag.replace('tag:yaml.org,2002:', '!!')}) "
                                              "are not allowed", event.start_mark)
        self.n_nodes += 1
        if self.n_nodes > MAX_NODES:
            raise yaml.composer.ComposerError(None, None, f"more than {MAX_NODES:,} entries", event.start_mark)
        return super().compose_node(parent, index)


for _tag, _pattern, _first in (
        ("bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
        ("int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
        ("float", r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
         "-+0123456789."),
        ("null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""])):
    _Loader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}", re.compile(_pattern), list(_first))


def _scalar(node):
    """A scalar of YAML 1.2's core schema as Python."""
    value, kind = node.value, node.tag.rsplit(":", 1)[-1]
    if kind == "null":
        return None
    if kind == "bool":
        return value.lower() == "true"
    if kind == "int":
        return int(value[2:], 8) if value.startswith("0o") else int(value[2:], 16) if value.startswith("0x") \
            else int(value, 10)
    if kind == "float":
        low = value.lower().lstrip("+")
        return {".inf": math.inf, "-.inf": -math.inf, ".nan": math.nan}.get(low) or float(value)
    return value


def read_yaml(path: str | os.PathLike) -> tuple[_Doc, Any, bytes]:
    """Parse a YAML file; return the position index, the data and the raw bytes. The file must be
    a regular file of at most a megabyte, checked before it is read."""
    file = str(path)
    try:
        raw = read_bounded(path)
    except FileProblem as exc:
        raise ModelError(file, None, None, "", exc.reason) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ModelError(file, None, None, "", "file is not UTF-8 text") from None
    doc = _Doc(file)
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line, col = (mark.line + 1, mark.column + 1) if mark else (None, None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ModelError(file, line, col, "", f"invalid YAML: {problem}") from None
    except RecursionError:
        raise ModelError(file, None, None, "", "invalid YAML: nested too deeply") from None
    if node is None:
        raise ModelError(file, 1, 1, "", "file is empty")
    try:
        data = doc.convert(node)
    except RecursionError:
        raise ModelError(file, None, None, "", "invalid YAML: nested too deeply") from None
    except (yaml.YAMLError, ValueError, TypeError) as exc:
        raise ModelError(file, None, None, "", f"invalid YAML value: {exc}") from None
    return doc, data, raw


class _Reader:
    """Typed access to the YAML data with located errors."""

    def __init__(self, doc: _Doc, symbols: dict, strict_inertia: bool = False):
        self.doc = doc
        self.symbols = symbols
        self.strict_inertia = strict_inertia      # the triangle inequality an error, not a warning

    def fail(self, path, message):
        self.doc.fail(path, message)

    def warn(self, path, message):
        """A located warning (:class:`ModelWarning`): the file is accepted."""
        warnings.warn(ModelWarning(self.doc.error(path, message)), stacklevel=2)

    def mapping(self, value, path, allowed):
        """Keys that the schema cannot know (e.g. the model's own coordinate names)."""
        if not isinstance(value, dict):
            self.fail(path, f"expected a mapping, got {_kind(value)}")
        for key in value:
            if key not in allowed:
                self.fail(tuple(path) + (key,), f"unknown field (expected one of: {', '.join(allowed)})")
        return value

    def sequence(self, value, path, min_len=0, max_len=None):
        if not isinstance(value, list):
            self.fail(path, f"expected a list, got {_kind(value)}")
        if len(value) < min_len:
            self.fail(path, f"expected at least {min_len} entries")
        if max_len is not None and len(value) > max_len:
            self.fail(path, f"expected at most {max_len} entries")
        return value

    def name(self, value, path, what="name"):
        if not isinstance(value, str) or not IDENT.match(value):
            self.fail(path, f"{what} must be an identifier (letters, digits, _), got {value!r}")
        if len(value) > 64:
            self.fail(path, f"{what} is longer than 64 characters")
        if value in RESERVED:
            self.fail(path, f"'{value}' is a reserved name")
        return value

    def unique_name(self, value, path, seen: dict, what: str):
        """A name not yet in ``seen`` (name -> what it names), which records it."""
        name = self.name(value, path, f"{what} name")
        if name in seen:
            self.fail(path, f"duplicate {what} name '{name}'" if seen[name] == what
                      else f"name '{name}' is already used by a {seen[name]}")
        seen[name] = what
        return name

    def text(self, value, path):
        if value is None:
            return ""
        if not isinstance(value, (str, int, float)) or isinstance(value, bool):
            self.fail(path, f"expected text, got {_kind(value)}")
        return str(value)

    def expr(self, value, path):
        if isinstance(value, bool) or value is None or isinstance(value, (list, dict)):
            self.fail(path, f"expected a number or an expression, got {_kind(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            self.fail(path, "number is not finite")
        try:
            return parse_expr(value, self.symbols)
        except ExprError as exc:
            self.fail(path, str(exc))

    def vector(self, value, path):
        if isinstance(value, str) and value.strip() in AXES:
            return tuple(sp.Integer(c) for c in AXES[value.strip()])
        self.sequence(value, path, 3, 3)
        return tuple(self.expr(v, tuple(path) + (i,)) for i, v in enumerate(value))

    def matrix(self, value, path):
        self.sequence(value, path, 3, 3)
        rows = []
        for i, row in enumerate(value):
            self.sequence(row, tuple(path) + (i,), 3, 3)
            rows.append(tuple(self.expr(v, tuple(path) + (i, k)) for k, v in enumerate(row)))
        return tuple(rows)


def _one_macro_each(rd: _Reader, path, name: str, seen: dict, group: str) -> None:
    """Refuse a name that the emitted C's upper-case macros (<PREFIX>_<GROUP>_<NAME>) cannot tell
    from one already taken in the same group: ``seen`` maps an upper-case name to the name that took
    it, or to None for the layout's own names (the quaternion, the position and the pose), which no
    model name may take in any case."""
    key = macro_key(name)
    if key in seen and seen[key] != name:
        taken = seen[key]
        why = (f"is a name of the state's layout or of the reference body's pose ({', '.join(layout.POSE)}: "
               "initial values and outputs)" if taken is None else f"differs from '{taken}' only in case")
        rd.fail(path, f"'{name}' {why}: the emitted C's macro {group}_{key} would name both; choose another name")
    seen[key] = name


def _kind(value):
    if value is None:
        return "nothing"
    return {dict: "a mapping", list: "a list", str: "text", bool: "a boolean",
            int: "a number", float: "a number"}.get(type(value), type(value).__name__)


def _numeric(expr, values: dict) -> float:
    """The value of an expression of the parameters at ``values`` (symbol -> float), in floating
    point (one pass over its distinct nodes; an overflow or a division by zero is a ValueError,
    never a 9e16)."""
    return float_value(expr, values)          # an ExprError is a ValueError


def load_model(path: str | os.PathLike, parameters: dict | None = None) -> Model:
    """Read, parse and check a model file, one section of the file after the other. The checks that
    need the constraints' rank (the mobility condition) are the partition's
    (:func:`mmsgen.derivation.partition.check_mobility`, which :func:`mmsgen.api.load` runs).

    ``parameters`` (name -> number) replace the file's default values before any check, so other
    values (``-p`` on the command line) are checked exactly as the file's own are."""
    doc, data, raw = read_yaml(path)
    if isinstance(data, dict) and "model" in data and "bodies" not in data:
        _Reader(doc, {}).fail(("model",), "this is a scenario file, not a model file: run it with `mmsgen run`")
    schemas.check(doc, data, schemas.MODEL)
    rd = _Reader(doc, {}, strict_inertia=data.get("strict_inertia", False))
    name = rd.name(data["name"], ("name",), "model name")
    params, defaults = read_parameters(rd, data, parameters or {})
    derived = read_derived(rd, data, defaults)
    num = _evaluator(rd, defaults)
    gravity = read_gravity(rd, data, num)
    ground, reference = read_frame(rd, data, "ground", num), read_frame(rd, data, "reference", num)
    tree = read_bodies(rd, data, num)
    constraint_names: dict = {}                 # contacts and couplings share their row labels
    contacts = read_contacts(rd, data, tree, num, constraint_names)
    loops = read_loops(rd, data, tree, num, constraint_names)
    bodies, contacts, loops = merge_fixed(tree.bodies, contacts, loops)
    check_loop_bodies(rd, tree, loops)
    check_carriers(rd, tree, bodies, num, loops)
    independent = read_independent(rd, data, tree.velocity_names)
    speed, speed_scale = read_speed(rd, data, tree.velocity_names, independent, num)
    rd_out = _Reader(doc, {**rd.symbols, **tree.coordinates}, rd.strict_inertia)     # outputs and couplings may use the joints
    outputs = read_outputs(rd_out, data, tree)
    nominal = read_nominal(rd, data, tree, num)
    couplings = read_couplings(rd_out, data.get("couplings") or [], tree.coordinates, constraint_names, num,
                               defaults, nominal)
    model = Model(
        name=name, source=str(path), source_hash=hashlib.sha256(raw).hexdigest(),
        description=rd.text(data.get("description"), ("description",)),
        parameters=tuple(params), bodies=tuple(bodies), contacts=tuple(contacts),
        gravity=gravity, ground=ground, reference=reference,
        velocity_names=tuple(tree.velocity_names), independent=independent, speed=speed,
        outputs=tuple(outputs), nominal=nominal, couplings=couplings, loops=tuple(loops), speed_scale=speed_scale,
        derived=tuple(derived), strict_inertia=rd.strict_inertia,
        locations=dict(doc.marks),
    )
    model = complete_loops(rd, model)
    check_couplings_solvable(rd, model)
    return model


def read_parameters(rd: _Reader, data, overrides: dict) -> tuple[list, dict]:
    """The named parameters with their default values (numbers; expressions go in 'derived'), or
    the values of ``overrides`` where it names them."""
    parameters: list = []
    defaults: dict = {}
    seen_macros: dict = {}
    for pname, spec in data["parameters"].items():          # shapes, keys and sizes: schemas.MODEL
        ppath: tuple = ("parameters", pname)
        rd.name(pname, ppath, "parameter name")
        _one_macro_each(rd, ppath, pname, seen_macros, MACRO_GROUPS["p"])
        if isinstance(spec, dict):
            value_raw, vpath = spec["value"], ppath + ("value",)
            unit, desc = rd.text(spec.get("unit"), ppath + ("unit",)), rd.text(spec.get("description"), ppath + ("description",))
        else:
            value_raw, unit, desc, vpath = spec, "", "", ppath
        sym = sp.Symbol(pname, real=True)
        value_expr = rd.expr(value_raw, vpath)
        if value_expr.free_symbols:
            rd.fail(vpath, "a parameter's default must be a number (use 'derived' for expressions)")
        try:
            value = _numeric(value_expr, {})
        except (ValueError, TypeError):
            rd.fail(vpath, "a parameter's default must be a real number")
        for what, v in (("default value", value), ("the value given,", overrides.get(pname))):
            if v is not None and not abs(float(v)) <= MAX_VALUE:       # NaN and inf fail too
                rd.fail(vpath, f"{what} {float(v):.6g} is not a finite number of at most {MAX_VALUE:g} in magnitude")
        value = float(overrides.get(pname, value))
        parameters.append(Parameter(pname, sym, value, unit, desc))
        rd.symbols[pname] = sym
        defaults[sym] = sp.Float(value, 17)
    return parameters, defaults


def read_derived(rd: _Reader, data, defaults: dict) -> list[Derived]:
    """Derived quantities: expressions of the parameters and of earlier derived quantities. Each
    stays a symbol wherever it is named (a chain of them is linear in its length, however each
    link uses the one before); its value at the defaults joins ``defaults`` (symbol -> Float)."""
    out: list = []
    seen_macros: dict = {}
    values = {s: float(v) for s, v in defaults.items()}
    for dname, spec in (data.get("derived") or {}).items():
        dpath: tuple = ("derived", dname)
        rd.name(dname, dpath, "derived name")
        _one_macro_each(rd, dpath, dname, seen_macros, DERIVED_GROUP)
        if dname in rd.symbols:
            rd.fail(dpath, f"'{dname}' is already defined")
        if isinstance(spec, dict):
            spec, dpath = spec["expr"], dpath + ("expr",)
        expr = rd.expr(spec, dpath)
        try:
            values_k = _numeric(expr, values)
        except (ValueError, TypeError) as exc:
            rd.fail(dpath, f"does not evaluate to a real number with the default parameters ({exc})")
        sym = sp.Symbol(dname, real=True)
        values[sym] = values_k
        defaults[sym] = sp.Float(values_k, 17)
        rd.symbols[dname] = sym
        out.append(Derived(dname, sym, expr))
    return out


def _evaluator(rd: _Reader, defaults: dict):
    """num(expr, path, what): the value of an expression at the default parameters, or a located error."""
    values = {s: float(v) for s, v in defaults.items()}     # once, not per field

    def num(expr, path, what):
        try:
            v = _numeric(expr, values)                      # finite, or a ValueError saying why
        except (ValueError, TypeError) as exc:
            rd.fail(path, f"{what} does not evaluate to a real number with the default parameters ({exc})")
        if abs(v) > MAX_FIELD:
            rd.fail(path, f"{what} is {v:.3g} with the default parameters, beyond the range accepted "
                          f"(|value| <= {MAX_FIELD:g} in SI units: kg, m, kg m^2, rad)")
        return v
    return num


def read_gravity(rd: _Reader, data, num):
    gravity = rd.expr(data.get("gravity", 9.81), ("gravity",))
    if num(gravity, ("gravity",), "gravity") < 0:
        rd.fail(("gravity",), "gravity is the magnitude g >= 0 acting along -up")
    return gravity


def read_frame(rd: _Reader, data, key, num, default_up="z", default_forward="x") -> Frame:
    """The up and forward axes of the ground or of the reference body (and the ground's incline)."""
    spec = data.get(key) or {}
    up = rd.vector(spec.get("up", default_up), (key, "up"))
    fwd = rd.vector(spec.get("forward", default_forward), (key, "forward"))
    upv = np.array([num(c, (key, "up"), "up") for c in up])
    fv = np.array([num(c, (key, "forward"), "forward") for c in fwd])
    if abs(np.linalg.norm(upv) - 1) > 1e-9 or abs(np.linalg.norm(fv) - 1) > 1e-9 or abs(upv @ fv) > 1e-9:
        rd.fail((key,), "up and forward must be orthogonal unit vectors")
    incline = sp.Integer(0)
    if "incline" in spec:
        incline = rd.expr(spec["incline"], (key, "incline"))
        if not abs(num(incline, (key, "incline"), "incline")) < math.pi / 2:
            rd.fail((key, "incline"), "the incline must lie strictly between -pi/2 and pi/2 (rad)")
    return Frame(up, fwd, incline)


@dataclass
class _Tree:
    """The bodies in the paper's order (B0 first, each after its parent), with their names."""
    bodies: list
    index_of: dict          # body name -> index
    velocity_names: list    # eta0's components, then each moving joint's rate
    coordinates: dict       # joint coordinate name -> symbol
    paths: dict             # body name -> its entry's path in the file, for the checks after merging


def read_bodies(rd: _Reader, data, num) -> _Tree:
    """The tree: one root (B0), known parents, no cycle; then each body's joint, mass, centre of
    mass and inertia, checked."""
    seen_names: dict = {}
    entries = [(k, ("bodies", k), braw, rd.unique_name(braw["name"], ("bodies", k, "name"), seen_names, "body"))
               for k, braw in enumerate(data["bodies"])]
    order = _tree_order(rd, entries, seen_names)
    index_of = {e[3]: i for i, e in enumerate(order)}
    bodies: list = []
    velocity_names: list = []
    coordinates: dict = {}
    seen_coords: dict = {}
    state_macros = dict.fromkeys(macro_key(n) for n in layout.QUATERNION + layout.POSITION + layout.POSE)  # X_, INIT_
    for i, (k, bpath, braw, bname) in enumerate(order):
        parent = braw.get("parent")
        joint = None
        if parent is None:
            if "joint" in braw:
                rd.fail(bpath + ("joint",), "the reference body has no joint (it moves freely on SE(3))")
            vn = braw.get("velocity_names", ["V0x", "V0y", "V0z", "Omega0x", "Omega0y", "Omega0z"])
            velocity_names[:0] = [rd.name(v, bpath + ("velocity_names", j), "velocity name") for j, v in enumerate(vn)]
            for j, v in enumerate(vn):
                _one_macro_each(rd, bpath + ("velocity_names", j), v, state_macros, MACRO_GROUPS["x"])
        else:
            if "velocity_names" in braw:
                rd.fail(bpath + ("velocity_names",), "only the reference body names its velocity components")
            if "joint" not in braw:
                rd.fail(bpath + ("joint",), "missing required field")
            joint = _joint(rd, braw["joint"], bpath + ("joint",), num)
            for key, nm in (() if joint.type == "fixed" else (("coordinate", joint.coordinate), ("rate", joint.rate))):
                if nm in seen_coords or nm in rd.symbols or nm in seen_names:
                    rd.fail(bpath + ("joint", key), f"name '{nm}' is already used")
                _one_macro_each(rd, bpath + ("joint", key), nm, state_macros, MACRO_GROUPS["x"])
                seen_coords[nm] = True
            if joint.type != "fixed":
                velocity_names.append(joint.rate)
                coordinates[joint.coordinate] = sp.Symbol(joint.coordinate, real=True)
        mass = rd.expr(braw["mass"], bpath + ("mass",))
        m_val = num(mass, bpath + ("mass",), "mass")
        com = rd.vector(braw.get("com", [0, 0, 0]), bpath + ("com",))
        for j, c in enumerate(com):
            num(c, bpath + ("com", j), "com")
        inertia = rd.matrix(braw["inertia"], bpath + ("inertia",))
        massless_frame = m_val == 0 and all(num(c, bpath + ("inertia",), "inertia") == 0 for row in inertia for c in row)
        if massless_frame:  # a frame (a sensor mount): merged into its carrier, which is checked then
            pass
        elif not m_val > 0:
            rd.fail(bpath + ("mass",), f"mass must be positive, got {m_val:g}")
        else:
            _check_inertia(rd, inertia, bpath + ("inertia",), num)
        bodies.append(Body(bname, i, None if parent is None else index_of[parent], joint, mass, com, inertia))
    if len(set(velocity_names)) != len(velocity_names):
        rd.fail(("bodies",), "velocity names must be distinct")
    return _Tree(bodies, index_of, velocity_names, coordinates, {e[3]: e[1] for e in order})


def check_carriers(rd: _Reader, tree: _Tree, merged: list, num, loops=()) -> None:
    """After the fixed joints are merged: every body that moves carries mass and an inertia the
    loader accepts. A massless frame welded to a body is fine, and so is a massless link that moves
    bodies with mass (a spherical shoulder written as three revolute joints: its two inner links
    are massless, as a spherical joint's are) or that carries a loop's point, which moves the body
    holding it (SymBRiM's pedalling rider: massless cranks carry the pedals the feet hold); a
    massless body that moves nothing is not."""
    own = {b.name: b for b in tree.bodies}
    massive = {i for lp in loops for i in (lp.body, lp.other)}   # bodies with mass at or below them, or a loop
    for b in reversed(merged):
        if b.index in massive or num(b.mass, (), "mass") > 0:
            massive.add(b.index)
            if b.parent is not None:
                massive.add(b.parent)
    for b in merged:
        if b.mass == own[b.name].mass and b.inertia == own[b.name].inertia and num(b.mass, (), "mass") > 0:
            continue            # nothing welded to it: already checked as written
        path = tree.paths[b.name]
        m_val = num(b.mass, path + ("mass",), "mass")
        if m_val == 0 and b.parent is not None and b.index in massive and \
                all(num(c, path + ("inertia",), "inertia") == 0 for row in own[b.name].inertia for c in row):
            continue            # a massless link carrying bodies with mass
        if not m_val > 0:
            rd.fail(path + ("mass",), f"mass must be positive, got {m_val:g}"
                    + (" (with the bodies fixed to it)" if b.mass != own[b.name].mass else ""))
        _check_inertia(rd, b.inertia, path + ("inertia",), num)


def _tree_order(rd: _Reader, entries, seen_names) -> list:
    """The bodies' entries in topological order (B0 first, then towards the tips; stable in file order)."""
    roots = [e for e in entries if e[2].get("parent") is None]
    if len(roots) != 1:
        where = roots[1][1] if len(roots) > 1 else ("bodies",)
        rd.fail(where, f"exactly one body (the reference body B0) must have no parent, found {len(roots)}")
    for k, bpath, braw, bname in entries:
        parent = braw.get("parent")
        if parent is not None:
            if not isinstance(parent, str) or parent not in seen_names:
                rd.fail(bpath + ("parent",), f"unknown parent body {parent!r} (bodies: {', '.join(seen_names)})")
            if parent == bname:
                rd.fail(bpath + ("parent",), "a body cannot be its own parent")
    order, placed = [], set()
    remaining = list(entries)
    while remaining:
        progress = False
        for e in list(remaining):
            parent = e[2].get("parent")
            if parent is None or parent in placed:
                order.append(e)
                placed.add(e[3])
                remaining.remove(e)
                progress = True
        if not progress:
            e = remaining[0]
            rd.fail(e[1] + ("parent",), f"the parent links form a cycle through body '{e[3]}'")
    return order


def read_contacts(rd: _Reader, data, tree: _Tree, num, constraint_names: dict) -> list:
    """The contacts: each on a known body, its fields read and checked by the kind its contact
    model declares (mmsgen.model.contact_types.CONTACT_TYPES)."""
    contacts = []
    for k, craw in enumerate(data.get("contacts") or []):
        cpath = ("contacts", k)
        cname = rd.unique_name(craw["name"], cpath + ("name",), constraint_names, "contact")
        cbody = craw["body"]
        if cbody not in tree.index_of:
            rd.fail(cpath + ("body",), f"unknown body {cbody!r} (bodies: {', '.join(tree.index_of)})")
        bi = tree.index_of[cbody]
        cdata: dict = {}
        for fname, kind in CONTACT_TYPES[craw["type"]].fields.items():
            value = _contact_field(rd, craw, cpath + (fname,), fname, kind, cdata, tree.bodies[bi], num)
            if value is not None:
                cdata[fname] = value
        angle = craw.get("angle_name", f"psi_{cname}")
        rd.name(angle, cpath + ("angle_name",), "angle name")
        mu = craw.get("friction")
        if mu is not None and not (isinstance(mu, (int, float)) and not isinstance(mu, bool) and 0 < mu < 1e6):
            rd.fail(cpath + ("friction",), "friction must be a positive number (a Coulomb coefficient)")
        contacts.append(Contact(cname, craw["type"], bi, cdata, angle, None if mu is None else float(mu)))
    return contacts


def _contact_field(rd: _Reader, craw, path, fname, kind, cdata, body, num):
    """One field of a contact, by its declared kind (None: absent and without a default)."""
    if kind == LENGTH:
        value = rd.expr(craw[fname], path)
        if not num(value, path, fname) > 0:
            rd.fail(path, f"{fname} must be positive")
        return value
    if kind == CROWN:                 # a toroidal tyre's crown radius, below the wheel's
        value = rd.expr(craw[fname], path)
        crown = num(value, path, "crown")
        if not 0 <= crown < num(cdata["radius"], path[:-1] + ("radius",), "radius"):
            rd.fail(path, "crown radius must be at least 0 and below the wheel radius")
        return value
    if kind == POINT:
        return rd.vector(craw.get(fname, [0, 0, 0]), path)
    if kind == AXLE and fname not in craw:        # default: the axle is the axis of the body's joint
        if body.joint is not None and body.joint.type == "fixed":
            rd.fail(path, f"body '{body.name}' is welded by a fixed joint, which has no axis to default to: "
                          f"give the {fname}")
        return body.joint.axis if body.joint else (sp.Integer(0),) * 2 + (sp.Integer(1),)
    value = rd.vector(craw[fname], path)          # AXLE given, or UNIT (required by the schema)
    v = np.array([num(c, path, fname) for c in value])
    if abs(np.linalg.norm(v) - 1) > 1e-9:
        rd.fail(path, f"{fname} must be a unit vector")
    return value


def read_independent(rd: _Reader, data, velocity_names) -> tuple | None:
    """The declared independent velocities (None: 'auto', chosen by the partition)."""
    raw = data.get("independent_velocities", "auto")
    if raw == "auto":
        return None
    independent = []
    for j, v in enumerate(raw):
        if v not in velocity_names:
            rd.fail(("independent_velocities", j), f"unknown velocity {v!r} (velocities: {', '.join(velocity_names)})")
        if v in independent:
            rd.fail(("independent_velocities", j), f"velocity {v!r} listed twice")
        independent.append(v)
    return tuple(independent)


def read_speed(rd: _Reader, data, velocity_names, independent, num) -> tuple:
    """The velocity that gives the forward speed, and its scale ({velocity: V, scale: k}: k V)."""
    spath: tuple = ("speed",)
    speed, speed_scale = data.get("speed"), sp.Integer(1)
    if isinstance(speed, dict):
        if "scale" in speed:
            speed_scale = rd.expr(speed["scale"], spath + ("scale",))
            k = num(speed_scale, spath + ("scale",), "the speed's scale")
            if k == 0 or abs(k) > 1e12:
                rd.fail(spath + ("scale",), "the speed's scale must be a nonzero number of sensible size")
        speed, spath = speed["velocity"], spath + ("velocity",)
    if speed is not None and speed not in velocity_names:
        rd.fail(spath, f"unknown velocity {speed!r} (velocities: {', '.join(velocity_names)})")
    if speed is not None and independent is not None and speed not in independent:
        rd.fail(spath, f"the speed {speed!r} must be one of the independent velocities")
    return speed, speed_scale


def read_outputs(rd: _Reader, data, tree: _Tree) -> list:
    """Named outputs: expressions of the parameters and the joint coordinates."""
    outputs = []
    for oname, spec in (data.get("outputs") or {}).items():
        opath: tuple = ("outputs", oname)
        rd.name(oname, opath, "output name")
        if oname in tree.velocity_names or oname in tree.coordinates:
            rd.fail(opath, f"'{oname}' is already a state name")
        unit = desc = ""
        if isinstance(spec, dict):
            unit, desc = rd.text(spec.get("unit"), opath + ("unit",)), rd.text(spec.get("description"), opath + ("description",))
            spec, opath = spec["expr"], opath + ("expr",)
        outputs.append(Output(oname, rd.expr(spec, opath), unit, desc))
    return outputs


def read_nominal(rd: _Reader, data, tree: _Tree, num) -> dict:
    """Nominal joint angles (linearisation, initial states); 0 for those not given."""
    raw = data.get("nominal") or {}
    rd.mapping(raw, ("nominal",), list(tree.coordinates))
    return {c: num(rd.expr(v, ("nominal", c)), ("nominal", c), "nominal value") for c, v in raw.items()}


def check_couplings_solvable(rd: _Reader, model: Model):
    """Each coupling must be solvable for its follower at the generic configuration where the rank
    of the constraints is taken (every joint 0.1 to 0.3 off nominal)."""
    if not model.couplings and not model.loops:
        return
    try:
        with np.errstate(all="ignore"):
            generic_joint_angles(model)
    except LoopError as exc:
        lp = model.loops[exc.index]
        rd.fail(("loops", exc.index), f"the loop '{lp.name}' {exc} at the generic configuration where the rank is "
                                      f"taken (each joint 0.1 to 0.3 off nominal) by adjusting "
                                      f"{', '.join(lp.solve_for)}")
    except CouplingError as exc:
        cp = model.couplings[exc.index]
        rd.fail(("couplings", exc.index, "constraint"),
                f"the constraint {exc} at the generic configuration where the rank is taken (each joint 0.1 to "
                f"0.3 off nominal); '{cp.follower}' cannot follow it there")
    except (ValueError, TypeError, ZeroDivisionError, OverflowError, FloatingPointError, np.linalg.LinAlgError):
        pass      # the partition's checks say what is wrong


def read_loops(rd: _Reader, data, tree: _Tree, num, constraint_names: dict) -> list:
    """The loop closures between bodies (mmsgen.derivation.loops): two known, distinct bodies, a point of each,
    for a hinge a unit axis of each, and the coordinates that close it (checked once the model
    is whole: :func:`complete_loops`)."""
    loops = []
    for k, raw in enumerate(data.get("loops") or []):
        lpath = ("loops", k)
        name = rd.unique_name(raw["name"], lpath + ("name",), constraint_names, "loop")
        ends = []
        for key in ("body", "other"):
            if raw[key] not in tree.index_of:
                rd.fail(lpath + (key,), f"unknown body {raw[key]!r} (bodies: {', '.join(tree.index_of)})")
            ends.append(tree.index_of[raw[key]])
        if ends[0] == ends[1]:
            rd.fail(lpath + ("other",), f"a loop joins two bodies: '{raw['other']}' is its body too")
        points = [rd.vector(raw.get(key, [0, 0, 0]), lpath + (key,)) for key in ("point", "other_point")]
        for key, pt in zip(("point", "other_point"), points):
            for i, c in enumerate(pt):
                num(c, lpath + (key, i), key)
        axes: list = [None, None]
        normals: tuple = ()
        if raw["type"] == "hinge":
            for i, key in enumerate(("axis", "other_axis")):
                axes[i] = rd.vector(raw[key], lpath + (key,))
                v = np.array([num(c, lpath + (key,), key) for c in axes[i]])
                if abs(np.linalg.norm(v) - 1) > 1e-9:
                    rd.fail(lpath + (key,), f"{key} must be a unit vector")
            normals = _normals(axes[1], [num(c, lpath + ("other_axis",), "other_axis") for c in axes[1]])
        solve = []
        for j, c in enumerate(raw.get("solve_for") or []):
            if c not in tree.coordinates:
                rd.fail(lpath + ("solve_for", j), f"unknown joint coordinate {c!r} "
                                                  f"(coordinates: {', '.join(tree.coordinates) or 'none'})")
            if c in solve:
                rd.fail(lpath + ("solve_for", j), f"'{c}' is listed twice")
            solve.append(c)
        loops.append(Loop(name, raw["type"], ends[0], points[0], ends[1], points[1], axes[0], axes[1], normals,
                          tuple(solve), rd.text(raw.get("description"), lpath + ("description",))))
    return loops


def _normals(axis, values) -> tuple:
    """Two unit vectors normal to a unit ``axis`` (and to each other): axis x e_k normalised, for the
    coordinate axis e_k least along it, then axis times that."""
    k = int(np.argmin(np.abs(values)))
    e = [sp.Integer(int(i == k)) for i in range(3)]
    c = [axis[1] * e[2] - axis[2] * e[1], axis[2] * e[0] - axis[0] * e[2], axis[0] * e[1] - axis[1] * e[0]]
    n = sp.sqrt(sum(x * x for x in c))
    w1 = tuple(sp.simplify(x / n) for x in c)
    w2 = tuple(sp.simplify(x) for x in (axis[1] * w1[2] - axis[2] * w1[1], axis[2] * w1[0] - axis[0] * w1[2],
                                         axis[0] * w1[1] - axis[1] * w1[0]))
    return (w1, w2)


def check_loop_bodies(rd: _Reader, tree: _Tree, loops: list) -> None:
    """After fixed joints are merged, a loop's two bodies must still be two."""
    for k, lp in enumerate(loops):
        if lp.body == lp.other:
            rd.fail(("loops", k, "other"), "the loop's two bodies are welded together by fixed joints: there is "
                                           "no joint between them for the loop to close")


def complete_loops(rd: _Reader, model: Model) -> Model:
    """Each loop's coordinates to solve (given, or :func:`default_solve_for`), checked: on the chain
    between its bodies, enough to close it, the chain left some motion, and closable from the
    nominal joint angles."""
    if not model.loops:
        return model
    taken = {cp.follower for cp in model.couplings} | {c for lp in model.loops for c in lp.solve_for}
    loops = list(model.loops)
    coords = list(model.coordinates)
    for k, lp in enumerate(loops):
        lpath = ("loops", k)
        for j, c in enumerate(lp.solve_for):
            if c in {cp.follower for cp in model.couplings} or any(c in o.solve_for for o in loops[:k]):
                rd.fail(lpath + ("solve_for", j), f"'{c}' is already solved by another coupling or loop")
        chain = loop_chain(model, lp)
        names = [model.bodies[j].joint.coordinate for j in chain]
        for j, c in enumerate(lp.solve_for):
            if c not in names:
                rd.fail(lpath + ("solve_for", j), f"'{c}' is not a joint between '{model.bodies[lp.body].name}' and "
                                                  f"'{model.bodies[lp.other].name}' (those are: {', '.join(names)})")
        one = replace(model, loops=(lp,))
        try:
            with np.errstate(all="ignore"):
                residuals = loop_functions(one)
                r0 = np.array([model.nominal.get(c, 0.0) for c in coords])
                J = np.column_stack([fd_column(residuals, r0, coords.index(c)) for c in names])
        except (ValueError, TypeError, ZeroDivisionError, OverflowError):
            rd.fail(lpath, f"the loop '{lp.name}' is not defined at the nominal joint angles")
        rank = np.linalg.matrix_rank(J, tol=1e-7) if names else 0
        if rank >= len(names):
            rd.fail(lpath, f"the loop '{lp.name}' is over-constrained: its {lp.n_rows} rows lock all "
                           f"{len(names)} joints between '{model.bodies[lp.body].name}' and "
                           f"'{model.bodies[lp.other].name}' ({', '.join(names) or 'none'}), leaving the chain no "
                           "motion: weld those bodies with a fixed joint, or free a joint")
        if not lp.solve_for:
            lp = loops[k] = replace(lp, solve_for=default_solve_for(replace(model, loops=tuple(loops)), k, taken))
            taken |= set(lp.solve_for)
        have = np.linalg.matrix_rank(J[:, [names.index(c) for c in lp.solve_for]], tol=1e-7) if lp.solve_for else 0
        if have < rank:
            rd.fail(lpath + ("solve_for",), f"the loop '{lp.name}' needs {rank} of the coordinates "
                                            f"{', '.join(names)} to close; {', '.join(lp.solve_for) or 'none'} "
                                            f"give{'s' if len(lp.solve_for) == 1 else ''} {have}")
        if len(lp.solve_for) > rank:
            rd.fail(lpath + ("solve_for",), f"the loop '{lp.name}' fixes {rank} coordinate{'s' if rank != 1 else ''} "
                                            f"of its chain, but solve_for lists {len(lp.solve_for)} "
                                            f"({', '.join(lp.solve_for)}): keep {rank}, the others stay free")
    model = replace(model, loops=tuple(loops))
    try:
        with np.errstate(all="ignore"):
            onto_closures(model, [model.nominal.get(c, 0.0) for c in coords])
    except LoopError as exc:
        lp = model.loops[exc.index]
        rd.fail(("loops", exc.index), f"the loop '{lp.name}' {exc} from the nominal joint angles by adjusting "
                                      f"{', '.join(lp.solve_for)}: check the points it joins and give nominal angles near "
                                      "a closed configuration")
    except CouplingError:
        pass                # check_couplings_solvable names it
    return model


def read_couplings(rd: _Reader, raw, coord_symbols, constraint_names, num, defaults, nominal) -> tuple:
    """The holonomic relations between joint coordinates: each names a coordinate of the model as
    its follower, on which its constraint must depend (at the nominal configuration, so that the
    projection can solve for it)."""
    out: list = []
    for k, craw in enumerate(raw):
        cpath = ("couplings", k)
        cname = rd.unique_name(craw["name"], cpath + ("name",), constraint_names, "coupling")
        follower = craw["follower"]
        if follower not in coord_symbols:
            rd.fail(cpath + ("follower",), f"unknown joint coordinate {follower!r} "
                                           f"(coordinates: {', '.join(coord_symbols) or 'none'})")
        if follower in {c.follower for c in out}:
            rd.fail(cpath + ("follower",), f"coordinate '{follower}' already follows another coupling")
        phi = rd.expr(craw["constraint"], cpath + ("constraint",))
        if not phi.free_symbols & set(coord_symbols.values()):
            rd.fail(cpath + ("constraint",), "the constraint must depend on joint coordinates")
        at_nominal = {s: sp.Float(nominal.get(c, 0.0), 17) for c, s in coord_symbols.items()}
        at_nominal.update(defaults)
        slope = num(sp.diff(phi, coord_symbols[follower]).xreplace(at_nominal), cpath + ("constraint",),
                    f"the derivative of the constraint with respect to '{follower}' at the nominal joint angles")
        num(phi.xreplace(at_nominal), cpath + ("constraint",), "the constraint at the nominal joint angles")
        if abs(slope) < 1e-9:
            rd.fail(cpath + ("follower",), f"the constraint does not vary with '{follower}' at the nominal "
                                           "configuration, so it cannot determine it")
        out.append(Coupling(cname, follower, phi, rd.text(craw.get("description"), cpath + ("description",))))
    return tuple(out)


def _joint(rd: _Reader, raw, path, num) -> Joint:
    fixed = raw["type"] == "fixed"      # the fields of each joint type: schemas.JOINT
    origin = rd.vector(raw.get("origin", [0, 0, 0]), path + ("origin",))
    for j, c in enumerate(origin):
        num(c, path + ("origin", j), "origin")
    rotation = rd.matrix(raw.get("rotation", [[1, 0, 0], [0, 1, 0], [0, 0, 1]]), path + ("rotation",))
    R = np.array([[num(c, path + ("rotation",), "rotation") for c in row] for row in rotation])
    if np.max(np.abs(R.T @ R - np.eye(3))) > 1e-9 or np.linalg.det(R) < 0:
        rd.fail(path + ("rotation",), "rotation must be a proper orthonormal matrix (columns: the child's axes in the parent frame)")
    if fixed:           # welded to the parent: merged into it (model/fixed.py), no coordinate
        return Joint("fixed", "", "", origin, rotation, (sp.Integer(0), sp.Integer(0), sp.Integer(1)))
    coord = rd.name(raw["coordinate"], path + ("coordinate",), "coordinate name")
    rate = rd.name(raw.get("rate", coord + "dot"), path + ("rate",), "rate name")
    axis = rd.vector(raw.get("axis", "z"), path + ("axis",))
    av = np.array([num(c, path + ("axis",), "axis") for c in axis])
    if abs(np.linalg.norm(av) - 1) > 1e-9:
        rd.fail(path + ("axis",), "axis must be a unit vector")
    stiffness, rest, damping = sp.Integer(0), sp.Integer(0), sp.Integer(0)
    if "spring" in raw:
        spath = path + ("spring",)
        stiffness = rd.expr(raw["spring"]["stiffness"], spath + ("stiffness",))
        if not num(stiffness, spath + ("stiffness",), "stiffness") >= 0:
            rd.fail(spath + ("stiffness",), "a spring's stiffness must be >= 0")
        rest = rd.expr(raw["spring"].get("rest", 0), spath + ("rest",))
        num(rest, spath + ("rest",), "rest angle")
    if "damper" in raw:
        damping = rd.expr(raw["damper"], path + ("damper",))
        if not num(damping, path + ("damper",), "damping") >= 0:
            rd.fail(path + ("damper",), "a damper's coefficient must be >= 0")
    return Joint(raw["type"], coord, rate, origin, rotation, axis, stiffness, rest, damping)


def _check_inertia(rd: _Reader, inertia, path, num):
    I = np.array([[num(c, path + (i, k), "inertia") for k, c in enumerate(row)] for i, row in enumerate(inertia)])
    if np.max(np.abs(I - I.T)) > 1e-12 * max(1.0, np.max(np.abs(I))):
        rd.fail(path, "inertia tensor must be symmetric")
    w = np.linalg.eigvalsh(I)
    if not w[0] > 0:
        rd.fail(path, f"inertia tensor must be positive definite (principal moments {', '.join(f'{v:g}' for v in w)})")
    tol = 1e-12 * w[-1]
    if w[0] + w[1] < w[2] - tol:
        said = (f"principal moments {', '.join(f'{v:g}' for v in w)} violate the triangle inequality "
                "(I1 + I2 >= I3)")
        if rd.strict_inertia:
            rd.fail(path, said)
        rd.warn(path, said + ": no rigid body has them, though the dynamics only need a positive-definite "
                      "inertia (a measurement's error?); strict_inertia: true refuses them")
    for i, row in enumerate(inertia):
        for k, c in enumerate(row[i + 1:], start=i + 1):
            other = inertia[k][i]
            if c != other and sp.simplify(c - other) != 0:
                rd.fail(path + (i, k), "inertia tensor must be symmetric for every parameter value")
