# The Chaplygin sleigh: a rigid body on a knife edge (a skate) at the origin of its frame, held up
# by two frictionless point supports. The skate allows no velocity across the blade (x) and no
# penetration; the supports only carry weight. Two degrees of freedom remain: the velocity u of the
# blade point along the blade (V0x) and the turning rate w (Omega0z), with the closed-form
# solution u = A tanh(k (t - t0)), w = B sech(k (t - t0)) (checked in tests/test_sleigh.py).
name: chaplygin_sleigh
description: Chaplygin sleigh (knife edge and two frictionless supports)
parameters:
  m:   {value: 2.0,  unit: kg,     description: mass}
  a:   {value: 0.3,  unit: m,      description: mass centre ahead of the blade}
  hc:  {value: 0.1,  unit: m,      description: mass centre height}
  Izz: {value: 0.05, unit: kg m^2, description: inertia about the vertical at the mass centre}
  Ixx: {value: 0.03, unit: kg m^2, description: inertia about the blade axis}
  Iyy: {value: 0.04, unit: kg m^2, description: inertia about the lateral axis}
  g:   {value: 9.81, unit: m/s^2,  description: gravity}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: sleigh
    mass: m
    com: [a, 0, hc]
    inertia: [[Ixx, 0, 0], [0, Iyy, 0], [0, 0, Izz]]
contacts:
  - {name: blade, type: skate, body: sleigh, point: [0, 0, 0], direction: x}
  - {name: left,  type: point_support, body: sleigh, point: [0.5, 0.25, 0]}
  - {name: right, type: point_support, body: sleigh, point: [0.5, -0.25, 0]}
independent_velocities: [V0x, Omega0z]
