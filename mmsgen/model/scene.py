"""The scene of a model: its bodies and contacts as numbers at given parameter values, what the 3D
view (:mod:`mmsgen.export.view`) draws at every frame, and what a run's description carries
(:func:`mmsgen.runtime.tables.run_description`)."""
from __future__ import annotations

import math

from mmsgen.model.expr import float_value

PALETTE = ("#d62728", "#1f6fd1", "#2ca02c", "#ff7f0e", "#9467bd", "#17becf", "#e377c2", "#8c564b")


def _num(expr, values) -> float:
    return float(float_value(expr, values))


def _vec(v, values) -> list:
    return [_num(c, values) for c in v]


def scene(model, overrides: dict | None = None) -> dict:
    """The model's bodies and contacts as numbers, at the parameter values ``overrides`` (name ->
    value; the defaults elsewhere): what the page needs to draw every body at every frame."""
    values = model.values(overrides)
    bodies = []
    for b in model.bodies:
        joint = None
        if b.joint is not None:
            j = b.joint
            joint = {"type": j.type, "coordinate": j.coordinate, "origin": _vec(j.origin, values),
                     "rotation": [_vec(row, values) for row in j.rotation], "axis": _vec(j.axis, values)}
        bodies.append({"name": b.name, "parent": b.parent, "joint": joint, "mass": _num(b.mass, values),
                       "com": _vec(b.com, values)})
    contacts = []
    for k, c in enumerate(model.contacts):
        entry = {"name": c.name, "type": c.type, "body": c.body, "colour": PALETTE[k % len(PALETTE)]}
        for key, val in sorted(c.data.items()):
            entry[key] = _vec(val, values) if isinstance(val, tuple) else _num(val, values)
        entry.setdefault("crown", 0.0)
        contacts.append(entry)
    readouts = [{"name": "roll", "unit": "rad"}, {"name": "pitch", "unit": "rad"}]
    if model.speed is not None:
        readouts.append({"name": model.speed, "unit": "m/s" if list(model.velocity_names).index(model.speed) < 3
                         else "rad/s"})
    readouts += [{"name": o.name, "unit": o.unit or ""} for o in model.outputs]
    return {"model": model.name, "bodies": bodies, "contacts": contacts, "size": _size(bodies, contacts),
            "readouts": readouts,
            "ground": {"up": _vec(model.ground.up, values), "forward": _vec(model.ground.forward, values)},
            "reference_forward": _vec(model.reference.forward, values)}


def _size(bodies, contacts) -> float:
    """A length of the model: the largest wheel radius, or the longest joint offset or mass-centre
    distance (it scales the sticks, the balls and the camera's distance)."""
    lengths = [c["radius"] for c in contacts if "radius" in c]
    lengths += [math.dist(b["joint"]["origin"], (0, 0, 0)) for b in bodies if b["joint"]]
    lengths += [math.dist(b["com"], (0, 0, 0)) for b in bodies]
    return max([x for x in lengths if x > 0 and math.isfinite(x)] or [1.0])
