# What the benchmark bicycle's URDF cannot say: its wheels roll on the ground (disc wheels of the
# benchmark's radii, about their joints' axes), and the reduced velocities: forward speed, roll rate
# and steer rate.
name: benchmark_bicycle_urdf
gravity: 9.81
contacts:
  - {name: front, link: front_wheel, type: disc_wheel, radius: 0.35}
  - {name: rear, link: rear_wheel, type: disc_wheel, radius: 0.3}
independent_velocities: [V0x, Omega0x, steerdot]
speed: V0x
