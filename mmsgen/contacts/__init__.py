"""Contact models (paper §6.2): each gives, for one contact, its constraint rows of (A, B) in (10),
the velocity of the contact material point (whose time derivative gives Cdot v), its holonomic
residuals and its contact angle.  The reduction never knows which model produced a row."""
from __future__ import annotations

from dataclasses import dataclass

from . import disc_wheel, point_support, skate, sphere, toroidal_wheel


@dataclass
class ContactKinematics:
    """The rows of one constraint as the reduction sees them: a contact's, or a coupling's
    (``kind``, mmsgen.couplings), whose point fields are None."""
    name: str
    rows: list            # constraint rows (each N coefficients of the full velocity)
    row_labels: list      # e.g. ['front_s', 'front_n', 'front_a']
    velocity: list        # C_k(q) v for the rows, as expressions of the full velocity symbols
    holonomic: list       # residuals that must stay zero (heights above the ground)
    angle: object         # contact angle on the wheel (or None)
    angle_name: str
    point: tuple          # contact point in the body's kinematic frame
    to_reference: tuple   # rotation from the frame of the rows to F0 (for the multipliers)
    point0: tuple         # contact point in F0
    kind: str = "contact"  # or 'coupling' (mmsgen.couplings: a relation between joint coordinates)


_MODULES = {"disc_wheel": disc_wheel, "toroidal_wheel": toroidal_wheel, "sphere": sphere, "skate": skate,
            "point_support": point_support}
MODELS = {name: mod.build for name, mod in _MODULES.items()}
ROWS = {name: len(mod.ROW_SUFFIXES) for name, mod in _MODULES.items()}


def is_round(contact, axis) -> bool:
    """A contact unchanged by any turn of its body about the coordinate axis ``axis``: its model
    declares ROUND ('axle': a wheel on that axle, 'point': a sphere) and its centre is on the axis."""
    import sympy as sp
    kind = getattr(_MODULES[contact.type], "ROUND", None)
    a = [sp.simplify(x) for x in axis]
    if kind is None or any(sp.simplify(c) != 0 for c, ai in zip(contact.data["center"], a) if ai == 0):
        return False
    return kind == "point" or [sp.simplify(x) for x in contact.data["axis"]] == a


def build(scope, model, contact, states, height0):
    return ContactKinematics(**MODELS[contact.type](scope, model, contact, states, height0))
