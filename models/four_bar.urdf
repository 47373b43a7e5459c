<?xml version="1.0"?>
<!-- The seed's planar 4-bar (models/four_bar.toml with L = 1) as a URDF tree plus a 6d closure
     (four_bar.yaml).  Joints 1..4 on the x axis at x = 1, 2, 1, 0 (the mirrored screws of SPEC 2),
     axes along z; the chain ground -1- l1 -2- l2 -3- l3 -4- l4 is closed by welding frame
     closedloop1_B (on l4) to closedloop1_A (on the ground).  Folded (rhombus) at q = 0. -->
<robot name="four_bar">
  <link name="ground"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="closedloop1_A"/>
  <link name="closedloop1_B"/>
  <joint name="1" type="revolute">
    <parent link="ground"/><child link="l1"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="-1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="4" type="continuous">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="-1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="closedloop1_A_frame" type="fixed">
    <parent link="ground"/><child link="closedloop1_A"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="closedloop1_B_frame" type="fixed">
    <parent link="l4"/><child link="closedloop1_B"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
