# A crank-rocker four-bar linkage standing on a four-wheeled cart: a closed kinematic loop.
# B0 is the cart (x forward, y left, z up, origin at the middle of the rear axle), on two rigid
# axles as in cart4.yaml. The linkage moves in the cart's x-z plane: the crank turns about the
# pivot A, the coupler is pinned to the crank's end B, the rocker turns about the pivot D, and the
# loop 'pin_c' holds the coupler's far end on the rocker's far end C. Every link's frame has its
# x axis along the link and its z axis along the cart's -y, so each angle is measured in the x-z
# plane from the cart's x axis towards its z axis (the coupler's from the crank).
# The tree has 7 joints (4 wheels, crank, coupler, rocker): the 12 wheel rows have rank 9, the loop's
# 3 rows rank 2 (its y row is zero: the linkage is planar), so two velocities remain, the cart's
# speed V0x and the crank's rate th1dot. The projection closes the loop through th2 and th3.
# Grashof: the crank (0.15) + the coupler (0.45) <= the rocker (0.3) + the ground link (0.4), so
# the crank turns all the way round.
name: fourbar_cart
description: Crank-rocker four-bar linkage on a four-wheeled cart (a loop closure between two bodies)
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
  xa:  {value: 0.2,    unit: m,      description: crank pivot A ahead of the rear axle}
  za:  {value: 0.5,    unit: m,      description: crank pivot A above the axles}
  xd:  {value: 0.6,    unit: m,      description: rocker pivot D ahead of the rear axle}
  zd:  {value: 0.5,    unit: m,      description: rocker pivot D above the axles}
  l1:  {value: 0.15,   unit: m,      description: crank length AB}
  l2:  {value: 0.45,   unit: m,      description: coupler length BC}
  l3:  {value: 0.3,    unit: m,      description: rocker length DC}
  m1:  {value: 1.0,    unit: kg,     description: crank mass (at its middle)}
  m2:  {value: 2.0,    unit: kg,     description: coupler mass (at its middle)}
  m3:  {value: 1.5,    unit: kg,     description: rocker mass (at its middle)}
  Ia:  {value: 0.0001, unit: kg m^2, description: each link's inertia about its own axis}
  g:   {value: 9.81,   unit: m/s^2,  description: gravity}
  c1:  {value: 0.0,    unit: N m s/rad, description: damper at the crank's pivot}
derived:
  I1: {expr: m1 * l1^2 / 12, unit: kg m^2, description: crank inertia about its middle across the link}
  I2: {expr: m2 * l2^2 / 12, unit: kg m^2, description: coupler inertia about its middle across the link}
  I3: {expr: m3 * l3^2 / 12, unit: kg m^2, description: rocker inertia about its middle across the link}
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
  - name: crank
    parent: cart
    joint: {type: revolute, coordinate: th1, origin: [xa, 0, za], rotation: [[1, 0, 0], [0, 0, -1], [0, 1, 0]], axis: z,
            damper: c1}
    mass: m1
    com: [l1 / 2, 0, 0]
    inertia: [[Ia, 0, 0], [0, I1, 0], [0, 0, I1]]
  - name: coupler
    parent: crank
    joint: {type: revolute, coordinate: th2, origin: [l1, 0, 0], axis: z}
    mass: m2
    com: [l2 / 2, 0, 0]
    inertia: [[Ia, 0, 0], [0, I2, 0], [0, 0, I2]]
  - name: rocker
    parent: cart
    joint: {type: revolute, coordinate: th3, origin: [xd, 0, zd], rotation: [[1, 0, 0], [0, 0, -1], [0, 1, 0]], axis: z}
    mass: m3
    com: [l3 / 2, 0, 0]
    inertia: [[Ia, 0, 0], [0, I3, 0], [0, 0, I3]]
contacts:
  - {name: rl, type: disc_wheel, body: rear_left,   radius: r}
  - {name: rr, type: disc_wheel, body: rear_right,  radius: r}
  - {name: fl, type: disc_wheel, body: front_left,  radius: r}
  - {name: fr, type: disc_wheel, body: front_right, radius: r}
loops:
  - name: pin_c
    type: spherical
    description: the coupler's far end pinned to the rocker's far end (C)
    body: coupler
    point: [l2, 0, 0]
    other: rocker
    other_point: [l3, 0, 0]
    solve_for: [th2, th3]
nominal: {th1: 1.5707963, th2: -1.2333, th3: 1.4886}     # crank up, the loop closed (elbow up)
independent_velocities: [V0x, th1dot]
speed: V0x
outputs:
  crank: {expr: th1, unit: rad, description: crank angle from the cart's forward axis}
