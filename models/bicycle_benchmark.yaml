# The benchmark bicycle of Meijaard, Papadopoulos, Ruina & Schwab (2007), Proc. R. Soc. A 463,
# in the body frames of Mauny, Porez & Boyer (IFAC 2017), section 7.
#
# Frames (paper): each frame is (O, s, n, a) = (x, y, z). The ground frame has s_e up and n_e forward
# (a_e = s_e x n_e points left). B0 is the rear frame with O0 at the rear hub, s0 up and n0 forward at
# the nominal configuration. B1 is the fork, turning about a1, which points up the head tube, so
# r1 > 0 steers left (Meijaard's steer is -r1). B2 is the front wheel, B3 the rear wheel; both
# spin about their a axis.
#
# Every number is an expression of the benchmark's own parameters (Meijaard 2007, Table 1;
# tests/data/meijaard2007.json), never a rounded value.
name: bicycle_benchmark
description: Meijaard et al. (2007) benchmark bicycle in the frames of Mauny, Porez & Boyer (2017)

parameters:
  w:      {value: 1.02,    unit: m,      description: wheel base}
  c:      {value: 0.08,    unit: m,      description: trail}
  lambda: {value: 0.3141592653589793, unit: rad, description: steer axis tilt (pi/10)}
  g:      {value: 9.81,    unit: N/kg,   description: gravity}
  rR:     {value: 0.3,     unit: m,      description: rear wheel radius}
  mR:     {value: 2.0,     unit: kg,     description: rear wheel mass}
  IRxx:   {value: 0.0603,  unit: kg m^2, description: rear wheel moment of inertia about a diameter}
  IRyy:   {value: 0.12,    unit: kg m^2, description: rear wheel polar moment of inertia}
  xB:     {value: 0.3,     unit: m,      description: "rear body mass centre, forward of the rear contact"}
  zB:     {value: -0.9,    unit: m,      description: "rear body mass centre, z down from the ground"}
  mB:     {value: 85.0,    unit: kg,     description: rear body mass}
  IBxx:   {value: 9.2,     unit: kg m^2, description: "rear body inertia (x forward, y right, z down)"}
  IByy:   {value: 11.0,    unit: kg m^2, description: rear body inertia}
  IBzz:   {value: 2.8,     unit: kg m^2, description: rear body inertia}
  IBxz:   {value: 2.4,     unit: kg m^2, description: rear body product of inertia}
  xH:     {value: 0.9,     unit: m,      description: "fork and handlebar mass centre, forward"}
  zH:     {value: -0.7,    unit: m,      description: "fork and handlebar mass centre, z down"}
  mH:     {value: 4.0,     unit: kg,     description: fork and handlebar mass}
  IHxx:   {value: 0.05892, unit: kg m^2, description: fork and handlebar inertia (global axes)}
  IHyy:   {value: 0.06,    unit: kg m^2, description: fork and handlebar inertia}
  IHzz:   {value: 0.00708, unit: kg m^2, description: fork and handlebar inertia}
  IHxz:   {value: -0.00756, unit: kg m^2, description: fork and handlebar product of inertia}
  rF:     {value: 0.35,    unit: m,      description: front wheel radius}
  mF:     {value: 3.0,     unit: kg,     description: front wheel mass}
  IFxx:   {value: 0.1405,  unit: kg m^2, description: front wheel moment of inertia about a diameter}
  IFyy:   {value: 0.28,    unit: kg m^2, description: front wheel polar moment of inertia}

derived:
  sl: sin(lambda)
  cl: cos(lambda)
  # distance along the steer axis from the ground point (w + c, 0) to the foot of the perpendicular
  # dropped from the front hub
  dsteer: c*sin(lambda) + rF*cos(lambda)
  # O1: that foot, in F0 (s0 = height above the rear hub, n0 = forward of it)
  O1s: cos(lambda)*(c*sin(lambda) + rF*cos(lambda)) - rR
  O1n: w + c - sin(lambda)*(c*sin(lambda) + rF*cos(lambda))
  # fork offset: distance from the steer axis to the front hub, along s1
  fo: rF*sin(lambda) - c*cos(lambda)
  # the fork's mass centre relative to O1, as (height, forward) in F0 at the nominal configuration
  dHs: -zH - cos(lambda)*(c*sin(lambda) + rF*cos(lambda))
  dHn: xH - w - c + sin(lambda)*(c*sin(lambda) + rF*cos(lambda))

gravity: g
ground: {up: x, forward: y}       # s_e vertical, n_e the heading at zero yaw
reference: {up: x, forward: y}    # s0 up, n0 forward (for yaw, roll, pitch in Meijaard's convention)

bodies:
  - name: frame                   # B0, rear body and rider
    mass: mB
    com: [-zB - rR, xB, 0]
    # Meijaard's IB in (x fwd, y right, z down) seen in (s0, n0, a0) = (-z, x, -y)
    inertia: [[IBzz, -IBxz, 0], [-IBxz, IBxx, 0], [0, 0, IByy]]
  - name: fork                    # B1, fork and handlebar
    parent: frame
    joint:
      type: revolute
      coordinate: r1
      rate: r1dot
      origin: [O1s, O1n, 0]
      # columns: s1 = (sin l, cos l, 0), n1 = a0, a1 = (cos l, -sin l, 0) (up the head tube)
      rotation: [[sl, 0, cl], [cl, 0, -sl], [0, 1, 0]]
      axis: z
    mass: mH
    com: [dHs*sl + dHn*cl, 0, dHs*cl - dHn*sl]
    # Meijaard's IH seen in (s1, n1, a1) = ((cos l, 0, -sin l), (0, -1, 0), (-sin l, 0, -cos l))
    inertia:
      - [cl**2*IHxx - 2*sl*cl*IHxz + sl**2*IHzz, 0, -sl*cl*IHxx + (sl**2 - cl**2)*IHxz + sl*cl*IHzz]
      - [0, IHyy, 0]
      - [-sl*cl*IHxx + (sl**2 - cl**2)*IHxz + sl*cl*IHzz, 0, sl**2*IHxx + 2*sl*cl*IHxz + cl**2*IHzz]
  - name: front_wheel             # B2
    parent: fork
    joint:
      type: revolute
      coordinate: r2
      rate: r2dot
      origin: [fo, 0, 0]
      # s2 = a1, n2 = s1, a2 = n1 (the axle)
      rotation: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
      axis: z
    mass: mF
    com: [0, 0, 0]
    inertia: [[IFxx, 0, 0], [0, IFxx, 0], [0, 0, IFyy]]
  - name: rear_wheel              # B3
    parent: frame
    joint:
      type: revolute
      coordinate: r3
      rate: r3dot
      origin: [0, 0, 0]
      axis: z
    mass: mR
    com: [0, 0, 0]
    inertia: [[IRxx, 0, 0], [0, IRxx, 0], [0, 0, IRyy]]

contacts:                         # front first: lambda1..3 front, lambda4..6 rear (paper, Fig. 8)
  - {name: front, type: disc_wheel, body: front_wheel, radius: rF, angle_name: psi2}
  - {name: rear,  type: disc_wheel, body: rear_wheel,  radius: rR, angle_name: psi3}

independent_velocities: [V0y, Omega0y, r1dot]
speed: V0y

outputs:
  steer: {expr: -r1, unit: rad, description: "steer angle, Meijaard's convention (positive steers right)"}
