# A self-balancing two-wheeled robot: a body (B0) on a common axle, with a wheel at each end of it.
# B0's frame has its origin at the middle of the axle, x forward, y along the axle (left), z up at
# the upright configuration; its mass centre is a height l above the axle. The wheels turn about
# the axle on revolute joints driven by the torques tau_rL, tau_rR (their reaction acts on the
# body). Both wheels roll without slipping: 6 constraint rows of rank 5, since the two wheels on
# one rigid axle forbid the same sideways motion twice (mmsgen info names the dropped row).
# Three velocities remain: the body's pitch rate and the two wheel rates.
name: two_wheeled_robot
description: Two-wheeled self-balancing robot (inverted pendulum on a common wheel axle)
parameters:
  mb:  {value: 10.0,  unit: kg,     description: body mass}
  l:   {value: 0.4,   unit: m,      description: height of the body's mass centre above the axle}
  Ibx: {value: 0.6,   unit: kg m^2, description: body inertia about its forward axis (at its mass centre)}
  Iby: {value: 0.5,   unit: kg m^2, description: body inertia about the axle direction (at its mass centre)}
  Ibz: {value: 0.3,   unit: kg m^2, description: body inertia about its vertical axis (at its mass centre)}
  d:   {value: 0.25,  unit: m,      description: half the track (axle middle to each wheel)}
  r:   {value: 0.15,  unit: m,      description: wheel radius}
  mw:  {value: 1.2,   unit: kg,     description: mass of each wheel}
  Iwd: {value: 0.008, unit: kg m^2, description: wheel inertia about a diameter}
  Iwa: {value: 0.0135, unit: kg m^2, description: wheel inertia about its axle}
  g:   {value: 9.81,  unit: m/s^2,  description: gravity}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: body
    mass: mb
    com: [0, 0, l]
    inertia: [[Ibx, 0, 0], [0, Iby, 0], [0, 0, Ibz]]
  - name: wheel_left
    parent: body
    joint:
      type: revolute
      coordinate: rL
      origin: [0, d, 0]
      rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]    # the wheel's z (its axle) along the body's y
      axis: z
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
  - name: wheel_right
    parent: body
    joint:
      type: revolute
      coordinate: rR
      origin: [0, -d, 0]
      rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
      axis: z
    mass: mw
    inertia: [[Iwd, 0, 0], [0, Iwd, 0], [0, 0, Iwa]]
contacts:
  - {name: left,  type: disc_wheel, body: wheel_left,  radius: r}
  - {name: right, type: disc_wheel, body: wheel_right, radius: r}
independent_velocities: [Omega0y, rLdot, rRdot]
