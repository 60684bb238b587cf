"""Contact models (paper §6.2): each gives, for one contact, its constraint rows of (A, B) in (10),
the velocity of the contact material point (whose time derivative gives Cdot v), its holonomic
residuals and its contact angle.  The reduction never knows which model produced a row."""
from __future__ import annotations

from dataclasses import dataclass

from . import disc_wheel, point_support, skate, sphere, toroidal_wheel


@dataclass
class ContactKinematics:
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


_MODULES = {"disc_wheel": disc_wheel, "toroidal_wheel": toroidal_wheel, "sphere": sphere, "skate": skate,
            "point_support": point_support}
MODELS = {name: mod.build for name, mod in _MODULES.items()}
ROWS = {name: len(mod.ROW_SUFFIXES) for name, mod in _MODULES.items()}


def build(scope, model, contact, states, height0):
    return ContactKinematics(**MODELS[contact.type](scope, model, contact, states, height0))
