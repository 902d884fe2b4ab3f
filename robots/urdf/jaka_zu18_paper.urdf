<?xml version="1.0"?>
<!--
  The JAKA ZU18 of Table 2 of the adaptive-ridge calibration paper, written by the calib project
  from the table's numbers (not a vendor file). Each MDH row i becomes joint i with
  origin = Rx(alpha_{i-1}) Tx(a_{i-1}) Tz(d_i), that is xyz = (a, -d sin(alpha), d cos(alpha)) and
  rpy = (alpha, 0, 0) (all theta offsets are 0), and axis z. Lengths in metres, angles in rad.
  The tool point (z_t = 15 mm) is the fixed joint to `tool`; `flange` is the last joint's frame.
  The joints are named joint_1 .. joint_6, as in JAKA's URDFs.
-->
<robot name="jaka_zu18_paper">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="flange"/>
  <link name="tool"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.14265" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="3"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.18165 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4835298641951802" upper="4.625122517784973" effort="100" velocity="3"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.51 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="100" velocity="3"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.4 0 0.02765" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4835298641951802" upper="4.625122517784973" effort="100" velocity="3"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 -0.115 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="3"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link5"/>
    <child link="flange"/>
    <origin xyz="0 0.1035 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
  </joint>
</robot>
