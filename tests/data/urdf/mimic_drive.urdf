<?xml version="1.0"?>
<!-- A differential-drive robot whose right wheel is geared to the left one at half its rate, by
     URDF's <mimic>: written by hand for mmsgen's tests (MIT, as the project). Two wheels of radius
     0.05 m on one axle, 0.3 m apart, and a caster (a point support, from the overlay) 0.2 m ahead.
     With no slip it can only turn on one circle: the axle's middle at 1.5 x 0.3 = 0.45 m from the
     turning centre, on the slower wheel's side. -->
<robot name="mimic_drive">
  <link name="base_link">
    <inertial>
      <origin xyz="0.1 0 0.02" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.03" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <link name="left_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00013"/>
    </inertial>
  </link>
  <link name="right_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00013"/>
    </inertial>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.15 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <mimic joint="left_wheel_joint" multiplier="0.5" offset="0.1"/>
  </joint>
</robot>
