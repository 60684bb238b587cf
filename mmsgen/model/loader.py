"""Load a model file (YAML) into a checked :class:`~mmsgen.model.schema.Model`.

Every problem is reported as a :class:`ModelError` carrying the file, line, column and field, so the
CLI can print one line and exit with status 2.  Checks: the YAML itself, unknown and duplicate keys,
the tree (a single root, known parents, no cycles), positive masses, symmetric positive definite
inertias that satisfy the triangle inequality, orthonormal joint rotations, unit axes, contacts on
known bodies, and the mobility condition m < 6 + n (paper §2).
"""
from __future__ import annotations

import hashlib
import math
import re
from pathlib import Path

import numpy as np
import sympy as sp
import yaml

from .expr import ExprError, parse_expr
from . import schemas
from .fixed import merge_fixed
from .schema import Body, Contact, Coupling, Frame, Joint, Model, Output, Parameter

IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
RESERVED = {"t", "x", "y", "p", "u", "h", "E", "pi", "status", "work", "real", "int", "double",
            "float", "const", "return", "if", "else", "for", "while", "static", "void", "struct",
            "sizeof", "char", "long", "short", "signed", "unsigned", "auto", "register", "extern",
            "inline", "restrict", "case", "switch", "default", "break", "continue", "goto", "do",
            "enum", "union", "typedef", "volatile"}
AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1),
        "-x": (-1, 0, 0), "-y": (0, -1, 0), "-z": (0, 0, -1)}
CONTACT_ROWS = {"disc_wheel": 3, "toroidal_wheel": 3, "sphere": 3, "skate": 2, "point_support": 1}
WHEELS = ("disc_wheel", "toroidal_wheel")


class ModelError(Exception):
    """A problem in a model file, located at file:line:column and a field path."""

    def __init__(self, file: str, line: int | None, column: int | None, field: str, message: str):
        self.file, self.line, self.column, self.field, self.message = file, line, column, field, message
        super().__init__(str(self))

    def __str__(self):
        where = self.file
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return f"{where}: {self.field}: {self.message}" if self.field else f"{where}: {self.message}"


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
        return yaml.SafeLoader.construct_object(_SCALAR_LOADER, node)

    def where(self, path):
        while path not in self.marks and path:
            path = path[:-1]
        return self.marks.get(path, (None, None))

    def fail(self, path, message, node=None):
        if node is not None:
            line, col = node.start_mark.line + 1, node.start_mark.column + 1
        else:
            line, col = self.where(tuple(path))
        raise ModelError(self.file, line, col, field_name(path), message)


_SCALAR_LOADER = yaml.SafeLoader("")


def field_name(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def read_yaml(path: str | Path) -> tuple[_Doc, object, bytes]:
    """Parse a YAML file; return the position index, the data and the raw bytes."""
    file = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ModelError(file, None, None, "", f"cannot read file: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ModelError(file, None, None, "", "file is not UTF-8 text") from None
    doc = _Doc(file)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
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

    def __init__(self, doc: _Doc, symbols: dict):
        self.doc = doc
        self.symbols = symbols

    def fail(self, path, message):
        self.doc.fail(path, message)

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


def _kind(value):
    if value is None:
        return "nothing"
    return {dict: "a mapping", list: "a list", str: "text", bool: "a boolean",
            int: "a number", float: "a number"}.get(type(value), type(value).__name__)


def _numeric(expr, values: dict) -> float:
    """The value of an expression of the parameters at ``values`` (exact-node replacement, then a
    float evaluation: .subs is 100x slower and the loader evaluates every field)."""
    expr = sp.sympify(expr)
    if expr.free_symbols:
        expr = expr.xreplace(values)
        if expr.free_symbols:
            raise ValueError("free symbols left")
    val = complex(sp.N(expr, 17))
    if abs(val.imag) > 1e-12 * max(1.0, abs(val.real)):
        raise ValueError("complex value")
    return val.real


def load_model(path: str | Path) -> Model:
    """Read, parse and check a model file."""
    doc, data, raw = read_yaml(path)
    schemas.check(doc, data, schemas.MODEL)
    symbols: dict[str, sp.Symbol] = {}
    rd = _Reader(doc, symbols)
    name = rd.name(data["name"], ("name",), "model name")

    # -- parameters ------------------------------------------------------------------------------
    params_raw = data["parameters"]          # shapes, keys and sizes: schemas.MODEL
    parameters = []
    defaults: dict[sp.Symbol, sp.Expr] = {}
    for pname, spec in params_raw.items():
        ppath = ("parameters", pname)
        rd.name(pname, ppath, "parameter name")
        if isinstance(spec, dict):
            value_raw, unit, desc = spec["value"], rd.text(spec.get("unit"), ppath + ("unit",)), rd.text(spec.get("description"), ppath + ("description",))
            vpath = ppath + ("value",)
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
        if not math.isfinite(value) or abs(value) > 1e12:
            rd.fail(vpath, f"default value {value} is not a finite number of sensible size")
        parameters.append(Parameter(pname, sym, value, unit, desc))
        symbols[pname] = sym
        defaults[sym] = sp.Float(value, 17)

    # -- derived quantities: expressions of parameters, substituted everywhere ---------------------
    derived_raw = data.get("derived") or {}
    for dname, spec in derived_raw.items():
        dpath = ("derived", dname)
        rd.name(dname, dpath, "derived name")
        if dname in symbols:
            rd.fail(dpath, f"'{dname}' is already defined")
        if isinstance(spec, dict):
            spec, dpath = spec["expr"], dpath + ("expr",)
        symbols[dname] = rd.expr(spec, dpath)

    def num(expr, path, what):
        try:
            v = _numeric(expr, defaults)
        except (ValueError, TypeError):
            rd.fail(path, f"{what} does not evaluate to a real number with the default parameters")
        if not math.isfinite(v):
            rd.fail(path, f"{what} is not finite with the default parameters")
        return v

    # -- gravity and frames -------------------------------------------------------------------------
    gravity = rd.expr(data.get("gravity", 9.81), ("gravity",))
    g_val = num(gravity, ("gravity",), "gravity")
    if g_val < 0:
        rd.fail(("gravity",), "gravity is the magnitude g >= 0 acting along -up")

    def frame(key, default_up="z", default_forward="x"):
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

    ground = frame("ground")
    reference = frame("reference")

    # -- bodies ----------------------------------------------------------------------------------------
    bodies_raw = data["bodies"]
    entries = []
    seen_names, seen_coords = {}, {}
    for k, braw in enumerate(bodies_raw):
        bpath = ("bodies", k)
        bname = rd.unique_name(braw["name"], bpath + ("name",), seen_names, "body")
        entries.append((k, bpath, braw, bname))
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
    # topological order (paper: B0 first, then towards the tips; stable in file order)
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
    index_of = {e[3]: i for i, e in enumerate(order)}

    bodies = []
    velocity_names: list[str] = []
    coord_symbols = {}
    for i, (k, bpath, braw, bname) in enumerate(order):
        parent = braw.get("parent")
        joint = None
        if parent is None:
            if "joint" in braw:
                rd.fail(bpath + ("joint",), "the reference body has no joint (it moves freely on SE(3))")
            vn = braw.get("velocity_names", ["V0x", "V0y", "V0z", "Omega0x", "Omega0y", "Omega0z"])
            velocity_names[:0] = [rd.name(v, bpath + ("velocity_names", j), "velocity name") for j, v in enumerate(vn)]
        else:
            if "velocity_names" in braw:
                rd.fail(bpath + ("velocity_names",), "only the reference body names its velocity components")
            if "joint" not in braw:
                rd.fail(bpath + ("joint",), "missing required field")
            joint = _joint(rd, braw["joint"], bpath + ("joint",), num)
            for key, nm in (() if joint.type == "fixed" else (("coordinate", joint.coordinate), ("rate", joint.rate))):
                if nm in seen_coords or nm in symbols or nm in seen_names:
                    rd.fail(bpath + ("joint", key), f"name '{nm}' is already used")
                seen_coords[nm] = True
            if joint.type != "fixed":
                velocity_names.append(joint.rate)
                coord_symbols[joint.coordinate] = sp.Symbol(joint.coordinate, real=True)
        mass = rd.expr(braw["mass"], bpath + ("mass",))
        m_val = num(mass, bpath + ("mass",), "mass")
        if not m_val > 0:
            rd.fail(bpath + ("mass",), f"mass must be positive, got {m_val:g}")
        com = rd.vector(braw.get("com", [0, 0, 0]), bpath + ("com",))
        for j, c in enumerate(com):
            num(c, bpath + ("com", j), "com")
        inertia = rd.matrix(braw["inertia"], bpath + ("inertia",))
        _check_inertia(rd, inertia, bpath + ("inertia",), num)
        bodies.append(Body(bname, i, None if parent is None else index_of[parent], joint, mass, com, inertia))
    if len(set(velocity_names)) != len(velocity_names):
        rd.fail(("bodies",), "velocity names must be distinct")

    # -- contacts ---------------------------------------------------------------------------------------
    contacts = []
    contacts_raw = data.get("contacts") or []
    constraint_names = {}                       # contacts and couplings share their row labels
    for k, craw in enumerate(contacts_raw):     # which model takes which field: schemas.MODEL
        cpath = ("contacts", k)
        cname = rd.unique_name(craw["name"], cpath + ("name",), constraint_names, "contact")
        ctype = craw["type"]
        cbody = craw["body"]
        if cbody not in index_of:
            rd.fail(cpath + ("body",), f"unknown body {cbody!r} (bodies: {', '.join(index_of)})")
        bi = index_of[cbody]
        cdata = {}
        if "radius" in craw:        # wheels and spheres
            cdata["radius"] = rd.expr(craw["radius"], cpath + ("radius",))
            if not num(cdata["radius"], cpath + ("radius",), "radius") > 0:
                rd.fail(cpath + ("radius",), "radius must be positive")
            cdata["center"] = rd.vector(craw.get("center", [0, 0, 0]), cpath + ("center",))
        if "crown" in craw:         # a toroidal tyre
            cdata["crown"] = rd.expr(craw["crown"], cpath + ("crown",))
            crown = num(cdata["crown"], cpath + ("crown",), "crown")
            if not 0 <= crown < num(cdata["radius"], cpath + ("radius",), "radius"):
                rd.fail(cpath + ("crown",), "crown radius must be at least 0 and below the wheel radius")
        if ctype in WHEELS:
            if "axis" in craw:
                cdata["axis"] = rd.vector(craw["axis"], cpath + ("axis",))
            else:  # default: the axle is the axis of the body's joint
                cdata["axis"] = bodies[bi].joint.axis if bodies[bi].joint else (sp.Integer(0),) * 2 + (sp.Integer(1),)
            av = np.array([num(c, cpath + ("axis",), "axis") for c in cdata["axis"]])
            if abs(np.linalg.norm(av) - 1) > 1e-9:
                rd.fail(cpath + ("axis",), "axis must be a unit vector")
        if ctype in ("skate", "point_support"):     # a material point of the body
            cdata["point"] = rd.vector(craw.get("point", [0, 0, 0]), cpath + ("point",))
        if ctype == "skate":
            cdata["direction"] = rd.vector(craw["direction"], cpath + ("direction",))
            dv = np.array([num(c, cpath + ("direction",), "direction") for c in cdata["direction"]])
            if abs(np.linalg.norm(dv) - 1) > 1e-9:
                rd.fail(cpath + ("direction",), "direction must be a unit vector")
        angle = craw.get("angle_name", f"psi_{cname}")
        rd.name(angle, cpath + ("angle_name",), "angle name")
        contacts.append(Contact(cname, ctype, bi, cdata, angle))
    n_rows = sum(CONTACT_ROWS[c.type] for c in contacts)
    bodies, contacts = merge_fixed(bodies, contacts)

    # -- independent velocities, speed, outputs, nominal -------------------------------------------
    independent = None
    indep_raw = data.get("independent_velocities", "auto")
    if indep_raw != "auto":
        independent = []
        for j, v in enumerate(indep_raw):
            if v not in velocity_names:
                rd.fail(("independent_velocities", j), f"unknown velocity {v!r} (velocities: {', '.join(velocity_names)})")
            if v in independent:
                rd.fail(("independent_velocities", j), f"velocity {v!r} listed twice")
            independent.append(v)
        independent = tuple(independent)
    speed, speed_scale, spath = data.get("speed"), sp.Integer(1), ("speed",)
    if isinstance(speed, dict):         # {velocity: V, scale: k}: the forward speed is k V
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

    out_symbols = dict(symbols)
    out_symbols.update(coord_symbols)
    rd_out = _Reader(doc, out_symbols)
    outputs = []
    outputs_raw = data.get("outputs") or {}
    for oname, spec in outputs_raw.items():
        opath = ("outputs", oname)
        rd.name(oname, opath, "output name")
        if oname in velocity_names or oname in coord_symbols:
            rd.fail(opath, f"'{oname}' is already a state name")
        unit = desc = ""
        if isinstance(spec, dict):
            unit, desc = rd.text(spec.get("unit"), opath + ("unit",)), rd.text(spec.get("description"), opath + ("description",))
            spec, opath = spec["expr"], opath + ("expr",)
        outputs.append(Output(oname, rd_out.expr(spec, opath), unit, desc))

    nominal = {}
    nominal_raw = data.get("nominal") or {}
    rd.mapping(nominal_raw, ("nominal",), list(coord_symbols))
    for cname, v in nominal_raw.items():
        nominal[cname] = num(rd.expr(v, ("nominal", cname)), ("nominal", cname), "nominal value")

    couplings = _couplings(rd_out, data.get("couplings") or [], coord_symbols, constraint_names, num, defaults,
                           nominal)

    model = Model(
        name=name, source=str(path), source_hash=hashlib.sha256(raw).hexdigest(),
        description=rd.text(data.get("description"), ("description",)),
        parameters=tuple(parameters), bodies=tuple(bodies), contacts=tuple(contacts),
        gravity=gravity, ground=ground, reference=reference,
        velocity_names=tuple(velocity_names), independent=independent, speed=speed,
        outputs=tuple(outputs), nominal=nominal, couplings=couplings, speed_scale=speed_scale,
    )
    _check_couplings(rd, model)
    _check_mobility(rd, model, n_rows + len(couplings))
    return model


def _check_couplings(rd: _Reader, model: Model):
    """Each coupling must be solvable for its follower at the generic configuration where the rank
    of the constraints is taken (every joint 0.1 to 0.3 off nominal)."""
    if not model.couplings:
        return
    from ..dynamics import sample_configuration
    from ..reference import CouplingError, Reference
    try:
        with np.errstate(all="ignore"):
            sample_configuration(model, Reference(model))
    except CouplingError as exc:
        cp = model.couplings[exc.index]
        rd.fail(("couplings", exc.index, "constraint"),
                f"the constraint {exc} at the generic configuration where the rank is taken (each joint 0.1 to "
                f"0.3 off nominal); '{cp.follower}' cannot follow it there")
    except (ValueError, TypeError, ZeroDivisionError, OverflowError, FloatingPointError, np.linalg.LinAlgError):
        pass      # the mobility check says what is wrong with the contacts


def _couplings(rd: _Reader, raw, coord_symbols, constraint_names, num, defaults, nominal) -> tuple:
    """The holonomic relations between joint coordinates: each names a coordinate of the model as
    its follower, on which its constraint must depend (at the nominal configuration, so that the
    projection can solve for it)."""
    out = []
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


def _check_mobility(rd: _Reader, model: Model, n_rows: int):
    """The constraints must leave motion (rank m' < 6 + n) and exactly as many independent
    velocities as declared. The rows are counted first; only when they do not fit is the rank taken
    at a generic configuration, since redundant rows (a cart on rigid axles) do not constrain."""
    n_vel = len(model.velocity_names)
    n_ind = None if model.independent is None else len(model.independent)
    if n_rows < n_vel and n_ind in (None, n_vel - n_rows):
        return
    if not model.contacts:
        return
    rank = n_rows
    try:
        from ..dynamics import independent_rows, sample_configuration
        from ..reference import Reference
        with np.errstate(all="ignore"):     # absurd sizes give inf, then a rank: the checks below say so
            ref = Reference(model)
            rank = len(independent_rows(ref.constraint_matrix(*sample_configuration(model, ref))))
    except (ValueError, TypeError, ZeroDivisionError, OverflowError, FloatingPointError, np.linalg.LinAlgError):
        pass
    what = f"{n_rows} constraint rows" + (f" of rank {rank}" if rank != n_rows else "")
    if rank >= n_vel:
        rd.fail(("contacts",), f"{what} leave no motion: the mobility condition m < 6 + n = {n_vel} is violated")
    if n_ind is not None and n_ind != n_vel - rank:
        rd.fail(("independent_velocities",), f"{n_ind} independent velocities given, but {n_vel} velocities "
                                             f"minus {what} leave {n_vel - rank}")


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
        return Joint("fixed", None, None, origin, rotation, (sp.Integer(0), sp.Integer(0), sp.Integer(1)))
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
        rd.fail(path, f"principal moments {', '.join(f'{v:g}' for v in w)} violate the triangle inequality "
                      "(I1 + I2 >= I3)")
    for i, row in enumerate(inertia):
        for k, c in enumerate(row[i + 1:], start=i + 1):
            other = inertia[k][i]
            if c != other and sp.simplify(c - other) != 0:
                rd.fail(path + (i, k), "inertia tensor must be symmetric for every parameter value")
