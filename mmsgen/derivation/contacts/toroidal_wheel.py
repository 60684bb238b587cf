"""A wheel with a toroidal tyre rolling without slipping on flat ground: the disc wheel's rim
circle (radius ``radius - crown``) swept by the tyre's crown circle (radius ``crown``).

Contact point: the lowest point of the torus, in closed form. The crown circle's lowest point is
the disc wheel's (eq. 17 for the rim radius); the torus adds the crown radius straight down:

    d = up - (up . a) a,     P = c - (r - rho) d / |d| - rho up

so the contact point moves across the crown as the wheel leans (at upright it is r below c, like a
knife edge of radius r). Three rows, as for the disc wheel; rho = 0 gives the disc wheel exactly.
"""
from __future__ import annotations

from mmsgen.derivation.contacts.disc_wheel import wheel


def build(scope, model, contact, states, height0):
    return wheel(scope, model, contact, states, height0, crown=contact.data["crown"])
