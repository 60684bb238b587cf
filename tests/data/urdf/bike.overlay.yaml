# pybullet's bicycle (pybullet_data/bicycle/bike.urdf, after thomasgivan's "Functional Bicycle" on
# Thingiverse): a frame, a handlebar on a steer axis tilted 15 degrees back, and two wheels. The
# wheels' radius is their mesh's (files/wheel_scaled.stl spans 2 x 0.565 m; the URDF has no
# cylinder). The file declares XML version "0.0" and writes two positions with commas: import-urdf
# reads both as pybullet does, and says so in the model's header.
name: pybullet_bike
contacts:
  - {name: front, link: frontWheelLink, type: disc_wheel, radius: 0.565}
  - {name: rear, link: backWheelLink, type: disc_wheel, radius: 0.565}
independent_velocities: [V0x, Omega0x, frame_to_handlebardot]
speed: V0x
