# MIT's RACECAR (pybullet_data/racecar/racecar.urdf): four wheels of radius 0.05 m (their collision
# cylinders; the meshes carry none), a rigid rear axle and two steering knuckles turning about
# vertical kingpins through the front hubs. The URDF does not say that the knuckles are linked; a
# car's steering linkage makes them obey Ackermann's condition, which puts all four axles through one
# turning centre on the rear axle line, so that the car can roll without slipping:
#   cot(right) - cot(left) = track / wheelbase,  wheelbase 0.325 m, track 0.2 m (the hinges' origins),
# written as wb sin(left - right) - track sin(left) sin(right) = 0.
# The file writes pi/2 as 1.5708, which tilts every axle and kingpin by 3.7e-6 rad: enough to make
# the four wheels' rows independent, so that a rigid car could not move. snap_angles takes those
# angles as the right angles they stand for.
name: racecar
base: base_link
snap_angles: 1.0e-4
contacts:
  - {name: rear_left, link: left_rear_wheel, type: disc_wheel, radius: 0.05}
  - {name: rear_right, link: right_rear_wheel, type: disc_wheel, radius: 0.05}
  - {name: front_left, link: left_front_wheel, type: disc_wheel, radius: 0.05}
  - {name: front_right, link: right_front_wheel, type: disc_wheel, radius: 0.05}
couplings:
  - name: ackermann
    follower: right_steering_hinge_joint
    constraint: 0.325*sin(left_steering_hinge_joint - right_steering_hinge_joint) - 0.2*sin(left_steering_hinge_joint)*sin(right_steering_hinge_joint)
    description: the steering linkage (Ackermann's condition)
independent_velocities: [V0x, left_steering_hinge_jointdot]
speed: V0x
