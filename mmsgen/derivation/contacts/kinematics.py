"""The symbolic rows of the contacts (paper §6.2): for one contact, its constraint rows of (A, B)
in (10), the velocity of the contact material point (whose time derivative gives Cdot v), its
holonomic residuals and its contact angle, from the contact model the registry names
(:data:`mmsgen.model.contact_types.CONTACT_TYPES`).  The reduction never knows which model produced a row."""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from mmsgen.model.contact_types import CONTACT_TYPES
from mmsgen.derivation.contacts import disc_wheel, point_support, skate, sphere, toroidal_wheel

MODULES = {m.__name__.rsplit(".", 1)[1]: m for m in (disc_wheel, toroidal_wheel, sphere, skate, point_support)}


@dataclass
class ContactKinematics:
    """The rows of one constraint as the reduction sees them: a contact's, or a coupling's
    (``kind``, mmsgen.derivation.couplings), whose point fields are None."""
    name: str
    rows: list            # constraint rows (each N coefficients of the full velocity)
    row_labels: list      # e.g. ['front_x', 'front_y', 'front_z']
    velocity: list        # C_k(q) v for the rows, as expressions of the full velocity symbols
    holonomic: list       # residuals that must stay zero (heights above the ground)
    angle: object         # contact angle on the wheel (or None)
    angle_name: str
    to_reference: tuple | None   # rotation from the frame of the rows to F0 (for the multipliers)
    point0: tuple | None  # contact point in F0
    kind: str = "contact"  # or 'coupling' (mmsgen.derivation.couplings: a relation between joint coordinates)
    wrenches: tuple | None = None   # (body j, [(force, moment) per row]): row = wrench . eta_j, or None
    #                                 when a row is not linear in one body's twist (a coupling, a loop)


def is_round(contact, axis) -> bool:
    """A contact unchanged by any turn of its body about the coordinate axis ``axis``: its model
    is declared round ('axle': a wheel on that axle, 'point': a sphere) and its centre is on the axis."""
    kind = CONTACT_TYPES[contact.type].round
    a = [sp.simplify(x) for x in axis]
    if kind is None or any(sp.simplify(c) != 0 for c, ai in zip(contact.data["center"], a) if ai == 0):
        return False
    return kind == "point" or [sp.simplify(x) for x in contact.data["axis"]] == a


def build(scope, model, contact, states, height0) -> ContactKinematics:
    """The rows of ``contact``, labelled by its type's declared row labels."""
    rows = MODULES[CONTACT_TYPES[contact.type].module].build(scope, model, contact, states, height0)
    labels = [f"{contact.name}_{s}" for s in CONTACT_TYPES[contact.type].rows]
    return ContactKinematics(row_labels=labels, **rows)
