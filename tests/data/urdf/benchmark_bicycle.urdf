<?xml version="1.0"?>
<!-- The Meijaard et al. (2007) benchmark bicycle (Table 1) written by hand as URDF, in ROS axes (REP 103:
     x forward, y left, z up), to check `mmsgen import-urdf` against the benchmark's eigenvalues.
     Frames: rear_frame has its origin at the rear wheel centre, axes along the ground's at upright;
     the steer axis, tilted back by lambda = pi/10, meets the ground a trail c = 0.08 ahead of the front
     contact (wheel base w = 1.02). Numbers derived from Table 1 (t = c sin(lambda) + rF cos(lambda)):
       steer joint origin  O = (w + c - t sin(lambda), 0, -rR + t cos(lambda)), rpy (0, -lambda, 0)
       front wheel centre  (fo, 0, 0) in the fork frame, fo = rF sin(lambda) - c cos(lambda)
       fork mass centre    Ry(lambda) ((xH, 0, -zH - rR) - O), its inertial frame turned back by
                           rpy (0, lambda, 0) to the ground's axes
     Meijaard's axes are x forward, y right, z down: in ROS axes the products I_xz change sign. -->
<robot name="benchmark_bicycle">
  <link name="rear_frame">                     <!-- rear frame and rider: B of Table 1 -->
    <inertial>
      <origin xyz="0.3 0 0.6" rpy="0 0 0"/>     <!-- xB = 0.3, -zB - rR = 0.9 - 0.3 -->
      <mass value="85"/>
      <inertia ixx="9.2" ixy="0" ixz="-2.4" iyy="11" iyz="0" izz="2.8"/>
    </inertial>
  </link>
  <link name="rear_wheel">                     <!-- R of Table 1 -->
    <inertial>
      <mass value="2"/>
      <inertia ixx="0.0603" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.0603"/>
    </inertial>
  </link>
  <link name="fork">                           <!-- front frame: fork and handlebar, H of Table 1 -->
    <inertial>
      <origin xyz="0.02610059280343243 0 0.36995182002829746" rpy="0 0.3141592653589793 0"/>
      <mass value="4"/>
      <inertia ixx="0.05892" ixy="0" ixz="0.00756" iyy="0.06" iyz="0" izz="0.00708"/>
    </inertial>
  </link>
  <link name="front_wheel">                    <!-- F of Table 1 -->
    <inertial>
      <mass value="3"/>
      <inertia ixx="0.1405" ixy="0" ixz="0" iyy="0.28" iyz="0" izz="0.1405"/>
    </inertial>
  </link>
  <joint name="rear_axle" type="continuous">
    <parent link="rear_frame"/>
    <child link="rear_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="steer" type="revolute">
    <parent link="rear_frame"/>
    <child link="fork"/>
    <origin xyz="0.9894982606238152 0 0.04008938410731466" rpy="0 -0.3141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="100"/>
  </joint>
  <joint name="front_axle" type="continuous">
    <parent link="fork"/>
    <child link="front_wheel"/>
    <origin xyz="0.0320714267276193 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
