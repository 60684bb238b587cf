"""JSON Schemas of model and scenario files, checked by ``jsonschema`` before anything is read.

The schema says what each field may be (its type, the allowed keys, what is required, how many
entries). The loaders then check only what a schema cannot: that expressions parse and evaluate,
that inertias are physical, that names refer to something. A violation becomes one located
``ModelError``: file:line:column, the field path, and what was expected there.
"""
from __future__ import annotations

from jsonschema import Draft202012Validator
from jsonschema.exceptions import best_match

from mmsgen.model.contact_types import AXLE, CONTACT_TYPES, CROWN, LENGTH, POINT, UNIT

NAME = {"type": "string", "pattern": r"^[A-Za-z_][A-Za-z0-9_]*$", "maxLength": 64,
        "expected": "an identifier (letters, digits, _)"}
EXPR = {"type": ["number", "string"], "expected": "a number or an expression"}
TEXT = {"type": ["string", "number"], "expected": "text"}
VECTOR = {"oneOf": [{"type": "string", "pattern": r"^\s*-?[xyz]\s*$"},
                    {"type": "array", "items": EXPR, "minItems": 3, "maxItems": 3}],
          "expected": "an axis (x, y, z, -x, -y, -z) or a list of 3 numbers or expressions"}
MATRIX = {"type": "array", "minItems": 3, "maxItems": 3,
          "items": {"type": "array", "items": EXPR, "minItems": 3, "maxItems": 3},
          "expected": "a 3 x 3 matrix (3 lists of 3 numbers or expressions)"}


# The most bodies a model may have: what the generator meets in a documented time. Measured
# (docs/security.md): the benchmark bicycle towing 128 trailers, 388 bodies, derives and emits in
# 133 s on a 2-core machine; generation is linear in the bodies there (the tree reduction).
MAX_BODIES = 400


def _quantity(value_key: str) -> dict:
    """A bare expression, or {<value_key>: expr, unit, description}."""
    return {"oneOf": [EXPR, {"type": "object", "required": [value_key], "additionalProperties": False,
                             "properties": {value_key: EXPR, "unit": TEXT, "description": TEXT}}],
            "expected": f"a number, an expression or {{{value_key}: ..., unit: ..., description: ...}}"}


def _table(values: dict, limit: int = 500) -> dict:
    return {"type": "object", "propertyNames": NAME, "additionalProperties": values, "maxProperties": limit}


FRAME = {"type": "object", "additionalProperties": False, "properties": {"up": VECTOR, "forward": VECTOR}}
GROUND = {"type": "object", "additionalProperties": False,
          "properties": {"up": VECTOR, "forward": VECTOR, "incline": EXPR}}

MOVING_JOINT = {"type": "object", "additionalProperties": False, "required": ["type", "coordinate"],
                "properties": {"type": {"enum": ["revolute", "prismatic"]}, "coordinate": NAME, "rate": NAME,
                               "origin": VECTOR, "rotation": MATRIX, "axis": VECTOR,
                               "spring": {"type": "object", "additionalProperties": False, "required": ["stiffness"],
                                          "properties": {"stiffness": EXPR, "rest": EXPR}},
                               "damper": EXPR}}
FIXED_JOINT = {"type": "object", "additionalProperties": False, "required": ["type"],
               "properties": {"type": {"const": "fixed"}, "origin": VECTOR, "rotation": MATRIX}}
JOINT = {"type": "object", "required": ["type"],
         "properties": {"type": {"enum": ["revolute", "prismatic", "fixed"]}},
         "if": {"properties": {"type": {"const": "fixed"}}}, "then": FIXED_JOINT, "else": MOVING_JOINT}

BODY = {"type": "object", "additionalProperties": False, "required": ["name", "mass", "inertia"],
        "properties": {"name": NAME, "parent": NAME, "joint": JOINT, "mass": EXPR, "com": VECTOR,
                       "inertia": MATRIX,
                       "velocity_names": {"type": "array", "items": NAME, "minItems": 6, "maxItems": 6}}}

_FIELD_SCHEMA = {LENGTH: EXPR, CROWN: EXPR, POINT: VECTOR, AXLE: VECTOR, UNIT: VECTOR}
_CONTACT_FIELDS = {      # per contact model (its declaration): its fields besides name, type, body, angle_name
    name: ({f: _FIELD_SCHEMA[kind] for f, kind in t.fields.items()}, list(t.required))
    for name, t in CONTACT_TYPES.items()
}
CONTACT = {"type": "object", "required": ["name", "type", "body"],
           "properties": {"type": {"enum": list(_CONTACT_FIELDS)}},
           "allOf": [{"if": {"properties": {"type": {"const": kind}}},
                      "then": {"additionalProperties": False, "required": required,
                               "properties": {"name": NAME, "type": {}, "body": NAME, "angle_name": NAME,
                                              "friction": {"type": "number"}, **fields}}}
                     for kind, (fields, required) in _CONTACT_FIELDS.items()]}

COUPLING = {"type": "object", "additionalProperties": False, "required": ["name", "follower", "constraint"],
            "properties": {"name": NAME, "follower": NAME, "constraint": EXPR, "description": TEXT}}

_LOOP_COMMON = {"name": NAME, "type": {}, "body": NAME, "point": VECTOR, "other": NAME, "other_point": VECTOR,
                "solve_for": {"type": "array", "items": NAME, "maxItems": 6}, "description": TEXT}
LOOP = {"type": "object", "required": ["name", "type", "body", "other"],
        "properties": {"type": {"enum": ["spherical", "hinge"]}},
        "if": {"properties": {"type": {"const": "hinge"}}},
        "then": {"additionalProperties": False, "required": ["axis", "other_axis"],
                 "properties": {**_LOOP_COMMON, "axis": VECTOR, "other_axis": VECTOR}},
        "else": {"additionalProperties": False, "properties": _LOOP_COMMON}}

MODEL = {
    "type": "object", "additionalProperties": False, "required": ["name", "parameters", "bodies"],
    "properties": {
        "name": NAME, "description": TEXT,
        "parameters": _table(_quantity("value")),
        "derived": _table(_quantity("expr")),
        "gravity": EXPR, "ground": GROUND, "reference": FRAME,
        "bodies": {"type": "array", "items": BODY, "minItems": 1, "maxItems": MAX_BODIES},
        "contacts": {"type": "array", "items": CONTACT, "maxItems": MAX_BODIES},
        "couplings": {"type": "array", "items": COUPLING, "maxItems": 100},
        "loops": {"type": "array", "items": LOOP, "maxItems": 100},
        "independent_velocities": {"oneOf": [{"const": "auto"},
                                             {"type": "array", "items": NAME, "minItems": 1, "maxItems": 400}],
                                   "expected": "auto or a list of velocity names"},
        "speed": {"oneOf": [NAME, {"type": "object", "additionalProperties": False, "required": ["velocity"],
                                   "properties": {"velocity": NAME, "scale": EXPR}}],
                  "expected": "a velocity name or {velocity: NAME, scale: EXPR}"},
        "outputs": _table(_quantity("expr")),
        "nominal": _table(EXPR),
        "strict_inertia": {"type": "boolean", "expected": "true or false"},
    },
}

PIECE = {"oneOf": [{"type": "object", "additionalProperties": False, "required": ["if", "then"],
                    "properties": {"if": EXPR, "then": EXPR}},
                   {"type": "object", "additionalProperties": False, "required": ["else"],
                    "properties": {"else": EXPR}}],
         "expected": "{if: CONDITION, then: EXPR} or, last, {else: EXPR}"}
PIECES = {"type": "array", "items": PIECE, "minItems": 1, "maxItems": 50}
DEFINITION = {"oneOf": [EXPR, PIECES,
                        {"type": "object", "additionalProperties": False, "required": ["expr"],
                         "properties": {"expr": EXPR}},
                        {"type": "object", "additionalProperties": False, "required": ["piecewise"],
                         "properties": {"piecewise": PIECES}}],
              "expected": "an expression, a piecewise list, {expr: ...} or {piecewise: [...]}"}
SCENARIO = {
    "type": "object", "additionalProperties": False, "required": ["name", "model", "duration", "step"],
    "properties": {
        "name": NAME, "description": TEXT, "model": {"type": "string", "expected": "the path of a model file"},
        "parameters": _table(EXPR), "initial": _table(EXPR), "constants": _table(EXPR),
        "duration": EXPR, "step": EXPR, "stepper": {"enum": ["rk4", "abm"]},
        "functions": _table({"type": "object", "additionalProperties": False, "required": ["args"],
                             "properties": {"args": {"type": "array", "items": NAME, "minItems": 1, "maxItems": 8},
                                            "expr": EXPR, "piecewise": PIECES}}),
        "inputs": _table(DEFINITION),
    },
}

_VALIDATORS: dict = {}
_KINDS = {"number": "a number", "string": "text", "object": "a mapping", "array": "a list",
          "boolean": "a boolean", "null": "nothing", "integer": "an integer"}


def _kind(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):              # the text itself: 'got text' did not say which
        return f"text {value[:40]!r}"
    kinds: dict = {dict: "a mapping", list: "a list"}
    return kinds.get(type(value), "a number")


def _explain(err) -> tuple[tuple, str]:
    """(path, message) of one schema violation, in the words of a model file."""
    path, inst, sch, val = tuple(err.absolute_path), err.instance, err.schema, err.validator
    if val == "required":
        missing = next(k for k in err.validator_value if k not in inst)
        return path + (missing,), "missing required field"
    if val == "additionalProperties":
        known = list(sch.get("properties", {}))
        extra = next(k for k in inst if k not in known)
        return path + (extra,), f"unknown field (expected one of: {', '.join(known)})"
    if val == "propertyNames":
        bad = next(k for k in inst if not isinstance(k, str) or not Draft202012Validator(NAME).is_valid(k))
        return path + (bad,), f"name must be an identifier (letters, digits, _), got {bad!r}"
    if "expected" in sch and val in ("oneOf", "anyOf", "type", "pattern", "maxLength"):
        return path, f"expected {sch['expected']}, got {_kind(inst) if val != 'pattern' else repr(inst)[:60]}"
    if val == "type":
        types = err.validator_value if isinstance(err.validator_value, list) else [err.validator_value]
        return path, f"expected {' or '.join(str(_KINDS.get(t, t)) for t in types)}, got {_kind(inst)}"
    if val in ("enum", "const"):
        allowed = err.validator_value if val == "enum" else [err.validator_value]
        return path, f"expected one of: {', '.join(map(str, allowed))}; got {repr(inst)[:60]}"
    if val in ("minItems", "maxItems", "maxProperties"):
        word = "least" if val == "minItems" else "most"
        return path, f"expected at {word} {err.validator_value} entries"
    return path, " ".join(err.message.split())[:200]


def check(doc, data, schema) -> None:
    """Raise the located ModelError of the most relevant violation of ``schema``, if any. A
    violation inside an alternative (oneOf) is reported at the alternative when that one says what
    it expects, so a wrong type reads 'expected an axis ... or a list of 3 ...'."""
    key = id(schema)
    if key not in _VALIDATORS:
        _VALIDATORS[key] = Draft202012Validator(schema)
    errors = list(_VALIDATORS[key].iter_errors(data))
    if not errors:
        return

    def place(e):
        """Where the violation is in the file (the first one is reported; two typos of one field
        used to report the second); within one mapping, an unknown key (a typo) before the
        missing field it was meant to be."""
        line, col = doc.where(tuple(e.absolute_path))
        rank = {"additionalProperties": 0, "required": 2}.get(e.validator, 1)
        return (line if line is not None else 1 << 30, col if col is not None else 1 << 30, rank)
    err = best_match([min(errors, key=place)])
    node = err
    fields = err.validator in ("additionalProperties", "required")
    while node.parent is not None:
        node = node.parent
        # a mapping given where {value, unit, description} is one alternative: say which key is wrong
        if "expected" in node.schema and node.validator in ("oneOf", "anyOf") \
                and not (fields and isinstance(node.instance, dict)):
            err = node
    path, message = _explain(err)
    doc.fail(path, message)

