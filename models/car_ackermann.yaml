# A car with Ackermann steering: a chassis on a rigid rear axle, and two front wheels each on its
# own steering knuckle. B0 is the chassis (x forward, y left, z up, origin at the middle of the
# rear axle, at the height of the wheel centres). The knuckles turn about vertical kingpins through
# the front wheel centres (steer angles dFL, dFR, positive turning left); each wheel turns about
# its axle.
#
# The steering linkage closes a loop, written as a coupling: the Ackermann condition
#   cot(dFR) - cot(dFL) = 2 d / wb,  i.e.  wb sin(dFL - dFR) - 2 d sin(dFL) sin(dFR) = 0,
# which puts the axles of all four wheels through one turning centre on the rear axle line. Its
# row joins the 12 contact rows; with it, the four wheels' rows have rank 9 + 1 (four vertical rows
# for three vertical freedoms; two lateral rows on the rigid rear axle for one; and the second
# front wheel's lateral row follows from the first once the steer angles meet the condition).
# Two velocities remain: the forward speed V0x and the steer rate of the left knuckle, dFLdot.
# The left kingpin may carry a centring spring ks and a damper cs (both 0 by default).
name: car_ackermann
description: Car with Ackermann steering (a coupling closes the steering linkage) on a rigid rear axle
parameters:
  mc:  {value: 1200.0, unit: kg,     description: chassis mass}
  xc:  {value: 1.2,    unit: m,      description: chassis mass centre ahead of the rear axle}
  zc:  {value: 0.25,   unit: m,      description: chassis mass centre above the wheel centres}
  Icx: {value: 450.0,  unit: kg m^2, description: chassis inertia about its forward axis (mass centre)}
  Icy: {value: 1600.0, unit: kg m^2, description: chassis inertia about its lateral axis (mass centre)}
  Icz: {value: 1800.0, unit: kg m^2, description: chassis inertia about its vertical axis (mass centre)}
  wb:  {value: 2.6,    unit: m,      description: wheel base}
  d:   {value: 0.75,   unit: m,      description: half the track}
  r:   {value: 0.3,    unit: m,      description: wheel radius}
  mw:  {value: 15.0,   unit: kg,     description: mass of each wheel}
  Iwd: {value: 0.35,   unit: kg m^2, description: wheel inertia about a diameter}
  Iwa: {value: 0.65,   unit: kg m^2, description: wheel inertia about its axle}
  mk:  {value: 8.0,    unit: kg,     description: mass of each steering knuckle}
  Ik:  {value: 0.12,   unit: kg m^2, description: knuckle inertia about each of its axes}
  ks:  {value: 0.0,    unit: N m/rad, description: centring spring on the left kingpin}
  cs:  {value: 0.0,    unit: N m s/rad, description: damper on the left kingpin}
  g:   {value: 9.81,   unit: m/s^2,  description: gravity}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: chassis
    mass: mc
    com: [xc, 0, zc]
    inertia: [[Icx, 0, 0], [0, Icy, 0], [0, 0, Icz]]
  - name: rear_left
    parent: chassis
    joint: {type: revolute, coordinate: rRL, origin: [0, d, 0], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: rear_right
    parent: chassis
    joint: {type: revolute, coordinate: rRR, origin: [0, -d, 0], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: knuckle_left
    parent: chassis
    joint: {type: revolute, coordinate: dFL, origin: [wb, d, 0], axis: z,
            spring: {stiffness: ks, rest: 0}, damper: cs}
    mass: mk
    inertia: [[Ik, 0, 0], [0, Ik, 0], [0, 0, Ik]]
  - name: knuckle_right
    parent: chassis
    joint: {type: revolute, coordinate: dFR, origin: [wb, -d, 0], axis: z}
    mass: mk
    inertia: [[Ik, 0, 0], [0, Ik, 0], [0, 0, Ik]]
  - name: front_left
    parent: knuckle_left
    joint: {type: revolute, coordinate: rFL, rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: front_right
    parent: knuckle_right
    joint: {type: revolute, coordinate: rFR, rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z}
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
contacts:
  - {name: rl, type: disc_wheel, body: rear_left,   radius: r}
  - {name: rr, type: disc_wheel, body: rear_right,  radius: r}
  - {name: fl, type: disc_wheel, body: front_left,  radius: r}
  - {name: fr, type: disc_wheel, body: front_right, radius: r}
couplings:
  - name: ackermann
    follower: dFR
    constraint: wb*sin(dFL - dFR) - 2*d*sin(dFL)*sin(dFR)
    description: Ackermann steering linkage (both front axles through the turning centre on the rear axle line)
independent_velocities: [V0x, dFLdot]
speed: V0x
