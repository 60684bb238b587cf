# The Whipple bicycle with a rider who leans on the seat and holds the handlebar, in SymBRiM's
# components and names (https://github.com/mechmotum/symbrim): bicycle_rider_lean.yaml's
# WhippleBicycleMoore and SideLeanSeat, with a Rider of a PlanarPelvis, a PlanarTorso on it
# (FixedSacrum), and two PinElbowStick arms on SphericalShoulders whose hands hold the handlebar
# (HolonomicHandGrips): two loop closures of three rows each, between the forearms and the front
# frame. tests/test_symbrim.py builds the same model in SymBRiM and compares the two.
# A spherical shoulder is SymBRiM's body-fixed Y-X-Z rotation (flexion, adduction, endorotation),
# written here as three revolute joints whose two inner links are massless; the left shoulder's
# adduction turns about -x and the right's endorotation about -z, as SymBRiM's signs have it.
# Each arm keeps one motion of its own, its swivel about the line from shoulder to hand: the
# shoulder's endorotation is independent, and the projection closes each loop through the
# flexion, the adduction and the elbow.
name: bicycle_rider_arms
description: Whipple bicycle with a leaning rider whose hands hold the handlebar (SymBRiM's arms and HolonomicHandGrips)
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
  front_frame_d6:       {value: -0.15,           unit: m,      description: steer axis to the hand grips (ahead if positive)}
  front_frame_d7:       {value: 0.25,            unit: m,      description: half the distance between the hand grips}
  front_frame_d8:       {value: -0.6,            unit: m,      description: steer axis point to the grips along the steer axis (below if positive)}
  pelvis_mass:          {value: 12.0,            unit: kg,     description: pelvis mass}
  pelvis_com_height:    {value: 0.1,             unit: m,      description: lean point to the pelvis's mass centre (up)}
  pelvis_ixx:           {value: 0.12,            unit: kg m^2, description: pelvis inertia (mass centre)}
  pelvis_iyy:           {value: 0.1,             unit: kg m^2, description: pelvis inertia (mass centre)}
  pelvis_izz:           {value: 0.14,            unit: kg m^2, description: pelvis inertia (mass centre)}
  pelvis_ixy:           {value: 0.0,             unit: kg m^2, description: pelvis inertia product (mass centre)}
  pelvis_iyz:           {value: 0.0,             unit: kg m^2, description: pelvis inertia product (mass centre)}
  pelvis_izx:           {value: 0.01,            unit: kg m^2, description: pelvis inertia product (mass centre)}
  sacrum_d_p_t:         {value: 0.2,             unit: m,      description: pelvis's mass centre to the torso's (up)}
  torso_mass:           {value: 25.0,            unit: kg,     description: torso mass (with the head)}
  torso_shoulder_height: {value: 0.25,           unit: m,      description: torso's mass centre to the shoulders (up)}
  torso_shoulder_width: {value: 0.4,             unit: m,      description: distance between the shoulders}
  torso_ixx:            {value: 1.0,             unit: kg m^2, description: torso inertia (mass centre)}
  torso_iyy:            {value: 0.9,             unit: kg m^2, description: torso inertia (mass centre)}
  torso_izz:            {value: 0.3,             unit: kg m^2, description: torso inertia (mass centre)}
  torso_ixy:            {value: 0.0,             unit: kg m^2, description: torso inertia product (mass centre)}
  torso_iyz:            {value: 0.0,             unit: kg m^2, description: torso inertia product (mass centre)}
  torso_izx:            {value: 0.03,            unit: kg m^2, description: torso inertia product (mass centre)}
  left_arm_l_upper_arm:      {value: 0.33,  unit: m,      description: left upper arm length}
  left_arm_l_upper_arm_com:  {value: 0.15,  unit: m,      description: left shoulder to the upper arm's mass centre}
  left_arm_l_forearm:        {value: 0.47,  unit: m,      description: left forearm length (elbow to the hand)}
  left_arm_l_forearm_com:    {value: 0.2,   unit: m,      description: left elbow to the forearm's mass centre}
  left_arm_upper_arm_mass:   {value: 2.0,   unit: kg,     description: left upper arm mass}
  left_arm_forearm_mass:     {value: 1.5,   unit: kg,     description: left forearm mass (with the hand)}
  left_arm_upper_arm_ixx: {value: 0.015, unit: kg m^2, description: left upper arm inertia (mass centre)}
  left_arm_upper_arm_iyy: {value: 0.015, unit: kg m^2, description: left upper arm inertia (mass centre)}
  left_arm_upper_arm_izz: {value: 0.002, unit: kg m^2, description: left upper arm inertia (mass centre)}
  left_arm_upper_arm_ixy: {value: 0.0, unit: kg m^2, description: left upper arm inertia (mass centre)}
  left_arm_upper_arm_iyz: {value: 0.0, unit: kg m^2, description: left upper arm inertia (mass centre)}
  left_arm_upper_arm_izx: {value: 0.0, unit: kg m^2, description: left upper arm inertia (mass centre)}
  left_arm_forearm_ixx: {value: 0.02, unit: kg m^2, description: left forearm inertia (mass centre)}
  left_arm_forearm_iyy: {value: 0.02, unit: kg m^2, description: left forearm inertia (mass centre)}
  left_arm_forearm_izz: {value: 0.0015, unit: kg m^2, description: left forearm inertia (mass centre)}
  left_arm_forearm_ixy: {value: 0.0, unit: kg m^2, description: left forearm inertia (mass centre)}
  left_arm_forearm_iyz: {value: 0.0, unit: kg m^2, description: left forearm inertia (mass centre)}
  left_arm_forearm_izx: {value: 0.0, unit: kg m^2, description: left forearm inertia (mass centre)}
  right_arm_l_upper_arm:      {value: 0.33,  unit: m,      description: right upper arm length}
  right_arm_l_upper_arm_com:  {value: 0.15,  unit: m,      description: right shoulder to the upper arm's mass centre}
  right_arm_l_forearm:        {value: 0.47,  unit: m,      description: right forearm length (elbow to the hand)}
  right_arm_l_forearm_com:    {value: 0.2,   unit: m,      description: right elbow to the forearm's mass centre}
  right_arm_upper_arm_mass:   {value: 2.0,   unit: kg,     description: right upper arm mass}
  right_arm_forearm_mass:     {value: 1.5,   unit: kg,     description: right forearm mass (with the hand)}
  right_arm_upper_arm_ixx: {value: 0.015, unit: kg m^2, description: right upper arm inertia (mass centre)}
  right_arm_upper_arm_iyy: {value: 0.015, unit: kg m^2, description: right upper arm inertia (mass centre)}
  right_arm_upper_arm_izz: {value: 0.002, unit: kg m^2, description: right upper arm inertia (mass centre)}
  right_arm_upper_arm_ixy: {value: 0.0, unit: kg m^2, description: right upper arm inertia (mass centre)}
  right_arm_upper_arm_iyz: {value: 0.0, unit: kg m^2, description: right upper arm inertia (mass centre)}
  right_arm_upper_arm_izx: {value: 0.0, unit: kg m^2, description: right upper arm inertia (mass centre)}
  right_arm_forearm_ixx: {value: 0.02, unit: kg m^2, description: right forearm inertia (mass centre)}
  right_arm_forearm_iyy: {value: 0.02, unit: kg m^2, description: right forearm inertia (mass centre)}
  right_arm_forearm_izz: {value: 0.0015, unit: kg m^2, description: right forearm inertia (mass centre)}
  right_arm_forearm_ixy: {value: 0.0, unit: kg m^2, description: right forearm inertia (mass centre)}
  right_arm_forearm_iyz: {value: 0.0, unit: kg m^2, description: right forearm inertia (mass centre)}
  right_arm_forearm_izx: {value: 0.0, unit: kg m^2, description: right forearm inertia (mass centre)}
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
  - name: torso                     # FixedSacrum: welded on the pelvis, its frame the pelvis's
    parent: pelvis
    joint: {type: fixed, origin: [0, 0, -pelvis_com_height - sacrum_d_p_t]}
    mass: torso_mass
    inertia: [[torso_ixx, torso_ixy, torso_izx], [torso_ixy, torso_iyy, torso_iyz], [torso_izx, torso_iyz, torso_izz]]
  - name: left_shoulder_flexion      # SphericalShoulder, 1 of 3: flexion about y (massless link)
    parent: torso
    joint: {type: revolute, coordinate: left_shoulder_q_flexion, rate: left_shoulder_u_flexion,
            origin: [0, -torso_shoulder_width / 2, -torso_shoulder_height], axis: y}
    mass: 0
    inertia: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  - name: left_shoulder_adduction    # 2 of 3: adduction about -x (massless link)
    parent: left_shoulder_flexion
    joint: {type: revolute, coordinate: left_shoulder_q_adduction, rate: left_shoulder_u_adduction, axis: -x}
    mass: 0
    inertia: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  - name: left_upper_arm             # 3 of 3: endorotation about z; the arm runs along its z
    parent: left_shoulder_adduction
    joint: {type: revolute, coordinate: left_shoulder_q_rotation, rate: left_shoulder_u_rotation, axis: z}
    mass: left_arm_upper_arm_mass
    com: [0, 0, left_arm_l_upper_arm_com]
    inertia:
      - [left_arm_upper_arm_ixx, left_arm_upper_arm_ixy, left_arm_upper_arm_izx]
      - [left_arm_upper_arm_ixy, left_arm_upper_arm_iyy, left_arm_upper_arm_iyz]
      - [left_arm_upper_arm_izx, left_arm_upper_arm_iyz, left_arm_upper_arm_izz]
  - name: left_forearm               # PinElbowStick: the elbow about the upper arm's y
    parent: left_upper_arm
    joint: {type: revolute, coordinate: left_arm_q_elbow_flexion, rate: left_arm_u_elbow_flexion,
            origin: [0, 0, left_arm_l_upper_arm], axis: y}
    mass: left_arm_forearm_mass
    com: [0, 0, left_arm_l_forearm_com]
    inertia:
      - [left_arm_forearm_ixx, left_arm_forearm_ixy, left_arm_forearm_izx]
      - [left_arm_forearm_ixy, left_arm_forearm_iyy, left_arm_forearm_iyz]
      - [left_arm_forearm_izx, left_arm_forearm_iyz, left_arm_forearm_izz]
  - name: right_shoulder_flexion      # SphericalShoulder, 1 of 3: flexion about y (massless link)
    parent: torso
    joint: {type: revolute, coordinate: right_shoulder_q_flexion, rate: right_shoulder_u_flexion,
            origin: [0, torso_shoulder_width / 2, -torso_shoulder_height], axis: y}
    mass: 0
    inertia: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  - name: right_shoulder_adduction    # 2 of 3: adduction about x (massless link)
    parent: right_shoulder_flexion
    joint: {type: revolute, coordinate: right_shoulder_q_adduction, rate: right_shoulder_u_adduction, axis: x}
    mass: 0
    inertia: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  - name: right_upper_arm             # 3 of 3: endorotation about -z; the arm runs along its z
    parent: right_shoulder_adduction
    joint: {type: revolute, coordinate: right_shoulder_q_rotation, rate: right_shoulder_u_rotation, axis: -z}
    mass: right_arm_upper_arm_mass
    com: [0, 0, right_arm_l_upper_arm_com]
    inertia:
      - [right_arm_upper_arm_ixx, right_arm_upper_arm_ixy, right_arm_upper_arm_izx]
      - [right_arm_upper_arm_ixy, right_arm_upper_arm_iyy, right_arm_upper_arm_iyz]
      - [right_arm_upper_arm_izx, right_arm_upper_arm_iyz, right_arm_upper_arm_izz]
  - name: right_forearm               # PinElbowStick: the elbow about the upper arm's y
    parent: right_upper_arm
    joint: {type: revolute, coordinate: right_arm_q_elbow_flexion, rate: right_arm_u_elbow_flexion,
            origin: [0, 0, right_arm_l_upper_arm], axis: y}
    mass: right_arm_forearm_mass
    com: [0, 0, right_arm_l_forearm_com]
    inertia:
      - [right_arm_forearm_ixx, right_arm_forearm_ixy, right_arm_forearm_izx]
      - [right_arm_forearm_ixy, right_arm_forearm_iyy, right_arm_forearm_iyz]
      - [right_arm_forearm_izx, right_arm_forearm_iyz, right_arm_forearm_izz]
contacts:
  - {name: rear, type: disc_wheel, body: rear_wheel, radius: rear_wheel_r}
  - {name: front, type: disc_wheel, body: front_wheel, radius: front_wheel_r}
loops:                              # HolonomicHandGrips: each hand on its grip of the front frame
  - name: left_hand
    type: spherical
    body: left_forearm
    point: [0, 0, left_arm_l_forearm]
    other: front_frame
    other_point: [front_frame_d6, -front_frame_d7, front_frame_d8]
    solve_for: [left_shoulder_q_flexion, left_shoulder_q_adduction, left_arm_q_elbow_flexion]
  - name: right_hand
    type: spherical
    body: right_forearm
    point: [0, 0, right_arm_l_forearm]
    other: front_frame
    other_point: [front_frame_d6, front_frame_d7, front_frame_d8]
    solve_for: [right_shoulder_q_flexion, right_shoulder_q_adduction, right_arm_q_elbow_flexion]
# the arms' static equilibrium with the default parameters: each swivel where gravity holds the arm
# still (found by root-finding the swivel's acceleration); eig and linearize refuse a nominal state
# that is not steady, so a changed arm or grip needs its own
nominal: {left_shoulder_q_rotation: -0.0877829629888745, right_shoulder_q_rotation: -0.0877829629888745,
          left_shoulder_q_flexion: -0.16, left_shoulder_q_adduction: -0.02, left_arm_q_elbow_flexion: 1.29,
          right_shoulder_q_flexion: -0.16, right_shoulder_q_adduction: -0.02, right_arm_q_elbow_flexion: 1.29}
independent_velocities: [bike_u6, Omega0x, bike_u7, seat_u, left_shoulder_u_rotation, right_shoulder_u_rotation]
speed: {velocity: bike_u6, scale: -rear_wheel_r}     # the wheel turns about y, the right: forward is bike_u6 < 0
outputs:
  steer: {expr: bike_q7, unit: rad, description: steer angle (Moore's q7)}
  lean: {expr: seat_q, unit: rad, description: upper body lean angle on the seat}
