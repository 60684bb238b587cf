"""The registry of contact models (paper §6.2): each contact model is declared once, here, and the
JSON Schema, the loader, the symbolic rows and the numeric reference all take what they need from
its declaration:

- ``fields``: the fields of its entry in a model file and their kind (the schema's types, the
  loader's checks and defaults: a positive length, a point, a unit axle or direction),
- ``rows``: the labels of its constraint rows (<contact>_<label>), hence their number,
- ``touch`` and ``directions``: the geometry the numeric reference evaluates (which point touches
  the ground, along which directions its velocity is constrained),
- ``round``: its symmetry (a wheel is unchanged by turns about its axle),
- ``module``: the module of :mod:`mmsgen.derivation.contacts` that writes its symbolic rows
  (:mod:`mmsgen.derivation.contacts.kinematics` dispatches to it).

This module is plain data and imports nothing, so the numeric reference can read it without
depending on the derivation it checks.
"""
from __future__ import annotations

from dataclasses import dataclass

# kinds of field: what the schema accepts and what the loader checks
LENGTH = "length"        # a positive expression (a radius)
CROWN = "crown"          # an expression in [0, radius) (a tyre's crown radius)
POINT = "point"          # a point of the body (default: its origin)
AXLE = "axle"            # a unit vector (default: the axis of the body's joint)
UNIT = "unit"            # a unit vector (required)


@dataclass(frozen=True)
class ContactType:
    name: str
    doc: str
    fields: dict             # field name -> kind (in the order the loader reads them)
    required: tuple          # fields that must be given
    rows: tuple              # labels of the constraint rows
    touch: str               # 'rim': lowest point of a torus (crown 0: of a circle); 'sphere'; 'material'
    directions: tuple        # of the rows: ('axes',) the three axes; else 'normal' and/or 'lateral'
    module: str              # mmsgen.derivation.contacts.<module> writes the symbolic rows
    round: str | None = None  # 'axle': unchanged by turns about its axle; 'point': about any axis


CONTACT_TYPES = {t.name: t for t in (
    ContactType("disc_wheel", "a knife-edge wheel rolling without slipping",
                {"radius": LENGTH, "center": POINT, "axis": AXLE}, ("radius",),
                ("x", "y", "z"), "rim", ("axes",), "disc_wheel", round="axle"),
    ContactType("toroidal_wheel", "a wheel with a toroidal tyre rolling without slipping",
                {"radius": LENGTH, "crown": CROWN, "center": POINT, "axis": AXLE}, ("radius", "crown"),
                ("x", "y", "z"), "rim", ("axes",), "toroidal_wheel", round="axle"),
    ContactType("sphere", "a sphere rolling without slipping (a ball wheel, a foot)",
                {"radius": LENGTH, "center": POINT}, ("radius",),
                ("x", "y", "z"), "sphere", ("axes",), "sphere", round="point"),
    ContactType("skate", "a knife edge: slides along its blade, not across it",
                {"point": POINT, "direction": UNIT}, ("direction",),
                ("normal", "lateral"), "material", ("normal", "lateral"), "skate"),
    ContactType("point_support", "a frictionless point support: slides freely, never penetrates",
                {"point": POINT}, (),
                ("normal",), "material", ("normal",), "point_support"),
)}


def n_rows(contact_type: str) -> int:
    """How many constraint rows a contact of this type adds to (10)."""
    return len(CONTACT_TYPES[contact_type].rows)


def contact_rows(model) -> list:
    """Per contact of ``model``: (name, first multiplier row, its type's directions, number of rows)."""
    out, k = [], 0
    for c in model.contacts:
        t = CONTACT_TYPES[c.type]
        out.append((c.name, k, t.directions, len(t.rows)))
        k += len(t.rows)
    return out


def redundant_contacts_of(model, redundant_rows) -> set:
    """The contacts of ``model`` among the dropped rows' labels (``<contact>_<direction>``)."""
    dropped = {lab.rsplit("_", 1)[0] for lab in redundant_rows}
    return {c.name for c in model.contacts if c.name in dropped}
