<?xml version="1.0"?>
<!-- deorbit's own 7-DOF arm: alternating z / y revolute axes with the proportions of a
     light industrial arm (1.3 m reach, 17.5 kg). Mount it on a spacecraft base with the
     composition API or [chaser.base] + [chaser.arm]; the end-effector link is arm7_tool. -->
<robot name="arm7">
  <link name="arm7_base"><inertial><origin xyz="0 0 0.08" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.012133" ixy="0" ixz="0" iyy="0.012133" iyz="0" izz="0.007200"/></inertial></link>
  <link name="arm7_link1"><inertial><origin xyz="0 0 0.17" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.042133" ixy="0" ixz="0" iyy="0.042133" iyz="0" izz="0.007200"/></inertial></link>
  <link name="arm7_link2"><inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.056933" ixy="0" ixz="0" iyy="0.056933" iyz="0" izz="0.007200"/></inertial></link>
  <link name="arm7_link3"><inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.042700" ixy="0" ixz="0" iyy="0.042700" iyz="0" izz="0.005400"/></inertial></link>
  <link name="arm7_link4"><inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="2.7"/><inertia ixx="0.038430" ixy="0" ixz="0" iyy="0.038430" iyz="0" izz="0.004860"/></inertial></link>
  <link name="arm7_link5"><inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="1.7"/><inertia ixx="0.024197" ixy="0" ixz="0" iyy="0.024197" iyz="0" izz="0.003060"/></inertial></link>
  <link name="arm7_link6"><inertial><origin xyz="0 0 0.06" rpy="0 0 0"/><mass value="1.8"/><inertia ixx="0.003780" ixy="0" ixz="0" iyy="0.003780" iyz="0" izz="0.003240"/></inertial></link>
  <link name="arm7_link7"><inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.000310" ixy="0" ixz="0" iyy="0.000310" iyz="0" izz="0.000540"/></inertial></link>
  <link name="arm7_tool"/>
  <joint name="arm7_joint1" type="revolute"><parent link="arm7_base"/><child link="arm7_link1"/><origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_joint2" type="revolute"><parent link="arm7_link1"/><child link="arm7_link2"/><origin xyz="0 0 0.19" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_joint3" type="revolute"><parent link="arm7_link2"/><child link="arm7_link3"/><origin xyz="0 0 0.21" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_joint4" type="revolute"><parent link="arm7_link3"/><child link="arm7_link4"/><origin xyz="0 0 0.19" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_joint5" type="revolute"><parent link="arm7_link4"/><child link="arm7_link5"/><origin xyz="0 0 0.21" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_joint6" type="revolute"><parent link="arm7_link5"/><child link="arm7_link6"/><origin xyz="0 0 0.19" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_joint7" type="revolute"><parent link="arm7_link6"/><child link="arm7_link7"/><origin xyz="0 0 0.081" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="100" velocity="1.5"/></joint>
  <joint name="arm7_tool_joint" type="fixed"><parent link="arm7_link7"/><child link="arm7_tool"/><origin xyz="0 0 0.045" rpy="0 0 0"/></joint>
</robot>
