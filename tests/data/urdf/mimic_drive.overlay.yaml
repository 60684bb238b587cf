# The wheels roll on the ground (their axles are the joints' y axes) and a caster holds the front up:
# a frictionless point support 0.2 m ahead, at the wheels' lowest height.
name: mimic_drive
contacts:
  - {name: left, link: left_wheel, type: disc_wheel, radius: 0.05, axis: y}
  - {name: right, link: right_wheel, type: disc_wheel, radius: 0.05, axis: y}
  - {name: caster, link: base_link, type: point_support, point: [0.2, 0, -0.05]}
independent_velocities: [V0x]
speed: V0x
