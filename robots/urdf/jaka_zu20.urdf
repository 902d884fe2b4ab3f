<?xml version="1.0"?>
<!--
  The JAKA Zu 20, written by the calib project (not a vendor file) from the joint origins of
  JAKA's official URDF (JAKARobotics/jaka_ros2, src/jaka_description/urdf/), read off as an MDH
  table: every joint origin is xyz = (a_{i-1}, -d_i sin(alpha_{i-1}), d_i cos(alpha_{i-1})),
  rpy = (alpha_{i-1}, 0, 0), axis z, with alpha written as exact pi/2 (the vendor file rounds
  it to 1.5708). Numbers in mm:
  d1 = 196.5, a2 = 897, a3 = 744.5, d4 = -188.35, d5 = 138.5, d6 = 120.5;
  alpha = (0, 90, 0, 0, 90, -90) deg. Offsets that MDH alone cannot express, kept as in the
  vendor file: base joint (world to base_link) xyz = (5, 0, 0) mm; joint_1 origin x = 4.4104, y = -0.27834 mm; joint_6 origin xyz = (-0.25841, 120.5, 0.25841) mm.
  Joint limits (rad) as in the vendor file. Lengths in metres, angles in rad. No geometry
  or inertia: kinematics only. Base link `world`, flange link `Link_6`.
-->
<robot name="jaka_zu20">
  <link name="world"/>
  <link name="base_link"/>
  <link name="Link_1"/>
  <link name="Link_2"/>
  <link name="Link_3"/>
  <link name="Link_4"/>
  <link name="Link_5"/>
  <link name="Link_6"/>
  <joint name="fixed" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.005 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="Link_1"/>
    <origin xyz="0.0044104 -0.00027834 0.1965" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="0" velocity="0"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="Link_1"/>
    <child link="Link_2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.48" upper="4.62" effort="0" velocity="0"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="Link_2"/>
    <child link="Link_3"/>
    <origin xyz="0.897 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="0" velocity="0"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="Link_3"/>
    <child link="Link_4"/>
    <origin xyz="0.7445 0 -0.18835" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.48" upper="4.62" effort="0" velocity="0"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="Link_4"/>
    <child link="Link_5"/>
    <origin xyz="0 -0.1385 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="0" velocity="0"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="Link_5"/>
    <child link="Link_6"/>
    <origin xyz="-0.00025841 0.1205 0.00025841" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28" upper="6.28" effort="0" velocity="0"/>
  </joint>
</robot>
