# The snakeboard of Ostrowski, Burdick, Lewis & Murray (1995), cited in the paper: a board (B0)
# with a wheel platform at each end, each turning about the vertical on a revolute joint, and a
# rotor (the rider's twisting torso) turning about the vertical at the board's centre. Each
# platform's wheels are a skate at its centre (no slip across the wheels, no penetration) and a
# frictionless support beside it (which keeps the board from rolling). The 6 rows have rank 5:
# four vertical rows hold three vertical freedoms, so one is dropped (mmsgen info says which).
# Four velocities remain: the board's forward speed, the rotor rate and the two platform rates.
# Torsion springs (the rider's ankles, kw) pull the platforms back to the board's axis: with the
# forward speed independent, a platform across the board (phi = +-pi/2) is a singular chart.
# B0's frame: x forward along the board, z up, origin at the board's centre, a height hb above
# the ground; the platforms' frames are on the ground below the board's ends.
name: snakeboard
description: Snakeboard (Ostrowski et al. 1995) - board, rotor and two wheel platforms on skates
parameters:
  mb:  {value: 3.0,   unit: kg,     description: board mass}
  Ibx: {value: 0.02,  unit: kg m^2, description: board inertia about its long axis}
  Iby: {value: 0.13,  unit: kg m^2, description: board inertia about its lateral axis}
  Ibz: {value: 0.14,  unit: kg m^2, description: board inertia about the vertical}
  l:   {value: 0.35,  unit: m,      description: half the distance between the platforms}
  hb:  {value: 0.08,  unit: m,      description: height of the board above the ground}
  mr:  {value: 2.0,   unit: kg,     description: rotor mass}
  hr:  {value: 0.3,   unit: m,      description: height of the rotor's mass centre above the board}
  Jrd: {value: 0.3,   unit: kg m^2, description: rotor inertia about a horizontal axis}
  Jr:  {value: 0.5,   unit: kg m^2, description: rotor inertia about the vertical}
  mw:  {value: 1.0,   unit: kg,     description: mass of each wheel platform}
  Jwd: {value: 0.01,  unit: kg m^2, description: platform inertia about a horizontal axis}
  Jw:  {value: 0.02,  unit: kg m^2, description: platform inertia about the vertical}
  sw:  {value: 0.06,  unit: m,      description: offset of each platform's support beside its skate}
  kw:  {value: 5.0,   unit: N m/rad, description: torsion spring of each platform (the rider's ankles)}
  g:   {value: 9.81,  unit: m/s^2,  description: gravity}
gravity: g
ground: {up: z, forward: x}
reference: {up: z, forward: x}
bodies:
  - name: board
    mass: mb
    inertia: [[Ibx, 0, 0], [0, Iby, 0], [0, 0, Ibz]]
  - name: rotor
    parent: board
    joint: {type: revolute, coordinate: psi, axis: z}
    mass: mr
    com: [0, 0, hr]
    inertia: [[Jrd, 0, 0], [0, Jrd, 0], [0, 0, Jr]]
  - name: front
    parent: board
    joint: {type: revolute, coordinate: phif, origin: [l, 0, -hb], axis: z, spring: {stiffness: kw}}
    mass: mw
    inertia: [[Jwd, 0, 0], [0, Jwd, 0], [0, 0, Jw]]
  - name: back
    parent: board
    joint: {type: revolute, coordinate: phib, origin: [-l, 0, -hb], axis: z, spring: {stiffness: kw}}
    mass: mw
    inertia: [[Jwd, 0, 0], [0, Jwd, 0], [0, 0, Jw]]
contacts:
  - {name: front_skate, type: skate, body: front, point: [0, 0, 0], direction: x}
  - {name: front_side, type: point_support, body: front, point: [0, sw, 0]}
  - {name: back_skate, type: skate, body: back, point: [0, 0, 0], direction: x}
  - {name: back_side, type: point_support, body: back, point: [0, sw, 0]}
independent_velocities: [V0x, psidot, phifdot, phibdot]
