# The bicycle of Mauny, Porez & Boyer (IFAC 2017) with the values of their Table 1 as printed.
#
# Same frames as bicycle_benchmark.yaml (see there): F0 at the rear hub with s0 up and n0 forward,
# the fork turning about a1 (up the head tube), the wheels spinning about their a axes. Table 1 gives
# the inertias in these body frames, rounded; the joint placement of the fork is not printed, so O1
# is put, as in the benchmark model, at the foot of the perpendicular dropped from the front hub to
# the steer axis, and the fork's centre of mass (x1, 0, z1) is taken in that frame as printed.
name: bicycle_paper
description: The bicycle of Mauny, Porez & Boyer (2017), Table 1 values as printed

parameters:
  w:     {value: 1.02,    unit: m,      description: wheel base}
  c:     {value: 0.08,    unit: m,      description: trail}
  theta: {value: 0.3141592653589793, unit: rad, description: steer axis tilt (pi/10)}
  g:     {value: 9.81,    unit: m/s^2,  description: gravity}
  h2:    {value: 0.35,    unit: m,      description: front wheel radius}
  h3:    {value: 0.3,     unit: m,      description: rear wheel radius}
  x0:    {value: 0.6,     unit: m,      description: frame mass centre along s0}
  y0:    {value: 0.3,     unit: m,      description: frame mass centre along n0}
  x1:    {value: 0.0288,  unit: m,      description: fork mass centre along s1}
  z1:    {value: 0.368,   unit: m,      description: fork mass centre along a1}
  m0:    {value: 85.0,    unit: kg,     description: frame mass}
  m1:    {value: 4.0,     unit: kg,     description: fork mass}
  m2:    {value: 3.0,     unit: kg,     description: front wheel mass}
  m3:    {value: 2.0,     unit: kg,     description: rear wheel mass}
  I0xx:  {value: 2.8,     unit: kg m^2, description: frame inertia}
  I0yy:  {value: 9.2,     unit: kg m^2, description: frame inertia}
  I0zz:  {value: 11.0,    unit: kg m^2, description: frame inertia}
  I0xy:  {value: -2.4,    unit: kg m^2, description: frame product of inertia}
  I1xx:  {value: 0.0584,  unit: kg m^2, description: fork inertia}
  I1yy:  {value: 0.06,    unit: kg m^2, description: fork inertia}
  I1zz:  {value: 0.0076,  unit: kg m^2, description: fork inertia}
  I1zx:  {value: -0.0091, unit: kg m^2, description: fork product of inertia}
  I2xx:  {value: 0.1405,  unit: kg m^2, description: front wheel diametral inertia (= I2yy)}
  I2zz:  {value: 0.28,    unit: kg m^2, description: front wheel polar inertia}
  I3xx:  {value: 0.0603,  unit: kg m^2, description: rear wheel diametral inertia (= I3yy)}
  I3zz:  {value: 0.12,    unit: kg m^2, description: rear wheel polar inertia}

derived:
  O1s: cos(theta)*(c*sin(theta) + h2*cos(theta)) - h3
  O1n: w + c - sin(theta)*(c*sin(theta) + h2*cos(theta))
  fo: h2*sin(theta) - c*cos(theta)

gravity: g
ground: {up: x, forward: y}
reference: {up: x, forward: y}

bodies:
  - name: frame
    mass: m0
    com: [x0, y0, 0]
    inertia: [[I0xx, I0xy, 0], [I0xy, I0yy, 0], [0, 0, I0zz]]
  - name: fork
    parent: frame
    joint:
      type: revolute
      coordinate: r1
      rate: r1dot
      origin: [O1s, O1n, 0]
      rotation: [[sin(theta), 0, cos(theta)], [cos(theta), 0, -sin(theta)], [0, 1, 0]]
      axis: z
    mass: m1
    com: [x1, 0, z1]
    inertia: [[I1xx, 0, I1zx], [0, I1yy, 0], [I1zx, 0, I1zz]]
  - name: front_wheel
    parent: fork
    joint:
      type: revolute
      coordinate: r2
      rate: r2dot
      origin: [fo, 0, 0]
      rotation: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
      axis: z
    mass: m2
    inertia: [[I2xx, 0, 0], [0, I2xx, 0], [0, 0, I2zz]]
  - name: rear_wheel
    parent: frame
    joint:
      type: revolute
      coordinate: r3
      rate: r3dot
      axis: z
    mass: m3
    inertia: [[I3xx, 0, 0], [0, I3xx, 0], [0, 0, I3zz]]

contacts:
  - {name: front, type: disc_wheel, body: front_wheel, radius: h2, angle_name: psi2}
  - {name: rear,  type: disc_wheel, body: rear_wheel,  radius: h3, angle_name: psi3}

independent_velocities: [V0y, Omega0y, r1dot]
speed: V0y

outputs:
  steer: {expr: -r1, unit: rad, description: "steer angle, Meijaard's convention (positive steers right)"}
