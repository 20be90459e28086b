<?xml version="1.0"?>
<!-- The planar chaser of Table I of Nanos, Xydi-Chrysafi and Papadopoulos, "On Impact De-orbiting
     for Satellites Using a Prescribed Impedance Behavior". Base frame at the base CoM; each link
     frame at its joint with x along the link; l_i joint i to CoM i, r_i CoM i to joint i+1.
     Use with root "planar" (or "free"). Identical to deorbit_kinematics::planar_table1(). -->
<robot name="planar_table1">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="400"/>
      <inertia ixx="200" ixy="0" ixz="0" iyy="200" iyz="0" izz="200"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.25" ixy="0" ixz="0" iyy="16.67" iyz="0" izz="16.67"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.25" ixy="0" ixz="0" iyy="16.67" iyz="0" izz="16.67"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.25" ixy="0" ixz="0" iyy="4.17" iyz="0" izz="4.17"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="100" velocity="1"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="100" velocity="1"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="100" velocity="1"/>
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="end_effector"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
