# The Carvallo-Whipple bicycle with a rider whose upper body leans on the seat, in SymBRiM's
# components and names (TU Delft's bicycle-rider framework, https://github.com/mechmotum/symbrim):
# WhippleBicycleMoore (RigidRearFrame, RigidFrontFrame, two KnifeEdgeWheel on NonHolonomicTire,
# FlatGround) with a Rider made of a PlanarPelvis on a SideLeanSeat, loaded by
# SideLeanSeatSpringDamper and SideLeanSeatTorque. Every parameter is named as SymBRiM names its
# symbol; tests/test_symbrim.py builds the same model in SymBRiM and compares the two.
# Moore's convention: the ground's z points down; the rear frame's z runs down the steer axis, its
# x forward at right angles to it, its y to the right; its origin is the rear wheel's centre. The
# pitch (Moore's q5) is then about the steer axis tilt, and the projection solves it.
# The values: the benchmark's wheels, and a rear frame (bicycle and lower body, 50 kg) and upper
# body (35 kg) of their own, written in Moore's frame from benchmark-style coordinates (x forward,
# z down, origin at the rear contact; wheelbase 1.02 m, trail 0.08 m, steer axis tilt pi/10):
# d1 = cos(tilt) (trail + wheelbase - rR tan(tilt)), and the others by projecting the points and
# rotating the inertias onto the frame's axes.
name: bicycle_rider_lean
description: Whipple bicycle with a leaning upper body (SymBRiM's WhippleBicycleMoore, PlanarPelvis, SideLeanSeat)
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
  rear_frame_l1:        {value: 0.424374602357,  unit: m,      description: rear wheel centre to the rear frame's mass centre along x}
  rear_frame_l2:        {value: -0.33527033402,  unit: m,      description: rear wheel centre to the rear frame's mass centre along z}
  rear_frame_d4:        {value: 0.438625175418,  unit: m,      description: rear wheel centre to the saddle along x}
  rear_frame_d5:        {value: -0.540932486998, unit: m,      description: rear wheel centre to the saddle along z}
  rear_frame_body_mass: {value: 50.0,            unit: kg,     description: rear frame mass (bicycle and lower body)}
  rear_frame_ixx:       {value: 3.96998659,      unit: kg m^2, description: rear frame inertia (mass centre)}
  rear_frame_iyy:       {value: 6.0,             unit: kg m^2, description: rear frame inertia (mass centre)}
  rear_frame_izz:       {value: 2.63001341,      unit: kg m^2, description: rear frame inertia (mass centre)}
  rear_frame_izx:       {value: 1.97005532,      unit: kg m^2, description: rear frame inertia product (mass centre)}
  front_frame_d2:       {value: 0.267644508448,  unit: m,      description: steer axis point to the front wheel centre along the steer axis}
  front_frame_d3:       {value: 0.032071426728,  unit: m,      description: steer axis to the front wheel centre (fork offset)}
  front_frame_l3:       {value: -0.005970833924, unit: m,      description: front wheel centre to the front frame's mass centre along x}
  front_frame_l4:       {value: -0.369951820028, unit: m,      description: front wheel centre to the front frame's mass centre along z}
  front_frame_body_mass: {value: 4.0,            unit: kg,     description: front frame (fork and handlebar) mass}
  front_frame_ixx:      {value: 0.05841338,      unit: kg m^2, description: front frame inertia (mass centre)}
  front_frame_iyy:      {value: 0.06,            unit: kg m^2, description: front frame inertia (mass centre)}
  front_frame_izz:      {value: 0.00758662,      unit: kg m^2, description: front frame inertia (mass centre)}
  front_frame_izx:      {value: 0.00911923,      unit: kg m^2, description: front frame inertia product (mass centre)}
  pelvis_mass:          {value: 35.0,            unit: kg,     description: upper body mass}
  pelvis_com_height:    {value: 0.35,            unit: m,      description: lean point to the upper body's mass centre (up)}
  pelvis_ixx:           {value: 1.5,             unit: kg m^2, description: upper body inertia (mass centre)}
  pelvis_iyy:           {value: 1.4,             unit: kg m^2, description: upper body inertia (mass centre)}
  pelvis_izz:           {value: 0.4,             unit: kg m^2, description: upper body inertia (mass centre)}
  pelvis_ixy:           {value: 0.0,             unit: kg m^2, description: upper body inertia product (mass centre)}
  pelvis_iyz:           {value: 0.0,             unit: kg m^2, description: upper body inertia product (mass centre)}
  pelvis_izx:           {value: 0.05,            unit: kg m^2, description: upper body inertia product (mass centre)}
  seat_alpha:           {value: 0.1,             unit: rad,    description: lean axis pitched from the rear frame's x towards -z}
  seat_k:               {value: 400.0,           unit: N m/rad, description: lean stiffness}
  seat_c:               {value: 10.0,            unit: N m s/rad, description: lean damping}
  seat_q_ref:           {value: 0.0,             unit: rad,    description: lean reference angle}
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
  - name: front_wheel
    parent: front_frame
    joint: {type: revolute, coordinate: bike_q8, rate: bike_u8, origin: [front_frame_d3, 0, front_frame_d2], axis: y}
    mass: front_wheel_mass
    inertia: [[front_wheel_ixx, 0, 0], [0, front_wheel_iyy, 0], [0, 0, front_wheel_ixx]]
  - name: pelvis                    # SideLeanSeat: about the lean axis through the saddle
    parent: rear_frame
    joint:
      type: revolute
      coordinate: seat_q
      rate: seat_u
      origin: [rear_frame_d4, 0, rear_frame_d5]
      # the pelvis's x on the lean axis cos(alpha) x - sin(alpha) z: a turn by alpha about y
      rotation: [[cos(seat_alpha), 0, sin(seat_alpha)], [0, 1, 0], [-sin(seat_alpha), 0, cos(seat_alpha)]]
      axis: x
      spring: {stiffness: seat_k, rest: seat_q_ref}
      damper: seat_c
    mass: pelvis_mass
    com: [0, 0, -pelvis_com_height]
    inertia: [[pelvis_ixx, pelvis_ixy, pelvis_izx], [pelvis_ixy, pelvis_iyy, pelvis_iyz], [pelvis_izx, pelvis_iyz, pelvis_izz]]
contacts:
  - {name: rear, type: disc_wheel, body: rear_wheel, radius: rear_wheel_r}
  - {name: front, type: disc_wheel, body: front_wheel, radius: front_wheel_r}
independent_velocities: [bike_u6, Omega0x, bike_u7, seat_u]
speed: {velocity: bike_u6, scale: -rear_wheel_r}     # the wheel turns about y, the right: forward is bike_u6 < 0
outputs:
  steer: {expr: bike_q7, unit: rad, description: steer angle (Moore's q7)}
  lean: {expr: seat_q, unit: rad, description: upper body lean angle on the seat}
