# A four-wheeled cart on two rigid axles, carrying a load that swings fore and aft below a pivot.
# B0 is the cart (x forward, y left, z up, origin at the middle of the rear axle). Its four wheels
# turn about the axles on revolute joints; the load hangs from a pivot on a revolute joint about
# the cart's y axis. The 12 contact rows have rank 9: four wheels on a rigid body are three times
# redundant (four vertical rows for three vertical freedoms, and two lateral rows per axle for
# one), so mmsgen keeps 9 rows, names the dropped ones in `mmsgen info` and reports multipliers
# that are not unique. Two velocities remain: the forward speed V0x and the swing rate rpdot.
# The ground may be inclined (parameter slope): gravity then leans towards the forward axis. The
# pivot carries a torsion spring (kp) and a damper (cp), both 0 by default.
name: cart4
description: Four-wheeled cart on rigid axles (redundant contacts) with a swinging load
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
  g:   {value: 9.81,   unit: m/s^2,  description: gravity}
  slope: {value: 0.0,  unit: rad,    description: incline of the ground (descending forward)}
  kp:  {value: 0.0,    unit: N m/rad, description: torsion spring at the load's pivot}
  cp:  {value: 0.0,    unit: N m s/rad, description: damper at the load's pivot}
gravity: g
ground: {up: z, forward: x, incline: slope}   # gravity leans by slope towards +x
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
  - name: load
    parent: cart
    joint: {type: revolute, coordinate: rp, origin: [xp, 0, zp], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z,
            spring: {stiffness: kp, rest: 0}, damper: cp}
    mass: mp
    com: [0, L, 0]                  # in the load frame, whose y is the cart's -z: below the pivot
    inertia: [[Ip, 0, 0], [0, Ip, 0], [0, 0, Ip]]
contacts:
  - {name: rl, type: disc_wheel, body: rear_left,   radius: r}
  - {name: rr, type: disc_wheel, body: rear_right,  radius: r}
  - {name: fl, type: disc_wheel, body: front_left,  radius: r}
  - {name: fr, type: disc_wheel, body: front_right, radius: r}
independent_velocities: [V0x, rpdot]
speed: V0x
