"""Small hand-worked models for the stages' unit tests, written as model files."""
from __future__ import annotations

from pathlib import Path

from mmsgen.model.loader import load_model

# B0 a base of mass M0; one link on a revolute joint about B0's z axis through its origin, its mass
# centre at distance l along the link's x axis, inertia Ic about its own z axis there
PENDULUM = """\
name: pendulum
parameters:
  M0: {value: 2.0}
  m: {value: 0.5}
  l: {value: 0.3}
  Ic: {value: 0.01}
  g: {value: 9.81}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: base
    mass: M0
    inertia: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  - name: link
    parent: base
    joint: {type: revolute, coordinate: r, axis: z}
    mass: m
    com: [l, 0, 0]
    inertia: [[Ic, 0, 0], [0, Ic, 0], [0, 0, Ic]]
independent_velocities: [V0x, V0y, V0z, Omega0x, Omega0y, Omega0z, rdot]
"""

DISC = """\
name: disc
parameters:
  r: {value: 0.1}
  m: {value: 0.5}
  g: {value: 9.81}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: disc
    mass: m
    inertia: [[m*r**2/4, 0, 0], [0, m*r**2/2, 0], [0, 0, m*r**2/4]]
contacts:
  - {name: rim, type: disc_wheel, body: disc, radius: r, axis: y}
independent_velocities: [Omega0x, Omega0y, Omega0z]
"""


def load(tmp_path: Path, text: str, name: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return load_model(path)
