# A uniform thin disc rolling without slipping (the rolling coin). B0 is the disc: x up and y
# forward at the upright nominal attitude, z its axle (pointing left). Being axisymmetric with its
# only contact a wheel on that axle, it is written in a non-spinning frame (the frame turns with
# the disc's angular velocity less its spin), so steady rolling is a steady state. The independent
# velocities are the angular velocity's components: those of the centre's velocity follow from it
# (V = -Omega x P) whatever the frame's turn about the axle, where taking V0y independent would make
# the partition singular at a quarter turn. The forward speed of the centre is r Omega0z (speed
# below, with its scale r): upright rolling is stable above v = sqrt(g r / 3) (tests/test_disc.py).
name: rolling_disc
description: Uniform thin disc rolling without slipping
parameters:
  r: {value: 0.1, unit: m, description: radius}
  m: {value: 0.5, unit: kg, description: mass}
  g: {value: 9.81, unit: m/s^2, description: gravity}
gravity: g
ground: {up: z, forward: x}
reference: {up: x, forward: y}
bodies:
  - name: disc
    mass: m
    inertia: [[m*r**2/4, 0, 0], [0, m*r**2/4, 0], [0, 0, m*r**2/2]]
contacts:
  - {name: rim, type: disc_wheel, body: disc, radius: r, axis: z, angle_name: psi}
independent_velocities: [Omega0x, Omega0y, Omega0z]
speed: {velocity: Omega0z, scale: r}   # the centre's forward speed is r Omega0z
