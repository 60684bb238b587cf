# A uniform solid ball rolling without slipping on a ground inclined by `slope` (test model):
# its centre accelerates down the slope at 5/7 g sin(slope) whatever it spins about.
name: rolling_ball
description: Uniform ball rolling on an inclined plane
parameters:
  m:     {value: 2.0,  unit: kg,  description: mass}
  R:     {value: 0.1,  unit: m,   description: radius}
  slope: {value: 0.2,  unit: rad, description: incline of the ground}
  g:     {value: 9.81, unit: m/s^2, description: gravity}
gravity: g
ground: {up: z, forward: x, incline: slope}
bodies:
  - name: ball
    mass: m
    inertia: [[2*m*R**2/5, 0, 0], [0, 2*m*R**2/5, 0], [0, 0, 2*m*R**2/5]]
contacts:
  - {name: foot, type: sphere, body: ball, radius: R}
independent_velocities: [Omega0x, Omega0y, Omega0z]
