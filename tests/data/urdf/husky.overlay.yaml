# Clearpath's Husky (pybullet_data/husky/husky.urdf): four wheels on two fixed axles rolling without
# slip, so it only runs straight (a skid-steer robot turns by slipping, which is outside the
# persistent-contact model). Radius: the wheels' collision cylinders (0.17775 m; the meshes carry
# none). The IMU's frame is dropped: its origin is an unexpanded xacro substitution in this file.
name: husky
base: base_footprint
drop: [imu_link]
contacts:
  - {name: front_left, link: front_left_wheel_link, type: disc_wheel, radius: 0.17775, axis: y}
  - {name: front_right, link: front_right_wheel_link, type: disc_wheel, radius: 0.17775, axis: y}
  - {name: rear_left, link: rear_left_wheel_link, type: disc_wheel, radius: 0.17775, axis: y}
  - {name: rear_right, link: rear_right_wheel_link, type: disc_wheel, radius: 0.17775, axis: y}
independent_velocities: [V0x]
speed: V0x
