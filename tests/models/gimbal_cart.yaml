# tests/models: the load of cart4.yaml hung from a gimbal instead of a hinge, and held to swing
# about the cart's y axis by a hinge loop closure. The pivot carries three revolute joints in
# series (a about the cart's z, b about the outer ring's y, c about the inner ring's x); the loop
# 'hinge_p' holds the load's y axis along the cart's y axis, so a and c stay 0 (solved for by the
# projection) and the load swings by b alone. The motion is then cart4's with the rings added:
# the cart carries mg1 + mg2 more, and the swing Ig more inertia (the inner ring turns with b).
# Written for tests/test_loops.py, which checks its swing against the hand formula.
name: gimbal_cart
description: Four-wheeled cart with a load on a gimbal held to a hinge by a loop closure (test model)
parameters:
  mc:  {value: 20.0,   unit: kg,     description: cart mass}
  xc:  {value: 0.4,    unit: m,      description: cart mass centre ahead of the rear axle}
  zc:  {value: 0.2,    unit: m,      description: cart mass centre above the axles}
  Icx: {value: 0.8,    unit: kg m^2, description: cart inertia about its forward axis (mass centre)}
  Icy: {value: 1.2,    unit: kg m^2, description: cart inertia about its lateral axis (mass centre)}
  Icz: {value: 1.6,    unit: kg m^2, description: cart inertia about its vertical axis (mass centre)}
  wb:  {value: 0.8,    unit: m,      description: wheel base}
  d:   {value: 0.3,    unit: m,      description: half the track}
  r:   {value: 0.1,    unit: m,      description: wheel radius}
  mw:  {value: 0.5,    unit: kg,     description: mass of each wheel}
  Iwd: {value: 0.0013, unit: kg m^2, description: wheel inertia about a diameter}
  Iwa: {value: 0.0025, unit: kg m^2, description: wheel inertia about its axle}
  xp:  {value: 0.4,    unit: m,      description: pivot of the load ahead of the rear axle}
  zp:  {value: 0.5,    unit: m,      description: pivot of the load above the axles}
  mp:  {value: 5.0,    unit: kg,     description: load mass}
  L:   {value: 0.4,    unit: m,      description: load mass centre below its pivot}
  Ip:  {value: 0.05,   unit: kg m^2, description: load inertia about its mass centre (each axis)}
  mg1: {value: 0.3,    unit: kg,     description: outer gimbal ring mass (at the pivot)}
  mg2: {value: 0.2,    unit: kg,     description: inner gimbal ring mass (at the pivot)}
  Ig:  {value: 0.002,  unit: kg m^2, description: each ring's inertia about each of its axes}
  g:   {value: 9.81,   unit: m/s^2,  description: gravity}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: cart
    mass: mc
    com: [xc, 0, zc]
    inertia: [[Icx, 0, 0], [0, Icy, 0], [0, 0, Icz]]
  - name: rear_left
    parent: cart
    joint: {type: revolute, coordinate: rRL, origin: [0, d, 0], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: rear_right
    parent: cart
    joint: {type: revolute, coordinate: rRR, origin: [0, -d, 0], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: front_left
    parent: cart
    joint: {type: revolute, coordinate: rFL, origin: [wb, d, 0], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: front_right
    parent: cart
    joint: {type: revolute, coordinate: rFR, origin: [wb, -d, 0], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: ring1
    parent: cart
    joint: {type: revolute, coordinate: a, origin: [xp, 0, zp], axis: z}
    mass: mg1
    inertia: [[Ig, 0, 0], [0, Ig, 0], [0, 0, Ig]]
  - name: ring2
    parent: ring1
    joint: {type: revolute, coordinate: b, axis: y}
    mass: mg2
    inertia: [[Ig, 0, 0], [0, Ig, 0], [0, 0, Ig]]
  - name: load
    parent: ring2
    joint: {type: revolute, coordinate: c, axis: x}
    mass: mp
    com: [0, 0, -L]
    inertia: [[Ip, 0, 0], [0, Ip, 0], [0, 0, Ip]]
contacts:
  - {name: rl, type: disc_wheel, body: rear_left,   radius: r}
  - {name: rr, type: disc_wheel, body: rear_right,  radius: r}
  - {name: fl, type: disc_wheel, body: front_left,  radius: r}
  - {name: fr, type: disc_wheel, body: front_right, radius: r}
loops:
  - {name: hinge_p, type: hinge, body: load, point: [0, 0, 0], other: cart, other_point: [xp, 0, zp],
     axis: [0, 1, 0], other_axis: [0, 1, 0], solve_for: [a, c]}
independent_velocities: [V0x, bdot]
speed: V0x
