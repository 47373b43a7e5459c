<?xml version="1.0"?>
<!-- A planar five-bar robot (pinlocal's own model, BSD-3-Clause like the package), written the way the
     Gepetto/example-parallel-robots corpus writes its robots: a URDF tree (two legs from the base) plus a
     closure YAML (robot.yaml: one 6d closure, the two motors in name_mot).
     Geometry (base plane z = 0, unit of length 1): motors mot1 at (0, 0) and mot2 at (1, 0); proximal
     links of length 1 (vertical at q = 0: elbows at (0, 1) and (1, 1)); distal links from the elbows to
     the end effector P = (0.5, 1.75) (length sqrt(0.8125)); the passive joint "tip" at P closes the loop:
     frame closedloop1_A (after "tip", on leg 1) is welded to frame closedloop1_B (on leg 2's distal link).
     Closed at q = 0, where it is a regular 2-DOF configuration: no leg is stretched or folded (no type I
     singularity) and the distal links are not collinear (no type II).  All offsets are binary fractions,
     so pinlocal analyses it exactly. -->
<robot name="five_bar_robot">
  <link name="base">
    <visual><origin xyz="0.5 0 -0.02"/><geometry><box size="1.2 0.1 0.02"/></geometry></visual>
  </link>
  <link name="proximal1">
    <visual><origin xyz="0 0.5 0"/><geometry><box size="0.04 1 0.02"/></geometry></visual>
  </link>
  <link name="distal1">
    <visual><origin xyz="0.25 0.375 0" rpy="0 0 0.982793723247329"/><geometry><box size="0.9014 0.04 0.02"/></geometry></visual>
  </link>
  <link name="effector">
    <visual><geometry><cylinder radius="0.05" length="0.03"/></geometry></visual>
  </link>
  <link name="proximal2">
    <visual><origin xyz="0 0.5 0"/><geometry><box size="0.04 1 0.02"/></geometry></visual>
  </link>
  <link name="distal2">
    <visual><origin xyz="-0.25 0.375 0" rpy="0 0 2.158798930342464"/><geometry><box size="0.9014 0.04 0.02"/></geometry></visual>
  </link>
  <link name="closedloop1_A"/>
  <link name="closedloop1_B"/>

  <joint name="mot1" type="revolute">
    <parent link="base"/><child link="proximal1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="5"/>
  </joint>
  <joint name="elbow1" type="revolute">
    <parent link="proximal1"/><child link="distal1"/>
    <origin xyz="0 1 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="5"/>
  </joint>
  <joint name="tip" type="continuous">
    <parent link="distal1"/><child link="effector"/>
    <origin xyz="0.5 0.75 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="closedloop1_A_frame" type="fixed">
    <parent link="effector"/><child link="closedloop1_A"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="mot2" type="revolute">
    <parent link="base"/><child link="proximal2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="5"/>
  </joint>
  <joint name="elbow2" type="revolute">
    <parent link="proximal2"/><child link="distal2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="5"/>
  </joint>
  <joint name="closedloop1_B_frame" type="fixed">
    <parent link="distal2"/><child link="closedloop1_B"/>
    <origin xyz="-0.5 0.75 0" rpy="0 0 0"/>
  </joint>
</robot>
