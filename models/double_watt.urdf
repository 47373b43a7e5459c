<?xml version="1.0"?>
<!-- The seed's double-Watt linkage (models/double_watt.toml) as a URDF tree plus three 6d closures
     (double_watt.yaml).  Every joint's child link is the body its TOML screw moves (a copy of it where
     a loop is cut), so the screws are the TOML screws and the loops the TOML loops:
     f1 = 1 2 9 10 6 5 (ground ... g1), f2 = 1 2 3 4 (ground ... g2), f3 = -5 -6 7 8 (g1 ... g3).
     Joint positions (axes along z): 1 (0,0), 2 (-1,0), 3 (-2,-1), 4 (-3,-1), 5 (0,0), 6 (1,0),
     7 (2,-1), 8 (3,-1), 9 (-3/2,-1/2), 10 (3/2,-1/2).  Cusp configuration at q = 0. -->
<robot name="double_watt">
  <link name="ground"/>
  <link name="b1"/><link name="b2"/><link name="b9"/><link name="b10"/><link name="b6"/>
  <link name="g1"/><link name="b3"/><link name="g2"/><link name="b7"/><link name="g3"/>
  <link name="closedloop1_A"/><link name="closedloop1_B"/>
  <link name="closedloop2_A"/><link name="closedloop2_B"/>
  <link name="closedloop3_A"/><link name="closedloop3_B"/>
  <joint name="1" type="revolute"><parent link="ground"/><child link="b1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="2" type="revolute"><parent link="b1"/><child link="b2"/>
    <origin xyz="-1 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="9" type="revolute"><parent link="b2"/><child link="b9"/>
    <origin xyz="-0.5 -0.5 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="10" type="revolute"><parent link="b9"/><child link="b10"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="6" type="revolute"><parent link="b10"/><child link="b6"/>
    <origin xyz="-0.5 0.5 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="5" type="revolute"><parent link="b6"/><child link="g1"/>
    <origin xyz="-1 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="3" type="revolute"><parent link="b2"/><child link="b3"/>
    <origin xyz="-1 -1 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="4" type="revolute"><parent link="b3"/><child link="g2"/>
    <origin xyz="-1 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="7" type="revolute"><parent link="b10"/><child link="b7"/>
    <origin xyz="0.5 -0.5 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="8" type="revolute"><parent link="b7"/><child link="g3"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <!-- closure frames, all at the world origin at q = 0 -->
  <joint name="closedloop1_A_frame" type="fixed"><parent link="ground"/><child link="closedloop1_A"/><origin xyz="0 0 0"/></joint>
  <joint name="closedloop1_B_frame" type="fixed"><parent link="g1"/><child link="closedloop1_B"/><origin xyz="0 0 0"/></joint>
  <joint name="closedloop2_A_frame" type="fixed"><parent link="ground"/><child link="closedloop2_A"/><origin xyz="0 0 0"/></joint>
  <joint name="closedloop2_B_frame" type="fixed"><parent link="g2"/><child link="closedloop2_B"/><origin xyz="3 1 0"/></joint>
  <joint name="closedloop3_A_frame" type="fixed"><parent link="g1"/><child link="closedloop3_A"/><origin xyz="0 0 0"/></joint>
  <joint name="closedloop3_B_frame" type="fixed"><parent link="g3"/><child link="closedloop3_B"/><origin xyz="-3 1 0"/></joint>
</robot>
