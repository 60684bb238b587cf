# The Carvallo-Whipple bicycle with a suspended front fork, in SymBRiM's components and names
# (https://github.com/mechmotum/symbrim): WhippleBicycleMoore whose front frame is a
# SuspensionRigidFrontFrameMoore: the front wheel's hub slides along the steer axis on the fork's
# lowers, compressed by front_frame_q (positive up the steer axis) against a spring-damper
# (front_frame_k, front_frame_c). The lowers are massless, as SymBRiM's are: the wheel rides on a
# massless prismatic link. The rest is bicycle_rider_lean.yaml's bicycle with its rider rigid on the
# rear frame (the rear frame carries the benchmark's 85 kg). tests/test_symbrim.py builds the same
# model in SymBRiM and compares the two.
name: bicycle_suspension
description: Whipple bicycle with a suspended front fork (SymBRiM's SuspensionRigidFrontFrameMoore)
parameters:
  g:                    {value: 9.81,            unit: m/s^2,  description: gravity}
  rear_wheel_r:         {value: 0.3,             unit: m,      description: rear wheel radius}
  rear_wheel_mass:      {value: 2.0,             unit: kg,     description: rear wheel mass}
  rear_wheel_ixx:       {value: 0.0603,          unit: kg m^2, description: rear wheel inertia about a diameter}
  rear_wheel_iyy:       {value: 0.12,            unit: kg m^2, description: rear wheel inertia about its axle}
  front_wheel_r:        {value: 0.35,            unit: m,      description: front wheel radius}
  front_wheel_mass:     {value: 3.0,             unit: kg,     description: front wheel mass}
  front_wheel_ixx:      {value: 0.1405,          unit: kg m^2, description: front wheel inertia about a diameter}
  front_wheel_iyy:      {value: 0.28,            unit: kg m^2, description: front wheel inertia about its axle}
  rear_frame_d1:        {value: 0.953457069612,  unit: m,      description: rear wheel centre to the steer axis (perpendicular)}
  rear_frame_l1:        {value: 0.470727151514,  unit: m,      description: rear wheel centre to the rear frame's mass centre along x}
  rear_frame_l2:        {value: -0.477928811465,  unit: m,      description: rear wheel centre to the rear frame's mass centre along z}
  rear_frame_body_mass: {value: 85.0,            unit: kg,     description: rear frame mass (bicycle and rider as in the benchmark)}
  rear_frame_ixx:       {value: 7.17816978,      unit: kg m^2, description: rear frame inertia (mass centre)}
  rear_frame_iyy:       {value: 11.0,             unit: kg m^2, description: rear frame inertia (mass centre)}
  rear_frame_izz:       {value: 4.82183022,      unit: kg m^2, description: rear frame inertia (mass centre)}
  rear_frame_izx:       {value: 3.82255359,      unit: kg m^2, description: rear frame inertia product (mass centre)}
  front_frame_d2:       {value: 0.267644508448,  unit: m,      description: steer axis point to the front wheel centre along the steer axis}
  front_frame_d3:       {value: 0.032071426728,  unit: m,      description: steer axis to the front wheel centre (fork offset)}
  front_frame_l3:       {value: -0.005970833924, unit: m,      description: front wheel centre to the front frame's mass centre along x}
  front_frame_l4:       {value: -0.369951820028, unit: m,      description: front wheel centre to the front frame's mass centre along z}
  front_frame_k:        {value: 20000.0,         unit: N/m,    description: fork spring stiffness}
  front_frame_c:        {value: 500.0,           unit: N s/m,  description: fork damping}
  front_frame_body_mass: {value: 4.0,            unit: kg,     description: front frame (fork and handlebar) mass}
  front_frame_ixx:      {value: 0.05841338,      unit: kg m^2, description: front frame inertia (mass centre)}
  front_frame_iyy:      {value: 0.06,            unit: kg m^2, description: front frame inertia (mass centre)}
  front_frame_izz:      {value: 0.00758662,      unit: kg m^2, description: front frame inertia (mass centre)}
  front_frame_izx:      {value: 0.00911923,      unit: kg m^2, description: front frame inertia product (mass centre)}
gravity: g
ground: {up: -z, forward: x}        # Moore: the ground's z points down
reference: {up: -z, forward: x}     # the rear frame's, before the pitch the contacts fix
bodies:
  - name: rear_frame
    mass: rear_frame_body_mass
    com: [rear_frame_l1, 0, rear_frame_l2]
    inertia: [[rear_frame_ixx, 0, rear_frame_izx], [0, rear_frame_iyy, 0], [rear_frame_izx, 0, rear_frame_izz]]
  - name: rear_wheel
    parent: rear_frame
    joint: {type: revolute, coordinate: bike_q6, rate: bike_u6, origin: [0, 0, 0], axis: y}
    mass: rear_wheel_mass
    inertia: [[rear_wheel_ixx, 0, 0], [0, rear_wheel_iyy, 0], [0, 0, rear_wheel_ixx]]
  - name: front_frame
    parent: rear_frame
    joint: {type: revolute, coordinate: bike_q7, rate: bike_u7, origin: [rear_frame_d1, 0, 0], axis: z}
    mass: front_frame_body_mass
    com: [front_frame_d3 + front_frame_l3, 0, front_frame_d2 + front_frame_l4]
    inertia: [[front_frame_ixx, 0, front_frame_izx], [0, front_frame_iyy, 0], [front_frame_izx, 0, front_frame_izz]]
  - name: lowers                    # the fork's sliders (massless): the hub moves up the steer axis
    parent: front_frame
    joint:
      type: prismatic
      coordinate: front_frame_q
      rate: front_frame_u
      origin: [front_frame_d3, 0, front_frame_d2]
      axis: [0, 0, -1]
      spring: {stiffness: front_frame_k, rest: 0}
      damper: front_frame_c
    mass: 0
    inertia: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  - name: front_wheel
    parent: lowers
    joint: {type: revolute, coordinate: bike_q8, rate: bike_u8, axis: y}
    mass: front_wheel_mass
    inertia: [[front_wheel_ixx, 0, 0], [0, front_wheel_iyy, 0], [0, 0, front_wheel_ixx]]
contacts:
  - {name: rear, type: disc_wheel, body: rear_wheel, radius: rear_wheel_r}
  - {name: front, type: disc_wheel, body: front_wheel, radius: front_wheel_r}
# the fork's static compression under the default parameters (root of its acceleration at rest):
# eig and linearize refuse a nominal state that is not steady
nominal: {front_frame_q: 0.013719524840708508}
independent_velocities: [bike_u6, Omega0x, bike_u7, front_frame_u]
speed: {velocity: bike_u6, scale: -rear_wheel_r}     # the wheel turns about y, the right: forward is bike_u6 < 0
outputs:
  steer: {expr: bike_q7, unit: rad, description: steer angle (Moore's q7)}
  compression: {expr: front_frame_q, unit: m, description: fork compression (up the steer axis)}
